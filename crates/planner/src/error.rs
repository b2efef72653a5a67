//! The crate's error type.

use crate::file::FileError;

/// Everything that can go wrong loading a model or planning, each variant naming the problem.
///
/// How a plan ended when it succeeded (prolonged, warnings) is part of [`crate::PlanOutput`], not
/// an error; an error means no trajectory was produced.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// Reading or writing the model file failed (I/O, magic, version, truncation, checksum, codec).
    #[error(transparent)]
    File(#[from] FileError),
    /// The robot description is unusable (URDF, chain, payload).
    #[error("robot model: {0}")]
    Dynamics(#[from] tomp_dynamics::DynamicsError),
    /// The DMP³ codec refused (settings or primitive).
    #[error("DMP3: {0}")]
    Dmp(#[from] tomp_dmp3::Error),
    /// The Gaussian process refused (settings, fit, prediction).
    #[error("GP: {0}")]
    Gp(#[from] tomp_sgpr::SgprError),
    /// The model file's body does not belong to its header (URDF hash), or the file was trained
    /// for another robot than the one asked for.
    #[error("{what}: URDF SHA-256 {found} does not match the expected {expected}")]
    RobotMismatch {
        /// Which check failed.
        what: &'static str,
        /// Expected hash (lower-case hex).
        expected: String,
        /// Hash found.
        found: String,
    },
    /// A setting is out of its admissible range.
    #[error("invalid setting `{name}`: {reason}")]
    Setting {
        /// Field name.
        name: &'static str,
        /// Admissible range.
        reason: String,
    },
    /// The model is inconsistent (its parts do not fit each other or the robot).
    #[error("model: {0}")]
    Training(String),
    /// An input vector has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    WrongLength {
        /// `q_start`, `q_goal`, `qd_start` or `qdd_start`.
        what: &'static str,
        /// Expected length (the robot's joints).
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// An input is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// `q_start`, `q_goal`, `qd_start`, `qdd_start` or `payload`.
        what: &'static str,
        /// Joint index (0 for the payload).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A configuration is outside the robot's joint limits.
    #[error("{what}: joint {joint} ({name}) = {value} rad outside its limits [{lower}, {upper}]")]
    JointLimit {
        /// `q_start`, `q_goal` or `trajectory` (a decoded sample).
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// Joint name from the URDF.
        name: String,
        /// The value (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// The payload mass is outside the range the model was trained on.
    #[error("payload {value} kg outside the trained range [{min}, {max}] kg")]
    PayloadRange {
        /// Requested mass (kg).
        value: f64,
        /// Smallest trained mass (kg).
        min: f64,
        /// Largest trained mass (kg).
        max: f64,
    },
    /// An input is outside the training range (only with
    /// [`crate::PlanSettings::out_of_range_is_error`]).
    #[error(
        "input {index} ({what}) = {value} outside the training range [{min}, {max}] by more than its slack {slack}"
    )]
    OutsideTrainingRange {
        /// Index into x = (q_start, q_goal, payload).
        index: usize,
        /// Human-readable name, e.g. `q_goal[2]`.
        what: String,
        /// The value.
        value: f64,
        /// Training minimum.
        min: f64,
        /// Training maximum.
        max: f64,
        /// How far outside the range an input is still accepted: the larger of the model's
        /// tolerance of this input and the planner's relative range tolerance.
        slack: f64,
    },
    /// The query is far from every inducing point (only with
    /// [`crate::PlanSettings::novelty_is_error`]).
    #[error("query too far from the training data: novelty {novelty:.3} > threshold {threshold}")]
    Novel {
        /// Novelty in [0, 1] (see the crate docs).
        novelty: f64,
        /// Threshold in the settings.
        threshold: f64,
    },
    /// The GP predicted an unusable duration.
    #[error("predicted duration {duration} s is not usable (must be finite and > 0)")]
    BadPrediction {
        /// Predicted duration (s).
        duration: f64,
    },
    /// No time scaling up to the allowed maximum brings the torque within the margin.
    #[error(
        "infeasible: peak torque utilisation {utilization:.3} (joint {joint}) at time scaling {scale:.3}, allowed {allowed:.3} within max scaling {max_scale}"
    )]
    Infeasible {
        /// Peak |tau| / tau_max at the largest scaling tried.
        utilization: f64,
        /// Joint of the peak.
        joint: usize,
        /// Largest scaling tried.
        scale: f64,
        /// Allowed utilisation (1 + margin).
        allowed: f64,
        /// Maximum scaling in the settings.
        max_scale: f64,
    },
    /// The learned plan was not used (the reason) and the optimal planner's fallback did not
    /// give a motion either.
    #[error("{reason}; the optimal fallback ended with {status}")]
    Fallback {
        /// Why the learned plan was not used.
        reason: String,
        /// How the optimal planner ended (status or error).
        status: String,
    },
    /// The fallback's optimal planner refused its settings or the robot.
    #[error("optimal planner: {0}")]
    Optimal(#[from] tomp_optimal::OptimalError),
    /// A start velocity is over the joint's velocity limit.
    #[error(
        "qd_start: joint {joint} ({name}) moves at {value} rad/s, over its velocity limit {limit}"
    )]
    StartVelocity {
        /// Joint index.
        joint: usize,
        /// Joint name from the URDF.
        name: String,
        /// The start velocity (rad/s).
        value: f64,
        /// The velocity limit (rad/s).
        limit: f64,
    },
    /// A joint near its velocity limit still accelerates outward: even braking at the fallback's
    /// jerk bound `J` from the first instant its velocity peaks at `|v0| + a0² / (2 J)` over the
    /// limit.
    #[error(
        "qdd_start: joint {joint} ({name}) accelerates outward; braking at the jerk bound its velocity still peaks at {peak} rad/s, over its limit {limit}"
    )]
    StartVelocityPeak {
        /// Joint index.
        joint: usize,
        /// Joint name from the URDF.
        name: String,
        /// The smallest velocity peak reachable (rad/s, signed).
        peak: f64,
        /// The velocity limit (rad/s).
        limit: f64,
    },
    /// A moving joint cannot stop before its position limit, even braking at the jerk bound with
    /// unbounded acceleration.
    #[error(
        "start state: joint {joint} ({name}) cannot stop before its position limit {limit} rad: braking at the jerk bound it reaches {reach} rad at least"
    )]
    StartCannotStop {
        /// Joint index.
        joint: usize,
        /// Joint name from the URDF.
        name: String,
        /// The farthest position the quickest stop reaches (rad).
        reach: f64,
        /// The position limit it crosses (rad).
        limit: f64,
    },
    /// A moving start, which the model (trained on rest-to-rest motions) does not plan: the
    /// optimal fallback answers it.
    #[error("moving start: the model plans from rest")]
    MovingStart,
    /// The trajectory's first sample is not the start state (position, velocity or
    /// acceleration off by more than 1e-9).
    #[error(
        "trajectory: joint {joint} starts with {what} {value}, not the start state's {expected}"
    )]
    StartMismatch {
        /// `position`, `velocity` or `acceleration`.
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// The first sample's value.
        value: f64,
        /// The start state's value.
        expected: f64,
    },
    /// The decoded trajectory does not end at the goal at rest.
    #[error(
        "end state off: position error {position_error:.3e} rad, velocity {velocity:.3e} rad/s (joint {joint})"
    )]
    EndState {
        /// Largest |q(T) - q_goal| (rad).
        position_error: f64,
        /// Largest |qd(T)| (rad/s).
        velocity: f64,
        /// Joint of the worst error.
        joint: usize,
    },
}

impl PlanError {
    /// The learned plan was refused or cannot be trusted (outside the training range, novel, a
    /// bad prediction, a path too far over a joint limit, no admissible time scaling, an end
    /// state off, a moving start): the cases the fallback to the optimal planner handles. Bad
    /// input (a refused start state among it) and broken models are not refusals.
    pub fn is_refusal(&self) -> bool {
        match self {
            PlanError::OutsideTrainingRange { .. }
            | PlanError::Novel { .. }
            | PlanError::BadPrediction { .. }
            | PlanError::Infeasible { .. }
            | PlanError::EndState { .. }
            | PlanError::MovingStart => true,
            PlanError::JointLimit { what, .. } => *what == "trajectory",
            _ => false,
        }
    }
}
