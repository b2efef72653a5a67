//! Multi-output sparse Gaussian process regression (section 3.1 of the paper, eqs. 2-4).
//!
//! # Model
//! Inputs `x in R^d` and outputs `y in R^p` are standardised per column inside the model (and the
//! transform undone at prediction), so every hyperparameter lives in the standardised space.
//! One ARD RBF kernel is shared by all outputs — as in eq. (3), **without a factor 1/2**:
//! $$k(\mathbf{x}, \mathbf{x}') = s_f^2 \exp\{-(\mathbf{x}-\mathbf{x}')^\top \mathbf{W} (\mathbf{x}-\mathbf{x}')\},
//! \qquad \mathbf{W} = \operatorname{diag}(1/l_i^2),$$
//! (so `l` here is `1/sqrt(2)` times the `l` of the usual `exp(-r^2 / 2 l^2)` convention), plus
//! Gaussian noise `s_n^2`.
//!
//! **Exact GP** ([`ExactGp`], eq. 2):
//! $$\bar f_* = \mathbf{k}_n^\top (\mathbf{K}_{nn} + s_n^2 \mathbf{I})^{-1} \mathbf{t}, \qquad
//! V(f_*) = k_{**} - \mathbf{k}_n^\top (\mathbf{K}_{nn} + s_n^2 \mathbf{I})^{-1} \mathbf{k}_n.$$
//!
//! **Sparse GP** ([`SparseGp`], subset of regressors / projected process, eq. 4), with `m`
//! inducing points `X_m` taken among the training inputs:
//! $$\bar f_* = \mathbf{k}_m^\top (s_n^2 \mathbf{K}_{mm} + \mathbf{K}_{mn}\mathbf{K}_{nm})^{-1}\mathbf{K}_{mn}\mathbf{t},$$
//! $$V(f_*) = k_{**} - \mathbf{k}_m^\top \mathbf{K}_{mm}^{-1}\mathbf{k}_m
//!   + s_n^2\,\mathbf{k}_m^\top (s_n^2 \mathbf{K}_{mm} + \mathbf{K}_{mn}\mathbf{K}_{nm})^{-1}\mathbf{k}_m.$$
//!
//! # Numerics
//! `S = K_mn K_nm` and `R = K_mn Y` are accumulated over blocks of `block_size` training rows
//! (faer triangular matmul, lower half only; kernel blocks in parallel with rayon), so memory is
//! `O(m^2 + block_size m)` and `K_nm` is never formed. The default [`Formulation::Whitened`]
//! factorises
//! $$\mathbf{L}\mathbf{L}^\top = \mathbf{K}_{mm} + \epsilon s_f^2 \mathbf{I}, \qquad
//! \mathbf{L}_B\mathbf{L}_B^\top = \mathbf{B} = \mathbf{I} + \mathbf{L}^{-1}\mathbf{S}\mathbf{L}^{-\top}/s_n^2,$$
//! so that `alpha = L^{-T} B^{-1} L^{-1} R / s_n^2` and
//! `V = k** - |v|^2 + |L_B^{-1} v|^2` with `v = L^{-1} k_m`. Since `B >= I` its factorisation
//! cannot fail for conditioning reasons; all the ill-conditioning of `K_mm` is held by the
//! jittered `L`. [`Formulation::Direct`] factorises `s_n^2 (K_mm + eps s_f^2 I) + S` as written.
//!
//! **Jitter policy.** `eps * s_f^2` is added to the diagonal of `K_mm` (`eps` =
//! [`SparseSettings::jitter`], default `1e-6`); if the Cholesky meets a pivot `L_ii^2 <= m eps_mach
//! s_f^2`, `eps` becomes `max(10 eps, 1e-10)` and the factorisation is repeated, up to
//! [`SparseSettings::max_jitter`] (default `1e-2`). Past that the fit fails with
//! [`SgprError::NotPositiveDefinite`] naming the matrix, the pivot and the jitter. The jitter used
//! is recorded ([`SparseGp::jitter_used`]). The exact GP uses the same policy starting at 0.
//!
//! # Hyperparameters
//! [`optimize_hyperparameters`] maximises the exact log marginal likelihood or Titsias' bound
//! $$F = \sum_{j=1}^p \log \mathcal N(\mathbf{t}_j \mid \mathbf 0, \mathbf{Q}_{nn} + s_n^2 \mathbf I) -
//!   \frac{p}{2 s_n^2}\operatorname{tr}(\mathbf K_{nn} - \mathbf Q_{nn}), \qquad
//!   \mathbf Q_{nn} = \mathbf K_{nm}\mathbf K_{mm}^{-1}\mathbf K_{mn}$$
//! (or the DTC likelihood, without the trace term) over `[log l, log s_f, log s_n]` with
//! analytic gradients and L-BFGS (argmin), optionally on a random subset of the data.
//!
//! # Prediction
//! A single-query mean costs `m d` kernel terms, `m` exponentials ([`kernel::exp_neg`], which
//! the compiler vectorises) and one `m x p` product with `alpha` stored row-major (inner loop
//! contiguous over outputs, eight rows per pass), in a caller-owned [`PredictScratch`]; it
//! allocates nothing. Batches run in parallel with rayon. At the paper's shape (n = 36,864,
//! m = 8,500, d = 13, p = 181) on the 2-core development VM, idle: fit 73.5 s (whitened, the
//! default) or 64.7 s (direct), peak memory 1.5 / 1.3 GB, one mean 0.46 ms with f64 weights and
//! 0.27-0.29 ms with [`SparseGp::set_single_precision_weights`] (`examples/paper_scale.rs`,
//! BENCHMARKS.md).
//!
//! # Example
//! ```
//! use tomp_sgpr::{Hyperparameters, Samples, SparseGp, SparseSettings};
//! // y = (sin x, cos x) on 200 points, 40 random inducing points.
//! let x: Vec<f64> = (0..200).map(|i| i as f64 * 0.03).collect();
//! let y: Vec<f64> = x.iter().flat_map(|&v| [v.sin(), v.cos()]).collect();
//! let data = Samples::new(&x, 1, &y, 2)?;
//! let hyper = Hyperparameters::isotropic(1, 0.7, 1.0, 1e-4);
//! let settings = SparseSettings { num_inducing: 40, ..Default::default() };
//! let gp = SparseGp::fit(&data, &hyper, &settings)?;
//! let mut scratch = gp.scratch();
//! let mut mean = [0.0; 2];
//! gp.predict_mean_into(&[1.234], &mut scratch, &mut mean)?;
//! assert!((mean[0] - 1.234f64.sin()).abs() < 1e-3);
//! assert!((mean[1] - 1.234f64.cos()).abs() < 1e-3);
//! # Ok::<(), tomp_sgpr::SgprError>(())
//! ```
//!
//! # Features
//! None. faer (with `rayon`) does the dense linear algebra; the trained model is serde-serialisable
//! and holds only `Vec<f64>`s (no faer types). This crate does no file I/O.
#![deny(missing_docs)]

mod data;
mod error;
mod exact;
mod groups;
mod inducing;
pub mod kernel;
mod linalg;
mod objective;
mod optimize;
mod predict;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
mod sparse;

pub use data::{Hyperparameters, Samples, Standardizer};
pub use error::{Result, SgprError};
pub use exact::{ExactGp, ExactSettings};
pub use groups::{GroupedScratch, GroupedSparseGp, OutputGroup};
pub use inducing::InducingSelection;
pub use kernel::ArdRbf;
pub use objective::{Bound, log_marginal_likelihood, sparse_bound};
pub use optimize::{
    Objective, OptimizeReport, OptimizeSettings, OptimizeStatus, optimize_hyperparameters,
};
pub use predict::PredictScratch;
pub use sparse::{FitTimings, Formulation, SparseGp, SparseSettings};

/// Greedy inducing-point selection at fixed hyperparameters (see [`InducingSelection::Greedy`]):
/// returns the chosen training indices in selection order and the Titsias bound they reach
/// (standardised outputs, with relative jitter `jitter` on `K_mm`).
pub fn greedy_inducing(
    data: &Samples<'_>,
    hyper: &Hyperparameters,
    m: usize,
    candidates: usize,
    seed: u64,
    jitter: f64,
) -> Result<(Vec<usize>, f64)> {
    exact::check_hyper(hyper, data.n_inputs())?;
    if m == 0 || m > data.len() || candidates == 0 {
        return Err(SgprError::Setting {
            name: "m / candidates",
            reason: format!("need 0 < m <= n = {} and candidates > 0", data.len()),
        });
    }
    let prep = exact::Prepared::new(data);
    inducing::greedy_titsias(&prep, hyper, m, candidates, seed, jitter)
}
