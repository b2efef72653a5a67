//! What the analytic solvers (OPW, UR) share: the solution set and angle helpers.

use std::f64::consts::PI;

use super::{Configuration, IkError};

/// One analytic inverse-kinematics solution of a 6-joint arm in the model's joint coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalyticSolution {
    /// Joint positions, rad (6 entries). Each angle is the representation `q + 2πn` nearest to the middle
    /// of the joint's range (for an unlimited joint: in `[−π, π)`).
    pub q: [f64; 6],
    /// The configuration branch this solution came from.
    pub config: Configuration,
    /// Whether every `q_i` lies within `[lower_i, upper_i]`.
    pub within_limits: bool,
}

/// Up to eight solutions, stored inline (no allocation), in [`Configuration::index`] order.
///
/// Unreachable branches are left out. Solutions out of joint limits are kept and marked
/// ([`AnalyticSolution::within_limits`]); [`AnalyticSolutions::within_limits`] filters them. At singular
/// poses two branches can give the same joint vector; duplicates are kept.
#[derive(Debug, Clone, Copy)]
pub struct AnalyticSolutions {
    len: usize,
    items: [AnalyticSolution; 8],
}

impl AnalyticSolutions {
    pub(crate) fn empty() -> Self {
        let none = AnalyticSolution {
            q: [0.0; 6],
            config: Configuration::ALL[0],
            within_limits: false,
        };
        AnalyticSolutions {
            len: 0,
            items: [none; 8],
        }
    }

    /// Appends a solution (at most eight: a ninth is ignored, which the solvers never produce).
    pub(crate) fn push(&mut self, s: AnalyticSolution) {
        if self.len < 8 {
            self.items[self.len] = s;
            self.len += 1;
        }
    }

    /// Number of solutions (0 to 8).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the pose is out of reach.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The solutions as a slice.
    pub fn as_slice(&self) -> &[AnalyticSolution] {
        &self.items[..self.len]
    }

    /// Iterator over all solutions.
    pub fn iter(&self) -> std::slice::Iter<'_, AnalyticSolution> {
        self.as_slice().iter()
    }

    /// Iterator over the solutions within the joint limits.
    pub fn within_limits(&self) -> impl Iterator<Item = &AnalyticSolution> {
        self.iter().filter(|s| s.within_limits)
    }

    /// The solution of one configuration, if that branch reaches the pose.
    pub fn get(&self, config: Configuration) -> Option<&AnalyticSolution> {
        self.iter().find(|s| s.config == config)
    }
}

impl<'a> IntoIterator for &'a AnalyticSolutions {
    type Item = &'a AnalyticSolution;
    type IntoIter = std::slice::Iter<'a, AnalyticSolution>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Angle wrapped into `[−π, π)`. Angles here are sums of a few `atan2` results and offsets, so one or two
/// turns of correction cover them; `rem_euclid` (a slow `fmod`) is only the fallback.
#[inline]
pub(crate) fn wrap(x: f64) -> f64 {
    const TAU: f64 = 2.0 * PI;
    let y = if x >= PI {
        x - TAU
    } else if x < -PI {
        x + TAU
    } else {
        return x;
    };
    if (-PI..PI).contains(&y) {
        y
    } else {
        (x + PI).rem_euclid(TAU) - PI
    }
}

pub(crate) fn check_finite(name: &'static str, v: &[f64]) -> Result<(), IkError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(IkError::NonFinite { name, index }),
        None => Ok(()),
    }
}
