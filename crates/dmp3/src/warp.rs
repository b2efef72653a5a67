//! Local time warping: a smooth slow-down of parts of a motion, the rest kept at its own pace.
//!
//! A uniform time scaling \(\tau\) stretches the whole motion; a torque peak in the first
//! speed-up then costs the cruise and the slow-down too. A warp stretches the normalised time
//! \(s \in [0, 1]\) locally: with the stretch \(w(s) \ge 1\), the physical time is
//!
//! \[ t(s) = \theta \int_0^s w(v)\,dv, \qquad \theta = \tau T, \]
//!
//! so the warped motion \(q(t) = g + e(s(t))\) has
//! \(\dot s = 1 / (\theta w)\), \(\ddot s = -w' / (\theta^2 w^3)\),
//! \(\dddot s = (3 w'^2 - w\,w'') / (\theta^3 w^5)\) and, by the chain rule,
//! \(\dot q = e'\dot s\), \(\ddot q = e''\dot s^2 + e'\ddot s\),
//! \(\dddot q = e'''\dot s^3 + 3 e''\dot s\ddot s + e'\dddot s\).
//! Where \(w\) is constant the motion is the uniformly scaled one (velocity \(/w\),
//! acceleration \(/w^2\)); the path \(e(s)\), the start and the goal at rest are unchanged.
//!
//! \(w = 1 + \sum_c h_c P_c(s)\): each [`WarpSegment`] is a plateau of height \(h_c\) on
//! \([a_c, b_c]\) with quintic smoothstep ramps \(S(u) = 10u^3 - 15u^4 + 6u^5\) of width \(r_c\) on
//! both sides, so \(w\) is \(C^2\) and the warped jerk continuous. \(\int_0^s w\) has a closed
//! form and \(s(t)\) is found by safeguarded Newton steps (\(t(s)\) is strictly increasing).

use serde::{Deserialize, Serialize};

use crate::Error;

/// One local slow-down: stretch `1 + height` on `[start, end]` (normalised time), smooth ramps of
/// width `ramp` outside it (the ramps may reach past 0 or 1; only `[0, 1]` is used).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WarpSegment {
    /// Plateau start (normalised time).
    pub start: f64,
    /// Plateau end (>= `start`).
    pub end: f64,
    /// Ramp width on each side (> 0).
    pub ramp: f64,
    /// Extra stretch on the plateau (>= 0): the motion is `1 + height` times slower there.
    pub height: f64,
}

/// Quintic smoothstep on [0, 1]: value, first and second derivative, and its integral from 0.
#[inline]
fn smooth(u: f64) -> (f64, f64, f64, f64) {
    if u <= 0.0 {
        return (0.0, 0.0, 0.0, 0.0);
    }
    if u >= 1.0 {
        return (1.0, 0.0, 0.0, 0.5 + (u - 1.0));
    }
    let (u2, u3) = (u * u, u * u * u);
    let v = u3 * (10.0 - 15.0 * u + 6.0 * u2);
    let d1 = 30.0 * u2 * (1.0 - u) * (1.0 - u);
    let d2 = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u);
    let int = u2 * u2 * (2.5 - 3.0 * u + u2);
    (v, d1, d2, int)
}

impl WarpSegment {
    /// `(P, P', P'')` at `s`.
    fn profile(&self, s: f64) -> (f64, f64, f64) {
        let r = self.ramp;
        if s < self.start {
            let (v, d1, d2, _) = smooth((s - (self.start - r)) / r);
            (v, d1 / r, d2 / (r * r))
        } else if s <= self.end {
            (1.0, 0.0, 0.0)
        } else {
            let (v, d1, d2, _) = smooth((self.end + r - s) / r);
            (v, -d1 / r, d2 / (r * r))
        }
    }

    /// \(\int_{-\infty}^s P\).
    fn integral(&self, s: f64) -> f64 {
        let r = self.ramp;
        let a = self.start - r;
        if s <= self.start {
            return r * smooth((s - a) / r).3;
        }
        let up = 0.5 * r;
        if s <= self.end {
            return up + (s - self.start);
        }
        // Falling ramp: integral of S((end + r - v) / r) from end to s = r (1/2 - I((end + r - s) / r)).
        let x = ((self.end + r - s) / r).max(0.0);
        up + (self.end - self.start) + r * (0.5 - smooth(x).3)
    }
}

/// A stretch profile \(w(s)\) of the normalised time, the sum of [`WarpSegment`]s; empty = no
/// warp. Capacity is reserved by [`TimeWarp::with_capacity`]; `push` beyond it allocates.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeWarp {
    /// The segments (their stretches add up).
    pub segments: Vec<WarpSegment>,
}

impl TimeWarp {
    /// An empty warp with room for `n` segments.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            segments: Vec::with_capacity(n),
        }
    }

    /// True when there is nothing to warp.
    pub fn is_empty(&self) -> bool {
        self.segments.iter().all(|g| g.height == 0.0)
    }

    /// Removes every segment (keeps the capacity).
    pub fn clear(&mut self) {
        self.segments.clear();
    }

    /// Rejects ramps that are not positive, plateaus that end before they start, negative or
    /// non-finite heights.
    pub fn validate(&self) -> Result<(), Error> {
        for (index, g) in self.segments.iter().enumerate() {
            let ok = g.start.is_finite()
                && g.end.is_finite()
                && g.end >= g.start
                && g.ramp.is_finite()
                && g.ramp > 0.0
                && g.height.is_finite()
                && g.height >= 0.0;
            if !ok {
                return Err(Error::BadWarpSegment {
                    index,
                    start: g.start,
                    end: g.end,
                    ramp: g.ramp,
                    height: g.height,
                });
            }
        }
        Ok(())
    }

    /// `(w, w', w'')` at `s`.
    pub fn stretch(&self, s: f64) -> (f64, f64, f64) {
        let (mut w, mut d1, mut d2) = (1.0, 0.0, 0.0);
        for g in &self.segments {
            let (p, p1, p2) = g.profile(s);
            w += g.height * p;
            d1 += g.height * p1;
            d2 += g.height * p2;
        }
        (w, d1, d2)
    }

    /// \(u(s) = \int_0^s w\): the elapsed time in units of \(\theta\).
    pub fn elapsed(&self, s: f64) -> f64 {
        let mut u = s;
        for g in &self.segments {
            u += g.height * (g.integral(s) - g.integral(0.0));
        }
        u
    }

    /// Each segment's \(\int_{-\infty}^0 P\) into `base` (what [`TimeWarp::elapsed`]
    /// subtracts), and the total \(u(1)\): the parts of [`TimeWarp::phase_at_with`] that do not
    /// depend on the sample.
    pub(crate) fn prepare(&self, base: &mut Vec<f64>) -> f64 {
        base.clear();
        base.extend(self.segments.iter().map(|g| g.integral(0.0)));
        self.elapsed_with(1.0, base)
    }

    /// [`TimeWarp::elapsed`] with the bases of [`TimeWarp::prepare`] (the same arithmetic).
    fn elapsed_with(&self, s: f64, base: &[f64]) -> f64 {
        let mut u = s;
        for (g, b) in self.segments.iter().zip(base) {
            u += g.height * (g.integral(s) - b);
        }
        u
    }

    /// \(u(1)\): the warped duration over the unwarped one.
    pub fn total(&self) -> f64 {
        self.elapsed(1.0)
    }

    /// The normalised time \(s \in [0, 1]\) at elapsed time `u` (units of \(\theta\)), starting
    /// the Newton iteration from `guess` (the previous sample's \(s\), say).
    pub fn phase_at(&self, u: f64, guess: f64) -> f64 {
        self.phase_at_by(u, guess, self.total(), |s| self.elapsed(s))
    }

    /// [`TimeWarp::phase_at`] with what [`TimeWarp::prepare`] gave (`total`, `base`): the same
    /// iterates, without recomputing the sample-independent parts.
    pub(crate) fn phase_at_with(&self, u: f64, guess: f64, total: f64, base: &[f64]) -> f64 {
        self.phase_at_by(u, guess, total, |s| self.elapsed_with(s, base))
    }

    #[inline(always)]
    fn phase_at_by(&self, u: f64, guess: f64, total: f64, elapsed: impl Fn(f64) -> f64) -> f64 {
        if u <= 0.0 {
            return 0.0;
        }
        if u >= total {
            return 1.0;
        }
        // Bracket [lo, hi] kept for safety; Newton on u(s) - u (u' = w >= 1, bounded w').
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let mut s = guess.clamp(0.0, 1.0);
        for _ in 0..60 {
            let f = elapsed(s) - u;
            if f.abs() <= 1e-14 {
                break;
            }
            if f > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            let (w, _, _) = self.stretch(s);
            let mut next = s - f / w;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            s = next;
        }
        s
    }

    /// `(s_dot, s_ddot, s_dddot)` at `s` for the base scale `theta` (s).
    pub fn rates(&self, s: f64, theta: f64) -> (f64, f64, f64) {
        let (w, w1, w2) = self.stretch(s);
        let it = 1.0 / theta;
        let iw = 1.0 / w;
        let sd = it * iw;
        let sdd = -w1 * it * it * iw * iw * iw;
        let sddd = (3.0 * w1 * w1 - w * w2) * it * it * it * iw.powi(5);
        (sd, sdd, sddd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn warp() -> TimeWarp {
        TimeWarp {
            segments: vec![
                WarpSegment {
                    start: 0.1,
                    end: 0.25,
                    ramp: 0.08,
                    height: 0.3,
                },
                WarpSegment {
                    start: 0.7,
                    end: 0.75,
                    ramp: 0.1,
                    height: 0.12,
                },
                WarpSegment {
                    start: -0.05,
                    end: 0.02,
                    ramp: 0.04,
                    height: 0.2,
                },
            ],
        }
    }

    #[test]
    fn elapsed_is_the_integral_of_the_stretch() {
        // Composite Simpson on a fine grid against the closed form.
        let w = warp();
        let n = 20_000;
        let h = 1.0 / n as f64;
        let mut acc = 0.0;
        for i in 0..n {
            let (a, b) = (i as f64 * h, (i + 1) as f64 * h);
            let m = 0.5 * (a + b);
            acc += h / 6.0 * (w.stretch(a).0 + 4.0 * w.stretch(m).0 + w.stretch(b).0);
            if (i + 1) % 2_000 == 0 {
                assert!(
                    (acc - w.elapsed(b)).abs() < 1e-10,
                    "s = {b}: {acc} vs {}",
                    w.elapsed(b)
                );
            }
        }
        // Plateau and ramps: 1 + 0.3 (0.15 + 0.08) + 0.12 (0.05 + 0.1) + 0.2 * (part in [0, 1]).
        let third = 0.2 * (0.02 + 0.5 * 0.04);
        assert!((w.total() - (1.0 + 0.3 * 0.23 + 0.12 * 0.15 + third)).abs() < 1e-12);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let w = warp();
        let h = 1e-6;
        // Off the segment edges, where w''' jumps and central differences of w' lose accuracy.
        for i in 1..200 {
            let s = i as f64 / 200.0 + 0.0013;
            let (_, d1, d2) = w.stretch(s);
            let fd1 = (w.stretch(s + h).0 - w.stretch(s - h).0) / (2.0 * h);
            let fd2 = (w.stretch(s + h).1 - w.stretch(s - h).1) / (2.0 * h);
            assert!(
                (d1 - fd1).abs() < 1e-5 * (1.0 + d1.abs()),
                "s = {s}: {d1} vs {fd1}"
            );
            assert!(
                (d2 - fd2).abs() < 1e-4 * (1.0 + d2.abs()),
                "s = {s}: {d2} vs {fd2}"
            );
        }
    }

    #[test]
    fn phase_inverts_elapsed_and_rates_are_its_derivatives() {
        let w = warp();
        let theta = 0.4;
        let total = w.total();
        let mut guess = 0.0;
        let dt = 1e-5;
        for i in 0..=500 {
            let u = total * i as f64 / 500.0;
            let s = w.phase_at(u, guess);
            assert!((w.elapsed(s) - u).abs() < 1e-13, "u = {u}");
            guess = s;
            if i > 0 && i < 500 {
                // s(t) with t = theta u: compare s_dot, s_ddot with differences in t.
                let t = theta * u;
                let p = |t: f64| w.phase_at(t / theta, s);
                let (sd, sdd, _) = w.rates(s, theta);
                let fd1 = (p(t + dt) - p(t - dt)) / (2.0 * dt);
                let fd2 = (p(t + dt) - 2.0 * s + p(t - dt)) / (dt * dt);
                assert!((sd - fd1).abs() < 1e-7 * sd.abs().max(1.0), "t = {t}");
                assert!(
                    (sdd - fd2).abs() < 1e-3 * (1.0 + sdd.abs()),
                    "t = {t}: {sdd} vs {fd2}"
                );
            }
        }
    }

    #[test]
    fn empty_warp_is_the_identity_and_bad_segments_are_refused() {
        let w = TimeWarp::default();
        assert!(w.is_empty());
        assert_eq!(w.total(), 1.0);
        assert_eq!(w.phase_at(0.37, 0.0), 0.37);
        assert_eq!(w.rates(0.5, 2.0), (0.5, 0.0, 0.0));
        let mut bad = warp();
        bad.segments[1].ramp = 0.0;
        assert!(bad.validate().is_err());
        let mut bad = warp();
        bad.segments[0].height = f64::NAN;
        assert!(bad.validate().is_err());
        assert!(warp().validate().is_ok());
    }
}
