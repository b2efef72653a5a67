//! `tomp eval`: the learned planner against the optimal planner (and the Ruckig baseline) on
//! fresh test queries; the numbers come from `tomp_pipeline::eval`, this prints and writes them.

use crate::progress::Reporter;
use anyhow::{Context, Result};
use std::path::PathBuf;
use tomp_pipeline::eval::{Eval, EvalOptions, evaluate, input_of, read_queries, test_queries};
use tomp_pipeline::scenario;
use tomp_planner::{PlanSettings, Planner};

/// The examples at the end of `--help` (parsed by the CLI's tests).
const EVAL_EXAMPLES: &str = "Examples:\n  tomp eval --scenario out/demo/fixtures/scenarios/demo.toml --model out/demo/model.tomp --json out/demo/eval200.json --test-queries 200\n  tomp eval --scenario fixtures/scenarios/fixed.toml --model fixed.tomp --json eval.json --test-queries 1000 --start-noise 1e-4 --reference ref.json\n  tomp eval --scenario fixtures/scenarios/fixed.toml --model fixed.tomp --json eval.json --queries queries.csv --ruckig\n";

/// `tomp eval`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = EVAL_EXAMPLES)]
pub struct EvalArgs {
    /// Scenario TOML (boxes, payloads).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Trained model file (the shipped model, usually trained on backed-off ground truth).
    #[arg(long)]
    pub model: PathBuf,
    /// Output JSON with every number.
    #[arg(long)]
    pub json: PathBuf,
    /// Number of test queries (random poses in the boxes, IK with the scenario's solver).
    #[arg(long, default_value_t = 200)]
    pub test_queries: usize,
    /// Read the test queries from this file instead (one a line: q_start, q_goal, payload mass,
    /// comma- or space-separated; `#` comments and a header line allowed), e.g. poses solved by
    /// an IK of another library.
    #[arg(long, value_name = "FILE")]
    pub queries: Option<PathBuf>,
    /// Measurement noise on every start joint (rad): each test query's start is moved by a
    /// uniform draw in +-this, as a start read from encoders is (its plan from the exact start
    /// is compared in the report); 0 asks from the exact poses.
    #[arg(long, value_name = "RAD", default_value_t = tomp_pipeline::eval::DEFAULT_START_NOISE)]
    pub start_noise: f64,
    /// Seed of the test queries.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Cache of the optimal reference (JSON): read when it holds these test queries, written
    /// (and resumed) otherwise.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// A model trained on nominal-limit ground truth: its raw prediction is the
    /// `no_intervention` row.
    #[arg(long)]
    pub nominal_model: Option<PathBuf>,
    /// Tune and evaluate the Ruckig baseline on the test queries.
    #[arg(long)]
    pub ruckig: bool,
    /// Evaluate TOPP-RA on the straight line (unlimited and with the jerk bound) on the test
    /// queries.
    #[arg(long)]
    pub topp: bool,
    /// Queries for the warm-start experiment (optimal planner from the learned prediction
    /// against a cold start; 0 = skip).
    #[arg(long, default_value_t = 0)]
    pub warm_start: usize,
    /// Queries outside the trained boxes (0 = skip).
    #[arg(long, default_value_t = 0)]
    pub outside: usize,
    /// Active-learning sweep JSON written by `tomp sweep`, copied into the output.
    #[arg(long)]
    pub sweep: Option<PathBuf>,
    /// Double-precision GP weights in the shipped planner (the default reads f32 copies); the
    /// deviation of the default from f64 is printed.
    #[arg(long)]
    pub f64_weights: bool,
    /// Keep only the model's first K principal-component scores (fewer GP outputs: a smaller
    /// weight stream per plan); what it costs shows in the rows.
    #[arg(long, value_name = "K")]
    pub components: Option<usize>,
    /// Ramp of the planner's local slow-down in seconds (0: uniform time scaling only);
    /// default: the planner's default.
    #[arg(long, value_name = "SECONDS")]
    pub slowdown_ramp: Option<f64>,
    /// The planner's `max_torque_correction` (0: no torque correction by the weights);
    /// default: the planner's default.
    #[arg(long, value_name = "FRACTION")]
    pub max_torque_correction: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Prints Table 1 style rows and the extra experiments.
pub fn print_table(e: &Eval) {
    println!(
        "{} test queries ({} solved by the optimal planner; learned model trained on torque scale {}):",
        e.test_queries, e.evaluated, e.model_torque_scale
    );
    println!(
        "| variant | time sub-opt ms mean (max) | sub-opt % mean (max) | torque violation % mean (max) | within 5 % |"
    );
    println!("| --- | --- | --- | --- | --- |");
    for r in &e.rows {
        println!(
            "| {} | {:.2} ({:.2}) | {:.2} ({:.2}) | {:.2} ({:.2}) | {:.1} % |",
            r.variant,
            r.time_subopt_ms.mean,
            r.time_subopt_ms.max,
            r.subopt_pct.mean,
            r.subopt_pct.max,
            r.torque_violation_pct.mean,
            r.torque_violation_pct.max,
            r.within_margin_pct
        );
    }
    println!(
        "plan latency (single thread): median {:.0} us, p99 {:.0} us wall; {:.0} us, {:.0} us thread CPU; optimal planner: median {:.1} ms, p99 {:.1} ms; planner refused {} queries",
        e.plan_latency_us.median,
        e.plan_latency_us.p99,
        e.plan_latency_cpu_us.median,
        e.plan_latency_cpu_us.p99,
        e.optimal_solve_ms.median,
        e.optimal_solve_ms.p99,
        e.refused
    );
    if let Some(g) = &e.machine_gauge {
        println!(
            "machine gauge (query {} planned again after every call): {:.2} / {:.2} / {:.2} x its fast time (median / p90 / max); thread CPU normalised to the fast phase: median {:.0} us, p99 {:.0} us, max {:.0} us",
            g.query,
            g.relative.median,
            g.relative.p90,
            g.relative.max,
            g.normalised.median,
            g.normalised.p99,
            g.normalised.max
        );
    }
    if let Some(n) = &e.start_noise {
        println!(
            "start noise +-{:.0e} rad on every start joint: {} of {} answered by the learned model ({} from the exact starts); duration change against the exact start {:.4} % mean, {:.4} % max, {} of {} within 0.1 %",
            n.amplitude_rad,
            n.learned,
            n.queries,
            n.learned_unperturbed,
            n.duration_change_pct.mean,
            n.duration_change_pct.max,
            n.within_0_1_pct,
            n.compared
        );
    }
    if e.fallback > 0 {
        println!(
            "optimal fallback: {} queries, {:.1} ms median, {:.1} ms max thread CPU (not in the latency above)",
            e.fallback,
            e.fallback_latency_cpu_us.median / 1e3,
            e.fallback_latency_cpu_us.max / 1e3
        );
    }
    if let Some(r) = &e.ruckig {
        println!(
            "ruckig: accel limits {:?} rad/s^2 (worst case x{:.3}, raised to x{:.3}); T_ruckig / T_learned {:.3} (scaled to the limit {:.3}), / T_optimal {:.3}; violation {:.2} % mean ({:.2} % max), {:.1} % within 5 %; compute {:.1} us median",
            r.accel_limits
                .iter()
                .map(|a| (a * 10.0).round() / 10.0)
                .collect::<Vec<_>>(),
            r.tuning.worst_case_scale,
            r.tuning.scale,
            r.mean_duration_ratio_to_learned,
            r.mean_duration_ratio_to_learned_scaled,
            r.mean_duration_ratio_to_optimal,
            r.torque_violation_pct.mean,
            r.torque_violation_pct.max,
            r.within_margin_pct,
            r.compute_us.median
        );
    }
    if let Some(t) = &e.topp {
        for (name, v) in [
            ("straight line, unlimited", &t.unlimited),
            ("straight line, jerk-limited", &t.jerk_limited),
            (
                "learned path re-timed, jerk-limited",
                &t.learned_path_jerk_limited,
            ),
        ] {
            println!(
                "TOPP-RA, {name} ({} solved): T_topp / T_learned {:.4} mean ({:.4} min), / T_optimal {:.4}; violation at 1 kHz {:.2} % mean ({:.2} % max); jerk {:.2} x the bound max; compute {:.0} us median",
                v.solved,
                v.mean_duration_ratio_to_learned,
                v.min_duration_ratio_to_learned,
                v.mean_duration_ratio_to_optimal,
                v.torque_violation_pct.mean,
                v.torque_violation_pct.max,
                v.jerk_utilization.max,
                v.compute_us.median
            );
        }
    }
    if let Some(w) = &e.warm_start {
        println!(
            "warm start ({} queries): {:.1} ms median ({:.1} iterations mean) against cold {:.1} ms ({:.1}); duration difference {:.3} % mean, {:.3} % max; {} warm failures",
            w.queries,
            w.warm_ms.median,
            w.warm_iterations.mean,
            w.cold_ms.median,
            w.cold_iterations.mean,
            w.duration_difference_pct.mean,
            w.duration_difference_pct.max,
            w.warm_failures
        );
    }
    if let Some(o) = &e.outside {
        println!(
            "outside the boxes (moved {:?} m, {} queries): {:.1} % flagged (in-box {:.1} %), novelty {:.2} mean against {:.2} in the boxes; sub-opt of returned plans {:.1} % mean ({:.1} % max), unflagged {:.1} % mean",
            o.offset_m,
            o.queries.len(),
            o.flagged_pct,
            o.in_box_flagged_pct,
            o.novelty.mean,
            o.in_box_novelty.mean,
            o.subopt_pct.mean,
            o.subopt_pct.max,
            o.unflagged_subopt_pct.mean
        );
        println!(
            "outside, shipped (fallback on): {:.1} % answered by the optimal fallback; sub-opt {:.2} % mean ({:.2} % max); learned {:.2} ms median CPU, fallback {:.1} ms median, {:.1} ms max",
            o.fallback_pct,
            o.shipped_subopt_pct.mean,
            o.shipped_subopt_pct.max,
            o.learned_cpu_us.median / 1e3,
            o.fallback_cpu_us.median / 1e3,
            o.fallback_cpu_us.max / 1e3
        );
    }
}

/// Runs `tomp eval`.
pub fn run(a: &EvalArgs) -> Result<()> {
    let l = scenario::load(&a.scenario)?;
    let load = crate::cmd_model::load_planner;
    let mut planner = load(&a.model)?;
    if let Some(k) = a.components {
        let mut m = planner.model().clone();
        let rms = m.keep_components(k)?;
        eprintln!("kept {k} principal components: their truncation adds {rms:.2e} weight std RMS");
        planner = Planner::from_trained(m)?.with_settings(planner.settings().clone())?;
    }
    if a.slowdown_ramp.is_some() || a.max_torque_correction.is_some() {
        let d = planner.settings().clone();
        let settings = PlanSettings {
            slowdown_ramp: a.slowdown_ramp.unwrap_or(d.slowdown_ramp),
            max_torque_correction: a.max_torque_correction.unwrap_or(d.max_torque_correction),
            ..d
        };
        planner = planner.with_settings(settings)?;
    }
    if a.f64_weights {
        let exact =
            Planner::from_trained(planner.model().clone())?.with_settings(PlanSettings {
                single_precision_weights: false,
                ..planner.settings().clone()
            })?;
        // Deviation of the default (f32) planner from the f64 one on the test queries.
        let qs = test_queries(&l, a.test_queries.min(200), a.seed)?;
        let d = l.model.nv;
        let mut dev: f64 = 0.0;
        for x in &qs {
            if let (Ok(p), Ok(q)) = (exact.plan(&input_of(x, d)), planner.plan(&input_of(x, d))) {
                dev = dev.max(((p.duration - q.duration) / p.duration).abs());
            }
        }
        eprintln!(
            "f64 weights: largest relative duration change of the f32 default over {} queries {dev:.2e}",
            qs.len()
        );
        planner = exact;
    }
    let nominal = a.nominal_model.as_deref().map(load).transpose()?;
    let queries = match &a.queries {
        Some(p) => Some(read_queries(p, l.model.nv)?),
        None => None,
    };
    let o = EvalOptions {
        count: a.test_queries,
        queries,
        start_noise: a.start_noise,
        seed: a.seed,
        reference: a.reference.clone(),
        ruckig: a.ruckig,
        topp: a.topp,
        warm_start: a.warm_start,
        outside: a.outside,
    };
    let mut e = evaluate(&l, &planner, nominal.as_ref(), &o, &Reporter::new(a.quiet))?;
    if let Some(s) = &a.sweep {
        let text =
            std::fs::read_to_string(s).with_context(|| format!("reading {}", s.display()))?;
        e.active_learning = Some(
            serde_json::from_str(&text)
                .with_context(|| format!("{}: not a sweep written by tomp sweep", s.display()))?,
        );
    }
    print_table(&e);
    std::fs::write(&a.json, serde_json::to_string_pretty(&e)?)
        .with_context(|| format!("writing {}", a.json.display()))?;
    eprintln!("wrote {}", a.json.display());
    Ok(())
}
