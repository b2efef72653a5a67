//! The two plans that are not learned: a query whose start is its goal (a motion at rest), and
//! the fallback to the optimal planner for a query the learned model cannot be trusted with.
//!
//! Both are checked exactly like a learned plan: full RNEA with the model's exact friction and
//! the query's whole payload at every output sample, the joint limits along the path, and the
//! end state. The fallback's optimiser verifies its own result with the same exact physics at
//! 1 kHz and the robot's nominal limits; what it returns is kept only when the planner's check
//! passes within the torque margin too.

use crate::check::Between;
use crate::error::PlanError;
use crate::io::{PlanInput, PlanOutput, Source};
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use crate::settings::Fallback;
use tomp_dmp3::DecodeOptions;
use tomp_dynamics::Payload;
use tomp_optimal::{ModelDynamics, StartState, Status, Workspace};

impl Planner {
    /// Whether the refusal `e` of the learned plan goes to the optimal planner: with
    /// [`Fallback::Optimal`], unless the settings make `e` an error of its own (out of range or
    /// novel as errors) or it is not a refusal at all (a bad request, a failed solve).
    pub(crate) fn falls_back(&self, e: &PlanError) -> bool {
        let st = &self.settings;
        let forced = matches!(e, PlanError::OutsideTrainingRange { .. })
            && st.out_of_range_is_error
            || matches!(e, PlanError::Novel { .. }) && st.novelty_is_error;
        st.fallback == Fallback::Optimal && !forced && e.is_refusal()
    }

    /// Start equals goal: one sample at rest, checked (holding still against gravity must be
    /// within the margin too).
    pub(crate) fn plan_at_rest(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let d = self.model.dof;
        let tr = &mut out.trajectory;
        tr.dof = d;
        tr.dt = self.model.dt;
        tr.times.clear();
        tr.times.push(0.0);
        for v in [
            &mut tr.q,
            &mut tr.qd,
            &mut tr.qdd,
            &mut tr.jerk,
            &mut tr.tau,
        ] {
            v.clear();
            v.resize(d, 0.0);
        }
        tr.q.copy_from_slice(&input.q_start);
        let tau = tomp_dynamics::rnea(&s.full, &mut s.data, &tr.q, &tr.qd, &tr.qdd);
        tr.tau.copy_from_slice(tau);
        let (mut peak, mut joint) = (0.0f64, 0usize);
        for j in 0..d {
            let u = tr.tau[j].abs() / self.tau_max[j];
            if u > peak {
                (peak, joint) = (u, j);
            }
        }
        let allowed = 1.0 + self.settings.torque_margin;
        if peak > allowed {
            return Err(PlanError::Infeasible {
                utilization: peak,
                joint,
                scale: 1.0,
                allowed,
                max_scale: self.settings.max_time_scaling,
            });
        }
        out.source = Source::AtRest;
        out.predicted_duration = 0.0;
        out.duration = 0.0;
        out.time_scaling = 1.0;
        out.peak_torque_utilization = peak;
        out.peak_torque_joint = joint;
        out.peak_velocity_utilization = 0.0;
        out.end_position_error = input
            .q_goal
            .iter()
            .zip(&input.q_start)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        out.end_velocity = 0.0;
        out.limit_correction = 0.0;
        out.speed_correction = 0.0;
        out.torque_correction = 0.0;
        Ok(())
    }

    /// Solves the query with the optimal planner (warm-started from the prediction in
    /// `out.primitive` when it has one, cold otherwise or when the warm start fails; a moving
    /// start from its state, `tomp_optimal::Workspace::solve_state`), samples it at the control
    /// rate and checks it like a learned plan.
    pub(crate) fn plan_optimal(
        &self,
        input: &PlanInput,
        payload: &Payload,
        reason: String,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let st = &self.settings;
        let mut boxed = match s.fallback.0.take() {
            Some(b) => b,
            None => {
                let ws = Workspace::new(self.model.dof, &st.fallback_settings);
                Box::new((ModelDynamics::new(self.robot.clone()), ws))
            }
        };
        let (dy, ws) = &mut *boxed;
        let r = self.solve_and_check(dy, ws, input, payload, reason, s, out);
        s.fallback.0 = Some(boxed);
        r
    }

    /// The body of [`Planner::plan_optimal`] with the optimiser's model and workspace.
    #[allow(clippy::too_many_arguments)]
    fn solve_and_check(
        &self,
        dy: &mut ModelDynamics,
        ws: &mut Workspace,
        input: &PlanInput,
        payload: &Payload,
        reason: String,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let d = self.model.dof;
        let st = &self.settings;
        let opt = &st.fallback_settings;
        dy.model.set_payload(payload)?;
        let fail = |status: Status| PlanError::Fallback {
            reason: reason.clone(),
            status: format!("{status:?}"),
        };
        // Warm start: the predicted primitive decoded at the solver's knots.
        let mut sol = None;
        let n = opt.intervals;
        let t_f = out.primitive.duration;
        if out.primitive.weights.data.len() == d * self.model.dmp.n_basis
            && out.primitive.goal == input.q_goal
            && out.primitive.y_init == input.q_start
            && t_f.is_finite()
            && t_f > 0.0
            && n > 0
        {
            let opts = DecodeOptions {
                dt: t_f / n as f64,
                tau: 1.0,
                tail: 0.0,
            };
            s.epoch += 1;
            if self
                .dmp
                .decode_into_with(&out.primitive, &opts, &mut s.dec, &mut s.dec_scratch)
                .is_ok()
                && s.dec.times.len() == n + 1
                && let Some(guess) = tomp_optimal::Trajectory::from_knots(
                    t_f,
                    d,
                    s.dec.q.clone(),
                    s.dec.qd.clone(),
                    s.dec.qdd.clone(),
                )
            {
                sol = ws
                    .solve_from(dy, &input.q_start, &input.q_goal, &guess, opt)
                    .ok()
                    .filter(|r| r.status == Status::Solved);
            }
        }
        let at_rest = input.starts_at_rest();
        let sol = match sol {
            Some(r) => r,
            None => {
                let r = if at_rest {
                    ws.solve(dy, &input.q_start, &input.q_goal, opt)
                } else {
                    let (qd, qdd) = input.start_motion(d);
                    let start = StartState::new(&input.q_start, &qd, &qdd);
                    self.keep_speed_within(dy, &start);
                    let r = ws.solve_state(dy, &start, &input.q_goal, opt);
                    let nominal = &self.robot.velocity_limit;
                    dy.model.velocity_limit.copy_from_slice(nominal);
                    r
                };
                let r = r.map_err(|e| PlanError::Fallback {
                    reason: reason.clone(),
                    status: e.to_string(),
                })?;
                if r.status != Status::Solved {
                    return Err(fail(r.status));
                }
                r
            }
        };
        // Sample at the control rate and check with the exact model; a speed a hair over a limit
        // (the optimiser's own tolerance) is removed by slowing the motion by that factor, unless
        // the start moves (slowing it would change the start state).
        let mut scale = 1.0;
        let (mut peak, mut joint, mut vpeak) = (f64::NAN, 0, f64::NAN);
        let mut between = Between::default();
        for _ in 0..if at_rest { 5 } else { 1 } {
            self.sample_scaled(&sol.trajectory, dy, scale, s);
            (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
            let fine = self.between_samples_check(s);
            if fine.peak > peak {
                (peak, joint) = (fine.peak, fine.joint);
            }
            vpeak = vpeak.max(fine.vpeak);
            between = fine;
            if vpeak <= 1.0 {
                break;
            }
            scale *= vpeak * (1.0 + 1e-6);
        }
        let allowed = 1.0 + st.torque_margin;
        if peak > allowed || vpeak > 1.0 {
            return Err(PlanError::Infeasible {
                utilization: peak,
                joint,
                scale: 1.0,
                allowed,
                max_scale: 1.0,
            });
        }
        s.warp.clear();
        self.accept(input, s, out, scale, (peak, joint, vpeak), &between)?;
        out.source = Source::Optimal;
        out.fallback_reason = Some(reason);
        Ok(())
    }

    /// The velocity limits the optimiser plans a moving start with: each joint's nominal limit
    /// divided by the optimiser's check tolerance (its sampled check lets a speed exceed its
    /// limit by that factor, which a motion from rest sheds by slowing down uniformly, but
    /// slowing a moving start would change its state), raised to the speed the start itself
    /// must reach (its velocity, or its peak braking at the jerk bound while it accelerates
    /// outward) when that is higher, so that the optimiser refuses no start the planner accepted.
    fn keep_speed_within(&self, dy: &mut ModelDynamics, start: &StartState) {
        let opt = &self.settings.fallback_settings;
        for (j, limit) in dy.model.velocity_limit.iter_mut().enumerate() {
            let nominal = self.robot.velocity_limit[j];
            if !(nominal.is_finite() && nominal > 0.0) {
                continue;
            }
            let (v, a) = (start.qd[j], start.qdd[j]);
            let mut reach = v.abs();
            if a != 0.0 && a * v >= 0.0 {
                reach += a * a / (2.0 * opt.jerk_limit_of(j));
            }
            *limit = (nominal / opt.check_tolerance).max(reach).min(nominal);
        }
    }

    /// `traj` slowed by `scale` (>= 1: `t -> scale t`), sampled at the control rate into
    /// `s.dec`: the original is sampled every `dt / scale` and its derivatives divided by
    /// `scale`, `scale^2` and `scale^3`.
    fn sample_scaled(
        &self,
        traj: &tomp_optimal::Trajectory,
        dy: &mut ModelDynamics,
        scale: f64,
        s: &mut PlanScratch,
    ) {
        let smp = traj.sample(dy, self.model.dt / scale);
        s.epoch += 1;
        s.dec.dof = self.model.dof;
        s.dec.times.clear();
        s.dec.times.extend(smp.t.iter().map(|t| t * scale));
        for (dst, src, f) in [
            (&mut s.dec.q, &smp.q, 1.0),
            (&mut s.dec.qd, &smp.qd, scale),
            (&mut s.dec.qdd, &smp.qdd, scale * scale),
            (&mut s.dec.jerk, &smp.jerk, scale * scale * scale),
        ] {
            dst.clear();
            for row in src {
                dst.extend(row.iter().map(|v| v / f));
            }
        }
    }
}
