//! Training data, standardisation and hyperparameters.

use crate::error::{Result, SgprError};
use crate::kernel::ArdRbf;
use serde::{Deserialize, Serialize};

/// A borrowed training set: `n` inputs of dimension `d` and `n` outputs of dimension `p`, both
/// row-major (`inputs[i * d + k]` is input `k` of sample `i`).
#[derive(Clone, Copy, Debug)]
pub struct Samples<'a> {
    inputs: &'a [f64],
    outputs: &'a [f64],
    n: usize,
    d: usize,
    p: usize,
    fixed: Option<&'a [bool]>,
}

impl<'a> Samples<'a> {
    /// Checks sizes and finiteness. `inputs` has `n * n_inputs` entries, `outputs` `n * n_outputs`.
    pub fn new(
        inputs: &'a [f64],
        n_inputs: usize,
        outputs: &'a [f64],
        n_outputs: usize,
    ) -> Result<Self> {
        if n_inputs == 0 {
            return Err(SgprError::Empty("zero input dimensions"));
        }
        if n_outputs == 0 {
            return Err(SgprError::Empty("zero output dimensions"));
        }
        if inputs.is_empty() {
            return Err(SgprError::Empty("no samples"));
        }
        if !inputs.len().is_multiple_of(n_inputs) {
            return Err(SgprError::Dimension {
                what: "inputs (length not a multiple of n_inputs)",
                expected: inputs.len().div_ceil(n_inputs) * n_inputs,
                got: inputs.len(),
            });
        }
        let n = inputs.len() / n_inputs;
        if outputs.len() != n * n_outputs {
            return Err(SgprError::Dimension {
                what: "outputs (n * n_outputs)",
                expected: n * n_outputs,
                got: outputs.len(),
            });
        }
        if let Some(index) = inputs.iter().position(|v| !v.is_finite()) {
            return Err(SgprError::NonFinite {
                what: "inputs",
                index,
            });
        }
        if let Some(index) = outputs.iter().position(|v| !v.is_finite()) {
            return Err(SgprError::NonFinite {
                what: "outputs",
                index,
            });
        }
        Ok(Self {
            inputs,
            outputs,
            n,
            d: n_inputs,
            p: n_outputs,
            fixed: None,
        })
    }

    /// Marks inputs that the model leaves out: `fixed[k]` true makes input `k` a constant of
    /// the model, ignored by the kernel at training and at prediction (its standardised value
    /// is 0 whatever the query's). For an input that does not vary in the training data (a
    /// joint the cell's geometry holds, a payload that is always the same) but carries rounding
    /// noise: standardised by its own spread, that noise would otherwise become a full input
    /// dimension, and a query off it by an encoder's noise would look far from every sample.
    /// Which inputs are fixed is the caller's decision (it knows their units and tolerances).
    pub fn with_fixed_inputs(mut self, fixed: &'a [bool]) -> Result<Self> {
        if fixed.len() != self.d {
            return Err(SgprError::Dimension {
                what: "fixed-input mask (one per input)",
                expected: self.d,
                got: fixed.len(),
            });
        }
        if fixed.iter().all(|&f| f) {
            return Err(SgprError::Empty("every input is fixed"));
        }
        self.fixed = Some(fixed);
        Ok(self)
    }

    /// The fixed-input mask ([`Samples::with_fixed_inputs`]), `None` when no input is fixed.
    pub fn fixed_inputs(&self) -> Option<&'a [bool]> {
        self.fixed
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (construction rejects empty data); present for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Input dimension `d`.
    pub fn n_inputs(&self) -> usize {
        self.d
    }

    /// Output dimension `p`.
    pub fn n_outputs(&self) -> usize {
        self.p
    }

    /// Row-major inputs, `n * d`.
    pub fn inputs(&self) -> &'a [f64] {
        self.inputs
    }

    /// Row-major outputs, `n * p`.
    pub fn outputs(&self) -> &'a [f64] {
        self.outputs
    }

    /// The rows `idx` as a new owned sample set (row-major inputs, row-major outputs).
    pub(crate) fn gather(&self, idx: &[usize]) -> (Vec<f64>, Vec<f64>) {
        let mut x = Vec::with_capacity(idx.len() * self.d);
        let mut y = Vec::with_capacity(idx.len() * self.p);
        for &i in idx {
            x.extend_from_slice(&self.inputs[i * self.d..(i + 1) * self.d]);
            y.extend_from_slice(&self.outputs[i * self.p..(i + 1) * self.p]);
        }
        (x, y)
    }
}

/// Per-column affine standardisation `z = (v - mean) / scale`; a fixed column maps to 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Column means (data units), one per column.
    pub mean: Vec<f64>,
    /// Column standard deviations (data units, > 0; a constant column gets 1).
    pub scale: Vec<f64>,
    /// Columns left out ([`Samples::with_fixed_inputs`]): standardised to 0 whatever their
    /// value. Empty: none.
    pub fixed: Vec<bool>,
}

impl Standardizer {
    /// Mean and (population) standard deviation of each column of a row-major `rows x cols` matrix.
    pub fn fit(data: &[f64], cols: usize) -> Self {
        let rows = data.len() / cols;
        let mut mean = vec![0.0; cols];
        for r in data.chunks_exact(cols) {
            for (m, v) in mean.iter_mut().zip(r) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= rows as f64);
        let mut var = vec![0.0; cols];
        for r in data.chunks_exact(cols) {
            for ((s, v), m) in var.iter_mut().zip(r).zip(&mean) {
                *s += (v - m) * (v - m);
            }
        }
        let scale = var
            .into_iter()
            .zip(&mean)
            .map(|(s, m)| {
                let sd = (s / rows as f64).sqrt();
                // A (numerically) constant column: keep unit scale so it standardises to 0.
                if sd > 1e-12 * m.abs().max(1e-300) && sd > 0.0 {
                    sd
                } else {
                    1.0
                }
            })
            .collect();
        Self {
            mean,
            scale,
            fixed: Vec::new(),
        }
    }

    /// [`Standardizer::fit`] with the columns `fixed` (if any) left out: unit scale and a
    /// standardised value of 0 for every row and every later query.
    pub fn fit_with_fixed(data: &[f64], cols: usize, fixed: Option<&[bool]>) -> Self {
        let mut s = Self::fit(data, cols);
        if let Some(f) = fixed.filter(|f| f.iter().any(|&x| x)) {
            for (k, _) in f.iter().enumerate().filter(|(_, x)| **x) {
                s.scale[k] = 1.0;
            }
            s.fixed = f.to_vec();
        }
        s
    }

    /// Whether column `k` is left out.
    pub fn is_fixed(&self, k: usize) -> bool {
        self.fixed.get(k).copied().unwrap_or(false)
    }

    /// The identity transform for `cols` columns.
    pub fn identity(cols: usize) -> Self {
        Self {
            mean: vec![0.0; cols],
            scale: vec![1.0; cols],
            fixed: Vec::new(),
        }
    }

    /// Standardise a row-major matrix (allocating).
    pub fn apply(&self, data: &[f64]) -> Vec<f64> {
        let cols = self.mean.len();
        let mut out = data.to_vec();
        for r in out.chunks_exact_mut(cols) {
            for (k, ((v, m), s)) in r.iter_mut().zip(&self.mean).zip(&self.scale).enumerate() {
                *v = if self.is_fixed(k) { 0.0 } else { (*v - m) / s };
            }
        }
        out
    }
}

/// Kernel and noise hyperparameters, in the *standardised* space of the model: length scales in
/// units of each input's standard deviation, variances in units of each output's variance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hyperparameters {
    /// The ARD RBF kernel of eq. (3) (no factor 1/2), `d` length scales.
    pub kernel: ArdRbf,
    /// Gaussian noise variance `s_n^2` (standardised output units squared, > 0).
    pub noise_variance: f64,
}

impl Hyperparameters {
    /// Length scales `l` (standardised input units), signal variance `s_f^2`, noise variance `s_n^2`.
    pub fn new(length_scales: Vec<f64>, signal_variance: f64, noise_variance: f64) -> Self {
        Self {
            kernel: ArdRbf::new(length_scales, signal_variance),
            noise_variance,
        }
    }

    /// Every length scale `l`, signal variance `s_f^2` and noise variance `s_n^2`.
    pub fn isotropic(d: usize, l: f64, signal_variance: f64, noise_variance: f64) -> Self {
        Self::new(vec![l; d], signal_variance, noise_variance)
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.kernel.dim()
    }

    /// Rejects non-positive or non-finite values, naming the first one.
    pub fn validate(&self) -> Result<()> {
        for (i, &l) in self.kernel.length_scales.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(SgprError::Hyperparameter {
                    name: format!("length_scale[{i}]"),
                    value: l,
                });
            }
        }
        let sf2 = self.kernel.signal_variance;
        if !(sf2.is_finite() && sf2 > 0.0) {
            return Err(SgprError::Hyperparameter {
                name: "signal_variance".into(),
                value: sf2,
            });
        }
        let sn2 = self.noise_variance;
        if !(sn2.is_finite() && sn2 > 0.0) {
            return Err(SgprError::Hyperparameter {
                name: "noise_variance".into(),
                value: sn2,
            });
        }
        Ok(())
    }

    /// The optimiser's coordinates `[log l_1, .., log l_d, log s_f, log s_n]` (`d + 2` entries).
    pub fn to_log_params(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.kernel.length_scales.iter().map(|l| l.ln()).collect();
        v.push(0.5 * self.kernel.signal_variance.ln());
        v.push(0.5 * self.noise_variance.ln());
        v
    }

    /// Inverse of [`Hyperparameters::to_log_params`]; `theta` has `d + 2` entries.
    pub fn from_log_params(theta: &[f64]) -> Self {
        let d = theta.len() - 2;
        Self::new(
            theta[..d].iter().map(|t| t.exp()).collect(),
            (2.0 * theta[d]).exp(),
            (2.0 * theta[d + 1]).exp(),
        )
    }
}

/// Points in scaled coordinates `u_k = x_k / l_k`, stored dimension-major (`t[k * n + i]`), so that
/// kernel loops over points vectorise.
#[derive(Clone, Debug)]
pub(crate) struct Points {
    pub n: usize,
    pub d: usize,
    pub t: Vec<f64>,
}

impl Points {
    /// Rows `idx` (all rows if `None`) of a row-major `? x d` matrix, divided by `l`.
    pub fn from_rows(rows: &[f64], d: usize, length_scales: &[f64], idx: Option<&[usize]>) -> Self {
        let all: Vec<usize>;
        let idx = match idx {
            Some(i) => i,
            None => {
                all = (0..rows.len() / d).collect();
                &all
            }
        };
        let n = idx.len();
        let mut t = vec![0.0; n * d];
        for (j, &i) in idx.iter().enumerate() {
            for k in 0..d {
                t[k * n + j] = rows[i * d + k] / length_scales[k];
            }
        }
        Self { n, d, t }
    }

    /// Coordinate `k` of point `i`.
    #[inline]
    pub fn at(&self, i: usize, k: usize) -> f64 {
        self.t[k * self.n + i]
    }
}
