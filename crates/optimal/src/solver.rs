//! The SQP solver: transcription, linearisation, QP assembly on Clarabel, globalisation and the
//! sampled post-check with local refinement. See the crate docs for the formulation.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

use crate::bandqp::{QpStatus, Tolerances};
use crate::reduced::Reduced;
use crate::{OptimalError, QpSolver, RobotDynamics, Settings, Trajectory};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// Converged, and the 1 kHz check of torque, velocity, jerk and position passed.
    Solved,
    /// The iteration or refinement budget ran out; the trajectory is the last iterate.
    MaxIterations,
    /// No motion exists under the limits (for example the robot cannot hold the payload
    /// against gravity at the start or goal), or no feasible starting duration was found.
    Infeasible,
    /// The QP solver failed or produced non-finite values.
    NumericalError,
}

/// The sampled check of a trajectory against the limits (all utilisations are ratios).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// `max |τ_j| / τ_max,j` over the samples, against the unscaled limits.
    pub peak_torque_utilization: f64,
    /// `max |τ_j| / (s τ_max,j)`: against the limits the solver was asked to respect.
    pub peak_scaled_torque_utilization: f64,
    /// Joint with the largest torque utilisation.
    pub worst_torque_joint: usize,
    /// `max |qd_j| / v_max,j` over the samples.
    pub peak_velocity_utilization: f64,
    /// `max |jerk_j| / jerk_max,j` over the intervals.
    pub peak_jerk_utilization: f64,
    /// Smallest distance to a position limit over the samples (rad or m); negative if violated.
    pub min_position_margin: f64,
    /// Number of sampled points.
    pub samples: usize,
    /// Whether every utilisation is at most `check_tolerance` and every margin non-negative.
    pub passed: bool,
}

/// The result of one solve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// The trajectory (the last iterate unless `Solved`).
    pub trajectory: Trajectory,
    /// SQP iterations (QP solves) over all attempts.
    pub iterations: usize,
    /// Sampled-check refinements performed in the final attempt.
    pub refinements: usize,
    /// Attempts made (1 + retries used).
    pub attempts: usize,
    /// Largest scaled constraint violation at the knots (fraction of a limit or of the motion).
    pub constraint_violation: f64,
    /// Stationarity residual `‖ρ W² d‖_∞` of the last QP (the proximal term's gradient).
    pub optimality_residual: f64,
    /// The 1 kHz check of the returned trajectory.
    pub check: Check,
    /// Wall time of the whole solve (s).
    pub solve_time: f64,
    /// Wall time spent inside the QP solver (s).
    pub qp_time: f64,
    /// Human-readable reason when not `Solved` (empty otherwise).
    pub message: String,
}

/// A sparse matrix assembled by a fixed sequence of `push` calls: the first assembly records the
/// pattern, later ones only write values (Clarabel keeps its symbolic factorisation).
#[derive(Clone, Debug, Default)]
struct Assembled {
    nrows: usize,
    ncols: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    slot: Vec<usize>,
    cursor: usize,
    csc: Option<CscMatrix<f64>>,
}

impl Assembled {
    fn new(nrows: usize, ncols: usize) -> Self {
        Self {
            nrows,
            ncols,
            ..Default::default()
        }
    }
    fn begin(&mut self) {
        self.cursor = 0;
        match self.csc.as_mut() {
            Some(m) => m.nzval.fill(0.0),
            None => {
                self.rows.clear();
                self.cols.clear();
                self.vals.clear();
            }
        }
    }
    #[inline]
    fn push(&mut self, r: usize, c: usize, v: f64) {
        match self.csc.as_mut() {
            Some(m) => m.nzval[self.slot[self.cursor]] += v,
            None => {
                debug_assert!(r < self.nrows && c < self.ncols);
                self.rows.push(r);
                self.cols.push(c);
                self.vals.push(v);
            }
        }
        self.cursor += 1;
    }
    fn finish(&mut self) {
        if self.csc.is_some() {
            debug_assert_eq!(self.cursor, self.slot.len());
            return;
        }
        let ne = self.rows.len();
        let mut order: Vec<usize> = (0..ne).collect();
        order.sort_unstable_by_key(|&e| (self.cols[e], self.rows[e]));
        let mut colptr = vec![0usize; self.ncols + 1];
        let mut rowval = Vec::with_capacity(ne);
        let mut nzval = Vec::with_capacity(ne);
        self.slot = vec![0; ne];
        let mut last: Option<(usize, usize)> = None;
        for &e in &order {
            let key = (self.cols[e], self.rows[e]);
            if last != Some(key) {
                rowval.push(key.1);
                nzval.push(0.0);
                colptr[key.0 + 1] += 1;
                last = Some(key);
            }
            let s = nzval.len() - 1;
            nzval[s] += self.vals[e];
            self.slot[e] = s;
        }
        for c in 0..self.ncols {
            colptr[c + 1] += colptr[c];
        }
        self.csc = Some(CscMatrix::new(
            self.nrows, self.ncols, colptr, rowval, nzval,
        ));
    }
}

/// Per-thread solver workspace: all buffers, the QP pattern and the Clarabel solver, reused
/// across solves with the same joint count and number of intervals.
pub struct Workspace {
    nv: usize,
    big_n: usize,
    nz: usize,
    m_eq: usize,
    m: usize,
    r_t: usize,
    r_pos: usize,
    r_vel: usize,
    r_jerk: usize,
    r_tau: usize,
    // problem constants of the current query
    q_start: Vec<f64>,
    dq: Vec<f64>,
    qs: f64,
    tref: f64,
    vmax: Vec<f64>,
    tmax: Vec<f64>,
    jmax: Vec<f64>,
    wj: f64,
    // refinement state, (N + 1) * nv
    tau_fac: Vec<f64>,
    vel_fac: Vec<f64>,
    pos_lo: Vec<f64>,
    pos_hi: Vec<f64>,
    // iterates
    z: Vec<f64>,
    z_try: Vec<f64>,
    d: Vec<f64>,
    w2: Vec<f64>,
    // linearisation, (N + 1) * nv and (N + 1) * nv * nv
    tau: Vec<f64>,
    jq: Vec<f64>,
    jqd: Vec<f64>,
    jqdd: Vec<f64>,
    // QP data
    a: Assembled,
    p: Assembled,
    qv: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
    reduced: Reduced,
    qp_iters: usize,
    /// Test hook: solve every QP with both backends at tight tolerances and record the largest
    /// differences per QP: primal (scaled units), multipliers (relative to the largest), QP
    /// objective (relative) and time variable `u` (relative).
    #[cfg(test)]
    cross_check: Option<Vec<[f64; 4]>>,
    qp_tight: bool,
    qp_x: Vec<f64>,
    qp_z: Vec<f64>,
    // scratch of length nv
    s_q: Vec<f64>,
    s_qd: Vec<f64>,
    s_qdd: Vec<f64>,
    s_tau: Vec<f64>,
    // min-jerk shape on the grid, N + 1 (jerk: N)
    shape: [Vec<f64>; 4],
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("nv", &self.nv)
            .field("intervals", &self.big_n)
            .finish()
    }
}

const KINDS: usize = 3;
/// Filter-style acceptance: a step that lowers the objective is taken while the summed scaled
/// violation stays below `max(V/2, FILTER_CAP)`. 1e-3 halved about 40 % of the steps on the
/// IRB 1100 sweep (the torque curvature raises the violation of a full step by a few 1e-3);
/// 0.1 takes them whole and cuts the median from 23 to 15 SQP iterations (measured).
const FILTER_CAP: f64 = 0.1;
/// The QPs switch to the accurate settings once an accepted step changes `u` by less than this
/// (relative). Measured on 200 queries: 1e-4 keeps every duration within 0.005 % of the
/// all-accurate solves (0 — switching only on rejected steps — 0.013 %, 1e-3 0.003 % but
/// 10-20 % slower).
const TIGHT_BELOW_STEP: f64 = 1e-4;
/// Relative change of `u` below which the sampled check runs once before convergence.
const EARLY_CHECK_STEP: f64 = 1e-3;
const RHO_DOWN: f64 = 0.5;
const RHO_UP_BELOW: f64 = 0.4;

impl Workspace {
    /// A workspace for `nv` joints and `settings.intervals` intervals.
    pub fn new(nv: usize, settings: &Settings) -> Self {
        let n = nv;
        let big_n = settings.intervals.max(2);
        let nz = 1 + (big_n + 1) * KINDS * n;
        let m_eq = 6 * n + 2 * n * big_n;
        let r_t = m_eq;
        let r_pos = r_t + 2;
        let r_vel = r_pos + 2 * n * (big_n - 1);
        let r_jerk = r_vel + 2 * n * (big_n - 1);
        let r_tau = r_jerk + 2 * n * big_n;
        let m = r_tau + 2 * n * (big_n - 1);
        let kn = (big_n + 1) * n;
        Self {
            nv,
            big_n,
            nz,
            m_eq,
            m,
            r_t,
            r_pos,
            r_vel,
            r_jerk,
            r_tau,
            q_start: vec![0.0; n],
            dq: vec![0.0; n],
            qs: 1.0,
            tref: 1.0,
            vmax: vec![0.0; n],
            tmax: vec![0.0; n],
            jmax: vec![0.0; n],
            wj: 0.0,
            tau_fac: vec![1.0; kn],
            vel_fac: vec![1.0; kn],
            pos_lo: vec![0.0; kn],
            pos_hi: vec![0.0; kn],
            z: vec![0.0; nz],
            z_try: vec![0.0; nz],
            d: vec![0.0; nz],
            w2: vec![0.0; nz],
            tau: vec![0.0; kn],
            jq: vec![0.0; kn * n],
            jqd: vec![0.0; kn * n],
            jqdd: vec![0.0; kn * n],
            a: Assembled::new(m, nz),
            p: Assembled::new(nz, nz),
            qv: vec![0.0; nz],
            b: vec![0.0; m],
            cones: vec![
                SupportedConeT::ZeroConeT(m_eq),
                SupportedConeT::NonnegativeConeT(m - m_eq),
            ],
            solver: None,
            reduced: Reduced::default(),
            qp_iters: 0,
            #[cfg(test)]
            cross_check: None,
            qp_tight: false,
            qp_x: vec![0.0; nz],
            qp_z: vec![0.0; m],
            s_q: vec![0.0; n],
            s_qd: vec![0.0; n],
            s_qdd: vec![0.0; n],
            s_tau: vec![0.0; n],
            shape: min_jerk_shape(big_n),
        }
    }

    /// Number of QP variables and constraint rows (for diagnostics and benchmarks).
    pub fn qp_size(&self) -> (usize, usize) {
        (self.nz, self.m)
    }

    #[inline]
    fn ix(&self, k: usize, kind: usize, j: usize) -> usize {
        1 + k * KINDS * self.nv + kind * self.nv + j
    }

    /// Solves from the robust initial guess (time-scaled minimum-jerk straight line).
    pub fn solve<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        self.solve_impl(dynamics, q_start, q_goal, None, settings)
    }

    /// Solves warm-started from `guess` (any trajectory from `q_start` to `q_goal`; it is
    /// resampled on this solver's knots). Falls back to the robust guess on retries.
    pub fn solve_from<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        guess: &Trajectory,
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        self.solve_impl(dynamics, q_start, q_goal, Some(guess), settings)
    }

    fn solve_impl<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        guess: Option<&Trajectory>,
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        let started = Instant::now();
        let n = dynamics.nv();
        settings.validate(n)?;
        validate_problem(dynamics, q_start, q_goal)?;
        if n != self.nv || settings.intervals != self.big_n {
            *self = Workspace::new(n, settings);
        }
        let mut total_iter = 0;
        let mut qp_time = 0.0;
        let mut last: Option<Solution> = None;
        for attempt in 0..=settings.retries {
            let g = if attempt == 0 { guess } else { None };
            let mut sol = self.attempt(
                dynamics,
                q_start,
                q_goal,
                g,
                settings,
                attempt,
                &mut qp_time,
            )?;
            total_iter += sol.iterations;
            sol.iterations = total_iter;
            sol.attempts = attempt + 1;
            sol.qp_time = qp_time;
            sol.solve_time = started.elapsed().as_secs_f64();
            let stop = matches!(sol.status, Status::Solved | Status::Infeasible);
            last = Some(sol);
            if stop {
                break;
            }
        }
        Ok(last.expect("at least one attempt"))
    }

    #[allow(clippy::too_many_arguments)]
    fn attempt<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        guess: Option<&Trajectory>,
        settings: &Settings,
        attempt: usize,
        qp_time: &mut f64,
    ) -> Result<Solution, OptimalError> {
        let n = self.nv;
        let big_n = self.big_n;
        let s = settings.torque_scale;
        for j in 0..n {
            self.q_start[j] = q_start[j];
            self.dq[j] = q_goal[j] - q_start[j];
            self.vmax[j] = dynamics.velocity_limit()[j];
            self.tmax[j] = s * dynamics.effort_limit()[j];
            self.jmax[j] = settings.jerk_limit_of(j);
        }
        self.qs = self.dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut report = Solution {
            status: Status::Infeasible,
            trajectory: Trajectory::at_rest(q_start, big_n),
            iterations: 0,
            refinements: 0,
            attempts: 1,
            constraint_violation: 0.0,
            optimality_residual: 0.0,
            check: Check::default(),
            solve_time: 0.0,
            qp_time: 0.0,
            message: String::new(),
        };
        // Static feasibility: the robot must hold itself at the start and the goal.
        for (what, q) in [("start", q_start), ("goal", q_goal)] {
            self.s_qd.fill(0.0);
            self.s_qdd.fill(0.0);
            let (qd, qdd) = (self.s_qd.clone(), self.s_qdd.clone());
            dynamics.inverse_dynamics(q, &qd, &qdd, &mut self.s_tau);
            for j in 0..n {
                if !self.s_tau[j].is_finite() {
                    report.status = Status::NumericalError;
                    report.message =
                        format!("non-finite torque at the {what} (joint index {j}, 0-based)");
                    return Ok(report);
                }
                if self.s_tau[j].abs() > self.tmax[j] {
                    report.message = format!(
                        "holding torque at the {what} exceeds the limit of joint index {j} (0-based): |{:.4}| > {:.4} N·m",
                        self.s_tau[j], self.tmax[j]
                    );
                    return Ok(report);
                }
            }
        }
        if self.qs < 1e-12 {
            report.status = Status::Solved;
            report.check = Check {
                passed: true,
                samples: 1,
                min_position_margin: f64::INFINITY,
                ..Default::default()
            };
            report.trajectory = Trajectory::at_rest(q_start, big_n);
            return Ok(report);
        }
        for k in 0..=big_n {
            for j in 0..n {
                let i = k * n + j;
                self.tau_fac[i] = 1.0;
                self.vel_fac[i] = 1.0;
                self.pos_lo[i] = dynamics.lower()[j] - q_start[j];
                self.pos_hi[i] = dynamics.upper()[j] - q_start[j];
            }
        }
        // Initial point.
        let mut have_guess = false;
        if let Some(g) = guess
            && g.nv == n
            && g.duration > 0.0
            && g.duration.is_finite()
        {
            self.load_guess(g);
            have_guess = true;
        }
        if !have_guess {
            match self.robust_guess(dynamics, 1.5f64.powi(attempt as i32)) {
                Some(()) => {}
                None => {
                    report.message = "no feasible duration for the straight-line motion up to 1e7 times the kinematic bound".into();
                    return Ok(report);
                }
            }
        }
        // z[0] holds the initial duration here; switch to the time variable u = (T_ref / T)².
        self.tref = self.z[0];
        self.z[0] = 1.0;
        self.wj = settings.jerk_penalty / (self.qs * self.qs);
        for i in 0..self.nz {
            self.w2[i] = if i == 0 {
                1.0
            } else {
                1.0 / (self.qs * self.qs)
            };
        }

        self.reduced.forget_warm_start();
        let mut rho = 1e-3 * 10f64.powi(attempt as i32);
        let mut delta = 0.3;
        let mut mu = 1e-3;
        let mut iterations = 0;
        let mut refinements = 0;
        let mut qp_failures = 0;
        let mut opt_res = f64::INFINITY;
        let (mut viol_sum, _) = self.violation(dynamics);
        // Loose QPs until the duration has nearly settled or a step is rejected (qp_settings).
        let mut tight = false;
        loop {
            if iterations >= settings.max_iterations {
                report.status = Status::MaxIterations;
                report.message = format!("no convergence in {iterations} SQP iterations");
                break;
            }
            iterations += 1;
            let u0 = self.z[0];
            self.linearize(dynamics);
            // Trust region on the duration, T ∈ [T0 (1 - δ), 2 T0], as bounds on u = (T_ref/T)².
            let u_lo = u0 / 4.0;
            let u_hi = u0 / ((1.0 - delta) * (1.0 - delta));
            self.assemble(rho, u_lo, u_hi);
            let tq = Instant::now();
            let st = self.solve_qp(tight, settings.qp_solver)?;
            let qp_ms = tq.elapsed().as_secs_f64() * 1e3;
            *qp_time += qp_ms * 1e-3;
            let ok = matches!(st, SolverStatus::Solved | SolverStatus::AlmostSolved)
                && self.qp_x.iter().all(|v| v.is_finite());
            if !ok {
                qp_failures += 1;
                if qp_failures > 3 {
                    report.status = Status::NumericalError;
                    report.message = format!("QP failed ({st:?}) {qp_failures} times");
                    break;
                }
                if tight {
                    rho *= 10.0;
                    delta *= 0.5;
                }
                tight = true;
                continue;
            }
            for i in 0..self.nz {
                self.d[i] = self.qp_x[i] - self.z[i];
            }
            // Penalty parameter of the l1 merit: larger than every multiplier (T trust rows excluded).
            let lam = self
                .qp_z
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != self.r_t && *i != self.r_t + 1)
                .fold(0.0f64, |m, (_, v)| m.max(v.abs()));
            if mu < 1.1 * lam {
                mu = 1.5 * lam;
            }
            let f0 = self.objective(&self.z);
            let phi0 = f0 + mu * viol_sum;
            let dd = self.objective_directional(&self.z);
            let dphi = dd - mu * viol_sum;
            let step_norm =
                (0..self.nz).fold(0.0f64, |m, i| m.max(self.d[i].abs() * self.w2[i].sqrt()));
            opt_res = (0..self.nz).fold(0.0f64, |m, i| m.max((rho * self.w2[i] * self.d[i]).abs()));
            // Backtracking line search on the l1 merit (Armijo).
            let mut alpha = 1.0;
            let mut accepted = false;
            let mut new_viol = viol_sum;
            for _ in 0..10 {
                for i in 0..self.nz {
                    self.z_try[i] = self.z[i] + alpha * self.d[i];
                }
                std::mem::swap(&mut self.z, &mut self.z_try);
                let (v, _) = self.violation(dynamics);
                let f = self.objective(&self.z);
                std::mem::swap(&mut self.z, &mut self.z_try);
                // Armijo on the l1 merit, or a filter-style acceptance: the objective decreases
                // while the violation stays below a small cap (this avoids the Maratos effect that
                // otherwise halves almost every step near the solution).
                let armijo = f + mu * v <= phi0 + 1e-4 * alpha * dphi.min(0.0);
                let filter = f < f0 && v <= (0.5 * viol_sum).max(FILTER_CAP);
                if f.is_finite() && v.is_finite() && (armijo || filter) {
                    accepted = true;
                    new_viol = v;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted && !tight {
                // The loose QP's step may simply be inaccurate: re-solve the same QP accurately
                // before touching the globalisation parameters.
                tight = true;
                continue;
            }
            if accepted {
                std::mem::swap(&mut self.z, &mut self.z_try);
                viol_sum = new_viol;
                if alpha == 1.0 {
                    rho = (rho * RHO_DOWN).max(1e-6);
                    delta = (delta * 1.5).min(0.5);
                } else if alpha < RHO_UP_BELOW {
                    rho = (rho * 3.0).min(1e6);
                }
            } else {
                rho = (rho * 10.0).min(1e6);
                delta = (delta * 0.3).max(1e-3);
            }
            let (_, vmax_row) = self.violation(dynamics);
            report.constraint_violation = vmax_row;
            if settings.verbose {
                let qp_it = self.qp_iters;
                eprintln!(
                    "it {iterations:3} T {:.6} alpha {alpha:.3} acc {accepted} viol {viol_sum:.2e} max {vmax_row:.2e} step {step_norm:.2e} rho {rho:.1e} delta {delta:.2e} mu {mu:.2e} lam {lam:.2e} dphi {dphi:.2e} qp {st:?}/{qp_it} {:.2} ms",
                    self.duration(self.z[0]),
                    qp_ms
                );
            }
            // Converged when the duration has settled and the knots are feasible; the shape of
            // joints without active limits may still drift by a little, which the jerk regulariser
            // bounds and the sampled check below validates.
            let rel_du = (alpha * self.d[0] / self.z[0]).abs();
            if accepted && rel_du < TIGHT_BELOW_STEP {
                tight = true;
            }
            let converged =
                accepted && rel_du <= settings.tol_step && vmax_row <= settings.tol_feasibility;
            let stalled = !accepted
                && (self.d[0] / self.z[0]).abs() <= settings.tol_step
                && vmax_row <= settings.tol_feasibility;
            // Early sampled check: once the duration has nearly settled, tighten the knots next
            // to failing intervals right away instead of after full convergence (the first
            // refinement then overlaps with the last iterations; measured: median 16 -> 14
            // SQP iterations, durations unchanged within 0.01 %). The final check below stays
            // the arbiter.
            if !(converged || stalled)
                && refinements == 0
                && accepted
                && rel_du <= EARLY_CHECK_STEP
                && vmax_row <= settings.tol_feasibility
            {
                let (_, excess) = self.sampled_check(dynamics, settings);
                if excess {
                    refinements += 1;
                    let (v, _) = self.violation(dynamics);
                    viol_sum = v;
                }
                continue;
            }
            if converged || stalled {
                let (check, excess) = self.sampled_check(dynamics, settings);
                report.check = check;
                if report.check.passed {
                    report.status = Status::Solved;
                    break;
                }
                if refinements >= settings.max_refinements {
                    report.status = Status::MaxIterations;
                    report.message = format!(
                        "sampled check still fails after {refinements} refinements (torque {:.4}, velocity {:.4})",
                        report.check.peak_scaled_torque_utilization,
                        report.check.peak_velocity_utilization
                    );
                    break;
                }
                if !excess {
                    report.status = Status::MaxIterations;
                    report.message = "sampled check fails but nothing to tighten".into();
                    break;
                }
                refinements += 1;
                rho = rho.max(1e-4);
                delta = 0.1;
                let (v, _) = self.violation(dynamics);
                viol_sum = v;
            }
        }
        report.iterations = iterations;
        report.refinements = refinements;
        report.optimality_residual = opt_res;
        report.trajectory = self.trajectory(q_goal);
        if report.status != Status::Solved {
            let (check, _) = self.sampled_check_only(dynamics, settings, &report.trajectory);
            report.check = check;
        }
        Ok(report)
    }

    fn load_guess(&mut self, g: &Trajectory) {
        let n = self.nv;
        let big_n = self.big_n;
        let t = g.duration;
        self.z[0] = t;
        let (mut q, mut qd, mut qdd, mut jk) = (
            vec![0.0; g.nv],
            vec![0.0; g.nv],
            vec![0.0; g.nv],
            vec![0.0; g.nv],
        );
        for k in 0..=big_n {
            g.at_time(
                t * k as f64 / big_n as f64,
                &mut q,
                &mut qd,
                &mut qdd,
                &mut jk,
            );
            for j in 0..n {
                let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                self.z[iq] = q[j] - self.q_start[j];
                self.z[iv] = qd[j] * t;
                self.z[ia] = qdd[j] * t * t;
            }
        }
    }

    /// Time-scaled minimum-jerk straight line; the duration grows from the kinematic bound until
    /// every knot torque is at most 95 % of the (scaled) limit. `stretch` multiplies the result.
    fn robust_guess<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        stretch: f64,
    ) -> Option<()> {
        let n = self.nv;
        let big_n = self.big_n;
        let [ps, pv, pa, pj] = &self.shape;
        let pv_max = pv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pj_max = pj.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut t_kin = 1e-9f64;
        for j in 0..n {
            let a = self.dq[j].abs();
            t_kin = t_kin.max(a * pv_max / self.vmax[j]);
            t_kin = t_kin.max((a * pj_max / self.jmax[j]).cbrt());
        }
        for k in 0..=big_n {
            for j in 0..n {
                let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                self.z[iq] = self.dq[j] * ps[k];
                self.z[iv] = self.dq[j] * pv[k];
                self.z[ia] = self.dq[j] * pa[k];
            }
        }
        let mut t = t_kin * 1.02;
        for _ in 0..120 {
            let mut worst = 0.0f64;
            for k in 1..big_n {
                for j in 0..n {
                    self.s_q[j] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                    self.s_qd[j] = self.z[self.ix(k, 1, j)] / t;
                    self.s_qdd[j] = self.z[self.ix(k, 2, j)] / (t * t);
                }
                dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
                for j in 0..n {
                    worst = worst.max(self.s_tau[j].abs() / self.tmax[j]);
                }
            }
            if worst.is_finite() && worst <= 0.95 {
                self.z[0] = t * stretch;
                return Some(());
            }
            t *= 1.15;
        }
        None
    }

    /// Duration (s) for the time variable `u = (T_ref / T)²`.
    #[inline]
    fn duration(&self, u: f64) -> f64 {
        self.tref / u.sqrt()
    }

    fn objective(&self, z: &[f64]) -> f64 {
        let n = self.nv;
        let big_n = self.big_n;
        let inv_sigma = big_n as f64;
        let mut r = 0.0;
        for k in 0..big_n {
            for j in 0..n {
                let da = z[self.ix(k + 1, 2, j)] - z[self.ix(k, 2, j)];
                r += da * da;
            }
        }
        1.0 / z[0].sqrt() + self.wj * inv_sigma * r
    }

    /// `∇f(z) · d`.
    fn objective_directional(&self, z: &[f64]) -> f64 {
        let n = self.nv;
        let big_n = self.big_n;
        let inv_sigma = big_n as f64;
        let mut r = 0.0;
        for k in 0..big_n {
            for j in 0..n {
                let (i1, i0) = (self.ix(k + 1, 2, j), self.ix(k, 2, j));
                r += 2.0 * (z[i1] - z[i0]) * (self.d[i1] - self.d[i0]);
            }
        }
        -0.5 * z[0].powf(-1.5) * self.d[0] + self.wj * inv_sigma * r
    }

    /// Scaled constraint violation of the current `z`: (sum over rows, max over rows).
    fn violation<D: RobotDynamics + ?Sized>(&mut self, dynamics: &mut D) -> (f64, f64) {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let z = &self.z;
        let t = self.tref / z[0].sqrt();
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        let mut add = |v: f64| {
            let v = if v.is_nan() { f64::INFINITY } else { v };
            sum += v;
            max = max.max(v);
        };
        let qs = self.qs;
        let ix = |k: usize, kind: usize, j: usize| 1 + k * KINDS * n + kind * n + j;
        for j in 0..n {
            add(z[ix(0, 0, j)].abs() / qs);
            add(z[ix(0, 1, j)].abs() / qs);
            add(z[ix(0, 2, j)].abs() / qs);
            add((z[ix(big_n, 0, j)] - self.dq[j]).abs() / qs);
            add(z[ix(big_n, 1, j)].abs() / qs);
            add(z[ix(big_n, 2, j)].abs() / qs);
        }
        for k in 0..big_n {
            for j in 0..n {
                let (q0, v0, a0) = (z[ix(k, 0, j)], z[ix(k, 1, j)], z[ix(k, 2, j)]);
                let (q1, v1, a1) = (z[ix(k + 1, 0, j)], z[ix(k + 1, 1, j)], z[ix(k + 1, 2, j)]);
                add((v1 - v0 - sigma * 0.5 * (a0 + a1)).abs() / qs);
                add((q1 - q0 - sigma * v0 - sigma * sigma * (a0 / 3.0 + a1 / 6.0)).abs() / qs);
                let jr = (a1 - a0).abs() - sigma * self.jmax[j] * t * t * t;
                add((jr / (sigma * self.jmax[j] * self.tref.powi(3))).max(0.0));
            }
        }
        for k in 1..big_n {
            for j in 0..n {
                let i = k * n + j;
                let qv = z[ix(k, 0, j)];
                add(((qv - self.pos_hi[i]) / qs).max(0.0));
                add(((self.pos_lo[i] - qv) / qs).max(0.0));
                let vv = z[ix(k, 1, j)].abs() - self.vmax[j] * self.vel_fac[i] * t;
                add((vv / (self.vmax[j] * self.tref)).max(0.0));
            }
        }
        if t.is_nan() || t <= 0.0 {
            return (f64::INFINITY, f64::INFINITY);
        }
        for k in 1..big_n {
            for j in 0..n {
                self.s_q[j] = self.q_start[j] + z[ix(k, 0, j)];
                self.s_qd[j] = z[ix(k, 1, j)] / t;
                self.s_qdd[j] = z[ix(k, 2, j)] / (t * t);
            }
            dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
            for j in 0..n {
                let lim = self.tmax[j] * self.tau_fac[k * n + j];
                add((self.s_tau[j].abs() / lim - 1.0).max(0.0));
            }
        }
        (sum, max)
    }

    fn linearize<D: RobotDynamics + ?Sized>(&mut self, dynamics: &mut D) {
        let n = self.nv;
        let t = self.duration(self.z[0]);
        for k in 1..self.big_n {
            for j in 0..n {
                self.s_q[j] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                self.s_qd[j] = self.z[self.ix(k, 1, j)] / t;
                self.s_qdd[j] = self.z[self.ix(k, 2, j)] / (t * t);
            }
            let nn = n * n;
            dynamics.inverse_dynamics_derivatives(
                &self.s_q,
                &self.s_qd,
                &self.s_qdd,
                &mut self.tau[k * n..(k + 1) * n],
                &mut self.jq[k * nn..(k + 1) * nn],
                &mut self.jqd[k * nn..(k + 1) * nn],
                &mut self.jqdd[k * nn..(k + 1) * nn],
            );
        }
    }

    /// Fills P, q, A, b of the QP around the current `z`. The push sequence does not depend on
    /// the data, so the sparsity pattern is fixed.
    fn assemble(&mut self, rho: f64, t_lo: f64, t_hi: f64) {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let u0 = self.z[0];
        let qs = self.qs;
        let tref = self.tref;
        // ---- P (upper triangle) and q ----
        self.p.begin();
        let pen = 2.0 * self.wj * big_n as f64;
        for c in 0..self.nz {
            // Diagonal: proximal term plus the jerk penalty's diagonal.
            let mut v = rho * self.w2[c];
            if c == 0 {
                // Exact curvature of the objective T/T_ref = u^{-1/2}.
                v += 0.75 * u0.powf(-2.5);
            }
            if c >= 1 {
                let rel = (c - 1) % (KINDS * n);
                let k = (c - 1) / (KINDS * n);
                if rel >= 2 * n {
                    let cnt = if k == 0 || k == big_n { 1.0 } else { 2.0 };
                    v += pen * cnt;
                    if k >= 1 {
                        // Off-diagonal with the same joint's acceleration at knot k - 1 (row < col).
                        let r = c - KINDS * n;
                        self.p.push(r, c, -pen);
                    }
                }
            }
            self.p.push(c, c, v);
        }
        self.p.finish();
        for i in 0..self.nz {
            self.qv[i] = -rho * self.w2[i] * self.z[i];
        }
        // Linear term of the quadratic model of u^{-1/2} about u0.
        self.qv[0] += -0.5 * u0.powf(-1.5) - 0.75 * u0.powf(-2.5) * u0;

        // ---- A, b ----
        self.a.begin();
        let mut row = 0;
        // Boundary conditions (scaled by 1/qs).
        for kind in 0..3 {
            for j in 0..n {
                let c = self.ix(0, kind, j);
                self.a.push(row, c, 1.0 / qs);
                self.b[row] = 0.0;
                row += 1;
            }
        }
        for kind in 0..3 {
            for j in 0..n {
                let c = self.ix(big_n, kind, j);
                self.a.push(row, c, 1.0 / qs);
                self.b[row] = if kind == 0 { self.dq[j] / qs } else { 0.0 };
                row += 1;
            }
        }
        // Exact integration of piecewise-constant jerk in normalised time.
        for k in 0..big_n {
            for j in 0..n {
                let (q0, v0, a0) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                let (q1, v1, a1) = (
                    self.ix(k + 1, 0, j),
                    self.ix(k + 1, 1, j),
                    self.ix(k + 1, 2, j),
                );
                self.a.push(row, v1, 1.0 / qs);
                self.a.push(row, v0, -1.0 / qs);
                self.a.push(row, a0, -0.5 * sigma / qs);
                self.a.push(row, a1, -0.5 * sigma / qs);
                self.b[row] = 0.0;
                row += 1;
                self.a.push(row, q1, 1.0 / qs);
                self.a.push(row, q0, -1.0 / qs);
                self.a.push(row, v0, -sigma / qs);
                self.a.push(row, a0, -sigma * sigma / 3.0 / qs);
                self.a.push(row, a1, -sigma * sigma / 6.0 / qs);
                self.b[row] = 0.0;
                row += 1;
            }
        }
        debug_assert_eq!(row, self.m_eq);
        // Trust region on T.
        self.a.push(row, 0, -1.0);
        self.b[row] = -t_lo;
        row += 1;
        self.a.push(row, 0, 1.0);
        self.b[row] = t_hi;
        row += 1;
        debug_assert_eq!(row, self.r_pos);
        // Position limits at interior knots.
        for k in 1..big_n {
            for j in 0..n {
                let c = self.ix(k, 0, j);
                let i = k * n + j;
                self.a.push(row, c, 1.0 / qs);
                self.b[row] = self.pos_hi[i] / qs;
                row += 1;
                self.a.push(row, c, -1.0 / qs);
                self.b[row] = -self.pos_lo[i] / qs;
                row += 1;
            }
        }
        debug_assert_eq!(row, self.r_vel);
        // Velocity limits |v'| <= vmax T = vmax T_ref u^{-1/2}; the convex right-hand side is
        // replaced by its tangent at u0 (conservative).
        let g0 = u0.powf(-0.5);
        let g1 = -0.5 * u0.powf(-1.5);
        for k in 1..big_n {
            for j in 0..n {
                let c = self.ix(k, 1, j);
                let sc = 1.0 / (self.vmax[j] * tref);
                let vm = self.vmax[j] * self.vel_fac[k * n + j] * tref;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, c, sgn * sc);
                    self.a.push(row, 0, -vm * g1 * sc);
                    self.b[row] = vm * (g0 - g1 * u0) * sc;
                    row += 1;
                }
            }
        }
        debug_assert_eq!(row, self.r_jerk);
        // Jerk limits |Δa'| <= σ jmax T³ = σ jmax T_ref³ u^{-3/2}, convex right-hand side replaced
        // by its tangent at u0 (conservative).
        let h0 = u0.powf(-1.5);
        let h1 = -1.5 * u0.powf(-2.5);
        for k in 0..big_n {
            for j in 0..n {
                let (a0, a1) = (self.ix(k, 2, j), self.ix(k + 1, 2, j));
                let lim = sigma * self.jmax[j] * tref.powi(3);
                let sc = 1.0 / lim;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, a1, sgn * sc);
                    self.a.push(row, a0, -sgn * sc);
                    self.a.push(row, 0, -h1);
                    self.b[row] = h0 - h1 * u0;
                    row += 1;
                }
            }
        }
        debug_assert_eq!(row, self.r_tau);
        // Torque limits, linearised: τ0 + J (z − z0), J by the chain rule through
        // qd = v' √u / T_ref and qdd = a' u / T_ref² (bilinear in u: the main nonlinearity in T is gone).
        let su = u0.sqrt();
        let nn = n * n;
        for k in 1..big_n {
            for i in 0..n {
                let lim = self.tmax[i] * self.tau_fac[k * n + i];
                let sc = 1.0 / lim;
                let mut jz0 = 0.0;
                let mut dt = 0.0;
                for j in 0..n {
                    let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                    let gq = self.jq[k * nn + i + j * n];
                    let gv = self.jqd[k * nn + i + j * n] * su / tref;
                    let ga = self.jqdd[k * nn + i + j * n] * u0 / (tref * tref);
                    dt += self.jqd[k * nn + i + j * n] * self.z[iv] / (2.0 * su * tref)
                        + self.jqdd[k * nn + i + j * n] * self.z[ia] / (tref * tref);
                    jz0 += gq * self.z[iq] + gv * self.z[iv] + ga * self.z[ia];
                }
                jz0 += dt * u0;
                let c0 = self.tau[k * n + i] - jz0;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, 0, sgn * dt * sc);
                    for j in 0..n {
                        let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                        self.a.push(row, iq, sgn * self.jq[k * nn + i + j * n] * sc);
                        self.a
                            .push(row, iv, sgn * self.jqd[k * nn + i + j * n] * su / tref * sc);
                        self.a.push(
                            row,
                            ia,
                            sgn * self.jqdd[k * nn + i + j * n] * u0 / (tref * tref) * sc,
                        );
                    }
                    self.b[row] = 1.0 - sgn * c0 * sc;
                    row += 1;
                }
            }
        }
        debug_assert_eq!(row, self.m);
        self.a.finish();
    }

    /// Solves the assembled QP with `backend`; `tight` selects the accurate interior-point
    /// settings (see [`qp_settings`] and [`structured_tolerances`]). Only the values change
    /// between calls, so Clarabel keeps its symbolic factorisation (switching the accuracy only
    /// replaces the mutable tolerance settings) and the structured solver its reduced pattern.
    fn solve_qp(&mut self, tight: bool, backend: QpSolver) -> Result<SolverStatus, OptimalError> {
        let (Some(p), Some(a)) = (self.p.csc.as_ref(), self.a.csc.as_ref()) else {
            return Err(OptimalError::QpSetup("QP not assembled".into()));
        };
        #[cfg(test)]
        if self.cross_check.is_some() {
            return self.solve_qp_both();
        }
        if backend == QpSolver::Structured {
            let (st, it) = self.reduced.solve(
                self.nv,
                self.big_n,
                self.m_eq,
                p,
                &self.qv,
                a,
                &self.b,
                &self.z,
                &self.dq,
                self.qs,
                &structured_tolerances(tight),
                &mut self.qp_x,
                &mut self.qp_z,
            );
            self.qp_iters = it;
            return Ok(match st {
                QpStatus::Solved => SolverStatus::Solved,
                QpStatus::MaxIterations => SolverStatus::MaxIterations,
                QpStatus::NumericalError => SolverStatus::NumericalError,
            });
        }
        let mut updated = false;
        if let Some(s) = self.solver.as_mut() {
            updated = s.update_data(&p.nzval, &self.qv, &a.nzval, &self.b).is_ok();
            if updated && self.qp_tight != tight {
                s.update_settings(qp_settings(tight))
                    .map_err(|e| OptimalError::QpSetup(e.to_string()))?;
            }
        }
        if !updated {
            let s = DefaultSolver::new(p, &self.qv, a, &self.b, &self.cones, qp_settings(tight))
                .map_err(|e| OptimalError::QpSetup(e.to_string()))?;
            self.solver = Some(s);
        }
        self.qp_tight = tight;
        let s = self.solver.as_mut().expect("solver set");
        s.solve();
        self.qp_iters = s.solution.iterations as usize;
        self.qp_x.copy_from_slice(&s.solution.x);
        self.qp_z.copy_from_slice(&s.solution.z);
        Ok(s.solution.status)
    }

    /// Test hook behind `cross_check`: Clarabel and the structured backend on the same QP,
    /// both at tight tolerances; Clarabel's solution is the one the SQP continues with.
    #[cfg(test)]
    fn solve_qp_both(&mut self) -> Result<SolverStatus, OptimalError> {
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
            self.nv, self.big_n, self.m_eq, p, &self.qv, a, &self.b, &self.z, &self.dq, self.qs,
            &tol, &mut xs, &mut zs,
        );
        let mut set = qp_settings(true);
        set.tol_gap_abs = 1e-10;
        set.tol_gap_rel = 1e-10;
        set.tol_feas = 1e-10;
        set.tol_ktratio = 1e-8;
        let mut cl = DefaultSolver::new(p, &self.qv, a, &self.b, &self.cones, set)
            .map_err(|e| OptimalError::QpSetup(e.to_string()))?;
        cl.solve();
        let st = cl.solution.status;
        if st_s == QpStatus::Solved && matches!(st, SolverStatus::Solved) {
            let dx = (0..self.nz)
                .map(|i| (xs[i] - cl.solution.x[i]).abs() * self.w2[i].sqrt())
                .fold(0.0, f64::max);
            let zmax = cl.solution.z.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let dz = (0..self.m)
                .map(|i| (zs[i] - cl.solution.z[i]).abs())
                .fold(0.0, f64::max)
                / zmax;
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
        Ok(st)
    }

    /// Physical-unit trajectory from the current iterate; the end states are snapped exactly.
    fn trajectory(&self, q_goal: &[f64]) -> Trajectory {
        let n = self.nv;
        let big_n = self.big_n;
        let t = self.duration(self.z[0]);
        let kn = (big_n + 1) * n;
        let (mut q, mut qd, mut qdd) = (vec![0.0; kn], vec![0.0; kn], vec![0.0; kn]);
        let mut jerk = vec![0.0; big_n * n];
        for k in 0..=big_n {
            for j in 0..n {
                let i = k * n + j;
                q[i] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                qd[i] = self.z[self.ix(k, 1, j)] / t;
                qdd[i] = self.z[self.ix(k, 2, j)] / (t * t);
                if k == 0 || k == big_n {
                    q[i] = if k == 0 { self.q_start[j] } else { q_goal[j] };
                    qd[i] = 0.0;
                    qdd[i] = 0.0;
                }
            }
        }
        let h = t / big_n as f64;
        for k in 0..big_n {
            for j in 0..n {
                jerk[k * n + j] = (qdd[(k + 1) * n + j] - qdd[k * n + j]) / h;
            }
        }
        Trajectory {
            duration: t,
            nv: n,
            intervals: big_n,
            q,
            qd,
            qdd,
            jerk,
        }
    }

    /// Samples the current iterate at `check_dt` and at interval midpoints and velocity extrema;
    /// tightens the knot limits next to every failing interval. Returns whether anything was
    /// tightened.
    fn sampled_check<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        settings: &Settings,
    ) -> (Check, bool) {
        let traj = self.trajectory(&self.goal_vec());
        let (check, per) = self.sampled_check_only(dynamics, settings, &traj);
        if check.passed {
            return (check, false);
        }
        let n = self.nv;
        let tol = settings.check_tolerance;
        let mut any = false;
        for (k, row) in per.iter().enumerate() {
            for j in 0..n {
                let (tu, vu, phi, plo) = row[j];
                if tu > tol {
                    for kk in [k, k + 1] {
                        self.tau_fac[kk * n + j] *= (1.0 / tu) * (1.0 - 2e-4);
                    }
                    any = true;
                }
                if vu > tol {
                    for kk in [k, k + 1] {
                        self.vel_fac[kk * n + j] *= (1.0 / vu) * (1.0 - 2e-4);
                    }
                    any = true;
                }
                if phi > 0.0 {
                    for kk in [k, k + 1] {
                        self.pos_hi[kk * n + j] -= 1.5 * phi + 1e-6;
                    }
                    any = true;
                }
                if plo > 0.0 {
                    for kk in [k, k + 1] {
                        self.pos_lo[kk * n + j] += 1.5 * plo + 1e-6;
                    }
                    any = true;
                }
            }
        }
        (check, any)
    }

    fn goal_vec(&self) -> Vec<f64> {
        (0..self.nv).map(|j| self.q_start[j] + self.dq[j]).collect()
    }

    /// The check itself; also returns per interval and joint (scaled torque utilisation,
    /// velocity utilisation, excess over the upper and under the lower position limit).
    #[allow(clippy::type_complexity)]
    fn sampled_check_only<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        settings: &Settings,
        traj: &Trajectory,
    ) -> (Check, Vec<Vec<(f64, f64, f64, f64)>>) {
        let n = self.nv;
        let big_n = self.big_n;
        let t = traj.duration;
        let h = t / big_n as f64;
        let lower = dynamics.lower().to_vec();
        let upper = dynamics.upper().to_vec();
        let effort = dynamics.effort_limit().to_vec();
        let s = settings.torque_scale;
        let mut per = vec![vec![(0.0f64, 0.0f64, 0.0f64, 0.0f64); n]; big_n];
        let mut c = Check {
            min_position_margin: f64::INFINITY,
            ..Default::default()
        };
        let dt = settings.check_dt;
        let mut times: Vec<f64> = Vec::new();
        for k in 0..big_n {
            let (ta, tb) = (k as f64 * h, (k + 1) as f64 * h);
            times.clear();
            times.push(ta);
            times.push(0.5 * (ta + tb));
            times.push(tb);
            let mut i = (ta / dt).ceil() as usize;
            while (i as f64) * dt < tb {
                times.push(i as f64 * dt);
                i += 1;
            }
            for j in 0..n {
                let jk = traj.jerk[k * n + j];
                let a0 = traj.qdd[k * n + j];
                if jk != 0.0 {
                    let tau = -a0 / jk;
                    if tau > 0.0 && tau < h {
                        times.push(ta + tau);
                    }
                }
                c.peak_jerk_utilization = c
                    .peak_jerk_utilization
                    .max(jk.abs() / settings.jerk_limit_of(j));
            }
            for &tt in &times {
                // Evaluate on interval k explicitly (at_time would pick k + 1 at tb).
                let tau = tt - ta;
                for j in 0..n {
                    let i0 = k * n + j;
                    let jk = traj.jerk[i0];
                    self.s_q[j] = traj.q[i0]
                        + tau * (traj.qd[i0] + tau * (traj.qdd[i0] / 2.0 + tau * jk / 6.0));
                    self.s_qd[j] = traj.qd[i0] + tau * (traj.qdd[i0] + tau * jk / 2.0);
                    self.s_qdd[j] = traj.qdd[i0] + tau * jk;
                }
                dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
                c.samples += 1;
                for j in 0..n {
                    let tu = self.s_tau[j].abs() / (s * effort[j]);
                    let tu = if tu.is_nan() { f64::INFINITY } else { tu };
                    let vu = self.s_qd[j].abs() / self.vmax[j];
                    let e = &mut per[k][j];
                    e.0 = e.0.max(tu);
                    e.1 = e.1.max(vu);
                    e.2 = e.2.max(self.s_q[j] - upper[j]);
                    e.3 = e.3.max(lower[j] - self.s_q[j]);
                    if tu * s > c.peak_torque_utilization {
                        c.peak_torque_utilization = tu * s;
                        c.worst_torque_joint = j;
                    }
                    c.peak_scaled_torque_utilization = c.peak_scaled_torque_utilization.max(tu);
                    c.peak_velocity_utilization = c.peak_velocity_utilization.max(vu);
                    c.min_position_margin = c
                        .min_position_margin
                        .min(self.s_q[j] - lower[j])
                        .min(upper[j] - self.s_q[j]);
                }
            }
        }
        let tol = settings.check_tolerance;
        c.passed = c.peak_scaled_torque_utilization <= tol
            && c.peak_velocity_utilization <= tol
            && c.peak_jerk_utilization <= tol
            && c.min_position_margin >= 0.0;
        (c, per)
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
fn qp_settings(tight: bool) -> DefaultSettings<f64> {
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

/// Tolerances of the structured backend, the same as [`qp_settings`] gives Clarabel (one step of
/// iterative refinement on the normal equations where Clarabel refines its KKT solves).
fn structured_tolerances(tight: bool) -> Tolerances {
    let (gap, feas) = if tight { (1e-7, 1e-7) } else { (1e-4, 1e-5) };
    Tolerances {
        gap_abs: gap,
        gap_rel: gap,
        feas,
        max_iter: 100,
        refine: tight,
    }
}

/// The discrete minimum-jerk rest-to-rest shape on `N` intervals of `σ = 1/N`: the jerk sequence
/// of least norm taking `(p, p', p'')` from `(0, 0, 0)` to `(1, 0, 0)` under exact integration.
/// Returns `[p, p', p'', p''']` (knots, knots, knots, intervals).
fn min_jerk_shape(big_n: usize) -> [Vec<f64>; 4] {
    let sigma = 1.0 / big_n as f64;
    // Effect of a unit jerk on interval i on the final (a, v, p).
    let col = |i: usize| {
        let r = 1.0 - (i + 1) as f64 * sigma;
        [
            sigma,
            sigma * sigma / 2.0 + sigma * r,
            sigma.powi(3) / 6.0 + sigma * sigma / 2.0 * r + sigma * r * r / 2.0,
        ]
    };
    let mut g = [[0.0f64; 3]; 3];
    for i in 0..big_n {
        let c = col(i);
        for r in 0..3 {
            for s in 0..3 {
                g[r][s] += c[r] * c[s];
            }
        }
    }
    // Solve g y = e3 by Cramer's rule (3 x 3, well conditioned for N >= 4).
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let dg = det(&g);
    let mut y = [0.0; 3];
    for (c, yc) in y.iter_mut().enumerate() {
        let mut m = g;
        for (r, row) in m.iter_mut().enumerate() {
            row[c] = if r == 2 { 1.0 } else { 0.0 };
        }
        *yc = det(&m) / dg;
    }
    let jerk: Vec<f64> = (0..big_n)
        .map(|i| {
            let c = col(i);
            c[0] * y[0] + c[1] * y[1] + c[2] * y[2]
        })
        .collect();
    let (mut p, mut v, mut a) = (
        vec![0.0; big_n + 1],
        vec![0.0; big_n + 1],
        vec![0.0; big_n + 1],
    );
    for k in 0..big_n {
        let jk = jerk[k];
        p[k + 1] = p[k] + sigma * v[k] + sigma * sigma / 2.0 * a[k] + sigma.powi(3) / 6.0 * jk;
        v[k + 1] = v[k] + sigma * a[k] + sigma * sigma / 2.0 * jk;
        a[k + 1] = a[k] + sigma * jk;
    }
    // Remove the round-off at the end exactly.
    p[big_n] = 1.0;
    v[big_n] = 0.0;
    a[big_n] = 0.0;
    [p, v, a, jerk]
}

/// Input checks shared by every entry point.
pub(crate) fn validate_problem<D: RobotDynamics + ?Sized>(
    dynamics: &D,
    q_start: &[f64],
    q_goal: &[f64],
) -> Result<(), OptimalError> {
    let n = dynamics.nv();
    for (what, v) in [("q_start", q_start), ("q_goal", q_goal)] {
        if v.len() != n {
            return Err(OptimalError::DimensionMismatch {
                what,
                expected: n,
                got: v.len(),
            });
        }
        if let Some((index, value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(OptimalError::NonFinite {
                what,
                index,
                value: *value,
            });
        }
    }
    let (lo, up, vl, el) = (
        dynamics.lower(),
        dynamics.upper(),
        dynamics.velocity_limit(),
        dynamics.effort_limit(),
    );
    for (what, v) in [
        ("lower limit", lo),
        ("upper limit", up),
        ("velocity limit", vl),
        ("effort limit", el),
    ] {
        if v.len() != n {
            return Err(OptimalError::DimensionMismatch {
                what: "model limits",
                expected: n,
                got: v.len(),
            });
        }
        for (joint, x) in v.iter().enumerate() {
            let bad = match what {
                "velocity limit" | "effort limit" => !(x.is_finite() && *x > 0.0),
                _ => x.is_nan(),
            };
            if bad {
                return Err(OptimalError::InvalidModel {
                    joint,
                    what,
                    value: *x,
                });
            }
        }
    }
    for j in 0..n {
        if lo[j] > up[j] {
            return Err(OptimalError::InvalidModel {
                joint: j,
                what: "position range",
                value: lo[j] - up[j],
            });
        }
        for (what, v) in [("q_start", q_start), ("q_goal", q_goal)] {
            if v[j] < lo[j] || v[j] > up[j] {
                return Err(OptimalError::OutsideLimits {
                    what,
                    joint: j,
                    value: v[j],
                    lower: lo[j],
                    upper: up[j],
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanarTwoLink;

    /// Every QP of a real SQP run, solved by both backends at 1e-10: same primal solution and
    /// same multipliers (equality multipliers recovered by the knot recursion included).
    #[test]
    fn structured_qp_matches_clarabel_on_every_sqp_subproblem() {
        for (q_start, q_goal, payload, big_n) in [
            ([0.2, -0.5], [1.4, 0.9], 0.0, 32),
            ([-1.0, 1.2], [0.5, -0.3], 2.0, 12),
            ([0.0, 0.0], [0.05, -0.02], 1.0, 5),
            ([0.3, 0.1], [-0.4, 0.6], 0.5, 4),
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
            let sol = ws.solve(&mut arm, &q_start, &q_goal, &settings).unwrap();
            assert_eq!(sol.status, crate::Status::Solved, "{}", sol.message);
            let diffs = ws.cross_check.take().unwrap();
            let mut worst = [0.0f64; 4];
            for d in &diffs {
                for k in 0..4 {
                    worst[k] = worst[k].max(d[k]);
                }
            }
            eprintln!(
                "N {big_n}: {} QPs, worst differences {worst:?}",
                diffs.len()
            );
            assert!(diffs.len() >= 3, "{} QPs", diffs.len());
            // The QPs are nearly flat along joints without active limits (proximal weight down
            // to 1e-6), so the primal points agree less tightly than objective, time variable
            // and multipliers.
            for (i, d) in diffs.iter().enumerate() {
                assert!(
                    d[0] < 1e-4 && d[1] < 1e-5 && d[2] < 1e-9 && d[3] < 1e-6,
                    "N {big_n}, QP {i}: differences (primal, multipliers, objective, u) {d:?}"
                );
            }
        }
    }

    /// The null-space basis and the particular solution satisfy the QP's equality rows.
    #[test]
    fn reduced_parametrisation_satisfies_the_equalities() {
        let mut arm = PlanarTwoLink::default();
        let settings = Settings {
            intervals: 9,
            ..Settings::default()
        };
        let mut ws = Workspace::new(2, &settings);
        ws.cross_check = Some(Vec::new());
        let sol = ws
            .solve(&mut arm, &[0.1, 0.2], &[0.9, -0.4], &settings)
            .unwrap();
        assert_eq!(sol.status, crate::Status::Solved);
        let a = ws.a.csc.as_ref().unwrap();
        let xp = ws.reduced.particular();
        let mut ax = vec![0.0; ws.m];
        for c in 0..a.n {
            for e in a.colptr[c]..a.colptr[c + 1] {
                ax[a.rowval[e]] += a.nzval[e] * xp[c];
            }
        }
        for r in 0..ws.m_eq {
            assert!(
                (ax[r] - ws.b[r]).abs() < 1e-12,
                "row {r}: {} vs {}",
                ax[r],
                ws.b[r]
            );
        }
        // Each basis column (unit θ) leaves every equality row unchanged.
        for t in 0..ws.reduced.nb() {
            let zc = ws.reduced.basis_column(t);
            let mut az = vec![0.0; ws.m];
            for c in 0..a.n {
                for e in a.colptr[c]..a.colptr[c + 1] {
                    az[a.rowval[e]] += a.nzval[e] * zc[c];
                }
            }
            assert!(
                az[..ws.m_eq].iter().all(|v| v.abs() < 1e-13),
                "column {t} violates an equality"
            );
        }
    }

    #[test]
    fn min_jerk_shape_is_rest_to_rest_and_monotone() {
        for big_n in [4, 7, 32] {
            let [p, v, a, j] = min_jerk_shape(big_n);
            let sigma = 1.0 / big_n as f64;
            // Recompute the end without the snap: must already be there up to round-off.
            let (mut pp, mut vv, mut aa) = (0.0, 0.0, 0.0);
            for jk in &j {
                pp += sigma * vv + sigma * sigma / 2.0 * aa + sigma.powi(3) / 6.0 * jk;
                vv += sigma * aa + sigma * sigma / 2.0 * jk;
                aa += sigma * jk;
            }
            assert!(
                (pp - 1.0).abs() < 1e-10 && vv.abs() < 1e-10 && aa.abs() < 1e-10,
                "{pp} {vv} {aa}"
            );
            assert!(p.windows(2).all(|w| w[1] >= w[0] - 1e-12));
            assert!(v.iter().all(|x| *x >= -1e-12));
            assert_eq!(a.len(), big_n + 1);
        }
    }
}
