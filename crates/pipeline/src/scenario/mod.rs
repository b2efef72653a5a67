//! Scenario files (TOML): robot, task-space regions, selection kernel, payloads, and the pipeline's
//! own sections; loading a scenario with its robot and pools, and solving its queries.
//!
//! The file is organised in sections so that other stages can add their own (`[generate]`, `[train]`,
//! ...): [`Scenario`] reads `name`, `description`, `[robot]`, `[[regions]]`, `[selection]` and
//! `[payloads]` and ignores every other top-level key ([`PipelineFile`] reads `[generate]`,
//! `[train]` and `[eval]`). Inside its own sections unknown keys are errors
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
//! ([`tomp_active::detect::find_seed`], the same search `tomp init` runs): the joint vector whose tool pose
//! is the first region's centre with its base orientation, solved by damped least squares from 24
//! starting points, the solution farthest from the joint limits and singularities; held joints stay
//! at the middle of their range. `tomp sample` and every other stage then use it as if it were
//! written in the file.

mod generate;
mod load;
mod robot;
mod solve;

pub use generate::{GenerateConfig, OptimalPreset, PipelineFile};
pub use load::{Loaded, load};
pub use robot::RobotFile;
pub use solve::{backed_off_limits, solve_record};

use serde::{Deserialize, Serialize};
use tomp_active::{ActiveError, PoolTask, RegionSpec, SelectionConfig};

/// A whole scenario file (the sections the pool building reads).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Short name (used in output files).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The robot and its IK configuration.
    pub robot: RobotFile,
    /// Task-space regions (boxes), one pool each.
    pub regions: Vec<RegionSpec>,
    /// Kernel and noise used by the selection.
    pub selection: SelectionConfig,
    /// Payload set of the scenario (used by the data generation, carried along here).
    #[serde(default)]
    pub payloads: PayloadSpec,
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

    /// Check every section [`Scenario`] reads (regions and selection as the pool building
    /// checks them, then the payloads).
    pub fn validate(&self) -> Result<(), ActiveError> {
        PoolTask::from(self).validate()?;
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

impl From<&Scenario> for PoolTask {
    fn from(s: &Scenario) -> Self {
        PoolTask {
            name: s.name.clone(),
            ik: s.robot.ik,
            configuration: s.robot.configuration,
            numeric: s.robot.numeric.clone(),
            continuous_regions: s.robot.continuous_regions,
            regions: s.regions.clone(),
            selection: s.selection.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use tomp_active::{Combine, VarianceKind};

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
