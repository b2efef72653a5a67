//! # tomp-dynamics
//!
//! Rigid-body dynamics of serial robot arms loaded from URDF: forward kinematics, geometric Jacobian,
//! inverse dynamics (RNEA) with payload, friction and armature, the joint-space inertia matrix (CRBA),
//! forward dynamics (ABA) and the analytic partial derivatives of RNEA. Inverse kinematics lives in [`ik`].
//!
//! The design follows Pinocchio's Model/Data split: a [`Model`] is built once from a URDF and is
//! immutable apart from the payload, gravity, friction model and armature; a [`Data`] workspace is sized
//! from it by [`Data::new`] (the only allocation), and the algorithms are free functions
//! `f(&model, &mut data, ...)` that store their result in `data` and return a reference to it.
//!
//! ## Example
//!
//! ```
//! use tomp_dynamics::{Data, Model, Payload, rnea, crba, aba, compute_rnea_derivatives};
//! use nalgebra::Vector3;
//!
//! // A one-link pendulum: 2 kg at 0.5 m from a y-axis hinge.
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
//!     <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
//!   <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
//!     <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="50" velocity="5"/>
//!     <dynamics damping="0.1" friction="0.2"/></joint>
//! </robot>"#;
//! let mut model = Model::from_urdf_str(urdf)?;
//! let mut data = Data::new(&model);
//! // A positive rotation about +y moves the tip (+x) down, so holding the arm horizontal needs
//! // τ = -m g l (friction is zero at rest).
//! let tau = rnea(&model, &mut data, &[0.0], &[0.0], &[0.0])[0];
//! assert!((tau + 2.0 * 9.81 * 0.5).abs() < 1e-12);
//! // A 1 kg point payload 1 m out along the link (tip-link frame) adds -1 · 9.81 · 1.
//! model.set_payload(&Payload::point_mass(1.0, Vector3::new(1.0, 0.0, 0.0)))?;
//! let tau = rnea(&model, &mut data, &[0.0], &[0.0], &[0.0])[0];
//! assert!((tau + (2.0 * 9.81 * 0.5 + 9.81)).abs() < 1e-12);
//! // Forward dynamics inverts inverse dynamics, friction included.
//! let t = rnea(&model, &mut data, &[0.3], &[0.7], &[1.5])[0];
//! assert!((aba(&model, &mut data, &[0.3], &[0.7], &[t])[0] - 1.5).abs() < 1e-12);
//! // M = 0.01 + 2·0.5² + 1·1² about the hinge.
//! assert!((crba(&model, &mut data, &[0.3])[(0, 0)] - 1.51).abs() < 1e-12);
//! compute_rnea_derivatives(&model, &mut data, &[0.3], &[0.7], &[1.5]);
//! assert!((data.dtau_dqdd[(0, 0)] - 1.51).abs() < 1e-12);
//! # Ok::<(), tomp_dynamics::DynamicsError>(())
//! ```
//!
//! ## Conventions
//!
//! - SI units: m, rad, kg, s, N, N·m. Joint-space vectors are `&[f64]` of length `nv`; all joints are
//!   1-DoF (`nq = nv`).
//! - The world frame is the base link's frame; gravity defaults to `g = (0, 0, -9.81)` m/s² in it.
//! - Body `i` is the rigid body moved by actuated joint `i`; its frame is the URDF child link frame of
//!   that joint. Links attached by fixed joints are merged into the body they hang from (masses added,
//!   centres of mass combined, inertias shifted by the parallel-axis theorem and rotated by the full
//!   `<inertial><origin rpy>`). Links hanging off the chain through movable joints (e.g. gripper
//!   fingers) are merged as if those joints were locked at `q = 0`; links attached to the base before
//!   the first actuated joint belong to the ground and are ignored.
//! - Spatial vectors (internal) are Featherstone's `(angular; linear)`; the public [`jacobian`] follows
//!   the robotics convention `[linear; angular]` at the tool-frame origin in world axes.
//! - Chain selection ([`ChainSpec`]): base defaults to the unique root link. The tip defaults to the single
//!   leaf below the base reached through an actuated joint; leaves that differ only by fixed frames after
//!   the last actuated joint are not ambiguous (the tip is then `tool0` if it is one of them, else their
//!   deepest common link); leaves behind different actuated joints (the Panda's fingers vs. its hand
//!   frame) give [`DynamicsError::AmbiguousTip`] naming the candidates. Name the tip to resolve it.
//!
//! ## Friction
//!
//! With viscous coefficient `b_j` (`<dynamics damping>`) and Coulomb torque `c_j` (`<dynamics friction>`):
//!
//! $$ \tau_{f,j}(\dot q_j) = b_j \dot q_j + c_j\, \sigma(\dot q_j), \qquad
//!    \sigma(\dot q) = \begin{cases} \operatorname{sign}(\dot q) & \text{[`Friction::Exact`], } \operatorname{sign}(0) = 0 \\
//!    \tanh(\dot q / v_s) & \text{[`Friction::Smooth`]} \\ 0 \text{ (and } b_j \text{ ignored)} & \text{[`Friction::Off`]} \end{cases} $$
//!
//! The derivative with respect to `q̇_j` used by [`compute_rnea_derivatives`] is `b_j` (Exact; the jump at
//! zero is ignored) or `b_j + c_j (1 - \tanh^2(\dot q_j/v_s))/v_s` (Smooth).
//!
//! ## Armature
//!
//! The reflected rotor inertia of joint `j` is `a_j = I_{rotor,j} N_j^2`, read from Drake's URDF
//! extension (`<transmission><actuator><drake:rotor_inertia value/> <drake:gear_ratio value/>`), and can
//! be overridden with [`Model::set_armature`]. It acts as an extra diagonal inertia on the joint
//! coordinate (the gyroscopic coupling of the rotors is neglected, as in Drake and Pinocchio):
//! RNEA adds `a_j \ddot q_j`, CRBA adds `a_j` to `M_{jj}`, ABA adds it to the pivot `D_j`, and the
//! kinetic energy adds `½ a_j \dot q_j^2`.
//!
//! ## Equations of motion
//!
//! $$ \tau = \big(M(q) + \operatorname{diag}(a)\big)\ddot q + C(q,\dot q)\dot q + g(q) + \tau_f(\dot q). $$
//!
//! **RNEA** ([`rnea`], body frames, `λ(i) = i-1`, `{}^iX_{λ(i)}` the parent-to-child transform, `S_i` the
//! joint axis, `I_i` the body's spatial inertia, payload included in the last body, and a base
//! acceleration `a_0 = (0, -g)` that accounts for gravity):
//!
//! $$ v_i = {}^iX_{λ(i)} v_{λ(i)} + S_i \dot q_i, \qquad
//!    a_i = {}^iX_{λ(i)} a_{λ(i)} + S_i \ddot q_i + v_i \times S_i \dot q_i, $$
//! $$ f_i = I_i a_i + v_i \times^* I_i v_i, \qquad
//!    F_i = f_i + {}^{i+1}X_i^{T} F_{i+1}, \qquad
//!    \tau_i = S_i^T F_i + a_i^{arm} \ddot q_i + \tau_{f,i}(\dot q_i). $$
//!
//! [`gravity`] is `rnea(q, 0, 0)`; [`nonlinear_effects`] is `rnea(q, q̇, 0)` (it contains friction, so
//! `M q̈ + nle = τ`).
//!
//! **CRBA** ([`crba`], world frame): with composite inertias `I^c_i = \sum_{k \ge i} I_k`,
//! $$ M_{jk} = S_j^T I^c_{\max(j,k)} S_k + \delta_{jk} a_j. $$
//!
//! **ABA** ([`aba`], world frame, so no transforms are needed between bodies):
//! backward `U_i = I^A_i S_i`, `D_i = S_i^T U_i + a_i^{arm}`,
//! `u_i = \tau_i - \tau_{f,i} - S_i^T p^A_i`, and the parent receives
//! `I^A_i - U_i U_i^T / D_i` and `p^A_i + I^a_i c_i + U_i u_i / D_i` (with `c_i = v_i \times S_i \dot q_i`,
//! `p^A_i` initialised to `v_i \times^* I_i v_i`); forward
//! `\ddot q_i = (u_i - U_i^T (a_{λ(i)} + c_i)) / D_i`, `a_i = a_{λ(i)} + c_i + S_i \ddot q_i`.
//!
//! **RNEA derivatives** ([`compute_rnea_derivatives`], derived for this crate in the spirit of
//! Carpentier & Mansard, RSS 2018). In the world frame, moving `q_k` moves every body `i \ge k` rigidly
//! with the twist `S_k`, so every world-frame quantity `x` of those bodies changes as `S_k \times x`
//! (or `\times^*` for forces) plus its explicit dependence. With `β_k = v_{k-1} \times S_k` and
//! `γ_k = a_{k-1} \times S_k - β_k \times v_{k-1}`:
//! $$ \frac{\partial v_i}{\partial q_k} = S_k \times v_i + β_k, \qquad
//!    \frac{\partial a_i}{\partial q_k} = S_k \times a_i + γ_k + β_k \times v_i \quad (i \ge k). $$
//! Define `B_i x = I_i (x \times v_i) + x \times^* (I_i v_i) + v_i \times^* (I_i x)`; its block structure
//! is `B_i = \begin{pmatrix} Q_i & 0 \\ -2[p_i]_\times & 0 \end{pmatrix}` with the linear momentum `p_i`
//! and `Q_i = [ω_i]_\times A_i - A_i[ω_i]_\times - (h_i u_i^T + u_i h_i^T - 2 u_i^T h_i \mathbf 1) - [n_i]_\times`
//! (`v_i = (ω_i, u_i)`, `A_i` the rotational inertia about the world origin, `h_i = m_i c_i`, `n_i` the
//! angular momentum). With subtree sums `I^c_j`, `B^c_j`, `F_j`:
//! $$ \frac{\partial \tau_j}{\partial q_k} = \begin{cases}
//!   S_j^T (I^c_j γ_k + B^c_j β_k) & j \ge k \\
//!   S_j^T (S_k \times^* F_k + I^c_k γ_k + B^c_k β_k) & j < k \end{cases} \qquad
//!   \frac{\partial \tau_j}{\partial \dot q_k} = S_j^T \big(B^c_m S_k + 2 I^c_m β_k\big) + \delta_{jk} \tau_{f,j}', \; m = \max(j,k), $$
//! and `∂τ/∂q̈ = M + diag(a)`. Each entry is a pair of 6-vector dot products once the per-joint
//! vectors `I^c_j S_j`, `B^{cT}_j S_j` are formed, so the cost is `O(n^2)` with a small constant.
//!
//! **Energies** ([`kinetic_energy`], [`potential_energy`]): `T = ½ \sum_i v_i^T I_i v_i + ½ \sum_j a_j \dot q_j^2`,
//! `V = -\sum_i m_i g^T c_i`, so that `\frac{d}{dt}(T + V) = \dot q^T (\tau - \tau_f)`.
//!
//! ## Performance
//!
//! All recursions use nalgebra fixed-size 3-vectors and 3×3 matrices; joint rotations about coordinate
//! axes skip Rodrigues' formula. Nothing allocates after [`Data::new`]. Measured numbers are in the
//! workspace's BENCHMARKS.md (criterion bench `benches/dynamics.rs`).
//!
//! ## Feature flags
//!
//! None.
#![deny(missing_docs)]

mod algorithms;
mod batch;
mod data;
mod error;
pub mod ik;
mod kinematics;
mod limit_settings;
mod model;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
mod spatial;
mod urdf;

pub use algorithms::{
    aba, compute_rnea_derivatives, crba, gravity, kinetic_energy, mass_matrix_diagonal,
    nonlinear_effects, potential_energy, rnea,
};
pub use batch::{LANES, gravity4, rnea4, rnea4_rigid};
pub use data::Data;
pub use error::DynamicsError;
pub use kinematics::{forward_kinematics, jacobian, tool_pose};
pub use limit_settings::{SettingProblem, check_jerk_limits, check_torque_scale};
pub use model::{ChainSpec, Friction, JointKind, Model, Payload, friction_torque, sign0};

impl Model {
    /// Loads a URDF file with the default chain (see [`Model::from_urdf_str_with`]).
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Model, DynamicsError> {
        Self::from_urdf_file_with(path, &ChainSpec::default())
    }

    /// Loads a URDF file with an explicit base and/or tip.
    pub fn from_urdf_file_with(
        path: impl AsRef<std::path::Path>,
        spec: &ChainSpec,
    ) -> Result<Model, DynamicsError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|source| DynamicsError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_urdf_str_with(&xml, spec)
    }

    /// Parses URDF text with the default chain.
    pub fn from_urdf_str(xml: &str) -> Result<Model, DynamicsError> {
        Self::from_urdf_str_with(xml, &ChainSpec::default())
    }

    /// Parses URDF text into the serial chain from `spec.base` to `spec.tip`.
    ///
    /// Defaults: the base is the unique root link; the tip is the unique leaf reached through actuated
    /// joints (leaves that differ only by fixed frames after the last actuated joint count as one: the
    /// tip is then `tool0` if present, else their deepest common link). Revolute, continuous and
    /// prismatic joints become degrees of freedom; fixed joints are merged; floating, planar and spherical
    /// joints on the chain are errors. Position, velocity and effort limits come from `<limit>`, viscous and
    /// Coulomb friction from `<dynamics damping friction>`, armature from Drake's `<transmission>` tags.
    pub fn from_urdf_str_with(xml: &str, spec: &ChainSpec) -> Result<Model, DynamicsError> {
        urdf::build(xml, spec)
    }
}
