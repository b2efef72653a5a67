//! Which inverse-kinematics solver turns task-space poses into joint vectors, and on which branch:
//! the solver kind, the configuration flags of the analytic solvers and the settings of the numeric
//! one (the `[robot]` keys `ik`, `configuration` and `[robot.numeric]` of a scenario file, whose
//! parsing lives in `tomp-pipeline`).

use serde::{Deserialize, Serialize};
use tomp_dynamics::ik;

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
    /// robot ([`crate::detect::find_seed`] at the first region's centre pose).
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
