//! The metric the weight compression measures its error in.
//!
//! The principal components of the standardised weights keep what varies most in the weights;
//! what the planner needs kept is what varies most in the decoded motion's acceleration (its
//! torque). With `R` the decoder's acceleration response to one joint's `M` weights (column `b`:
//! the decoded acceleration of weight `b` set to one, the others zero, less that of all zero),
//! a weight change `dw_j` of joint `j` changes its acceleration by `R dw_j` (times the joint's
//! own factor `kappa_j / T^2`), so `|R dw_j|^2 = dw_j^T H dw_j` with `H = R^T R`. In standardised
//! weights `z_j = D_j^-1 (w_j - mean_j)` (`D_j` the weights' spreads) the metric of joint `j` is
//! `D_j H D_j`, scaled to a mean eigenvalue of one so that every joint counts alike (as the
//! standardisation makes every weight count alike). The components are then those of
//! `z' = L z` with `L` block-diagonal, `L_j = G_j^T`, `G_j G_j^T = D_j H D_j / (tr / M)`, and the
//! basis maps back through `L^-1`. `R` is taken at the median training duration: the response
//! in normalised time changes little with the duration (the gains scale with it). The PCA
//! tolerance then applies in these coordinates, whose spectrum falls faster: on the demo's
//! dataset it keeps 64 components instead of 95, and the demo plans worse with them (0.80 %
//! against 0.73 % mean sub-optimality); give the number of components (`max_components`) when
//! comparing the two metrics.

use crate::error::PipelineError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use tomp_dmp3::{DecodeOptions, Dmp, Primitive};

/// What the weight compression's principal components are measured in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CompressionMetric {
    /// The standardised weights (each weight divided by its spread over the training set).
    #[default]
    Weights,
    /// The decoded acceleration of each joint (see the module notes), the joints weighted alike.
    Acceleration,
}

/// `H = R^T R` (`M x M`) of one joint's `M` weights at duration `t` (s), decoded at `dt` (s).
pub(crate) fn acceleration_gram(
    settings: tomp_dmp3::Settings,
    t: f64,
    dt: f64,
) -> Result<DMatrix<f64>, PipelineError> {
    let dmp = Dmp::new(settings)?;
    let m = settings.n_basis;
    let opts = DecodeOptions {
        dt,
        tau: 1.0,
        tail: 0.0,
    };
    let decode = |b: Option<usize>| -> Result<Vec<f64>, PipelineError> {
        let mut out = vec![0.0; m + 1];
        if let Some(b) = b {
            out[b] = 1.0;
        }
        out[m] = t;
        let prim = Primitive::from_output_vector(&out, m, &[0.0], &[1.0])?;
        Ok(dmp.decode(&prim, &opts)?.qdd)
    };
    let base = decode(None)?;
    let mut r = DMatrix::zeros(base.len(), m);
    for b in 0..m {
        for (i, (a, c)) in decode(Some(b))?.iter().zip(&base).enumerate() {
            r[(i, b)] = a - c;
        }
    }
    Ok(r.tr_mul(&r))
}

/// The block-diagonal `L` of the module notes for `p = joints x M` standardised weights with
/// spreads `scale` (length `p`).
pub(crate) fn acceleration_transform(
    h: &DMatrix<f64>,
    scale: &[f64],
) -> Result<DMatrix<f64>, PipelineError> {
    let (m, p) = (h.nrows(), scale.len());
    if m == 0 || !p.is_multiple_of(m) {
        return Err(PipelineError::WrongLength {
            what: "weights (a multiple of the basis functions)",
            expected: m.max(1) * (p / m.max(1)).max(1),
            got: p,
        });
    }
    let mut l = DMatrix::zeros(p, p);
    for j0 in (0..p).step_by(m) {
        let d = DMatrix::from_fn(m, m, |a, b| if a == b { scale[j0 + a] } else { 0.0 });
        let hj = &d * h * &d;
        let tr = hj.trace();
        let g = (&hj * (m as f64 / tr))
            .cholesky()
            .filter(|_| tr > 0.0 && tr.is_finite())
            .ok_or_else(|| {
                PipelineError::Training(format!(
                    "the acceleration metric of weights {j0}..{} is not positive definite",
                    j0 + m
                ))
            })?
            .l();
        l.view_mut((j0, j0), (m, m)).copy_from(&g.transpose());
    }
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transform_measures_the_acceleration_the_weights_make() {
        // |L_j dz_j|^2 is the decoded acceleration change of joint j's weights, up to the joint's
        // constant; checked against decoding two weight vectors directly.
        let s = tomp_dmp3::Settings::default();
        let (t, dt) = (0.6, 0.001);
        let h = acceleration_gram(s, t, dt).unwrap();
        let m = s.n_basis;
        let scale: Vec<f64> = (0..m).map(|b| 1.0 + 0.1 * b as f64).collect();
        let l = acceleration_transform(&h, &scale).unwrap();
        let dz: Vec<f64> = (0..m).map(|b| ((b * 7 % 11) as f64 - 5.0) * 0.1).collect();
        let dw: Vec<f64> = dz.iter().zip(&scale).map(|(z, s)| z * s).collect();
        let dmp = Dmp::new(s).unwrap();
        let opts = DecodeOptions {
            dt,
            tau: 1.0,
            tail: 0.0,
        };
        let acc = |w: &[f64]| {
            let out = [w, &[t]].concat();
            dmp.decode(
                &Primitive::from_output_vector(&out, m, &[0.0], &[1.0]).unwrap(),
                &opts,
            )
            .unwrap()
            .qdd
        };
        let (a1, a0) = (acc(&dw), acc(&vec![0.0; m]));
        let direct: f64 = a1.iter().zip(&a0).map(|(a, b)| (a - b).powi(2)).sum();
        let v = &l * nalgebra::DVector::from_vec(dz);
        let d = DMatrix::from_fn(m, m, |a, b| if a == b { scale[a] } else { 0.0 });
        let norm = m as f64 / (&d * &h * &d).trace();
        assert!(
            (v.norm_squared() - norm * direct).abs() <= 1e-9 * norm * direct,
            "{} vs {}",
            v.norm_squared(),
            norm * direct
        );
    }
}
