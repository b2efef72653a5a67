//! Analytic inverse kinematics of Universal-Robots-shaped 6R arms (offset wrist, axes 2, 3, 4 parallel).
//!
//! # Geometry
//!
//! The UR family (UR3/5/10/16/20/30, e-Series and CB3) is described by six standard Denavit–Hartenberg
//! transforms `A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)` with the fixed twists
//! `α = (π/2, 0, 0, π/2, −π/2, 0)` and the six lengths `d1, a2, a3, d4, d5, d6` ([`UrParameters`]; the
//! other `a_i`, `d_i` are zero):
//! ```text
//! T(θ) = B · A1 A2 A3 A4 A5 A6 · E
//! ```
//! with `B` the DH frame 0 in the model's base frame and `E` the model's tool frame in DH frame 6. In
//! words: axis 2 meets axis 1 at right angles (height `d1`), axes 2, 3 and 4 are parallel (upper arm
//! `a2`, forearm `a3`, all sideways offsets along them summed in `d4`), axis 5 meets axis 4 at right
//! angles (`d5` further on) and axis 6 meets axis 5 at right angles; the flange is `d6` along axis 6.
//! There is no spherical wrist, so the OPW solution does not apply, but the parallel axes make the
//! problem decouple just as well.
//!
//! # Derivation (all vectors in DH frame 0; `(R, p)` = `B⁻¹ T E⁻¹`, columns `x6, y6, z6` of `R`)
//!
//! Write `c_i, s_i` for `cos θ_i, sin θ_i`. Frame 1 has `x1 = (c1, s1, 0)`, `y1 = (0, 0, 1)` and
//! `z1 = (s1, −c1, 0) =: n`, the common direction of axes 2, 3, 4. Every link from 2 to 4 moves in a
//! plane normal to `n`, so a point's `n`-component only collects the offsets along `n`:
//!
//! 1. **Axis 1.** The axis-5/axis-6 intersection `P5 = p − d6 z6` has `P5 · n = d4`, i.e.
//!    `ρ sin(θ1 − φ) = d4` with `ρ = |P5_xy|`, `φ = atan2(P5_y, P5_x)`. With
//!    `h = ±√(ρ² − d4²) = P5 · x1`, `c1 = (h P5_x − d4 P5_y)/ρ²`, `s1 = (h P5_y + d4 P5_x)/ρ²`.
//!    The sign of `h` is the **shoulder** flag (`Front`: `h ≥ 0`, the wrist centre lies ahead of axis 1
//!    along `x1`; `Back`: the arm reaches over its back). Unreachable when `ρ < |d4|`.
//! 2. **Axis 5.** `z6 = z5 = −s5 x4 + c5 n`, so `c5 = z6 · n` and `s5 = ±√(1 − c5²)`; the sign of `s5`
//!    is the **wrist** flag (`NoFlip`: `s5 ≥ 0`). Always solvable.
//! 3. **Axis 6.** In frame 6, `n = (s5 c6, −s5 s6, c5)`, so `θ6 = atan2(−n·y6 / s5, n·x6 / s5)`. At the
//!    wrist singularity `s5 = 0` (axis 6 parallel to axes 2–4) only `θ234 + θ6` is determined; the solver
//!    sets the model's `q6 = 0` and gives the rest to the arm.
//! 4. **Axes 2–4.** From `R4 = R6 Rz(θ6)ᵀ (Rz(θ5) Rx(−π/2))ᵀ`,
//!    `x4 = c5 c6 x6 − c5 s6 y6 − s5 z6` (valid at the singularity too), and `x4 = c234 x1 + s234 y1`
//!    gives `θ234 = θ2 + θ3 + θ4 = atan2(x4 · y1, x4 · x1)`. With `z4 = x4 × n`, axis 4 meets the arm
//!    plane at `O3 = P5 − d5 z4 − d4 n`; in frame 1, `X = O3 · x1`, `Y = O3 · y1 − d1` obey the planar
//!    two-link equations `X = a2 c2 + a3 c23`, `Y = a2 s2 + a3 s23`:
//!    ```text
//!    c3 = (X² + Y² − a2² − a3²) / (2 a2 a3),   s3 = ±√(1 − c3²)
//!    θ2 = atan2(Y, X) − atan2(a3 s3, a2 + a3 c3),   θ4 = θ234 − θ2 − θ3
//!    ```
//!    The sign of `−a2 a3 s3` is the **elbow** flag (`Up`: `≥ 0`; with the shoulder `Front` that puts the
//!    elbow above the line from axis 2 to axis 4). Unreachable when `|c3| > 1`.
//!
//! That gives up to 2 × 2 × 2 = 8 solutions, and each flag changes sign only on a singularity (shoulder:
//! `P5` on the cylinder of radius `|d4|` about axis 1; elbow: arm stretched or folded, `s3 = 0`; wrist:
//! `s5 = 0`), so one [`Configuration`] covers any task space that avoids them. As for OPW the flags of a
//! joint vector are [`UrParameters::configuration`], and `q = offsets + signs ⊙ θ` maps the DH angles to
//! the model's joints ([`UrParameters::from_model`] reads all of it from the model's zero pose and
//! verifies it against the model's forward kinematics).
//!
//! [`ur_inverse`] returns every branch that reaches the pose; [`ur_inverse_with`] returns the one branch
//! asked for, or a typed error ([`IkError::Unreachable`], [`IkError::Singular`]) that says which condition
//! failed and by how much. Neither allocates.
//!
//! The closed form is the standard one for this geometry (e.g. Hawkins 2013, "Analytic inverse kinematics
//! for the Universal Robots UR-5/UR-10 arms"); the derivation above is written for the conventions here.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::common::{AnalyticSolution, AnalyticSolutions, check_finite};
use super::joint_map::{
    angles_from_joints, closest_equivalent, joints_from_angles, validate_limits, validate_signs,
    within,
};
use super::{Configuration, Elbow, IkError, Shoulder, Wrist};

/// Below this `|sin θ5|` the wrist is treated as exactly singular (θ6 set from `q6 = 0`).
const WRIST_SINGULAR: f64 = 1e-12;
/// Round-off allowance, relative to the arm's size, for the reach tests.
const REACH_SLACK: f64 = 1e-12;
/// [`ur_inverse_with`] refuses a configuration this close to a singularity, where its flag is not
/// defined: `1 − |cos θ5| < tol` (wrist), `1 − |cos θ3| < tol` (elbow; both about `|sin| < 4.5e-5`, the
/// noise floor of a sine recovered from a cosine is `√ε ≈ 1.5e-8`), or `(ρ² − d4²) / size² < tol`
/// (shoulder).
pub const SINGULAR_TOLERANCE: f64 = 1e-9;

/// Geometry of a UR-shaped arm in DH form, plus the map to the model's joints, base and tool frames.
///
/// All lengths in m, angles in rad. `a2` and `a3` may have either sign (Universal Robots publish
/// `a2 = −0.425, a3 = −0.3922` for the UR5e; [`from_model`](Self::from_model) returns positive ones and
/// absorbs the difference in `offsets`).
#[derive(Debug, Clone, PartialEq)]
pub struct UrParameters {
    /// Height of axis 2 above the DH base origin, along axis 1, m.
    pub d1: f64,
    /// Upper arm: axis 2 to axis 3, m (non-zero).
    pub a2: f64,
    /// Forearm: axis 3 to axis 4, m (non-zero).
    pub a3: f64,
    /// Sum of the offsets along the parallel axes 2–4 (shoulder to wrist 1), m.
    pub d4: f64,
    /// Axis 4 to the axis-5/axis-6 intersection, along axis 5, m.
    pub d5: f64,
    /// Axis-5/axis-6 intersection to the flange (DH frame 6), along axis 6, m.
    pub d6: f64,
    /// Joint offsets `o` in `q = o + s θ`, rad (6 entries).
    pub offsets: [f64; 6],
    /// Joint signs `s` in `q = o + s θ`, each `+1.0` or `-1.0` (6 entries).
    pub signs: [f64; 6],
    /// DH frame 0 in the model's base frame.
    pub base: Isometry3<f64>,
    /// The model's tool frame in DH frame 6.
    pub tool: Isometry3<f64>,
    /// Lower joint limits of the model, rad (6 entries; `-inf` for none).
    pub lower: [f64; 6],
    /// Upper joint limits of the model, rad (6 entries; `+inf` for none).
    pub upper: [f64; 6],
}

/// `Rz(θ) Tz(d) Tx(a) Rx(α)` as rotation and translation.
#[inline]
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    let r = Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
    (r, Vector3::new(a * ct, a * st, d))
}

/// One branch: DH angles, plus the first singularity found within tolerance.
struct Branch {
    theta: [f64; 6],
    singular: Option<(&'static str, f64)>,
}

impl UrParameters {
    /// Parameters in the plain DH convention: zero offsets, `+1` signs, base and tool frames equal to DH
    /// frames 0 and 6, no joint limits. `UrParameters::new(0.1625, -0.425, -0.3922, 0.1333, 0.0997,
    /// 0.0996)` is the UR5e as Universal Robots publish it.
    pub fn new(d1: f64, a2: f64, a3: f64, d4: f64, d5: f64, d6: f64) -> Self {
        UrParameters {
            d1,
            a2,
            a3,
            d4,
            d5,
            d6,
            offsets: [0.0; 6],
            signs: [1.0; 6],
            base: Isometry3::identity(),
            tool: Isometry3::identity(),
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

    /// Sets the base (DH frame 0 in the model's base frame) and tool (model tool frame in DH frame 6).
    pub fn with_frames(mut self, base: Isometry3<f64>, tool: Isometry3<f64>) -> Self {
        self.base = base;
        self.tool = tool;
        self
    }

    /// Checks that every number is finite, `a2 ≠ 0`, `a3 ≠ 0`, the signs are `±1` and `lower ≤ upper`.
    pub fn validate(&self) -> Result<(), IkError> {
        for (name, value) in [
            ("d1", self.d1),
            ("a2", self.a2),
            ("a3", self.a3),
            ("d4", self.d4),
            ("d5", self.d5),
            ("d6", self.d6),
        ] {
            if !value.is_finite() {
                return Err(IkError::InvalidParameter {
                    name,
                    value,
                    reason: "not finite",
                });
            }
        }
        for (name, value) in [("a2", self.a2), ("a3", self.a3)] {
            if value == 0.0 {
                return Err(IkError::InvalidParameter {
                    name,
                    value,
                    reason: "must be non-zero (a link of zero length)",
                });
            }
        }
        check_finite("offsets", &self.offsets)?;
        validate_signs(&self.signs)?;
        for (name, iso) in [("base", &self.base), ("tool", &self.tool)] {
            if iso
                .translation
                .vector
                .iter()
                .chain(iso.rotation.coords.iter())
                .any(|x| !x.is_finite())
            {
                return Err(IkError::InvalidParameter {
                    name,
                    value: f64::NAN,
                    reason: "not finite",
                });
            }
        }
        validate_limits(&self.lower, &self.upper)
    }

    /// DH joint angles `θ = s (q − o)` of model joint positions `q`.
    #[inline]
    pub fn to_dh(&self, q: &[f64; 6]) -> [f64; 6] {
        angles_from_joints(q, &self.offsets, &self.signs)
    }

    /// Model joint positions `q = o + s θ` of DH angles, each as the representation nearest to the
    /// middle of its joint range.
    #[inline]
    pub fn from_dh(&self, theta: &[f64; 6]) -> [f64; 6] {
        joints_from_angles(theta, &self.offsets, &self.signs, &self.lower, &self.upper)
    }

    /// Whether `q` lies within the joint limits.
    pub fn within_limits(&self, q: &[f64; 6]) -> bool {
        within(q, &self.lower, &self.upper)
    }

    /// Tool pose in the model's base frame for model joint positions `q` (closed form: the DH product,
    /// for checks and for callers without a [`Model`]).
    pub fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        let th = self.to_dh(q);
        let links = [
            (self.d1, 0.0, FRAC_PI_2),
            (0.0, self.a2, 0.0),
            (0.0, self.a3, 0.0),
            (self.d4, 0.0, FRAC_PI_2),
            (self.d5, 0.0, -FRAC_PI_2),
            (self.d6, 0.0, 0.0),
        ];
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for (t, (d, a, alpha)) in th.iter().zip(links) {
            let (ri, pi) = dh(*t, d, a, alpha);
            p += r * pi;
            r *= ri;
        }
        let dh_pose = Isometry3::from_parts(
            Translation3::from(p),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        );
        self.base * dh_pose * self.tool
    }

    /// Configuration flags of model joint positions `q` (see the module docs: shoulder by the sign of
    /// `P5 · x1 = a2 c2 + a3 c23 + d5 s234`, elbow by the sign of `−a2 a3 s3`, wrist by the sign of `s5`).
    pub fn configuration(&self, q: &[f64; 6]) -> Configuration {
        let th = self.to_dh(q);
        let ahead = self.a2 * th[1].cos()
            + self.a3 * (th[1] + th[2]).cos()
            + self.d5 * (th[1] + th[2] + th[3]).sin();
        Configuration {
            shoulder: if ahead >= 0.0 {
                Shoulder::Front
            } else {
                Shoulder::Back
            },
            elbow: if -self.a2 * self.a3 * th[2].sin() >= 0.0 {
                Elbow::Up
            } else {
                Elbow::Down
            },
            wrist: if th[4].sin() >= 0.0 {
                Wrist::NoFlip
            } else {
                Wrist::Flip
            },
        }
    }

    /// Among the `2π`-equivalents of `q` (each joint separately), the one within the joint limits nearest
    /// to `reference`; `None` if some joint has no equivalent within its limits (UR joints span ±2π, so
    /// every solution has two representations; this keeps a pool continuous).
    pub fn closest_equivalent(&self, q: &[f64; 6], reference: &[f64; 6]) -> Option<[f64; 6]> {
        closest_equivalent(q, reference, &self.lower, &self.upper)
    }

    /// Target pose in DH frame 0 as (rotation matrix, position) of DH frame 6.
    fn to_dh_target(&self, pose: &Isometry3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
        let t = self.base.inverse() * pose * self.tool.inverse();
        (
            t.rotation.to_rotation_matrix().into_inner(),
            t.translation.vector,
        )
    }

    fn size(&self) -> f64 {
        1.0 + self.d1.abs()
            + self.a2.abs()
            + self.a3.abs()
            + self.d4.abs()
            + self.d5.abs()
            + self.d6.abs()
    }

    /// Step 1: axis 1 for a shoulder branch (`Unreachable` as an error).
    fn shoulder_stage(
        &self,
        p5: &Vector3<f64>,
        config: Configuration,
    ) -> Result<Shoulder1, IkError> {
        let size = self.size();
        let rho2 = p5.x * p5.x + p5.y * p5.y;
        let d4 = self.d4;
        let mut disc = rho2 - d4 * d4;
        if disc < 0.0 {
            if disc < -REACH_SLACK * size * size {
                return Err(IkError::Unreachable {
                    config,
                    what: "the wrist centre is closer to axis 1 than the offset |d4|",
                    value: rho2.sqrt(),
                    limit: d4.abs(),
                });
            }
            disc = 0.0;
        }
        let singular = (disc < SINGULAR_TOLERANCE * size * size).then_some((
            "shoulder: the wrist centre is on the cylinder of radius |d4| about axis 1",
            disc / (size * size),
        ));
        let h0 = disc.sqrt();
        let h = match config.shoulder {
            Shoulder::Front => h0,
            Shoulder::Back => -h0,
        };
        let (c1, s1) = if rho2 > f64::MIN_POSITIVE {
            let c = (h * p5.x - d4 * p5.y) / rho2;
            let s = (h * p5.y + d4 * p5.x) / rho2;
            // renormalise against round-off
            let k = c.hypot(s);
            (c / k, s / k)
        } else {
            // wrist centre on axis 1 (possible only with d4 = 0): θ1 is free, keep the model's q1 = 0
            let t = -self.signs[0] * self.offsets[0];
            (t.cos(), t.sin())
        };
        Ok(Shoulder1 { c1, s1, singular })
    }

    /// Steps 2-4 up to the planar problem: axes 5 and 6, `θ234` and the point `(X, Y)` of axis 4.
    fn wrist_stage(
        &self,
        r: &Matrix3<f64>,
        p5: &Vector3<f64>,
        sh: &Shoulder1,
        wrist: Wrist,
    ) -> Wrist56 {
        let (x6, y6, z6) = (r.column(0), r.column(1), r.column(2));
        let (c1, s1) = (sh.c1, sh.s1);
        let x1 = Vector3::new(c1, s1, 0.0);
        let n = Vector3::new(s1, -c1, 0.0);
        let c5 = z6.dot(&n).clamp(-1.0, 1.0);
        let s5_abs = (1.0 - c5 * c5).max(0.0).sqrt();
        let s5 = match wrist {
            Wrist::NoFlip => s5_abs,
            Wrist::Flip => -s5_abs,
        };
        let singular = (1.0 - c5.abs() < SINGULAR_TOLERANCE).then_some((
            "wrist: axis 6 is parallel to axes 2-4 (sin θ5 = 0)",
            1.0 - c5.abs(),
        ));
        let (nx, ny) = (n.dot(&x6), n.dot(&y6));
        let (c6, s6) = if s5_abs > WRIST_SINGULAR {
            let k = nx.hypot(ny) * s5.signum();
            (nx / k, -ny / k)
        } else {
            let t = -self.signs[5] * self.offsets[5];
            (t.cos(), t.sin())
        };
        let x4 = x6 * (c5 * c6) - y6 * (c5 * s6) - z6 * s5;
        let th234 = x4.z.atan2(x4.dot(&x1));
        let z4 = x4.cross(&n);
        let o3 = p5 - z4 * self.d5 - n * self.d4;
        Wrist56 {
            th5: s5.atan2(c5),
            th6: s6.atan2(c6),
            th234,
            x: o3.dot(&x1),
            y: o3.z - self.d1,
            singular,
        }
    }

    /// Step 4: the planar two-link problem for one elbow branch (`Unreachable` as an error).
    fn elbow_stage(
        &self,
        sh: &Shoulder1,
        wr: &Wrist56,
        config: Configuration,
    ) -> Result<Branch, IkError> {
        let size = self.size();
        let (a2, a3) = (self.a2, self.a3);
        let (xx, yy) = (wr.x, wr.y);
        let mut c3 = (xx * xx + yy * yy - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
        if c3.abs() > 1.0 {
            if c3.abs() > 1.0 + REACH_SLACK * size * size / (a2 * a3).abs() {
                return Err(IkError::Unreachable {
                    config,
                    what: "the wrist is out of the arm's reach (|cos θ3| > 1)",
                    value: c3,
                    limit: 1.0,
                });
            }
            c3 = c3.signum();
        }
        let s3_abs = (1.0 - c3 * c3).max(0.0).sqrt();
        let up_sign = -(a2 * a3).signum();
        let s3 = match config.elbow {
            Elbow::Up => up_sign * s3_abs,
            Elbow::Down => -up_sign * s3_abs,
        };
        let elbow_singular = (1.0 - c3.abs() < SINGULAR_TOLERANCE).then_some((
            "elbow: the arm is stretched or folded (sin θ3 = 0)",
            1.0 - c3.abs(),
        ));
        let th3 = s3.atan2(c3);
        let th2 = yy.atan2(xx) - (a3 * s3).atan2(a2 + a3 * c3);
        let th4 = wr.th234 - th2 - th3;
        Ok(Branch {
            theta: [sh.s1.atan2(sh.c1), th2, th3, th4, wr.th5, wr.th6],
            singular: sh.singular.or(wr.singular).or(elbow_singular),
        })
    }
}

/// Step 1's result for one shoulder branch.
struct Shoulder1 {
    c1: f64,
    s1: f64,
    singular: Option<(&'static str, f64)>,
}

/// Steps 2-4's shared part for one shoulder and wrist branch.
struct Wrist56 {
    th5: f64,
    th6: f64,
    th234: f64,
    x: f64,
    y: f64,
    singular: Option<(&'static str, f64)>,
}

fn check_target(pose: &Isometry3<f64>) -> Result<(), IkError> {
    let pv = pose.translation.vector;
    let qv = pose.rotation.coords;
    if pv.iter().chain(qv.iter()).any(|x| !x.is_finite()) {
        return Err(IkError::NonFiniteTarget);
    }
    Ok(())
}

/// All inverse-kinematics solutions (up to eight) for a tool pose given in the model's base frame.
///
/// Unreachable branches are left out (an empty set when the pose is out of reach). Errors only for
/// invalid parameters or a non-finite pose. At a wrist singularity (`|sin θ5| < 1e-12`) the solver sets
/// the model's `q6 = 0`. No allocation.
pub fn ur_inverse(
    params: &UrParameters,
    pose: &Isometry3<f64>,
) -> Result<AnalyticSolutions, IkError> {
    params.validate()?;
    check_target(pose)?;
    let (r, p) = params.to_dh_target(pose);
    let p5 = p - r.column(2) * params.d6;
    let mut found: [Option<AnalyticSolution>; 8] = [None; 8];
    for shoulder in [Shoulder::Front, Shoulder::Back] {
        let probe = Configuration {
            shoulder,
            elbow: Elbow::Up,
            wrist: Wrist::NoFlip,
        };
        let sh = match params.shoulder_stage(&p5, probe) {
            Ok(sh) => sh,
            Err(IkError::Unreachable { .. }) => continue,
            Err(e) => return Err(e),
        };
        for wrist in [Wrist::NoFlip, Wrist::Flip] {
            let wr = params.wrist_stage(&r, &p5, &sh, wrist);
            for elbow in [Elbow::Up, Elbow::Down] {
                let config = Configuration {
                    shoulder,
                    elbow,
                    wrist,
                };
                match params.elbow_stage(&sh, &wr, config) {
                    Ok(b) => {
                        let q = params.from_dh(&b.theta);
                        found[config.index()] = Some(AnalyticSolution {
                            q,
                            config,
                            within_limits: params.within_limits(&q),
                        });
                    }
                    Err(IkError::Unreachable { .. }) => {}
                    Err(e) => return Err(e),
                }
            }
        }
    }
    let mut out = AnalyticSolutions::empty();
    for s in found.into_iter().flatten() {
        out.push(s);
    }
    Ok(out)
}

/// The solution of one configuration. Errors: [`IkError::Unreachable`] when the branch does not reach
/// the pose (which condition, by how much), [`IkError::Singular`] when the pose is within
/// [`SINGULAR_TOLERANCE`] of a singularity where the configuration is not defined, and the input errors
/// of [`ur_inverse`]. No allocation.
pub fn ur_inverse_with(
    params: &UrParameters,
    pose: &Isometry3<f64>,
    config: Configuration,
) -> Result<AnalyticSolution, IkError> {
    params.validate()?;
    check_target(pose)?;
    let (r, p) = params.to_dh_target(pose);
    let p5 = p - r.column(2) * params.d6;
    let sh = params.shoulder_stage(&p5, config)?;
    let wr = params.wrist_stage(&r, &p5, &sh, config.wrist);
    let b = params.elbow_stage(&sh, &wr, config)?;
    if let Some((what, value)) = b.singular {
        return Err(IkError::Singular {
            config,
            what,
            value,
            tolerance: SINGULAR_TOLERANCE,
        });
    }
    let q = params.from_dh(&b.theta);
    Ok(AnalyticSolution {
        q,
        config,
        within_limits: params.within_limits(&q),
    })
}

#[cfg(test)]
mod tests {
    use super::super::common::wrap;
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    /// The UR5e as published, with every offset, sign and frame made non-trivial.
    fn general() -> UrParameters {
        UrParameters::new(0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996)
            .with_offsets([0.1, -0.3, 1.2, 0.4, -0.2, 0.25])
            .with_signs([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])
            .with_frames(
                Isometry3::from_parts(
                    Translation3::new(0.1, -0.2, 0.3),
                    UnitQuaternion::from_euler_angles(0.2, -0.1, 0.7),
                ),
                Isometry3::from_parts(
                    Translation3::new(0.01, 0.02, 0.05),
                    UnitQuaternion::from_euler_angles(0.4, -1.0, 2.0),
                ),
            )
    }

    #[test]
    fn dh_product_matches_the_published_zero_pose() {
        // UR5e at θ = 0: stretched along −x, flange at x = a2 + a3, y = −(d4 + d6), z = d1 − d5
        let p = UrParameters::new(0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996);
        let t = p.forward(&[0.0; 6]).translation.vector;
        let want = Vector3::new(-0.425 - 0.3922, -(0.1333 + 0.0996), 0.1625 - 0.0997);
        assert!((t - want).norm() < 1e-15, "{t:?}");
    }

    #[test]
    fn general_arm_round_trip() {
        let p = general();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut counts = [0usize; 9];
        for _ in 0..2000 {
            let q: [f64; 6] = std::array::from_fn(|_| rng.random_range(-PI..PI));
            let pose = p.forward(&q);
            let sols = ur_inverse(&p, &pose).unwrap();
            // each (shoulder, wrist) pair reaches with both elbows or with neither
            counts[sols.len()] += 1;
            for s in &sols {
                let back = p.forward(&s.q);
                assert!((back.translation.vector - pose.translation.vector).norm() < 1e-12);
                assert!(back.rotation.angle_to(&pose.rotation) < 1e-11);
                assert_eq!(p.configuration(&s.q), s.config);
            }
            let own = sols.get(p.configuration(&q)).unwrap();
            for (i, qi) in q.iter().enumerate() {
                assert!(wrap(own.q[i] - qi).abs() < 1e-8, "joint {i}");
            }
        }
        assert_eq!(
            counts[0] + counts[1] + counts[3] + counts[5] + counts[7],
            0,
            "{counts:?}"
        );
        assert!(counts[8] > 1000, "{counts:?}");
    }

    #[test]
    fn validate_rejects_nonsense() {
        assert!(general().validate().is_ok());
        let mut p = general();
        p.a3 = 0.0;
        assert!(matches!(
            p.validate(),
            Err(IkError::InvalidParameter { name: "a3", .. })
        ));
        let mut p = general();
        p.d5 = f64::INFINITY;
        assert!(matches!(
            p.validate(),
            Err(IkError::InvalidParameter { name: "d5", .. })
        ));
        assert!(
            general()
                .with_limits([1.0; 6], [0.0; 6])
                .validate()
                .is_err()
        );
        assert!(
            general()
                .with_signs([1.0, 1.0, 0.0, 1.0, 1.0, 1.0])
                .validate()
                .is_err()
        );
    }
}
