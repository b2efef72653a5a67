//! Inverse kinematics: analytic OPW for ortho-parallel 6R arms, analytic UR for Universal-Robots-shaped
//! 6R arms, damped least squares for any chain.
//!
//! Both analytic solvers return the same [`AnalyticSolutions`] (up to eight, inline, in
//! [`Configuration::index`] order) and use the same [`Configuration`] flags, so a scenario names a branch
//! the same way for either; which solver fits is a property of the model's geometry
//! ([`OpwParameters::from_model`], [`UrParameters::from_model`] check it and say what does not fit).
//!
//! # Analytic: ortho-parallel arms with a spherical wrist ([`opw_inverse`])
//!
//! An ortho-parallel arm (ABB, KUKA, Fanuc, Stäubli 6-axis industrial arms) has axis 1 vertical, axes 2
//! and 3 parallel and perpendicular to it, and a spherical wrist (axes 4, 5, 6 meeting in the wrist centre
//! `C`). Seven lengths describe it ([`OpwParameters`]: `a1, a2, b, c1, c2, c3, c4`). Given the tool pose
//! `(R, p)`, the wrist centre is `C = p − c4 R e_z`. With `n = √(C_x² + C_y² − b²)` and radial distance
//! `r = ±n` (shoulder front/back),
//! ```text
//! θ1 = atan2(C_y, C_x) − atan2(b, r)
//! ρ = r − a1,  h = C_z − c1,  k = √(a2² + c3²),  β = atan2(a2, c3)
//! cos(θ3 + β) = (ρ² + h² − c2² − k²) / (2 c2 k)                 (elbow up/down: the sign of θ3 + β)
//! θ2 = atan2(ρ, h) − atan2(k sin(θ3 + β), c2 + k cos(θ3 + β))
//! ```
//! and the wrist angles are the z-y-z Euler angles of `M = (Rz(θ1) Ry(θ2 + θ3))ᵀ R = Rz(θ4) Ry(θ5) Rz(θ6)`:
//! `θ5 = atan2(√(M13² + M23²), M33)`, `θ4 = atan2(M23, M13)`, `θ6 = atan2(M32, −M31)`, or the flipped
//! wrist `(θ4 + π, −θ5, θ6 + π)`. That gives up to 2 × 2 × 2 = 8 solutions; a [`Configuration`]
//! (shoulder, elbow, wrist, like ABB's configuration data) names exactly one of them. The joint map
//! `q = offsets + signs ⊙ θ` and the base and tool rotations come from the model itself
//! ([`OpwParameters::from_model`], which also checks that the arm is ortho-parallel and verifies the result
//! against the model's forward kinematics).
//!
//! Joint ranges wider than one turn (the IRB 1100's axis 6 spans ±400°) admit several `2π`
//! representations of a solution: [`opw_inverse`] returns the one nearest to the middle of each range and
//! marks whether it is within limits; [`OpwParameters::closest_equivalent`] picks the representation
//! within limits nearest to a reference (e.g. the current position).
//!
//! # Analytic: UR arms with an offset wrist ([`ur_inverse`])
//!
//! Axes 2, 3, 4 parallel, axis 2 meeting axis 1, axes 5 and 6 each meeting the previous one at right
//! angles: the DH form `d1, a2, a3, d4, d5, d6` with twists `(π/2, 0, 0, π/2, −π/2, 0)`. The wrist is not
//! spherical, but the parallel axes decouple the problem: the axis-5/6 intersection fixes `θ1` (two
//! roots: shoulder), the tool axis against the common direction of axes 2–4 fixes `θ5` (two roots:
//! wrist) and `θ6`, and a planar two-link problem gives `θ2, θ3, θ4` (two roots: elbow). The derivation is
//! in the `ur` module's source documentation ([`UrParameters`], [`ur_inverse`]); [`ur_inverse_with`]
//! returns one configuration or a typed [`IkError::Unreachable`] / [`IkError::Singular`].
//!
//! # Numerical: damped least squares ([`ik_dls`])
//!
//! For any chain, with the pose error `e = [p* − p(q); log(R* R(q)ᵀ)]` (world axes) and the geometric
//! Jacobian `J`, each step is `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` with `λ² = w ‖e‖²/2 + λ_min²`, accepted only if
//! `‖e‖` decreases, with Levenberg–Marquardt adaptation of `w`. The outcome is a [`DlsStatus`] with the iteration count and the
//! residuals, not an error. [`DlsSettings::locked_joints`] holds chosen joints at their seed value (a
//! fixed redundancy parameter for 7-joint arms).
//!
//! ```
//! use tomp_dynamics::ik::{Configuration, OpwParameters, opw_inverse};
//! use std::f64::consts::FRAC_PI_2;
//! // ABB IRB 1100-4/0.58 in ABB's joint convention (forearm horizontal at q = 0: offset −π/2 on axis 3)
//! let params = OpwParameters::new(0.0, -0.010, 0.0, 0.327, 0.280, 0.300, 0.064)
//!     .with_offsets([0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0]);
//! let q = [0.3, 0.2, -0.4, 0.5, 0.6, -0.7];
//! let pose = params.forward(&q);
//! let solutions = opw_inverse(&params, &pose).unwrap();
//! assert_eq!(solutions.len(), 8);
//! let mine = solutions.get(params.configuration(&q)).unwrap();
//! for i in 0..6 {
//!     assert!((mine.q[i] - q[i]).abs() < 1e-9);
//! }
//! ```

use thiserror::Error;

mod common;
mod dls;
mod from_model;
mod joint_map;
mod opw;
mod ur;

pub use common::{AnalyticSolution, AnalyticSolutions};

pub use dls::{
    DlsReport, DlsSettings, DlsSolution, DlsStatus, DlsWorkspace, ik_dls, ik_dls_in_place,
};
pub use opw::{
    Configuration, Elbow, OpwParameters, OpwSolution, OpwSolutions, Shoulder, Wrist, opw_inverse,
    opw_inverse_with,
};
pub use ur::{SINGULAR_TOLERANCE, UrParameters, ur_inverse, ur_inverse_with};

/// Errors of the inverse-kinematics routines: bad set-up or bad input, never "did not converge".
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum IkError {
    /// The model does not have the six joints of an OPW arm.
    #[error("the chain has {nv} joints; analytic OPW inverse kinematics needs 6 revolute joints")]
    WrongJointCount {
        /// Joints on the model's chain.
        nv: usize,
    },
    /// A joint on the chain is prismatic.
    #[error("joint `{joint}` is prismatic; analytic OPW inverse kinematics needs revolute joints")]
    NotRevolute {
        /// Name of the offending joint.
        joint: String,
    },
    /// The zero-pose geometry is not ortho-parallel with a spherical wrist.
    #[error("not an ortho-parallel arm: {what} (deviation {deviation:e}, tolerance {tolerance:e})")]
    NotOrthoParallel {
        /// Which condition failed.
        what: &'static str,
        /// How far off it is (rad, or length relative to the arm's size).
        deviation: f64,
        /// The tolerance used.
        tolerance: f64,
    },
    /// The zero-pose geometry is not that of a UR arm (see [`UrParameters::from_model`]).
    #[error("not a UR-shaped arm: {what} (deviation {deviation:e}, tolerance {tolerance:e})")]
    NotUrShaped {
        /// Which condition failed.
        what: &'static str,
        /// How far off it is (rad, or length relative to the arm's size).
        deviation: f64,
        /// The tolerance used.
        tolerance: f64,
    },
    /// The extracted parameters do not reproduce the model's forward kinematics.
    #[error(
        "{solver} parameters do not reproduce the model's tool pose at q = {q:?}: position error {position_error:e} m, orientation error {orientation_error:e} rad"
    )]
    VerificationFailed {
        /// Which analytic solver (`"OPW"`, `"UR"`).
        solver: &'static str,
        /// Joint positions of the failed check, rad.
        q: [f64; 6],
        /// Tool position error, m.
        position_error: f64,
        /// Tool orientation error, rad.
        orientation_error: f64,
    },
    /// An OPW parameter is invalid.
    #[error("invalid OPW parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The requested configuration branch does not reach the pose.
    #[error("pose out of reach for configuration {config:?}: {what} ({value:e} against {limit:e})")]
    Unreachable {
        /// The branch asked for.
        config: Configuration,
        /// Which condition failed.
        what: &'static str,
        /// The offending value (m, or a cosine).
        value: f64,
        /// The bound it violates.
        limit: f64,
    },
    /// The pose is (within tolerance) on a singularity where the configuration flag is not defined.
    #[error(
        "pose is singular for configuration {config:?}: {what} (value {value:e}, tolerance {tolerance:e})"
    )]
    Singular {
        /// The branch asked for.
        config: Configuration,
        /// Which singularity.
        what: &'static str,
        /// How close (a sine, or a distance relative to the arm's size).
        value: f64,
        /// The tolerance used.
        tolerance: f64,
    },
    /// A joint index given to a solver does not exist on the chain.
    #[error("joint index {index} is out of range: the chain has {nv} joints")]
    NoSuchJoint {
        /// The index given.
        index: usize,
        /// Joints on the chain.
        nv: usize,
    },
    /// A DLS setting is invalid.
    #[error("invalid DLS setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The target pose has a NaN or infinite entry.
    #[error("target pose is not finite")]
    NonFiniteTarget,
    /// An input vector has the wrong length.
    #[error("`{name}` has length {got}, expected {expected}")]
    WrongLength {
        /// Which input.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The model's nv.
        expected: usize,
    },
    /// An input vector has a NaN or infinite entry.
    #[error("`{name}` is not finite at index {index}")]
    NonFinite {
        /// Which input.
        name: &'static str,
        /// First offending index.
        index: usize,
    },
}
