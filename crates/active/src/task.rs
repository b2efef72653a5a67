//! What pools are built from: the name, the inverse-kinematics choice, the task-space regions and
//! the selection kernel. A scenario file (`tomp-pipeline`) converts into a [`PoolTask`]; the pool
//! builders take anything that does.

use crate::error::ActiveError;
use crate::ik_choice::{ConfigSpec, IkSolver, NumericSpec};
use crate::region::RegionSpec;
use crate::select::{SelectionSettings, VarianceKind};
use serde::{Deserialize, Serialize};
use tomp_sgpr::ArdRbf;

/// Everything the pool builders read: which inverse kinematics, which regions, which kernel.
#[derive(Clone, Debug, PartialEq)]
pub struct PoolTask {
    /// Short name (recorded in `pools.json`).
    pub name: String,
    /// Inverse-kinematics solver.
    pub ik: IkSolver,
    /// The one IK configuration used for every pose (assumption 3 of the paper; analytic solvers).
    pub configuration: ConfigSpec,
    /// Settings of the numeric solver (required with [`IkSolver::Numeric`]).
    pub numeric: Option<NumericSpec>,
    /// Make every region after the first continuous with the first: its joint vectors take the `2π`
    /// representation nearest to the first region's centre solution.
    pub continuous_regions: bool,
    /// Task-space regions (boxes), one pool each.
    pub regions: Vec<RegionSpec>,
    /// Kernel and noise used by the selection.
    pub selection: SelectionConfig,
}

impl From<&PoolTask> for PoolTask {
    fn from(t: &PoolTask) -> Self {
        t.clone()
    }
}

impl PoolTask {
    /// Check the regions (at least one, each valid, distinct names) and the selection section.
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
        Ok(())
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
