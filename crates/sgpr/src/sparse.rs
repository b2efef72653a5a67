//! The subset-of-regressors / projected-process model of eq. (4), fitted in blocks over `n`.

use crate::data::{Hyperparameters, Points, Samples};
use crate::error::{Result, SgprError};
use crate::exact::{Prepared, check_hyper, validate_jitter};
use crate::inducing::{InducingSelection, select_inducing};
use crate::linalg::{
    Jitter, cholesky, cross_kernel, pack_lower, par_for, solve_l, solve_lt, symmetrize_from_lower,
    transpose_in_place, view, view_mut,
};
use crate::predict::{Core, PredictScratch, VarianceFactors};
use faer::Accum;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Which algebraically equivalent form of eq. (4) is factorised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Formulation {
    /// Default. `L L^T = K_mm + jitter`, `B = I + L^{-1} K_mn K_nm L^{-T} / s_n^2 = L_B L_B^T`;
    /// `B >= I` so its factorisation cannot fail for conditioning reasons. Costs two extra
    /// `m x m` triangular solves (`2 m^3` flops) over [`Formulation::Direct`].
    #[default]
    Whitened,
    /// Eq. (4) as written: `L_M L_M^T = s_n^2 (K_mm + jitter) + K_mn K_nm`. Cheaper, but the
    /// factorisation can fail when `K_mm` is near singular and `s_n^2` small.
    Direct,
}

/// Settings of the sparse fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SparseSettings {
    /// Number of inducing points `m` (ignored for [`InducingSelection::Indices`]); default 500,
    /// the paper uses 8500. Must be `<= n`.
    pub num_inducing: usize,
    /// How the inducing points are chosen among the training inputs; default random, seed 0.
    pub inducing: InducingSelection,
    /// Relative jitter added to the diagonal of `K_mm` (times `s_f^2`); default `1e-6`.
    pub jitter: f64,
    /// Largest relative jitter tried (`x10` per failed factorisation); default `1e-2`.
    pub max_jitter: f64,
    /// Rows of `K_nm` formed at a time (memory `block_size * m` doubles); default 1024.
    pub block_size: usize,
    /// Which form of eq. (4) to factorise; default [`Formulation::Whitened`].
    pub formulation: Formulation,
    /// Keep the two `m x m` triangular factors needed for the variance (`m (m + 1)` doubles,
    /// 578 MB at `m = 8500`); default `true`. Without them only the mean can be predicted.
    pub keep_variance: bool,
}

impl Default for SparseSettings {
    fn default() -> Self {
        Self {
            num_inducing: 500,
            inducing: InducingSelection::default(),
            jitter: 1e-6,
            max_jitter: 1e-2,
            block_size: 1024,
            formulation: Formulation::default(),
            keep_variance: true,
        }
    }
}

impl SparseSettings {
    /// Rejects a zero `num_inducing` or `block_size` and bad jitter values.
    pub fn validate(&self) -> Result<()> {
        validate_jitter(self.jitter, self.max_jitter)?;
        if self.block_size == 0 {
            return Err(SgprError::Setting {
                name: "block_size",
                reason: "must be > 0".into(),
            });
        }
        if self.num_inducing == 0 && !matches!(self.inducing, InducingSelection::Indices(_)) {
            return Err(SgprError::Setting {
                name: "num_inducing",
                reason: "must be > 0".into(),
            });
        }
        self.inducing.validate()
    }
}

/// Wall-clock seconds spent in each phase of [`SparseGp::fit`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FitTimings {
    /// Inducing-point selection (s).
    pub select: f64,
    /// Forming and factorising `K_mm` (s).
    pub kmm: f64,
    /// Accumulating `K_mn K_nm` and `K_mn Y` over blocks of `n` (s).
    pub accumulate: f64,
    /// Whitening / factorising the `m x m` system and solving for `alpha` (s).
    pub solve: f64,
    /// Packing the variance factors (s).
    pub pack: f64,
}

/// A trained multi-output sparse GP (eq. 4): one kernel, one set of inducing points and one
/// factorisation shared by all `p` outputs. Serialisable (serde; only `Vec<f64>`s inside).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SparseGp {
    core: Core,
    hyper: Hyperparameters,
    inducing_indices: Vec<usize>,
    formulation: Formulation,
    jitter_used: f64,
    titsias_bound: Option<f64>,
    dtc_log_likelihood: f64,
    timings: FitTimings,
}

impl SparseGp {
    /// Fit with fixed hyperparameters (standardised space, see [`Hyperparameters`]).
    ///
    /// Cost `O(n m^2 + m^3 + n m p)`; memory `O(m^2 + block_size m + n (d + p))`: `K_nm` is never
    /// formed whole. Inducing points are a subset of the training inputs.
    pub fn fit(
        data: &Samples<'_>,
        hyper: &Hyperparameters,
        settings: &SparseSettings,
    ) -> Result<Self> {
        settings.validate()?;
        check_hyper(hyper, data.n_inputs())?;
        let mut timings = FitTimings::default();
        let t0 = Instant::now();
        let prep = Prepared::new(data);
        let idx = select_inducing(&prep, hyper, settings)?;
        timings.select = t0.elapsed().as_secs_f64();
        fit_prepared(&prep, hyper, settings, idx, timings)
    }

    /// The inputs' standardisation (means, standard deviations and the inputs left out):
    /// a length scale `l_k` of [`SparseGp::hyperparameters`] is `l_k * scale_k` in data units.
    pub fn input_scaler(&self) -> &crate::data::Standardizer {
        &self.core.x_scaler
    }

    /// Hyperparameters used (standardised space).
    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyper
    }

    /// Indices (into the training set) of the `m` inducing points.
    pub fn inducing_indices(&self) -> &[usize] {
        &self.inducing_indices
    }

    /// Number of inducing points `m`.
    pub fn num_inducing(&self) -> usize {
        self.core.m
    }

    /// Input dimension `d`.
    pub fn n_inputs(&self) -> usize {
        self.core.d
    }

    /// Output dimension `p`.
    pub fn n_outputs(&self) -> usize {
        self.core.p
    }

    /// Relative jitter actually added to `K_mm` (times `s_f^2`).
    pub fn jitter_used(&self) -> f64 {
        self.jitter_used
    }

    /// Which form of eq. (4) was factorised.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// Titsias' variational lower bound on `log p(t)` (standardised outputs, summed over outputs)
    /// at the fitted hyperparameters, computed as a by-product of the fit ([`Formulation::Whitened`]
    /// only; `None` for [`Formulation::Direct`], where it would cost another `m^3`).
    pub fn titsias_bound(&self) -> Option<f64> {
        self.titsias_bound
    }

    /// The DTC approximate log marginal likelihood (the bound without its trace term).
    pub fn dtc_log_likelihood(&self) -> f64 {
        self.dtc_log_likelihood
    }

    /// Time spent in each fit phase.
    pub fn timings(&self) -> &FitTimings {
        &self.timings
    }

    /// Use a single-precision copy of the weights for the mean (`true`) or the f64 weights
    /// (`false`, the default after fitting). The m x p product is memory-bound (12.3 MB per
    /// query in f64 at paper scale); f32 halves the bytes. Partial sums over eight basis points
    /// are formed in f32 and accumulated in f64, so each output carries an extra absolute error
    /// of at most about `7 * 2^-24 sum_a |k_a alpha_aj|`.
    /// Variance prediction is unaffected. The choice is not serialised: call this again after
    /// deserialising a model. Measured at the paper's shape (m = 8500, p = 181, random smooth
    /// outputs, idle machine): max deviation from the f64 mean 3e-7 output standard deviations,
    /// latency 0.27-0.29 ms vs 0.46 ms (BENCHMARKS.md, "GP prediction").
    pub fn set_single_precision_weights(&mut self, on: bool) {
        self.core.set_single_precision(on);
    }

    /// Split the single-query mean ([`SparseGp::predict_mean_into`]) over two rayon tasks
    /// (`true`), each computing the kernel values and the weight product for half of the `m`
    /// basis points, or keep it on the calling thread (`false`, the default). The product is
    /// bound by memory bandwidth, which two cores share only partly, so this can cut the
    /// latency when a second core is idle; it costs more CPU time in total, waits for a rayon
    /// worker (slower than one thread on a busy machine), and rayon's queues may allocate now
    /// and then (the one-thread path allocates nothing). Results differ from the one-thread
    /// mean only by the order of the final sum (a few ulps). Needs a scratch from
    /// [`SparseGp::scratch`] (a [`PredictScratch::new`] one falls back to one thread). Not
    /// serialised.
    pub fn set_split_mean(&mut self, on: bool) {
        self.core.split_mean = on;
    }

    /// Whether the single-query mean is split over two rayon tasks.
    pub fn split_mean(&self) -> bool {
        self.core.split_mean
    }

    /// Whether the mean uses single-precision weights.
    pub fn single_precision_weights(&self) -> bool {
        self.core.alpha32.is_some()
    }

    /// Keeps only the outputs `keep` (indices into the current outputs, in the order given) and
    /// drops the others' weights. Every output shares the kernel, the inducing points and the
    /// variance factors, and the weights of output `j` are `K^-1`-type solves against column `j`
    /// of the targets alone, so this is exactly the model a fit on those columns would give with
    /// the same hyperparameters (which are shared and were optimised on all columns). Used to
    /// drop trailing principal-component scores whose variance is far below the prediction
    /// error: the weight stream, most of a prediction's time, shrinks in proportion.
    pub fn select_outputs(&mut self, keep: &[usize]) -> Result<()> {
        self.core.select_outputs(keep)
    }

    /// Whether variance factors are stored.
    pub fn has_variance(&self) -> bool {
        self.core.variance.is_some()
    }

    /// Noise variance `s_n^2` of output `j` in output units squared (add to the latent variance
    /// for the predictive variance of a noisy observation).
    pub fn noise_variance(&self, j: usize) -> f64 {
        let s = self.core.y_scaler.scale[j];
        self.core.noise_variance * s * s
    }

    /// A scratch sized for this model (`d + 3 m` doubles).
    pub fn scratch(&self) -> PredictScratch {
        self.core.scratch()
    }

    /// Mean of eq. (4a) at one query `x` (`d` raw inputs) into `out` (`p` raw outputs).
    /// Allocates nothing: `m d` kernel terms, `m` exponentials and one `m x p` product.
    pub fn predict_mean_into(
        &self,
        x: &[f64],
        scratch: &mut PredictScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.core.predict_mean_into(x, scratch, out)
    }

    /// Allocating convenience for [`SparseGp::predict_mean_into`].
    pub fn predict_mean(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.core.p];
        self.core
            .predict_mean_into(x, &mut self.scratch(), &mut out)?;
        Ok(out)
    }

    /// Mean and latent variance (eq. 4b; output units squared, noise not included) at one query.
    /// Allocates nothing; costs two `m x m` triangular solves. Error if fitted without variance.
    pub fn predict_into(
        &self,
        x: &[f64],
        scratch: &mut PredictScratch,
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        self.core.predict_into(x, scratch, mean, variance)
    }

    /// Means for a row-major batch of queries (`q * d` inputs, `q * p` outputs), in parallel.
    pub fn predict_mean_batch(&self, xs: &[f64], out: &mut [f64]) -> Result<()> {
        self.core.predict_mean_batch(xs, out)
    }

    /// Means and latent variances for a row-major batch of queries, in parallel.
    pub fn predict_batch(&self, xs: &[f64], mean: &mut [f64], variance: &mut [f64]) -> Result<()> {
        self.core.predict_batch(xs, mean, variance)
    }
}

/// Accumulate `S = K_mn K_nm` (lower triangle) and `R = K_mn Y` (column-major `m x p`) in blocks.
fn accumulate(
    prep: &Prepared,
    pts_n: &Points,
    pts_m: &Points,
    sf2: f64,
    block: usize,
    s: &mut [f64],
    r: &mut [f64],
) {
    let (n, m, p) = (prep.n, pts_m.n, prep.p);
    let nb = block.min(n);
    let mut kb = vec![0.0; nb * m];
    let y = view(&prep.ys, n, p);
    let par = par_for(m);
    let mut r0 = 0;
    while r0 < n {
        let len = nb.min(n - r0);
        let kbuf = &mut kb[..len * m];
        cross_kernel(pts_n, r0..r0 + len, pts_m, sf2, kbuf);
        let k = view(kbuf, len, m);
        tri_matmul(
            view_mut(s, m, m),
            BlockStructure::TriangularLower,
            Accum::Add,
            k.transpose(),
            BlockStructure::Rectangular,
            k,
            BlockStructure::Rectangular,
            1.0,
            par,
        );
        matmul(
            view_mut(r, m, p),
            Accum::Add,
            k.transpose(),
            y.subrows(r0, len),
            1.0,
            par,
        );
        r0 += len;
    }
}

/// The packed factors that predictive variances need (`None` unless `settings.keep_variance`): the
/// Cholesky factor `l` of `K_mm` and the `second` factor of the formulation (`L_B` or `L_M`), each
/// `m x m`, freed once packed.
fn variance_factors(
    settings: &SparseSettings,
    l: Vec<f64>,
    second: Vec<f64>,
    m: usize,
    sn2: f64,
) -> Option<VarianceFactors> {
    if settings.keep_variance {
        let lp = pack_lower(&l, m);
        drop(l);
        let sp = pack_lower(&second, m);
        drop(second);
        Some(match settings.formulation {
            Formulation::Whitened => VarianceFactors::Whitened { l: lp, lb: sp },
            Formulation::Direct => VarianceFactors::Direct {
                l: lp,
                lm: sp,
                noise_variance: sn2,
            },
        })
    } else {
        None
    }
}

pub(crate) fn fit_prepared(
    prep: &Prepared,
    hyper: &Hyperparameters,
    settings: &SparseSettings,
    idx: Vec<usize>,
    mut timings: FitTimings,
) -> Result<SparseGp> {
    let (n, d, p, m) = (prep.n, prep.d, prep.p, idx.len());
    let sf2 = hyper.kernel.signal_variance;
    let sn2 = hyper.noise_variance;
    let ls = &hyper.kernel.length_scales;
    let pts_n = Points::from_rows(&prep.xs, d, ls, None);
    let pts_m = Points::from_rows(&prep.xs, d, ls, Some(&idx));

    let t = Instant::now();
    let mut l = vec![0.0; m * m];
    let jitter = Jitter {
        initial: settings.jitter,
        max: settings.max_jitter,
    };
    let jitter_used = jitter.factor(&mut l, m, sf2, "K_mm", |b| {
        cross_kernel(&pts_m, 0..m, &pts_m, sf2, b)
    })?;
    timings.kmm = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut s = vec![0.0; m * m];
    let mut r = vec![0.0; m * p];
    accumulate(
        prep,
        &pts_n,
        &pts_m,
        sf2,
        settings.block_size,
        &mut s,
        &mut r,
    );
    timings.accumulate = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let yy: f64 = prep.ys.iter().map(|v| v * v).sum();
    let (np, pf) = ((n * p) as f64, p as f64);
    let ln2pi = (2.0 * std::f64::consts::PI).ln();
    let logdet_l: f64 = (0..m).map(|i| l[i * m + i].ln()).sum::<f64>() * 2.0;
    let (alpha, second, dtc, tr_q) = match settings.formulation {
        Formulation::Whitened => {
            // B = I + L^{-1} S L^{-T} / s_n^2, formed in place in `s`.
            symmetrize_from_lower(&mut s, m);
            solve_l(&l, m, view_mut(&mut s, m, m));
            transpose_in_place(&mut s, m);
            solve_l(&l, m, view_mut(&mut s, m, m));
            let mut tr_q = 0.0;
            for i in 0..m {
                tr_q += s[i * m + i];
            }
            s.par_iter_mut().for_each(|v| *v /= sn2);
            for i in 0..m {
                s[i * m + i] += 1.0;
            }
            cholesky(&mut s, m, 1.0).map_err(|pivot| SgprError::NotPositiveDefinite {
                matrix: "B = I + L^-1 K_mn K_nm L^-T / s_n^2",
                pivot,
                jitter: jitter_used,
            })?;
            let logdet_b: f64 = (0..m).map(|i| s[i * m + i].ln()).sum::<f64>() * 2.0;
            // c = L_B^{-1} L^{-1} R.
            solve_l(&l, m, view_mut(&mut r, m, p));
            solve_l(&s, m, view_mut(&mut r, m, p));
            let cc: f64 = r.iter().map(|v| v * v).sum();
            let dtc = -0.5 * np * ln2pi
                - 0.5 * pf * (n as f64 * sn2.ln() + logdet_b)
                - 0.5 * (yy - cc / sn2) / sn2;
            solve_lt(&s, m, view_mut(&mut r, m, p));
            solve_lt(&l, m, view_mut(&mut r, m, p));
            r.par_iter_mut().for_each(|v| *v /= sn2);
            (r, s, dtc, Some(tr_q))
        }
        Formulation::Direct => {
            // M = S + s_n^2 (K_mm + jitter), lower triangle, columns computed afresh.
            let sm = &pts_m;
            s.par_chunks_mut(m).enumerate().for_each(|(j, col)| {
                for (i, c) in col.iter_mut().enumerate().skip(j) {
                    let mut r2 = 0.0;
                    for k in 0..d {
                        let t = sm.at(i, k) - sm.at(j, k);
                        r2 += t * t;
                    }
                    let mut kij = sf2 * (-r2).exp();
                    if i == j {
                        kij += jitter_used * sf2;
                    }
                    *c += sn2 * kij;
                }
            });
            cholesky(&mut s, m, sn2 * sf2).map_err(|pivot| SgprError::NotPositiveDefinite {
                matrix: "M = s_n^2 K_mm + K_mn K_nm",
                pivot,
                jitter: jitter_used,
            })?;
            let logdet_m: f64 = (0..m).map(|i| s[i * m + i].ln()).sum::<f64>() * 2.0;
            solve_l(&s, m, view_mut(&mut r, m, p));
            let cc: f64 = r.iter().map(|v| v * v).sum();
            // |Q + s_n^2 I| = s_n^{2(n - m)} |M| / |K_mm|; y^T (.)^{-1} y = (|y|^2 - |L_M^{-1} R|^2) / s_n^2.
            let dtc = -0.5 * np * ln2pi
                - 0.5 * pf * ((n - m) as f64 * sn2.ln() + logdet_m - logdet_l)
                - 0.5 * (yy - cc) / sn2;
            solve_lt(&s, m, view_mut(&mut r, m, p));
            // tr Q = tr(K_mm^{-1} K_mn K_nm) would cost another m^3 here: no Titsias bound.
            (r, s, dtc, None)
        }
    };
    let titsias = tr_q.map(|tq| dtc - 0.5 * pf * (n as f64 * sf2 - tq) / sn2);
    timings.solve = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let variance = variance_factors(settings, l, second, m, sn2);
    timings.pack = t.elapsed().as_secs_f64();
    let core = Core::new(
        prep.x_scaler.clone(),
        prep.y_scaler.clone(),
        hyper.kernel.clone(),
        sn2,
        &pts_m,
        &alpha,
        variance,
    );
    Ok(SparseGp {
        core,
        hyper: hyper.clone(),
        inducing_indices: idx,
        formulation: settings.formulation,
        jitter_used,
        titsias_bound: titsias,
        dtc_log_likelihood: dtc,
        timings,
    })
}
