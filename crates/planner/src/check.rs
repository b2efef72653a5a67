//! The checks of a decode: the joint limits along the path, the full-RNEA torque and velocity
//! check of every sample, and the check between the samples at the check rate.

use crate::error::PlanError;
use crate::planner::Planner;
use crate::scratch::PlanScratch;

/// A full check's (peak torque utilisation, its joint, peak velocity utilisation).
pub(crate) type Check = (f64, usize, f64);

/// Whether some `q` (rows of `lo.len()` joints) is more than 1e-9 beyond its joint's bounds, by
/// the test of [`Planner::position_violation`] (`max(lo - q, q - hi) > 1e-9`).
fn any_outside(q: &[f64], lo: &[f64], hi: &[f64]) -> bool {
    tomp_simd::cpu_dispatch!(["avx2"] => any_outside_avx2(q, lo, hi), any_outside_body(q, lo, hi))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn any_outside_avx2(q: &[f64], lo: &[f64], hi: &[f64]) -> bool {
    any_outside_body(q, lo, hi)
}

#[inline(always)]
fn any_outside_body(q: &[f64], lo: &[f64], hi: &[f64]) -> bool {
    let mut out = false;
    for row in q.chunks_exact(lo.len()) {
        for ((&v, &l), &h) in row.iter().zip(lo).zip(hi) {
            out |= (l - v).max(v - h) > 1e-9;
        }
    }
    out
}

/// What the check between the samples found.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Between {
    /// Peak torque utilisation.
    pub peak: f64,
    /// Its joint.
    pub joint: usize,
    /// Peak velocity utilisation.
    pub vpeak: f64,
    /// Worst excursion beyond a joint limit (rad; 0: none).
    pub excursion: f64,
    /// Its joint.
    pub excursion_joint: usize,
    /// Its position (rad).
    pub excursion_value: f64,
    /// The interval (between samples `interval` and `interval + 1`) of the torque peak, or of
    /// the velocity peak when that is over its limit and the torque is not.
    pub interval: usize,
    /// The time of the torque peak (s; in interval `interval` when the torque peak set it).
    pub peak_time: f64,
}

/// Intervals on each side of the last peak that [`Planner::between_samples_probe`] checks.
pub(crate) const PROBE_WINDOW: usize = 2;

impl Planner {
    /// The worst decoded sample outside the joint limits, as the error to return.
    pub(crate) fn position_violation(&self, s: &PlanScratch) -> Option<PlanError> {
        let d = self.model.dof;
        let k = s.dec.times.len();
        // Nearly every path is inside: the same test on every value first, without bookkeeping.
        if !any_outside(
            &s.dec.q[..k * d],
            &self.robot.lower[..d],
            &self.robot.upper[..d],
        ) {
            return None;
        }
        let mut worst: Option<(f64, usize, f64)> = None;
        for i in 0..k {
            for j in 0..d {
                let v = s.dec.q[i * d + j];
                let (lo, hi) = (self.robot.lower[j], self.robot.upper[j]);
                let ex = (lo - v).max(v - hi);
                if ex > 1e-9 && worst.is_none_or(|w| ex > w.0) {
                    worst = Some((ex, j, v));
                }
            }
        }
        worst.map(|(_, j, v)| PlanError::JointLimit {
            what: "trajectory",
            joint: j,
            name: self.robot.joint_names[j].clone(),
            value: v,
            lower: self.robot.lower[j],
            upper: self.robot.upper[j],
        })
    }

    /// Peak of |qd_j| / qd_max_j over the decoded samples.
    pub(crate) fn velocity_peak(&self, s: &PlanScratch) -> f64 {
        let d = self.model.dof;
        s.dec
            .qd
            .chunks_exact(d)
            .flat_map(|v| v.iter().zip(&self.qd_max).map(|(v, m)| v.abs() / m))
            .fold(0.0, f64::max)
    }

    /// Full RNEA (friction included) at every sample of `s.dec` into `tau`; returns
    /// (peak torque utilisation, its joint, peak velocity utilisation).
    pub(crate) fn full_check(&self, s: &mut PlanScratch, tau: &mut Vec<f64>) -> Check {
        use tomp_dynamics::LANES;
        let d = self.model.dof;
        let k = s.dec.times.len();
        s.work.dynamics_states += k as u32;
        s.work.full_checks += 1;
        // Every entry is written below: no zeroing first.
        tau.resize(k * d, 0.0);
        // Four samples per RNEA pass (`rnea4_rigid`: the rigid part kept for a time-scaling
        // split of the same decode), the last few one by one.
        let batched = k / LANES * LANES;
        s.rigid_tau.resize(batched * d, 0.0);
        for i in (0..batched).step_by(LANES) {
            let r = i * d..(i + LANES) * d;
            tomp_dynamics::rnea4_rigid(
                &s.full,
                &mut s.data,
                [
                    &s.dec.q[r.clone()],
                    &s.dec.qd[r.clone()],
                    &s.dec.qdd[r.clone()],
                ],
                &mut tau[r.clone()],
                &mut s.rigid_tau[r],
            );
        }
        s.rigid_of = Some(s.epoch);
        for i in batched..k {
            let r = i * d..(i + 1) * d;
            let t = tomp_dynamics::rnea(
                &s.full,
                &mut s.data,
                &s.dec.q[r.clone()],
                &s.dec.qd[r.clone()],
                &s.dec.qdd[r.clone()],
            );
            tau[r].copy_from_slice(t);
        }
        let (mut peak, mut joint, mut vpeak) = (0.0f64, 0usize, 0.0f64);
        for i in 0..k {
            for j in 0..d {
                let u = tau[i * d + j].abs() / self.tau_max[j];
                if u > peak {
                    peak = u;
                    joint = j;
                }
                vpeak = vpeak.max(s.dec.qd[i * d + j].abs() / self.qd_max[j]);
            }
        }
        (peak, joint, vpeak)
    }

    /// The check between the output samples of `s.dec` at the check rate: torque (full RNEA,
    /// exact friction), velocity and position at the interpolated states (the samples
    /// themselves are covered by [`Planner::full_check`]); returns (peak torque utilisation, its
    /// joint, peak velocity utilisation, worst position excursion beyond a limit in rad with its
    /// joint and value).
    pub(crate) fn between_samples_check(&self, s: &mut PlanScratch) -> Between {
        let k = s.dec.times.len();
        let mut b = Between::default();
        self.check_intervals(s, 0..k.saturating_sub(1), None, &mut b);
        b
    }

    /// The first check between the samples of the decode in `s.dec`, whose sample torques are
    /// `tau`: a probe ([`Planner::between_samples_probe`]) around the sample of the largest
    /// torque utilisation first (a peak between the samples is most often next to the largest
    /// one at them, and a plan over there is raised at once without the whole check), the whole
    /// check when the probe finds nothing over. Measured: 5 % fewer instructions in the UR5e
    /// cell's 50 slowest plans (27 % of its plans raise), 0.7 % more in the 4.1 model's (13 %),
    /// the plans' mean durations the same to 1e-4 points.
    pub(crate) fn between_samples_first(
        &self,
        s: &mut PlanScratch,
        tau: &[f64],
        allowed: f64,
    ) -> Between {
        let d = self.model.dof;
        let (mut best, mut at) = (0.0f64, 0usize);
        for (i, row) in tau.chunks_exact(d).enumerate() {
            for (t, m) in row.iter().zip(&self.tau_max) {
                let u = t.abs() / m;
                if u > best {
                    (best, at) = (u, i);
                }
            }
        }
        // The intervals on both sides of sample `at` are `at - 1` and `at`.
        match self.between_samples_probe(s, at.saturating_sub(1), allowed) {
            Some(b) => b,
            None => self.between_samples_check(s),
        }
    }

    /// Whether the check between the samples finds a state over `allowed` torque or over a
    /// velocity limit in the intervals within [`PROBE_WINDOW`] of `interval` (where the last
    /// check found its peak): a cheap first look after a re-scaling, which stops at the first
    /// state over. Only [`Planner::between_samples_check`] can pass a plan.
    pub(crate) fn between_samples_probe(
        &self,
        s: &mut PlanScratch,
        interval: usize,
        allowed: f64,
    ) -> Option<Between> {
        let n = s.dec.times.len().saturating_sub(1);
        let lo = interval.saturating_sub(PROBE_WINDOW).min(n);
        let hi = (interval + PROBE_WINDOW + 1).min(n);
        let mut b = Between::default();
        self.check_intervals(s, lo..hi, Some(allowed), &mut b)
            .then_some(b)
    }

    /// The between-samples check of the intervals `range` (interval `i` lies between samples
    /// `i` and `i + 1`) into `b`; with `stop = Some(allowed)` it returns `true` as soon as a
    /// batch of states has one over `allowed` torque or a velocity limit (`b` then holds what was
    /// seen so far), otherwise `false` after the whole range.
    fn check_intervals(
        &self,
        s: &mut PlanScratch,
        range: std::ops::Range<usize>,
        stop: Option<f64>,
        b: &mut Between,
    ) -> bool {
        let d = self.model.dof;
        let k = s.dec.times.len();
        let rate = self.settings.check_rate_hz;
        if rate <= 0.0 || k < 2 {
            return false;
        }
        s.work.between_checks += 1;
        let PlanScratch {
            dec,
            full,
            data,
            fine_q,
            fine_qd,
            fine_qdd,
            fine_tau,
            work,
            ..
        } = s;
        use tomp_dynamics::LANES;
        // The interpolated states are gathered four at a time (one `rnea4` pass each).
        fine_q.resize(LANES * d, 0.0);
        fine_qd.resize(LANES * d, 0.0);
        fine_qdd.resize(LANES * d, 0.0);
        fine_tau.resize(LANES * d, 0.0);
        let mut filled = 0;
        // The times and intervals of the gathered states (a batch can span intervals).
        let mut times = [(0.0, 0); LANES];
        let mut flush = |filled: usize,
                         times: &[(f64, usize); LANES],
                         b: &mut Between,
                         fine_q: &[f64],
                         fine_qd: &[f64],
                         fine_qdd: &[f64],
                         fine_tau: &mut [f64]| {
            if filled == LANES {
                tomp_dynamics::rnea4(full, data, fine_q, fine_qd, fine_qdd, fine_tau);
            } else {
                for l in 0..filled {
                    let r = l * d..(l + 1) * d;
                    let t = tomp_dynamics::rnea(
                        full,
                        data,
                        &fine_q[r.clone()],
                        &fine_qd[r.clone()],
                        &fine_qdd[r.clone()],
                    );
                    fine_tau[r].copy_from_slice(t);
                }
            }
            for l in 0..filled {
                for j in 0..d {
                    let (q, qd) = (fine_q[l * d + j], fine_qd[l * d + j]);
                    let u = fine_tau[l * d + j].abs() / self.tau_max[j];
                    let (t, interval) = times[l];
                    if u > b.peak {
                        (b.peak, b.joint, b.interval, b.peak_time) = (u, j, interval, t);
                    }
                    let v = qd.abs() / self.qd_max[j];
                    if v > b.vpeak {
                        b.vpeak = v;
                        if v > 1.0 && b.peak <= 1.0 {
                            b.interval = interval;
                        }
                    }
                    let (lo, hi) = (self.robot.lower[j], self.robot.upper[j]);
                    let ex = (lo - q).max(q - hi);
                    if ex > b.excursion {
                        (b.excursion, b.excursion_joint, b.excursion_value) = (ex, j, q);
                    }
                }
            }
            stop.is_some_and(|a| b.peak > a || b.vpeak > 1.0)
        };
        for i in range {
            let (t0, t1) = (dec.times[i], dec.times[i + 1]);
            let m = ((t1 - t0) * rate - 1e-9).ceil().max(1.0) as usize;
            let (a, c) = (i * d..(i + 1) * d, (i + 1) * d..(i + 2) * d);
            for step in 1..m {
                let t = t0 + (t1 - t0) * step as f64 / m as f64;
                let r = filled * d..(filled + 1) * d;
                crate::trajectory::hermite5(
                    (t0, t1),
                    (&dec.q[a.clone()], &dec.qd[a.clone()], &dec.qdd[a.clone()]),
                    (&dec.q[c.clone()], &dec.qd[c.clone()], &dec.qdd[c.clone()]),
                    t,
                    (
                        &mut fine_q[r.clone()],
                        &mut fine_qd[r.clone()],
                        &mut fine_qdd[r],
                    ),
                );
                times[filled] = (t, i);
                filled += 1;
                work.dynamics_states += 1;
                if filled == LANES {
                    if flush(filled, &times, b, fine_q, fine_qd, fine_qdd, fine_tau) {
                        return true;
                    }
                    filled = 0;
                }
            }
        }
        flush(filled, &times, b, fine_q, fine_qd, fine_qdd, fine_tau)
    }

    /// The slow-down factor (at most `s_max`) that brings the torque peak `b` found between the
    /// samples to `target` utilisation and its speed within the limits: the exact split of that
    /// state alone (as [`crate::scaling::TorqueSplit::min_scale_in`]), the state taken to stay at
    /// its point of the path (the samples move when the motion is re-decoded, so the
    /// re-decoded plan is checked again). `None` if no factor up to `s_max` does it.
    pub(crate) fn between_peak_need(
        &self,
        s: &mut PlanScratch,
        b: &Between,
        target: f64,
        s_max: f64,
    ) -> Option<f64> {
        let d = self.model.dof;
        let i = b.interval;
        if i + 1 >= s.dec.times.len() {
            return None;
        }
        let PlanScratch {
            dec,
            rigid,
            full,
            data,
            fine_q,
            fine_qd,
            fine_qdd,
            peak_split,
            ..
        } = s;
        let (a, c) = (i * d..(i + 1) * d, (i + 1) * d..(i + 2) * d);
        crate::trajectory::hermite5(
            (dec.times[i], dec.times[i + 1]),
            (&dec.q[a.clone()], &dec.qd[a.clone()], &dec.qdd[a]),
            (&dec.q[c.clone()], &dec.qd[c.clone()], &dec.qdd[c]),
            b.peak_time,
            (&mut fine_q[..d], &mut fine_qd[..d], &mut fine_qdd[..d]),
        );
        peak_split.compute(rigid, data, &fine_q[..d], &fine_qd[..d], &fine_qdd[..d]);
        peak_split.min_scale_in(
            full,
            &self.tau_max,
            &self.qd_max,
            target,
            1.0,
            s_max,
            // One state's split: a tight bisection costs a few more evaluations of one sample,
            // and the raise it sets is then no larger than the peak needs.
            1e-5,
        )
    }

    /// The joint-limit error of a position excursion found between the samples.
    pub(crate) fn between_samples_limit(&self, b: &Between) -> Option<PlanError> {
        (b.excursion > 1e-9).then(|| PlanError::JointLimit {
            what: "trajectory",
            joint: b.excursion_joint,
            name: self.robot.joint_names[b.excursion_joint].clone(),
            value: b.excursion_value,
            lower: self.robot.lower[b.excursion_joint],
            upper: self.robot.upper[b.excursion_joint],
        })
    }
}
