//! The solver's output: a piecewise-constant-jerk trajectory that can be sampled exactly at any time.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

use crate::RobotDynamics;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use tomp_traj::SampledTrajectory;

/// A trajectory to rest (from rest or from a moving start) on `N` uniform intervals with constant jerk on each interval.
///
/// Knot `k` is at `t_k = k T / N`. Between knots the motion is the exact cubic
/// `q(t_k + τ) = q_k + qd_k τ + qdd_k τ²/2 + jerk_k τ³/6`, so position, velocity and
/// acceleration are continuous and jerk is piecewise constant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Total duration `T` (s).
    pub duration: f64,
    /// Number of joints (`nv` in serialised data).
    #[serde(rename = "nv")]
    pub dof: usize,
    /// Number of intervals `N`.
    pub intervals: usize,
    /// Knot positions, `(N + 1) * dof`, knot-major: `q[k * dof + j]` (rad or m).
    pub q: Vec<f64>,
    /// Knot velocities, `(N + 1) * dof` (rad/s).
    pub qd: Vec<f64>,
    /// Knot accelerations, `(N + 1) * dof` (rad/s²).
    pub qdd: Vec<f64>,
    /// Jerk on each interval, `N * dof`, interval-major (rad/s³).
    pub jerk: Vec<f64>,
}

/// A trajectory sampled at a fixed period, with torques.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Samples {
    /// Sample times, length `n_samples` (s); the last one is exactly the duration.
    pub t: Vec<f64>,
    /// Positions, `n_samples` rows of `dof` (rad).
    pub q: Vec<Vec<f64>>,
    /// Velocities, `n_samples` rows of `dof` (rad/s).
    pub qd: Vec<Vec<f64>>,
    /// Accelerations, `n_samples` rows of `dof` (rad/s²).
    pub qdd: Vec<Vec<f64>>,
    /// Jerks, `n_samples` rows of `dof` (rad/s³).
    pub jerk: Vec<Vec<f64>>,
    /// Inverse-dynamics torques, `n_samples` rows of `dof` (N·m).
    pub tau: Vec<Vec<f64>>,
}

impl Trajectory {
    /// A zero-length trajectory resting at `q` (used when start equals goal).
    pub fn at_rest(q: &[f64], intervals: usize) -> Self {
        let dof = q.len();
        let mut qk = Vec::with_capacity((intervals + 1) * dof);
        for _ in 0..=intervals {
            qk.extend_from_slice(q);
        }
        Self {
            duration: 0.0,
            dof,
            intervals,
            q: qk,
            qd: vec![0.0; (intervals + 1) * dof],
            qdd: vec![0.0; (intervals + 1) * dof],
            jerk: vec![0.0; intervals * dof],
        }
    }

    /// Builds a trajectory from knot states at `N + 1` uniform times over `duration`; the jerk
    /// of each interval is taken from the acceleration difference. Use this to turn any guess
    /// (for example a learned prediction sampled at the knots) into a warm start.
    pub fn from_knots(
        duration: f64,
        dof: usize,
        q: Vec<f64>,
        qd: Vec<f64>,
        qdd: Vec<f64>,
    ) -> Option<Self> {
        if dof == 0
            || !q.len().is_multiple_of(dof)
            || q.len() / dof < 2
            || qd.len() != q.len()
            || qdd.len() != q.len()
        {
            return None;
        }
        let intervals = q.len() / dof - 1;
        let h = duration / intervals as f64;
        let mut jerk = vec![0.0; intervals * dof];
        if h > 0.0 {
            for k in 0..intervals {
                for j in 0..dof {
                    jerk[k * dof + j] = (qdd[(k + 1) * dof + j] - qdd[k * dof + j]) / h;
                }
            }
        }
        Some(Self {
            duration,
            dof,
            intervals,
            q,
            qd,
            qdd,
            jerk,
        })
    }

    /// Time of knot `k` (s).
    pub fn knot_time(&self, k: usize) -> f64 {
        self.duration * k as f64 / self.intervals as f64
    }

    /// State at time `t` (clamped to `[0, T]`) into caller buffers of length `dof`.
    pub fn at_time(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
        jerk: &mut [f64],
    ) {
        let n = self.dof;
        let big_n = self.intervals;
        if self.duration.is_nan() || self.duration <= 0.0 || t >= self.duration {
            let k = if self.duration > 0.0 { big_n } else { 0 };
            q.copy_from_slice(&self.q[k * n..(k + 1) * n]);
            qd.copy_from_slice(&self.qd[k * n..(k + 1) * n]);
            qdd.copy_from_slice(&self.qdd[k * n..(k + 1) * n]);
            jerk.fill(0.0);
            return;
        }
        let t = t.max(0.0);
        let h = self.duration / big_n as f64;
        let k = ((t / h).floor() as usize).min(big_n - 1);
        let tau = t - k as f64 * h;
        for j in 0..n {
            let i = k * n + j;
            let jk = self.jerk[i];
            q[j] = self.q[i] + tau * (self.qd[i] + tau * (self.qdd[i] / 2.0 + tau * jk / 6.0));
            qd[j] = self.qd[i] + tau * (self.qdd[i] + tau * jk / 2.0);
            qdd[j] = self.qdd[i] + tau * jk;
            jerk[j] = jk;
        }
    }

    /// Samples at period `dt` (s) from 0 to `T` inclusive (the last sample is at exactly `T`),
    /// with torques from `dynamics`.
    pub fn sample<D: RobotDynamics + ?Sized>(&self, dynamics: &mut D, dt: f64) -> Samples {
        let n = self.dof;
        let mut out = Samples::default();
        let count = if self.duration > 0.0 && dt > 0.0 {
            (self.duration / dt).ceil() as usize
        } else {
            0
        };
        let (mut q, mut qd, mut qdd, mut jk, mut tau) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        for i in 0..=count {
            let t = (i as f64 * dt).min(self.duration);
            self.at_time(t, &mut q, &mut qd, &mut qdd, &mut jk);
            dynamics.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            out.t.push(t);
            out.q.push(q.clone());
            out.qd.push(qd.clone());
            out.qdd.push(qdd.clone());
            out.jerk.push(jk.clone());
            out.tau.push(tau.clone());
        }
        out
    }
}

/// The knots (at `k T / N`) and the exact cubic between them ([`Trajectory::at_time`]).
impl SampledTrajectory for Trajectory {
    fn dof(&self) -> usize {
        self.dof
    }

    fn duration(&self) -> f64 {
        self.duration
    }

    fn len(&self) -> usize {
        self.q.len().checked_div(self.dof).unwrap_or(0)
    }

    fn times(&self) -> Cow<'_, [f64]> {
        let k = SampledTrajectory::len(self);
        Cow::Owned((0..k).map(|i| self.knot_time(i)).collect())
    }

    fn positions(&self) -> Cow<'_, [f64]> {
        Cow::Borrowed(&self.q)
    }

    fn velocities(&self) -> Cow<'_, [f64]> {
        Cow::Borrowed(&self.qd)
    }

    fn accelerations(&self) -> Cow<'_, [f64]> {
        Cow::Borrowed(&self.qdd)
    }

    fn state_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let mut jerk = vec![0.0; self.dof];
        self.at_time(t, q, qd, qdd, &mut jerk);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_pieces_are_continuous_and_integrate_exactly() {
        // Knots integrated exactly from a random jerk sequence: the sampler must be continuous.
        let (n, big_n, dur) = (2, 5, 0.5);
        let h = dur / big_n as f64;
        let jerk: Vec<f64> = (0..big_n * n)
            .map(|i| ((i * 37 % 11) as f64 - 5.0) * 10.0)
            .collect();
        let (mut q, mut qd, mut qdd) = (vec![0.1, -0.2], vec![0.0; n], vec![0.0; n]);
        let (mut kq, mut kqd, mut kqdd) = (q.clone(), qd.clone(), qdd.clone());
        for k in 0..big_n {
            for j in 0..n {
                let jk = jerk[k * n + j];
                q[j] += h * qd[j] + h * h / 2.0 * qdd[j] + h * h * h / 6.0 * jk;
                qd[j] += h * qdd[j] + h * h / 2.0 * jk;
                qdd[j] += h * jk;
            }
            kq.extend_from_slice(&q);
            kqd.extend_from_slice(&qd);
            kqdd.extend_from_slice(&qdd);
        }
        let tr = Trajectory {
            duration: dur,
            dof: n,
            intervals: big_n,
            q: kq,
            qd: kqd,
            qdd: kqdd,
            jerk,
        };
        let (mut a, mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 1..big_n {
            let t = tr.knot_time(k);
            tr.at_time(t - 1e-12, &mut a, &mut b, &mut c, &mut d);
            for j in 0..n {
                assert!((a[j] - tr.q[k * n + j]).abs() < 1e-9);
                assert!((b[j] - tr.qd[k * n + j]).abs() < 1e-8);
                assert!((c[j] - tr.qdd[k * n + j]).abs() < 1e-7);
            }
        }
        tr.at_time(dur, &mut a, &mut b, &mut c, &mut d);
        assert_eq!(&a[..], &q[..]);
        // The trait: the knots, and the same exact cubic between them.
        let s: &dyn SampledTrajectory = &tr;
        assert_eq!((s.dof(), s.len(), s.duration()), (n, big_n + 1, dur));
        let times = s.times();
        assert_eq!(times.len(), big_n + 1);
        assert_eq!((times[0], times[2]), (0.0, tr.knot_time(2)));
        assert_eq!(&s.positions()[..], &tr.q[..]);
        assert_eq!(&s.accelerations()[..], &tr.qdd[..]);
        for t in [0.0, 0.0371, 0.25, dur] {
            tr.at_time(t, &mut a, &mut b, &mut c, &mut d);
            let st = s.state(t);
            assert_eq!((st.q, st.qd, st.qdd), (a.clone(), b.clone(), c.clone()));
        }
    }
}
