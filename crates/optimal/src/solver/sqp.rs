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
        let coulomb = dynamics.coulomb();
        for j in 0..n {
            self.coulomb[j] = coulomb.get(j).copied().unwrap_or(0.0).max(0.0);
        }
        self.fric_eps = settings.friction_window;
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
                friction: dynamics.friction_model(),
                rate_hz: 1.0 / settings.check_dt,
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
        let (mut last_du, mut flips) = (0.0f64, 0usize);
        let (mut best_phi, mut stall) = (f64::INFINITY, 0usize);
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
            let ok = matches!(st, QpOutcome::Solved | QpOutcome::AlmostSolved)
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
                best_phi = f64::INFINITY;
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
            let mut new_max = 0.0;
            for _ in 0..10 {
                for i in 0..self.nz {
                    self.z_try[i] = self.z[i] + alpha * self.d[i];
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
            if !accepted && !tight {
                // The loose QP's step may simply be inaccurate: re-solve the same QP accurately
                // before touching the globalisation parameters.
                tight = true;
                continue;
            }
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
                flips = if du * last_du < 0.0 && du.abs() < EARLY_CHECK_STEP {
                    flips + 1
                } else {
                    0
                };
                last_du = du;
                let poor_model = du.abs() < EARLY_CHECK_STEP
                    && ((new_viol > MODEL_FIT * viol_sum && new_max > settings.tol_feasibility)
                        || flips >= 2);
                if poor_model {
                    flips = 0;
                }
                // Progress on the merit over a window: a cycle of accepted steps (the filter
                // takes some, Armijo the others) never beats its own best merit, so after
                // STALL_WINDOW iterations without a new best the step is damped as well.
                let phi = self.objective(&self.z) + mu * new_viol;
                if phi < best_phi - 1e-9 * best_phi.abs().max(1.0) {
                    best_phi = phi;
                    stall = 0;
                } else {
                    stall += 1;
                }
                let poor_model = poor_model || stall >= STALL_WINDOW;
                if stall >= STALL_WINDOW {
                    stall = 0;
                }
                viol_sum = new_viol;
                if poor_model {
                    rho = (rho * RHO_UP_POOR).min(1e6);
                } else if alpha == 1.0 {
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
