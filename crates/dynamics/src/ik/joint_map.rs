//! The joint map of the analytic solvers (OPW, UR): `q = offsets + signs ⊙ θ` from a solver's angles `θ`
//! to the model's joints `q`, with the model's joint limits, which pick the `2π` representation of each
//! angle.

use std::f64::consts::PI;

use super::IkError;
use super::common::wrap;
use crate::Model;

/// Offsets, signs and joint limits of the map `q = offsets + signs ⊙ θ`, as the analytic solvers'
/// parameters hold them (their `offsets`, `signs`, `lower` and `upper` fields).
pub(crate) struct JointMap {
    /// Joint offsets `o`, rad.
    pub offsets: [f64; 6],
    /// Joint signs `s`, each `+1.0` or `-1.0`.
    pub signs: [f64; 6],
    /// Lower joint limits, rad.
    pub lower: [f64; 6],
    /// Upper joint limits, rad.
    pub upper: [f64; 6],
}

impl JointMap {
    /// The map with the given offsets and signs and the joint limits of a 6-joint `model`.
    pub(crate) fn with_model_limits(model: &Model, offsets: [f64; 6], signs: [f64; 6]) -> Self {
        let mut lower = [0.0; 6];
        let mut upper = [0.0; 6];
        lower.copy_from_slice(&model.lower);
        upper.copy_from_slice(&model.upper);
        JointMap {
            offsets,
            signs,
            lower,
            upper,
        }
    }
}

/// `θ = s (q − o)`: a solver's angles of model joint positions `q`.
#[inline]
pub(crate) fn angles_from_joints(q: &[f64; 6], offsets: &[f64; 6], signs: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| signs[i] * (q[i] - offsets[i]))
}

/// Middle of a joint range, used to pick the `2π` representation of an angle (0 if a bound is infinite).
#[inline]
pub(crate) fn range_middle(lower: f64, upper: f64) -> f64 {
    if lower.is_finite() && upper.is_finite() {
        0.5 * (lower + upper)
    } else {
        0.0
    }
}

/// `q = o + s θ` with each angle the representation nearest to the middle of its joint range.
#[inline]
pub(crate) fn joints_from_angles(
    theta: &[f64; 6],
    offsets: &[f64; 6],
    signs: &[f64; 6],
    lower: &[f64; 6],
    upper: &[f64; 6],
) -> [f64; 6] {
    std::array::from_fn(|i| {
        let m = range_middle(lower[i], upper[i]);
        m + wrap(offsets[i] + signs[i] * theta[i] - m)
    })
}

pub(crate) fn within(q: &[f64; 6], lower: &[f64; 6], upper: &[f64; 6]) -> bool {
    (0..6).all(|i| q[i] >= lower[i] && q[i] <= upper[i])
}

/// Among the `2π`-equivalents of `q` (each joint separately), the one within `[lower, upper]` nearest to
/// `reference`; `None` if some joint has no equivalent within its limits.
pub(crate) fn closest_equivalent(
    q: &[f64; 6],
    reference: &[f64; 6],
    lower: &[f64; 6],
    upper: &[f64; 6],
) -> Option<[f64; 6]> {
    let mut out = [0.0; 6];
    for i in 0..6 {
        let near = reference[i] + wrap(q[i] - reference[i]);
        let candidates = [near, near - 2.0 * PI, near + 2.0 * PI];
        out[i] = candidates
            .into_iter()
            .filter(|x| *x >= lower[i] && *x <= upper[i])
            .min_by(|a, b| {
                (a - reference[i])
                    .abs()
                    .total_cmp(&(b - reference[i]).abs())
            })?;
    }
    Some(out)
}

pub(crate) fn validate_limits(lower: &[f64; 6], upper: &[f64; 6]) -> Result<(), IkError> {
    for i in 0..6 {
        if lower[i].is_nan() || upper[i].is_nan() || lower[i] > upper[i] {
            return Err(IkError::InvalidParameter {
                name: "lower/upper",
                value: lower[i],
                reason: "joint limits must satisfy lower <= upper",
            });
        }
    }
    Ok(())
}

pub(crate) fn validate_signs(signs: &[f64; 6]) -> Result<(), IkError> {
    for &s in signs {
        if s != 1.0 && s != -1.0 {
            return Err(IkError::InvalidParameter {
                name: "signs",
                value: s,
                reason: "must be +1 or -1",
            });
        }
    }
    Ok(())
}
