//! The mutable workspace of the algorithms.

use nalgebra::{DMatrix, Isometry3, Matrix6, Matrix6xX, Vector6};

use crate::Model;
use crate::spatial::{M3, SpatialInertia, V3};

/// Per-body world-frame quantities used by CRBA, ABA and the RNEA derivatives.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WorldBody {
    /// Joint motion subspace in the world frame (angular, linear at the world origin).
    pub s_w: V3,
    pub s_v: V3,
    /// Body inertia in the world frame, then the composite inertia of the subtree.
    pub inertia: SpatialInertia,
    pub composite: SpatialInertia,
    /// Body force, then the subtree force.
    pub f_n: V3,
    pub f_f: V3,
    /// `β = v_{parent} × S`, `γ = a_{parent} × S - β × v_{parent}`.
    pub beta_w: V3,
    pub beta_v: V3,
    pub gamma_w: V3,
    pub gamma_v: V3,
    /// Angular block `Q` and linear momentum `P` of the `B` matrix of the derivative algorithm.
    pub q: M3,
    pub p: V3,
}

impl Default for WorldBody {
    fn default() -> Self {
        let z = V3::zeros();
        WorldBody {
            s_w: z,
            s_v: z,
            inertia: SpatialInertia::ZERO,
            composite: SpatialInertia::ZERO,
            f_n: z,
            f_f: z,
            beta_w: z,
            beta_v: z,
            gamma_w: z,
            gamma_v: z,
            q: M3::zeros(),
            p: z,
        }
    }
}

/// Per-body quantities of the articulated-body algorithm (world frame).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AbaBody {
    pub ia: Matrix6<f64>,
    pub pa: Vector6<f64>,
    pub c: Vector6<f64>,
    pub s: Vector6<f64>,
    pub u_vec: Vector6<f64>,
    pub d: f64,
    pub u: f64,
}

/// Workspace sized for one [`Model`]; every allocation happens in [`Data::new`].
///
/// Results of the algorithms are stored here; the functions also return references to them.
#[derive(Debug, Clone)]
pub struct Data {
    /// Joint torques from [`rnea`](crate::rnea) / [`compute_rnea_derivatives`](crate::compute_rnea_derivatives), N·m (length `nv`).
    pub tau: Vec<f64>,
    /// Joint accelerations from [`aba`](crate::aba), rad/s² (length `nv`).
    pub ddq: Vec<f64>,
    /// Gravity torques from [`gravity`](crate::gravity), N·m (length `nv`).
    pub g: Vec<f64>,
    /// Nonlinear effects `C q̇ + g + τ_f` from [`nonlinear_effects`](crate::nonlinear_effects), N·m (length `nv`).
    pub nle: Vec<f64>,
    /// Joint-space inertia matrix incl. armature from [`crba`](crate::crba), kg·m² (`nv × nv`, symmetric).
    pub mass_matrix: DMatrix<f64>,
    /// `∂τ/∂q`, N·m/rad (`nv × nv`).
    pub dtau_dq: DMatrix<f64>,
    /// `∂τ/∂q̇`, N·m·s/rad (`nv × nv`, friction included).
    pub dtau_dqd: DMatrix<f64>,
    /// `∂τ/∂q̈ = M(q) + diag(armature)`, kg·m² (`nv × nv`).
    pub dtau_dqdd: DMatrix<f64>,
    /// World pose of each joint frame (= child link frame), from [`forward_kinematics`](crate::forward_kinematics) (length `nv`).
    pub joint_poses: Vec<Isometry3<f64>>,
    /// World pose of the tip link (tool frame).
    pub tool_pose: Isometry3<f64>,
    /// Geometric Jacobian at the tool origin, rows `[linear; angular]` in the world frame (`6 × nv`).
    pub jacobian: Matrix6xX<f64>,
    /// Body rotations relative to the previous body (length `nv`).
    pub(crate) loc_r: Vec<M3>,
    pub(crate) loc_p: Vec<V3>,
    /// Body rotations and origins in the world frame (length `nv`).
    pub(crate) wr: Vec<M3>,
    pub(crate) wp: Vec<V3>,
    /// Body-frame forces of the RNEA backward pass.
    pub(crate) f_n: Vec<V3>,
    pub(crate) f_f: Vec<V3>,
    pub(crate) world: Vec<WorldBody>,
    pub(crate) aba: Vec<AbaBody>,
    /// Lane buffers of [`rnea4`](crate::rnea4).
    pub(crate) batch: crate::batch::BatchBuffers,
}

impl Data {
    /// Allocates a workspace for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.nv;
        Data {
            tau: vec![0.0; n],
            ddq: vec![0.0; n],
            g: vec![0.0; n],
            nle: vec![0.0; n],
            mass_matrix: DMatrix::zeros(n, n),
            dtau_dq: DMatrix::zeros(n, n),
            dtau_dqd: DMatrix::zeros(n, n),
            dtau_dqdd: DMatrix::zeros(n, n),
            joint_poses: vec![Isometry3::identity(); n],
            tool_pose: Isometry3::identity(),
            jacobian: Matrix6xX::zeros(n),
            loc_r: vec![M3::identity(); n],
            loc_p: vec![V3::zeros(); n],
            wr: vec![M3::identity(); n],
            wp: vec![V3::zeros(); n],
            f_n: vec![V3::zeros(); n],
            f_f: vec![V3::zeros(); n],
            world: vec![WorldBody::default(); n],
            aba: vec![AbaBody::default(); n],
            batch: crate::batch::BatchBuffers::new(n),
        }
    }
}
