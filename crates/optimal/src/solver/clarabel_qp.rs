//! The Clarabel backend of the SQP's QP subproblems (feature `clarabel`): the full sparse QP as
//! Clarabel reads it, its settings, and the cross-check of the structured backend against it.

use super::Workspace;
use super::qp::QpOutcome;
use crate::OptimalError;
#[cfg(test)]
use crate::bandqp::{QpStatus, Tolerances};
use crate::sparse::Csc;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Clarabel's solver, kept between the QPs of a workspace (only the values change, so it keeps
/// its symbolic factorisation), and the accuracy it was last set to.
pub(super) struct Backend {
    solver: DefaultSolver<f64>,
    tight: bool,
}

fn to_clarabel(m: &Csc) -> CscMatrix<f64> {
    CscMatrix::new(
        m.m,
        m.n,
        m.colptr.clone(),
        m.rowval.clone(),
        m.nzval.clone(),
    )
}

/// The QP's cones: `m_eq` equality rows, then inequality rows up to `m`.
fn cones(m_eq: usize, m: usize) -> [SupportedConeT<f64>; 2] {
    [
        SupportedConeT::ZeroConeT(m_eq),
        SupportedConeT::NonnegativeConeT(m - m_eq),
    ]
}

fn outcome(st: SolverStatus) -> QpOutcome {
    match st {
        SolverStatus::Solved => QpOutcome::Solved,
        SolverStatus::AlmostSolved => QpOutcome::AlmostSolved,
        other => QpOutcome::Failed(format!("{other:?}")),
    }
}

impl Workspace {
    /// Solves the assembled QP with Clarabel (switching the accuracy only replaces the mutable
    /// tolerance settings).
    pub(super) fn solve_qp_clarabel(&mut self, tight: bool) -> Result<QpOutcome, OptimalError> {
        let (Some(p), Some(a)) = (self.p.csc.as_ref(), self.a.csc.as_ref()) else {
            return Err(OptimalError::QpSetup("QP not assembled".into()));
        };
        let mut updated = false;
        if let Some(b) = self.clarabel.as_mut() {
            updated = b
                .solver
                .update_data(&p.nzval, &self.qv, &a.nzval, &self.b)
                .is_ok();
            if updated && b.tight != tight {
                b.solver
                    .update_settings(qp_settings(tight))
                    .map_err(|e| OptimalError::QpSetup(e.to_string()))?;
            }
        }
        if !updated {
            let solver = DefaultSolver::new(
                &to_clarabel(p),
                &self.qv,
                &to_clarabel(a),
                &self.b,
                &cones(self.m_eq, self.m),
                qp_settings(tight),
            )
            .map_err(|e| OptimalError::QpSetup(e.to_string()))?;
            self.clarabel = Some(Box::new(Backend { solver, tight }));
        }
        let b = self.clarabel.as_mut().expect("backend set");
        b.tight = tight;
        b.solver.solve();
        let s = &b.solver.solution;
        self.qp_iters = s.iterations as usize;
        self.qp_x.copy_from_slice(&s.x);
        self.qp_z.copy_from_slice(&s.z);
        Ok(outcome(s.status))
    }

    #[cfg(test)]
    /// Test hook behind `cross_check`: Clarabel and the structured backend on the same QP,
    /// both at tight tolerances; Clarabel's solution is the one the SQP continues with.
    pub(super) fn solve_qp_both(&mut self) -> Result<QpOutcome, OptimalError> {
        let (Some(p), Some(a)) = (self.p.csc.as_ref(), self.a.csc.as_ref()) else {
            return Err(OptimalError::QpSetup("QP not assembled".into()));
        };
        let tol = Tolerances {
            gap_abs: 1e-10,
            gap_rel: 1e-10,
            feas: 1e-10,
            max_iter: 200,
            refine: true,
        };
        let (mut xs, mut zs) = (vec![0.0; self.nz], vec![0.0; self.m]);
        let (st_s, _) = self.reduced.solve(
            self.nv,
            self.big_n,
            self.m_eq,
            p,
            &self.qv,
            a,
            &self.b,
            &self.z,
            &self.dq,
            self.moving.then_some(&self.start_lin[..]),
            self.qs,
            &tol,
            &mut xs,
            &mut zs,
        );
        let mut set = qp_settings(true);
        set.tol_gap_abs = 1e-10;
        set.tol_gap_rel = 1e-10;
        set.tol_feas = 1e-10;
        set.tol_ktratio = 1e-8;
        let mut cl = DefaultSolver::new(
            &to_clarabel(p),
            &self.qv,
            &to_clarabel(a),
            &self.b,
            &cones(self.m_eq, self.m),
            set,
        )
        .map_err(|e| OptimalError::QpSetup(e.to_string()))?;
        cl.solve();
        let st = cl.solution.status;
        if st_s == QpStatus::Solved && matches!(st, SolverStatus::Solved) {
            // The points' distance in the QP's own metric, sqrt(δᵀPδ) (P is positive definite
            // through the proximal term): along directions in which the objective is nearly flat
            // (joints without an active limit) the minimiser is defined only as sharply as that.
            let mut dxpd = 0.0;
            for c in 0..p.n {
                for e in p.colptr[c]..p.colptr[c + 1] {
                    let r = p.rowval[e];
                    let k = if r == c { 1.0 } else { 2.0 };
                    dxpd +=
                        k * p.nzval[e] * (xs[r] - cl.solution.x[r]) * (xs[c] - cl.solution.x[c]);
                }
            }
            let dx = dxpd.max(0.0).sqrt();
            // The multipliers through the constraints, Aᵀz: where active rows are degenerate (a
            // velocity plateau's knot and interior rows) the multipliers themselves are not
            // unique, their force on the variables is.
            let mut force = vec![0.0; 2 * self.nz];
            for c in 0..a.n {
                for e in a.colptr[c]..a.colptr[c + 1] {
                    let r = a.rowval[e];
                    force[c] += a.nzval[e] * zs[r];
                    force[self.nz + c] += a.nzval[e] * cl.solution.z[r];
                }
            }
            let (fs_, fc_) = force.split_at(self.nz);
            let fmax = fc_.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let dz = (0..self.nz)
                .map(|i| (fs_[i] - fc_[i]).abs())
                .fold(0.0, f64::max)
                / fmax;
            // QP objective of both points (P is the upper triangle).
            let obj = |x: &[f64]| {
                let mut f = 0.0;
                for c in 0..p.n {
                    for e in p.colptr[c]..p.colptr[c + 1] {
                        let r = p.rowval[e];
                        let k = if r == c { 0.5 } else { 1.0 };
                        f += k * p.nzval[e] * x[r] * x[c];
                    }
                    f += self.qv[c] * x[c];
                }
                f
            };
            let (fs, fc) = (obj(&xs), obj(&cl.solution.x));
            let df = (fs - fc).abs() / (1.0 + fc.abs());
            let du = (xs[0] - cl.solution.x[0]).abs() / cl.solution.x[0].abs();
            self.cross_check
                .as_mut()
                .expect("hook on")
                .push([dx, dz, df, du]);
        } else {
            self.cross_check
                .as_mut()
                .expect("hook on")
                .push([f64::INFINITY; 4]);
        }
        self.qp_iters = cl.solution.iterations as usize;
        self.qp_x.copy_from_slice(&cl.solution.x);
        self.qp_z.copy_from_slice(&cl.solution.z);
        Ok(outcome(st))
    }
}

/// Clarabel settings of the QP subproblems. Measured on 20 IRB 1100 box-to-box queries
/// (bench-optimal.md, "Speed-up (helper 2)"): iterative refinement off saves 35 % of the QP time
/// (QDLDL solves and residual products), equilibration off a further 8 % (the rows are already
/// scaled to fractions of their limits), and the loose interior-point tolerances 1e-4 (gap, KKT
/// ratio) / 1e-5 (feasibility) instead of 1e-7 about 20 % more: far from the solution the SQP
/// only needs a descent direction and multipliers to a few digits. Near convergence such a
/// step can fail to be a descent direction of the merit, so the SQP re-solves with `tight`
/// (1e-7, iterative refinement on: the original accuracy) after any rejected step and once the
/// duration has nearly settled.
pub(super) fn qp_settings(tight: bool) -> DefaultSettings<f64> {
    let (gap, feas, kt) = if tight {
        (1e-7, 1e-7, 1e-6)
    } else {
        (1e-4, 1e-5, 1e-4)
    };
    DefaultSettings::<f64> {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_iter: 200,
        tol_gap_abs: gap,
        tol_gap_rel: gap,
        tol_feas: feas,
        tol_ktratio: kt,
        max_step_fraction: 0.995,
        iterative_refinement_enable: tight,
        equilibrate_enable: false,
        direct_solve_method: "qdldl".to_string(),
        ..DefaultSettings::default()
    }
}

#[cfg(test)]
mod tests {
    use crate::solver::Workspace;
    use crate::{PlanarTwoLink, Settings, StartState};

    /// Every QP of a real SQP run, solved by both backends at 1e-10: same primal solution and
    /// the same multipliers' force `Aᵀz` (equality multipliers recovered by the knot recursion
    /// included).
    #[test]
    fn structured_qp_matches_clarabel_on_every_sqp_subproblem() {
        // (start, goal, payload, N, start velocity, start acceleration): rest to rest, then
        // moving starts (toward the goal, away from it, accelerating, returning to the start).
        for (q_start, q_goal, payload, big_n, qd, qdd) in [
            ([0.2, -0.5], [1.4, 0.9], 0.0, 32, [0.0; 2], [0.0; 2]),
            ([-1.0, 1.2], [0.5, -0.3], 2.0, 12, [0.0; 2], [0.0; 2]),
            ([0.0, 0.0], [0.05, -0.02], 1.0, 5, [0.0; 2], [0.0; 2]),
            ([0.3, 0.1], [-0.4, 0.6], 0.5, 4, [0.0; 2], [0.0; 2]),
            ([0.2, -0.5], [1.4, 0.9], 0.0, 32, [1.5, 2.0], [0.0; 2]),
            ([-1.0, 1.2], [0.5, -0.3], 2.0, 12, [-1.0, 2.5], [5.0, -8.0]),
            ([0.0, 0.0], [0.05, -0.02], 1.0, 5, [0.3, 0.0], [0.0, 2.0]),
            ([0.3, 0.1], [0.3, 0.1], 0.5, 8, [1.0, -1.5], [-3.0, 0.0]),
        ] {
            let mut arm = PlanarTwoLink {
                payload,
                ..Default::default()
            };
            let settings = Settings {
                intervals: big_n,
                ..Settings::default()
            };
            let mut ws = Workspace::new(2, &settings);
            ws.cross_check = Some(Vec::new());
            let start = StartState::new(&q_start, &qd, &qdd);
            let sol = ws
                .solve_state(&mut arm, &start, &q_goal, &settings)
                .unwrap();
            assert_eq!(sol.status, crate::Status::Solved, "{}", sol.message);
            assert_eq!(ws.moving, qd != [0.0; 2] || qdd != [0.0; 2]);
            let diffs = ws.cross_check.take().unwrap();
            let mut worst = [0.0f64; 4];
            for d in &diffs {
                for k in 0..4 {
                    worst[k] = worst[k].max(d[k]);
                }
            }
            eprintln!(
                "N {big_n}, start velocity {qd:?}, acceleration {qdd:?}: {} QPs, worst differences {worst:?}",
                diffs.len()
            );
            assert!(diffs.len() >= 3, "{} QPs", diffs.len());
            // Primal distance in the P metric, Aᵀz relative to its largest entry.
            for (i, d) in diffs.iter().enumerate() {
                assert!(
                    d[0] < 1e-5 && d[1] < 1e-5 && d[2] < 1e-9 && d[3] < 1e-6,
                    "N {big_n}, QP {i}: differences (primal, multipliers, objective, u) {d:?}"
                );
            }
        }
    }
}
