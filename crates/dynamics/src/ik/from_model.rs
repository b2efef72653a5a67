//! Reading the analytic solvers' parameters ([`OpwParameters`], [`UrParameters`]) off a model: the
//! joint axes at `q = 0`, the checks that the geometry fits the solver, the parameters with the joint
//! map, and the final check against the model's own forward kinematics.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::common::wrap;
use super::joint_map::JointMap;
use super::opw::{rot_y, rot_z};
use super::{IkError, OpwParameters, UrParameters};
use crate::{Data, JointKind, Model, jacobian, tool_pose};

/// Requires `tol` finite and positive.
pub(crate) fn check_tolerance(tol: f64) -> Result<(), IkError> {
    if !(tol.is_finite() && tol > 0.0) {
        return Err(IkError::InvalidParameter {
            name: "tol",
            value: tol,
            reason: "must be finite and > 0",
        });
    }
    Ok(())
}

/// The joint axes of a 6R model at `q = 0`, in the model's base frame.
pub(crate) struct ZeroPose {
    /// Unit axis directions (in the URDF's sense).
    pub w: [Vector3<f64>; 6],
    /// For each axis the point on it nearest to the tool frame origin.
    pub p: [Vector3<f64>; 6],
    /// Tool frame pose at `q = 0`.
    pub tool: Isometry3<f64>,
    /// Size of the arm (1 m plus the largest distance of an axis point or the tool from the base), m:
    /// length tolerances are relative to it.
    pub size: f64,
}

/// Checks that the model has six revolute joints and reads its axes at `q = 0` from the Jacobian.
pub(crate) fn zero_pose(model: &Model) -> Result<ZeroPose, IkError> {
    if model.nv != 6 {
        return Err(IkError::WrongJointCount { nv: model.nv });
    }
    for (j, kind) in model.joint_kinds.iter().enumerate() {
        if *kind == JointKind::Prismatic {
            return Err(IkError::NotRevolute {
                joint: model.joint_names[j].clone(),
            });
        }
    }
    let mut data = Data::new(model);
    let jac = jacobian(model, &mut data, &[0.0; 6]).clone();
    let tool = data.tool_pose;
    let t = tool.translation.vector;
    let w: [Vector3<f64>; 6] = std::array::from_fn(|i| jac.fixed_view::<3, 1>(3, i).into_owned());
    let v: [Vector3<f64>; 6] = std::array::from_fn(|i| jac.fixed_view::<3, 1>(0, i).into_owned());
    // v = w × (t − p) for any p on the axis, so t + w × v is the point of the axis nearest to t.
    let p: [Vector3<f64>; 6] = std::array::from_fn(|i| t + w[i].cross(&v[i]));
    let size = 1.0 + t.norm() + p.iter().map(|x| x.norm()).fold(0.0, f64::max);
    Ok(ZeroPose { w, p, tool, size })
}

/// Verifies extracted parameters against the model's own forward kinematics at fixed, well-spread
/// joint vectors: `forward` must reproduce the model's tool pose within `len_tol` m and `tol` rad
/// ([`IkError::VerificationFailed`] naming `solver` otherwise).
pub(crate) fn verify_against_model(
    model: &Model,
    solver: &'static str,
    tol: f64,
    len_tol: f64,
    forward: impl Fn(&[f64; 6]) -> Isometry3<f64>,
) -> Result<(), IkError> {
    let mut data = Data::new(model);
    for k in 0..12 {
        let mut q = [0.0; 6];
        for (i, qi) in q.iter_mut().enumerate() {
            // deterministic spread over roughly (−2.5, 2.5) rad
            *qi = 2.5 * ((1.7 + 0.9 * k as f64 + 2.3 * i as f64 + 0.37 * (k * i) as f64).sin());
        }
        let model_pose = tool_pose(model, &mut data, &q);
        let pose = forward(&q);
        let position_error = (model_pose.translation.vector - pose.translation.vector).norm();
        let orientation_error = model_pose.rotation.angle_to(&pose.rotation);
        if position_error > len_tol || orientation_error > tol {
            return Err(IkError::VerificationFailed {
                solver,
                q,
                position_error,
                orientation_error,
            });
        }
    }
    Ok(())
}

impl OpwParameters {
    /// Extracts the OPW parameters from a 6-joint model and verifies them (tolerance `1e-9`, see
    /// [`from_model_with_tolerance`](Self::from_model_with_tolerance)).
    pub fn from_model(model: &Model) -> Result<Self, IkError> {
        Self::from_model_with_tolerance(model, 1e-9)
    }

    /// Extracts the OPW parameters from the model's zero-pose geometry and verifies them.
    ///
    /// Reads the joint axes (angular Jacobian columns) and a point on each axis (from the linear columns) at
    /// `q = 0`, and requires, with angles within `tol` rad and distances within `tol` times the arm's size:
    /// axis 1 along the base z axis through the base origin; axes 2 and 3 parallel and perpendicular to
    /// axis 1; axis 4 perpendicular to axis 3; axes 4, 5, 6 meeting in one point (spherical wrist) with
    /// axis 6 parallel to axis 4 at `q = 0` (straight wrist); the tool frame origin on axis 6. Any other
    /// zero pose (upper arm or forearm tilted, axis 5 turned about axis 4), axis senses and base rotation
    /// are absorbed into `offsets`, `signs`, `base_yaw` and `tool_rotation`; the OPW frame is chosen so
    /// that the zero pose has the wrist centre in front of axis 1 (shoulder [`Shoulder::Front`](super::Shoulder::Front)). Finally [`forward`](Self::forward)
    /// must reproduce the model's tool pose at a set of fixed joint vectors.
    pub fn from_model_with_tolerance(model: &Model, tol: f64) -> Result<Self, IkError> {
        check_tolerance(tol)?;
        let zero = zero_pose(model)?;
        let len_tol = tol * zero.size;
        let c_w = check_ortho_parallel(&zero, tol)?;
        let params = opw_parameters(model, &zero, &c_w, tol)?;
        params.validate()?;
        verify_against_model(model, "OPW", tol, len_tol, |q| params.forward(q))?;
        Ok(params)
    }
}

/// The failure of an ortho-parallel check.
fn not_ortho_parallel(tol: f64) -> impl Fn(&'static str, f64) -> IkError {
    move |what, deviation| IkError::NotOrthoParallel {
        what,
        deviation,
        tolerance: tol,
    }
}

/// Checks that the zero-pose axes are those of an ortho-parallel arm with a spherical wrist and the
/// tool frame origin on axis 6; returns the wrist centre.
fn check_ortho_parallel(zero: &ZeroPose, tol: f64) -> Result<Vector3<f64>, IkError> {
    let ZeroPose { w, p, tool, size } = zero;
    let size = *size;
    let t = tool.translation.vector;
    let len_tol = tol * size;
    let fail = not_ortho_parallel(tol);
    let ez = Vector3::z();

    let dev = w[0].cross(&ez).norm();
    if dev > tol {
        return Err(fail("axis 1 is not parallel to the base z axis", dev));
    }
    let dev = p[0].xy().norm();
    if dev > len_tol {
        return Err(fail(
            "axis 1 does not pass through the base frame origin",
            dev / size,
        ));
    }
    let dev = w[1].dot(&ez).abs();
    if dev > tol {
        return Err(fail("axis 2 is not perpendicular to axis 1", dev));
    }
    let dev = w[2].cross(&w[1]).norm();
    if dev > tol {
        return Err(fail("axis 3 is not parallel to axis 2", dev));
    }
    let dev = w[3].dot(&w[2]).abs();
    if dev > tol {
        return Err(fail("axis 4 is not perpendicular to axis 3", dev));
    }
    let dev = w[4].dot(&w[3]).abs();
    if dev > tol {
        return Err(fail("axis 5 is not perpendicular to axis 4", dev));
    }
    let dev = w[5].cross(&w[3]).norm();
    if dev > tol {
        return Err(fail(
            "axis 6 is not parallel to axis 4 at q = 0 (the zero pose needs a straight wrist)",
            dev,
        ));
    }
    // wrist centre: the point of axis 4 nearest to axis 5 (the axes are perpendicular)
    let n45 = w[3].cross(&w[4]);
    let sep = (p[4] - p[3]).dot(&n45).abs();
    if sep > len_tol {
        return Err(fail(
            "axes 4 and 5 do not intersect (no spherical wrist)",
            sep / size,
        ));
    }
    let c_w = p[3] + w[3] * (p[4] - p[3]).dot(&w[3]);
    let off6 = (c_w - p[5]).cross(&w[5]).norm();
    if off6 > len_tol {
        return Err(fail(
            "axis 6 does not pass through the wrist centre (no spherical wrist)",
            off6 / size,
        ));
    }
    let off_t = (t - c_w).cross(&w[5]).norm();
    if off_t > len_tol {
        return Err(fail("the tool frame origin is not on axis 6", off_t / size));
    }
    Ok(c_w)
}

/// The OPW base frame: z along the base z axis, y along ±axis 2, the sign chosen so that x points from
/// axis 1 towards the wrist centre `c_w` at q = 0 (the zero pose then counts as shoulder `Front`).
/// Returns the sign of axis 2 and the base yaw.
fn opw_base_frame(w2: &Vector3<f64>, c_w: &Vector3<f64>) -> (f64, f64) {
    let ez = Vector3::z();
    let mut y_hat = Vector3::new(w2.x, w2.y, 0.0).normalize();
    let mut s2 = 1.0;
    if y_hat.cross(&ez).dot(c_w) < 0.0 {
        y_hat = -y_hat;
        s2 = -1.0;
    }
    let x_hat = y_hat.cross(&ez);
    let base_yaw = x_hat.y.atan2(x_hat.x);
    (s2, base_yaw)
}

/// The OPW lengths, joint map, base yaw and tool rotation of a checked ortho-parallel zero pose with
/// wrist centre `c_w` (not yet validated nor verified).
fn opw_parameters(
    model: &Model,
    zero: &ZeroPose,
    c_w: &Vector3<f64>,
    tol: f64,
) -> Result<OpwParameters, IkError> {
    let ZeroPose { w, p, tool, size } = zero;
    let size = *size;
    let len_tol = tol * size;
    let fail = not_ortho_parallel(tol);
    let s1 = w[0].z.signum();
    let (s2, base_yaw) = opw_base_frame(&w[1], c_w);
    let to_opw = rot_z(-base_yaw);
    let p: Vec<Vector3<f64>> = p.iter().map(|x| to_opw * x).collect();
    let w: Vec<Vector3<f64>> = w.iter().map(|x| to_opw * x).collect();
    let c_w = to_opw * c_w;
    let t = to_opw * tool.translation.vector;
    let ey = Vector3::y();

    let a1 = p[1].x;
    let c1 = p[1].z;
    let (ux, uz) = (p[2].x - p[1].x, p[2].z - p[1].z);
    let c2 = ux.hypot(uz);
    if c2 <= len_tol {
        return Err(fail("axes 2 and 3 coincide (no upper arm)", c2 / size));
    }
    let th2_0 = ux.atan2(uz);
    let s3 = w[2].dot(&ey).signum();
    // forearm direction d (along axis 4, from axis 3 towards the wrist centre)
    let (vx, vz) = (c_w.x - p[2].x, c_w.z - p[2].z);
    let mut d = Vector3::new(w[3].x, 0.0, w[3].z).normalize();
    if d.x * vx + d.z * vz < 0.0 {
        d = -d;
    }
    let phi = d.x.atan2(d.z);
    let c3 = d.x * vx + d.z * vz;
    let a2 = vx * phi.cos() - vz * phi.sin();
    let b = c_w.y;
    let th3_0 = phi - th2_0;
    let s4 = w[3].dot(&d).signum();
    let s5 = if w[4].dot(&ey) >= 0.0 { 1.0 } else { -1.0 };
    let e5 = w[4] * s5;
    let th4_0 = ey.cross(&e5).dot(&d).atan2(ey.dot(&e5));
    let s6 = w[5].dot(&d).signum();
    let c4 = (t - c_w).dot(&d);

    let signs = [s1, s2, s3, s4, s5, s6];
    let offsets = [
        0.0,
        wrap(-s2 * th2_0),
        wrap(-s3 * th3_0),
        wrap(-s4 * th4_0),
        0.0,
        0.0,
    ];
    let r_end_0 = rot_y(phi) * rot_z(th4_0);
    let r_tool = to_opw * tool.rotation.to_rotation_matrix().into_inner();
    let tool_rotation = Rotation3::from_matrix(&(r_end_0.transpose() * r_tool));
    let JointMap {
        offsets,
        signs,
        lower,
        upper,
    } = JointMap::with_model_limits(model, offsets, signs);
    Ok(OpwParameters {
        a1,
        a2,
        b,
        c1,
        c2,
        c3,
        c4,
        offsets,
        signs,
        base_yaw,
        tool_rotation,
        lower,
        upper,
    })
}

impl UrParameters {
    /// Extracts the UR parameters from a 6-joint model and verifies them (tolerance `1e-9`, see
    /// [`from_model_with_tolerance`](Self::from_model_with_tolerance)).
    pub fn from_model(model: &Model) -> Result<Self, IkError> {
        Self::from_model_with_tolerance(model, 1e-9)
    }

    /// Extracts the UR parameters from the model's zero-pose geometry and verifies them.
    ///
    /// Reads the joint axes at `q = 0` and requires, with angles within `tol` rad and distances within
    /// `tol` times the arm's size: axis 2 perpendicular to axis 1 and meeting it; axes 3 and 4 parallel
    /// to axis 2; axis 5 perpendicular to axis 4 and meeting it; axis 6 perpendicular to axis 5 and
    /// meeting it. Anything else ([`IkError::NotUrShaped`]) is not a UR arm. Axis 1 need not be vertical
    /// nor pass through the base origin: the DH base frame `B` sits on axis 1 nearest to the base origin,
    /// with `z` along axis 1 (the sense with a non-negative base z component) and `x` along the arm
    /// plane at `q = 0`. Axis senses, the zero pose and the tool frame go into `signs`, `offsets`,
    /// `base` and `tool`; `a2, a3 > 0`. The sense of axis 2 is chosen so that the zero pose has the
    /// shoulder [`Shoulder::Front`](super::Shoulder::Front) (when the zero pose leans neither way, e.g. an upright arm, the
    /// URDF's sense is kept). Finally [`forward`](Self::forward) must reproduce the model's tool pose
    /// at a set of fixed joint vectors ([`IkError::VerificationFailed`] otherwise).
    pub fn from_model_with_tolerance(model: &Model, tol: f64) -> Result<Self, IkError> {
        check_tolerance(tol)?;
        let zero = zero_pose(model)?;
        let len_tol = tol * zero.size;
        let z0 = check_ur_shaped(&zero, tol)?;
        let params = ur_parameters(model, &zero, &z0, tol)?;
        params.validate()?;
        verify_against_model(model, "UR", tol, len_tol, |q| params.forward(q))?;
        Ok(params)
    }
}

/// The failure of a UR-shape check.
fn not_ur_shaped(tol: f64) -> impl Fn(&'static str, f64) -> IkError {
    move |what, deviation| IkError::NotUrShaped {
        what,
        deviation,
        tolerance: tol,
    }
}

/// The sign of axis 1 in the DH frame: the sense with a non-negative base z component.
fn axis_1_sign(w1: &Vector3<f64>, tol: f64) -> f64 {
    if w1.z < -tol { -1.0 } else { 1.0 }
}

/// Checks that the zero-pose axes are those of a UR-shaped arm; returns the direction of axis 1 in
/// the DH frame (`z` of the DH base frame).
fn check_ur_shaped(zero: &ZeroPose, tol: f64) -> Result<Vector3<f64>, IkError> {
    let ZeroPose { w, p, size, .. } = zero;
    let size = *size;
    let len_tol = tol * size;
    let fail = not_ur_shaped(tol);
    let meet = |i: usize, j: usize| {
        let n = w[i].cross(&w[j]);
        (p[j] - p[i]).dot(&n).abs() / n.norm().max(f64::MIN_POSITIVE)
    };
    let s1 = axis_1_sign(&w[0], tol);
    let z0 = w[0] * s1;
    let dev = w[1].dot(&z0).abs();
    if dev > tol {
        return Err(fail("axis 2 is not perpendicular to axis 1", dev));
    }
    let sep = meet(0, 1);
    if sep > len_tol {
        return Err(fail(
            "axes 1 and 2 do not meet (a shoulder offset a1 is not UR-shaped)",
            sep / size,
        ));
    }
    for (k, what) in [
        (2, "axis 3 is not parallel to axis 2"),
        (3, "axis 4 is not parallel to axis 2"),
    ] {
        let dev = w[k].cross(&w[1]).norm();
        if dev > tol {
            return Err(fail(what, dev));
        }
    }
    let dev = w[4].dot(&w[3]).abs();
    if dev > tol {
        return Err(fail("axis 5 is not perpendicular to axis 4", dev));
    }
    let sep = meet(3, 4);
    if sep > len_tol {
        return Err(fail("axes 4 and 5 do not meet", sep / size));
    }
    let dev = w[5].dot(&w[4]).abs();
    if dev > tol {
        return Err(fail("axis 6 is not perpendicular to axis 5", dev));
    }
    let sep = meet(4, 5);
    if sep > len_tol {
        return Err(fail("axes 5 and 6 do not meet", sep / size));
    }
    Ok(z0)
}

/// Angle that turns unit vector `a` into `b` about unit axis `k` (both perpendicular to `k`).
fn angle_about(a: &Vector3<f64>, b: &Vector3<f64>, k: &Vector3<f64>) -> f64 {
    a.cross(b).dot(k).atan2(a.dot(b))
}

/// Closest point on line `p + s u` to line `q + t v` (unit directions, not parallel).
fn closest_on_first(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Vector3<f64> {
    let d = q - p;
    let b = u.dot(v);
    let s = (d.dot(u) - b * d.dot(v)) / (1.0 - b * b);
    p + u * s
}

/// The DH lengths, joint map, base and tool frames of a checked UR-shaped zero pose with axis 1 along
/// `z0` (not yet validated nor verified).
fn ur_parameters(
    model: &Model,
    zero: &ZeroPose,
    z0: &Vector3<f64>,
    tol: f64,
) -> Result<UrParameters, IkError> {
    let ZeroPose { w, p, tool, size } = zero;
    let size = *size;
    let len_tol = tol * size;
    let fail = not_ur_shaped(tol);
    let z0 = *z0;
    let s1 = axis_1_sign(&w[0], tol);
    let o1 = closest_on_first(&p[0], &z0, &p[1], &w[1]);
    let o4 = closest_on_first(&p[3], &w[3], &p[4], &w[4]);
    let o5 = closest_on_first(&p[4], &w[4], &p[5], &w[5]);
    // sense of axis 2: the zero pose leans towards +x1 = z0 × z1 (shoulder Front)
    let lean = (o5 - o1).dot(&z0.cross(&w[1]));
    let s2 = if lean < -len_tol { -1.0 } else { 1.0 };
    let z1 = w[1] * s2;
    let s3 = w[2].dot(&z1).signum();
    let s4 = w[3].dot(&z1).signum();
    let x1 = z0.cross(&z1).normalize();
    let y0 = z0.cross(&x1);
    let o0 = p[0] - z0 * p[0].dot(&z0);
    let base = Isometry3::from_parts(
        Translation3::from(o0),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&Matrix3::from_columns(&[
            x1, y0, z0,
        ]))),
    );
    let d1 = (o1 - o0).dot(&z0);
    let d4 = (o4 - o1).dot(&z1);
    let o3 = o4 - z1 * d4;
    let o2 = p[2] - z1 * (p[2] - o1).dot(&z1);
    let u = o2 - o1;
    let a2 = u.norm();
    if a2 <= len_tol {
        return Err(fail("axes 2 and 3 coincide (no upper arm)", a2 / size));
    }
    let x2 = u / a2;
    let v = o3 - o2;
    let a3 = v.norm();
    if a3 <= len_tol {
        return Err(fail("axes 3 and 4 coincide (no forearm)", a3 / size));
    }
    let x3 = v / a3;
    let z4 = w[4];
    let x4 = z1.cross(&z4).normalize();
    let d5 = (o5 - o4).dot(&z4);
    let z5 = w[5];
    let x5 = z5.cross(&z4).normalize();
    let t = tool.translation.vector;
    let d6 = (t - o5).dot(&z5);
    let o6 = o5 + z5 * d6;
    let r6 = Matrix3::from_columns(&[x5, z5.cross(&x5), z5]);
    let r_tool = r6.transpose() * tool.rotation.to_rotation_matrix().into_inner();
    let tool_frame = Isometry3::from_parts(
        Translation3::from(r6.transpose() * (t - o6)),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r_tool)),
    );
    let theta0 = [
        0.0,
        angle_about(&x1, &x2, &z1),
        angle_about(&x2, &x3, &z1),
        angle_about(&x3, &x4, &z1),
        angle_about(&x4, &x5, &z4),
        0.0,
    ];
    let signs = [s1, s2, s3, s4, 1.0, 1.0];
    let offsets: [f64; 6] = std::array::from_fn(|i| wrap(-signs[i] * theta0[i]));
    let JointMap {
        offsets,
        signs,
        lower,
        upper,
    } = JointMap::with_model_limits(model, offsets, signs);
    Ok(UrParameters {
        d1,
        a2,
        a3,
        d4,
        d5,
        d6,
        offsets,
        signs,
        base,
        tool: tool_frame,
        lower,
        upper,
    })
}
