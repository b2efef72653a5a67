//! Local slow-down: where a decoded plan is over a torque or speed limit at some samples, stretch
//! the time there only ([`tomp_dmp3::TimeWarp`]) instead of the whole motion.
//!
//! A time-optimal motion is torque-limited in its speed-up and slow-down and often speed-limited
//! in between; a predicted torque peak in one phase would cost a uniform slow-down of all of them.
//! Each pass takes the exact torque split of the current decode ([`crate::scaling`]), finds for
//! every sample the slow-down factor that sample needs on its own (the one that puts it on the
//! allowed peak, with a margin that grows from zero with the excess), partitions the samples that
//! need one into the plateaus of least total time (`plateaus`: exact, so the warp moves
//! continuously with the plan), and adds a plateau of the largest stretch among its samples over
//! each, with smooth ramps of [`crate::PlanSettings::slowdown_ramp`] seconds. The ramps change the
//! acceleration (\(e'\ddot s\)), so the warped motion is decoded and checked with full RNEA
//! again; what is still over after [`SLOWDOWN_PASSES`] passes is left to the uniform scaling,
//! applied on top of the warp (the two together within `max_time_scaling`).

use crate::check::Check;
use crate::error::PlanError;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use crate::tuning::{MAX_CLUSTERS, SLOWDOWN_PASSES, with_margin};
use tomp_dmp3::{Primitive, WarpSegment};

/// The largest margin (relative stretch) of the local slow-down over what puts each sample on
/// the allowed peak ([`with_margin`]; about the 0.005 utilisation it once aimed under the allowed
/// peak, as the inertial torque falls as the square of the stretch).
const SLOWDOWN_GUARD: f64 = 0.0025;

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
        for _ in 0..SLOWDOWN_PASSES {
            s.compute_split();
            // New segments wait in `s.pending`: the phases of this pass are those of the warp the
            // decode was made with.
            s.pending.clear();
            s.needs.clear();
            let mut phase = 0.0;
            for k in 0..s.split.len() {
                let need = s
                    .split
                    .min_scale_at(
                        k,
                        &s.full,
                        &self.tau_max,
                        &self.qd_max,
                        allowed,
                        st.max_time_scaling,
                        st.scaling_tolerance,
                    )
                    .map(|n| with_margin(n, SLOWDOWN_GUARD));
                let Some(need) = need else {
                    // No slow-down of this sample alone is enough: the uniform scaling decides.
                    return Ok(check);
                };
                if need <= 1.0 {
                    continue;
                }
                phase = s.warp.phase_at(s.dec.times[k] / theta, phase);
                s.needs
                    .push((phase, (need - 1.0) * s.warp.stretch(phase).0));
            }
            if s.needs.is_empty() {
                break;
            }
            if !plateaus(&s.needs, &mut s.plateau_cost, &mut s.pending, ramp) {
                return Ok(check);
            }
            s.warp.segments.extend_from_slice(&s.pending);
            if s.warp.total() > st.max_time_scaling {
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

/// The plateaus over the samples `needs` ((phase, extra stretch), in order) that cost the least
/// time, into `out`: `false` (and `out` unspecified) when that takes more than [`MAX_CLUSTERS`] + 1
/// (what one pass may add to the warp's capacity).
///
/// A plateau over the needing samples `j..i` has the largest extra stretch among them,
/// \(h_{ji} = \max_{j \le l < i} e_l\), and costs \(h_{ji}\,(p_{i-1} - p_j + r)\) in units of the
/// nominal duration (its plateau and its two half ramps of width \(r\)). The partition of all
/// needing samples into consecutive plateaus of least total cost is found exactly by dynamic
/// programming, \(c_i = \min_{j < i} c_j + h_{ji}(p_{i-1} - p_j + r)\), \(c_0 = 0\). Grouping by
/// a fixed gap (plateaus nearer than a ramp merged at the larger height) made the slow-down a
/// cliff: two plateaus a hair nearer than the gap became one at the larger height over both and
/// the gap between them (a start moved by 1e-4 rad made a UR5e plan 2.7 % slower). A minimum of
/// costs that each move continuously with the samples moves continuously, and a sample whose
/// need grows from zero adds a plateau whose cost grows from zero. The inner minimum stops once
/// the plateau's own cost is over the best so far (the costs \(c_j\) are non-negative and it
/// only grows as \(j\) falls).
fn plateaus(
    needs: &[(f64, f64)],
    cost: &mut Vec<(f64, usize)>,
    out: &mut Vec<WarpSegment>,
    ramp: f64,
) -> bool {
    let n = needs.len();
    cost.clear();
    cost.push((0.0, 0));
    for i in 1..=n {
        let end = needs[i - 1].0;
        let mut best = (f64::INFINITY, i - 1);
        let mut h = 0.0f64;
        for j in (0..i).rev() {
            h = h.max(needs[j].1);
            let own = h * (end - needs[j].0 + ramp);
            if own >= best.0 {
                break;
            }
            let c = cost[j].0 + own;
            if c < best.0 {
                best = (c, j);
            }
        }
        cost.push(best);
    }
    out.clear();
    let mut i = n;
    while i > 0 {
        if out.len() > MAX_CLUSTERS {
            return false;
        }
        let j = cost[i].1;
        let height = needs[j..i].iter().fold(0.0f64, |h, e| h.max(e.1));
        out.push(WarpSegment {
            start: needs[j].0,
            end: needs[i - 1].0,
            ramp,
            height,
        });
        i = j;
    }
    out.reverse();
    true
}
