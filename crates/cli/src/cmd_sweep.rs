//! `tomp sweep`: active learning against full enumeration (the paper's Fig. 2); the sweep itself
//! is `tomp_pipeline::sweep`, this prints its table.

use crate::progress::Reporter;
use anyhow::Result;
use std::path::PathBuf;
use tomp_pipeline::scenario;
use tomp_pipeline::sweep::{SweepConfig, sweep};

/// The examples at the end of `--help` (parsed by the CLI's tests).
const SWEEP_EXAMPLES: &str = "Examples:\n  tomp sweep --scenario fixtures/scenarios/fixed.toml --dataset data/fixed --reference ref.json --out sweep.json --counts 8,16,31\n";

/// `tomp sweep`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = SWEEP_EXAMPLES)]
pub struct SweepArgs {
    /// Scenario TOML (the full-enumeration scenario).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Full-enumeration dataset (`tomp generate` with subset `all`).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Reference cache of the test queries (as for `tomp eval`).
    #[arg(long)]
    pub reference: PathBuf,
    /// Number of test queries.
    #[arg(long, default_value_t = 2025)]
    pub test_queries: usize,
    /// Seed of the test queries.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Measurement noise on every start joint (rad), as `tomp eval --start-noise`: with the same
    /// seed and noise the sweep's test queries are the evaluation's.
    #[arg(long, value_name = "RAD", default_value_t = tomp_pipeline::eval::DEFAULT_START_NOISE)]
    pub start_noise: f64,
    /// Output JSON (resumed when it exists).
    #[arg(long)]
    pub out: PathBuf,
    /// Sample counts per box.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "8,12,16,20,24,28,32,36,40,44,48,52,56,60"
    )]
    pub counts: Vec<usize>,
    /// Methods: mi, entropy, random.
    #[arg(long, value_delimiter = ',', default_value = "mi,entropy,random")]
    pub methods: Vec<String>,
    /// Inducing points (capped at the number of training queries).
    #[arg(long, default_value_t = 8500)]
    pub inducing: usize,
    /// A model already trained on the full dataset with the same settings (skips that training).
    #[arg(long)]
    pub full_model: Option<PathBuf>,
    /// Use the hyperparameters of this training report (`tomp train` writes MODEL.report.json)
    /// for every model of the sweep instead of fitting them per model: the models then differ
    /// only in their training data (and the sweep runs several times faster).
    #[arg(long)]
    pub hyper_from: Option<PathBuf>,
    /// Random records of the per-model hyperparameter fit (without `--hyper-from`).
    #[arg(long, default_value_t = 2000)]
    pub hyper_subset: usize,
    /// Inducing points of the per-model hyperparameter fit.
    #[arg(long, default_value_t = 2000)]
    pub hyper_inducing: usize,
    /// DMP³ basis functions per joint of every model (as `tomp train --basis`; give the full
    /// model's).
    #[arg(long)]
    pub basis: Option<usize>,
    /// At most this many principal components per model (as `tomp train --components`).
    #[arg(long)]
    pub components: Option<usize>,
    /// Correct every model's training targets toward this torque utilisation first (as `tomp
    /// train --correct-targets`; give the full model's).
    #[arg(long, value_name = "GOAL")]
    pub correct_targets: Option<f64>,
    /// Torque corrections per training motion at most, with `--correct-targets`.
    #[arg(long, default_value_t = 4)]
    pub target_passes: usize,
    /// What every model's weight compression is measured in (as `tomp train
    /// --compression-metric`; give the full model's).
    #[arg(long, value_enum, default_value_t = crate::cmd_train::MetricArg::Weights)]
    pub compression_metric: crate::cmd_train::MetricArg,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `tomp sweep`.
pub fn run(a: &SweepArgs) -> Result<()> {
    let l = scenario::load(&a.scenario)?;
    let cfg = SweepConfig {
        dataset: a.dataset.clone(),
        reference: a.reference.clone(),
        test_queries: a.test_queries,
        seed: a.seed,
        start_noise: a.start_noise,
        out: a.out.clone(),
        counts: a.counts.clone(),
        methods: a.methods.clone(),
        inducing: a.inducing,
        full_model: a.full_model.clone(),
        hyper_from: a.hyper_from.clone(),
        hyper_subset: a.hyper_subset,
        hyper_inducing: a.hyper_inducing,
        basis: a.basis,
        components: a.components,
        targets: match a.correct_targets {
            Some(goal) => tomp_pipeline::TargetLimits::Correct {
                goal,
                passes: a.target_passes,
            },
            None => tomp_pipeline::TargetLimits::Off,
        },
        compression_metric: a.compression_metric.into(),
    };
    let sweep = sweep(&l, &cfg, &Reporter::new(a.quiet))?;
    println!(
        "| method | s | n | shipped sub-opt % mean (max) | raw violation % mean (max) | refused |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    let mut e = sweep.entries.clone();
    e.sort_by(|a, b| a.method.cmp(&b.method).then(a.samples.cmp(&b.samples)));
    for x in &e {
        println!(
            "| {} | {} | {} | {:.2} ({:.2}) | {:.2} ({:.2}) | {} |",
            x.method,
            x.samples,
            x.n,
            x.prolong.subopt_pct.mean,
            x.prolong.subopt_pct.max,
            x.raw.torque_violation_pct.mean,
            x.raw.torque_violation_pct.max,
            x.refused
        );
    }
    println!(
        "within 5 % of full enumeration from: MI {:?}, entropy {:?}, random {:?} samples per box",
        sweep.mi_samples_within_5pct,
        sweep.entropy_samples_within_5pct,
        sweep.random_samples_within_5pct
    );
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
