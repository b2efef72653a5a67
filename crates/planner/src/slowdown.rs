//! Local slow-down: where a decoded plan is over a torque or speed limit at some samples, stretch
//! the time there only ([`tomp_dmp3::TimeWarp`]) instead of the whole motion.
//!
//! A time-optimal motion is torque-limited in its speed-up and slow-down and often speed-limited
//! in between; a predicted torque peak in one phase would cost a uniform slow-down of all of them.
//! Each pass takes the exact torque split of the current decode ([`crate::scaling`]), finds for
//! every sample the slow-down factor that sample needs on its own, groups the samples that need
//! one into clusters (in normalised time), and adds a plateau of that stretch over each cluster
//! with smooth ramps of [`crate::PlanSettings::slowdown_ramp`] seconds. The ramps change the
//! acceleration (\(e'\ddot s\)), so the warped motion is decoded and checked with full RNEA
//! again; what is still over after [`SLOWDOWN_PASSES`] passes is left to the uniform scaling,
//! applied on top of the warp (the two together within `max_time_scaling`).

use crate::check::Check;
use crate::error::PlanError;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use crate::tuning::{MAX_CLUSTERS, SLOWDOWN_PASSES};
use tomp_dmp3::{Primitive, WarpSegment};

/// The local slow-down aims this far (utilisation) under the allowed peak.
const SLOWDOWN_GUARD: f64 = 0.005;

impl Planner {
    /// Warps the decode in `s.dec` (of `prim` at time scaling 1, whose full check is `check`)
    /// until its torque is within
    /// `allowed` and its speed within the limits, at most [`SLOWDOWN_PASSES`] passes. Returns
    /// the full check `(peak, joint, vpeak)` of the decode it leaves in `s.dec` (warped by
    /// `s.warp`, which the uniform scaling then keeps).
    pub(crate) fn local_slowdown(
        &self,
        s: &mut PlanScratch,
        prim: &Primitive,
        allowed: f64,
        tau: &mut Vec<f64>,
        mut check: Check,
    ) -> Result<Check, PlanError> {
        let st = &self.settings;
        let theta = prim.duration;
        let ramp = (st.slowdown_ramp / theta).max(1e-3);
        let target = allowed - SLOWDOWN_GUARD;
        for _ in 0..SLOWDOWN_PASSES {
            s.compute_split();
            // New segments wait in `s.pending`: the phases of this pass are those of the warp the
            // decode was made with.
            s.pending.clear();
            // Current cluster: (plateau start, plateau end, extra stretch) in normalised time.
            let mut cluster: Option<(f64, f64, f64)> = None;
            let mut phase = 0.0;
            let mut clusters = 0usize;
            for k in 0..s.split.len() {
                let need = s.split.min_scale_at(
                    k,
                    &s.full,
                    &self.tau_max,
                    &self.qd_max,
                    target,
                    st.max_time_scaling,
                    st.scaling_tolerance,
                );
                let Some(need) = need else {
                    // No slow-down of this sample alone is enough: the uniform scaling decides.
                    return Ok(check);
                };
                if need <= 1.0 {
                    continue;
                }
                phase = s.warp.phase_at(s.dec.times[k] / theta, phase);
                let extra = (need - 1.0) * s.warp.stretch(phase).0;
                cluster = match cluster {
                    Some((a, b, h)) if phase - b <= ramp => Some((a, phase, h.max(extra))),
                    Some(c) => {
                        clusters += 1;
                        if clusters > MAX_CLUSTERS {
                            return Ok(check);
                        }
                        push(&mut s.pending, c, ramp);
                        Some((phase, phase, extra))
                    }
                    None => Some((phase, phase, extra)),
                };
            }
            let Some(c) = cluster else {
                break;
            };
            push(&mut s.pending, c, ramp);
            s.warp.segments.extend_from_slice(&s.pending);
            if s.warp.total() > st.max_time_scaling {
                // Past the bound on the whole slow-down: undo this pass.
                let keep = s.warp.segments.len() - s.pending.len();
                s.warp.segments.truncate(keep);
                self.decode(prim, 1.0, s)?;
                return Ok(self.full_check(s, tau));
            }
            self.decode(prim, 1.0, s)?;
            check = self.full_check(s, tau);
            if check.0 <= allowed && check.2 <= 1.0 {
                break;
            }
        }
        Ok(check)
    }
}

fn push(segments: &mut Vec<WarpSegment>, (start, end, height): (f64, f64, f64), ramp: f64) {
    segments.push(WarpSegment {
        start,
        end,
        ramp,
        height,
    });
}
