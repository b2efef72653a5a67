//! `tomp model info`: what a model file was trained for.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use tomp_planner::{ModelInfo, PlanError, Planner, TrainedModel};

/// The examples at the end of `--help` (parsed by the CLI's tests).
const MODEL_INFO_EXAMPLES: &str = "Examples:\n  tomp model info out/demo/model.tomp\n  tomp model info out/demo/model.tomp --json\n";

/// `tomp model info`.
#[derive(clap::Args, Debug)]
#[command(after_help = MODEL_INFO_EXAMPLES)]
pub struct ModelInfoArgs {
    /// Model file (written by `tomp train` or `tomp demo`).
    pub model: PathBuf,
    /// Print the description as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Loads a model file for planning: one message per error, naming the file once (a file error
/// names it already; any other gets it as context).
pub(crate) fn load_planner(path: &Path) -> Result<Planner> {
    match Planner::load(path) {
        Ok(p) => Ok(p),
        Err(e @ PlanError::File(_)) => Err(e.into()),
        Err(e) => Err(anyhow::Error::new(e).context(format!("{}", path.display()))),
    }
}

/// Runs `tomp model info`.
pub fn run_info(a: &ModelInfoArgs) -> Result<()> {
    let (header, model) = TrainedModel::load(&a.model)?;
    let info = ModelInfo::new(&header, &model).with_context(|| format!("{}", a.model.display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("model      {}", a.model.display());
    println!(
        "written by {} (format version {})",
        info.writer, info.format_version
    );
    println!(
        "robot      {} (URDF SHA-256 {})",
        info.robot_name, info.urdf_sha256
    );
    println!(
        "scenario   {}, {} training queries",
        info.scenario, info.training_queries
    );
    println!("joints     {}", info.joint_names.join(", "));
    println!(
        "durations  {:.4} .. {:.4} s; torque scale {}; control period {} s",
        info.duration_range.0, info.duration_range.1, info.torque_scale, info.dt
    );
    let comp = match info.components {
        Some(k) => format!("{k} principal components of the weights"),
        None => "uncompressed weights".into(),
    };
    println!(
        "sizes      DMP3 {} basis functions per joint, GP {} inducing points, {comp}",
        info.dmp_basis, info.inducing_points
    );
    println!("inputs     (rad for joints, kg for the payload)");
    println!(
        "  {:<12} {:>12} {:>12} {:>10} {:>13}",
        "input", "min", "max", "tolerance", "length scale"
    );
    for i in &info.inputs {
        let ls = match i.length_scale {
            Some(l) => format!("{l:.4}"),
            None => "constant".into(),
        };
        println!(
            "  {:<12} {:>12.6} {:>12.6} {:>10.1e} {:>13}",
            i.name, i.min, i.max, i.tolerance, ls
        );
    }
    let constants: Vec<&str> = info
        .inputs
        .iter()
        .filter(|i| i.constant)
        .map(|i| i.name.as_str())
        .collect();
    if !constants.is_empty() {
        println!(
            "constant inputs ({}) are left out of the GP; a query within their tolerance of the training value is planned by the model",
            constants.join(", ")
        );
    }
    Ok(())
}
