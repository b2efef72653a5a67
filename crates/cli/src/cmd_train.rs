//! `tomp train`.

use crate::progress::Reporter;
use anyhow::{Context, Result};
use std::path::PathBuf;
use tomp_pipeline::{
    CompressionMetric, HyperparameterChoice, OutputCompression, TargetLimits, TrainReport,
    TrainSettings, train_dataset,
};

/// `--compression-metric`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MetricArg {
    /// The standardised weights.
    Weights,
    /// Each joint's decoded acceleration.
    Acceleration,
}

impl From<MetricArg> for CompressionMetric {
    fn from(m: MetricArg) -> Self {
        match m {
            MetricArg::Weights => CompressionMetric::Weights,
            MetricArg::Acceleration => CompressionMetric::Acceleration,
        }
    }
}

/// The examples at the end of `--help` (parsed by the CLI's tests).
const TRAIN_EXAMPLES: &str = "Examples:\n  tomp train --dataset out/demo/dataset --out model.tomp --inducing 675\n  tomp train --dataset data/fixed --out fixed.tomp --basis 40 --inducing 4250 --components 100 --correct-targets 1.0\n";

/// `tomp train`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = TRAIN_EXAMPLES)]
pub struct TrainArgs {
    /// Dataset folder written by `tomp generate` (or `tomp merge`).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output model file.
    #[arg(long)]
    pub out: PathBuf,
    /// Inducing points m (default 8500, capped at the number of solved queries).
    #[arg(long, default_value_t = 8500)]
    pub inducing: usize,
    /// DMP³ basis functions per joint (default: tomp-dmp3's, 30). More represent sharper
    /// accelerations (a ground truth on a finer transcription) at the cost of more GP outputs.
    #[arg(long)]
    pub basis: Option<usize>,
    /// Random records used to fit the hyperparameters.
    #[arg(long, default_value_t = 2000)]
    pub hyper_subset: usize,
    /// Inducing points of the hyperparameter objective (= the subset: the bound is then exact on
    /// it; with 300 the fit explained the residual as noise, 0.036 against 0.0087 of the output
    /// variance on the 4.1 data, and the model over-smoothed).
    #[arg(long, default_value_t = 2000)]
    pub hyper_inducing: usize,
    /// L-BFGS iterations of the hyperparameter fit.
    #[arg(long, default_value_t = 50)]
    pub hyper_iterations: u64,
    /// Seed of the random choices.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Keep the GP variance factors (m^2 doubles) for variance-based novelty.
    #[arg(long)]
    pub keep_variance: bool,
    /// RMS reconstruction error (in weight standard deviations) allowed when the DMP weights
    /// are compressed to their principal components before the GP fit; 0 keeps them all.
    #[arg(long, default_value_t = 3e-3)]
    pub compression_tolerance: f64,
    /// At most this many principal components (each is one GP output: the weight stream of a
    /// plan, about a third of its time, is proportional to their number). On the 4.1 fine ground
    /// truth with M = 40, 100 of the 175 the tolerance keeps plan as well (EXPERIMENTS.md).
    #[arg(long, value_name = "K")]
    pub components: Option<usize>,
    /// Fit the GP on all DMP weights (no principal-component compression).
    #[arg(long)]
    pub no_compression: bool,
    /// What the principal components are measured in: the standardised weights, or the decoded
    /// acceleration of each joint (keeps what the torque depends on; on the UR5e cell with 100
    /// components 1.75 % mean sub-optimality against 2.03 %, EXPERIMENTS.md).
    #[arg(long, value_enum, default_value_t = MetricArg::Weights)]
    pub compression_metric: MetricArg,
    /// Bring every encoded training motion within the joint and speed limits and toward this
    /// peak torque utilisation (1: the URDF's effort limits) at its own duration, by the
    /// planner's corrections, before the final GP fit (the encodings overshoot the limits the
    /// optimal motions ride; see EXPERIMENTS.md). Off when not given.
    #[arg(long, value_name = "GOAL")]
    pub correct_targets: Option<f64>,
    /// Torque corrections per training motion at most, with `--correct-targets`.
    #[arg(long, default_value_t = 4)]
    pub target_passes: usize,
    /// Tolerance of every joint input's training range (rad): a start or goal joint this far
    /// outside the range the model saw is still planned by it, and a joint whose training range
    /// is at most this wide (held still by the cell) is left out of the GP's input and checked
    /// against its training value with this tolerance.
    #[arg(long, value_name = "RAD", default_value_t = 1e-3)]
    pub joint_tolerance: f64,
    /// The same for the payload mass (kg).
    #[arg(long, value_name = "KG", default_value_t = 0.01)]
    pub payload_tolerance: f64,
    /// No progress bar or progress lines.
    #[arg(long)]
    pub quiet: bool,
}

impl TrainArgs {
    /// Training settings from the flags.
    pub fn settings(&self) -> TrainSettings {
        let mut s = TrainSettings {
            num_inducing: self.inducing,
            seed: self.seed,
            keep_variance: self.keep_variance,
            compression: if self.no_compression {
                OutputCompression::None
            } else {
                OutputCompression::Pca {
                    tolerance: self.compression_tolerance,
                    max_components: self.components,
                }
            },
            compression_metric: self.compression_metric.into(),
            targets: match self.correct_targets {
                Some(goal) => TargetLimits::Correct {
                    goal,
                    passes: self.target_passes,
                },
                None => TargetLimits::Off,
            },
            input_tolerance: tomp_pipeline::InputTolerance {
                joint: self.joint_tolerance,
                payload: self.payload_tolerance,
            },
            ..TrainSettings::default()
        };
        if let Some(m) = self.basis {
            s.dmp.n_basis = m;
        }
        if let HyperparameterChoice::Optimize {
            subset,
            num_inducing,
            iterations,
            seed,
            ..
        } = &mut s.hyper
        {
            *subset = self.hyper_subset;
            *num_inducing = self.hyper_inducing.min(self.hyper_subset);
            *iterations = self.hyper_iterations;
            *seed = self.seed;
        }
        s
    }
}

/// Prints the training report.
pub fn print_report(r: &TrainReport) {
    eprintln!(
        "trained on n = {} queries ({} failed solves skipped), m = {} inducing points",
        r.n, r.failed_records_skipped, r.m
    );
    eprintln!(
        "DMP3 encoding error (median / p95 / max over trajectories): position {:.2e} / {:.2e} / {:.2e} rad, \
         acceleration {:.1} / {:.1} / {:.1} % of peak, end position {:.1e} / {:.1e} / {:.1e} rad",
        r.position_error.median,
        r.position_error.p95,
        r.position_error.max,
        100.0 * r.relative_acceleration_error.median,
        100.0 * r.relative_acceleration_error.p95,
        100.0 * r.relative_acceleration_error.max,
        r.end_position_error.median,
        r.end_position_error.p95,
        r.end_position_error.max
    );
    eprintln!(
        "weights: max |w| per trajectory median {:.3e}, p95 {:.3e}, max {:.3e}",
        r.weight_magnitude.median, r.weight_magnitude.p95, r.weight_magnitude.max
    );
    if let Some(c) = &r.compression {
        eprintln!(
            "weight compression: k = {} of {} principal components (tolerance {:.1e}, in the {:?} metric), explained variance {:.8}, \
             training reconstruction RMS {:.2e} / max {:.2e} weight std, max weight error {:.2e}",
            c.components,
            c.outputs,
            c.tolerance,
            c.metric,
            c.explained_variance,
            c.rms_error,
            c.max_error,
            c.max_weight_error
        );
    }
    if let Some(t) = &r.targets {
        eprintln!(
            "targets toward {:.3} torque: {} corrected, {} failed; over before {} / after {}; \
             peak torque median / p95 / max {:.3} / {:.3} / {:.3} -> {:.3} / {:.3} / {:.3}, \
             speed {:.4} / {:.4} / {:.4} -> {:.4} / {:.4} / {:.4} ({:.1} s)",
            t.goal,
            t.corrected,
            t.failed,
            t.over_before,
            t.over_after,
            t.torque_before.median,
            t.torque_before.p95,
            t.torque_before.max,
            t.torque_after.median,
            t.torque_after.p95,
            t.torque_after.max,
            t.speed_before.median,
            t.speed_before.p95,
            t.speed_before.max,
            t.speed_after.median,
            t.speed_after.p95,
            t.speed_after.max,
            t.seconds
        );
    }
    if !r.fixed_inputs.is_empty() {
        let dof = (r.hyperparameters.dim() - 1) / 2;
        let names: Vec<String> = r
            .fixed_inputs
            .iter()
            .map(|&k| tomp_planner::input_name(k, dof))
            .collect();
        eprintln!(
            "constant inputs, left out of the GP and checked against their training value: {}",
            names.join(", ")
        );
    }
    eprintln!(
        "GP length scales (input standard deviations): {}",
        r.hyperparameters
            .kernel
            .length_scales
            .iter()
            .enumerate()
            .filter(|(k, _)| !r.fixed_inputs.contains(k))
            .map(|(_, l)| format!("{l:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    eprintln!(
        "time: encode {:.1} s, hyperparameters {:.1} s, GP fit {:.1} s (jitter {:.1e})",
        r.encode_seconds, r.hyper_seconds, r.fit_seconds, r.jitter_used
    );
}

/// Runs `tomp train`.
pub fn run(a: &TrainArgs) -> Result<()> {
    let (model, report) = train_dataset(&a.dataset, &a.settings(), &Reporter::new(a.quiet))?;
    print_report(&report);
    model
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    let rp = a.out.with_extension("report.json");
    std::fs::write(&rp, serde_json::to_string_pretty(&report)?)?;
    eprintln!("wrote {} and {}", a.out.display(), rp.display());
    Ok(())
}
