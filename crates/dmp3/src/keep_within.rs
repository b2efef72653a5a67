//! The active-set correction of [`Dmp::keep_within`] (the maths: `limits.rs`): per joint, the
//! scan of the grid for the worst violation, the growing Cholesky factor of `C C^T`, and the
//! grid moved with each solve.

use std::borrow::Cow;

use crate::limits::{
    ActiveSet, CorrectionMetric, LimitCorrection, LimitScratch, NodeBound, PathLimits,
};
use crate::linalg::{back_subst_t, dot, forward_step, forward_subst, push_row, solve_back};
use crate::response::{GridKernel, Response, grid_values};
use crate::screen::NodeScreen;
use crate::{Dmp, Error, Primitive};
use tomp_simd::cpu_dispatch;

impl Dmp {
    /// Changes the weights of every joint whose decoded path (on the RK4 grid) leaves
    /// `[lower + guard, upper - guard]`, by the smallest change that brings it back with the end
    /// state unchanged (`limits` module docs), at most `max_nodes` active grid nodes per joint. The start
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
    /// corrected together (one minimal change per joint), see the `limits` module docs. A joint whose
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

    cpu_dispatch! {
        /// The correction, compiled for AVX2 + FMA where the CPU has them (its scans and
        /// bookkeeping, not only its kernels; the same operations, so the same results).
        /// `use_kernel` `false`: the scan without the grid kernel (each pinned node's grid
        /// evaluated afresh; the reference of the tests).
        fn keep_within_impl / keep_within_avx2 ["avx2", "fma"] (
            &self,
            prim: &mut Primitive,
            limits: &PathLimits<'_>,
            scratch: &mut LimitScratch,
            decoded: Option<&crate::DecodeScratch>,
            use_kernel: bool,
        ) -> Result<LimitCorrection, Error> => keep_within_body
    }

    /// The correction: the checks, the metric and the kernel, then each joint in turn.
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
        let nj = prim.dof();
        limits.check(nj)?;
        let resp = self.response_for(prim.duration)?;
        // Metric factor G (H = G G^T, lower, row-major m x m): rows r of C become G^-1 r, the
        // minimum-norm u gives dw = G^-T u. The acceleration responses are shared by all joints
        // (kappa_j / T^2 scales them per joint and cancels in the minimiser).
        let metric: Option<&[f64]> = match limits.metric {
            CorrectionMetric::Weights => None,
            CorrectionMetric::Acceleration => resp.acceleration_factor()?,
        };
        let mut out = LimitCorrection::default();
        let LimitScratch {
            set,
            scan_residuals,
            joint_bounds,
        } = scratch;
        // The kernel is built once per codec (a response computed per call would rebuild it).
        let kernel = match (&resp, metric) {
            (Cow::Borrowed(r), Some(g)) if use_kernel => {
                Some(r.grid_kernel.get_or_init(|| GridKernel::build(r, g)))
            }
            _ => None,
        };
        let tables = Tables {
            resp: &resp,
            metric,
            kernel,
        };
        for j in 0..nj {
            fill_joint_bounds(joint_bounds, limits.node_bounds, j, resp.n);
            let scan = JointScan::new(self, tables, limits, prim, j, joint_bounds);
            let needed = scan.with_position || scan.vmax.is_some();
            if !(needed && decoded.is_some_and(|dec| dec.joint_grid(self, prim, j, &mut set.grid)))
            {
                grid_values(
                    &resp,
                    prim.weights.joint(j),
                    scan.e0,
                    scan.kj,
                    needed,
                    &mut set.grid,
                );
            }
            if scan
                .worst(Weighting::Weights(prim.weights.joint(j)), &set.grid, &[])
                .is_none()
            {
                continue;
            }
            set.correct(
                &scan,
                prim.weights.joint_mut(j),
                limits.max_nodes,
                *scan_residuals,
                &mut out,
            );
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

/// The tables one correction reads for every joint.
#[derive(Clone, Copy)]
struct Tables<'a> {
    resp: &'a Response,
    /// Cholesky factor of the acceleration metric (`None`: the weight metric).
    metric: Option<&'a [f64]>,
    /// The grid kernel (`None`: each pinned node's grid evaluated afresh).
    kernel: Option<&'a GridKernel>,
}

/// The worst violation not yet active: (node, derivative, normalised excess, bound, excess in
/// physical units).
type Violation = (usize, usize, f64, f64, f64);

/// The node bounds of joint `j` at their nearest grid nodes: (node, derivative, lower, upper).
#[inline(always)]
fn fill_joint_bounds(
    out: &mut Vec<(usize, usize, f64, f64)>,
    bounds: &[NodeBound],
    j: usize,
    n: usize,
) {
    let node_of = |s: f64| ((s * n as f64).round() as usize).min(n);
    out.clear();
    out.extend(
        bounds
            .iter()
            .filter(|b| b.joint == j)
            .map(|b| (node_of(b.s), b.derivative, b.lower, b.upper)),
    );
}

/// One joint's bounds, and its values at the grid nodes (the scan reads them from the grid,
/// see `grid_values`; the node bounds and the pinned rows' targets evaluate them one by one).
struct JointScan<'a> {
    resp: &'a Response,
    metric: Option<&'a [f64]>,
    kernel: Option<&'a GridKernel>,
    /// The joint's node bounds (see [`fill_joint_bounds`]).
    bounds: &'a [(usize, usize, f64, f64)],
    m: usize,
    n: usize,
    /// The guarded position range.
    lo: f64,
    hi: f64,
    /// Whether the position is bounded (start and goal inside the guarded range).
    with_position: bool,
    /// Speed limit, the bound a pinned speed is put on, and the speed that counts as over.
    vmax: Option<f64>,
    vbound: Option<f64>,
    vdetect: Option<f64>,
    /// Smallest distance (nodes) between two active nodes of one derivative.
    sep: usize,
    g: f64,
    e0: f64,
    kj: f64,
    inv_t: f64,
}

impl<'a> JointScan<'a> {
    #[inline(always)]
    fn new(
        dmp: &Dmp,
        tables: Tables<'a>,
        limits: &PathLimits<'_>,
        prim: &Primitive,
        j: usize,
        bounds: &'a [(usize, usize, f64, f64)],
    ) -> Self {
        let (m, n) = (tables.resp.m, tables.resp.n);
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
        JointScan {
            resp: tables.resp,
            metric: tables.metric,
            kernel: tables.kernel,
            bounds,
            m,
            n,
            lo,
            hi,
            with_position,
            vmax,
            vbound,
            vdetect,
            sep: (n / (2 * m)).max(1),
            g,
            e0: y0 - g,
            kj: dmp.kappa(y0, g, prim.duration),
            inv_t: 1.0 / prim.duration,
        }
    }

    /// Scale of derivative `d` (0: position, 1: velocity, 2: acceleration) to physical units.
    #[inline(always)]
    fn scale(&self, d: usize) -> f64 {
        match d {
            0 => 1.0,
            1 => self.inv_t,
            _ => self.inv_t * self.inv_t,
        }
    }

    /// Derivative `d` at node `k` for the weights `w`, in physical units.
    #[inline(always)]
    fn value(&self, w: &[f64], k: usize, d: usize) -> f64 {
        let m = self.m;
        let row = self.resp.row(k, d);
        let acc = self.e0 * row[m] + self.kj * dot(w, &row[..m]);
        acc * self.scale(d) + if d == 0 { self.g } else { 0.0 }
    }

    /// With the kernel, the weights are updated only once the nodes are chosen: while
    /// pinning, a bound's value is its value at `w0` (`base`) plus the change
    /// `kj T^-d r^(d)(s_k) dw = kj T^-d (G^-1 r^(d)(s_k)) . u` of the metric-space change
    /// `u = G^T dw` (`GridKernel::row`).
    #[inline(always)]
    fn pinned_value(&self, u: &[f64], base: f64, k: usize, d: usize) -> f64 {
        let kern = self.kernel.expect("pinned values need the kernel");
        base + self.kj * self.scale(d) * dot(u, kern.row(k, d))
    }

    /// The worst violation not yet active. `w`: the weights, or `(u, base values)` while
    /// pinning with the kernel; `skip`: the `taken` flags of the active nodes (empty: none).
    #[inline(always)]
    fn worst(&self, w: Weighting<'_>, grid: &[f64], skip: &[bool]) -> Option<Violation> {
        let n = self.n;
        let (lo, hi, g, inv_t) = (self.lo, self.hi, self.g, self.inv_t);
        let with_position = self.with_position;
        let mut best: Option<Violation> = None;
        let mut consider = |k: usize, d: usize, ex: f64, norm: f64, target: f64| {
            let taken = skip.get(d * (n + 1) + k).copied().unwrap_or(false);
            if ex > 0.0 && best.is_none_or(|b| ex / norm > b.2) && !taken {
                best = Some((k, d, ex / norm, target, ex));
            }
        };
        // Most nodes are inside their bounds: eight at a time first (the same
        // comparisons, `NodeScreen`), node by node only in a block with one outside.
        let range = (hi - lo).max(1e-9);
        let speed = self.vbound.zip(self.vdetect).zip(self.vmax);
        let screen = NodeScreen::new(g, lo, hi, inv_t, with_position, self.vdetect);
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
        for (i, &(k, d, lower, upper)) in self.bounds.iter().enumerate() {
            let v = match w {
                Weighting::Weights(w) => self.value(w, k, d),
                Weighting::Metric(u, base) => self.pinned_value(u, base[i], k, d),
            };
            if v > upper {
                consider(k, d, v - upper, upper.abs().max(1e-9), upper);
            } else if v < lower {
                consider(k, d, lower - v, lower.abs().max(1e-9), lower);
            }
        }
        best
    }

    /// Largest position excursion (rad), relative speed excess over the bound and node bound
    /// violation, each at least 0.
    #[inline(always)]
    fn excess(&self, w: &[f64], grid: &[f64]) -> (f64, f64, f64) {
        let (lo, hi, g, inv_t) = (self.lo, self.hi, self.g, self.inv_t);
        let (with_position, vdetect, vmax) = (self.with_position, self.vdetect, self.vmax);
        // A clean block (`NodeScreen`) adds nothing above 0 to either maximum.
        let (mut p, mut v) = (0.0f64, 0.0f64);
        let screen = NodeScreen::new(g, lo, hi, inv_t, with_position, vdetect);
        screen.for_each_out(grid, self.n, |block| {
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
        for &(k, d, lower, upper) in self.bounds {
            let v = self.value(w, k, d);
            e = e.max(v - upper).max(lower - v);
        }
        (p.max(0.0), v.max(0.0), e)
    }
}

impl ActiveSet {
    /// Corrects one joint whose scan found a violation in `grid`: `w` are its weights,
    /// changed in place; what was done is added to `out`.
    #[inline(always)]
    fn correct(
        &mut self,
        scan: &JointScan<'_>,
        w: &mut [f64],
        max_nodes: usize,
        scan_residuals: bool,
        out: &mut LimitCorrection,
    ) {
        let (p0, v0, e0_nodes) = scan.excess(w, &self.grid);
        out.joints += 1;
        out.max_excursion = out.max_excursion.max(p0);
        out.max_velocity_excess = out.max_velocity_excess.max(v0);
        out.max_node_excess = out.max_node_excess.max(e0_nodes);
        self.start(scan, w);
        while self.active.len() < max_nodes && self.rhs.len() == 3 + self.active.len() {
            if !self.pin_next(scan, w) {
                break;
            }
        }
        self.finish(scan, w, scan_residuals);
        for (a, b) in w.iter().zip(self.w0.iter()) {
            out.max_weight_change = out.max_weight_change.max((a - b).abs());
        }
        let (p1, v1, e1) = scan.excess(w, &self.grid);
        out.node_residual = out.node_residual.max(e1);
        out.residual = out.residual.max(p1);
        out.velocity_residual = out.velocity_residual.max(v1);
    }

    /// Starts from the weights `w` with no active node: the three end rows.
    #[inline(always)]
    fn start(&mut self, scan: &JointScan<'_>, w: &[f64]) {
        let (m, n) = (scan.m, scan.n);
        self.active.clear();
        self.taken.clear();
        self.taken.resize(3 * (n + 1), false);
        self.w0.clear();
        self.w0.extend_from_slice(w);
        // C = [E (3 end rows); R_A], b = [0; targets - value_A(w0)], solved for the change
        // from the original weights so that earlier active nodes stay on their targets. The
        // Cholesky factor of C C^T grows by one row per active node (O(nr m + nr^2) per node).
        self.rows.clear();
        self.rhs.clear();
        self.fwd.clear();
        self.chol.clear();
        self.row_nodes.clear();
        self.grid0.clear();
        self.grid0.extend_from_slice(&self.grid);
        self.base.clear();
        if scan.kernel.is_some() {
            let w0 = &self.w0;
            self.base
                .extend(scan.bounds.iter().map(|&(k, d, _, _)| scan.value(w0, k, d)));
        }
        for e in 0..3 {
            self.r.clear();
            match scan.kernel {
                Some(kern) => self.r.extend_from_slice(kern.row(n, e)),
                None => {
                    self.r.extend_from_slice(&scan.resp.end_row(e)[..m]);
                    if let Some(g) = scan.metric {
                        forward_subst(g, m, &mut self.r);
                    }
                }
            }
            if !push_row(&mut self.rows, &mut self.chol, &mut self.tmp, m, &self.r) {
                break;
            }
            self.rhs.push(0.0);
            forward_step(&self.chol, &self.rhs, &mut self.fwd);
            self.row_nodes.push((n, e, 1.0));
        }
        // With the kernel, `dw` holds `u` (the change in metric space, `G^T dw`) until the
        // back-substitution after the last node.
        self.dw.clear();
        self.dw.resize(m, 0.0);
    }

    /// Puts the worst violation not yet active on its bound and solves again; `false` when
    /// none is left or its row depends on the active ones.
    #[inline(always)]
    fn pin_next(&mut self, scan: &JointScan<'_>, w: &mut [f64]) -> bool {
        let (m, n) = (scan.m, scan.n);
        let weighting = match scan.kernel {
            Some(_) => Weighting::Metric(&self.dw, &self.base),
            None => Weighting::Weights(w),
        };
        let Some((k, d, _, target, _)) = scan.worst(weighting, &self.grid, &self.taken) else {
            return false;
        };
        let c = scan.kj * scan.scale(d);
        self.r.clear();
        match scan.kernel {
            Some(kern) => self.r.extend(kern.row(k, d).iter().map(|x| c * x)),
            None => {
                self.r
                    .extend(scan.resp.row(k, d)[..m].iter().map(|x| c * x));
                if let Some(g) = scan.metric {
                    forward_subst(g, m, &mut self.r);
                }
            }
        }
        if !push_row(&mut self.rows, &mut self.chol, &mut self.tmp, m, &self.r) {
            return false;
        }
        self.active.push((k, d));
        let near = k.saturating_sub(scan.sep - 1)..=(k + scan.sep - 1).min(n);
        self.taken[d * (n + 1)..(d + 1) * (n + 1)][near].fill(true);
        self.row_nodes.push((k, d, c));
        self.rhs.push(target - scan.value(&self.w0, k, d));
        forward_step(&self.chol, &self.rhs, &mut self.fwd);
        solve_back(&self.chol, &self.fwd, &mut self.z);
        self.change_from_z(m);
        self.move_grid(scan, w);
        true
    }

    /// `dw = rows^T z`, row by row (contiguous) in the order of a per-entry sum over the rows,
    /// starting from the neutral element of `f64::sum`.
    #[inline(always)]
    fn change_from_z(&mut self, m: usize) {
        self.dw.clear();
        self.dw.resize(m, std::iter::empty::<f64>().sum::<f64>());
        for (row, zr) in self.rows.chunks_exact(m).zip(self.z.iter()) {
            for (d, x) in self.dw.iter_mut().zip(row) {
                *d += x * zr;
            }
        }
    }

    /// The scan grid after a solve: moved by the kernel, or evaluated at the new weights.
    #[inline(always)]
    fn move_grid(&mut self, scan: &JointScan<'_>, w: &mut [f64]) {
        let m = scan.m;
        match scan.kernel {
            // The grid moves by kj sum_r z_r K_r (the rows' grid responses).
            Some(kern) => kern.combine(
                &self.grid0,
                &self.row_nodes,
                &self.z,
                scan.kj,
                &mut self.grid,
            ),
            None => {
                if let Some(g) = scan.metric {
                    back_subst_t(g, m, &mut self.dw);
                }
                for a in 0..m {
                    w[a] = self.w0[a] + self.dw[a];
                }
                grid_values(scan.resp, w, scan.e0, scan.kj, true, &mut self.grid);
            }
        }
    }

    /// With the kernel: the weights from the last solve, and the residuals from the exact
    /// grid (the kernel is single precision) unless the scan's will do.
    #[inline(always)]
    fn finish(&mut self, scan: &JointScan<'_>, w: &mut [f64], scan_residuals: bool) {
        let m = scan.m;
        if let Some(g) = scan.metric
            && scan.kernel.is_some()
            && !self.active.is_empty()
        {
            back_subst_t(g, m, &mut self.dw);
            for a in 0..m {
                w[a] = self.w0[a] + self.dw[a];
            }
            if !scan_residuals {
                grid_values(scan.resp, w, scan.e0, scan.kj, true, &mut self.grid);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// The decode's integrated grid of a joint is the scan grid from the basis responses (the
    /// same path, to rounding), and it is only offered for the joint it was integrated for.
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
}
