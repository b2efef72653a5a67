//! Jerk-limited rest-to-rest test motions (piecewise-constant jerk, continuous acceleration),
//! shaped like torque-limited time-optimal motions: an acceleration plateau, an optional coast and
//! a deceleration plateau, all edges ramped with a jerk bound. Used by the examples, tests and
//! benches; handy for anyone testing a codec.

use serde::{Deserialize, Serialize};

use crate::{DecodeOptions, Error, Trajectory};

/// A single-joint motion made of constant-jerk segments, starting at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Start position (rad).
    pub start: f64,
    /// Segments `(duration (s), jerk (rad/s³))`.
    pub segments: Vec<(f64, f64)>,
}

impl Profile {
    /// Rest-to-rest bang-bang-like motion of duration `duration` (s): accelerate with peak
    /// `accel` (rad/s², sign gives the direction) for `split * (1 - cruise) * duration`, coast for
    /// `cruise * duration`, then decelerate to rest at exactly `duration`; every acceleration edge
    /// is a ramp with jerk `jerk` (rad/s³, > 0). The deceleration level follows from rest at the
    /// end.
    pub fn bang_bang(
        start: f64,
        duration: f64,
        jerk: f64,
        accel: f64,
        split: f64,
        cruise: f64,
    ) -> Result<Self, Error> {
        for (what, value) in [("duration", duration), ("jerk", jerk)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::NotPositive { what, value });
            }
        }
        if !(0.05..=0.95).contains(&split) {
            return Err(Error::InvalidSetting {
                name: "split",
                value: split,
                reason: "must be in [0.05, 0.95]",
            });
        }
        if !(0.0..0.9).contains(&cruise) {
            return Err(Error::InvalidSetting {
                name: "cruise",
                value: cruise,
                reason: "must be in [0, 0.9)",
            });
        }
        let sign = if accel < 0.0 { -1.0 } else { 1.0 };
        let a1 = accel.abs();
        let tc = cruise * duration;
        let t1 = split * (duration - tc);
        let t2 = duration - tc - t1;
        let tj1 = a1 / jerk;
        if 2.0 * tj1 > t1 {
            return Err(Error::InvalidSetting {
                name: "accel",
                value: accel,
                reason: "too large for the jerk bound and the acceleration phase",
            });
        }
        let v = a1 * (t1 - tj1);
        let disc = t2 * t2 - 4.0 * v / jerk;
        if disc < 0.0 {
            return Err(Error::InvalidSetting {
                name: "accel",
                value: accel,
                reason: "deceleration phase too short to stop with this jerk bound",
            });
        }
        let a2 = 0.5 * jerk * (t2 - disc.sqrt());
        let tj2 = a2 / jerk;
        let j = sign * jerk;
        let segments = vec![
            (tj1, j),
            (t1 - 2.0 * tj1, 0.0),
            (tj1, -j),
            (tc, 0.0),
            (tj2, -j),
            (t2 - 2.0 * tj2, 0.0),
            (tj2, j),
        ];
        Ok(Self { start, segments })
    }

    /// Like [`Profile::bang_bang`] but with the displacement (rad) given instead of the peak
    /// acceleration, which is found by bisection (the displacement grows with it).
    pub fn bang_bang_to(
        start: f64,
        displacement: f64,
        duration: f64,
        jerk: f64,
        split: f64,
        cruise: f64,
    ) -> Result<Self, Error> {
        let sign = if displacement < 0.0 { -1.0 } else { 1.0 };
        let target = displacement.abs();
        let t1 = split * (1.0 - cruise) * duration;
        let mut hi = 0.5 * jerk * t1;
        // Shrink the bracket to the feasible range.
        while Self::bang_bang(0.0, duration, jerk, hi, split, cruise).is_err() {
            hi *= 0.99;
            if hi < 1e-9 {
                return Err(Error::InvalidSetting {
                    name: "duration",
                    value: duration,
                    reason: "no feasible profile",
                });
            }
        }
        let reach = Self::bang_bang(0.0, duration, jerk, hi, split, cruise)?.goal();
        if target > reach {
            return Err(Error::InvalidSetting {
                name: "displacement",
                value: displacement,
                reason: "not reachable in this duration with this jerk bound",
            });
        }
        let mut lo = 0.0;
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            let d = Self::bang_bang(0.0, duration, jerk, mid, split, cruise)?.goal();
            if d < target { lo = mid } else { hi = mid }
        }
        Self::bang_bang(start, duration, jerk, sign * 0.5 * (lo + hi), split, cruise)
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.0).sum()
    }

    /// `[q, qd, qdd, jerk]` at time `t` (s); held at rest after the end.
    pub fn eval(&self, t: f64) -> [f64; 4] {
        let (mut q, mut v, mut a) = (self.start, 0.0, 0.0);
        let mut t0 = 0.0;
        for &(d, j) in &self.segments {
            if t < t0 + d {
                let u = t - t0;
                return [
                    q + v * u + a * u * u / 2.0 + j * u * u * u / 6.0,
                    v + a * u + j * u * u / 2.0,
                    a + j * u,
                    j,
                ];
            }
            q += v * d + a * d * d / 2.0 + j * d * d * d / 6.0;
            v += a * d + j * d * d / 2.0;
            a += j * d;
            t0 += d;
        }
        [q, v, a, 0.0]
    }

    /// Final position (rad).
    pub fn goal(&self) -> f64 {
        self.eval(self.duration() + 1.0)[0]
    }
}

/// SplitMix64: a tiny seeded generator so the library needs no random-number dependency.
#[derive(Debug, Clone)]
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A seeded multi-joint motion shaped like a torque-limited time-optimal one of a small
/// industrial arm (peak accelerations 60-160 rad/s², speeds up to 5-10 rad/s, as measured for
/// the IRB1100 model): the critical joint accelerates at its peak and coasts at its speed limit
/// when the motion is long enough; the other joints use a random fraction (0.1-1) of that
/// acceleration and (0.3-1) of that speed; each joint has its own acceleration/deceleration
/// split (0.35-0.65), a random direction and start in [-1.5, 1.5) rad; every acceleration edge
/// is ramped with the jerk bound `jerk` (rad/s³). The joint order is shuffled.
pub fn time_optimal_like(
    seed: u64,
    dof: usize,
    duration: f64,
    jerk: f64,
) -> Result<Vec<Profile>, Error> {
    let mut rng = SplitMix(seed);
    for _attempt in 0..1000 {
        let acc = rng.uniform(60.0, 160.0);
        let vmax = rng.uniform(5.0, 10.0);
        let mut joints = Vec::with_capacity(dof);
        for j in 0..dof {
            let (fa, fv) = if j == 0 {
                (1.0, 1.0)
            } else {
                (rng.uniform(0.1, 1.0), rng.uniform(0.3, 1.0))
            };
            let (aj, vj) = (acc * fa, vmax * fv);
            let split = rng.uniform(0.35, 0.65);
            // Coast once the speed limit is reached: v_peak = a (t1 - a/J) <= vj.
            let t1 = vj / aj + aj / jerk;
            let cruise = (1.0 - t1 / (split * duration)).clamp(0.0, 0.85);
            let aj = if rng.uniform(0.0, 1.0) < 0.5 { aj } else { -aj };
            let start = rng.uniform(-1.5, 1.5);
            match Profile::bang_bang(start, duration, jerk, aj, split, cruise) {
                Ok(p) => joints.push(p),
                Err(_) => break,
            }
        }
        if joints.len() == dof {
            let r = (rng.next_u64() % dof.max(1) as u64) as usize;
            joints.rotate_left(r);
            return Ok(joints);
        }
    }
    Err(Error::InvalidSetting {
        name: "duration",
        value: duration,
        reason: "no feasible time-optimal-like motion for this duration and jerk bound",
    })
}

/// Samples several profiles of one duration as a multi-joint trajectory at period `dt`, with
/// the last sample exactly at the end (the sampling [`DecodeOptions::sample_times`] uses).
pub fn sample(profiles: &[Profile], dt: f64) -> Trajectory {
    let duration = profiles.first().map_or(0.0, Profile::duration);
    let times = DecodeOptions {
        dt,
        tau: 1.0,
        tail: 0.0,
    }
    .sample_times(duration);
    let nj = profiles.len();
    let mut t = Trajectory {
        dof: nj,
        q: Vec::with_capacity(times.len() * nj),
        qd: Vec::with_capacity(times.len() * nj),
        qdd: Vec::with_capacity(times.len() * nj),
        jerk: Vec::with_capacity(times.len() * nj),
        times,
    };
    for &tk in &t.times {
        for p in profiles {
            // The final sample is the rest state at the goal.
            let [q, v, a, j] = if tk >= duration {
                let e = p.eval(duration + 1.0);
                [e[0], 0.0, 0.0, 0.0]
            } else {
                p.eval(tk)
            };
            t.q.push(q);
            t.qd.push(v);
            t.qdd.push(a);
            t.jerk.push(j);
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_optimal_like_is_deterministic_and_within_bounds() {
        let a = time_optimal_like(3, 6, 0.3, 5000.0).unwrap();
        let b = time_optimal_like(3, 6, 0.3, 5000.0).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 6);
        let t = sample(&a, 0.004);
        let peak = t.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!((20.0..=160.0 + 1e-9).contains(&peak), "{peak}");
        assert!(t.jerk.iter().all(|j| j.abs() <= 5000.0));
        assert!(t.qd.iter().all(|v| v.abs() <= 10.0 + 1e-9));
    }

    #[test]
    fn bang_bang_is_rest_to_rest_with_bounded_jerk() {
        let p = Profile::bang_bang(0.2, 0.5, 5000.0, 60.0, 0.4, 0.1).unwrap();
        assert!((p.duration() - 0.5).abs() < 1e-12);
        let end = p.eval(0.5 - 1e-12);
        assert!(end[1].abs() < 1e-8 && end[2].abs() < 1e-6, "{end:?}");
        // Continuity of acceleration: finite difference of velocity matches.
        for k in 1..100 {
            let t = k as f64 * 0.005;
            let e = p.eval(t);
            assert!(e[3].abs() <= 5000.0);
            let h = 1e-6;
            let fd = (p.eval(t + h)[1] - p.eval(t - h)[1]) / (2.0 * h);
            assert!((fd - e[2]).abs() < 1e-2, "{t} {fd} {}", e[2]);
        }
        assert!(Profile::bang_bang(0.0, 0.5, 5000.0, 1e4, 0.4, 0.0).is_err());
        let p = Profile::bang_bang_to(0.3, -1.2, 0.3, 5000.0, 0.45, 0.0).unwrap();
        assert!((p.goal() - (0.3 - 1.2)).abs() < 1e-9);
    }
}
