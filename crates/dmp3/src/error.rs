//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in `tomp-dmp3`: bad settings or bad input, each naming the problem.
///
/// Numerical outcomes that are not failures (for example the size of a terminal correction) are
/// returned as values, not as errors.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A setting is out of its admissible range.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Name of the offending field.
        name: &'static str,
        /// Its value (integers are converted to `f64`).
        value: f64,
        /// What the admissible range is.
        reason: &'static str,
    },
    /// A buffer or vector has the wrong length.
    #[error("length mismatch for {what}: expected {expected}, got {got}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Flat index of the first non-finite entry.
        index: usize,
    },
    /// A demonstration has too few samples for the requested estimate or fit.
    #[error("too few samples: need at least {need}, got {got}")]
    TooFewSamples {
        /// Minimum number of samples.
        need: usize,
        /// Number given.
        got: usize,
    },
    /// Sample times must start at 0 and increase strictly.
    #[error("sample times must start at 0 and increase strictly (problem at sample {index})")]
    BadTimes {
        /// Index of the first offending sample.
        index: usize,
    },
    /// The stepwise decoder was asked for a time before the previous one (call `reset` first).
    #[error("decoder time went back: asked for t = {t} s after t = {last} s (call reset)")]
    TimeWentBack {
        /// Requested time (s).
        t: f64,
        /// Previous time (s).
        last: f64,
    },
    /// A time-warp segment is malformed.
    #[error(
        "time-warp segment {index}: start {start}, end {end}, ramp {ramp}, height {height} \
         (need finite values, end >= start, ramp > 0, height >= 0)"
    )]
    BadWarpSegment {
        /// Index of the segment.
        index: usize,
        /// Its plateau start.
        start: f64,
        /// Its plateau end.
        end: f64,
        /// Its ramp width.
        ramp: f64,
        /// Its height.
        height: f64,
    },
    /// A duration, time step or time scaling is not strictly positive and finite.
    #[error("{what} must be positive and finite, got {value}")]
    NotPositive {
        /// Which quantity.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The weights were made for a different number of joints or basis functions.
    #[error(
        "shape mismatch: primitive has {got_joints} joints x {got_basis} basis functions, expected {expected_joints} x {expected_basis}"
    )]
    Shape {
        /// Joints expected.
        expected_joints: usize,
        /// Basis functions expected.
        expected_basis: usize,
        /// Joints found.
        got_joints: usize,
        /// Basis functions found.
        got_basis: usize,
    },
    /// A normal-equation matrix was not positive definite (increase the ridge term).
    #[error("least-squares system for {what} is not positive definite (set a ridge > 0)")]
    Singular {
        /// Which system.
        what: &'static str,
    },
}
