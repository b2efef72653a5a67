//! Scenario files (TOML): robot, task-space regions, selection kernel, payloads.
//!
//! The file is organised in sections so that other stages can add their own (`[generate]`, `[train]`,
//! ...): this module reads `name`, `description`, `[robot]`, `[[regions]]`, `[selection]` and
//! `[payloads]` and ignores every other top-level key. Inside its own sections unknown keys are errors
//! (typos should not pass silently).
//!
//! ```toml
//! name = "fixed"
//!
//! [robot]
//! urdf = "../robots/irb1100_4_058.urdf"   # relative to the scenario file
//! ik = "opw"                             # or "ur" (UR-shaped arms), "numeric" (any chain); default opw
//! configuration = { shoulder = "front", elbow = "up", wrist = "noflip" }
//! # with ik = "numeric" instead of a configuration (the section and both keys are optional):
//! # [robot.numeric]
//! # seed = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.8]   # rad, near the first box centre's solution;
//! #                                                # without it tomp finds one (see below)
//! # hold = ["joint3"]                              # held at the seed value (redundancy parameter)
//!
//! [[regions]]
//! name = "infeed"
//! centre = [0.0, -0.30, 0.42]            # m, base frame (or `corner = [...]`, the minimum corner)
//! size = [0.22, 0.22, 0.22]              # edge lengths, m
//! grid = [4, 4, 4]                       # grid points per axis (faces included)
//! orientation = { rpy_deg = [0.0, 180.0, 0.0] }   # tool z pointing down
//!
//! [selection]
//! length_scales = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
//! signal_variance = 1.0
//! noise_variance = 1e-4
//! count = 31                             # points chosen per region
//!
//! [payloads]
//! masses_kg = [0.0, 2.0, 4.0]
//! ```
//!
//! `[robot] base` and `tip` name the chain's links (default: the URDF's root and its unique leaf).
//! With `ik = "numeric"` and no `seed`, the seed is found from the robot itself
//! ([`crate::detect::find_seed`], the same search `tomp init` runs): the joint vector whose tool pose
//! is the first region's centre with its base orientation, solved by damped least squares from 24
//! starting points, the solution farthest from the joint limits and singularities; held joints stay
//! at the middle of their range. `tomp sample` and every other stage then use it as if it were
//! written in the file.

use crate::error::ActiveError;
use crate::select::{SelectionSettings, VarianceKind};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tomp_dynamics::ik;
use tomp_sgpr::ArdRbf;

/// A whole scenario file (the sections this crate knows).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Short name (used in output files).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The robot and its IK configuration.
    pub robot: RobotSpec,
    /// Task-space regions (boxes), one pool each.
    pub regions: Vec<RegionSpec>,
    /// Kernel and noise used by the selection.
    pub selection: SelectionConfig,
    /// Payload set of the scenario (used by the data generation, carried along here).
    #[serde(default)]
    pub payloads: PayloadSpec,
}

/// `[robot]`: which model, which inverse-kinematics solver and which branch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RobotSpecFile")]
pub struct RobotSpec {
    /// URDF path, relative to the scenario file's directory (or absolute).
    pub urdf: String,
    /// Chain base link: poses are given in its frame (default: the URDF's root link).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// Chain tip link (default: the model's default chain, `tool0` for the IRB 1100 fixture). Poses
    /// are poses of this frame in the base frame.
    #[serde(default)]
    pub tip: Option<String>,
    /// Inverse-kinematics solver (`ik = "opw" | "ur" | "numeric"`, default `opw`): a property of the
    /// robot's geometry, chosen in the scenario, never from the robot's name.
    #[serde(default)]
    pub ik: IkSolver,
    /// The one IK configuration used for every pose (assumption 3 of the paper). Required by the
    /// analytic solvers; the numeric solver has no branch flags (its branch is the one its `seed` lies
    /// on) and records the default `front, up, noflip` here when the file gives none.
    pub configuration: ConfigSpec,
    /// `[robot.numeric]`: settings of the numeric solver (always present with `ik = "numeric"`: the
    /// defaults when the file has no such section; refused with the analytic solvers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub numeric: Option<NumericSpec>,
    /// Make every region after the first continuous with the first: its joint vectors take the `2π`
    /// representation nearest to the first region's centre solution (the numeric solver starts there),
    /// instead of the one nearest the middle of each joint's range. Needed where joints span more than a
    /// turn and the boxes lie on opposite sides of the middle (a UR's ±2π axis 1 between boxes at
    /// ±y would otherwise swing 282 deg instead of 78 deg). Default false (earlier scenarios unchanged).
    #[serde(default)]
    pub continuous_regions: bool,
}

/// Which inverse-kinematics solver turns the task-space boxes into joint pools.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IkSolver {
    /// Analytic OPW: ortho-parallel 6R arms with a spherical wrist (ABB, KUKA, Fanuc, Stäubli; the
    /// default, so scenarios written before the choice existed keep their meaning).
    #[default]
    Opw,
    /// Analytic UR: 6R arms with axes 2-4 parallel and an offset wrist (Universal Robots and alike).
    Ur,
    /// Damped least squares for any chain (any joint count), continued over each box from `seed`.
    Numeric,
}

/// `[robot.numeric]`: the numeric solver's branch and redundancy choice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericSpec {
    /// Joint vector near the first region's centre pose, rad (one entry per joint): the solver starts
    /// there, and every further pose starts from the solution of the nearest pose already solved, so the
    /// whole task space stays on the seed's branch. Optional: without it the seed is found from the
    /// robot ([`crate::detect::find_seed`] at the first region's centre pose; see the module docs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<Vec<f64>>,
    /// Joints held at their `seed` value (URDF joint names; the middle of their range without a
    /// seed): the fixed redundancy parameter of a 7-joint arm (one name), or none for a 6-joint arm.
    #[serde(default)]
    pub hold: Vec<String>,
    /// Largest accepted tool position error, m (default 1e-9).
    #[serde(default = "default_numeric_tolerance")]
    pub position_tolerance: f64,
}

fn default_numeric_tolerance() -> f64 {
    1e-9
}

impl Default for NumericSpec {
    fn default() -> Self {
        Self {
            seed: None,
            hold: Vec::new(),
            position_tolerance: default_numeric_tolerance(),
        }
    }
}

/// `[robot]` as written in the file (configuration optional for the numeric solver).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotSpecFile {
    urdf: String,
    #[serde(default)]
    base: Option<String>,
    #[serde(default)]
    tip: Option<String>,
    #[serde(default)]
    ik: IkSolver,
    #[serde(default)]
    configuration: Option<ConfigSpec>,
    #[serde(default)]
    numeric: Option<NumericSpec>,
    #[serde(default)]
    continuous_regions: bool,
}

impl TryFrom<RobotSpecFile> for RobotSpec {
    type Error = String;
    fn try_from(f: RobotSpecFile) -> Result<Self, String> {
        let configuration = match (f.ik, f.configuration) {
            (IkSolver::Numeric, c) => c.unwrap_or(ConfigSpec {
                shoulder: ShoulderSpec::Front,
                elbow: ElbowSpec::Up,
                wrist: WristSpec::NoFlip,
            }),
            (_, Some(c)) => c,
            (ik, None) => {
                return Err(format!(
                    "[robot] configuration is required with ik = \"{}\"",
                    ik.as_str()
                ));
            }
        };
        let numeric = match (f.ik, f.numeric) {
            (IkSolver::Numeric, n) => Some(n.unwrap_or_default()),
            (IkSolver::Opw | IkSolver::Ur, Some(_)) => {
                return Err(format!(
                    "[robot.numeric] is only read with ik = \"numeric\", not \"{}\"",
                    f.ik.as_str()
                ));
            }
            (_, None) => None,
        };
        Ok(RobotSpec {
            urdf: f.urdf,
            base: f.base,
            tip: f.tip,
            ik: f.ik,
            configuration,
            numeric,
            continuous_regions: f.continuous_regions,
        })
    }
}

impl IkSolver {
    /// The name used in files.
    pub fn as_str(self) -> &'static str {
        match self {
            IkSolver::Opw => "opw",
            IkSolver::Ur => "ur",
            IkSolver::Numeric => "numeric",
        }
    }
}

/// Shoulder flag of [`ConfigSpec`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShoulderSpec {
    /// Wrist centre in front of axis 1.
    Front,
    /// Wrist centre behind axis 1.
    Back,
}

/// Elbow flag of [`ConfigSpec`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElbowSpec {
    /// Forearm bends forward (ABB's usual posture).
    Up,
    /// Forearm bends backward.
    Down,
}

/// Wrist flag of [`ConfigSpec`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WristSpec {
    /// Wrist bend `theta5 >= 0`.
    NoFlip,
    /// Wrist bend `theta5 < 0`.
    Flip,
}

/// IK configuration flags as written in the file (maps to [`tomp_dynamics::ik::Configuration`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigSpec {
    /// `front` or `back`.
    pub shoulder: ShoulderSpec,
    /// `up` or `down`.
    pub elbow: ElbowSpec,
    /// `noflip` or `flip`.
    pub wrist: WristSpec,
}

impl ConfigSpec {
    /// The IK crate's configuration value.
    pub fn to_ik(self) -> ik::Configuration {
        ik::Configuration {
            shoulder: match self.shoulder {
                ShoulderSpec::Front => ik::Shoulder::Front,
                ShoulderSpec::Back => ik::Shoulder::Back,
            },
            elbow: match self.elbow {
                ElbowSpec::Up => ik::Elbow::Up,
                ElbowSpec::Down => ik::Elbow::Down,
            },
            wrist: match self.wrist {
                WristSpec::NoFlip => ik::Wrist::NoFlip,
                WristSpec::Flip => ik::Wrist::Flip,
            },
        }
    }
}

/// How tilts about X and Y combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Combine {
    /// The base orientation, plus each X tilt alone, plus each Y tilt alone:
    /// `1 + |tilt_x| + |tilt_y|` orientations (default; with +-10 deg: 5).
    #[default]
    Separate,
    /// Every pair `(a, b)` from `{0} + tilt_x` times `{0} + tilt_y`: `(1 + |tilt_x|)(1 + |tilt_y|)`.
    Product,
}

/// Tool orientations of a region: a base orientation and optional tilts about the base frame's X and Y
/// axes (`R = R_y(b) R_x(a) R_0`, angles in degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationSpec {
    /// Base orientation as URDF roll-pitch-yaw (fixed axes X, Y, Z), deg (3 entries).
    /// `[0, 180, 0]` points the IRB 1100's `tool0` z axis straight down.
    pub rpy_deg: [f64; 3],
    /// Tilts about the base frame's X axis, deg (0 is implied and must not be listed).
    #[serde(default)]
    pub tilt_x_deg: Vec<f64>,
    /// Tilts about the base frame's Y axis, deg (0 is implied and must not be listed).
    #[serde(default)]
    pub tilt_y_deg: Vec<f64>,
    /// How X and Y tilts combine (default `separate`).
    #[serde(default)]
    pub combine: Combine,
}

impl OrientationSpec {
    /// The orientations, base first, in the order recorded in pools (index = `orientation` field).
    pub fn rotations(&self) -> Vec<Rotation3<f64>> {
        let d = std::f64::consts::PI / 180.0;
        let r0 = Rotation3::from_euler_angles(
            self.rpy_deg[0] * d,
            self.rpy_deg[1] * d,
            self.rpy_deg[2] * d,
        );
        let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a * d);
        let ry = |b: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), b * d);
        let mut out = vec![r0];
        match self.combine {
            Combine::Separate => {
                out.extend(self.tilt_x_deg.iter().map(|&a| rx(a) * r0));
                out.extend(self.tilt_y_deg.iter().map(|&b| ry(b) * r0));
            }
            Combine::Product => {
                let xs: Vec<f64> = std::iter::once(0.0)
                    .chain(self.tilt_x_deg.iter().copied())
                    .collect();
                let ys: Vec<f64> = std::iter::once(0.0)
                    .chain(self.tilt_y_deg.iter().copied())
                    .collect();
                out.clear();
                for &a in &xs {
                    for &b in &ys {
                        out.push(ry(b) * rx(a) * r0);
                    }
                }
            }
        }
        out
    }

    fn validate(&self, ctx: &str) -> Result<(), ActiveError> {
        let err = |reason: String| {
            Err(ActiveError::InvalidScenario {
                context: format!("{ctx}.orientation"),
                reason,
            })
        };
        if self.rpy_deg.iter().any(|x| !x.is_finite()) {
            return err(format!("rpy_deg {:?} is not finite", self.rpy_deg));
        }
        for (name, v) in [
            ("tilt_x_deg", &self.tilt_x_deg),
            ("tilt_y_deg", &self.tilt_y_deg),
        ] {
            for (i, a) in v.iter().enumerate() {
                if !(a.is_finite() && a.abs() < 90.0 && *a != 0.0) {
                    return err(format!(
                        "{name}[{i}] = {a}: tilts must be finite, non-zero (0 is implied) and below 90 deg"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `[[regions]]`: an axis-aligned box sampled on a grid, with a set of tool orientations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Region name (e.g. `infeed`).
    pub name: String,
    /// Box centre in the base frame, m (give this or `corner`).
    #[serde(default)]
    pub centre: Option<[f64; 3]>,
    /// Minimum corner of the box in the base frame, m (give this or `centre`).
    #[serde(default)]
    pub corner: Option<[f64; 3]>,
    /// Edge lengths along the base X, Y, Z axes, m (>= 0; 0 with a grid count of 1 gives a plane or line).
    pub size: [f64; 3],
    /// Grid points per axis, >= 1 (1 puts the point at the centre of that axis; otherwise the points
    /// span the box edge to edge).
    pub grid: [usize; 3],
    /// Tool orientations at every grid point.
    pub orientation: OrientationSpec,
}

/// One pose of a region's grid, before IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPose {
    /// Grid index per axis.
    pub grid: [usize; 3],
    /// Index into [`OrientationSpec::rotations`].
    pub orientation: usize,
    /// Tool pose in the base frame (m, rad).
    pub pose: Isometry3<f64>,
}

impl RegionSpec {
    /// Minimum corner of the box, m.
    pub fn min_corner(&self) -> [f64; 3] {
        match (self.corner, self.centre) {
            (Some(c), _) => c,
            (None, Some(c)) => std::array::from_fn(|i| c[i] - 0.5 * self.size[i]),
            (None, None) => [f64::NAN; 3],
        }
    }

    /// Box centre, m.
    pub fn centre_point(&self) -> [f64; 3] {
        let c = self.min_corner();
        std::array::from_fn(|i| c[i] + 0.5 * self.size[i])
    }

    /// The box centre with the base orientation (where the numeric solver starts a pool).
    pub fn centre_pose(&self) -> Isometry3<f64> {
        let c = self.centre_point();
        Isometry3::from_parts(
            Translation3::new(c[0], c[1], c[2]),
            UnitQuaternion::from_rotation_matrix(&self.orientation.rotations()[0]),
        )
    }

    /// Number of poses (grid points times orientations).
    pub fn pose_count(&self) -> usize {
        self.grid.iter().product::<usize>() * self.orientation.rotations().len()
    }

    /// Check the region (`ctx` names it in errors, e.g. `regions[0]`).
    pub fn validate(&self, ctx: &str) -> Result<(), ActiveError> {
        let err = |reason: String| {
            Err(ActiveError::InvalidScenario {
                context: ctx.to_string(),
                reason,
            })
        };
        match (self.centre, self.corner) {
            (Some(_), Some(_)) => return err("give either `centre` or `corner`, not both".into()),
            (None, None) => return err("give `centre` or `corner`".into()),
            (Some(p), None) | (None, Some(p)) => {
                if p.iter().any(|x| !x.is_finite()) {
                    return err(format!("box position {p:?} is not finite"));
                }
            }
        }
        for i in 0..3 {
            if !(self.size[i].is_finite() && self.size[i] >= 0.0) {
                return err(format!(
                    "size[{i}] = {} must be finite and >= 0",
                    self.size[i]
                ));
            }
            if self.grid[i] == 0 {
                return err(format!("grid[{i}] = 0: need at least one point per axis"));
            }
            if self.size[i] == 0.0 && self.grid[i] > 1 {
                return err(format!(
                    "grid[{i}] = {} points on an edge of length 0 would repeat poses",
                    self.grid[i]
                ));
            }
        }
        self.orientation.validate(ctx)
    }

    /// All grid poses: position-major (x slowest, then y, z), orientation fastest.
    pub fn poses(&self) -> Vec<GridPose> {
        let c = self.min_corner();
        let rots: Vec<UnitQuaternion<f64>> = self
            .orientation
            .rotations()
            .iter()
            .map(UnitQuaternion::from_rotation_matrix)
            .collect();
        let coord = |axis: usize, k: usize| {
            if self.grid[axis] == 1 {
                c[axis] + 0.5 * self.size[axis]
            } else {
                c[axis] + self.size[axis] * k as f64 / (self.grid[axis] - 1) as f64
            }
        };
        let mut out = Vec::with_capacity(self.pose_count());
        for ix in 0..self.grid[0] {
            for iy in 0..self.grid[1] {
                for iz in 0..self.grid[2] {
                    let t = Translation3::new(coord(0, ix), coord(1, iy), coord(2, iz));
                    for (o, r) in rots.iter().enumerate() {
                        out.push(GridPose {
                            grid: [ix, iy, iz],
                            orientation: o,
                            pose: Isometry3::from_parts(t, *r),
                        });
                    }
                }
            }
        }
        out
    }
}

/// `[selection]`: fixed kernel hyperparameters for the selection (joint space, rad).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionConfig {
    /// Kernel length scales per joint, rad (6 entries for a 6-axis arm), in the convention
    /// `k = s_f^2 exp(-sum (dq_i / l_i)^2)` (no factor 1/2).
    pub length_scales: Vec<f64>,
    /// Signal variance `s_f^2` (default 1).
    #[serde(default = "one")]
    pub signal_variance: f64,
    /// Noise variance `sigma_n^2` (default `1e-4`).
    #[serde(default = "default_noise")]
    pub noise_variance: f64,
    /// `latent` (eq. 12, default) or `observed`.
    #[serde(default)]
    pub variance: VarianceKind,
    /// Number of points to choose per region in this scenario (the paper's value: 31 in 4.1, 70 in
    /// 4.2; the CLI's `--count` overrides it). Required, >= 1.
    pub count: usize,
}

fn one() -> f64 {
    1.0
}
fn default_noise() -> f64 {
    1e-4
}

impl SelectionConfig {
    /// The selection settings (tie tolerance at its default).
    pub fn to_settings(&self) -> SelectionSettings {
        let mut s = SelectionSettings::new(ArdRbf::new(
            self.length_scales.clone(),
            self.signal_variance,
        ));
        s.noise_variance = self.noise_variance;
        s.variance = self.variance;
        s
    }
}

/// `[payloads]`: the payload set of the scenario (point masses at the tool frame origin unless
/// `com_m` says otherwise).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Payload masses, kg.
    #[serde(default)]
    pub masses_kg: Vec<f64>,
    /// Centre of mass in the tool frame, m (default: the tool frame origin).
    #[serde(default)]
    pub com_m: [f64; 3],
}

impl Scenario {
    /// Parse and validate a scenario from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ActiveError> {
        let s: Scenario =
            toml::from_str(text).map_err(|e| ActiveError::ScenarioParse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Check every section this crate owns.
    pub fn validate(&self) -> Result<(), ActiveError> {
        if self.regions.is_empty() {
            return Err(ActiveError::InvalidScenario {
                context: "regions".into(),
                reason: "no [[regions]] given".into(),
            });
        }
        for (i, r) in self.regions.iter().enumerate() {
            r.validate(&format!("regions[{i}] ({})", r.name))?;
            if self.regions[..i].iter().any(|o| o.name == r.name) {
                return Err(ActiveError::InvalidScenario {
                    context: format!("regions[{i}]"),
                    reason: format!("duplicate region name `{}`", r.name),
                });
            }
        }
        self.selection.to_settings().validate()?;
        if self.selection.count == 0 {
            return Err(ActiveError::InvalidScenario {
                context: "selection.count".into(),
                reason: "must be at least 1".into(),
            });
        }
        for (i, m) in self.payloads.masses_kg.iter().enumerate() {
            if !(m.is_finite() && *m >= 0.0) {
                return Err(ActiveError::InvalidScenario {
                    context: format!("payloads.masses_kg[{i}]"),
                    reason: format!("{m} must be finite and >= 0"),
                });
            }
        }
        if self.payloads.com_m.iter().any(|x| !x.is_finite()) {
            return Err(ActiveError::InvalidScenario {
                context: "payloads.com_m".into(),
                reason: "not finite".into(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "t"
[robot]
urdf = "r.urdf"
configuration = { shoulder = "front", elbow = "up", wrist = "noflip" }
[[regions]]
name = "a"
centre = [0.0, 0.3, 0.4]
size = [0.2, 0.2, 0.2]
grid = [3, 3, 2]
orientation = { rpy_deg = [0.0, 180.0, 0.0], tilt_x_deg = [10.0, -10.0], tilt_y_deg = [10.0, -10.0] }
[selection]
length_scales = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
count = 4
[generate]
anything = "belongs to another stage"
"#;

    #[test]
    fn parses_with_foreign_sections_and_counts_poses() {
        let s = Scenario::from_toml_str(BASE).unwrap();
        let r = &s.regions[0];
        assert_eq!(r.orientation.rotations().len(), 5);
        assert_eq!(r.pose_count(), 18 * 5);
        let poses = r.poses();
        assert_eq!(poses.len(), 90);
        // Faces included: first and last grid points on the box faces.
        let p0 = poses[0].pose.translation.vector;
        let pl = poses[89].pose.translation.vector;
        assert!((p0 - Vector3::new(-0.1, 0.2, 0.3)).norm() < 1e-15);
        assert!((pl - Vector3::new(0.1, 0.4, 0.5)).norm() < 1e-15);
        // Product of tilts: 3 x 3 orientations, each tool z within 10 deg * sqrt(2) of vertical.
        let mut o = r.orientation.clone();
        o.combine = Combine::Product;
        let rots = o.rotations();
        assert_eq!(rots.len(), 9);
        for rot in &rots {
            let z = rot * Vector3::z();
            assert!((-z.z).acos().to_degrees() < 14.2);
        }
        assert_eq!(s.selection.noise_variance, 1e-4);
        assert_eq!(s.selection.variance, VarianceKind::Latent);
    }

    #[test]
    fn a_numeric_robot_needs_no_seed_and_the_base_is_read() {
        let t = BASE.replace(
            "configuration = { shoulder = \"front\", elbow = \"up\", wrist = \"noflip\" }",
            "ik = \"numeric\"\nbase = \"world\"",
        );
        let s = Scenario::from_toml_str(&t).unwrap();
        assert_eq!(s.robot.base.as_deref(), Some("world"));
        let n = s.robot.numeric.unwrap();
        assert!(n.seed.is_none() && n.hold.is_empty());
        assert_eq!(n.position_tolerance, 1e-9);
        let empty = t.replace("base = \"world\"", "[robot.numeric]\nhold = [\"j3\"]");
        let n = Scenario::from_toml_str(&empty)
            .unwrap()
            .robot
            .numeric
            .unwrap();
        assert_eq!((n.seed, n.hold), (None, vec!["j3".to_string()]));
    }

    #[test]
    fn bad_scenarios_are_named() {
        let both = BASE.replace(
            "centre = [0.0, 0.3, 0.4]",
            "centre = [0.0, 0.3, 0.4]\ncorner = [0.0, 0.0, 0.0]",
        );
        assert!(matches!(
            Scenario::from_toml_str(&both),
            Err(ActiveError::InvalidScenario { context, .. }) if context.starts_with("regions[0]")
        ));
        let zero = BASE.replace("grid = [3, 3, 2]", "grid = [3, 0, 2]");
        assert!(matches!(
            Scenario::from_toml_str(&zero),
            Err(ActiveError::InvalidScenario { reason, .. }) if reason.contains("grid[1]")
        ));
        let typo = BASE.replace("urdf = \"r.urdf\"", "urdf = \"r.urdf\"\nconfigration = 1");
        assert!(matches!(
            Scenario::from_toml_str(&typo),
            Err(ActiveError::ScenarioParse(m)) if m.contains("configration")
        ));
        let tilt0 = BASE.replace("tilt_x_deg = [10.0, -10.0]", "tilt_x_deg = [0.0]");
        assert!(matches!(
            Scenario::from_toml_str(&tilt0),
            Err(ActiveError::InvalidScenario { context, .. }) if context.ends_with("orientation")
        ));
        let noise = BASE.replace(
            "length_scales = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]",
            "length_scales = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\nnoise_variance = -1.0",
        );
        assert!(matches!(
            Scenario::from_toml_str(&noise),
            Err(ActiveError::InvalidSettings {
                field: "noise_variance",
                ..
            })
        ));
        let dup = format!(
            "{BASE}\n[[regions]]\nname = \"a\"\ncorner = [0.0, 0.0, 0.0]\nsize = [0.1, 0.1, 0.1]\ngrid = [1, 1, 1]\norientation = {{ rpy_deg = [0.0, 0.0, 0.0] }}\n"
        );
        // The [[regions]] after [generate] is still a top-level array of tables.
        assert!(matches!(
            Scenario::from_toml_str(&dup),
            Err(ActiveError::InvalidScenario { reason, .. }) if reason.contains("duplicate")
        ));
    }
}
