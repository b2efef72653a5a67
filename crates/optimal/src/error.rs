//! The crate's error type: bad input or settings, detected before any work starts.

use thiserror::Error;

/// Why a problem could not be set up. Solver outcomes (infeasible, not converged) are
/// [`crate::Status`] values, not errors.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimalError {
    /// A vector has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the offending entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A start or goal position lies outside the joint's position limits.
    #[error(
        "{what}: joint index {joint} (0-based) at {value} is outside its limits [{lower}, {upper}]"
    )]
    OutsideLimits {
        /// `"q_start"` or `"q_goal"`.
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// The position (rad or m).
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The robot model has an unusable limit (non-positive velocity or torque limit, lower > upper).
    #[error("model: joint index {joint} (0-based) has an invalid {what} ({value})")]
    InvalidModel {
        /// Joint index.
        joint: usize,
        /// Which limit.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A setting is out of range.
    #[error("invalid setting {field}: {reason}")]
    InvalidSettings {
        /// Field name.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The payload was rejected by the model.
    #[error("invalid payload: {0}")]
    InvalidPayload(String),
    /// A start velocity is over the joint's velocity limit.
    #[error(
        "qd_start: joint index {joint} (0-based) moves at {value}, over its velocity limit {limit}"
    )]
    StartVelocityOverLimit {
        /// Joint index.
        joint: usize,
        /// The start velocity (rad/s or m/s).
        value: f64,
        /// The velocity limit.
        limit: f64,
    },
    /// A joint at or near its velocity limit still accelerates outward: even braking at the jerk
    /// bound `J`, its velocity peaks at `v0 + sign(a0) a0² / (2 J)` over the limit.
    #[error(
        "qdd_start: joint index {joint} (0-based) accelerates outward; braking at the jerk bound its velocity still peaks at {peak}, over its limit {limit}"
    )]
    StartVelocityPeak {
        /// Joint index.
        joint: usize,
        /// The smallest velocity peak reachable (rad/s or m/s).
        peak: f64,
        /// The velocity limit.
        limit: f64,
    },
    /// A joint cannot stop before its position limit even kinematically (braking at the jerk
    /// bound with unbounded acceleration).
    #[error(
        "start state: joint index {joint} (0-based) cannot stop before its position limit {limit}: braking at the jerk bound it reaches {reach} at least"
    )]
    StartCannotStop {
        /// Joint index.
        joint: usize,
        /// The farthest position the quickest stop reaches (rad or m).
        reach: f64,
        /// The position limit it crosses.
        limit: f64,
    },
    /// The warm-start trajectory of a moving start does not start in the start state.
    #[error(
        "guess: joint index {joint} (0-based) starts with {what} {value}, not the start state's {expected}"
    )]
    GuessStartMismatch {
        /// `"position"`, `"velocity"` or `"acceleration"`.
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// The guess's value at time 0.
        value: f64,
        /// The start state's value.
        expected: f64,
    },
    /// The QP solver rejected the problem data at setup (a bug or non-finite data).
    #[error("QP setup failed: {0}")]
    QpSetup(String),
}

impl OptimalError {
    /// `v` has `n` entries, all finite; the error names the vector (`what`), the entry and its value.
    pub(crate) fn check_vector(
        what: &'static str,
        v: &[f64],
        n: usize,
    ) -> Result<(), OptimalError> {
        if v.len() != n {
            return Err(OptimalError::DimensionMismatch {
                what,
                expected: n,
                got: v.len(),
            });
        }
        match v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            Some((index, value)) => Err(OptimalError::NonFinite {
                what,
                index,
                value: *value,
            }),
            None => Ok(()),
        }
    }
}
