//! Training from a dataset folder: the dataset and the robot it was generated for.

use crate::dataset::Dataset;
use crate::error::{Context, Result, bail};
use crate::{TrainReport, TrainSettings, train_with_progress};
use std::path::Path;
use tomp_planner::{RobotDescription, TrainedModel};

/// Opens a complete dataset folder and the robot it was generated for (its `robot.urdf`,
/// checked against the hash in `dataset.json`).
pub fn open_with_robot(dir: &Path) -> Result<(Dataset, RobotDescription)> {
    let ds =
        Dataset::open(dir, true).with_context(|| format!("opening dataset {}", dir.display()))?;
    let urdf_path = dir.join("robot.urdf");
    let urdf = std::fs::read_to_string(&urdf_path)
        .with_context(|| format!("reading {}", urdf_path.display()))?;
    if tomp_planner::file::sha256_hex(&urdf) != ds.meta.urdf_sha256 {
        bail!(
            "{}: does not match the URDF hash in dataset.json",
            urdf_path.display()
        );
    }
    let g = &ds.meta.generator;
    let com = g
        .get("payload_com_m")
        .and_then(|v| serde_json::from_value::<[f64; 3]>(v.clone()).ok())
        .unwrap_or([0.0; 3]);
    let robot = RobotDescription {
        urdf,
        base: g.get("base").and_then(|v| v.as_str()).map(String::from),
        tip: g.get("tip").and_then(|v| v.as_str()).map(String::from),
        payload_com: com,
    };
    Ok((ds, robot))
}

/// Trains from a dataset folder; returns the model and the report.
pub fn train_dataset(
    dir: &Path,
    settings: &TrainSettings,
    progress: &dyn crate::Progress,
) -> Result<(TrainedModel, TrainReport)> {
    let (ds, robot) = open_with_robot(dir)?;
    if ds.solved().count() == 0 {
        bail!("{}: no solved query to train on", dir.display());
    }
    let scenario = ds.meta.scenario.clone();
    train_with_progress(&ds, robot, &scenario, settings, progress)
}
