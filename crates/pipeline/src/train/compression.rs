//! The weight outputs' compression: principal components of the standardised DMP³ weights, so
//! that the GP learns (scores, T_f) instead of (weights, T_f).

use crate::error::PipelineError;
use crate::metric::CompressionMetric;
use serde::{Deserialize, Serialize};
use tomp_planner::OutputBasis;
use tomp_sgpr::Standardizer;

/// How the dof M DMP³ weight outputs are presented to the GP. The duration T_f is always its
/// own, uncompressed GP output.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum OutputCompression {
    /// The GP learns all dof M weights directly (181 outputs for 6 joints, M = 30).
    None,
    /// The GP learns the top-k principal-component scores of the standardised weights
    /// ([`OutputBasis`]), one shared kernel; k is the smallest number of components whose
    /// reconstruction of the standardised training weights has an RMS error (over records and
    /// outputs, in units of each weight's standard deviation) at most `tolerance`
    /// (`sqrt(sum of the dropped eigenvalues / p) <= tolerance`), capped at `max_components`.
    /// `tolerance = 0` keeps every component (then the prediction equals the uncompressed one
    /// up to rounding). The per-query cost of the GP mean scales with k + 1 instead of dof M + 1.
    Pca {
        /// RMS reconstruction error allowed, in weight standard deviations (>= 0).
        tolerance: f64,
        /// Upper bound on k (`None`: no bound; must be > 0 when given).
        max_components: Option<usize>,
    },
}

impl Default for OutputCompression {
    /// `Pca { tolerance: 3e-3, max_components: None }`. Measured on 14,336 time-optimal IRB1100
    /// records (`examples/compression.rs`, 4000 random training records, m = 2000): k = 82 of
    /// 180; on 10,336 held-out records the compressed model deviates from the uncompressed one
    /// by 1.6e-3 weight spreads RMS, 78x below the GP's own error (0.126 spreads), and the
    /// duration is unchanged.
    fn default() -> Self {
        OutputCompression::Pca {
            tolerance: 3e-3,
            max_components: None,
        }
    }
}

/// What the output compression kept and how well it reconstructs the training weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompressionReport {
    /// Weight outputs p (dof M).
    pub outputs: usize,
    /// Components kept k.
    pub components: usize,
    /// The tolerance asked for (RMS, weight standard deviations).
    pub tolerance: f64,
    /// Fraction of the standardised weights' total variance the k components explain.
    pub explained_variance: f64,
    /// Measured RMS reconstruction error of the standardised training weights (over records and
    /// outputs; weight standard deviations).
    pub rms_error: f64,
    /// Largest reconstruction error of one standardised training weight (weight standard
    /// deviations).
    pub max_error: f64,
    /// Largest reconstruction error of one training weight in weight units (see dmp3).
    pub max_weight_error: f64,
    /// What the components were measured in (the errors above are in the weights either way).
    #[serde(default)]
    pub metric: CompressionMetric,
}

/// Principal components of the `n x p` row-major training weights `w` (see
/// [`OutputCompression::Pca`] for the choice of k): the basis, the `n x k` row-major scores
/// and the reconstruction report. Cost `O(n p^2 + p^3)`.
pub fn fit_output_basis(
    w: &[f64],
    p: usize,
    tolerance: f64,
    max_components: Option<usize>,
) -> Result<(OutputBasis, Vec<f64>, CompressionReport), PipelineError> {
    if p == 0 || w.is_empty() || !w.len().is_multiple_of(p) {
        return Err(PipelineError::WrongLength {
            what: "weights (multiple of p)",
            expected: p.max(1) * (w.len() / p.max(1)).max(1),
            got: w.len(),
        });
    }
    if !(tolerance.is_finite() && tolerance >= 0.0) || max_components == Some(0) {
        return Err(PipelineError::Setting {
            name: "compression",
            reason: "tolerance must be finite and >= 0, max_components > 0".into(),
        });
    }
    compress(w, p, tolerance, max_components)
}

fn compress(
    w: &[f64],
    p: usize,
    tolerance: f64,
    max_components: Option<usize>,
) -> Result<(OutputBasis, Vec<f64>, CompressionReport), PipelineError> {
    compress_in(w, p, tolerance, max_components, None)
}

/// [`compress`] with the components measured in the metric of the one-joint acceleration Gram
/// matrix `h` ([`crate::metric`]; `None`: the standardised weights).
pub(super) fn compress_in(
    w: &[f64],
    p: usize,
    tolerance: f64,
    max_components: Option<usize>,
    h: Option<&nalgebra::DMatrix<f64>>,
) -> Result<(OutputBasis, Vec<f64>, CompressionReport), PipelineError> {
    use nalgebra::{DMatrix, SymmetricEigen};
    let n = w.len() / p;
    let sc = Standardizer::fit(w, p);
    let z0 = DMatrix::from_fn(n, p, |i, j| (w[i * p + j] - sc.mean[j]) / sc.scale[j]);
    let l = h
        .map(|h| crate::metric::acceleration_transform(h, &sc.scale))
        .transpose()?;
    // The rows z' = L z of the metric's coordinates.
    let z = match &l {
        Some(l) => &z0 * l.transpose(),
        None => z0.clone(),
    };
    let cov = z.tr_mul(&z) / n as f64;
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let lam: Vec<f64> = order.iter().map(|&c| eig.eigenvalues[c].max(0.0)).collect();
    let total: f64 = lam.iter().sum();
    if !(total.is_finite()) {
        return Err(PipelineError::Training(
            "weight covariance is not finite (check the encoded weights)".into(),
        ));
    }
    // Smallest k whose dropped variance meets the tolerance.
    let cap = max_components.unwrap_or(p).min(p);
    let mut k = p;
    let mut dropped = 0.0;
    for kk in (1..=p).rev() {
        // dropped = sum of lam[kk..]; k = kk is admissible if sqrt(dropped / p) <= tolerance.
        if (dropped / p as f64).sqrt() <= tolerance {
            k = kk;
        } else {
            break;
        }
        dropped += lam[kk - 1];
    }
    let k = if tolerance == 0.0 { p } else { k }.min(cap).max(1);
    let mut v = DMatrix::zeros(p, k);
    for (c, &col) in order.iter().take(k).enumerate() {
        v.set_column(c, &eig.eigenvectors.column(col));
    }
    let scores = &z * &v; // n x k
    // Back to standardised weights: z ~= scores (L^-1 V)^T (L is triangular with a positive
    // diagonal, so invertible).
    let v = match &l {
        Some(l) => {
            l.clone().try_inverse().ok_or_else(|| {
                PipelineError::Training("the acceleration metric is singular".into())
            })? * &v
        }
        None => v,
    };
    let z = z0;
    let recon = &scores * v.transpose(); // n x p
    let (mut ss, mut max, mut maxw) = (0.0f64, 0.0f64, 0.0f64);
    for j in 0..p {
        for i in 0..n {
            let e = (z[(i, j)] - recon[(i, j)]).abs();
            ss += e * e;
            max = max.max(e);
            maxw = maxw.max(e * sc.scale[j]);
        }
    }
    let mut rows = vec![0.0; k * p];
    for c in 0..k {
        for j in 0..p {
            rows[c * p + j] = v[(j, c)] * sc.scale[j];
        }
    }
    let mut flat = vec![0.0; n * k];
    for i in 0..n {
        for c in 0..k {
            flat[i * k + c] = scores[(i, c)];
        }
    }
    let kept: f64 = lam[..k].iter().sum();
    let report = CompressionReport {
        outputs: p,
        components: k,
        tolerance,
        explained_variance: if total > 0.0 { kept / total } else { 1.0 },
        rms_error: (ss / (n * p) as f64).sqrt(),
        max_error: max,
        max_weight_error: maxw,
        metric: if l.is_some() {
            CompressionMetric::Acceleration
        } else {
            CompressionMetric::Weights
        },
    };
    let basis = OutputBasis {
        outputs: p,
        components: k,
        mean: sc.mean,
        rows,
        variances: lam[..k].to_vec(),
    };
    Ok((basis, flat, report))
}
