//! The immutable robot description: a serial chain of rigid bodies built from a URDF.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::DynamicsError;
use crate::spatial::{M3, SpatialInertia, V3};

/// Type of an actuated joint on the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Revolute joint with position limits (angle in rad).
    Revolute,
    /// Revolute joint without position limits (URDF `continuous`; `lower = -inf`, `upper = +inf`).
    Continuous,
    /// Prismatic joint (displacement in m, force in N).
    Prismatic,
}

/// Which axis a joint turns about, so the joint rotation can skip the general Rodrigues formula.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AxisKind {
    X,
    Y,
    Z,
    NegX,
    NegY,
    NegZ,
    General,
}

/// `sign(v)` with `sign(0) = 0` (and `sign(NaN) = 0`): the exact Coulomb model's.
#[inline(always)]
pub fn sign0(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Per-body constants, precomputed at load time.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    pub kind: JointKind,
    /// Unit joint axis in the joint (= child link) frame.
    pub axis: V3,
    pub axis_kind: AxisKind,
    /// Orientation of the joint frame in the previous body frame at q = 0 (fixed joints merged in).
    pub rot: M3,
    /// Origin of the joint frame in the previous body frame, m.
    pub pos: V3,
    /// A revolute joint whose fixed rotation `rot` is exactly the identity and whose axis is a
    /// coordinate axis (`X`, `Y`, `Z` or their negatives): its joint rotation is a plane rotation
    /// (see `batch::lanes::Frame`). `None` otherwise.
    pub plane_axis: Option<AxisKind>,
}

impl Body {
    /// The `plane_axis` of a joint of `kind` with fixed rotation `rot` and axis kind `axis`.
    pub(crate) fn plane_axis_of(kind: JointKind, rot: &M3, axis: AxisKind) -> Option<AxisKind> {
        let revolute = matches!(kind, JointKind::Revolute | JointKind::Continuous);
        (revolute && axis != AxisKind::General && *rot == M3::identity()).then_some(axis)
    }
}

/// Friction model applied by [`rnea`](crate::rnea), [`aba`](crate::aba) and the derivatives.
///
/// With viscous coefficient `b_j` (N·m·s/rad) and Coulomb torque `c_j` (N·m) per joint:
/// - `Off`: `τ_f = 0`;
/// - `Exact`: `τ_f = b q̇ + c sign(q̇)` with `sign(0) = 0` (evaluation);
/// - `Smooth { velocity_scale: v_s }`: `τ_f = b q̇ + c tanh(q̇ / v_s)` (differentiable, for optimizers).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Friction {
    /// No friction.
    Off,
    /// Viscous plus Coulomb with the exact sign function (the default).
    #[default]
    Exact,
    /// Viscous plus Coulomb smoothed by `tanh(q̇ / velocity_scale)`.
    Smooth {
        /// Velocity at which the Coulomb term reaches `tanh(1) ≈ 76 %` of its value, rad/s (m/s); > 0.
        velocity_scale: f64,
    },
}

/// A payload rigidly attached to the tip link: a point mass with optional rotational inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass, kg (>= 0).
    pub mass: f64,
    /// Centre of mass in the tip-link frame, m (3-vector).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, axes of the tip-link frame, kg·m² (3×3, symmetric PSD;
    /// zero for a point mass).
    pub inertia: Matrix3<f64>,
}

impl Default for Payload {
    /// No payload.
    fn default() -> Self {
        Payload {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }
}

impl Payload {
    /// A point mass `mass` (kg) at `com` (m, tip-link frame).
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        Payload {
            mass,
            com,
            inertia: Matrix3::zeros(),
        }
    }

    /// Checks mass >= 0, finite numbers and a symmetric positive semi-definite inertia.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        if !self.mass.is_finite() || self.mass < 0.0 {
            return Err(DynamicsError::InvalidMass {
                link: "payload".into(),
                mass: self.mass,
            });
        }
        for v in self.com.iter() {
            if !v.is_finite() {
                return Err(DynamicsError::InvalidValue {
                    what: "payload centre of mass".into(),
                    value: *v,
                });
            }
        }
        check_inertia("payload", &self.inertia, false)
    }
}

/// Which part of the URDF tree becomes the chain.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChainSpec {
    /// Base link; `None` = the unique root link of the tree.
    pub base: Option<String>,
    /// Tip link (tool frame); `None` = the default rule described on [`Model::from_urdf_str_with`].
    pub tip: Option<String>,
}

/// Principal minors of a symmetric 3×3 matrix are all `>= -tol·scale^k` (positive semi-definite).
fn psd_minors(a: &M3, tol: f64) -> bool {
    let s = a.amax();
    let (e1, e2, e3) = (tol * s, tol * s * s, tol * s * s * s);
    let m2 = |i: usize, j: usize| a[(i, i)] * a[(j, j)] - a[(i, j)] * a[(j, i)];
    (0..3).all(|i| a[(i, i)] >= -e1)
        && m2(0, 1) >= -e2
        && m2(0, 2) >= -e2
        && m2(1, 2) >= -e2
        && a.determinant() >= -e3
}

/// Checks a symmetric rotational inertia: finite, symmetric, positive semi-definite (`strict`: positive
/// definite by Sylvester's criterion) and physically realisable (principal moments obey the triangle
/// inequality `I_1 + I_2 >= I_3`, i.e. `tr(I)/2 · 1 - I` is PSD). Eigenvalues are computed only for the
/// error message, so the check costs a few dozen flops (it runs in [`Model::set_payload`]).
pub(crate) fn check_inertia(link: &str, i: &M3, strict: bool) -> Result<(), DynamicsError> {
    let finite = i.iter().all(|v| v.is_finite());
    let symmetric = finite && (i - i.transpose()).amax() <= 1e-12 * i.amax();
    let ok = symmetric
        && psd_minors(i, 1e-12)
        && psd_minors(&(M3::identity() * (0.5 * i.trace()) - i), 1e-9)
        && (!strict
            || (i[(0, 0)] > 0.0
                && i.fixed_view::<2, 2>(0, 0).determinant() > 0.0
                && i.determinant() > 0.0));
    if ok {
        return Ok(());
    }
    let eigenvalues = if symmetric {
        let e = i.symmetric_eigenvalues();
        let mut e = [e[0], e[1], e[2]];
        e.sort_by(|a, b| a.total_cmp(b));
        e
    } else {
        [f64::NAN; 3]
    };
    Err(DynamicsError::NotPositiveDefinite {
        link: link.into(),
        eigenvalues,
    })
}

/// A serial-chain robot model (immutable apart from payload, gravity, friction and armature).
///
/// Frames: the world frame is the base link's frame; joint `j` moves body `j`, whose frame is the URDF
/// child link frame of that joint; links attached by fixed joints are merged into the body they hang from.
#[derive(Debug, Clone)]
pub struct Model {
    /// Robot name from the URDF.
    pub name: String,
    /// Number of position variables (= `nv`: all joints are 1-DoF).
    pub nq: usize,
    /// Number of actuated joints on the chain. `nv` (the dimension of the velocity space) is the
    /// standard symbol of the rigid-body algorithms and is kept in them (this crate, and the
    /// optimal solver's `RobotDynamics`); every other public API of the workspace names the joint
    /// count `dof`.
    pub nv: usize,
    /// Joint names, base to tip (length `nv`).
    pub joint_names: Vec<String>,
    /// Child link name of each joint (length `nv`).
    pub link_names: Vec<String>,
    /// Base link name (the world frame).
    pub base_link: String,
    /// Tip link name (the tool frame where the payload sits).
    pub tip_link: String,
    /// Joint kinds (length `nv`).
    pub joint_kinds: Vec<JointKind>,
    /// Lower position limits, rad or m (length `nv`; `-inf` for continuous joints).
    pub lower: Vec<f64>,
    /// Upper position limits, rad or m (length `nv`; `+inf` for continuous joints).
    pub upper: Vec<f64>,
    /// Velocity limits, rad/s or m/s (length `nv`, from `<limit velocity>`, as written).
    pub velocity_limit: Vec<f64>,
    /// Effort limits, N·m or N (length `nv`, from `<limit effort>`, as written).
    pub effort_limit: Vec<f64>,
    /// Viscous friction coefficients, N·m·s/rad (length `nv`, from `<dynamics damping>`).
    pub viscous: Vec<f64>,
    /// Coulomb friction torques, N·m (length `nv`, from `<dynamics friction>`).
    pub coulomb: Vec<f64>,
    /// Reflected rotor inertia (armature), kg·m² (length `nv`; Drake's `rotor_inertia · gear_ratio²`).
    pub armature: Vec<f64>,
    /// Friction model used by the algorithms.
    pub friction: Friction,
    pub(crate) bodies: Vec<Body>,
    /// Body inertias in their own frames, payload included in the last one.
    pub(crate) inertias: Vec<SpatialInertia>,
    /// Inertia of the last body without payload.
    pub(crate) last_inertia: SpatialInertia,
    /// Tip link frame in the last body frame.
    pub(crate) tool_rot: M3,
    pub(crate) tool_pos: V3,
    pub(crate) payload: Payload,
    pub(crate) gravity: V3,
}

fn iso(r: &M3, p: &V3) -> Isometry3<f64> {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
    Isometry3::from_parts(
        Translation3::from(*p),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

impl Model {
    /// Sets the payload (tip-link frame). Costs one 3×3 inertia transform; the URDF is not re-read.
    pub fn set_payload(&mut self, payload: &Payload) -> Result<(), DynamicsError> {
        payload.validate()?;
        self.payload = *payload;
        let p = SpatialInertia::from_com(payload.mass, &payload.com, &payload.inertia)
            .transformed(&self.tool_rot, &self.tool_pos);
        let n = self.nv - 1;
        self.inertias[n] = self.last_inertia.add(&p);
        Ok(())
    }

    /// The current payload.
    pub fn payload(&self) -> &Payload {
        &self.payload
    }

    /// Sets the gravity vector in the base frame, m/s² (default `(0, 0, -9.81)`).
    pub fn set_gravity(&mut self, g: Vector3<f64>) {
        self.gravity = g;
    }

    /// Gravity vector in the base frame, m/s².
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Overrides the armature (kg·m², or kg for prismatic) of joint `j`.
    pub fn set_armature(&mut self, j: usize, armature: f64) -> Result<(), DynamicsError> {
        if j >= self.nv {
            return Err(DynamicsError::JointIndex {
                index: j,
                nv: self.nv,
            });
        }
        if !armature.is_finite() || armature < 0.0 {
            return Err(DynamicsError::InvalidValue {
                what: format!("armature of joint `{}`", self.joint_names[j]),
                value: armature,
            });
        }
        self.armature[j] = armature;
        Ok(())
    }

    /// Overrides all armatures at once (length `nv`).
    pub fn set_armatures(&mut self, armature: &[f64]) -> Result<(), DynamicsError> {
        if armature.len() != self.nv {
            return Err(DynamicsError::InvalidValue {
                what: format!("number of armature values (model has {} joints)", self.nv),
                value: armature.len() as f64,
            });
        }
        for (j, &a) in armature.iter().enumerate() {
            self.set_armature(j, a)?;
        }
        Ok(())
    }

    /// Sets the friction model after checking it (`velocity_scale > 0`).
    pub fn set_friction(&mut self, friction: Friction) -> Result<(), DynamicsError> {
        if let Friction::Smooth { velocity_scale } = friction
            && !(velocity_scale.is_finite() && velocity_scale > 0.0)
        {
            return Err(DynamicsError::InvalidValue {
                what: "friction velocity_scale".into(),
                value: velocity_scale,
            });
        }
        self.friction = friction;
        Ok(())
    }

    /// Placement of joint `j`'s frame in the previous body frame (body `j-1`, or the base) at `q = 0`.
    pub fn joint_placement(&self, j: usize) -> Isometry3<f64> {
        iso(&self.bodies[j].rot, &self.bodies[j].pos)
    }

    /// Unit axis of joint `j` in its own frame.
    pub fn joint_axis(&self, j: usize) -> Vector3<f64> {
        self.bodies[j].axis
    }

    /// Placement of the tip link (tool frame) in the last body's frame.
    pub fn tool_placement(&self) -> Isometry3<f64> {
        iso(&self.tool_rot, &self.tool_pos)
    }

    /// Mass of body `j` (merged links, payload included for the last body), kg.
    pub fn body_mass(&self, j: usize) -> f64 {
        self.inertias[j].m
    }

    /// Centre of mass of body `j` in its frame, m.
    pub fn body_com(&self, j: usize) -> Vector3<f64> {
        self.inertias[j].com()
    }

    /// Rotational inertia of body `j` about its centre of mass, body axes, kg·m².
    pub fn body_inertia(&self, j: usize) -> Matrix3<f64> {
        self.inertias[j].inertia_com()
    }

    /// Total moving mass (all bodies, payload included), kg.
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.m).sum()
    }

    /// Friction torque of joint `j` at velocity `qd` (see [`Friction`]).
    #[inline(always)]
    pub(crate) fn friction_j(&self, j: usize, qd: f64) -> f64 {
        match self.friction {
            Friction::Off => 0.0,
            Friction::Exact => self.viscous[j] * qd + self.coulomb[j] * sign0(qd),
            Friction::Smooth { velocity_scale } => {
                self.viscous[j] * qd + self.coulomb[j] * (qd / velocity_scale).tanh()
            }
        }
    }

    /// Derivative of the friction torque of joint `j` with respect to its velocity.
    #[inline(always)]
    pub(crate) fn friction_dqd(&self, j: usize, qd: f64) -> f64 {
        match self.friction {
            Friction::Off => 0.0,
            Friction::Exact => self.viscous[j],
            Friction::Smooth { velocity_scale } => {
                let t = (qd / velocity_scale).tanh();
                self.viscous[j] + self.coulomb[j] * (1.0 - t * t) / velocity_scale
            }
        }
    }
}

/// Friction torque `τ_f(q̇)` of every joint under `model.friction` (see [`Friction`]); `out` has length `nv`.
pub fn friction_torque(model: &Model, qd: &[f64], out: &mut [f64]) {
    assert_eq!(qd.len(), model.nv, "qd must have length nv");
    assert_eq!(out.len(), model.nv, "out must have length nv");
    for j in 0..model.nv {
        out[j] = model.friction_j(j, qd[j]);
    }
}
