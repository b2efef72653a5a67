//! The jerk-limited re-parameterization: sequential convex QPs on the profile `x(s) = ṡ²` (see the
//! crate docs for the formulation and why every iterate is feasible).

// Index loops over grid points and joints address several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::grid::{Grid, viscous_bounds};
use crate::{Path, Segment, Solution, Status, Topp, ToppError, Trajectory};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::sync::Arc;
use std::time::Instant;

/// Triplets of one QP's constraint matrix, row by row.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(c, v) in entries {
            if v != 0.0 {
                self.i.push(r);
                self.j.push(c);
                self.v.push(v);
            }
        }
        self.b.push(rhs);
    }
}

/// Linear interpolation of `(s, x)` at `t`.
fn interp(s: &[f64], x: &[f64], t: f64) -> f64 {
    let k = s.partition_point(|&v| v <= t).clamp(1, s.len() - 1);
    let w = (t - s[k - 1]) / (s[k] - s[k - 1]);
    (1.0 - w) * x[k - 1] + w * x[k]
}

impl Topp {
    /// The jerk-limited parameterization of `path` (`|q⃛_j| ≤ J_j`, acceleration zero at both ends),
    /// under the same torque and velocity limits, on `settings.jerk_grid_intervals` intervals.
    pub fn solve_jerk_limited<P: Path + Clone + 'static>(
        &mut self,
        path: &P,
    ) -> Result<Solution, ToppError> {
        self.solve_jerk_limited_arc(Arc::new(path.clone()))
    }

    /// [`Topp::solve_jerk_limited`] for a shared path.
    pub fn solve_jerk_limited_arc(&mut self, path: Arc<dyn Path>) -> Result<Solution, ToppError> {
        let t0 = Instant::now();
        // The unlimited profile: an upper bound of every feasible profile, the first linearisation point.
        let topp = self.solve_arc(path.clone())?;
        if topp.status != Status::Solved {
            return Ok(Solution {
                compute_time: t0.elapsed().as_secs_f64(),
                ..topp
            });
        }
        let nj = self.settings.jerk_grid_intervals;
        let mut g = Grid {
            rest_friction: self.settings.rest_friction,
            ..Grid::default()
        };
        g.evaluate(
            &self.model,
            &mut self.data,
            path.as_ref(),
            nj,
            &self.tau_lim,
            &self.vel_lim,
            &self.coulomb,
            &self.viscous,
        )?;
        let nv = self.nv;
        let m = nj - 1;
        let jmax: Vec<f64> = (0..nv).map(|j| self.settings.jerk_limit_of(j)).collect();
        // x̄ on the jerk grid (interior points 1..=m), from the unlimited profile.
        let mut xbar: Vec<f64> = (1..=m)
            .map(|i| interp(&topp.grid, &topp.x, g.s[i]).max(1e-9))
            .collect();
        let mut rho = 0.5_f64;
        let mut best: Option<(f64, Vec<f64>, Vec<f64>)> = None;
        let mut iterations = 0;
        let mut status = Status::MaxIterations;
        let (ix, iu) = (|i: usize| i - 1, |i: usize| m + i - 1);
        let mut settings = DefaultSettings::<f64> {
            verbose: false,
            max_iter: 100,
            ..DefaultSettings::default()
        };
        settings.tol_feas = 1e-9;
        while iterations < self.settings.jerk_max_iterations {
            iterations += 1;
            let cap: Vec<f64> = (1..=m)
                .map(|i| ((1.0 + rho) * xbar[i - 1]).min(g.xvel[i]))
                .collect();
            let (rows, n_eq) = self.jerk_constraints(&g, nj, &xbar, &cap, &jmax);
            let nrows = rows.b.len();
            let a = CscMatrix::new_from_triplets(nrows, 2 * m, rows.i, rows.j, rows.v);
            let (p, q) = jerk_objective(nj, &xbar);
            let cones = [
                SupportedConeT::ZeroConeT(n_eq),
                SupportedConeT::NonnegativeConeT(nrows - n_eq),
            ];
            let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &cones, settings.clone())
                .map_err(|e| ToppError::LpSetup(e.to_string()))?;
            solver.solve();
            let ok = matches!(
                solver.solution.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            );
            if !ok {
                if best.is_none() {
                    status = Status::NumericalError;
                    break;
                }
                rho = (rho * 0.5).max(self.settings.jerk_trust_min);
                continue;
            }
            let z = &solver.solution.x;
            let mut x = vec![0.0; nj + 1];
            let mut u = vec![0.0; nj + 1];
            for i in 1..=m {
                x[i] = z[ix(i)].clamp(0.0, cap[i - 1]);
                u[i] = z[iu(i)];
            }
            let d = self.jerk_duration(&g.s, &x, &u);
            let prev = best.as_ref().map_or(f64::INFINITY, |b| b.0);
            let gain = (prev - d) / d;
            if d < prev {
                best = Some((d, x.clone(), u.clone()));
            }
            if d.is_finite() {
                for i in 1..=m {
                    xbar[i - 1] = x[i].max(1e-9);
                }
            }
            if rho <= self.settings.jerk_trust_min && gain.abs() < self.settings.jerk_tolerance {
                status = Status::Solved;
                break;
            }
            if gain < 0.02 {
                rho = (rho * 0.5).max(self.settings.jerk_trust_min);
            }
        }
        let grid = g.s.clone();
        let Some((_, x, u)) = best else {
            return Ok(Solution {
                status: Status::NumericalError,
                trajectory: None,
                grid,
                x: Vec::new(),
                duration: f64::INFINITY,
                iterations,
                infeasible_at: None,
                compute_time: t0.elapsed().as_secs_f64(),
                message: "the first jerk-limited QP failed".into(),
            });
        };
        let traj = self.jerk_trajectory(path, &grid, &x, &u);
        let (status, message) = match (&traj, status) {
            (None, _) => (
                Status::NumericalError,
                "the profile stops inside the path".into(),
            ),
            (_, Status::MaxIterations) => (Status::MaxIterations, "QP budget exhausted".into()),
            (_, s) => (s, String::new()),
        };
        Ok(Solution {
            status,
            duration: traj.as_ref().map_or(f64::INFINITY, |t| t.duration()),
            trajectory: traj,
            grid,
            x,
            iterations,
            infeasible_at: None,
            compute_time: t0.elapsed().as_secs_f64(),
            message,
        })
    }

    /// The constraints of one QP in `z = (x_1..x_m, u_1..u_m)` around the profile `xbar` (interior
    /// points of the `nj`-interval jerk grid `g`) with the trust-region caps `cap`: the equalities
    /// first (their count is returned with the rows), then torque, cap, jerk and positivity rows.
    fn jerk_constraints(
        &self,
        g: &Grid,
        nj: usize,
        xbar: &[f64],
        cap: &[f64],
        jmax: &[f64],
    ) -> (Rows, usize) {
        let nv = self.nv;
        let m = nj - 1;
        let delta = 1.0 / nj as f64;
        let (ix, iu) = (|i: usize| i - 1, |i: usize| m + i - 1);
        let mut rows = Rows::default();
        // Equalities: power-law ends and x_{i+1} - x_i = Δ (u_i + u_{i+1}).
        let e = 2.0 / (3.0 * delta);
        rows.row(&[(iu(1), 1.0), (ix(1), -e)], 0.0);
        rows.row(&[(iu(m), 1.0), (ix(m), e)], 0.0);
        for i in 1..m {
            rows.row(
                &[
                    (ix(i + 1), 1.0),
                    (ix(i), -1.0),
                    (iu(i), -delta),
                    (iu(i + 1), -delta),
                ],
                0.0,
            );
        }
        let n_eq = rows.b.len();
        for i in 1..=m {
            let c = cap[i - 1];
            for j in 0..nv {
                let k = i * nv + j;
                let (mu, qu, ml, ql) = viscous_bounds(g.kvis[k], xbar[i - 1], c);
                rows.row(
                    &[(iu(i), g.a[k]), (ix(i), g.b[k] + mu)],
                    self.tau_lim[j] - g.c[k] - qu,
                );
                rows.row(
                    &[(iu(i), -g.a[k]), (ix(i), -(g.b[k] + ml))],
                    self.tau_lim[j] + g.c[k] + ql,
                );
            }
            rows.row(&[(ix(i), 1.0)], c);
            rows.row(&[(ix(i), -1.0)], 0.0);
        }
        // Jerk: B = q' du/ds + 3 q'' u + q''' x at both ends of every interval, |B| ≤ J / sqrt(X).
        let jerk_rows = |p: usize, xi: usize, slope: &[(usize, f64)], rows: &mut Rows| {
            let lim = 1.0 / cap[xi - 1].sqrt();
            for j in 0..nv {
                let k = p * nv + j;
                let mut ent: Vec<(usize, f64)> =
                    slope.iter().map(|&(c, v)| (c, g.dq[k] * v)).collect();
                if (1..=m).contains(&p) {
                    ent.push((iu(p), 3.0 * g.ddq[k]));
                    ent.push((ix(p), g.dddq[k]));
                }
                let neg: Vec<(usize, f64)> = ent.iter().map(|&(c, v)| (c, -v)).collect();
                rows.row(&ent, jmax[j] * lim);
                rows.row(&neg, jmax[j] * lim);
            }
        };
        let end = 1.0 / (3.0 * delta);
        jerk_rows(0, 1, &[(iu(1), end)], &mut rows);
        jerk_rows(1, 1, &[(iu(1), end)], &mut rows);
        jerk_rows(m, m, &[(iu(m), -end)], &mut rows);
        jerk_rows(nj, m, &[(iu(m), -end)], &mut rows);
        for i in 1..m {
            let slope = [(iu(i + 1), 1.0 / delta), (iu(i), -1.0 / delta)];
            jerk_rows(i, i, &slope, &mut rows);
            jerk_rows(i + 1, i + 1, &slope, &mut rows);
            // x stays positive inside the interval (at its midpoint).
            rows.row(
                &[
                    (ix(i), -1.0),
                    (iu(i), -0.75 * delta),
                    (iu(i + 1), -0.25 * delta),
                ],
                0.0,
            );
        }
        (rows, n_eq)
    }

    fn jerk_segments(grid: &[f64], x: &[f64], u: &[f64]) -> (Vec<Segment>, Vec<f64>) {
        let nj = grid.len() - 1;
        let v: Vec<f64> = x.iter().map(|x| x.max(0.0).sqrt()).collect();
        let mut segs = Vec::with_capacity(nj);
        let w0 = grid[1] - grid[0];
        let t0 = 3.0 * w0 / v[1];
        segs.push(Segment::PowerStart {
            alpha: w0 / t0.powi(3),
        });
        for i in 1..nj - 1 {
            let w = grid[i + 1] - grid[i];
            segs.push(Segment::LinearAccel {
                v0: v[i],
                u0: u[i],
                k: (u[i + 1] - u[i]) / w,
            });
        }
        let wn = grid[nj] - grid[nj - 1];
        let tn = 3.0 * wn / v[nj - 1];
        segs.push(Segment::PowerEnd {
            alpha: wn / tn.powi(3),
        });
        (segs, v)
    }

    fn jerk_duration(&self, grid: &[f64], x: &[f64], u: &[f64]) -> f64 {
        let (segs, v) = Self::jerk_segments(grid, x, u);
        let mut total = 0.0;
        for (i, s) in segs.iter().enumerate() {
            match s.duration(grid[i + 1] - grid[i], v[i + 1]) {
                Some(d) if d.is_finite() => total += d,
                _ => return f64::INFINITY,
            }
        }
        total
    }

    fn jerk_trajectory(
        &self,
        path: Arc<dyn Path>,
        grid: &[f64],
        x: &[f64],
        u: &[f64],
    ) -> Option<Trajectory> {
        let (segs, v) = Self::jerk_segments(grid, x, u);
        Trajectory::new(path, grid.to_vec(), segs, &v)
    }
}

/// The objective of one QP around the profile `xbar` (interior points of the `nj`-interval jerk
/// grid): `½ zᵀ P z + qᵀ z`.
fn jerk_objective(nj: usize, xbar: &[f64]) -> (CscMatrix<f64>, Vec<f64>) {
    let m = nj - 1;
    let delta = 1.0 / nj as f64;
    let ix = |i: usize| i - 1;
    // Objective: second-order model of T ≈ Σ ω_i / sqrt(x_i) (ends: 3 Δ / sqrt(x) each).
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut q = vec![0.0; 2 * m];
    for i in 1..=m {
        let w = if i == 1 || i == m { 3.5 * delta } else { delta };
        let xb = xbar[i - 1];
        pi.push(ix(i));
        pj.push(ix(i));
        pv.push(0.75 * w * xb.powf(-2.5));
        q[ix(i)] = -1.25 * w * xb.powf(-1.5);
    }
    let p = CscMatrix::new_from_triplets(2 * m, 2 * m, pi, pj, pv);
    (p, q)
}
