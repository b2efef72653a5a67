//! The acceptance of a checked decode, the last stage of every plan that moves (learned or
//! optimal): the joint limits at the samples and between them, the end state, then the samples
//! handed over to the output with what the checks found.

use crate::check::{Between, Check};
use crate::error::PlanError;
use crate::io::{PlanInput, PlanOutput};
use crate::planner::Planner;
use crate::scratch::PlanScratch;

/// How far the first sample of a plan from a moving start may be from the start state
/// (position, velocity and acceleration, each in its own unit).
pub(crate) const START_STATE_TOLERANCE: f64 = 1e-9;

impl Planner {
    /// Accepts the decode in `s.dec` (time scaling `scale`, full check `check`, check between
    /// the samples `between`) as the plan of `input`: a sample or a state between the samples
    /// outside a joint limit (time scaling does not change the path, but the samples move), a
    /// first sample off a moving start's state or an end state off the goal is the error;
    /// otherwise the samples go into `out` ([`Planner::record`]). A learned plan comes here with the states between its samples
    /// already inside the limits ([`Planner::time_scaling`] refuses them first).
    pub(crate) fn accept(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        scale: f64,
        check: Check,
        between: &Between,
    ) -> Result<(), PlanError> {
        if let Some(e) = self
            .position_violation(s)
            .or_else(|| self.between_samples_limit(between))
        {
            return Err(e);
        }
        if !input.starts_at_rest()
            && let Some(e) = self.start_state_error(s, input)
        {
            return Err(e);
        }
        let st = &self.settings;
        let (pe, ve) = self.end_state_error(s, input);
        if pe > st.end_position_tolerance || ve > st.end_velocity_tolerance {
            return Err(PlanError::EndState {
                position_error: pe,
                velocity: ve,
                joint: self.end_state_joint(s, input),
            });
        }
        self.record(s, out, scale, check, (pe, ve));
        Ok(())
    }

    /// The first sample of `s.dec` against the start state of a moving start: position,
    /// velocity and acceleration each within [`START_STATE_TOLERANCE`], the first one off the
    /// error.
    fn start_state_error(&self, s: &PlanScratch, input: &PlanInput) -> Option<PlanError> {
        let d = self.model.dof;
        if s.dec.times.is_empty() {
            return Some(PlanError::StartMismatch {
                what: "position",
                joint: 0,
                value: f64::NAN,
                expected: input.q_start[0],
            });
        }
        let (qd, qdd) = input.start_motion(d);
        let rows = [
            ("position", &s.dec.q, &input.q_start[..]),
            ("velocity", &s.dec.qd, &qd[..]),
            ("acceleration", &s.dec.qdd, &qdd[..]),
        ];
        for (what, got, want) in rows {
            for j in 0..d {
                let (value, expected) = (got[j], want[j]);
                let off = (value - expected).abs();
                if off.is_nan() || off > START_STATE_TOLERANCE {
                    return Some(PlanError::StartMismatch {
                        what,
                        joint: j,
                        value,
                        expected,
                    });
                }
            }
        }
        None
    }

    /// (max_j |q_j(T) - q_goal_j|, max_j |qd_j(T)|) of the samples in `s.dec`.
    fn end_state_error(&self, s: &PlanScratch, input: &PlanInput) -> (f64, f64) {
        let d = self.model.dof;
        let Some(last) = s.dec.times.len().checked_sub(1).map(|k| k * d) else {
            return (f64::INFINITY, f64::INFINITY);
        };
        (0..d).fold((0.0f64, 0.0f64), |(pe, ve), j| {
            (
                pe.max((s.dec.q[last + j] - input.q_goal[j]).abs()),
                ve.max(s.dec.qd[last + j].abs()),
            )
        })
    }

    /// The joint of the largest end-state error (position, then velocity).
    fn end_state_joint(&self, s: &PlanScratch, input: &PlanInput) -> usize {
        let d = self.model.dof;
        let last = s.dec.times.len().saturating_sub(1) * d;
        let err = |j: usize| {
            (s.dec.q[last + j] - input.q_goal[j]).abs() / self.settings.end_position_tolerance
                + s.dec.qd[last + j].abs() / self.settings.end_velocity_tolerance
        };
        (0..d)
            .max_by(|&a, &b| err(a).total_cmp(&err(b)))
            .unwrap_or(0)
    }

    /// Moves the checked samples of `s.dec` into the output (swap: no copy, no allocation).
    fn hand_over(&self, s: &mut PlanScratch, out: &mut PlanOutput) {
        let tr = &mut out.trajectory;
        tr.dof = self.model.dof;
        tr.dt = self.model.dt;
        // `s.dec` no longer holds the checked decode.
        s.rigid_of = None;
        std::mem::swap(&mut tr.times, &mut s.dec.times);
        std::mem::swap(&mut tr.q, &mut s.dec.q);
        std::mem::swap(&mut tr.qd, &mut s.dec.qd);
        std::mem::swap(&mut tr.qdd, &mut s.dec.qdd);
        std::mem::swap(&mut tr.jerk, &mut s.dec.jerk);
    }

    /// Hands the checked samples over and records what the checks found: the time scaling,
    /// (peak torque utilisation, its joint, peak velocity utilisation), (end position error, end
    /// velocity).
    fn record(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        scale: f64,
        (peak, joint, vpeak): Check,
        (pe, ve): (f64, f64),
    ) {
        self.hand_over(s, out);
        out.time_scaling = scale;
        out.time_warp.segments.clear();
        out.time_warp.segments.extend_from_slice(&s.warp.segments);
        out.duration = out.trajectory.duration();
        out.peak_torque_utilization = peak;
        out.peak_torque_joint = joint;
        out.peak_velocity_utilization = vpeak;
        out.end_position_error = pe;
        out.end_velocity = ve;
    }
}
