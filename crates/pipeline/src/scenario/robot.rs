//! `[robot]` of a scenario file: the URDF path, the chain and the inverse-kinematics choice.

use serde::{Deserialize, Serialize};
use tomp_active::{ConfigSpec, ElbowSpec, IkSolver, NumericSpec, ShoulderSpec, WristSpec};

/// `[robot]`: which model (the URDF file's path), which inverse-kinematics solver and which branch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RobotFileToml")]
pub struct RobotFile {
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

/// `[robot]` as written in the file (configuration optional for the numeric solver).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFileToml {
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

impl TryFrom<RobotFileToml> for RobotFile {
    type Error = String;
    fn try_from(f: RobotFileToml) -> Result<Self, String> {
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
        Ok(RobotFile {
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
