//! The prediction core shared by [`crate::ExactGp`] and [`crate::SparseGp`]: basis points,
//! weights `alpha` and the triangular factors for the variance, plus the caller-owned scratch.

use crate::data::{Points, Standardizer};
use crate::error::{Result, SgprError};
use crate::kernel::ArdRbf;
use crate::linalg::{dot, forward_subst_packed};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tomp_simd::cpu_dispatch;

/// How the variance is assembled from the stored (row-packed lower-triangular) factors, with
/// `v = L^{-1} k_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum VarianceFactors {
    /// Exact GP: `V = k** - |v|^2`, `L L^T = K_nn + s_n^2 I`.
    Exact { l: Vec<f64> },
    /// Whitened SoR: `V = k** - |v|^2 + |L_B^{-1} v|^2`, `L L^T = K_mm`,
    /// `L_B L_B^T = I + L^{-1} K_mn K_nm L^{-T} / s_n^2`.
    Whitened { l: Vec<f64>, lb: Vec<f64> },
    /// Direct SoR: `V = k** - |v|^2 + s_n^2 |L_M^{-1} k_m|^2`, `L_M L_M^T = s_n^2 K_mm + K_mn K_nm`.
    Direct {
        l: Vec<f64>,
        lm: Vec<f64>,
        noise_variance: f64,
    },
}

/// Everything a prediction needs; plain `Vec<f64>` storage so serde never sees a faer type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Core {
    pub d: usize,
    pub p: usize,
    pub m: usize,
    pub x_scaler: Standardizer,
    pub y_scaler: Standardizer,
    pub hyper_kernel: ArdRbf,
    pub noise_variance: f64,
    /// `u_k = (x_k - mean_k) * x_mult[k]` maps raw inputs to the scaled space (`1 / (std_k l_k)`).
    pub x_mult: Vec<f64>,
    /// Basis points in scaled coordinates, dimension-major (`basis_t[k * m + a]`), `m * d`.
    pub basis_t: Vec<f64>,
    /// Weights, row-major `m x p`, already multiplied by `s_f^2` and the output scale, so that
    /// `mean_j = y_mean_j + sum_a exp(-|u - z_a|^2) alpha[a * p + j]`.
    pub alpha: Vec<f64>,
    /// Optional single-precision copy of `alpha` used by the mean (halves the bytes per query).
    /// A run-time choice: not serialised (a deserialised model uses f64 weights).
    #[serde(skip)]
    pub alpha32: Option<Vec<f32>>,
    pub variance: Option<VarianceFactors>,
    /// Split the single-query mean over two rayon tasks (run-time choice, not serialised).
    #[serde(skip)]
    pub split_mean: bool,
}

/// Caller-owned workspace for single-query prediction; sized by [`crate::SparseGp::scratch`]
/// (or `ExactGp::scratch`) and reused, so a prediction allocates nothing.
#[derive(Clone, Debug)]
pub struct PredictScratch {
    /// Scaled query, `d`.
    u: Vec<f64>,
    /// Kernel values `exp(-r^2)` against the `m` basis points.
    k: Vec<f64>,
    /// Triangular-solve workspace, `m` (variance only).
    v: Vec<f64>,
    /// Second triangular-solve workspace, `m` (variance only).
    w: Vec<f64>,
    /// Partial sums of the second half of a split mean, `p` (empty: no split possible).
    out2: Vec<f64>,
}

impl PredictScratch {
    /// Workspace for a model with `d` inputs and `m` basis (inducing) points. (It cannot
    /// serve the two-task mean of [`crate::SparseGp::set_split_mean`], which then runs on one
    /// thread; the model's own `scratch()` can.)
    pub fn new(d: usize, m: usize) -> Self {
        Self::with_outputs(d, m, 0)
    }

    /// Workspace for `d` inputs, `m` basis points and `p` outputs (`p` doubles more than
    /// [`PredictScratch::new`], used by the two-task mean).
    pub fn with_outputs(d: usize, m: usize, p: usize) -> Self {
        Self {
            u: vec![0.0; d],
            k: vec![0.0; m],
            v: vec![0.0; m],
            w: vec![0.0; m],
            out2: vec![0.0; p],
        }
    }

    /// Unit-free kernel correlations `k_a / s_f^2 = exp(-(x - z_a)^T W (x - z_a))` in `[0, 1]`
    /// between the last predicted query `x` and the `m` basis (inducing) points `z_a`, in basis
    /// order; valid after any `predict_*_into` call with this scratch (undefined contents before
    /// the first). Costs nothing: the prediction computes them anyway.
    pub fn kernel_values(&self) -> &[f64] {
        &self.k
    }

    /// `max_a k_a / s_f^2` over [`PredictScratch::kernel_values`] (1 on a basis point, towards 0
    /// far from all of them); `0` for an empty basis. One pass over `m` values, no allocation.
    pub fn max_kernel_value(&self) -> f64 {
        max_value(&self.k)
    }
}

/// Maximum of non-negative values with four independent accumulators (vectorisable).
fn max_value(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a = if x > *a { x } else { *a };
        }
    }
    for &x in tail {
        acc[0] = if x > acc[0] { x } else { acc[0] };
    }
    acc[0].max(acc[1]).max(acc[2].max(acc[3]))
}

impl Core {
    pub fn new(
        x_scaler: Standardizer,
        y_scaler: Standardizer,
        kernel: ArdRbf,
        noise_variance: f64,
        basis: &Points,
        alpha_std: &[f64],
        variance: Option<VarianceFactors>,
    ) -> Self {
        let (m, d) = (basis.n, basis.d);
        let p = y_scaler.mean.len();
        // A fixed input is left out of the kernel: its multiplier is 0, so the query's value
        // (rounding noise, an encoder's reading) cannot move the prediction.
        let x_mult = x_scaler
            .scale
            .iter()
            .zip(&kernel.length_scales)
            .enumerate()
            .map(|(k, (s, l))| {
                if x_scaler.is_fixed(k) {
                    0.0
                } else {
                    1.0 / (s * l)
                }
            })
            .collect();
        // alpha_std is column-major m x p in standardised output units.
        let sf2 = kernel.signal_variance;
        let mut alpha = vec![0.0; m * p];
        for j in 0..p {
            let c = sf2 * y_scaler.scale[j];
            for a in 0..m {
                alpha[a * p + j] = c * alpha_std[j * m + a];
            }
        }
        Self {
            d,
            p,
            m,
            x_scaler,
            y_scaler,
            hyper_kernel: kernel,
            noise_variance,
            x_mult,
            basis_t: basis.t.clone(),
            alpha,
            alpha32: None,
            variance,
            split_mean: false,
        }
    }

    pub fn scratch(&self) -> PredictScratch {
        PredictScratch::with_outputs(self.d, self.m, self.p)
    }

    fn check(&self, x: &[f64], out: &[f64], s: &PredictScratch) -> Result<()> {
        if x.len() != self.d {
            return Err(SgprError::Dimension {
                what: "query input",
                expected: self.d,
                got: x.len(),
            });
        }
        if out.len() != self.p {
            return Err(SgprError::Dimension {
                what: "prediction output",
                expected: self.p,
                got: out.len(),
            });
        }
        if s.u.len() != self.d || s.k.len() != self.m || s.v.len() != self.m {
            return Err(SgprError::Dimension {
                what: "scratch (basis points)",
                expected: self.m,
                got: s.k.len(),
            });
        }
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(SgprError::NonFinite {
                what: "query input",
                index,
            });
        }
        Ok(())
    }

    /// `s.u = scaled query`, then `s.k[a] = exp(-|u - z_a|^2)`.
    #[inline]
    fn kernel_vector(&self, x: &[f64], s: &mut PredictScratch) {
        self.scale_query(x, &mut s.u);
        sq_dist_exp(&self.basis_t, self.m, 0, &s.u, &mut s.k);
    }

    #[inline]
    fn scale_query(&self, x: &[f64], u: &mut [f64]) {
        for ((u, x), (mu, mult)) in u
            .iter_mut()
            .zip(x)
            .zip(self.x_scaler.mean.iter().zip(&self.x_mult))
        {
            *u = (x - mu) * mult;
        }
    }

    /// `out = y_mean + alpha^T k` (f64 or single-precision weights), SIMD-dispatched.
    #[inline]
    fn combine(&self, k: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.y_scaler.mean);
        self.accumulate(0, k, out);
    }

    /// `out += alpha[first.., :]^T k` over the rows `first .. first + k.len()`.
    #[inline]
    fn accumulate(&self, first: usize, k: &[f64], out: &mut [f64]) {
        let (p, rows) = (self.p, first..first + k.len());
        match &self.alpha32 {
            Some(a32) => combine_f32(&a32[rows.start * p..rows.end * p], k, p, out),
            None => combine_f64(&self.alpha[rows.start * p..rows.end * p], k, p, out),
        }
    }

    /// The mean with the basis split in two halves, one rayon task each (kernel values and
    /// the product for its half); the halves' sums are added at the end.
    fn mean_split(&self, x: &[f64], s: &mut PredictScratch, out: &mut [f64]) {
        self.scale_query(x, &mut s.u);
        // Multiple of 8 so both halves use the 8-row loop fully.
        let h = (self.m / 2) & !7;
        let PredictScratch { u, k, out2, .. } = s;
        let (k_lo, k_hi) = k.split_at_mut(h);
        let u: &[f64] = u;
        rayon::join(
            || {
                sq_dist_exp(&self.basis_t, self.m, 0, u, k_lo);
                out.copy_from_slice(&self.y_scaler.mean);
                self.accumulate(0, k_lo, out);
            },
            || {
                sq_dist_exp(&self.basis_t, self.m, h, u, k_hi);
                out2.fill(0.0);
                self.accumulate(h, k_hi, out2);
            },
        );
        for (o, b) in out.iter_mut().zip(out2.iter()) {
            *o += b;
        }
    }

    /// Keeps only the outputs `keep` (in that order); see [`crate::SparseGp::select_outputs`].
    pub fn select_outputs(&mut self, keep: &[usize]) -> Result<()> {
        let p = self.p;
        if keep.is_empty() {
            return Err(SgprError::Setting {
                name: "keep",
                reason: "at least one output must be kept".into(),
            });
        }
        if let Some(&bad) = keep.iter().find(|&&j| j >= p) {
            return Err(SgprError::Setting {
                name: "keep",
                reason: format!("output {bad} does not exist (the model has {p})"),
            });
        }
        let q = keep.len();
        let mut alpha = Vec::with_capacity(self.m * q);
        for row in self.alpha.chunks_exact(p) {
            alpha.extend(keep.iter().map(|&j| row[j]));
        }
        self.alpha = alpha;
        let pick = |v: &[f64]| keep.iter().map(|&j| v[j]).collect::<Vec<_>>();
        self.y_scaler.mean = pick(&self.y_scaler.mean);
        self.y_scaler.scale = pick(&self.y_scaler.scale);
        self.p = q;
        let single = self.alpha32.is_some();
        self.set_single_precision(single);
        Ok(())
    }

    /// Store a single-precision copy of the weights and use it for the mean (or drop it).
    pub fn set_single_precision(&mut self, on: bool) {
        self.alpha32 = on.then(|| self.alpha.iter().map(|&v| v as f32).collect());
    }

    pub fn predict_mean_into(
        &self,
        x: &[f64],
        s: &mut PredictScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.check(x, out, s)?;
        if self.split_mean && s.out2.len() == self.p && self.m >= 64 {
            self.mean_split(x, s, out);
        } else {
            self.kernel_vector(x, s);
            self.combine(&s.k, out);
        }
        Ok(())
    }

    /// Latent variance in standardised units (same for every output).
    fn latent_variance(&self, s: &mut PredictScratch) -> Result<f64> {
        let sf2 = self.hyper_kernel.signal_variance;
        let factors = self.variance.as_ref().ok_or(SgprError::NoVariance)?;
        for (v, k) in s.v.iter_mut().zip(&s.k) {
            *v = sf2 * k;
        }
        let var = match factors {
            VarianceFactors::Exact { l } => {
                forward_subst_packed(l, &mut s.v);
                sf2 - dot(&s.v, &s.v)
            }
            VarianceFactors::Whitened { l, lb } => {
                forward_subst_packed(l, &mut s.v);
                s.w.copy_from_slice(&s.v);
                forward_subst_packed(lb, &mut s.w);
                sf2 - dot(&s.v, &s.v) + dot(&s.w, &s.w)
            }
            VarianceFactors::Direct {
                l,
                lm,
                noise_variance,
            } => {
                s.w.copy_from_slice(&s.v);
                forward_subst_packed(l, &mut s.v);
                forward_subst_packed(lm, &mut s.w);
                sf2 - dot(&s.v, &s.v) + noise_variance * dot(&s.w, &s.w)
            }
        };
        Ok(var.max(0.0))
    }

    pub fn predict_into(
        &self,
        x: &[f64],
        s: &mut PredictScratch,
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        self.check(x, mean, s)?;
        if variance.len() != self.p {
            return Err(SgprError::Dimension {
                what: "variance output",
                expected: self.p,
                got: variance.len(),
            });
        }
        self.kernel_vector(x, s);
        self.combine(&s.k, mean);
        let v = self.latent_variance(s)?;
        for (o, sc) in variance.iter_mut().zip(&self.y_scaler.scale) {
            *o = v * sc * sc;
        }
        Ok(())
    }

    fn check_batch(&self, xs: &[f64], out: &[f64]) -> Result<usize> {
        if !xs.len().is_multiple_of(self.d) {
            return Err(SgprError::Dimension {
                what: "batch inputs (multiple of d)",
                expected: xs.len().div_ceil(self.d) * self.d,
                got: xs.len(),
            });
        }
        let q = xs.len() / self.d;
        if out.len() != q * self.p {
            return Err(SgprError::Dimension {
                what: "batch outputs (queries * p)",
                expected: q * self.p,
                got: out.len(),
            });
        }
        if let Some(index) = xs.iter().position(|v| !v.is_finite()) {
            return Err(SgprError::NonFinite {
                what: "batch inputs",
                index,
            });
        }
        Ok(q)
    }

    pub fn predict_mean_batch(&self, xs: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_batch(xs, out)?;
        out.par_chunks_mut(self.p)
            .zip(xs.par_chunks(self.d))
            .with_min_len(8)
            .try_for_each_init(
                || self.scratch(),
                |s, (o, x)| self.predict_mean_into(x, s, o),
            )
    }

    pub fn predict_batch(&self, xs: &[f64], mean: &mut [f64], variance: &mut [f64]) -> Result<()> {
        self.check_batch(xs, mean)?;
        if variance.len() != mean.len() {
            return Err(SgprError::Dimension {
                what: "batch variance",
                expected: mean.len(),
                got: variance.len(),
            });
        }
        if self.variance.is_none() {
            return Err(SgprError::NoVariance);
        }
        mean.par_chunks_mut(self.p)
            .zip(variance.par_chunks_mut(self.p))
            .zip(xs.par_chunks(self.d))
            .with_min_len(2)
            .try_for_each_init(
                || self.scratch(),
                |s, ((mo, vo), x)| self.predict_into(x, s, mo, vo),
            )
    }
}

/// `out += sum_a k[a] alpha[a, :]`, rows four at a time so `out` is loaded and stored once per
/// four rows; the inner loop runs contiguously over the `p` outputs. Generic over the storage
/// precision (accumulation is always f64).
#[inline(always)]
fn combine_rows<T: Copy + Into<f64>>(alpha: &[T], k: &[f64], p: usize, out: &mut [f64]) {
    // Eight rows per pass, so `out` is loaded and stored once per eight weight rows.
    let rows8 = alpha.chunks_exact(8 * p);
    let tail = rows8.remainder();
    for (r, c) in rows8.zip(k.chunks_exact(8)) {
        let row = |i: usize| &r[i * p..(i + 1) * p];
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let (r4, r5, r6, r7) = (row(4), row(5), row(6), row(7));
        for j in 0..p {
            let w = |r: &[T]| -> f64 { r[j].into() };
            let lo = c[1].mul_add(w(r1), c[0] * w(r0)) + c[3].mul_add(w(r3), c[2] * w(r2));
            let hi = c[5].mul_add(w(r5), c[4] * w(r4)) + c[7].mul_add(w(r7), c[6] * w(r6));
            out[j] += lo + hi;
        }
    }
    let done = k.len() - tail.len() / p;
    for (r, &kk) in tail.chunks_exact(p).zip(&k[done..]) {
        for (o, a) in out.iter_mut().zip(r) {
            *o += kk * (*a).into();
        }
    }
}

// The workspace builds for baseline x86-64 (SSE2); these copies are compiled with AVX2 + FMA and
// chosen at run time (the feature test is a cached atomic load: no allocation).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn combine_rows_avx2_f64(alpha: &[f64], k: &[f64], p: usize, out: &mut [f64]) {
    combine_rows(alpha, k, p, out)
}

/// Single-precision weights: the eight-row partial sum `sum_{r<8} k_r alpha_r` is formed in f32
/// (8 lanes per AVX2 register instead of 4, one conversion per eight weights) and added to the
/// f64 accumulator `out`. Error per output at most about `7 * 2^-24 sum_a |k_a alpha_aj|` (weight
/// and kernel value rounded, then at most five roundings of the fused products and three
/// additions in f32), measured in the crate's tests and `examples/paper_scale.rs`.
#[inline(always)]
fn combine_rows_f32(alpha: &[f32], k: &[f64], p: usize, out: &mut [f64]) {
    // Eight rows per pass: the weights stream once from memory (the bound at m = 8,500,
    // 181 outputs: 6.2 MB, more than the 4 MB L2), and `out` is loaded and stored once per
    // eight rows instead of once per four (0.304 -> 0.266 ms at the paper's shape, BENCHMARKS.md).
    let rows8 = alpha.chunks_exact(8 * p);
    let tail = rows8.remainder();
    for (r, kk) in rows8.zip(k.chunks_exact(8)) {
        let row = |i: usize| &r[i * p..(i + 1) * p];
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let (r4, r5, r6, r7) = (row(4), row(5), row(6), row(7));
        let c: [f32; 8] = std::array::from_fn(|i| kk[i] as f32);
        for j in 0..p {
            let lo = c[1].mul_add(r1[j], c[0] * r0[j]) + c[3].mul_add(r3[j], c[2] * r2[j]);
            let hi = c[5].mul_add(r5[j], c[4] * r4[j]) + c[7].mul_add(r7[j], c[6] * r6[j]);
            out[j] += f64::from(lo + hi);
        }
    }
    let done = k.len() - tail.len() / p;
    for (r, &kk) in tail.chunks_exact(p).zip(&k[done..]) {
        for (o, a) in out.iter_mut().zip(r) {
            *o += kk * f64::from(*a);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn combine_rows_avx2_f32(alpha: &[f32], k: &[f64], p: usize, out: &mut [f64]) {
    combine_rows_f32(alpha, k, p, out)
}

fn combine_f64(alpha: &[f64], k: &[f64], p: usize, out: &mut [f64]) {
    cpu_dispatch!(
        ["avx2", "fma"] => combine_rows_avx2_f64(alpha, k, p, out),
        combine_rows(alpha, k, p, out)
    )
}

fn combine_f32(alpha: &[f32], k: &[f64], p: usize, out: &mut [f64]) {
    cpu_dispatch!(
        ["avx2", "fma"] => combine_rows_avx2_f32(alpha, k, p, out),
        combine_rows_f32(alpha, k, p, out)
    )
}

/// `k[a] = exp(-sum_k (z[k * m + first + a] - u[k])^2)` for `a < k.len()`, vectorised over the
/// basis points (`m` is the stride of the dimension-major basis).
#[inline(always)]
fn sq_dist_exp_body(basis_t: &[f64], m: usize, first: usize, u: &[f64], k: &mut [f64]) {
    let len = k.len();
    k.fill(0.0);
    for (d, &ud) in u.iter().enumerate() {
        let z = &basis_t[d * m + first..d * m + first + len];
        for (r, &zk) in k.iter_mut().zip(z) {
            let t = zk - ud;
            *r += t * t;
        }
    }
    for r in k.iter_mut() {
        *r = crate::kernel::exp_neg(*r);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn sq_dist_exp_avx2(basis_t: &[f64], m: usize, first: usize, u: &[f64], k: &mut [f64]) {
    sq_dist_exp_body(basis_t, m, first, u, k)
}

fn sq_dist_exp(basis_t: &[f64], m: usize, first: usize, u: &[f64], k: &mut [f64]) {
    cpu_dispatch!(
        ["avx2", "fma"] => sq_dist_exp_avx2(basis_t, m, first, u, k),
        sq_dist_exp_body(basis_t, m, first, u, k)
    )
}
