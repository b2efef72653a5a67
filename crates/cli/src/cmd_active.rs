//! `tomp sample` (task-space pools through IK) and `tomp select` (MI / entropy / random selection).

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use tomp_active::{ChosenFile, Method, PoolFile, RejectReason, build_pools_as, select_pools};
use tomp_dynamics::{ChainSpec, Model};
use tomp_pipeline::scenario::Scenario;

/// The examples at the end of `--help` (parsed by the CLI's tests).
const SAMPLE_EXAMPLES: &str =
    "Examples:\n  tomp sample --scenario fixtures/scenarios/ur5e_demo.toml --out pools.json\n";

/// Arguments of `tomp sample`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = SAMPLE_EXAMPLES)]
pub struct SampleArgs {
    /// Scenario file (TOML with [robot], [[regions]], [selection], [payloads]).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output pools file (JSON: per region the joint vectors, poses and rejected poses).
    #[arg(long, default_value = "pools.json")]
    pub out: PathBuf,
}

/// Selection rule on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Greedy mutual information (paper eq. 12).
    Mi,
    /// Greedy entropy (largest posterior variance).
    Entropy,
    /// Uniform random without replacement (seeded).
    Random,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Mi => Method::Mi,
            MethodArg::Entropy => Method::Entropy,
            MethodArg::Random => Method::Random,
        }
    }
}

/// The examples at the end of `--help` (parsed by the CLI's tests).
const SELECT_EXAMPLES: &str =
    "Examples:\n  tomp select --pools pools.json --method mi --count 6 --out chosen.json\n";

/// Arguments of `tomp select`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_help = SELECT_EXAMPLES)]
pub struct SelectArgs {
    /// Pools file written by `tomp sample`.
    #[arg(long)]
    pub pools: PathBuf,
    /// Selection rule.
    #[arg(long, value_enum, default_value_t = MethodArg::Mi)]
    pub method: MethodArg,
    /// Points to choose per region (default: `count` of the scenario's [selection]).
    #[arg(long)]
    pub count: Option<usize>,
    /// Seed of the random method (region r uses seed + r).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output file (JSON: method, kernel, per region the chosen indices in pick order with scores).
    #[arg(long, default_value = "chosen.json")]
    pub out: PathBuf,
}

/// Load the robot a scenario names (URDF path relative to the scenario file).
pub fn load_scenario_robot(scenario_path: &Path, scenario: &Scenario) -> Result<(Model, PathBuf)> {
    let dir = scenario_path.parent().unwrap_or(Path::new("."));
    let urdf = dir.join(&scenario.robot.urdf);
    let spec = ChainSpec {
        base: scenario.robot.base.clone(),
        tip: scenario.robot.tip.clone(),
    };
    let model = Model::from_urdf_file_with(&urdf, &spec)
        .with_context(|| format!("loading robot {}", urdf.display()))?;
    Ok((model, urdf))
}

/// `tomp sample --scenario FILE --out pools.json`.
pub fn run_sample(args: &SampleArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("reading {}", args.scenario.display()))?;
    let scenario = Scenario::from_toml_str(&text)
        .with_context(|| format!("scenario {}", args.scenario.display()))?;
    let (model, _) = load_scenario_robot(&args.scenario, &scenario)?;
    let pools = build_pools_as::<Vec<f64>>(&scenario, &model, &scenario.robot.urdf)?;
    for r in &pools.regions {
        let unreachable = r
            .rejected
            .iter()
            .filter(|x| x.reason == RejectReason::Unreachable)
            .count();
        eprintln!(
            "{}: {} of {} poses in the pool ({} unreachable, {} out of joint limits); joint spans (deg) {:?}",
            r.name,
            r.q.len(),
            r.tried,
            unreachable,
            r.rejected.len() - unreachable,
            r.joint_span
                .iter()
                .map(|x| (x.to_degrees() * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
        for x in r.rejected.iter().take(10) {
            let what = match &x.reason {
                RejectReason::Unreachable => "unreachable".to_string(),
                RejectReason::OutOfLimits { joints, .. } => format!(
                    "out of limits on joint(s) {:?}",
                    joints.iter().map(|j| j + 1).collect::<Vec<_>>()
                ),
            };
            eprintln!(
                "  left out: grid {:?} orientation {} at {:?} m: {what}",
                x.pose.grid, x.pose.orientation, x.pose.position
            );
        }
        if r.rejected.len() > 10 {
            eprintln!(
                "  ... and {} more (all listed in the output file)",
                r.rejected.len() - 10
            );
        }
        if r.q.is_empty() {
            bail!(
                "region `{}`: no pose is reachable with the chosen configuration",
                r.name
            );
        }
    }
    std::fs::write(&args.out, pools.to_json()?)
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

/// `tomp select --pools pools.json --method mi|entropy|random --count N [--seed S] --out chosen.json`.
pub fn run_select(args: &SelectArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.pools)
        .with_context(|| format!("reading {}", args.pools.display()))?;
    let pools = PoolFile::<Vec<f64>>::from_json(&text)
        .with_context(|| format!("pools {}", args.pools.display()))?;
    let count = args.count.unwrap_or(pools.selection.count);
    let started = std::time::Instant::now();
    let chosen: ChosenFile<Vec<f64>> = select_pools(&pools, args.method.into(), count, args.seed)?;
    for r in &chosen.regions {
        eprintln!(
            "{}: chose {} of {} by {} (first score {:.3e}, last {:.3e})",
            r.name,
            r.indices.len(),
            r.pool_size,
            chosen.method,
            r.scores.first().copied().unwrap_or(f64::NAN),
            r.scores.last().copied().unwrap_or(f64::NAN)
        );
    }
    eprintln!("selection took {:.3} s", started.elapsed().as_secs_f64());
    std::fs::write(&args.out, chosen.to_json()?)
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
