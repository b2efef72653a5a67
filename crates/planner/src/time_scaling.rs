//! The time scaling of a corrected prediction: the local slow-down where it is over a limit
//! (`slowdown.rs`), the smallest uniform factor from the exact torque split ([`crate::scaling`])
//! on top of it, and raises of that factor for the peaks the check between the samples finds.

use crate::check::{Between, Check};
use crate::error::PlanError;
use crate::io::PlanOutput;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use crate::settings::TimeScaling;
use crate::tuning::with_margin;

/// Raises of the time scaling by the check between the samples before the plan is refused.
const BETWEEN_RAISES: usize = 20;

/// The largest margin (relative) of a raise for a torque peak between the samples over the factor
/// that puts it on the allowed peak ([`with_margin`]: the samples move when the motion is
/// re-decoded; about the 0.001 utilisation it once aimed under the allowed peak).
const BETWEEN_GUARD: f64 = 5e-4;

/// The largest margin (relative) of the uniform factor over the one that puts the peak on the
/// goal ([`with_margin`]; the re-decoded samples fall between the old ones).
const UNIFORM_GUARD: f64 = 5e-4;

/// The smallest first raise of the time scaling by the check between the samples (relative);
/// each further raise of the same plan at least doubles it. Below it the least raise is the
/// excess itself (doubling too): a fixed smallest step makes the duration jump by that step when
/// a query's peak crosses the cap by a hair (with 0.2 %, a start moved by an encoder's 1e-4 rad
/// changed 7 of 1,000 4.1 plans by 0.2 %), and a least raise that shrinks with the excess does
/// not, while a peak that stays over still gets raises that double.
const BETWEEN_FIRST_STEP: f64 = 2e-4;

/// What the time scaling aims at: the torque utilisation no sample may exceed (`allowed`,
/// `1 + torque_margin`), the peak the corrections and the scaling aim for (`goal`: `allowed`
/// with [`TimeScaling::Prolong`], `target_utilization` with [`TimeScaling::ToLimit`]) and the
/// smallest uniform factor (`s_min`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ScalingGoal {
    pub allowed: f64,
    pub goal: f64,
    pub s_min: f64,
}

impl Planner {
    /// The [`ScalingGoal`] of the settings.
    pub(crate) fn scaling_goal(&self) -> ScalingGoal {
        let st = &self.settings;
        let allowed = 1.0 + st.torque_margin;
        let (goal, s_min) = match st.time_scaling {
            TimeScaling::Prolong => (allowed, 1.0),
            TimeScaling::ToLimit => (st.target_utilization, st.min_time_scaling),
        };
        ScalingGoal {
            allowed,
            goal,
            s_min,
        }
    }

    /// Time-scales the corrected decode in `s.dec` (primitive in `out`, full check `check`,
    /// torques in `out.trajectory.tau`) toward `g`: the local slow-down if it is over the torque
    /// margin or a velocity limit (with [`TimeScaling::Prolong`] and a slow-down ramp), the
    /// uniform factor if it is still over (or off the `ToLimit` target), then the check between
    /// the samples ([`Planner::raise_between`]). Returns the factor, the full check and the check
    /// between the samples of the decode it leaves in `s.dec`; no admissible factor up to
    /// `max_time_scaling` is [`PlanError::Infeasible`].
    pub(crate) fn time_scaling(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        g: ScalingGoal,
        check: Check,
    ) -> Result<(f64, Check, Between), PlanError> {
        let st = &self.settings;
        let ScalingGoal { allowed, goal, .. } = g;
        let (mut peak, mut joint, mut vpeak) = check;
        let mut scale = 1.0;
        let off_target = st.time_scaling == TimeScaling::ToLimit
            && (peak > goal || peak < goal * (1.0 - 2.0 * st.scaling_tolerance));
        if (peak > allowed || vpeak > 1.0)
            && st.time_scaling == TimeScaling::Prolong
            && st.slowdown_ramp > 0.0
        {
            // What is still over is left to the uniform scaling of the warped decode (measured
            // on the UR5e cell: 2.02 % mean sub-optimality against 2.13 % when the warp is
            // dropped first, and fewer decodes).
            (peak, joint, vpeak) = self.local_slowdown(
                s,
                &out.primitive,
                allowed,
                &mut out.trajectory.tau,
                (peak, joint, vpeak),
            )?;
        }
        if peak > allowed || vpeak > 1.0 || off_target {
            (scale, (peak, joint, vpeak)) = self.scale_uniformly(s, out, g, joint)?;
        }
        self.raise_between(s, out, g, scale, (peak, joint, vpeak))
    }

    /// The smallest uniform factor on top of the warp in `s.warp` (the two together within
    /// `max_time_scaling`; the warp alone is, see [`Planner::local_slowdown`]); when none is
    /// admissible on top of a warp, the warp is dropped and the uniform rule alone decides.
    /// `joint` is the peak's joint of the decode in `s.dec`.
    fn scale_uniformly(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        g: ScalingGoal,
        mut joint: usize,
    ) -> Result<(f64, Check), PlanError> {
        let st = &self.settings;
        loop {
            let s_max = st.max_time_scaling / s.warp.total();
            match self.uniform_scaling(s, out, g, s_max, joint)? {
                Ok(found) => return Ok(found),
                Err(_) if !s.warp.segments.is_empty() => {
                    s.warp.clear();
                    self.decode(&out.primitive, 1.0, s)?;
                    joint = self.full_check(s, &mut out.trajectory.tau).1;
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The smallest uniform factor in `[s_min, s_max]` that brings the decode in `s.dec` (at
    /// factor 1, warped by `s.warp`) within `goal` torque and the speed limits, decoded and
    /// checked with full RNEA: `Ok(Ok((factor, check)))`, `Ok(Err(Infeasible))` when none does
    /// (`goal`, `s_min` and the torque `allowed` from `g`).
    fn uniform_scaling(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        g: ScalingGoal,
        s_max: f64,
        joint: usize,
    ) -> Result<Result<(f64, Check), PlanError>, PlanError> {
        let st = &self.settings;
        let ScalingGoal {
            allowed,
            goal,
            s_min,
        } = g;
        let mut check = (f64::INFINITY, joint, f64::INFINITY);
        // Exact split of the torque by time-scaling class, then the smallest factor.
        s.compute_split();
        let found = s.split.min_scale_in(
            &s.full,
            &self.tau_max,
            &self.qd_max,
            goal,
            s_min,
            s_max,
            st.scaling_tolerance,
        );
        let Some(mut f) = found else {
            let u = s.split.peak_utilization(&s.full, &self.tau_max, s_max);
            return Ok(Err(PlanError::Infeasible {
                utilization: u,
                joint,
                scale: s_max,
                allowed,
                max_scale: st.max_time_scaling,
            }));
        };
        f = with_margin(f, UNIFORM_GUARD).min(s_max);
        // Re-decode at the chosen factor and check again with full RNEA at every sample
        // (the new samples fall between the old ones); a peak still over raises the factor by
        // what the exact split of the new samples asks for (with its margin), so the factor
        // stays continuous in the plan (a fixed step would be a cliff of that step).
        let mut ok = false;
        for _ in 0..20 {
            self.decode(&out.primitive, f, s)?;
            check = self.full_check(s, &mut out.trajectory.tau);
            let (peak, _, vpeak) = check;
            if peak <= allowed && vpeak <= 1.0 {
                ok = true;
                break;
            }
            if f >= s_max {
                break;
            }
            s.compute_split();
            let more = s.split.min_scale_in(
                &s.full,
                &self.tau_max,
                &self.qd_max,
                allowed,
                1.0,
                s_max / f,
                st.scaling_tolerance,
            );
            let Some(more) = more else {
                f = s_max;
                continue;
            };
            f = (f * with_margin(more, UNIFORM_GUARD).max(1.0 + 1e-6)).min(s_max);
        }
        if !ok {
            return Ok(Err(PlanError::Infeasible {
                utilization: check.0,
                joint: check.1,
                scale: f,
                allowed,
                max_scale: st.max_time_scaling,
            }));
        }
        Ok(Ok((f, check)))
    }

    /// The check between the samples of the decode in `s.dec` (at uniform factor `scale`, full
    /// check `check`) at the check rate; a peak there raises the factor. Slowing down lowers the
    /// inertial torque as 1/f^2 (not the gravity part, and a sample may move closer to a peak):
    /// the step is the square root of the excess (the whole excess being inertial), or what the
    /// peak's own split asks for, at least the smaller of [`BETWEEN_FIRST_STEP`] and the excess,
    /// both doubling with every raise, and
    /// both checks must pass at the new factor. With `ToLimit` the states between the samples
    /// are held to its target as the samples are (a torque peak between two samples can be a
    /// few percent over them); `Prolong`'s goal is the allowed peak itself. Returns the factor,
    /// the full check with the peaks between the samples merged in, and the check between the
    /// samples; still over after [`BETWEEN_RAISES`] raises is [`PlanError::Infeasible`]. A
    /// state between the samples outside a joint limit is refused here already, before the
    /// acceptance checks the samples: a plan outside at both reports the state between them.
    fn raise_between(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        g: ScalingGoal,
        mut scale: f64,
        check: Check,
    ) -> Result<(f64, Check, Between), PlanError> {
        let st = &self.settings;
        let ScalingGoal { allowed, goal, .. } = g;
        let (mut peak, mut joint, mut vpeak) = check;
        let s_max = st.max_time_scaling / s.warp.total();
        let cap = goal.min(allowed);
        let mut fine = self.between_samples_first(s, &out.trajectory.tau, cap);
        let (mut floor, mut grow) = (BETWEEN_FIRST_STEP, 1.0);
        for _ in 0..BETWEEN_RAISES {
            let over = peak.max(fine.peak) / cap;
            let fast = vpeak.max(fine.vpeak);
            if over <= 1.0 && fast <= 1.0 {
                break;
            }
            if scale >= s_max {
                break;
            }
            // A torque peak between the samples: the factor its own exact split asks for.
            let need = (fine.peak > cap && fine.peak >= peak)
                .then(|| self.between_peak_need(s, &fine, cap, s_max / scale))
                .flatten()
                .map(|n| with_margin(n, BETWEEN_GUARD));
            let least = floor.min(grow * (over - 1.0).max(fast - 1.0).max(0.0));
            let step = need.unwrap_or(over.sqrt()).max(fast).max(1.0 + least);
            floor *= 2.0;
            grow *= 2.0;
            scale = (scale * step).min(s_max);
            self.decode(&out.primitive, scale, s)?;
            // A state still over near the last peak: no need to look further at this factor.
            if let Some(b) = self.between_samples_probe(s, fine.interval, cap) {
                fine = b;
                continue;
            }
            (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
            fine = self.between_samples_check(s);
        }
        if peak > allowed || vpeak > 1.0 || fine.peak > allowed || fine.vpeak > 1.0 {
            return Err(PlanError::Infeasible {
                utilization: peak.max(fine.peak),
                joint: if fine.peak > peak { fine.joint } else { joint },
                scale,
                allowed,
                max_scale: st.max_time_scaling,
            });
        }
        if fine.peak > peak {
            (peak, joint) = (fine.peak, fine.joint);
        }
        vpeak = vpeak.max(fine.vpeak);
        if let Some(e) = self.between_samples_limit(&fine) {
            return Err(e);
        }
        Ok((scale, (peak, joint, vpeak), fine))
    }
}
