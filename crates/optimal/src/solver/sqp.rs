//! One SQP attempt: the loop of QP solves, the ℓ1-merit / filter line search, the adaptive
//! proximal weight and trust region, convergence and the sampled-check refinements.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

use super::qp::QpOutcome;
use super::{Check, Solution, Status, Workspace};
use crate::{OptimalError, RobotDynamics, Settings, Trajectory};
use std::time::Instant;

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
/// A settled step whose violation exceeds this fraction of the previous one counts as a poor
/// model fit, and multiplies the proximal weight by `RHO_UP_POOR`.
const MODEL_FIT: f64 = 0.5;
const RHO_UP_POOR: f64 = 4.0;
/// Accepted steps without a new best merit after which the step is damped.
const STALL_WINDOW: usize = 15;
const RHO_UP_BELOW: f64 = 0.4;

/// The globalisation and bookkeeping state of one attempt's SQP loop.
struct LoopState {
    /// Proximal weight.
    rho: f64,
    /// Trust-region size on the duration.
    delta: f64,
    /// Penalty parameter of the ℓ1 merit.
    mu: f64,
    iterations: usize,
    refinements: usize,
    qp_failures: usize,
    opt_res: f64,
    /// Summed scaled violation of the current iterate.
    viol_sum: f64,
    /// Loose QPs until the duration has nearly settled or a step is rejected (qp_settings).
    tight: bool,
    last_du: f64,
    flips: usize,
    best_phi: f64,
    stall: usize,
}

/// What the QP of one iteration gave.
enum QpStep {
    /// A finite solution, with the QP's outcome and its wall time (ms).
    Solved(QpOutcome, f64),
    /// Failed; solve again (accurately, and once tight with a damped step).
    Retry,
    /// Failed too often.
    GiveUp(QpOutcome),
}

/// The local model of one step: the merit's value and slope along `d`.
struct StepModel {
    /// The largest multiplier (the merit penalty's lower bound).
    lam: f64,
    f0: f64,
    phi0: f64,
    dphi: f64,
    step_norm: f64,
}

/// The line search's outcome.
struct Search {
    alpha: f64,
    accepted: bool,
    new_viol: f64,
    new_max: f64,
}

impl Workspace {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn attempt<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        guess: Option<&Trajectory>,
        settings: &Settings,
        attempt: usize,
        qp_time: &mut f64,
    ) -> Result<Solution, OptimalError> {
        let big_n = self.big_n;
        self.load_limits(dynamics, q_start, q_goal, settings);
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
        if !self.holds_statically(dynamics, q_start, q_goal, &mut report) {
            return Ok(report);
        }
        if self.moving && !self.start_torque_ok(dynamics, settings.check_tolerance, &mut report) {
            return Ok(report);
        }
        if !self.moving && self.qs < 1e-12 {
            report.status = Status::Solved;
            report.check = Check {
                passed: true,
                samples: 1,
                min_position_margin: f64::INFINITY,
                friction: dynamics.friction_model(),
                rate_hz: 1.0 / settings.check_dt,
                ..Default::default()
            };
            report.trajectory = Trajectory::at_rest(q_start, big_n);
            return Ok(report);
        }
        if !self.initial_point(dynamics, q_start, guess, settings, attempt) {
            report.message = "no feasible duration for the straight-line motion up to 1e7 times the kinematic bound".into();
            return Ok(report);
        }

        self.reduced.forget_warm_start();
        let mut state = LoopState {
            rho: 1e-3 * 10f64.powi(attempt as i32),
            delta: 0.3,
            mu: 1e-3,
            iterations: 0,
            refinements: 0,
            qp_failures: 0,
            opt_res: f64::INFINITY,
            viol_sum: self.violation(dynamics).0,
            tight: false,
            last_du: 0.0,
            flips: 0,
            best_phi: f64::INFINITY,
            stall: 0,
        };
        loop {
            if state.iterations >= settings.max_iterations {
                report.status = Status::MaxIterations;
                report.message = format!("no convergence in {} SQP iterations", state.iterations);
                break;
            }
            state.iterations += 1;
            let (st, qp_ms) = match self.qp_step(dynamics, settings, &mut state, qp_time)? {
                QpStep::Solved(st, qp_ms) => (st, qp_ms),
                QpStep::Retry => continue,
                QpStep::GiveUp(st) => {
                    report.status = Status::NumericalError;
                    report.message = format!("QP failed ({st:?}) {} times", state.qp_failures);
                    break;
                }
            };
            let model = self.step_model(&mut state);
            let search = self.line_search(dynamics, &model, state.mu, state.viol_sum);
            if !search.accepted && !state.tight {
                // The loose QP's step may simply be inaccurate: re-solve the same QP accurately
                // before touching the globalisation parameters.
                state.tight = true;
                continue;
            }
            self.adapt(settings, &mut state, &search);
            let (alpha, accepted) = (search.alpha, search.accepted);
            let (_, vmax_row) = self.violation(dynamics);
            report.constraint_violation = vmax_row;
            if settings.verbose {
                let qp_it = self.qp_iters;
                let LoopState {
                    iterations,
                    viol_sum,
                    rho,
                    delta,
                    mu,
                    ..
                } = state;
                let StepModel {
                    lam,
                    dphi,
                    step_norm,
                    ..
                } = model;
                eprintln!(
                    "it {iterations:3} T {:.6} alpha {alpha:.3} acc {accepted} viol {viol_sum:.2e} max {vmax_row:.2e} step {step_norm:.2e} rho {rho:.1e} delta {delta:.2e} mu {mu:.2e} lam {lam:.2e} dphi {dphi:.2e} qp {st:?}/{qp_it} {:.2} ms",
                    self.duration(self.z[0]),
                    qp_ms
                );
            }
            if self.converge_or_refine(
                dynamics,
                settings,
                &mut state,
                &search,
                vmax_row,
                &mut report,
            ) {
                break;
            }
        }
        report.iterations = state.iterations;
        report.refinements = state.refinements;
        report.optimality_residual = state.opt_res;
        report.trajectory = self.trajectory(q_goal);
        if report.status != Status::Solved {
            let (check, _) = self.sampled_check_only(dynamics, settings, &report.trajectory);
            report.check = check;
        }
        Ok(report)
    }

    /// The motion, the limits and the friction data of this query, in the workspace.
    fn load_limits<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        settings: &Settings,
    ) {
        let n = self.nv;
        let s = settings.torque_scale;
        for j in 0..n {
            self.q_start[j] = q_start[j];
            self.dq[j] = q_goal[j] - q_start[j];
            self.vmax[j] = dynamics.velocity_limit()[j];
            self.tmax[j] = s * dynamics.effort_limit()[j];
            self.jmax[j] = settings.jerk_limit_of(j);
        }
        self.qs = if self.moving {
            self.moving_scale()
        } else {
            self.dq.iter().fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let coulomb = dynamics.coulomb();
        for j in 0..n {
            self.coulomb[j] = coulomb.get(j).copied().unwrap_or(0.0).max(0.0);
        }
        self.fric_eps = settings.friction_window;
    }

    /// Static feasibility: the robot must hold itself at the start and the goal. False (with
    /// the reason in `report`) when it cannot.
    fn holds_statically<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        report: &mut Solution,
    ) -> bool {
        let n = self.nv;
        for (what, q) in [("start", q_start), ("goal", q_goal)] {
            if self.moving && what == "start" {
                // A start in motion is checked in its own state (start_torque_ok).
                continue;
            }
            self.s_qd.fill(0.0);
            self.s_qdd.fill(0.0);
            let (qd, qdd) = (self.s_qd.clone(), self.s_qdd.clone());
            dynamics.inverse_dynamics(q, &qd, &qdd, &mut self.s_tau);
            for j in 0..n {
                if !self.s_tau[j].is_finite() {
                    report.status = Status::NumericalError;
                    report.message =
                        format!("non-finite torque at the {what} (joint index {j}, 0-based)");
                    return false;
                }
                if self.s_tau[j].abs() > self.tmax[j] {
                    report.message = format!(
                        "holding torque at the {what} exceeds the limit of joint index {j} (0-based): |{:.4}| > {:.4} N·m",
                        self.s_tau[j], self.tmax[j]
                    );
                    return false;
                }
            }
        }
        true
    }

    /// Limit factors and position bounds, the initial point (the guess or the robust
    /// straight line), the time variable and the objective's weights. False when no feasible
    /// starting duration exists.
    fn initial_point<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        guess: Option<&Trajectory>,
        settings: &Settings,
        attempt: usize,
    ) -> bool {
        let n = self.nv;
        let big_n = self.big_n;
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
            && g.dof == n
            && g.duration > 0.0
            && g.duration.is_finite()
        {
            self.load_guess(g);
            have_guess = true;
        }
        if !have_guess {
            match self.robust_guess(dynamics, 1.5f64.powi(attempt as i32)) {
                Some(()) => {}
                None => return false,
            }
        }
        // z[0] holds the initial duration here; switch to the time variable u = (T_ref / T)².
        self.tref = self.z[0];
        self.z[0] = 1.0;
        // The regulariser is w ∫ (jerk_j / J_j)² ds at the reference duration: jerk in units of its
        // bound, so that its share of the objective does not depend on the motion's size or speed.
        let t6 = self.tref.powi(6);
        for j in 0..n {
            self.wj[j] = settings.jerk_penalty / (t6 * self.jmax[j] * self.jmax[j]);
        }
        for i in 0..self.nz {
            self.w2[i] = if i == 0 {
                1.0
            } else {
                1.0 / (self.qs * self.qs)
            };
        }
        true
    }

    /// Linearises and assembles the QP about the current iterate and solves it.
    fn qp_step<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        settings: &Settings,
        state: &mut LoopState,
        qp_time: &mut f64,
    ) -> Result<QpStep, OptimalError> {
        let u0 = self.z[0];
        self.linearize(dynamics);
        // Trust region on the duration, T ∈ [T0 (1 - δ), 2 T0], as bounds on u = (T_ref/T)².
        let delta = state.delta;
        let u_lo = u0 / 4.0;
        let u_hi = u0 / ((1.0 - delta) * (1.0 - delta));
        self.assemble(state.rho, u_lo, u_hi);
        let tq = Instant::now();
        let st = self.solve_qp(state.tight, settings.qp_solver)?;
        let qp_ms = tq.elapsed().as_secs_f64() * 1e3;
        *qp_time += qp_ms * 1e-3;
        let ok = matches!(st, QpOutcome::Solved | QpOutcome::AlmostSolved)
            && self.qp_x.iter().all(|v| v.is_finite());
        if !ok {
            state.qp_failures += 1;
            if state.qp_failures > 3 {
                return Ok(QpStep::GiveUp(st));
            }
            if state.tight {
                state.rho *= 10.0;
                state.delta *= 0.5;
            }
            state.tight = true;
            return Ok(QpStep::Retry);
        }
        Ok(QpStep::Solved(st, qp_ms))
    }

    /// The step `d` to the QP's solution, the merit penalty raised above the multipliers, and
    /// the merit's value and slope along `d`.
    fn step_model(&mut self, state: &mut LoopState) -> StepModel {
        let rho = state.rho;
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
        if state.mu < 1.1 * lam {
            state.mu = 1.5 * lam;
            state.best_phi = f64::INFINITY;
        }
        let mu = state.mu;
        let viol_sum = state.viol_sum;
        let f0 = self.objective(&self.z);
        let phi0 = f0 + mu * viol_sum;
        let dd = self.objective_directional(&self.z);
        let dphi = dd - mu * viol_sum;
        let step_norm =
            (0..self.nz).fold(0.0f64, |m, i| m.max(self.d[i].abs() * self.w2[i].sqrt()));
        state.opt_res =
            (0..self.nz).fold(0.0f64, |m, i| m.max((rho * self.w2[i] * self.d[i]).abs()));
        StepModel {
            lam,
            f0,
            phi0,
            dphi,
            step_norm,
        }
    }

    /// Backtracking line search on the l1 merit (Armijo) with the filter-style acceptance; an
    /// accepted trial point is left in `z_try`.
    fn line_search<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        model: &StepModel,
        mu: f64,
        viol_sum: f64,
    ) -> Search {
        let StepModel { f0, phi0, dphi, .. } = *model;
        let mut alpha = 1.0;
        let mut accepted = false;
        let mut new_viol = viol_sum;
        let mut new_max = 0.0;
        for _ in 0..10 {
            for i in 0..self.nz {
                self.z_try[i] = self.z[i] + alpha * self.d[i];
            }
            if self.moving {
                self.snap_start_rows();
            }
            std::mem::swap(&mut self.z, &mut self.z_try);
            let (v, vm) = self.violation(dynamics);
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
                new_max = vm;
                break;
            }
            alpha *= 0.5;
        }
        Search {
            alpha,
            accepted,
            new_viol,
            new_max,
        }
    }

    /// Takes an accepted step (from `z_try`) and adapts the proximal weight and the trust
    /// region to how the line search went.
    fn adapt(&mut self, settings: &Settings, state: &mut LoopState, search: &Search) {
        let Search {
            alpha,
            accepted,
            new_viol,
            new_max,
        } = *search;
        if accepted {
            std::mem::swap(&mut self.z, &mut self.z_try);
            // The QP promised a feasible point; once the duration has nearly settled, a full
            // step that does not at least halve the violation shows that the linear model is
            // poor at this step length (constraint curvature the QP does not see, for example
            // the Coulomb bound's window). Damping instead of relaxing the proximal term then
            // breaks the 2- and 4-cycles such steps otherwise fall into.
            let du = alpha * self.d[0] / self.z[0];
            // Two settled steps of `u` in a row that reverse the previous one: the iterates
            // oscillate about the solution (the same cause), so damp as well.
            state.flips = if du * state.last_du < 0.0 && du.abs() < EARLY_CHECK_STEP {
                state.flips + 1
            } else {
                0
            };
            state.last_du = du;
            let poor_model = du.abs() < EARLY_CHECK_STEP
                && ((new_viol > MODEL_FIT * state.viol_sum && new_max > settings.tol_feasibility)
                    || state.flips >= 2);
            if poor_model {
                state.flips = 0;
            }
            // Progress on the merit over a window: a cycle of accepted steps (the filter
            // takes some, Armijo the others) never beats its own best merit, so after
            // STALL_WINDOW iterations without a new best the step is damped as well.
            let phi = self.objective(&self.z) + state.mu * new_viol;
            if phi < state.best_phi - 1e-9 * state.best_phi.abs().max(1.0) {
                state.best_phi = phi;
                state.stall = 0;
            } else {
                state.stall += 1;
            }
            let poor_model = poor_model || state.stall >= STALL_WINDOW;
            if state.stall >= STALL_WINDOW {
                state.stall = 0;
            }
            state.viol_sum = new_viol;
            if poor_model {
                state.rho = (state.rho * RHO_UP_POOR).min(1e6);
            } else if alpha == 1.0 {
                state.rho = (state.rho * RHO_DOWN).max(1e-6);
                state.delta = (state.delta * 1.5).min(0.5);
            } else if alpha < RHO_UP_BELOW {
                state.rho = (state.rho * 3.0).min(1e6);
            }
        } else {
            state.rho = (state.rho * 10.0).min(1e6);
            state.delta = (state.delta * 0.3).max(1e-3);
        }
    }

    /// The convergence test and the sampled-check refinements after an iteration; true when
    /// the attempt ends (with the outcome in `report`).
    fn converge_or_refine<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        settings: &Settings,
        state: &mut LoopState,
        search: &Search,
        vmax_row: f64,
        report: &mut Solution,
    ) -> bool {
        let (alpha, accepted) = (search.alpha, search.accepted);
        // Converged when the duration has settled and the knots are feasible; the shape of
        // joints without active limits may still drift by a little, which the jerk regulariser
        // bounds and the sampled check below validates.
        let rel_du = (alpha * self.d[0] / self.z[0]).abs();
        if accepted && rel_du < TIGHT_BELOW_STEP {
            state.tight = true;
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
            && state.refinements == 0
            && accepted
            && rel_du <= EARLY_CHECK_STEP
            && vmax_row <= settings.tol_feasibility
        {
            let (_, excess) = self.sampled_check(dynamics, settings);
            if excess {
                state.refinements += 1;
                let (v, _) = self.violation(dynamics);
                state.viol_sum = v;
            }
            return false;
        }
        if converged || stalled {
            let (check, excess) = self.sampled_check(dynamics, settings);
            report.check = check;
            if report.check.passed {
                report.status = Status::Solved;
                return true;
            }
            if state.refinements >= settings.max_refinements {
                report.status = Status::MaxIterations;
                report.message = format!(
                    "sampled check still fails after {} refinements (torque {:.4}, velocity {:.4})",
                    state.refinements,
                    report.check.peak_scaled_torque_utilization,
                    report.check.peak_velocity_utilization
                );
                return true;
            }
            if !excess {
                report.status = Status::MaxIterations;
                report.message = "sampled check fails but nothing to tighten".into();
                return true;
            }
            state.refinements += 1;
            state.rho = state.rho.max(1e-4);
            state.delta = 0.1;
            let (v, _) = self.violation(dynamics);
            state.viol_sum = v;
        }
        false
    }

    pub(super) fn objective(&self, z: &[f64]) -> f64 {
        let n = self.nv;
        let big_n = self.big_n;
        let inv_sigma = big_n as f64;
        let mut r = 0.0;
        for k in 0..big_n {
            for j in 0..n {
                let da = z[self.ix(k + 1, 2, j)] - z[self.ix(k, 2, j)];
                r += self.wj[j] * da * da;
            }
        }
        1.0 / z[0].sqrt() + inv_sigma * r
    }

    /// `∇f(z) · d`.
    pub(super) fn objective_directional(&self, z: &[f64]) -> f64 {
        let n = self.nv;
        let big_n = self.big_n;
        let inv_sigma = big_n as f64;
        let mut r = 0.0;
        for k in 0..big_n {
            for j in 0..n {
                let (i1, i0) = (self.ix(k + 1, 2, j), self.ix(k, 2, j));
                r += 2.0 * self.wj[j] * (z[i1] - z[i0]) * (self.d[i1] - self.d[i0]);
            }
        }
        -0.5 * z[0].powf(-1.5) * self.d[0] + inv_sigma * r
    }
}
