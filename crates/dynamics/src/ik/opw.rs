//! Analytic inverse kinematics of ortho-parallel 6R arms with a spherical wrist (OPW).

use std::f64::consts::PI;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::IkError;
use super::common::{AnalyticSolution, AnalyticSolutions, check_finite, wrap};
use super::joint_map::{
    angles_from_joints, closest_equivalent, joints_from_angles, validate_limits, validate_signs,
    within,
};

/// One OPW solution (the solution type shared with the UR solver).
pub type OpwSolution = AnalyticSolution;
/// Up to eight OPW solutions (the set type shared with the UR solver).
pub type OpwSolutions = AnalyticSolutions;

/// Below this value of `|sin θ5|` the wrist counts as singular (axes 4 and 6 aligned).
const WRIST_SINGULAR: f64 = 1e-12;
/// Round-off allowance, relative to the arm's size, for reach tests (`cos` of the elbow slightly > 1, ...).
const REACH_SLACK: f64 = 1e-12;

/// Geometry of an ortho-parallel arm in the OPW form, plus the map to the model's joints and tool frame.
///
/// The OPW kinematics (Brandstötter, Angerer, Hofbaur 2014) is written in its own base frame and joint
/// angles `θ`: at `θ = 0` the arm stands upright in the x-z plane, axis 1 is the z axis, axes 2, 3 and 5 point
/// along +y, axes 4 and 6 along +z, and the end frame is parallel to the base frame. Then
/// ```text
/// R(θ) = Rz(θ1) Ry(θ2+θ3) Rz(θ4) Ry(θ5) Rz(θ6)
/// C(θ) = Rz(θ1) (a1 + c2 sin θ2 + a2 cos θ23 + c3 sin θ23,  b,  c1 + c2 cos θ2 − a2 sin θ23 + c3 cos θ23)
/// p(θ) = C(θ) + c4 R(θ) e_z
/// ```
/// with `C` the wrist centre and `θ23 = θ2 + θ3`.
///
/// The model's joints and frames relate to it by
/// - joint map `q_i = offsets_i + signs_i θ_i` (so `θ_i = signs_i (q_i − offsets_i)`);
/// - the OPW base frame is the model's base frame turned by `base_yaw` about z (model coordinates of a point
///   are `Rz(base_yaw)` times its OPW coordinates);
/// - model tool frame = OPW end frame turned by `tool_rotation` (same origin).
///
/// All lengths in m, angles in rad.
#[derive(Debug, Clone, PartialEq)]
pub struct OpwParameters {
    /// Shoulder offset: axis 2 from axis 1 along the arm's forward direction, m.
    pub a1: f64,
    /// Elbow offset: axis 4 from axis 3, perpendicular to the forearm, m (negative: axis 4 above axis 3
    /// when the forearm is horizontal).
    pub a2: f64,
    /// Lateral offset of the wrist centre from the arm plane through axis 1, m.
    pub b: f64,
    /// Height of axis 2 above the base frame origin, m.
    pub c1: f64,
    /// Upper-arm length: axis 2 to axis 3, m (> 0).
    pub c2: f64,
    /// Forearm length: axis 3 to the wrist centre along axis 4, m.
    pub c3: f64,
    /// Wrist centre to the tool frame origin along axis 6, m.
    pub c4: f64,
    /// Joint offsets `o` in `q = o + s θ`, rad (6 entries).
    pub offsets: [f64; 6],
    /// Joint signs `s` in `q = o + s θ`, each `+1.0` or `-1.0` (6 entries).
    pub signs: [f64; 6],
    /// Angle about z from the model's base frame to the OPW base frame, rad.
    pub base_yaw: f64,
    /// Orientation of the model's tool frame in the OPW end frame.
    pub tool_rotation: Rotation3<f64>,
    /// Lower joint limits of the model, rad (6 entries; `-inf` for none).
    pub lower: [f64; 6],
    /// Upper joint limits of the model, rad (6 entries; `+inf` for none).
    pub upper: [f64; 6],
}

/// Where the wrist centre lies relative to axis 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shoulder {
    /// Wrist centre in front of axis 1 (on the side the arm plane faces, `r ≥ 0` below).
    Front,
    /// Wrist centre behind axis 1 (the arm reaches over its back).
    Back,
}

/// Which side of the lower arm (the line from axis 2 to axis 3) the wrist centre lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Elbow {
    /// `θ3 + atan2(a2, c3) ∈ [0, π]`: the forearm bends forward; the usual elbow-up posture with the
    /// shoulder in front (the zero pose of an ABB arm).
    Up,
    /// `θ3 + atan2(a2, c3) ∈ (−π, 0)`: the forearm bends backward (elbow down with the shoulder in front).
    Down,
}

/// Sign of the wrist bend `θ5`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wrist {
    /// `θ5 ∈ [0, π]` (with the identity sign map of an ABB arm: `q5 ≥ 0`).
    NoFlip,
    /// `θ5 ∈ (−π, 0)`.
    Flip,
}

/// Arm configuration: picks one of the (up to) eight OPW solutions, like ABB's configuration data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Configuration {
    /// Wrist centre in front of or behind axis 1.
    pub shoulder: Shoulder,
    /// Wrist centre in front of or behind the lower arm.
    pub elbow: Elbow,
    /// Sign of the wrist bend.
    pub wrist: Wrist,
}

impl Configuration {
    /// All eight configurations, in [`index`](Self::index) order.
    pub const ALL: [Configuration; 8] = {
        use Elbow::*;
        use Shoulder::*;
        use Wrist::*;
        const fn c(shoulder: Shoulder, elbow: Elbow, wrist: Wrist) -> Configuration {
            Configuration {
                shoulder,
                elbow,
                wrist,
            }
        }
        [
            c(Front, Up, NoFlip),
            c(Front, Up, Flip),
            c(Front, Down, NoFlip),
            c(Front, Down, Flip),
            c(Back, Up, NoFlip),
            c(Back, Up, Flip),
            c(Back, Down, NoFlip),
            c(Back, Down, Flip),
        ]
    };

    /// `4·[shoulder = Back] + 2·[elbow = Down] + [wrist = Flip]`, in `0..8`. ABB's `cfx` encodes the same
    /// three choices; this ordering is ours and is not claimed to match ABB's numbering.
    pub fn index(&self) -> usize {
        4 * (self.shoulder == Shoulder::Back) as usize
            + 2 * (self.elbow == Elbow::Down) as usize
            + (self.wrist == Wrist::Flip) as usize
    }
}

#[inline]
pub(super) fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[inline]
pub(super) fn rot_y(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

impl OpwParameters {
    /// Parameters in the plain OPW convention: zero offsets, `+1` signs, no base yaw, tool frame = OPW end
    /// frame, no joint limits. Adjust the public fields (or use the `with_*` methods) for a real arm.
    pub fn new(a1: f64, a2: f64, b: f64, c1: f64, c2: f64, c3: f64, c4: f64) -> Self {
        OpwParameters {
            a1,
            a2,
            b,
            c1,
            c2,
            c3,
            c4,
            offsets: [0.0; 6],
            signs: [1.0; 6],
            base_yaw: 0.0,
            tool_rotation: Rotation3::identity(),
            lower: [f64::NEG_INFINITY; 6],
            upper: [f64::INFINITY; 6],
        }
    }

    /// Sets the joint offsets (rad).
    pub fn with_offsets(mut self, offsets: [f64; 6]) -> Self {
        self.offsets = offsets;
        self
    }

    /// Sets the joint signs (each `±1`).
    pub fn with_signs(mut self, signs: [f64; 6]) -> Self {
        self.signs = signs;
        self
    }

    /// Sets the joint limits (rad).
    pub fn with_limits(mut self, lower: [f64; 6], upper: [f64; 6]) -> Self {
        self.lower = lower;
        self.upper = upper;
        self
    }

    /// Sets the orientation of the model's tool frame in the OPW end frame.
    pub fn with_tool_rotation(mut self, tool_rotation: Rotation3<f64>) -> Self {
        self.tool_rotation = tool_rotation;
        self
    }

    /// Checks that every number is finite, `c2 > 0`, `a2² + c3² > 0`, the signs are `±1` and
    /// `lower ≤ upper`.
    pub fn validate(&self) -> Result<(), IkError> {
        let named = [
            ("a1", self.a1),
            ("a2", self.a2),
            ("b", self.b),
            ("c1", self.c1),
            ("c2", self.c2),
            ("c3", self.c3),
            ("c4", self.c4),
            ("base_yaw", self.base_yaw),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(IkError::InvalidParameter {
                    name,
                    value,
                    reason: "not finite",
                });
            }
        }
        if self.c2 <= 0.0 {
            return Err(IkError::InvalidParameter {
                name: "c2",
                value: self.c2,
                reason: "must be > 0",
            });
        }
        if self.a2.hypot(self.c3) <= 0.0 {
            return Err(IkError::InvalidParameter {
                name: "c3",
                value: self.c3,
                reason: "a2 and c3 are both zero (no forearm)",
            });
        }
        check_finite("offsets", &self.offsets)?;
        validate_signs(&self.signs)?;
        if self.tool_rotation.matrix().iter().any(|x| !x.is_finite()) {
            return Err(IkError::InvalidParameter {
                name: "tool_rotation",
                value: f64::NAN,
                reason: "not finite",
            });
        }
        validate_limits(&self.lower, &self.upper)
    }

    /// OPW joint angles `θ = s (q − o)` of model joint positions `q`.
    #[inline]
    pub fn to_opw(&self, q: &[f64; 6]) -> [f64; 6] {
        angles_from_joints(q, &self.offsets, &self.signs)
    }

    /// Model joint positions `q = o + s θ` of OPW angles, each as the representation nearest to the middle
    /// of its joint range.
    #[inline]
    pub fn from_opw(&self, theta: &[f64; 6]) -> [f64; 6] {
        joints_from_angles(theta, &self.offsets, &self.signs, &self.lower, &self.upper)
    }

    /// Whether `q` lies within the joint limits.
    pub fn within_limits(&self, q: &[f64; 6]) -> bool {
        within(q, &self.lower, &self.upper)
    }

    /// Tool pose in the model's base frame for model joint positions `q` (closed form, for checks and
    /// for callers without a [`Model`]).
    pub fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        let th = self.to_opw(q);
        let k = self.a2.hypot(self.c3);
        let beta = self.a2.atan2(self.c3);
        let th23 = th[1] + th[2];
        let r = self.a1 + self.c2 * th[1].sin() + k * (th23 + beta).sin();
        let z = self.c1 + self.c2 * th[1].cos() + k * (th23 + beta).cos();
        let rz1 = rot_z(th[0]);
        let c = rz1 * Vector3::new(r, self.b, z);
        let rot = rz1 * rot_y(th23) * rot_z(th[3]) * rot_y(th[4]) * rot_z(th[5]);
        let p = c + rot.column(2) * self.c4;
        let yaw = rot_z(self.base_yaw);
        let r_model = Rotation3::from_matrix_unchecked(yaw * rot * self.tool_rotation.matrix());
        Isometry3::from_parts(
            Translation3::from(yaw * p),
            UnitQuaternion::from_rotation_matrix(&r_model),
        )
    }

    /// Configuration flags of model joint positions `q` (see [`Shoulder`], [`Elbow`], [`Wrist`]).
    pub fn configuration(&self, q: &[f64; 6]) -> Configuration {
        let th = self.to_opw(q);
        let k = self.a2.hypot(self.c3);
        let beta = self.a2.atan2(self.c3);
        let r = self.a1 + self.c2 * th[1].sin() + k * (th[1] + th[2] + beta).sin();
        Configuration {
            shoulder: if r >= 0.0 {
                Shoulder::Front
            } else {
                Shoulder::Back
            },
            elbow: if wrap(th[2] + beta) >= 0.0 {
                Elbow::Up
            } else {
                Elbow::Down
            },
            wrist: if wrap(th[4]) >= 0.0 {
                Wrist::NoFlip
            } else {
                Wrist::Flip
            },
        }
    }

    /// Among the `2π`-equivalents of `q` (each joint separately), the one within the joint limits nearest
    /// to `reference`; `None` if some joint has no equivalent within its limits. Use it for joints whose
    /// range exceeds one turn (the IRB 1100's axis 6 spans ±400°) to stay close to a current position.
    pub fn closest_equivalent(&self, q: &[f64; 6], reference: &[f64; 6]) -> Option<[f64; 6]> {
        closest_equivalent(q, reference, &self.lower, &self.upper)
    }
}

/// Product of two complex numbers given as `(re, im)` = `(cos, sin)` of angles: the angle sum.
#[inline(always)]
fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// All inverse-kinematics solutions (up to eight) for a tool pose given in the model's base frame.
///
/// Returns an empty set when the pose is out of reach. Errors only for invalid parameters or a non-finite
/// pose. At a wrist singularity (`|sin θ5| < 1e-12`) the split between axes 4 and 6 is free: the solver
/// sets the model's `q4 = 0` (the flipped branch then has `q4 = π`) and gives axis 6 the whole turn.
/// No allocation.
pub fn opw_inverse(params: &OpwParameters, pose: &Isometry3<f64>) -> Result<OpwSolutions, IkError> {
    params.validate()?;
    let pv = pose.translation.vector;
    let qv = pose.rotation.coords;
    if pv.iter().chain(qv.iter()).any(|x| !x.is_finite()) {
        return Err(IkError::NonFiniteTarget);
    }
    let p = params;
    let r_target =
        pose.rotation.to_rotation_matrix().into_inner() * p.tool_rotation.matrix().transpose();
    let (r, pos) = if p.base_yaw == 0.0 {
        (r_target, pv)
    } else {
        let to_opw = rot_z(-p.base_yaw);
        (to_opw * r_target, to_opw * pv)
    };
    let c = pos - r.column(2) * p.c4;
    let size =
        1.0 + p.a1.abs() + p.a2.abs() + p.b.abs() + p.c1.abs() + p.c2 + p.c3.abs() + p.c4.abs();
    let k2 = p.a2 * p.a2 + p.c3 * p.c3;
    let k = k2.sqrt();
    let beta = p.a2.atan2(p.c3);

    let mut out = OpwSolutions::empty();
    let mut nx2 = c.x * c.x + c.y * c.y - p.b * p.b;
    if nx2 < 0.0 {
        if nx2 < -REACH_SLACK * size * size {
            return Ok(out);
        }
        nx2 = 0.0;
    }
    let nx = nx2.sqrt();
    let phi_c = c.y.atan2(c.x);
    for (si, shoulder) in [Shoulder::Front, Shoulder::Back].into_iter().enumerate() {
        let rr = if si == 0 { nx } else { -nx };
        let th1 = phi_c - p.b.atan2(rr);
        let rho = rr - p.a1;
        let h = c.z - p.c1;
        let mut dcos = (rho * rho + h * h - p.c2 * p.c2 - k2) / (2.0 * p.c2 * k);
        if dcos.abs() > 1.0 {
            if dcos.abs() > 1.0 + REACH_SLACK * size / p.c2.min(k) {
                continue;
            }
            dcos = dcos.signum();
        }
        let delta = dcos.acos();
        // sin and cos of ±delta without further trigonometry
        let sin_delta = (1.0 - dcos * dcos).max(0.0).sqrt();
        let psi = rho.atan2(h);
        // cos and sin of θ1 = atan2(C_y, C_x) − atan2(b, r) by composing the two unit vectors
        let den = (c.x * c.x + c.y * c.y).sqrt() * (rr * rr + p.b * p.b).sqrt();
        let (s1, c1) = if den > 0.0 {
            ((c.y * rr - c.x * p.b) / den, (c.x * rr + c.y * p.b) / den)
        } else {
            th1.sin_cos()
        };
        let s_len = rho.hypot(h);
        for (ei, elbow) in [Elbow::Up, Elbow::Down].into_iter().enumerate() {
            let dl = if ei == 0 { delta } else { -delta };
            let th3 = dl - beta;
            let (sd, cd) = if ei == 0 {
                (sin_delta, dcos)
            } else {
                (-sin_delta, dcos)
            };
            let (gx, gy) = (p.c2 + k * cd, k * sd);
            let th2 = psi - gy.atan2(gx);
            // cos and sin of θ23 = ψ − γ + δ − β as a product of unit complex numbers (cos, sin)
            let g = (gx * gx + gy * gy).sqrt();
            let (s23, c23) = if s_len > 0.0 && g > 0.0 {
                let z = cmul((h / s_len, rho / s_len), (gx / g, -gy / g));
                let z = cmul(z, (cd, sd));
                let z = cmul(z, (p.c3 / k, -p.a2 / k));
                (z.1, z.0)
            } else {
                (th2 + th3).sin_cos()
            };
            // M = (Rz(θ1) Ry(θ23))ᵀ R = Rz(θ4) Ry(θ5) Rz(θ6); rows of the transpose:
            let row0 = Vector3::new(c1 * c23, s1 * c23, -s23);
            let row1 = Vector3::new(-s1, c1, 0.0);
            let row2 = Vector3::new(c1 * s23, s1 * s23, c23);
            let m13 = row0.dot(&r.column(2));
            let m23 = row1.dot(&r.column(2));
            let m33 = row2.dot(&r.column(2));
            let m31 = row2.dot(&r.column(0));
            let m32 = row2.dot(&r.column(1));
            // plain sqrt: the entries are bounded by 1, hypot's overflow guard is not needed
            let sb = (m13 * m13 + m23 * m23).sqrt();
            let (th4, th5, th6) = if sb > WRIST_SINGULAR {
                (m23.atan2(m13), sb.atan2(m33), m32.atan2(-m31))
            } else {
                let m11 = row0.dot(&r.column(0));
                let m21 = row1.dot(&r.column(0));
                let th4 = -p.signs[3] * p.offsets[3];
                if m33 >= 0.0 {
                    (th4, 0.0, m21.atan2(m11) - th4)
                } else {
                    (th4, PI, th4 - (-m21).atan2(-m11))
                }
            };
            for (wi, wrist) in [Wrist::NoFlip, Wrist::Flip].into_iter().enumerate() {
                let theta = if wi == 0 {
                    [th1, th2, th3, th4, th5, th6]
                } else {
                    [th1, th2, th3, th4 + PI, -th5, th6 + PI]
                };
                let q = p.from_opw(&theta);
                out.push(OpwSolution {
                    q,
                    config: Configuration {
                        shoulder,
                        elbow,
                        wrist,
                    },
                    within_limits: p.within_limits(&q),
                });
            }
        }
    }
    Ok(out)
}

/// The one solution of the given configuration, or `None` if that branch does not reach the pose.
pub fn opw_inverse_with(
    params: &OpwParameters,
    pose: &Isometry3<f64>,
    config: Configuration,
) -> Result<Option<OpwSolution>, IkError> {
    Ok(opw_inverse(params, pose)?.get(config).copied())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A general arm: every offset, sign and rotation non-trivial.
    fn general() -> OpwParameters {
        OpwParameters::new(0.15, -0.11, 0.07, 0.5, 0.6, 0.55, 0.09)
            .with_offsets([0.1, -0.3, 1.2, 0.4, -0.2, 0.25])
            .with_signs([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])
            .with_tool_rotation(Rotation3::from_euler_angles(0.4, -1.0, 2.0))
    }

    #[test]
    fn wrap_stays_in_half_open_interval() {
        for x in [-10.0, -PI, -3.0, 0.0, 3.0, PI, 7.0, 100.0] {
            let w = wrap(x);
            assert!((-PI..PI).contains(&w), "{x} -> {w}");
            assert!(
                ((x - w) / (2.0 * PI)).fract().abs() < 1e-9
                    || ((x - w) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9
            );
        }
    }

    #[test]
    fn configuration_indices_are_a_bijection() {
        let mut seen = [false; 8];
        for (i, c) in Configuration::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
            seen[c.index()] = true;
        }
        assert!(seen.iter().all(|s| *s));
    }

    #[test]
    fn general_arm_round_trip() {
        let mut p = general();
        p.base_yaw = 0.7;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut total = 0;
        for _ in 0..2000 {
            let q: [f64; 6] = std::array::from_fn(|_| rng.random_range(-PI..PI));
            let pose = p.forward(&q);
            let sols = opw_inverse(&p, &pose).unwrap();
            total += sols.len();
            assert!(sols.len() == 4 || sols.len() == 8, "{}", sols.len());
            for s in &sols {
                let back = p.forward(&s.q);
                assert!((back.translation.vector - pose.translation.vector).norm() < 1e-12);
                assert!(back.rotation.angle_to(&pose.rotation) < 1e-11);
                assert_eq!(p.configuration(&s.q), s.config);
            }
            let own = sols.get(p.configuration(&q)).unwrap();
            for (i, qi) in q.iter().enumerate() {
                assert!(wrap(own.q[i] - qi).abs() < 1e-9, "joint {i}");
            }
        }
        assert!(total > 4 * 2000);
    }

    #[test]
    fn representation_follows_the_joint_range() {
        // axis 3 of the IRB 1100 spans −205°..+55°: a solution at −190° must not come back as +170°
        let p = OpwParameters::new(0.0, -0.010, 0.0, 0.327, 0.280, 0.300, 0.064)
            .with_offsets([0.0, 0.0, -PI / 2.0, 0.0, 0.0, 0.0])
            .with_limits(
                [-4.0, -2.0, -205f64.to_radians(), -4.0, -2.1, -7.0],
                [4.0, 2.0, 55f64.to_radians(), 4.0, 2.1, 7.0],
            );
        let q = [0.2, -0.3, -190f64.to_radians(), 0.3, 0.5, 6.5];
        let s = opw_inverse_with(&p, &p.forward(&q), p.configuration(&q))
            .unwrap()
            .unwrap();
        assert!((s.q[2] - q[2]).abs() < 1e-9, "{:?}", s.q);
        assert!(s.within_limits);
        // axis 6 spans ±400°: the solver returns the turn nearest 0, closest_equivalent restores 6.5 rad
        assert!((s.q[5] - (6.5 - 2.0 * PI)).abs() < 1e-9);
        let c = p.closest_equivalent(&s.q, &q).unwrap();
        assert!((c[5] - 6.5).abs() < 1e-9);
        // no equivalent within limits
        let mut tight = p.clone();
        tight.upper[0] = 0.1;
        tight.lower[0] = 0.0;
        assert!(tight.closest_equivalent(&s.q, &q).is_none());
    }

    #[test]
    fn validate_rejects_nonsense() {
        assert!(general().validate().is_ok());
        let mut p = general();
        p.a1 = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(IkError::InvalidParameter { name: "a1", .. })
        ));
        let mut p = general();
        p.c2 = -0.1;
        assert!(matches!(
            p.validate(),
            Err(IkError::InvalidParameter { name: "c2", .. })
        ));
        let mut p = general();
        p.a2 = 0.0;
        p.c3 = 0.0;
        assert!(matches!(
            p.validate(),
            Err(IkError::InvalidParameter { name: "c3", .. })
        ));
        let p = general().with_limits([1.0; 6], [0.0; 6]);
        assert!(p.validate().is_err());
    }
}
