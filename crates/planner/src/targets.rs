//! Training targets within the limits: the planner's own corrections applied to the DMP³
//! encoding of an optimal motion, at the motion's own duration.
//!
//! An optimal motion rides its torque and speed limits; its encoding by a few Gaussian bases per
//! joint does not follow the bang-bang acceleration exactly, and its torque peaks land above the
//! limits (the IRB 1100's fine ground truth: 0.971 of the limits before, 1.030 median and 1.066
//! p95 after encoding with M = 40, all 36,864 records over). A GP trained on such targets
//! predicts motions over the limits, which every plan then corrects at run time. Correcting the
//! targets once, offline, with the same linearised torque bounds and weight change
//! ([`Planner::correct_target`]), leaves the GP to learn motions of the optimal duration that are
//! within the limits.

use crate::error::PlanError;
use crate::io::PlanOutput;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use serde::{Deserialize, Serialize};
use tomp_dmp3::Primitive;
use tomp_dynamics::Payload;

/// What [`Planner::correct_target`] found and did. Utilisations are peaks of |tau_j| / tau_max_j
/// (full RNEA, exact friction) and |qd_j| / qd_max_j over the samples at the control rate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TargetCorrection {
    /// Peak torque utilisation of the primitive as given.
    pub torque_before: f64,
    /// Peak speed utilisation of the primitive as given.
    pub speed_before: f64,
    /// Peak torque utilisation after the corrections.
    pub torque_after: f64,
    /// Peak speed utilisation after the corrections.
    pub speed_after: f64,
    /// Weight corrections kept (path or speed, then torque passes).
    pub corrections: u32,
}

impl Planner {
    /// Brings `prim` (a motion at tau = 1: start, goal, weights and duration) within the joint
    /// and speed limits and toward `goal` peak torque utilisation at its own duration, with
    /// `payload` in the tool frame: the path and speed correction of [`Planner::plan_into`]
    /// when the decode leaves a joint or speed limit, then up to `passes` torque corrections
    /// (each kept only if it lowers the peak). The duration and the end state are kept; no
    /// time scaling (aiming each pass at `goal` itself brought more targets within than
    /// aiming at most 10 % under the peak before it: 20 against 13 of 21 stand-in motions run
    /// 25 % faster, in four passes). For training targets (`tomp_pipeline`'s `TrainSettings::targets`):
    /// `s` and `out` come from [`Planner::scratch`] and [`Planner::output`] and are
    /// overwritten. A primitive the corrections cannot bring within the limits comes back as
    /// close as they got (see the returned utilisations); an error means it was not changed.
    pub fn correct_target(
        &self,
        prim: &mut Primitive,
        payload: &Payload,
        goal: f64,
        passes: usize,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<TargetCorrection, PlanError> {
        if !(goal > 0.0 && goal.is_finite()) {
            return Err(PlanError::Setting {
                name: "goal",
                reason: format!("must be finite and > 0, got {goal}"),
            });
        }
        s.full.set_payload(payload)?;
        s.rigid.set_payload(payload)?;
        s.warp.clear();
        s.still.fill(false);
        std::mem::swap(&mut out.primitive, prim);
        let r = self.correct_in_output(goal, passes, s, out);
        std::mem::swap(&mut out.primitive, prim);
        r
    }

    /// [`Planner::correct_target`] of the primitive in `out`.
    fn correct_in_output(
        &self,
        goal: f64,
        passes: usize,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<TargetCorrection, PlanError> {
        let mut c = TargetCorrection::default();
        let backup = out.primitive.weights.data.clone();
        self.decode(&out.primitive, 1.0, s)?;
        let (mut peak, _, mut vpeak) = self.full_check(s, &mut out.trajectory.tau);
        (c.torque_before, c.speed_before) = (peak, vpeak);
        if self.position_violation(s).is_some() || vpeak > 1.0 {
            match self.path_correction(s, out, vpeak > 1.0) {
                Ok(_) => {
                    c.corrections += 1;
                    (peak, _, vpeak) = self.full_check(s, &mut out.trajectory.tau);
                }
                Err(_) => {
                    // Left a joint limit after all: the target as it was.
                    out.primitive.weights.data.copy_from_slice(&backup);
                    self.decode(&out.primitive, 1.0, s)?;
                    (peak, _, vpeak) = self.full_check(s, &mut out.trajectory.tau);
                }
            }
        }
        for _ in 0..passes {
            if peak <= goal {
                break;
            }
            let Some(check) = self.torque_pass(s, out, goal, (peak, vpeak))? else {
                break;
            };
            c.corrections += 1;
            (peak, _, vpeak) = check;
        }
        (c.torque_after, c.speed_after) = (peak, vpeak);
        Ok(c)
    }
}
