//! `tomp generate` and `tomp merge`.

use crate::progress::Reporter;
use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use tomp_pipeline::dataset;
use tomp_pipeline::ground_truth::{plan_generation, run_generation};
use tomp_pipeline::scenario;

/// The examples at the end of `--help` (parsed by the CLI's tests).
const GENERATE_EXAMPLES: &str = "Examples:\n  tomp generate --scenario fixtures/scenarios/ur5e_demo.toml --out data/ur5e_demo\n  tomp generate --scenario fixtures/scenarios/fixed.toml --out data/fixed-shard-3 --shard 3/16\n";

/// `tomp generate`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = GENERATE_EXAMPLES)]
pub struct GenerateArgs {
    /// Scenario TOML (regions, robot, payloads, [generate]).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output dataset folder (created, or resumed when it holds the same dataset).
    #[arg(long)]
    pub out: PathBuf,
    /// Generate one slice: K/N (0-based K).
    #[arg(long, conflicts_with = "shards")]
    pub shard: Option<String>,
    /// Number of slices N; K comes from JOB_COMPLETION_INDEX (Kubernetes Indexed Job) or
    /// SLURM_ARRAY_TASK_ID (Slurm array).
    #[arg(long)]
    pub shards: Option<usize>,
    /// Torque scale of the ground truth (overrides [generate] torque_scale; 0.97 = 3 % backoff).
    #[arg(long)]
    pub torque_scale: Option<f64>,
    /// Pool subset: all, mi, entropy, random (overrides [generate] subset).
    #[arg(long)]
    pub subset: Option<String>,
    /// Points per region for a subset (overrides the scenario).
    #[arg(long)]
    pub count: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn shard_of(a: &GenerateArgs) -> Result<(usize, usize)> {
    if let Some(s) = &a.shard {
        return dataset::parse_shard(s).map_err(anyhow::Error::msg);
    }
    if let Some(n) = a.shards {
        for var in ["JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID"] {
            if let Ok(v) = std::env::var(var) {
                let k: usize = v
                    .trim()
                    .parse()
                    .with_context(|| format!("{var}={v:?} is not an index"))?;
                return dataset::parse_shard(&format!("{k}/{n}")).map_err(anyhow::Error::msg);
            }
        }
        bail!(
            "--shards {n} needs JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID in the environment (or use --shard K/N)"
        );
    }
    Ok((0, 1))
}

/// Runs `tomp generate`.
pub fn run(a: &GenerateArgs) -> Result<()> {
    let shard = shard_of(a)?;
    let loaded = scenario::load(&a.scenario)?;
    let p = plan_generation(loaded, a.torque_scale, a.subset.as_deref(), a.count, shard)?;
    let t0 = std::time::Instant::now();
    let r = run_generation(&p, &a.out, &Reporter::new(a.quiet), &AtomicBool::new(false))?;
    eprintln!(
        "{}: shard {}/{}: {} chunks owned, {} already complete, {} written; {} queries solved ({} failed, recorded with status) in {:.1} s",
        a.out.display(),
        shard.0,
        shard.1,
        r.owned_chunks,
        r.skipped_chunks,
        r.written_chunks,
        r.solved_queries,
        r.failed_queries,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The examples at the end of `--help` (parsed by the CLI's tests).
const MERGE_EXAMPLES: &str = "Examples:\n  tomp merge --out data/fixed data/fixed-shard-0 data/fixed-shard-1 data/fixed-shard-2\n";

/// `tomp merge`.
#[derive(clap::Args, Debug)]
#[command(after_help = MERGE_EXAMPLES)]
pub struct MergeArgs {
    /// Output dataset folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Shard folders written by `tomp generate --shard K/N`.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

/// Runs `tomp merge`.
pub fn run_merge(a: &MergeArgs) -> Result<()> {
    let meta = dataset::merge(&a.shards, &a.out)?;
    let urdf = a.shards[0].join("robot.urdf");
    std::fs::copy(&urdf, a.out.join("robot.urdf"))
        .with_context(|| format!("copying {}", urdf.display()))?;
    eprintln!(
        "{}: merged {} shards, {} queries in {} chunks",
        a.out.display(),
        a.shards.len(),
        meta.total_queries,
        meta.chunk_count()
    );
    Ok(())
}
