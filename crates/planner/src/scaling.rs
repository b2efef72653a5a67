//! Torque check and time scaling ("prolonging").
//!
//! Slowing a trajectory down by a factor $s \ge 1$, $\tilde q(t) = q(t/s)$, divides velocities by
//! $s$ and accelerations by $s^2$. Inverse dynamics is quadratic in the time derivatives apart from
//! gravity and friction, so with
//!
//! $$ a_k = M(q_k)\,\ddot q_k + C(q_k, \dot q_k)\,\dot q_k \;(\text{armature included}),\qquad g_k = g(q_k) $$
//!
//! computed once per sample, the torque of the slowed trajectory is exactly
//!
//! $$ \tau_k(s) = a_k / s^2 + g_k + \tau_f(\dot q_k / s), $$
//!
//! with $\tau_f$ the friction model. Finding the smallest admissible $s$ therefore needs one RNEA
//! per sample, not one per trial factor. The final, chosen trajectory is still decoded and checked
//! with the full RNEA at every output sample by the planner.

use tomp_dynamics::{Data, Friction, Model};

/// The factors aim this far (relative) under the speed limits: a factor that puts the fastest
/// sample exactly on its limit leaves it a rounding error over, or a re-decoded sample nearer
/// the peak over (measured on the UR5e cell's slowest plans: a decode and a full check more in
/// most of them).
const VELOCITY_GUARD: f64 = 1e-4;

/// Regula falsi steps of [`TorqueSplit::refine_root`] at most.
const ROOT_STEPS: usize = 8;

/// [`TorqueSplit::refine_root`] stops once the peak is this close under the allowed one.
const ROOT_TOLERANCE: f64 = 1e-9;

/// Per-sample split of the torque into its time-scaling classes; sized once, reused.
#[derive(Clone, Debug)]
pub struct TorqueSplit {
    nv: usize,
    /// `a_k`, row-major (samples, nv), N·m.
    inertial: Vec<f64>,
    /// `g_k`, row-major (samples, nv), N·m.
    gravity: Vec<f64>,
    /// `qd_k`, row-major (samples, nv), rad/s.
    velocity: Vec<f64>,
    samples: usize,
    fric_buf: Vec<f64>,
    qd_buf: Vec<f64>,
}

impl TorqueSplit {
    /// Scratch for up to `capacity` samples of an `nv`-joint robot.
    pub fn new(nv: usize, capacity: usize) -> Self {
        Self {
            nv,
            inertial: Vec::with_capacity(capacity * nv),
            gravity: Vec::with_capacity(capacity * nv),
            velocity: Vec::with_capacity(capacity * nv),
            samples: 0,
            fric_buf: vec![0.0; nv],
            qd_buf: vec![0.0; nv],
        }
    }

    /// Fills the split for samples `q, qd, qdd` (row-major, `nv` per row). `rigid` must be the
    /// robot model with friction switched off (payload set); `data` its workspace. Four samples
    /// per RNEA pass ([`tomp_dynamics::rnea4`]): the torque, then the gravity
    /// ([`tomp_dynamics::gravity4`]); the last few samples one by one.
    pub fn compute(&mut self, rigid: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.compute_with(rigid, data, [q, qd, qdd], &[]);
    }

    /// [`TorqueSplit::compute`] given the rigid torques (friction off) of the first
    /// `known.len() / nv` samples, a multiple of [`tomp_dynamics::LANES`] (what
    /// [`tomp_dynamics::rnea4_rigid`] gave the full check of the same samples): only the
    /// gravity is computed for those, bit for bit the same split.
    pub fn compute_with(
        &mut self,
        rigid: &Model,
        data: &mut Data,
        [q, qd, qdd]: [&[f64]; 3],
        known: &[f64],
    ) {
        use tomp_dynamics::LANES;
        debug_assert!(matches!(rigid.friction, Friction::Off));
        let n = self.nv;
        self.samples = q.len() / n;
        let len = self.samples * n;
        self.velocity.clear();
        self.velocity.extend_from_slice(qd);
        // Every entry is written below: no zeroing first.
        for v in [&mut self.inertial, &mut self.gravity] {
            v.resize(len, 0.0);
        }
        let batched = self.samples / LANES * LANES;
        let have = known.len().min(batched * n) / (LANES * n) * (LANES * n);
        self.inertial[..have].copy_from_slice(&known[..have]);
        for k in (0..batched).step_by(LANES) {
            let r = k * n..(k + LANES) * n;
            if r.end > have {
                tomp_dynamics::rnea4(
                    rigid,
                    data,
                    &q[r.clone()],
                    &qd[r.clone()],
                    &qdd[r.clone()],
                    &mut self.inertial[r.clone()],
                );
            }
            tomp_dynamics::gravity4(rigid, data, &q[r.clone()], &mut self.gravity[r]);
        }
        for k in batched..self.samples {
            let r = k * n..(k + 1) * n;
            let g = tomp_dynamics::gravity(rigid, data, &q[r.clone()]);
            self.gravity[r.clone()].copy_from_slice(g);
            let tau =
                tomp_dynamics::rnea(rigid, data, &q[r.clone()], &qd[r.clone()], &qdd[r.clone()]);
            self.inertial[r].copy_from_slice(tau);
        }
        for (a, g) in self.inertial.iter_mut().zip(&self.gravity) {
            *a -= g;
        }
    }

    /// Largest `|tau_j(s)| / limit_j` over samples and joints, friction from `model` (its own
    /// friction mode), for time-scaling factor `s`.
    pub fn peak_utilization(&mut self, model: &Model, limits: &[f64], s: f64) -> f64 {
        self.peak_utilization_in(0..self.samples, model, limits, s)
    }

    /// [`TorqueSplit::peak_utilization`] over the samples in `range` only.
    fn peak_utilization_in(
        &mut self,
        range: std::ops::Range<usize>,
        model: &Model,
        limits: &[f64],
        s: f64,
    ) -> f64 {
        let n = self.nv;
        let inv2 = 1.0 / (s * s);
        let mut peak: f64 = 0.0;
        for k in range {
            let r = k * n..(k + 1) * n;
            for (d, v) in self.qd_buf.iter_mut().zip(&self.velocity[r.clone()]) {
                *d = v / s;
            }
            tomp_dynamics::friction_torque(model, &self.qd_buf, &mut self.fric_buf);
            for j in 0..n {
                let t =
                    self.inertial[k * n + j] * inv2 + self.gravity[k * n + j] + self.fric_buf[j];
                peak = peak.max(t.abs() / limits[j]);
            }
        }
        peak
    }

    /// Largest `|qd_j| / vmax_j` at `s = 1`.
    pub fn peak_velocity_utilization(&self, vmax: &[f64]) -> f64 {
        self.peak_velocity_in(0..self.samples, vmax)
    }

    fn peak_velocity_in(&self, range: std::ops::Range<usize>, vmax: &[f64]) -> f64 {
        let n = self.nv;
        let mut peak: f64 = 0.0;
        for (i, v) in self.velocity[range.start * n..range.end * n]
            .iter()
            .enumerate()
        {
            peak = peak.max(v.abs() / vmax[i % n]);
        }
        peak
    }

    /// Number of samples in the split.
    pub fn len(&self) -> usize {
        self.samples
    }

    /// True when the split holds no samples.
    pub fn is_empty(&self) -> bool {
        self.samples == 0
    }

    /// [`TorqueSplit::min_scale`] for sample `k` alone: the slow-down that sample needs.
    #[allow(clippy::too_many_arguments)]
    pub fn min_scale_at(
        &mut self,
        k: usize,
        model: &Model,
        limits: &[f64],
        vmax: &[f64],
        allowed: f64,
        s_max: f64,
        tol: f64,
    ) -> Option<f64> {
        self.min_scale_over(k..k + 1, model, limits, vmax, allowed, 1.0, s_max, tol)
    }

    /// Smallest `s` in `[1, s_max]` with peak torque utilisation at most `allowed` and velocity
    /// utilisation at most 1, or `None` if even `s_max` fails.
    ///
    /// Feasibility need not be monotone in `s` (gravity and friction do not scale), so the search
    /// first walks a geometric grid to the first feasible factor, then bisects the bracket below it
    /// to relative width `tol` and finds the root in that bracket (`refine_root`): the factor
    /// moves continuously with the samples. The returned factor is always one that was evaluated
    /// feasible.
    pub fn min_scale(
        &mut self,
        model: &Model,
        limits: &[f64],
        vmax: &[f64],
        allowed: f64,
        s_max: f64,
        tol: f64,
    ) -> Option<f64> {
        self.min_scale_in(model, limits, vmax, allowed, 1.0, s_max, tol)
    }

    /// As [`TorqueSplit::min_scale`] over `[s_min, s_max]`: with `s_min < 1` the motion may also
    /// be sped up (the smallest feasible factor is returned, `s_min` itself when that is
    /// feasible). `s = 1` reproduces the decoded samples, so a feasible decode always has an
    /// answer `<= 1`.
    #[allow(clippy::too_many_arguments)]
    pub fn min_scale_in(
        &mut self,
        model: &Model,
        limits: &[f64],
        vmax: &[f64],
        allowed: f64,
        s_min: f64,
        s_max: f64,
        tol: f64,
    ) -> Option<f64> {
        self.min_scale_over(
            0..self.samples,
            model,
            limits,
            vmax,
            allowed,
            s_min,
            s_max,
            tol,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn min_scale_over(
        &mut self,
        range: std::ops::Range<usize>,
        model: &Model,
        limits: &[f64],
        vmax: &[f64],
        allowed: f64,
        s_min: f64,
        s_max: f64,
        tol: f64,
    ) -> Option<f64> {
        let s_vel = self.peak_velocity_in(range.clone(), vmax) * (1.0 + VELOCITY_GUARD);
        let ok = |this: &mut Self, s: f64| {
            s >= s_vel && this.peak_utilization_in(range.clone(), model, limits, s) <= allowed
        };
        let mut lo = s_min;
        let mut hi = s_vel.max(s_min);
        if ok(self, hi) {
            if hi == s_min {
                return Some(s_min);
            }
        } else {
            let mut found = false;
            while hi < s_max {
                lo = hi;
                hi = (hi * 1.05).min(s_max);
                if ok(self, hi) {
                    found = true;
                    break;
                }
            }
            if !found {
                return None;
            }
        }
        while hi / lo - 1.0 > tol {
            let mid = 0.5 * (lo + hi);
            if ok(self, mid) { hi = mid } else { lo = mid }
        }
        Some(self.refine_root(range, model, limits, allowed, (lo, hi), s_vel))
    }

    /// The bracket `(lo, hi)` of the bisection (`hi` feasible, `lo` not) narrowed to the root
    /// itself, so that the factor is a continuous function of the samples: the bisection alone
    /// leaves it on a grid of relative step `tol`, and a torque moved by a hair then moves the
    /// factor by a whole step (a duration cliff of up to `tol`).
    ///
    /// The velocity bound is exact: when `s_vel` lies in the bracket and its torque is within,
    /// it is the answer. Otherwise the root of \(f(s) = u(s) - \text{allowed}\) (\(u\) the peak
    /// utilisation) is found by regula falsi in \(x = 1/s^2\), in which the rigid torque
    /// \(a_k x + g_k\) is affine and the viscous friction \(\propto \sqrt x\) nearly so: one
    /// (sample, joint) setting the peak makes the first step land within rounding of the root.
    /// The Illinois rule (the retained end's value halved) keeps the convergence superlinear when
    /// the peak changes sample inside the bracket. Returns a factor evaluated feasible.
    #[allow(clippy::too_many_arguments)]
    fn refine_root(
        &mut self,
        range: std::ops::Range<usize>,
        model: &Model,
        limits: &[f64],
        allowed: f64,
        (mut lo, mut hi): (f64, f64),
        s_vel: f64,
    ) -> f64 {
        let f = |this: &mut Self, s: f64| {
            this.peak_utilization_in(range.clone(), model, limits, s) - allowed
        };
        if lo < s_vel && s_vel <= hi {
            if f(self, s_vel) <= 0.0 {
                return s_vel;
            }
            lo = s_vel;
        }
        let (mut f_lo, mut f_hi) = (f(self, lo), f(self, hi));
        if !(f_lo > 0.0 && f_hi <= 0.0) {
            return hi;
        }
        let mut side = 0i8;
        for _ in 0..ROOT_STEPS {
            if f_hi > -ROOT_TOLERANCE || hi / lo - 1.0 < 1e-12 {
                break;
            }
            let (x_lo, x_hi) = (1.0 / (lo * lo), 1.0 / (hi * hi));
            let x = x_hi + (x_lo - x_hi) * (-f_hi / (f_lo - f_hi));
            let s = (1.0 / x.sqrt()).clamp(lo, hi);
            if !(s > lo && s < hi) {
                break;
            }
            let v = f(self, s);
            if v <= 0.0 {
                (hi, f_hi) = (s, v);
                if side == 1 {
                    f_lo *= 0.5;
                }
                side = 1;
            } else {
                (lo, f_lo) = (s, v);
                if side == -1 {
                    f_hi *= 0.5;
                }
                side = -1;
            }
        }
        hi
    }
}
