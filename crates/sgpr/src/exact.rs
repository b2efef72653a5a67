//! The exact GP of eq. (2), for small `n` and as the reference the sparse model is tested against.

use crate::data::{Hyperparameters, Points, Samples, Standardizer};
use crate::error::{Result, SgprError};
use crate::linalg::{Jitter, cross_kernel, pack_lower, solve_l, solve_lt, view_mut};
use crate::predict::{Core, PredictScratch, VarianceFactors};
use serde::{Deserialize, Serialize};

/// Training data standardised the way every model here does it (inputs and outputs per column).
pub(crate) struct Prepared {
    pub n: usize,
    pub d: usize,
    pub p: usize,
    pub x_scaler: Standardizer,
    pub y_scaler: Standardizer,
    /// Standardised inputs, row-major `n x d`.
    pub xs: Vec<f64>,
    /// Standardised outputs, column-major `n x p`.
    pub ys: Vec<f64>,
}

impl Prepared {
    pub fn new(data: &Samples<'_>) -> Self {
        let (n, d, p) = (data.len(), data.n_inputs(), data.n_outputs());
        let x_scaler = Standardizer::fit_with_fixed(data.inputs(), d, data.fixed_inputs());
        let y_scaler = Standardizer::fit(data.outputs(), p);
        let xs = x_scaler.apply(data.inputs());
        let yr = y_scaler.apply(data.outputs());
        let mut ys = vec![0.0; n * p];
        for i in 0..n {
            for j in 0..p {
                ys[j * n + i] = yr[i * p + j];
            }
        }
        Self {
            n,
            d,
            p,
            x_scaler,
            y_scaler,
            xs,
            ys,
        }
    }
}

pub(crate) fn check_hyper(h: &Hyperparameters, d: usize) -> Result<()> {
    if h.dim() != d {
        return Err(SgprError::Dimension {
            what: "length scales (one per input)",
            expected: d,
            got: h.dim(),
        });
    }
    h.validate()
}

/// Settings of the exact GP.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactSettings {
    /// Relative jitter added to the diagonal of `K_nn` (times `s_f^2`) before the first factorisation
    /// attempt; `s_n^2` already regularises, so default `0`.
    pub jitter: f64,
    /// Largest relative jitter tried (`x10` per failure, starting at `1e-10`); default `1e-4`.
    pub max_jitter: f64,
    /// Keep the Cholesky factor for variance prediction (`n (n + 1) / 2` doubles); default `true`.
    pub keep_variance: bool,
}

impl Default for ExactSettings {
    fn default() -> Self {
        Self {
            jitter: 0.0,
            max_jitter: 1e-4,
            keep_variance: true,
        }
    }
}

impl ExactSettings {
    /// Rejects negative or non-finite jitter and `max_jitter < jitter`.
    pub fn validate(&self) -> Result<()> {
        validate_jitter(self.jitter, self.max_jitter)
    }
}

pub(crate) fn validate_jitter(jitter: f64, max_jitter: f64) -> Result<()> {
    if !(jitter.is_finite() && jitter >= 0.0) {
        return Err(SgprError::Setting {
            name: "jitter",
            reason: format!("must be finite and >= 0, got {jitter}"),
        });
    }
    if !(max_jitter.is_finite() && max_jitter >= jitter) {
        return Err(SgprError::Setting {
            name: "max_jitter",
            reason: format!("must be finite and >= jitter ({jitter}), got {max_jitter}"),
        });
    }
    Ok(())
}

/// A trained exact GP (eq. 2): `mean = k_n^T (K_nn + s_n^2 I)^{-1} t`,
/// `V = k** - k_n^T (K_nn + s_n^2 I)^{-1} k_n`, all outputs sharing one factorisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactGp {
    core: Core,
    hyper: Hyperparameters,
    jitter_used: f64,
    log_marginal_likelihood: f64,
}

impl ExactGp {
    /// Fit with fixed hyperparameters (standardised space, see [`Hyperparameters`]).
    /// Cost `O(n^3 + n^2 p)`, memory `O(n^2)`.
    pub fn fit(
        data: &Samples<'_>,
        hyper: &Hyperparameters,
        settings: &ExactSettings,
    ) -> Result<Self> {
        settings.validate()?;
        check_hyper(hyper, data.n_inputs())?;
        let prep = Prepared::new(data);
        let (n, p) = (prep.n, prep.p);
        let sf2 = hyper.kernel.signal_variance;
        let sn2 = hyper.noise_variance;
        let pts = Points::from_rows(&prep.xs, prep.d, &hyper.kernel.length_scales, None);
        let mut l = vec![0.0; n * n];
        let jitter = Jitter {
            initial: settings.jitter,
            max: settings.max_jitter,
        };
        let jitter_used = jitter.factor(&mut l, n, sf2, "K_nn + s_n^2 I", |b| {
            cross_kernel(&pts, 0..n, &pts, sf2, b);
            for i in 0..n {
                b[i * n + i] += sn2;
            }
        })?;
        let mut alpha = prep.ys.clone();
        solve_l(&l, n, view_mut(&mut alpha, n, p));
        let fit_term: f64 = alpha.iter().map(|v| v * v).sum();
        let logdet: f64 = (0..n).map(|i| l[i * n + i].ln()).sum::<f64>() * 2.0;
        let lml = -0.5 * fit_term
            - 0.5 * p as f64 * logdet
            - 0.5 * (n * p) as f64 * (2.0 * std::f64::consts::PI).ln();
        solve_lt(&l, n, view_mut(&mut alpha, n, p));
        let variance = settings.keep_variance.then(|| VarianceFactors::Exact {
            l: pack_lower(&l, n),
        });
        drop(l);
        let core = Core::new(
            prep.x_scaler,
            prep.y_scaler,
            hyper.kernel.clone(),
            sn2,
            &pts,
            &alpha,
            variance,
        );
        Ok(Self {
            core,
            hyper: hyper.clone(),
            jitter_used,
            log_marginal_likelihood: lml,
        })
    }

    /// Hyperparameters used (standardised space).
    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyper
    }

    /// Relative jitter actually added to `K_nn + s_n^2 I` (times `s_f^2`).
    pub fn jitter_used(&self) -> f64 {
        self.jitter_used
    }

    /// `log p(t)` summed over outputs, of the *standardised* outputs.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.log_marginal_likelihood
    }

    /// A scratch sized for this model.
    pub fn scratch(&self) -> PredictScratch {
        self.core.scratch()
    }

    /// Mean at one query `x` (`d` raw inputs) into `out` (`p` raw outputs); allocates nothing.
    pub fn predict_mean_into(
        &self,
        x: &[f64],
        scratch: &mut PredictScratch,
        out: &mut [f64],
    ) -> Result<()> {
        self.core.predict_mean_into(x, scratch, out)
    }

    /// Mean and latent variance (eq. 2b, output units squared) at one query; allocates nothing.
    pub fn predict_into(
        &self,
        x: &[f64],
        scratch: &mut PredictScratch,
        mean: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        self.core.predict_into(x, scratch, mean, variance)
    }

    /// Mean and variance for a row-major batch of queries, in parallel.
    pub fn predict_batch(&self, xs: &[f64], mean: &mut [f64], variance: &mut [f64]) -> Result<()> {
        self.core.predict_batch(xs, mean, variance)
    }
}
