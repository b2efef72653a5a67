//! Keeping a primitive's path inside joint limits and its speed under velocity limits by the
//! smallest change of its weights.
//!
//! A regression predicts weights with some error; where the true motion rides a joint limit or
//! cruises at a velocity limit (time-optimal motions do both), the predicted path can cross the
//! limit by a few milliradians, or overshoot the speed by a few percent, which uniform time
//! scaling would pay for over the whole motion. The decoded position of joint \(j\) on the RK4
//! grid is affine in its weights,
//! \(y_j(s_k) = g_j + e_{0j} r^{free}(s_k) + \kappa_j \sum_a w_a r_a(s_k)\), and so is its velocity
//! \(\dot y_j(s_k) = T^{-1} (e_{0j} r'^{free}(s_k) + \kappa_j \sum_a w_a r'_a(s_k))\) (\(s = t / T\),
//! \(\tau = 1\)). The smallest weight change \(\Delta w\) (Euclidean norm) that puts the active
//! grid nodes \(A\) on their bound (guarded position limit or speed limit) and leaves the end
//! state (position, velocity, acceleration at \(s = 1\)) unchanged solves
//! \[ \min \|\Delta w\|^2 \ \text{s.t.}\ E\,\Delta w = 0,\ R_A \Delta w = b_A, \]
//! i.e. \(\Delta w = C^T (C C^T)^{-1} [0; b_A]\) with \(C = [E; R_A]\), the rows of \(R_A\) being
//! \(\kappa_j r_a(s_k)\) or \(\kappa_j r'_a(s_k) / T\). Nodes are added one at a time (the worst
//! violation first, position excursions relative to the joint's range and speed excess relative
//! to its limit) until none is left. Because the correction is a smooth combination of basis
//! responses, the corrected path stays smooth and rests at the goal; since the end position is
//! kept, the distance is covered in the same time, so capping a speed peak raises the speed
//! elsewhere (the caller re-checks torque). [`NodeBound`]s add bounds on the position, velocity
//! or acceleration (rows \(\kappa_j r''_a(s_k) / T^2\)) of one joint at single instants, e.g. the
//! acceleration a torque limit allows there.

use crate::linalg::dot;
use crate::{Dmp, Error, Primitive};

/// What [`Dmp::keep_within_limits`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitCorrection {
    /// Joints whose weights were changed.
    pub joints: usize,
    /// Largest excursion beyond the guarded limits before the correction (rad), 0 if none.
    pub max_excursion: f64,
    /// Largest excursion left after the correction (rad), on the RK4 grid.
    pub residual: f64,
    /// Largest absolute change of a weight.
    pub max_weight_change: f64,
    /// Largest speed excess over the half-guarded speed bound before the correction, relative
    /// to the speed limit (0.05: 5 % over), 0 if none or speeds unbounded.
    pub max_velocity_excess: f64,
    /// Largest relative speed excess left after the correction, on the RK4 grid.
    pub velocity_residual: f64,
    /// Largest violation of a [`NodeBound`] before the correction (its units), 0 if none.
    pub max_node_excess: f64,
    /// Largest violation of a [`NodeBound`] left after the correction.
    pub node_residual: f64,
}

/// What "smallest change" means in [`Dmp::keep_within`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CorrectionMetric {
    /// Euclidean norm of the weight change.
    Weights,
    /// Mean square change of the decoded acceleration over the RK4 grid (plus a relative ridge
    /// of 1e-9 on the weights): the change a robot feels as torque, so a correction spreads
    /// over the motion instead of bending it sharply near the active nodes. Default.
    #[default]
    Acceleration,
}

/// Buffers of [`Dmp::keep_within_with`] (grown on first use, reused after).
#[derive(Debug, Clone, Default)]
pub struct LimitScratch {
    rows: Vec<f64>,
    rhs: Vec<f64>,
    /// `L^-1 rhs` for the Cholesky factor `L` of the rows so far: one entry more per row.
    fwd: Vec<f64>,
    active: Vec<(usize, usize)>,
    chol: Vec<f64>,
    w0: Vec<f64>,
    r: Vec<f64>,
    dw: Vec<f64>,
    z: Vec<f64>,
    tmp: Vec<f64>,
    /// Position and velocity at every grid node (see `grid_values`).
    grid: Vec<f64>,
    /// The same before the correction of the current joint.
    grid0: Vec<f64>,
    /// Per row of C: (node, derivative, scale) of its basis response (see [`GridKernel`]).
    row_nodes: Vec<(usize, usize, f64)>,
    /// Each node bound's value at the weights before the correction (kernel path).
    base: Vec<f64>,
    /// `taken[d (n + 1) + k]`: derivative `d` at node `k` is within the separation of an
    /// active node of the same derivative (not a candidate).
    taken: Vec<bool>,
    /// See [`LimitScratch::set_scan_residuals`].
    scan_residuals: bool,
    /// The current joint's node bounds: (node, derivative, lower, upper).
    joint_bounds: Vec<(usize, usize, f64, f64)>,
}

impl LimitScratch {
    /// With `on`, the residuals of a correction ([`LimitCorrection`]'s `residual`,
    /// `velocity_residual`) come from the scan's grid, which the grid kernel updates in single
    /// precision (about 1e-6 of the motion), instead of an exact evaluation of the corrected
    /// joint's grid (one product of the basis responses with the weights per corrected joint).
    /// The corrected weights are the same either way. Off by default.
    pub fn set_scan_residuals(&mut self, on: bool) {
        self.scan_residuals = on;
    }

    /// Room for `n` node bounds on one joint (a torque correction has up to one per output
    /// sample), so that a correction with that many allocates nothing.
    pub fn reserve_node_bounds(&mut self, n: usize) {
        self.base.reserve(n.saturating_sub(self.base.len()));
        self.joint_bounds
            .reserve(n.saturating_sub(self.joint_bounds.len()));
    }

    /// Buffers sized for `settings` (its basis functions and RK4 grid) and up to `max_nodes`
    /// active nodes, so that not even the first call grows them.
    pub fn with_capacity(settings: &crate::Settings, max_nodes: usize) -> Self {
        let n_basis = settings.n_basis;
        let r = 3 + max_nodes;
        Self {
            rows: Vec::with_capacity(r * n_basis),
            rhs: Vec::with_capacity(r),
            fwd: Vec::with_capacity(r),
            active: Vec::with_capacity(max_nodes),
            chol: Vec::with_capacity(r * (r + 1) / 2),
            w0: Vec::with_capacity(n_basis),
            r: Vec::with_capacity(n_basis),
            dw: Vec::with_capacity(n_basis),
            z: Vec::with_capacity(r),
            tmp: Vec::with_capacity(r),
            grid: Vec::with_capacity(2 * (settings.rk4_steps + 1)),
            grid0: Vec::with_capacity(2 * (settings.rk4_steps + 1)),
            row_nodes: Vec::with_capacity(r),
            base: Vec::new(),
            taken: Vec::with_capacity(3 * (settings.rk4_steps + 1)),
            scan_residuals: false,
            joint_bounds: Vec::new(),
        }
    }
}

/// Bounds for [`Dmp::keep_within`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLimits<'a> {
    /// Lower joint limits (rad), one per joint.
    pub lower: &'a [f64],
    /// Upper joint limits (rad), one per joint.
    pub upper: &'a [f64],
    /// Distance kept from the joint limits (rad, >= 0).
    pub guard: f64,
    /// Speed limits at \(\tau = 1\) (rad/s, > 0), one per joint; `None`: speed is not bounded.
    pub max_velocity: Option<&'a [f64]>,
    /// Relative distance kept below the speed limits (in [0, 1)): speeds over
    /// `(1 - velocity_guard / 2) * max_velocity` are pulled down to
    /// `(1 - velocity_guard) * max_velocity`.
    pub velocity_guard: f64,
    /// Largest number of active grid nodes per joint (> 0).
    pub max_nodes: usize,
    /// The norm of the change that is minimised.
    pub metric: CorrectionMetric,
    /// Extra bounds at single instants (empty: none), e.g. the acceleration window a torque
    /// limit allows there, linearised by the caller.
    pub node_bounds: &'a [NodeBound],
}

/// A bound on one joint's decoded position, velocity or acceleration at one instant, for
/// [`PathLimits::node_bounds`]. Values in physical units at \(\tau = 1\); an infinite side is no
/// bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeBound {
    /// Joint index.
    pub joint: usize,
    /// Normalised time \(s = t / T\) in [0, 1] (taken at the nearest RK4 grid node).
    pub s: f64,
    /// 0: position (rad), 1: velocity (rad/s), 2: acceleration (rad/s^2).
    pub derivative: usize,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound (>= lower).
    pub upper: f64,
}

impl Dmp {
    /// Changes the weights of every joint whose decoded path (on the RK4 grid) leaves
    /// `[lower + guard, upper - guard]`, by the smallest change that brings it back with the end
    /// state unchanged (module docs), at most `max_nodes` active grid nodes per joint. The start
    /// and goal must lie inside the guarded range. Returns what was done; the caller checks the
    /// decoded result (samples between grid nodes can differ by interpolation).
    pub fn keep_within_limits(
        &self,
        prim: &mut Primitive,
        lower: &[f64],
        upper: &[f64],
        guard: f64,
        max_nodes: usize,
    ) -> Result<LimitCorrection, Error> {
        self.keep_within(
            prim,
            &PathLimits {
                lower,
                upper,
                guard,
                max_velocity: None,
                velocity_guard: 0.0,
                max_nodes,
                metric: CorrectionMetric::Weights,
                node_bounds: &[],
            },
        )
    }

    /// [`Dmp::keep_within_limits`] with speed limits as well: joint ranges and speeds are
    /// corrected together (one minimal change per joint), see the module docs. A joint whose
    /// start or goal lies outside its guarded range gets no position constraint (its speed is
    /// still bounded).
    pub fn keep_within(
        &self,
        prim: &mut Primitive,
        limits: &PathLimits<'_>,
    ) -> Result<LimitCorrection, Error> {
        self.keep_within_with(prim, limits, &mut LimitScratch::default())
    }

    /// [`Dmp::keep_within`] with caller-owned buffers: with a scratch from
    /// [`LimitScratch::with_capacity`] (or after the first call with one) it allocates nothing
    /// for the same `max_nodes` and basis size (tested with a counting allocator); the
    /// acceleration metric is built with the codec for the default duration time scale (else on
    /// first use per response).
    pub fn keep_within_with(
        &self,
        prim: &mut Primitive,
        limits: &PathLimits<'_>,
        scratch: &mut LimitScratch,
    ) -> Result<LimitCorrection, Error> {
        self.keep_within_impl(prim, limits, scratch, None, true)
    }

    /// [`Dmp::keep_within_with`] for a primitive just decoded with `decoded` (a reusable scratch
    /// of [`Dmp::decode_into_with`]): the first scan of each joint reads the decode's integrated
    /// RK4 grid instead of evaluating it from the basis responses (the same path; the two differ
    /// by rounding). A joint whose weights, start or goal differ from the decode's is evaluated
    /// as usual.
    pub fn keep_within_decoded(
        &self,
        prim: &mut Primitive,
        limits: &PathLimits<'_>,
        scratch: &mut LimitScratch,
        decoded: &crate::DecodeScratch,
    ) -> Result<LimitCorrection, Error> {
        self.keep_within_impl(prim, limits, scratch, Some(decoded), true)
    }

    /// The correction, compiled for AVX2 + FMA where the CPU has them (its scans and
    /// bookkeeping, not only its kernels; the same operations, so the same results).
    fn keep_within_impl(
        &self,
        prim: &mut Primitive,
        limits: &PathLimits<'_>,
        scratch: &mut LimitScratch,
        decoded: Option<&crate::DecodeScratch>,
        // `false`: the scan without the grid kernel (each pinned node's grid evaluated afresh;
        // the reference of the tests).
        use_kernel: bool,
    ) -> Result<LimitCorrection, Error> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features the function is compiled for (checked above).
            return unsafe { self.keep_within_avx2(prim, limits, scratch, decoded, use_kernel) };
        }
        self.keep_within_body(prim, limits, scratch, decoded, use_kernel)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn keep_within_avx2(
        &self,
        prim: &mut Primitive,
        limits: &PathLimits<'_>,
        scratch: &mut LimitScratch,
        decoded: Option<&crate::DecodeScratch>,
        use_kernel: bool,
    ) -> Result<LimitCorrection, Error> {
        self.keep_within_body(prim, limits, scratch, decoded, use_kernel)
    }

    #[inline(always)]
    fn keep_within_body(
        &self,
        prim: &mut Primitive,
        limits: &PathLimits<'_>,
        scratch: &mut LimitScratch,
        decoded: Option<&crate::DecodeScratch>,
        use_kernel: bool,
    ) -> Result<LimitCorrection, Error> {
        self.check_primitive(prim)?;
        let nj = prim.n_joints();
        let lists = [
            ("lower", Some(limits.lower)),
            ("upper", Some(limits.upper)),
            ("max_velocity", limits.max_velocity),
        ];
        for (what, v) in lists {
            if let Some(v) = v
                && v.len() != nj
            {
                return Err(Error::LengthMismatch {
                    what,
                    expected: nj,
                    got: v.len(),
                });
            }
        }
        let bad = |name: &'static str, value: f64, reason: &'static str| Error::InvalidSetting {
            name,
            value,
            reason,
        };
        if !(limits.guard >= 0.0 && limits.guard.is_finite()) {
            return Err(bad("guard", limits.guard, "must be finite and >= 0"));
        }
        if !(0.0..1.0).contains(&limits.velocity_guard) {
            return Err(bad(
                "velocity_guard",
                limits.velocity_guard,
                "must be in [0, 1)",
            ));
        }
        if limits.max_nodes == 0 {
            return Err(bad("max_nodes", 0.0, "must be > 0"));
        }
        for b in limits.node_bounds {
            let ok = b.joint < nj
                && b.derivative <= 2
                && (0.0..=1.0).contains(&b.s)
                && !b.lower.is_nan()
                && !b.upper.is_nan()
                && b.lower <= b.upper;
            if !ok {
                return Err(bad(
                    "node_bounds",
                    b.joint as f64,
                    "each bound needs joint < joints, derivative <= 2, s in [0, 1], lower <= upper",
                ));
            }
        }
        if let Some(v) = limits.max_velocity
            && let Some(&bad_v) = v.iter().find(|v| !(**v > 0.0 && v.is_finite()))
        {
            return Err(bad(
                "max_velocity",
                bad_v,
                "every speed limit must be finite and > 0",
            ));
        }
        let resp = self.response_for(prim.duration)?;
        let (m, n) = (resp.m, resp.n);
        let inv_t = 1.0 / prim.duration;
        // Metric factor G (H = G G^T, lower, row-major m x m): rows r of C become G^-1 r, the
        // minimum-norm u gives dw = G^-T u. The acceleration responses are shared by all joints
        // (kappa_j / T^2 scales them per joint and cancels in the minimiser).
        let metric: Option<&[f64]> = match limits.metric {
            CorrectionMetric::Weights => None,
            CorrectionMetric::Acceleration => {
                if resp.acc_metric.get().is_none() {
                    let g = acceleration_metric(&resp.data, m, n)?;
                    let _ = resp.acc_metric.set(g);
                }
                resp.acc_metric.get().map(|g| &g[..])
            }
        };
        let mut out = LimitCorrection::default();
        let LimitScratch {
            rows,
            rhs,
            fwd,
            active,
            chol,
            w0,
            r,
            dw,
            z,
            tmp,
            grid,
            grid0,
            row_nodes,
            base,
            taken,
            scan_residuals,
            joint_bounds,
        } = scratch;
        // The kernel is built once per codec (a response computed per call would rebuild it).
        let kernel = match (&resp, metric) {
            (std::borrow::Cow::Borrowed(r), Some(g)) if use_kernel => {
                Some(r.grid_kernel.get_or_init(|| GridKernel::build(r, g)))
            }
            _ => None,
        };
        for j in 0..nj {
            let (lo, hi) = (
                limits.lower[j] + limits.guard,
                limits.upper[j] - limits.guard,
            );
            let (y0, g) = (prim.y_init[j], prim.goal[j]);
            let with_position = lo <= hi && (lo..=hi).contains(&y0) && (lo..=hi).contains(&g);
            let vmax = limits.max_velocity.map(|v| v[j]);
            // Speeds are pinned at the guarded bound but only a speed over the half-guarded one
            // counts as a violation, and no two pinned speed nodes are closer than half a basis
            // spacing: pinning neighbouring nodes of a plateau makes C C^T nearly singular and
            // the change large (measured: a 0.3 % overshoot became a 45 % weight change).
            let vbound = vmax.map(|v| v * (1.0 - limits.velocity_guard));
            let vdetect = vmax.map(|v| v * (1.0 - 0.5 * limits.velocity_guard));
            let sep = (n / (2 * m)).max(1);
            let e0 = y0 - g;
            let kj = self.kappa(y0, g, prim.duration);
            // Derivative d (0: position, 1: velocity) at node k, and its scale to physical units.
            let scale = |d: usize| match d {
                0 => 1.0,
                1 => inv_t,
                _ => inv_t * inv_t,
            };
            let node_of = |s: f64| ((s * n as f64).round() as usize).min(n);
            joint_bounds.clear();
            joint_bounds.extend(
                limits
                    .node_bounds
                    .iter()
                    .filter(|b| b.joint == j)
                    .map(|b| (node_of(b.s), b.derivative, b.lower, b.upper)),
            );
            let bounds = || joint_bounds.iter().copied();
            // One node's value (the node bounds and the pinned rows' targets); the scans of every
            // node read `grid` (see `grid_values`).
            let value = |w: &[f64], k: usize, d: usize| {
                let row = resp.row(k, d);
                let acc = e0 * row[m] + kj * dot(w, &row[..m]);
                acc * scale(d) + if d == 0 { g } else { 0.0 }
            };
            // Worst violation not yet active: (node, derivative, normalised excess, bound,
            // excess in physical units).
            // With the kernel, the weights are updated only once the nodes are chosen: while
            // pinning, a bound's value is its value at `w0` (`base`) plus the change
            // `kj T^-d r^(d)(s_k) dw = kj T^-d (G^-1 r^(d)(s_k)) . u` of the metric-space change
            // `u = G^T dw` (`GridKernel::row`).
            let pinned_value = |u: &[f64], base: f64, k: usize, d: usize| {
                let kern = kernel.expect("pinned values need the kernel");
                base + kj * scale(d) * dot(u, kern.row(k, d))
            };
            // `w`: the weights, or `(u, base values)` while pinning with the kernel.
            // `skip`: the `taken` flags of the active nodes (empty: none active).
            let worst = |w: Weighting<'_>, grid: &[f64], skip: &[bool]| {
                let mut best: Option<(usize, usize, f64, f64, f64)> = None;
                let mut consider = |k: usize, d: usize, ex: f64, norm: f64, target: f64| {
                    let taken = skip.get(d * (n + 1) + k).copied().unwrap_or(false);
                    if ex > 0.0 && best.is_none_or(|b| ex / norm > b.2) && !taken {
                        best = Some((k, d, ex / norm, target, ex));
                    }
                };
                // Most nodes are inside their bounds: eight at a time first (the same
                // comparisons, `NodeScreen`), node by node only in a block with one outside.
                let range = (hi - lo).max(1e-9);
                let speed = vbound.zip(vdetect).zip(vmax);
                let screen = NodeScreen::new(g, lo, hi, inv_t, with_position, vdetect);
                screen.for_each_out(grid, n, |block| {
                    for k in block {
                        if with_position {
                            let y = grid[2 * k] + g;
                            if y > hi || y < lo {
                                let (ex, target) = if y > hi { (y - hi, hi) } else { (lo - y, lo) };
                                consider(k, 0, ex, range, target);
                            }
                        }
                        if let Some(((vb, vd), vm)) = speed {
                            let v = grid[2 * k + 1] * inv_t;
                            if v.abs() > vd {
                                consider(k, 1, v.abs() - vb, vm, vb.copysign(v));
                            }
                        }
                    }
                });
                for (i, (k, d, lower, upper)) in bounds().enumerate() {
                    let v = match w {
                        Weighting::Weights(w) => value(w, k, d),
                        Weighting::Metric(u, base) => pinned_value(u, base[i], k, d),
                    };
                    if v > upper {
                        consider(k, d, v - upper, upper.abs().max(1e-9), upper);
                    } else if v < lower {
                        consider(k, d, lower - v, lower.abs().max(1e-9), lower);
                    }
                }
                best
            };
            let excess = |w: &[f64], grid: &[f64]| {
                // Largest position excursion (rad) and relative speed excess over the bound.
                // A clean block (`NodeScreen`) adds nothing above 0 to either maximum.
                let (mut p, mut v) = (0.0f64, 0.0f64);
                let screen = NodeScreen::new(g, lo, hi, inv_t, with_position, vdetect);
                screen.for_each_out(grid, n, |block| {
                    for k in block {
                        if with_position {
                            let y = grid[2 * k] + g;
                            p = p.max(y - hi).max(lo - y);
                        }
                        if let (Some(vd), Some(vm)) = (vdetect, vmax) {
                            v = v.max(((grid[2 * k + 1] * inv_t).abs() - vd) / vm);
                        }
                    }
                });
                let mut e = 0.0f64;
                for (k, d, lower, upper) in bounds() {
                    let v = value(w, k, d);
                    e = e.max(v - upper).max(lower - v);
                }
                (p.max(0.0), v.max(0.0), e)
            };
            let vel = vmax.is_some();
            let needed = with_position || vel;
            if !(needed && decoded.is_some_and(|dec| dec.joint_grid(self, prim, j, grid))) {
                grid_values(&resp, prim.weights.joint(j), e0, kj, needed, grid);
            }
            if worst(Weighting::Weights(prim.weights.joint(j)), grid, &[]).is_none() {
                continue;
            }
            let (p0, v0, e0_nodes) = excess(prim.weights.joint(j), grid);
            out.joints += 1;
            out.max_excursion = out.max_excursion.max(p0);
            out.max_velocity_excess = out.max_velocity_excess.max(v0);
            out.max_node_excess = out.max_node_excess.max(e0_nodes);
            active.clear();
            taken.clear();
            taken.resize(3 * (n + 1), false);
            w0.clear();
            w0.extend_from_slice(prim.weights.joint(j));
            // C = [E (3 end rows); R_A], b = [0; targets - value_A(w0)], solved for the change
            // from the original weights so that earlier active nodes stay on their targets. The
            // Cholesky factor of C C^T grows by one row per active node (O(nr m + nr^2) per node).
            rows.clear();
            rhs.clear();
            fwd.clear();
            chol.clear();
            row_nodes.clear();
            grid0.clear();
            grid0.extend_from_slice(grid);
            base.clear();
            if kernel.is_some() {
                base.extend(bounds().map(|(k, d, _, _)| value(w0, k, d)));
            }
            for e in 0..3 {
                r.clear();
                match kernel {
                    Some(kern) => r.extend_from_slice(kern.row(n, e)),
                    None => {
                        r.extend_from_slice(&resp.end_row(e)[..m]);
                        if let Some(g) = metric {
                            forward_subst(g, m, r);
                        }
                    }
                }
                if !push_row(rows, chol, tmp, m, r) {
                    break;
                }
                rhs.push(0.0);
                forward_step(chol, rhs, fwd);
                row_nodes.push((n, e, 1.0));
            }
            // With the kernel, `dw` holds `u` (the change in metric space, `G^T dw`) until the
            // back-substitution after the last node.
            dw.clear();
            dw.resize(m, 0.0);
            while active.len() < limits.max_nodes && rhs.len() == 3 + active.len() {
                let w = match kernel {
                    Some(_) => Weighting::Metric(dw, base),
                    None => Weighting::Weights(prim.weights.joint(j)),
                };
                let Some((k, d, _, target, _)) = worst(w, grid, taken) else {
                    break;
                };
                let c = kj * scale(d);
                r.clear();
                match kernel {
                    Some(kern) => r.extend(kern.row(k, d).iter().map(|x| c * x)),
                    None => {
                        r.extend(resp.row(k, d)[..m].iter().map(|x| c * x));
                        if let Some(g) = metric {
                            forward_subst(g, m, r);
                        }
                    }
                }
                if !push_row(rows, chol, tmp, m, r) {
                    break;
                }
                active.push((k, d));
                let near = k.saturating_sub(sep - 1)..=(k + sep - 1).min(n);
                taken[d * (n + 1)..(d + 1) * (n + 1)][near].fill(true);
                row_nodes.push((k, d, c));
                rhs.push(target - value(w0, k, d));
                forward_step(chol, rhs, fwd);
                solve_back(chol, fwd, z);
                // dw = rows^T z, row by row (contiguous) in the order of a per-entry sum over
                // the rows, starting from the neutral element of `f64::sum`.
                dw.clear();
                dw.resize(m, std::iter::empty::<f64>().sum::<f64>());
                for (row, zr) in rows.chunks_exact(m).zip(z.iter()) {
                    for (d, x) in dw.iter_mut().zip(row) {
                        *d += x * zr;
                    }
                }
                match kernel {
                    // The grid moves by kj sum_r z_r K_r (the rows' grid responses).
                    Some(kern) => kern.combine(grid0, row_nodes, z, kj, grid),
                    None => {
                        if let Some(g) = metric {
                            back_subst_t(g, m, dw);
                        }
                        let wj = prim.weights.joint_mut(j);
                        for a in 0..m {
                            wj[a] = w0[a] + dw[a];
                        }
                        grid_values(&resp, prim.weights.joint(j), e0, kj, true, grid);
                    }
                }
            }
            if let Some(g) = metric
                && kernel.is_some()
                && !active.is_empty()
            {
                // The weights from the last solve, and the residuals from the exact grid (the
                // kernel is single precision) unless the scan's will do.
                back_subst_t(g, m, dw);
                let wj = prim.weights.joint_mut(j);
                for a in 0..m {
                    wj[a] = w0[a] + dw[a];
                }
                if !*scan_residuals {
                    grid_values(&resp, prim.weights.joint(j), e0, kj, true, grid);
                }
            }
            let w = prim.weights.joint(j);
            for (a, b) in w.iter().zip(w0.iter()) {
                out.max_weight_change = out.max_weight_change.max((a - b).abs());
            }
            let (p1, v1, e1) = excess(w, grid);
            out.node_residual = out.node_residual.max(e1);
            out.residual = out.residual.max(p1);
            out.velocity_residual = out.velocity_residual.max(v1);
        }
        Ok(out)
    }
}

/// What the scan evaluates the node bounds with: the weights, or while pinning with the
/// kernel the metric-space change `u` and each bound's value before the correction.
#[derive(Clone, Copy)]
enum Weighting<'a> {
    Weights(&'a [f64]),
    Metric(&'a [f64], &'a [f64]),
}

/// Nodes per block of [`NodeScreen::clean`].
const SCREEN_NODES: usize = 8;

/// The scan's first look at a block of grid nodes: whether every position `grid[2k] + g` is
/// within `[lo, hi]` and every speed `|grid[2k+1] inv_t|` at most `vd` (the comparisons of the
/// node-by-node scan, exactly: a block it calls clean has no node the scan would consider).
/// Positions not checked get infinite bounds, speeds not checked an infinite `vd`.
struct NodeScreen {
    /// Per lane of an interleaved `[y, v, y, v]` load: what is added (positions) ...
    add: [f64; 4],
    /// ... what is multiplied (speeds) ...
    mul: [f64; 4],
    /// ... and the bounds: `lo <= x + add <= hi` and `|x mul| <= vd`.
    lo: [f64; 4],
    hi: [f64; 4],
    vd: [f64; 4],
}

impl NodeScreen {
    fn new(g: f64, lo: f64, hi: f64, inv_t: f64, position: bool, vd: Option<f64>) -> Self {
        let inf = f64::INFINITY;
        let (lo, hi) = if position { (lo, hi) } else { (-inf, inf) };
        let vd = vd.unwrap_or(inf);
        NodeScreen {
            add: [g, 0.0, g, 0.0],
            mul: [1.0, inv_t, 1.0, inv_t],
            lo: [lo, -inf, lo, -inf],
            hi: [hi, inf, hi, inf],
            vd: [inf, vd, inf, vd],
        }
    }

    /// Calls `f` with each node range (a block of [`SCREEN_NODES`] of the nodes `0..=n` of `grid`)
    /// that has a node out, in order; the others need no node-by-node look.
    #[inline(always)]
    fn for_each_out(&self, grid: &[f64], n: usize, mut f: impl FnMut(std::ops::Range<usize>)) {
        let range = |b: usize| b * SCREEN_NODES..((b + 1) * SCREEN_NODES).min(n + 1);
        match self.out_blocks(&grid[..2 * (n + 1)]) {
            Some(mut bits) => {
                while bits != 0 {
                    f(range(bits.trailing_zeros() as usize));
                    bits &= bits - 1;
                }
            }
            None => {
                for b in 0..=n / SCREEN_NODES {
                    let r = range(b);
                    if !self.clean(&grid[2 * r.start..2 * r.end]) {
                        f(r);
                    }
                }
            }
        }
    }

    /// For a grid of at most 64 blocks of [`SCREEN_NODES`] nodes: bit `b` set when block `b` has
    /// a node out ([`NodeScreen::clean`] of every block in one call); `None` for a longer grid.
    fn out_blocks(&self, grid: &[f64]) -> Option<u64> {
        let per = 2 * SCREEN_NODES;
        let blocks = grid.len().div_ceil(per);
        if blocks > 64 {
            return None;
        }
        let full = grid.len() / per;
        let mut bits = 0u64;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has the feature the function is compiled for (checked above).
            bits = unsafe { self.out_blocks_avx2(&grid[..full * per]) };
        } else {
            for (b, block) in grid[..full * per].chunks_exact(per).enumerate() {
                bits |= u64::from(!self.clean(block)) << b;
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        for (b, block) in grid[..full * per].chunks_exact(per).enumerate() {
            bits |= u64::from(!self.clean(block)) << b;
        }
        if full < blocks {
            bits |= u64::from(!self.clean(&grid[full * per..])) << full;
        }
        Some(bits)
    }

    /// [`NodeScreen::out_blocks`] of whole blocks.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn out_blocks_avx2(&self, grid: &[f64]) -> u64 {
        let mut bits = 0u64;
        for (b, block) in grid.chunks_exact(2 * SCREEN_NODES).enumerate() {
            // SAFETY: the same CPU feature; a block is a multiple of four long.
            bits |= u64::from(!unsafe { self.clean_avx2(block) }) << b;
        }
        bits
    }

    /// Whether no node of `block` (interleaved position and velocity, an even length) is out.
    fn clean(&self, block: &[f64]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && block.len().is_multiple_of(4) {
            // SAFETY: the CPU has the feature the function is compiled for (checked above).
            return unsafe { self.clean_avx2(block) };
        }
        block.chunks_exact(2).all(|node| {
            let (y, v) = (node[0] + self.add[0], node[1] * self.mul[1]);
            let out = y > self.hi[0] || y < self.lo[0] || v.abs() > self.vd[1];
            !out
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn clean_avx2(&self, block: &[f64]) -> bool {
        use std::arch::x86_64::*;
        // SAFETY: the arrays hold four values; `block` a multiple of four (checked by the caller).
        unsafe {
            let ld = |a: &[f64; 4]| _mm256_loadu_pd(a.as_ptr());
            let (add, mul, lo, hi, vd) = (
                ld(&self.add),
                ld(&self.mul),
                ld(&self.lo),
                ld(&self.hi),
                ld(&self.vd),
            );
            let sign = _mm256_set1_pd(-0.0);
            let mut bad = _mm256_setzero_pd();
            for c in block.chunks_exact(4) {
                let x = _mm256_loadu_pd(c.as_ptr());
                let y = _mm256_add_pd(x, add);
                let v = _mm256_andnot_pd(sign, _mm256_mul_pd(x, mul));
                let out = _mm256_or_pd(
                    _mm256_or_pd(
                        _mm256_cmp_pd::<_CMP_GT_OQ>(y, hi),
                        _mm256_cmp_pd::<_CMP_LT_OQ>(y, lo),
                    ),
                    _mm256_cmp_pd::<_CMP_GT_OQ>(v, vd),
                );
                bad = _mm256_or_pd(bad, out);
            }
            _mm256_movemask_pd(bad) == 0
        }
    }
}

/// Appends row `r` (length `m`) to the row-major `rows` and the matching row to the packed
/// lower Cholesky factor `l` of `rows rows^T` (row `i` holds `i + 1` entries), with a relative
/// ridge of 1e-12 on the new diagonal; `new` is a work buffer. Returns `false` (and appends
/// nothing) when the row is numerically dependent on the earlier ones.
fn push_row(
    rows: &mut Vec<f64>,
    l: &mut Vec<f64>,
    new: &mut Vec<f64>,
    m: usize,
    r: &[f64],
) -> bool {
    let nr = rows.len() / m;
    new.clear();
    let mut start = 0;
    for i in 0..nr {
        let c = dot(&rows[i * m..(i + 1) * m], r);
        let li = &l[start..start + i + 1];
        let v = (c - dot(&li[..i], &new[..i])) / li[i];
        new.push(v);
        start += i + 1;
    }
    let rr = dot(r, r) * (1.0 + 1e-12);
    let d2 = rr - dot(new, new);
    if d2.is_nan() || d2 <= 1e-10 * rr {
        return false;
    }
    new.push(d2.sqrt());
    rows.extend_from_slice(r);
    l.extend_from_slice(new);
    true
}

/// Appends the next entry of `y = L^-1 b` (`y` holds the first `y.len()`) for the packed lower
/// factor `l` (see [`push_row`]) once its row and `b`'s entry are there: the earlier entries do
/// not change when a row is added, so each solve of the correction forward-substitutes one row.
fn forward_step(l: &[f64], b: &[f64], y: &mut Vec<f64>) {
    let i = y.len();
    let li = &l[i * (i + 1) / 2..i * (i + 1) / 2 + i + 1];
    y.push((b[i] - dot(&li[..i], y)) / li[i]);
}

/// Solves `L^T z = y` into `z` for the packed lower factor `l` of order `y.len()`: with `y`
/// from [`forward_step`], `z` solves `L L^T z = b`.
fn solve_back(l: &[f64], y: &[f64], z: &mut Vec<f64>) {
    let n = y.len();
    assert!(l.len() >= n * (n + 1) / 2, "factor of order {n} too short");
    z.clear();
    z.extend_from_slice(y);
    for i in (0..n).rev() {
        let mut v = z[i];
        // Column i below the diagonal: entry i of row k sits at k (k + 1) / 2 + i.
        let mut at = (i + 1) * (i + 2) / 2 + i;
        for (k, &zk) in z.iter().enumerate().skip(i + 1) {
            v -= l[at] * zk;
            at += k + 1;
        }
        z[i] = v / l[i * (i + 1) / 2 + i];
    }
}

/// Cholesky factor (lower, row-major) of `R2^T R2 / (n + 1) + ridge I`, `R2` the acceleration
/// responses of the `m` basis functions at the `n + 1` grid nodes, ridge `1e-9` of the mean
/// diagonal.
pub(crate) fn acceleration_metric(data: &[f64], m: usize, n: usize) -> Result<Vec<f64>, Error> {
    let c = m + 1;
    let mut h = vec![0.0; m * m];
    for k in 0..=n {
        let a = &data[(k * 4 + 2) * c..(k * 4 + 2) * c + m];
        for r in 0..m {
            for q in 0..=r {
                h[r * m + q] += a[r] * a[q];
            }
        }
    }
    let scale = 1.0 / (n + 1) as f64;
    let mean_diag = (0..m).map(|r| h[r * m + r]).sum::<f64>() * scale / m as f64;
    for r in 0..m {
        for q in 0..=r {
            h[r * m + q] *= scale;
        }
        h[r * m + r] += 1e-9 * mean_diag;
    }
    // In-place Cholesky of the lower triangle.
    for r in 0..m {
        for q in 0..=r {
            let mut v = h[r * m + q];
            for k in 0..q {
                v -= h[r * m + k] * h[q * m + k];
            }
            if r == q {
                if v.is_nan() || v <= 0.0 {
                    return Err(Error::InvalidSetting {
                        name: "metric",
                        value: v,
                        reason: "acceleration metric is not positive definite",
                    });
                }
                h[r * m + r] = v.sqrt();
            } else {
                h[r * m + q] = v / h[q * m + q];
            }
        }
    }
    Ok(h)
}

/// `x <- G^-1 x` for the lower factor `g` (m x m, row-major).
fn forward_subst(g: &[f64], m: usize, x: &mut [f64]) {
    for r in 0..m {
        let v = x[r] - dot(&g[r * m..r * m + r], &x[..r]);
        x[r] = v / g[r * m + r];
    }
}

/// `x <- G^-T x` for the lower factor `g` (m x m, row-major).
fn back_subst_t(g: &[f64], m: usize, x: &mut [f64]) {
    for r in (0..m).rev() {
        let mut v = x[r];
        for k in r + 1..m {
            v -= g[k * m + r] * x[k];
        }
        x[r] = v / g[r * m + r];
    }
}

/// The scan's grid responses of every correction row, for the acceleration metric.
///
/// A row of \(C\) is a basis response \(\alpha\, r^{(d)}(s_k)\) (scaled by \(\kappa_j\) and
/// \(T^{-d}\), or an end row at \(k = n\)); the minimiser is \(\Delta w = H^{-1} C^T z\), so the
/// scanned grid (positions and velocities of every node) moves by
/// \(\kappa_j \sum_r z_r \alpha_r K_{(k_r, d_r)}\) with \(K_{(k, d)} = R_{0,1} H^{-1} r^{(d)}(s_k)^T\).
/// With \(K\) stored for every node and derivative, a pinned node costs `2 (n + 1)` multiply-adds
/// per active row instead of a new grid evaluation over all `M` weights (`2 (n + 1) M`). Single
/// precision (1.6 MB at n = 256), the grid change summed in single precision too (eight entries
/// per AVX2 register): the scan only chooses the next node; the weights are computed in double
/// precision (and the planner re-decodes and checks every corrected path).
#[derive(Debug, Clone)]
pub(crate) struct GridKernel {
    /// Column `3 k + d` holds `K_(k, d)`, `2 (n + 1)` entries in the grid's order.
    cols: Vec<f32>,
    len: usize,
    /// Row `3 k + d` holds `G^-1 r^(d)(s_k)` (`m` entries): the correction's rows in metric
    /// space, so that a pinned node needs no triangular solve.
    rows: Vec<f64>,
    m: usize,
}

impl GridKernel {
    /// From a response and the Cholesky factor `g` of its acceleration metric.
    pub(crate) fn build(resp: &crate::model::Response, g: &[f64]) -> GridKernel {
        let (m, n) = (resp.m, resp.n);
        let len = 2 * (n + 1);
        let mut cols = Vec::with_capacity(3 * (n + 1) * len);
        let mut rows = Vec::with_capacity(3 * (n + 1) * m);
        let (mut u, mut col) = (vec![0.0; m], Vec::with_capacity(len));
        for k in 0..=n {
            for d in 0..3 {
                u.copy_from_slice(&resp.row(k, d)[..m]);
                forward_subst(g, m, &mut u);
                rows.extend_from_slice(&u);
                back_subst_t(g, m, &mut u);
                grid_values(resp, &u, 0.0, 1.0, true, &mut col);
                cols.extend(col.iter().map(|&v| v as f32));
            }
        }
        GridKernel { cols, len, rows, m }
    }

    /// `G^-1 r^(d)(s_k)` (`d < 3`).
    #[inline]
    fn row(&self, k: usize, d: usize) -> &[f64] {
        &self.rows[(3 * k + d) * self.m..(3 * k + d + 1) * self.m]
    }

    /// `grid = grid0 + kj sum_r z_r alpha_r K_(k_r, d_r)` for the rows `(k_r, d_r, alpha_r)`.
    fn combine(
        &self,
        grid0: &[f64],
        rows: &[(usize, usize, f64)],
        z: &[f64],
        kj: f64,
        grid: &mut [f64],
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has the feature the function is compiled for (checked above).
            unsafe { self.combine_avx2(grid0, rows, z, kj, grid) };
            return;
        }
        self.combine_body(grid0, rows, z, kj, grid);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn combine_avx2(
        &self,
        grid0: &[f64],
        rows: &[(usize, usize, f64)],
        z: &[f64],
        kj: f64,
        grid: &mut [f64],
    ) {
        self.combine_body(grid0, rows, z, kj, grid);
    }

    /// [`GridKernel::combine`]: the change `sum_r c_r K_r` a block of [`COMBINE_BLOCK`] grid
    /// entries at a time in single precision (the kernel's own; accumulators that stay in
    /// registers, eight entries per AVX2 register), added to `grid0` in double precision.
    #[inline(always)]
    fn combine_body(
        &self,
        grid0: &[f64],
        rows: &[(usize, usize, f64)],
        z: &[f64],
        kj: f64,
        grid: &mut [f64],
    ) {
        let len = self.len;
        let (grid0, grid) = (&grid0[..len], &mut grid[..len]);
        // Each row's column offset and coefficient, computed once.
        let mut terms = [(0usize, 0.0f32); COMBINE_ROWS];
        let nr = rows.len().min(z.len());
        if nr > COMBINE_ROWS {
            grid.copy_from_slice(grid0);
            for (&(k, d, alpha), &zr) in rows.iter().zip(z) {
                let c = kj * zr * alpha;
                let x = &self.cols[(3 * k + d) * len..(3 * k + d + 1) * len];
                for (y, &xi) in grid.iter_mut().zip(x) {
                    *y += c * f64::from(xi);
                }
            }
            return;
        }
        for (t, (&(k, d, alpha), &zr)) in terms.iter_mut().zip(rows.iter().zip(z)) {
            *t = ((3 * k + d) * len, (kj * zr * alpha) as f32);
        }
        let terms = &terms[..nr];
        let full = len / COMBINE_BLOCK * COMBINE_BLOCK;
        for i in (0..full).step_by(COMBINE_BLOCK) {
            let mut acc = [0.0f32; COMBINE_BLOCK];
            for &(off, c) in terms {
                let x = &self.cols[off + i..off + i + COMBINE_BLOCK];
                for (a, &xi) in acc.iter_mut().zip(x) {
                    *a += c * xi;
                }
            }
            for ((y, &y0), &a) in grid[i..i + COMBINE_BLOCK]
                .iter_mut()
                .zip(&grid0[i..i + COMBINE_BLOCK])
                .zip(&acc)
            {
                *y = y0 + f64::from(a);
            }
        }
        for i in full..len {
            let mut a = 0.0f32;
            for &(off, c) in terms {
                a += c * self.cols[off + i];
            }
            grid[i] = grid0[i] + f64::from(a);
        }
    }
}

/// Rows [`GridKernel::combine`] takes in one sweep of the grid (three end rows and the active
/// nodes; more take the row-by-row path).
const COMBINE_ROWS: usize = 64;

/// Grid entries per block of [`GridKernel::combine`] (eight AVX2 registers of accumulators).
const COMBINE_BLOCK: usize = 64;

/// `grid[2 k + d] = e0 r_free^{(d)}(s_k) + kj sum_a w_a r_a^{(d)}(s_k)` for d = 0, 1 at every grid
/// node k (the position before adding the goal, the velocity before dividing by T); all zeros
/// when `needed` is false. Four rows at a time with independent sums (one row's sum is bound
/// by the add latency), with AVX2 and FMA when the CPU has them: the scan of every node is
/// most of a correction's time, once per pinned node.
fn grid_values(
    resp: &crate::model::Response,
    w: &[f64],
    e0: f64,
    kj: f64,
    needed: bool,
    grid: &mut Vec<f64>,
) {
    let n = resp.n;
    if !needed {
        grid.clear();
        grid.resize(2 * (n + 1), 0.0);
        return;
    }
    // Every entry is written below: no zeroing first.
    grid.resize(2 * (n + 1), 0.0);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has the features the function is compiled for (checked above).
        unsafe { grid_values_fma(resp, w, e0, kj, grid) };
        return;
    }
    grid_values_body(resp, w, e0, kj, grid);
}

/// The AVX2 kernel of [`grid_values`]: one 4-wide accumulator per row, the weights loaded once
/// per chunk for the four rows of two nodes. Written with intrinsics because the compiler
/// vectorises the portable body across the four rows instead (a transpose per chunk, measured:
/// 62 k instructions per grid of 257 nodes at M = 40 against 27 k here, callgrind).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn grid_values_fma(
    resp: &crate::model::Response,
    w: &[f64],
    e0: f64,
    kj: f64,
    grid: &mut [f64],
) {
    use std::arch::x86_64::*;
    let (m, n) = (resp.m, resp.n);
    let w = &w[..m];
    let c = m + 1;
    let chunks = m / 4;
    let data = &resp.data;
    assert!(data.len() >= (n + 1) * 4 * c && grid.len() >= 2 * (n + 1));
    let hsum = |v: __m256d| {
        let lo = _mm256_castpd256_pd128(v);
        let hi = _mm256_extractf128_pd::<1>(v);
        let s = _mm_add_pd(lo, hi);
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
    };
    let mut k = 0;
    while k <= n {
        let kk = if k < n { [k, k + 1] } else { [k, k] };
        let starts = [
            kk[0] * 4 * c,
            kk[0] * 4 * c + c,
            kk[1] * 4 * c,
            kk[1] * 4 * c + c,
        ];
        let mut acc = [_mm256_setzero_pd(); 4];
        for ch in 0..chunks {
            let i = 4 * ch;
            // SAFETY: i + 4 <= m < c, and every row start + c is within `data` (asserted above).
            let wv = unsafe { _mm256_loadu_pd(w.as_ptr().add(i)) };
            for q in 0..4 {
                let r = unsafe { _mm256_loadu_pd(data.as_ptr().add(starts[q] + i)) };
                acc[q] = _mm256_fmadd_pd(r, wv, acc[q]);
            }
        }
        let mut out = [0.0f64; 4];
        for q in 0..4 {
            let row = &data[starts[q]..starts[q] + c];
            let mut sum = hsum(acc[q]);
            for i in 4 * chunks..m {
                sum = row[i].mul_add(w[i], sum);
            }
            out[q] = e0 * row[m] + kj * sum;
        }
        grid[2 * kk[0]] = out[0];
        grid[2 * kk[0] + 1] = out[1];
        grid[2 * kk[1]] = out[2];
        grid[2 * kk[1] + 1] = out[3];
        k += 2;
    }
}

#[inline(always)]
fn grid_values_body(resp: &crate::model::Response, w: &[f64], e0: f64, kj: f64, grid: &mut [f64]) {
    let (m, n) = (resp.m, resp.n);
    let w = &w[..m];
    let c = m + 1;
    let madd = |a: f64, b: f64, acc: f64| acc + a * b;
    // Rows (k, 0), (k, 1) are adjacent in `resp.data`: the two derivatives of two nodes per block.
    let mut k = 0;
    while k <= n {
        let kk = if k < n { [k, k + 1] } else { [k, k] };
        let rows = [
            &resp.data[(kk[0] * 4) * c..(kk[0] * 4) * c + c],
            &resp.data[(kk[0] * 4 + 1) * c..(kk[0] * 4 + 1) * c + c],
            &resp.data[(kk[1] * 4) * c..(kk[1] * 4) * c + c],
            &resp.data[(kk[1] * 4 + 1) * c..(kk[1] * 4 + 1) * c + c],
        ];
        let mut acc = [[0.0f64; 4]; 4];
        let chunks = m / 4;
        for ch in 0..chunks {
            let i = 4 * ch;
            let wv = &w[i..i + 4];
            for q in 0..4 {
                let r = &rows[q][i..i + 4];
                for l in 0..4 {
                    acc[q][l] = madd(r[l], wv[l], acc[q][l]);
                }
            }
        }
        let mut out = [0.0f64; 4];
        for q in 0..4 {
            let mut sum = (acc[q][0] + acc[q][1]) + (acc[q][2] + acc[q][3]);
            for i in 4 * chunks..m {
                sum = madd(rows[q][i], w[i], sum);
            }
            out[q] = e0 * rows[q][m] + kj * sum;
        }
        grid[2 * kk[0]] = out[0];
        grid[2 * kk[0] + 1] = out[1];
        grid[2 * kk[1]] = out[2];
        grid[2 * kk[1] + 1] = out[3];
        k += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block screen of the scan calls a block clean exactly when the node-by-node tests
    /// find nothing: random blocks around the bounds, values on them, NaN and infinities, with
    /// and without the position and the speed checks (AVX2 and portable paths).
    #[test]
    fn the_node_screen_agrees_with_the_node_by_node_test() {
        let (g, lo, hi, inv_t, vd) = (0.3, -1.0, 1.2, 1.0 / 0.7, 2.0);
        let mut seed = 12345u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let special = [
            hi - g,
            lo - g,
            vd / inv_t,
            -vd / inv_t,
            f64::NAN,
            f64::INFINITY,
        ];
        let mut seen = [0usize; 2];
        for trial in 0..20_000 {
            let nodes = 1 + trial % 29;
            let block: Vec<f64> = (0..2 * nodes)
                .map(|i| {
                    let r = next();
                    if r < 0.02 {
                        special[i % special.len()]
                    } else if i % 2 == 0 {
                        -1.3 + 0.98 * (r * 2.6)
                    } else {
                        (r - 0.5) * 2.9
                    }
                })
                .collect();
            for (position, speed) in [(true, true), (true, false), (false, true), (false, false)] {
                let sc = NodeScreen::new(g, lo, hi, inv_t, position, speed.then_some(vd));
                let expected = block.chunks_exact(2).all(|n| {
                    let y = n[0] + g;
                    let v = n[1] * inv_t;
                    !(position && (y > hi || y < lo)) && !(speed && v.abs() > vd)
                });
                assert_eq!(sc.clean(&block), expected, "{block:?} {position} {speed}");
                // The same verdicts from the whole-grid screen, block by block.
                let bits = block
                    .chunks(2 * SCREEN_NODES)
                    .enumerate()
                    .map(|(b, c)| {
                        let bad = c.chunks_exact(2).any(|n| {
                            let (y, v) = (n[0] + g, n[1] * inv_t);
                            (position && (y > hi || y < lo)) || (speed && v.abs() > vd)
                        });
                        u64::from(bad) << b
                    })
                    .sum::<u64>();
                assert_eq!(sc.out_blocks(&block), Some(bits), "{block:?}");
                seen[usize::from(expected)] += 1;
            }
        }
        assert!(seen[0] > 1000 && seen[1] > 1000, "{seen:?}");
    }

    /// The decode's integrated grid of a joint is the scan grid from the basis responses (the
    /// same path, to rounding), and it is only offered for the joint it was integrated for.
    #[test]
    fn pinning_in_metric_space_matches_the_exact_scan() {
        // Acceleration bounds only (positions and speeds far inside their limits), so that
        // both scans see the same violations: the kernel path (values from `u`, one
        // back-substitution at the end) against the path that updates the weights and the
        // grid after every node.
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        dmp.prepare_corrections();
        let m = dmp.n_basis();
        let nj = 2;
        let mut weights = crate::Weights::zeros(nj, m);
        for (i, w) in weights.data.iter_mut().enumerate() {
            *w = ((i as f64) * 0.43).sin() * 3e3;
        }
        let prim = Primitive {
            duration: 0.6,
            y_init: vec![0.2, -0.5],
            goal: vec![-0.6, 0.4],
            weights,
        };
        let resp = dmp.response_for(prim.duration).unwrap();
        // The acceleration of each joint at 60 instants, and bounds 5 % inside it where it is
        // large: many bounds, several per grid node.
        let mut bounds = Vec::new();
        for j in 0..nj {
            let (y0, g) = (prim.y_init[j], prim.goal[j]);
            let kj = dmp.kappa(y0, g, prim.duration);
            let n = resp.n;
            for i in 0..60 {
                let s = i as f64 / 59.0;
                let k = ((s * n as f64).round() as usize).min(n);
                let row = resp.row(k, 2);
                let acc = ((y0 - g) * row[m] + kj * dot(prim.weights.joint(j), &row[..m]))
                    / (prim.duration * prim.duration);
                if acc.abs() > 5.0 {
                    let b = 0.95 * acc;
                    let (lower, upper) = if acc > 0.0 {
                        (f64::NEG_INFINITY, b)
                    } else {
                        (b, f64::INFINITY)
                    };
                    bounds.push(NodeBound {
                        joint: j,
                        s,
                        derivative: 2,
                        lower,
                        upper,
                    });
                }
            }
        }
        assert!(bounds.len() > 30, "{} bounds", bounds.len());
        let limits = PathLimits {
            lower: &[-10.0, -10.0],
            upper: &[10.0, 10.0],
            guard: 1e-3,
            max_velocity: None,
            velocity_guard: 2e-3,
            max_nodes: 24,
            metric: CorrectionMetric::Acceleration,
            node_bounds: &bounds,
        };
        let mut scratch = LimitScratch::default();
        let (mut fast, mut exact) = (prim.clone(), prim.clone());
        let rf = dmp
            .keep_within_impl(&mut fast, &limits, &mut scratch, None, true)
            .unwrap();
        let re = dmp
            .keep_within_impl(&mut exact, &limits, &mut scratch, None, false)
            .unwrap();
        assert!(rf.max_weight_change > 1.0, "{rf:?}");
        assert!(rf.node_residual < rf.max_node_excess, "{rf:?}");
        for (a, b) in fast.weights.data.iter().zip(&exact.weights.data) {
            assert!(
                (a - b).abs() <= 1e-9 * re.max_weight_change,
                "{a} vs {b} ({re:?})"
            );
        }
        assert!((rf.node_residual - re.node_residual).abs() <= 1e-9 * re.max_node_excess);
    }

    #[test]
    fn scan_residuals_leave_the_weights_and_approximate_the_exact_residuals() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        dmp.prepare_corrections();
        let m = dmp.n_basis();
        let mut weights = crate::Weights::zeros(2, m);
        for (i, w) in weights.data.iter_mut().enumerate() {
            *w = ((i as f64) * 0.29).cos() * 4e3;
        }
        let prim = Primitive {
            duration: 0.5,
            y_init: vec![0.1, -0.3],
            goal: vec![0.9, 0.6],
            weights,
        };
        let traj = dmp.decode(&prim, &crate::DecodeOptions::default()).unwrap();
        // Upper limits a little under each joint's peak position: a path over its limit.
        let peak = |j: usize| {
            traj.q
                .iter()
                .skip(j)
                .step_by(2)
                .fold(f64::MIN, |a, &b| a.max(b))
        };
        let upper = [peak(0) - 0.01, peak(1) - 0.01];
        let limits = PathLimits {
            lower: &[-3.0, -3.0],
            upper: &upper,
            guard: 1e-3,
            max_velocity: None,
            velocity_guard: 2e-3,
            max_nodes: 24,
            metric: CorrectionMetric::Acceleration,
            node_bounds: &[],
        };
        let (mut exact, mut scan) = (prim.clone(), prim.clone());
        let mut scratch = LimitScratch::default();
        let re = dmp
            .keep_within_with(&mut exact, &limits, &mut scratch)
            .unwrap();
        scratch.set_scan_residuals(true);
        let rs = dmp
            .keep_within_with(&mut scan, &limits, &mut scratch)
            .unwrap();
        assert_eq!(exact.weights.data, scan.weights.data);
        assert!(re.max_excursion > 5e-3 && re.joints == 2, "{re:?}");
        assert!((re.residual - rs.residual).abs() <= 1e-6, "{re:?} {rs:?}");
        assert_eq!(re.max_excursion, rs.max_excursion);
    }

    #[test]
    fn the_decoded_joint_grid_is_the_response_grid() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let m = dmp.n_basis();
        let nj = 3;
        let mut weights = crate::Weights::zeros(nj, m);
        for (i, w) in weights.data.iter_mut().enumerate() {
            *w = ((i as f64) * 0.61).sin() * 2e3;
        }
        let mut prim = Primitive {
            duration: 0.55,
            y_init: vec![0.3, -0.2, 1.0],
            goal: vec![-0.4, 0.5, 1.2],
            weights,
        };
        let mut dec = crate::DecodeScratch::new(nj);
        let mut traj = crate::Trajectory::default();
        dmp.decode_into_with(&prim, &crate::DecodeOptions::default(), &mut traj, &mut dec)
            .unwrap();
        let resp = dmp.response_for(prim.duration).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for j in 0..nj {
            assert!(dec.joint_grid(&dmp, &prim, j, &mut a));
            let (y0, g) = (prim.y_init[j], prim.goal[j]);
            grid_values(
                &resp,
                prim.weights.joint(j),
                y0 - g,
                dmp.kappa(y0, g, prim.duration),
                true,
                &mut b,
            );
            assert_eq!(a.len(), b.len());
            let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            assert!(scale > 1e-3);
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-10 * scale,
                    "joint {j} entry {k}: {x} vs {y}"
                );
            }
        }
        // Another joint's weights changed: still offered; this joint's: not.
        prim.weights.joint_mut(1)[5] += 1.0;
        assert!(dec.joint_grid(&dmp, &prim, 0, &mut a));
        assert!(!dec.joint_grid(&dmp, &prim, 1, &mut a));
        // Another codec: not.
        let other = Dmp::new(crate::Settings::default()).unwrap();
        assert!(!dec.joint_grid(&other, &prim, 0, &mut a));
    }

    #[test]
    fn blocked_grid_values_match_one_dot_per_node() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let resp = dmp.response_for(0.7).unwrap();
        let m = resp.m;
        let w: Vec<f64> = (0..m).map(|a| (a as f64 * 0.37).sin() * 1e3).collect();
        let (e0, kj) = (-0.8, 1.3e-3);
        let mut fast = Vec::new();
        grid_values(&resp, &w, e0, kj, true, &mut fast);
        let mut plain = vec![0.0; fast.len()];
        grid_values_body(&resp, &w, e0, kj, &mut plain);
        for k in 0..=resp.n {
            for d in 0..2 {
                let row = resp.row(k, d);
                let naive =
                    e0 * row[m] + kj * row[..m].iter().zip(&w).map(|(r, x)| r * x).sum::<f64>();
                let scale = naive.abs().max(1e-3);
                for v in [fast[2 * k + d], plain[2 * k + d]] {
                    assert!(
                        (v - naive).abs() <= 1e-12 * scale,
                        "node {k} d {d}: {v} vs {naive}"
                    );
                }
            }
        }
        grid_values(&resp, &w, e0, kj, false, &mut fast);
        assert!(fast.iter().all(|&v| v == 0.0));
    }

    /// The blocked single-precision change of `GridKernel::combine` equals the row-by-row sum
    /// in double precision to single-precision rounding, for every entry (the blocks and the
    /// entries after the last whole block) and for more rows than one sweep takes.
    #[test]
    fn combine_in_blocks_matches_the_row_by_row_sum() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let resp = dmp.response_for(0.7).unwrap();
        let n = resp.n;
        let g = resp
            .acc_metric
            .get()
            .expect("fixed codec builds its metric");
        let kern = GridKernel::build(&resp, g);
        let len = kern.len;
        assert_ne!(
            len % COMBINE_BLOCK,
            0,
            "the test needs a partial last block"
        );
        let kj = 0.8;
        for nr in [5, COMBINE_ROWS + 6] {
            let rows: Vec<(usize, usize, f64)> = (0..nr)
                .map(|r| ((r * 37) % (n + 1), r % 3, 1.0 + 0.1 * r as f64))
                .collect();
            let z: Vec<f64> = (0..nr).map(|r| ((r as f64) * 1.7).sin()).collect();
            let grid0: Vec<f64> = (0..len).map(|i| (i as f64 * 0.01).cos()).collect();
            let mut fast = vec![0.0; len];
            kern.combine(&grid0, &rows, &z, kj, &mut fast);
            let mut sum = vec![0.0; len];
            let mut size = vec![0.0f64; len];
            for (&(k, d, alpha), &zr) in rows.iter().zip(&z) {
                let col = &kern.cols[(3 * k + d) * len..(3 * k + d + 1) * len];
                for i in 0..len {
                    let t = kj * zr * alpha * f64::from(col[i]);
                    sum[i] += t;
                    size[i] += t.abs();
                }
            }
            let top = size.iter().fold(0.0f64, |a, &b| a.max(b));
            assert!(top > 0.0);
            for i in 0..len {
                let err = (fast[i] - (grid0[i] + sum[i])).abs();
                assert!(
                    err <= 1e-6 * top + 1e-15,
                    "{nr} rows, entry {i}: {} against {} (terms up to {top})",
                    fast[i],
                    grid0[i] + sum[i]
                );
            }
        }
    }

    /// The kernel's grid change equals the grid of the weight change it stands for:
    /// `grid(w0 + H^-1 C^T z) - grid(w0) = kj sum_r z_r alpha_r K_r`.
    #[test]
    fn grid_kernel_combination_equals_the_grid_of_the_weight_change() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let resp = dmp.response_for(0.7).unwrap();
        let (m, n) = (resp.m, resp.n);
        let g = resp
            .acc_metric
            .get()
            .expect("fixed codec builds its metric");
        let kern = GridKernel::build(&resp, g);
        let w0: Vec<f64> = (0..m).map(|a| (a as f64 * 0.37).sin() * 1e3).collect();
        let (e0, kj) = (-0.8, 1.3e-3);
        let rows = [
            (n, 0, 1.0),
            (n, 1, 1.0),
            (n, 2, 1.0),
            (40, 1, 2.0),
            (131, 0, -0.5),
            (200, 2, 0.1),
        ];
        let z = [0.3, -1.1, 0.02, 4.0, -2.5, 0.7];
        // dw = H^-1 sum_r z_r alpha_r r_(k_r, d_r), H = G G^T.
        let mut dw = vec![0.0; m];
        for (&(k, d, alpha), &zr) in rows.iter().zip(&z) {
            for a in 0..m {
                dw[a] += zr * alpha * resp.row(k, d)[a];
            }
        }
        forward_subst(g, m, &mut dw);
        back_subst_t(g, m, &mut dw);
        let w1: Vec<f64> = w0.iter().zip(&dw).map(|(a, b)| a + b).collect();
        let (mut grid0, mut exact) = (Vec::new(), Vec::new());
        grid_values(&resp, &w0, e0, kj, true, &mut grid0);
        grid_values(&resp, &w1, e0, kj, true, &mut exact);
        let mut fast = vec![0.0; grid0.len()];
        kern.combine(&grid0, &rows, &z, kj, &mut fast);
        let scale = exact
            .iter()
            .zip(&grid0)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(scale > 0.0);
        for i in 0..fast.len() {
            assert!(
                (fast[i] - exact[i]).abs() <= 1e-5 * scale,
                "entry {i}: kernel {} exact {}",
                fast[i],
                exact[i]
            );
        }
    }
}
