//! The time-parameterized result: the path and a piecewise profile `s(t)` that can be evaluated
//! exactly at any time.

use crate::Path;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::sync::Arc;
use tomp_traj::SampledTrajectory;

/// How the path parameter moves on one grid interval `[s_0, s_1]` (local time `τ ∈ [0, T]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Segment {
    /// Constant `s̈ = u` from `ṡ(0) = v0` (the TOPP-RA profile: `ṡ²` linear in `s`).
    ConstAccel {
        /// Initial `ṡ` (1/s).
        v0: f64,
        /// `s̈` (1/s²).
        u: f64,
    },
    /// `s̈ = u0 + k (s - s_0)` (acceleration linear in `s`, so `ṡ²` is quadratic in `s` and the
    /// path jerk `s⃛ = k ṡ` is bounded).
    LinearAccel {
        /// Initial `ṡ` (1/s).
        v0: f64,
        /// `s̈` at `s_0` (1/s²).
        u0: f64,
        /// `ds̈/ds` (1/s²).
        k: f64,
    },
    /// Start from rest with constant path jerk: `s = s_0 + α τ³`.
    PowerStart {
        /// `α` (1/s³).
        alpha: f64,
    },
    /// Stop at rest with constant path jerk: `s = s_1 - α (T - τ)³`.
    PowerEnd {
        /// `α` (1/s³).
        alpha: f64,
    },
}

/// `(S, C)` with `s(τ) - s_0 = v0 S(τ) + u0 C(τ)` for `s̈ = u0 + k (s - s_0)`, and their time
/// derivatives: `S' = C''`... returned as `(S, C, dS, dC)` where `dC = S`.
fn lin_basis(k: f64, tau: f64) -> (f64, f64, f64) {
    let z = k * tau * tau;
    if z.abs() < 1e-3 {
        // Series: S = τ (1 + z/6 + z²/120), C = τ²/2 (1 + z/12 + z²/360), dS = 1 + z/2 + z²/24.
        let s = tau * (1.0 + z / 6.0 + z * z / 120.0);
        let c = 0.5 * tau * tau * (1.0 + z / 12.0 + z * z / 360.0);
        let ds = 1.0 + z / 2.0 + z * z / 24.0;
        (s, c, ds)
    } else if k > 0.0 {
        let w = k.sqrt();
        let (sh, ch) = ((w * tau).sinh(), (w * tau).cosh());
        (sh / w, (ch - 1.0) / k, ch)
    } else {
        let w = (-k).sqrt();
        let (sn, cs) = ((w * tau).sin(), (w * tau).cos());
        (sn / w, (1.0 - cs) / (-k), cs)
    }
}

impl Segment {
    /// `(s - s_0, ṡ, s̈, s⃛)` at local time `τ` of a segment `[s_0, s_1]` of duration `big_t`.
    pub fn state(&self, tau: f64, width: f64, big_t: f64) -> [f64; 4] {
        match *self {
            Segment::ConstAccel { v0, u } => [v0 * tau + 0.5 * u * tau * tau, v0 + u * tau, u, 0.0],
            Segment::LinearAccel { v0, u0, k } => {
                let (s, c, ds) = lin_basis(k, tau);
                let ds_ = v0 * s + u0 * c;
                let v = v0 * ds + u0 * s;
                [ds_, v, u0 + k * ds_, k * v]
            }
            Segment::PowerStart { alpha } => [
                alpha * tau.powi(3),
                3.0 * alpha * tau * tau,
                6.0 * alpha * tau,
                6.0 * alpha,
            ],
            Segment::PowerEnd { alpha } => {
                let r = (big_t - tau).max(0.0);
                [
                    width - alpha * r.powi(3),
                    3.0 * alpha * r * r,
                    -6.0 * alpha * r,
                    6.0 * alpha,
                ]
            }
        }
    }

    /// Duration of the segment over a parameter width `width`, given `ṡ` at its end `v1` (used by
    /// the closed forms), or `None` if the motion does not reach the end.
    pub(crate) fn duration(&self, width: f64, v1: f64) -> Option<f64> {
        match *self {
            Segment::ConstAccel { v0, .. } => {
                let d = 2.0 * width / (v0 + v1);
                d.is_finite().then_some(d)
            }
            Segment::PowerStart { alpha } | Segment::PowerEnd { alpha } => {
                (alpha > 0.0).then(|| (width / alpha).cbrt())
            }
            Segment::LinearAccel { v0, .. } => {
                // Newton on s(τ) = width (ṡ > 0 inside a valid segment), safeguarded by bisection.
                if v0 + v1 <= 0.0 {
                    return None;
                }
                let (mut lo, mut hi) = (0.0, f64::INFINITY);
                let mut tau = 2.0 * width / (v0 + v1);
                for _ in 0..60 {
                    let [ds, v, _, _] = self.state(tau, width, 0.0);
                    let f = ds - width;
                    if f.abs() <= 1e-14 * width {
                        return Some(tau);
                    }
                    if f < 0.0 {
                        lo = tau;
                    } else {
                        hi = tau;
                    }
                    let mut next = if v > 0.0 { tau - f / v } else { f64::NAN };
                    if !(next > lo && next < hi) {
                        next = if hi.is_finite() {
                            0.5 * (lo + hi)
                        } else {
                            2.0 * tau
                        };
                    }
                    tau = next;
                }
                (hi - lo <= 1e-9 * tau).then_some(tau)
            }
        }
    }
}

/// A rest-to-rest, time-parameterized motion along a [`Path`]: the grid `s_i`, the profile
/// segment on each grid interval and the times at which they start.
#[derive(Clone, Debug)]
pub struct Trajectory {
    path: Arc<dyn Path>,
    /// Grid `s_0 = 0 < … < s_N = 1`, length `N + 1`.
    pub grid: Vec<f64>,
    /// Times `t_i` at which the motion passes `s_i`, length `N + 1`; `t_0 = 0`, `t_N` = duration (s).
    pub times: Vec<f64>,
    /// Segment `i` covers `[s_i, s_{i+1}]`, length `N`.
    pub segments: Vec<Segment>,
    scratch: [Vec<f64>; 4],
}

impl Trajectory {
    /// Builds a trajectory from segments; `v` is `ṡ` at the grid points (for the closed-form
    /// durations). `None` if a segment does not reach its end.
    pub(crate) fn new(
        path: Arc<dyn Path>,
        grid: Vec<f64>,
        segments: Vec<Segment>,
        v: &[f64],
    ) -> Option<Self> {
        let mut times = Vec::with_capacity(grid.len());
        times.push(0.0);
        for (i, seg) in segments.iter().enumerate() {
            let d = seg.duration(grid[i + 1] - grid[i], v[i + 1])?;
            if !(d.is_finite() && d >= 0.0) {
                return None;
            }
            times.push(times[i] + d);
        }
        let n = path.dof();
        Some(Self {
            path,
            grid,
            times,
            segments,
            scratch: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        })
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        *self.times.last().unwrap_or(&0.0)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.path.dof()
    }

    /// The geometric path.
    pub fn path(&self) -> &dyn Path {
        self.path.as_ref()
    }

    /// Path state `(s, ṡ, s̈, s⃛)` at time `t` (clamped to `[0, duration]`).
    pub fn path_state(&self, t: f64) -> [f64; 4] {
        let t = t.clamp(0.0, self.duration());
        let n = self.segments.len();
        let i = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 1);
        let big_t = self.times[i + 1] - self.times[i];
        let w = self.grid[i + 1] - self.grid[i];
        let [ds, v, a, j] = self.segments[i].state(t - self.times[i], w, big_t);
        [
            (self.grid[i] + ds).clamp(self.grid[i], self.grid[i + 1]),
            v.max(0.0),
            a,
            j,
        ]
    }

    /// Joint position, velocity, acceleration and jerk at time `t` into slices of length `dof`:
    /// `q̇ = q' ṡ`, `q̈ = q' s̈ + q'' ṡ²`, `q⃛ = q' s⃛ + 3 q'' ṡ s̈ + q''' ṡ³`.
    pub fn at_time(
        &mut self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
        jerk: &mut [f64],
    ) {
        let state = self.path_state(t);
        let [_, d1, d2, d3] = &mut self.scratch;
        let d = [&mut d1[..], &mut d2[..], &mut d3[..]];
        joint_state(self.path.as_ref(), state, d, [q, qd, qdd, jerk]);
    }

    /// [`Trajectory::at_time`] at every grid time, without the scratch of `&mut self`:
    /// `(q, qd, qdd)`, sample-major.
    fn grid_states(&self) -> [Vec<f64>; 3] {
        let n = self.dof();
        let mut out = [Vec::new(), Vec::new(), Vec::new()];
        let mut s = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for &t in &self.times {
            self.state_with(t, &mut s);
            for (o, v) in out.iter_mut().zip(&s) {
                o.extend_from_slice(v);
            }
        }
        out
    }

    /// `(q, qd, qdd, jerk)` at time `t` into `s` (four slices of length dof), with scratch of
    /// its own.
    fn state_with(&self, t: f64, s: &mut [Vec<f64>; 4]) {
        let n = self.dof();
        let (mut d1, mut d2, mut d3) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let d = [&mut d1[..], &mut d2[..], &mut d3[..]];
        let out = s.each_mut().map(|v| &mut v[..]);
        joint_state(self.path.as_ref(), self.path_state(t), d, out);
    }

    /// Samples every `dt` seconds from 0, plus the end: `(times, q, qd, qdd)`, each row `dof` values,
    /// sample-major.
    pub fn sample(&mut self, dt: f64) -> Samples {
        let big_t = self.duration();
        let n = self.dof();
        let count = (big_t / dt).ceil() as usize;
        let mut out = Samples::default();
        let (mut q, mut qd, mut qdd, mut jk) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..=count {
            let t = (k as f64 * dt).min(big_t);
            self.at_time(t, &mut q, &mut qd, &mut qdd, &mut jk);
            out.t.push(t);
            out.q.extend_from_slice(&q);
            out.qd.extend_from_slice(&qd);
            out.qdd.extend_from_slice(&qdd);
            out.jerk.extend_from_slice(&jk);
            if t >= big_t {
                break;
            }
        }
        out
    }
}

/// The joint state `[q, q̇, q̈, q⃛]` of the path state `[s, ṡ, s̈, s⃛]`: `q̇ = q' ṡ`,
/// `q̈ = q' s̈ + q'' ṡ²`, `q⃛ = q' s⃛ + 3 q'' ṡ s̈ + q⁽³⁾ ṡ³`, with `d` the scratch for the path
/// derivatives (slices of length dof, like the outputs).
fn joint_state(
    path: &dyn Path,
    [s, v, a, j]: [f64; 4],
    [d1, d2, d3]: [&mut [f64]; 3],
    [q, qd, qdd, jerk]: [&mut [f64]; 4],
) {
    path.eval(s, q, d1, d2, d3);
    for k in 0..q.len() {
        qd[k] = d1[k] * v;
        qdd[k] = d1[k] * a + d2[k] * v * v;
        jerk[k] = d1[k] * j + 3.0 * d2[k] * v * a + d3[k] * v * v * v;
    }
}

/// The grid points (the times the motion passes `s_i`) and, between and at them, the state of
/// the path and profile ([`Trajectory::at_time`]); the states at the grid points are computed
/// on each call.
impl SampledTrajectory for Trajectory {
    fn dof(&self) -> usize {
        Trajectory::dof(self)
    }

    fn duration(&self) -> f64 {
        Trajectory::duration(self)
    }

    fn len(&self) -> usize {
        self.times.len()
    }

    fn times(&self) -> Cow<'_, [f64]> {
        Cow::Borrowed(&self.times)
    }

    fn positions(&self) -> Cow<'_, [f64]> {
        let [q, _, _] = self.grid_states();
        Cow::Owned(q)
    }

    fn velocities(&self) -> Cow<'_, [f64]> {
        let [_, qd, _] = self.grid_states();
        Cow::Owned(qd)
    }

    fn accelerations(&self) -> Cow<'_, [f64]> {
        let [_, _, qdd] = self.grid_states();
        Cow::Owned(qdd)
    }

    fn state_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.dof();
        let mut s = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        self.state_with(t, &mut s);
        q.copy_from_slice(&s[0]);
        qd.copy_from_slice(&s[1]);
        qdd.copy_from_slice(&s[2]);
    }
}

/// A trajectory sampled in time, sample-major (`q[k * dof + j]`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Samples {
    /// Sample times (s); the last is the duration.
    pub t: Vec<f64>,
    /// Positions (rad or m).
    pub q: Vec<f64>,
    /// Velocities (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations (rad/s²).
    pub qdd: Vec<f64>,
    /// Analytic jerks (rad/s³; zero inside TOPP-RA's constant-`s̈` segments, whose acceleration jumps
    /// at the grid points instead).
    pub jerk: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trait's states are [`Trajectory::at_time`]'s, at the grid times and between them.
    #[test]
    fn the_trait_is_at_time_without_scratch() {
        let path: Arc<dyn Path> =
            Arc::new(crate::StraightLine::new(&[0.0, 1.0], &[0.5, -1.0]).unwrap());
        // s̈ = 8 from rest to s = 0.5, then -8 to rest at s = 1.
        let (u, grid) = (8.0, vec![0.0, 0.5, 1.0]);
        let v1 = (2.0 * u * 0.5_f64).sqrt();
        let segments = vec![
            Segment::ConstAccel { v0: 0.0, u },
            Segment::ConstAccel { v0: v1, u: -u },
        ];
        let mut tr = Trajectory::new(path, grid, segments, &[0.0, v1, 0.0]).unwrap();
        let n = 2;
        let (mut q, mut qd, mut qdd, mut jk) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let k = SampledTrajectory::len(&tr);
        assert_eq!((k, SampledTrajectory::dof(&tr)), (3, 2));
        let (times, pos) = (
            tr.times.clone(),
            SampledTrajectory::positions(&tr).into_owned(),
        );
        for (i, &t) in times.iter().enumerate() {
            tr.at_time(t, &mut q, &mut qd, &mut qdd, &mut jk);
            assert_eq!(&pos[i * n..(i + 1) * n], &q[..]);
        }
        for t in [0.0, 0.1, 0.3, tr.duration()] {
            tr.at_time(t, &mut q, &mut qd, &mut qdd, &mut jk);
            let s = SampledTrajectory::state(&tr, t);
            assert_eq!(
                (s.q, s.qd, s.qdd),
                (q.clone(), qd.clone(), qdd.clone()),
                "{t}"
            );
        }
    }

    #[test]
    fn linear_accel_segment_conserves_sd_squared() {
        // ṡ² = v0² + 2 u0 σ + k σ² along the segment, for k of both signs and nearly zero.
        for &k in &[-30.0, -1e-6, 0.0, 1e-6, 45.0] {
            let seg = Segment::LinearAccel {
                v0: 2.0,
                u0: 3.0,
                k,
            };
            let w = 0.05;
            let v1 = (4.0 + 2.0 * 3.0 * w + k * w * w).sqrt();
            let big_t = seg.duration(w, v1).unwrap();
            let [ds, v, _, _] = seg.state(big_t, w, big_t);
            assert!((ds - w).abs() < 1e-13, "k {k}");
            assert!((v - v1).abs() < 1e-10, "k {k}: {v} vs {v1}");
            for f in [0.2, 0.5, 0.9] {
                let [ds, v, a, _] = seg.state(f * big_t, w, big_t);
                assert!((v * v - (4.0 + 6.0 * ds + k * ds * ds)).abs() < 1e-10);
                assert!((a - (3.0 + k * ds)).abs() < 1e-12);
            }
        }
    }
}
