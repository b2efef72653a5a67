//! `tomp eval`: the learned planner against the optimal planner (and the Ruckig baseline) on
//! fresh test queries.
//!
//! Test queries are random poses anywhere inside each box (uniform in the volume, one of the
//! region's orientations at random), solved by IK with the scenario's configuration, and a random
//! payload from the scenario's set, so they are not grid points. Every query is solved by the
//! optimal planner with the robot's nominal limits (the reference; cached in `--reference` so
//! that several models share one reference) and planned by the learned planner twice: as trained
//! (no time scaling, the raw prediction's torque is measured) and as shipped (prolonged until
//! within the margin). Optional parts: a model trained on nominal-limit ground truth (the
//! `no_intervention` row), the tuned Ruckig baseline, the optimal planner warm-started from the
//! learned prediction, and queries outside the trained boxes.

use crate::pipeline::{self, Loaded};
use crate::ruckig::{self, Baseline};
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tomp_dynamics::Data;
use tomp_dynamics::ik::{OpwParameters, opw_inverse_with};
use tomp_optimal::{RobotDynamics, Status, Workspace};
use tomp_planner::clock::thread_cpu_time;
use tomp_planner::{PlanInput, PlanOutput, PlanSettings, Planner, TimeScaling};

/// `tomp eval`.
#[derive(clap::Args, Debug, Clone)]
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
    /// Number of test queries.
    #[arg(long, default_value_t = 200)]
    pub test_queries: usize,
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
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// What [`evaluate`] does besides the main rows.
#[derive(Clone, Debug, Default)]
pub struct EvalOptions {
    /// Number of test queries.
    pub count: usize,
    /// Seed of the test queries.
    pub seed: u64,
    /// Reference cache file.
    pub reference: Option<PathBuf>,
    /// Tune and evaluate Ruckig.
    pub ruckig: bool,
    /// Warm-start experiment size.
    pub warm_start: usize,
    /// Outside-the-boxes queries.
    pub outside: usize,
    /// No progress bars.
    pub quiet: bool,
}

/// Mean and max.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct MeanMax {
    /// Mean.
    #[serde(deserialize_with = "f64_or_nan")]
    pub mean: f64,
    /// Maximum.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max: f64,
}

impl MeanMax {
    /// Of a set of values (NaN, NaN when empty).
    pub fn of(v: &[f64]) -> Self {
        if v.is_empty() {
            return Self {
                mean: f64::NAN,
                max: f64::NAN,
            };
        }
        Self {
            mean: v.iter().sum::<f64>() / v.len() as f64,
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// One row of Table 1.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// `no_intervention` (nominal ground truth, raw prediction), `backoff` (backed-off ground truth,
    /// raw prediction) or `prolong` (time scaling until within the margin).
    pub variant: String,
    /// |T - T*| in ms.
    pub time_subopt_ms: MeanMax,
    /// (T - T*) / T* in %.
    pub subopt_pct: MeanMax,
    /// max(0, peak |tau|/tau_max - 1) in % per trajectory.
    pub torque_violation_pct: MeanMax,
    /// Share of trajectories with violation <= the margin (5 %), %.
    #[serde(deserialize_with = "f64_or_nan")]
    pub within_margin_pct: f64,
    /// Trajectories in the row.
    pub count: usize,
}

/// Per-query results.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct QueryResult {
    /// Query x = (q_start, q_goal, mass).
    pub x: Vec<f64>,
    /// Optimal duration (s).
    #[serde(deserialize_with = "f64_or_nan")]
    pub optimal_duration: f64,
    /// Optimal solve time (ms).
    #[serde(deserialize_with = "f64_or_nan")]
    pub optimal_ms: f64,
    /// Optimal iterations.
    pub optimal_iterations: usize,
    /// Peak torque utilisation of the optimal trajectory, checked like the planner's (250 Hz,
    /// the planner's friction model).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub optimal_peak_utilization: f64,
    /// Raw prediction: duration (s) and peak torque utilisation.
    #[serde(deserialize_with = "f64_or_nan")]
    pub raw_duration: f64,
    /// Raw prediction peak torque utilisation.
    #[serde(deserialize_with = "f64_or_nan")]
    pub raw_peak_utilization: f64,
    /// Raw prediction of the nominal model (s), NaN without one.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub nominal_raw_duration: f64,
    /// Its peak torque utilisation.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub nominal_raw_peak_utilization: f64,
    /// Shipped plan: duration (s), or NaN when the planner refused.
    #[serde(deserialize_with = "f64_or_nan")]
    pub plan_duration: f64,
    /// Shipped plan peak torque utilisation.
    #[serde(deserialize_with = "f64_or_nan")]
    pub plan_peak_utilization: f64,
    /// Shipped plan time scaling.
    #[serde(deserialize_with = "f64_or_nan")]
    pub time_scaling: f64,
    /// Novelty of the query.
    #[serde(deserialize_with = "f64_or_nan")]
    pub novelty: f64,
    /// The shipped plan raised a warning or was refused.
    #[serde(default)]
    pub flagged: bool,
    /// Shipped plan: excursion beyond a joint limit corrected in the predicted path (rad).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub limit_correction: f64,
    /// Shipped plan: relative speed overshoot removed from the predicted path.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub speed_correction: f64,
    /// Shipped plan: peak torque utilisation before the torque correction (0: it did not run).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub torque_correction: f64,
    /// Plan scaled to the torque limit both ways ([`TimeScaling::ToLimit`]): duration (s), NaN
    /// when refused.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub limit_duration: f64,
    /// Its peak torque utilisation.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub limit_peak_utilization: f64,
    /// Thread CPU time of the shipped plan (µs), NaN when refused.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub plan_cpu_us: f64,
    /// Single-thread plan latency (µs), NaN when refused.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub plan_us: f64,
    /// Ruckig duration (s), NaN without the baseline.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub ruckig_duration: f64,
    /// Ruckig peak torque utilisation.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub ruckig_peak_utilization: f64,
    /// Ruckig compute time (µs).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub ruckig_us: f64,
    /// Planner error, if it refused.
    pub error: Option<String>,
}

fn nan() -> f64 {
    f64::NAN
}

/// JSON has no NaN: serde_json writes it as `null`; read `null` back as NaN.
fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The Ruckig baseline's results.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RuckigReport {
    /// Tuned acceleration limits per joint (rad/s^2).
    pub accel_limits: Vec<f64>,
    /// The tuning (reference accelerations, worst-case and final scales, all limits).
    pub tuning: ruckig::Tuning,
    /// Mean over the queries of T_ruckig / T_learned (shipped plan).
    #[serde(deserialize_with = "f64_or_nan")]
    pub mean_duration_ratio_to_learned: f64,
    /// Mean over the queries of T_ruckig / T_learned with the plan scaled to the limit.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub mean_duration_ratio_to_learned_scaled: f64,
    /// Mean over the queries of T_ruckig / T_optimal.
    #[serde(deserialize_with = "f64_or_nan")]
    pub mean_duration_ratio_to_optimal: f64,
    /// Peak torque violation per trajectory (%).
    pub torque_violation_pct: MeanMax,
    /// Share within the margin (%).
    #[serde(deserialize_with = "f64_or_nan")]
    pub within_margin_pct: f64,
    /// Compute time of one Ruckig plan (µs).
    pub compute_us: Latency,
}

/// Warm start of the optimal planner from the learned prediction against a cold start.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WarmStart {
    /// Queries compared (both solved).
    pub queries: usize,
    /// Cold-start solve time (ms, single thread, same loop).
    pub cold_ms: Latency,
    /// Warm-start solve time (ms).
    pub warm_ms: Latency,
    /// SQP iterations, cold.
    pub cold_iterations: MeanMax,
    /// SQP iterations, warm.
    pub warm_iterations: MeanMax,
    /// (T_warm - T_cold) / T_cold (%), mean and max of the absolute value.
    pub duration_difference_pct: MeanMax,
    /// Warm starts that did not end `Solved`.
    pub warm_failures: usize,
}

/// One query outside the trained boxes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OutsideQuery {
    /// Query.
    pub x: Vec<f64>,
    /// Novelty reported by the planner.
    #[serde(deserialize_with = "f64_or_nan")]
    pub novelty: f64,
    /// Flagged: a warning (novelty or training range) or a refusal.
    pub flagged: bool,
    /// Shipped duration (s), NaN when refused.
    #[serde(deserialize_with = "f64_or_nan")]
    pub plan_duration: f64,
    /// Optimal duration (s), NaN when not solved.
    #[serde(deserialize_with = "f64_or_nan")]
    pub optimal_duration: f64,
    /// Planner error, if it refused.
    pub error: Option<String>,
}

/// Queries outside the trained boxes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Outside {
    /// Offset of the boxes (m).
    pub offset_m: [f64; 3],
    /// Share flagged (%).
    #[serde(deserialize_with = "f64_or_nan")]
    pub flagged_pct: f64,
    /// Share of the in-box test queries flagged (false alarms, %).
    #[serde(deserialize_with = "f64_or_nan")]
    pub in_box_flagged_pct: f64,
    /// Novelty of the outside queries.
    pub novelty: MeanMax,
    /// Novelty of the in-box test queries.
    pub in_box_novelty: MeanMax,
    /// Sub-optimality of the outside plans that were returned (%).
    pub subopt_pct: MeanMax,
    /// Sub-optimality of the returned outside plans that were not flagged (%).
    pub unflagged_subopt_pct: MeanMax,
    /// Per query.
    pub queries: Vec<OutsideQuery>,
}

/// The evaluation output.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Eval {
    /// Scenario name.
    pub scenario: String,
    /// Test queries asked for.
    pub test_queries: usize,
    /// Test queries the optimal planner solved (the evaluated set).
    pub evaluated: usize,
    /// Torque scale of the model's ground truth.
    #[serde(deserialize_with = "f64_or_nan")]
    pub model_torque_scale: f64,
    /// Rows (raw predictions, then prolonged).
    pub rows: Vec<Row>,
    /// Plan latency over the evaluated queries, single thread, wall (µs).
    pub plan_latency_us: Latency,
    /// The same in thread CPU time (µs): on a loaded machine the wall time includes time spent
    /// descheduled.
    #[serde(default)]
    pub plan_latency_cpu_us: Latency,
    /// Optimal planner solve time (ms).
    pub optimal_solve_ms: Latency,
    /// Queries the planner refused (error), with reasons.
    pub refused: usize,
    /// The Ruckig baseline.
    #[serde(default)]
    pub ruckig: Option<RuckigReport>,
    /// The active-learning sweep (`tomp sweep`).
    #[serde(default)]
    pub active_learning: Option<serde_json::Value>,
    /// Warm start against cold start.
    #[serde(default)]
    pub warm_start: Option<WarmStart>,
    /// Queries outside the boxes.
    #[serde(default)]
    pub outside: Option<Outside>,
    /// Per-query results.
    pub queries: Vec<QueryResult>,
    /// One example at the heaviest payload: optimal and learned samples for Fig. 3.
    pub example: Option<Example>,
}

/// Median and 99th percentile.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct Latency {
    /// Median.
    #[serde(deserialize_with = "f64_or_nan")]
    pub median: f64,
    /// 99th percentile (nearest rank).
    #[serde(deserialize_with = "f64_or_nan")]
    pub p99: f64,
    /// Maximum.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max: f64,
}

/// Median, p99 and max of the finite values.
pub fn latency(v: &[f64]) -> Latency {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return Latency {
            median: f64::NAN,
            p99: f64::NAN,
            max: f64::NAN,
        };
    }
    s.sort_by(f64::total_cmp);
    let at = |p: f64| s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
    Latency {
        median: at(0.5),
        p99: at(0.99),
        max: *s.last().expect("non-empty"),
    }
}

/// Samples of one trajectory for plotting.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Traj {
    /// Times (s).
    pub t: Vec<f64>,
    /// Rows of q (rad).
    pub q: Vec<Vec<f64>>,
    /// Rows of qd (rad/s).
    pub qd: Vec<Vec<f64>>,
    /// Rows of qdd (rad/s^2).
    pub qdd: Vec<Vec<f64>>,
    /// Rows of tau / tau_max.
    pub util: Vec<Vec<f64>>,
}

/// Optimal against learned for one query.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Example {
    /// Query.
    pub x: Vec<f64>,
    /// Optimal trajectory.
    pub optimal: Traj,
    /// Learned trajectory (as shipped).
    pub learned: Traj,
}

/// The optimal planner's answer to one test query (the cached reference).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Reference {
    /// Query x = (q_start, q_goal, mass).
    pub x: Vec<f64>,
    /// Solved by the optimal planner.
    pub solved: bool,
    /// Duration (s), NaN when not solved.
    #[serde(deserialize_with = "f64_or_nan")]
    pub duration: f64,
    /// Solve time (ms).
    #[serde(deserialize_with = "f64_or_nan")]
    pub solve_ms: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Peak torque utilisation, checked like the planner's.
    #[serde(deserialize_with = "f64_or_nan")]
    pub peak_utilization: f64,
}

/// The reference cache file.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ReferenceFile {
    format: String,
    scenario: String,
    urdf_sha256: String,
    seed: u64,
    settings: serde_json::Value,
    entries: Vec<Reference>,
}

/// Random test queries inside the boxes (IK with the scenario's configuration).
pub fn test_queries(l: &Loaded, count: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
    queries_around(l, count, seed, [0.0; 3])
}

/// Random queries inside the boxes moved by `offset` (m).
fn queries_around(l: &Loaded, count: usize, seed: u64, offset: [f64; 3]) -> Result<Vec<Vec<f64>>> {
    let params = OpwParameters::from_model(&l.model).context("OPW parameters")?;
    let config = l.scenario.robot.configuration.to_ik();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let masses = &l.scenario.payloads.masses_kg;
    let mut out = Vec::with_capacity(count);
    let mut tries = 0usize;
    while out.len() < count {
        tries += 1;
        if tries > 100 * count + 1000 {
            bail!(
                "only {} of {count} random test poses were reachable; check the boxes",
                out.len()
            );
        }
        let mut x = Vec::with_capacity(13);
        let mut ok = true;
        for (r, region) in l.scenario.regions.iter().enumerate() {
            let c = region.min_corner();
            let p: Vec<f64> = (0..3)
                .map(|k| c[k] + offset[k] + region.size[k] * rng.random::<f64>())
                .collect();
            let rots = region.orientation.rotations();
            let rot = rots[rng.random_range(0..rots.len())];
            let pose = Isometry3::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_rotation_matrix(&rot),
            );
            let reference = l.pools.regions[r].q[0];
            match opw_inverse_with(&params, &pose, config)? {
                Some(s) => match params.closest_equivalent(&s.q, &reference) {
                    Some(q) => x.extend_from_slice(&q),
                    None => ok = false,
                },
                None => ok = false,
            }
        }
        if ok {
            x.push(masses[rng.random_range(0..masses.len())]);
            out.push(x);
        }
    }
    Ok(out)
}

fn bar(quiet: bool, len: usize, what: &str) -> ProgressBar {
    let b = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len as u64)
    };
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{bar:40}}] {{pos}}/{{len}}, {{per_sec}}, ETA {{eta}}"
        ))
        .expect("static template")
        .progress_chars("=> "),
    );
    b
}

/// Peak |tau| / tau_max of `samples` rows under `model` (the planner's checker).
fn peak_utilization(
    model: &tomp_dynamics::Model,
    data: &mut Data,
    q: &[Vec<f64>],
    qd: &[Vec<f64>],
    qdd: &[Vec<f64>],
) -> f64 {
    let mut peak = 0.0f64;
    for k in 0..q.len() {
        let tau = tomp_dynamics::rnea(model, data, &q[k], &qd[k], &qdd[k]);
        for (t, lim) in tau.iter().zip(&model.effort_limit) {
            peak = peak.max(t.abs() / lim);
        }
    }
    peak
}

/// The settings that define the reference problem agree (solver-internal options added later
/// do not invalidate a cache).
fn same_problem(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    [
        "torque_scale",
        "intervals",
        "jerk_limit",
        "jerk_limits",
        "jerk_penalty",
        "tol_feasibility",
        "tol_step",
        "check_dt",
        "check_tolerance",
    ]
    .iter()
    .all(|k| a.get(k) == b.get(k))
}

/// Solves `queries` with the nominal optimal planner in parallel; with `cache`, finished
/// queries are saved every batch and a rerun resumes (the cache must hold the same queries).
pub fn references(
    l: &Loaded,
    queries: &[Vec<f64>],
    seed: u64,
    cache: Option<&Path>,
    quiet: bool,
) -> Result<Vec<Reference>> {
    let d = l.model.nv;
    let com = l.payload_com();
    let nominal = l.optimal_settings(1.0)?;
    let dynamics = l.optimal_dynamics()?;
    let (lower, upper) = (l.model.lower.clone(), l.model.upper.clone());
    let settings_json = serde_json::to_value(&nominal)?;
    let sha = tomp_planner::file::sha256_hex(&l.urdf_text);
    let mut done: Vec<Reference> = Vec::new();
    if let Some(path) = cache.filter(|p| p.exists()) {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the reference cache {}", path.display()))?;
        let f: ReferenceFile = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a tomp reference cache", path.display()))?;
        if f.format != "tomp-reference-1"
            || f.scenario != l.scenario.name
            || f.urdf_sha256 != sha
            || f.seed != seed
            || !same_problem(&f.settings, &settings_json)
        {
            bail!(
                "{}: the cached reference was made for another scenario, robot, seed or solver settings; delete it or pass another --reference",
                path.display()
            );
        }
        for (k, r) in f.entries.iter().enumerate() {
            if k >= queries.len() || r.x != queries[k] {
                bail!(
                    "{}: entry {k} is not test query {k}; delete the cache",
                    path.display()
                );
            }
        }
        done = f.entries;
    }
    let save = |done: &[Reference]| -> Result<()> {
        if let Some(path) = cache {
            let f = ReferenceFile {
                format: "tomp-reference-1".into(),
                scenario: l.scenario.name.clone(),
                urdf_sha256: sha.clone(),
                seed,
                settings: settings_json.clone(),
                entries: done.to_vec(),
            };
            let tmp = path.with_extension("tmp");
            std::fs::write(&tmp, serde_json::to_string(&f)?)
                .with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, path)?;
        }
        Ok(())
    };
    let b = bar(quiet, queries.len(), "optimal reference");
    b.set_position(done.len() as u64);
    let check_model = l.model.clone();
    while done.len() < queries.len() {
        let lo = done.len();
        let hi = (lo + 128).min(queries.len());
        let batch: Vec<Reference> = queries[lo..hi]
            .par_iter()
            .map_init(
                || {
                    (
                        dynamics.clone(),
                        Workspace::new(d, &nominal),
                        check_model.clone(),
                        Data::new(&check_model),
                    )
                },
                |(dy, ws, cm, cd), x| {
                    let (r, sol) = pipeline::solve_record(
                        dy,
                        ws,
                        &nominal,
                        x,
                        com,
                        0.004,
                        (&lower, &upper),
                        0.0,
                    );
                    b.inc(1);
                    let solved = r.status == tomp_planner::dataset::status::SOLVED;
                    let mut peak = f64::NAN;
                    if solved && cm.set_payload(&l.payload(x[2 * d])).is_ok() {
                        let rows = |v: &[f64]| v.chunks(d).map(<[f64]>::to_vec).collect::<Vec<_>>();
                        peak = peak_utilization(cm, cd, &rows(&r.q), &rows(&r.qd), &rows(&r.qdd));
                    }
                    Reference {
                        x: x.clone(),
                        solved,
                        duration: if solved { r.duration } else { f64::NAN },
                        solve_ms: sol.as_ref().map_or(f64::NAN, |s| s.solve_time * 1e3),
                        iterations: sol.as_ref().map_or(0, |s| s.iterations),
                        peak_utilization: peak,
                    }
                },
            )
            .collect();
        done.extend(batch);
        save(&done)?;
    }
    b.finish_and_clear();
    Ok(done)
}

fn traj_of(
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
    tau: &[Vec<f64>],
    limits: &[f64],
) -> Traj {
    let util = tau
        .iter()
        .map(|r| r.iter().zip(limits).map(|(a, b)| a / b).collect())
        .collect();
    Traj {
        t,
        q,
        qd,
        qdd,
        util,
    }
}

fn rows_of(p: &PlanOutput, d: usize, limits: &[f64]) -> Traj {
    let tr = &p.trajectory;
    let n = tr.len();
    let split = |v: &[f64]| {
        (0..n)
            .map(|k| v[k * d..(k + 1) * d].to_vec())
            .collect::<Vec<_>>()
    };
    Traj {
        t: tr.times.clone(),
        q: split(&tr.q),
        qd: split(&tr.qd),
        qdd: split(&tr.qdd),
        util: (0..n)
            .map(|k| (0..d).map(|j| tr.tau[k * d + j] / limits[j]).collect())
            .collect(),
    }
}

/// The planner with the same settings but accepting any torque: the raw prediction, for
/// measuring it. It is only slowed down where the prediction exceeds a joint's velocity limit
/// (time-optimal motions ride those limits, so a raw prediction often crosses one by a
/// fraction of a percent), never for torque.
pub fn raw_planner(p: &Planner) -> Result<Planner> {
    Ok(
        Planner::from_trained(p.model().clone())?.with_settings(PlanSettings {
            torque_margin: 1e9,
            time_scaling: TimeScaling::Prolong,
            ..p.settings().clone()
        })?,
    )
}

fn input_of(x: &[f64], d: usize) -> PlanInput {
    PlanInput {
        q_start: x[..d].to_vec(),
        q_goal: x[d..2 * d].to_vec(),
        payload: x[2 * d],
    }
}

/// Raw (duration, peak utilisation) of `planner` (made raw by [`raw_planner`]) on `x`.
fn raw_of(raw: &Planner, x: &[f64], d: usize) -> (f64, f64) {
    match raw.plan(&input_of(x, d)) {
        Ok(p) => (p.duration, p.peak_torque_utilization),
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// A Table 1 row over the queries where `dur` is finite.
pub fn row_of(
    variant: &str,
    results: &[QueryResult],
    margin: f64,
    dur: &dyn Fn(&QueryResult) -> f64,
    util: &dyn Fn(&QueryResult) -> f64,
) -> Row {
    let ok: Vec<&QueryResult> = results.iter().filter(|r| dur(r).is_finite()).collect();
    let ms: Vec<f64> = ok
        .iter()
        .map(|r| (dur(r) - r.optimal_duration).abs() * 1e3)
        .collect();
    let pct: Vec<f64> = ok
        .iter()
        .map(|r| (dur(r) - r.optimal_duration) / r.optimal_duration * 100.0)
        .collect();
    let vio: Vec<f64> = ok
        .iter()
        .map(|r| ((util(r) - 1.0) * 100.0).max(0.0))
        .collect();
    let within = vio.iter().filter(|v| **v <= margin * 100.0 + 1e-9).count();
    Row {
        variant: variant.into(),
        time_subopt_ms: MeanMax::of(&ms),
        subopt_pct: MeanMax::of(&pct),
        torque_violation_pct: MeanMax::of(&vio),
        within_margin_pct: if ok.is_empty() {
            f64::NAN
        } else {
            100.0 * within as f64 / ok.len() as f64
        },
        count: ok.len(),
    }
}

/// Plans every solved reference with `planner`: raw prediction and shipped plan, with the
/// single-thread latency of the shipped plan.
pub fn plan_references(planner: &Planner, refs: &[Reference]) -> Result<Vec<QueryResult>> {
    let d = planner.robot().nv;
    let raw = raw_planner(planner)?;
    let to_limit = Planner::from_trained(planner.model().clone())?.with_settings(PlanSettings {
        time_scaling: TimeScaling::ToLimit,
        ..planner.settings().clone()
    })?;
    let mut scratch = planner.scratch();
    let mut out = planner.output();
    let mut results = Vec::new();
    for r in refs.iter().filter(|r| r.solved) {
        let (raw_duration, raw_util) = raw_of(&raw, &r.x, d);
        let input = input_of(&r.x, d);
        let shipped = planner.plan_into(&input, &mut scratch, &mut out);
        let mut q = QueryResult {
            x: r.x.clone(),
            optimal_duration: r.duration,
            optimal_ms: r.solve_ms,
            optimal_iterations: r.iterations,
            optimal_peak_utilization: r.peak_utilization,
            raw_duration,
            raw_peak_utilization: raw_util,
            nominal_raw_duration: f64::NAN,
            nominal_raw_peak_utilization: f64::NAN,
            limit_duration: f64::NAN,
            limit_peak_utilization: f64::NAN,
            limit_correction: f64::NAN,
            speed_correction: f64::NAN,
            torque_correction: f64::NAN,
            plan_cpu_us: f64::NAN,
            plan_duration: f64::NAN,
            plan_peak_utilization: f64::NAN,
            time_scaling: f64::NAN,
            novelty: f64::NAN,
            flagged: shipped.is_err(),
            plan_us: f64::NAN,
            ruckig_duration: f64::NAN,
            ruckig_peak_utilization: f64::NAN,
            ruckig_us: f64::NAN,
            error: None,
        };
        if let Ok(p) = to_limit.plan(&input) {
            q.limit_duration = p.duration;
            q.limit_peak_utilization = p.peak_torque_utilization;
        }
        match shipped {
            Ok(()) => {
                q.plan_duration = out.duration;
                q.plan_peak_utilization = out.peak_torque_utilization;
                q.time_scaling = out.time_scaling;
                q.limit_correction = out.limit_correction;
                q.speed_correction = out.speed_correction;
                q.torque_correction = out.torque_correction;
                q.novelty = out.novelty;
                q.flagged = !out.warnings.is_empty();
            }
            Err(e) => q.error = Some(e.to_string()),
        }
        results.push(q);
    }
    // Latency: the shipped planner alone over the queries, as a server would run it (the loop
    // above interleaves three planners, whose weights would evict each other from the cache).
    for q in results.iter_mut() {
        let input = input_of(&q.x, d);
        let c0 = thread_cpu_time();
        let r = planner.plan_into(&input, &mut scratch, &mut out);
        let cpu_us = (thread_cpu_time() - c0) * 1e6;
        if r.is_ok() {
            q.plan_us = out.calculation_duration;
            q.plan_cpu_us = cpu_us;
        }
    }
    Ok(results)
}

/// Flagged by the planner: a warning or a refusal.
fn flagged(r: &Result<PlanOutput, tomp_planner::PlanError>) -> bool {
    match r {
        Ok(p) => !p.warnings.is_empty(),
        Err(_) => true,
    }
}

/// Runs the evaluation of `planner` (and of `nominal`, the model trained on nominal limits).
pub fn evaluate(
    l: &Loaded,
    planner: &Planner,
    nominal: Option<&Planner>,
    o: &EvalOptions,
) -> Result<Eval> {
    let queries = test_queries(l, o.count, o.seed)?;
    let d = l.model.nv;
    let refs = references(l, &queries, o.seed, o.reference.as_deref(), o.quiet)?;
    let mut results = plan_references(planner, &refs)?;
    let margin = planner.settings().torque_margin;
    if let Some(nom) = nominal {
        let raw = raw_planner(nom)?;
        for r in &mut results {
            (r.nominal_raw_duration, r.nominal_raw_peak_utilization) = raw_of(&raw, &r.x, d);
        }
    }
    let ts = planner.model().torque_scale;
    let mut rows = Vec::new();
    if nominal.is_some() {
        rows.push(row_of(
            "no_intervention",
            &results,
            margin,
            &|r| r.nominal_raw_duration,
            &|r| r.nominal_raw_peak_utilization,
        ));
    }
    let raw_name = if ts < 1.0 {
        "backoff"
    } else {
        "no_intervention"
    };
    type Pick = fn(&QueryResult) -> f64;
    let mut variants: Vec<(&str, Pick, Pick)> = Vec::new();
    if !(nominal.is_some() && raw_name == "no_intervention") {
        variants.push((raw_name, |r| r.raw_duration, |r| r.raw_peak_utilization));
    }
    variants.push(("prolong", |r| r.plan_duration, |r| r.plan_peak_utilization));
    variants.push((
        "scale_to_limit",
        |r| r.limit_duration,
        |r| r.limit_peak_utilization,
    ));
    for (name, dur, util) in variants {
        rows.push(row_of(name, &results, margin, &dur, &util));
    }

    // Ruckig baseline, tuned on the test queries as the paper did.
    let ruckig_report = if o.ruckig {
        Some(ruckig_baseline(l, planner, &mut results, margin)?)
    } else {
        None
    };

    // Fig. 3: one query at the heaviest payload, re-solved for its samples.
    let heaviest = l
        .scenario
        .payloads
        .masses_kg
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let limits = planner.torque_limits().to_vec();
    let mut example = None;
    if let Some(r) = results
        .iter()
        .find(|r| r.x[2 * d] == heaviest && r.error.is_none())
    {
        let nominal_settings = l.optimal_settings(1.0)?;
        let mut dy = l.optimal_dynamics()?;
        let mut ws = Workspace::new(d, &nominal_settings);
        let (_, sol) = pipeline::solve_record(
            &mut dy,
            &mut ws,
            &nominal_settings,
            &r.x,
            l.payload_com(),
            0.004,
            (&l.model.lower, &l.model.upper),
            0.0,
        );
        if let Some(sol) = sol.filter(|s| s.status == Status::Solved) {
            let smp = sol.trajectory.sample(&mut dy, 0.004);
            let optimal = traj_of(smp.t, smp.q, smp.qd, smp.qdd, &smp.tau, &limits);
            let p = planner.plan(&input_of(&r.x, d))?;
            example = Some(Example {
                x: r.x.clone(),
                optimal,
                learned: rows_of(&p, d, &limits),
            });
        }
    }

    let warm_start = if o.warm_start > 0 {
        Some(warm_start(l, planner, &results, o.warm_start, o.quiet)?)
    } else {
        None
    };
    let outside = if o.outside > 0 {
        Some(outside(l, planner, &results, o.outside, o.seed, o.quiet)?)
    } else {
        None
    };

    let refused = results.iter().filter(|r| r.error.is_some()).count();
    let lat: Vec<f64> = results.iter().map(|r| r.plan_us).collect();
    Ok(Eval {
        scenario: l.scenario.name.clone(),
        test_queries: o.count,
        evaluated: results.len(),
        model_torque_scale: ts,
        rows,
        plan_latency_us: latency(&lat),
        plan_latency_cpu_us: latency(&results.iter().map(|r| r.plan_cpu_us).collect::<Vec<_>>()),
        optimal_solve_ms: latency(&results.iter().map(|r| r.optimal_ms).collect::<Vec<_>>()),
        refused,
        ruckig: ruckig_report,
        active_learning: None,
        warm_start,
        outside,
        queries: results,
        example,
    })
}

fn ruckig_baseline(
    l: &Loaded,
    planner: &Planner,
    results: &mut [QueryResult],
    margin: f64,
) -> Result<RuckigReport> {
    let d = l.model.nv;
    let robot = planner.robot().clone();
    let opt = l.optimal_settings(1.0)?;
    let jerk: Vec<f64> = (0..d).map(|j| opt.jerk_limit_of(j)).collect();
    let heaviest = l
        .scenario
        .payloads
        .masses_kg
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let qs: Vec<(Vec<f64>, Vec<f64>, tomp_dynamics::Payload)> = results
        .iter()
        .map(|r| {
            (
                r.x[..d].to_vec(),
                r.x[d..2 * d].to_vec(),
                l.payload(r.x[2 * d]),
            )
        })
        .collect();
    let tuning = ruckig::tune(
        &robot,
        planner.velocity_limits(),
        &jerk,
        &l.payload(heaviest),
        &qs,
        margin,
        0.004,
    )?;
    let mut b = Baseline::new(&robot, &tuning.limits, 0.004);
    let mut vio = Vec::new();
    let mut us = Vec::new();
    let (mut to_learned, mut n_learned, mut to_opt) = (0.0, 0usize, 0.0);
    let (mut to_scaled, mut n_scaled) = (0.0, 0usize);
    for (r, (a, z, p)) in results.iter_mut().zip(&qs) {
        // Warm the cache once, then time (the first call of a fresh input pays page faults).
        let o = b.plan(a, z, p)?;
        r.ruckig_duration = o.duration;
        r.ruckig_peak_utilization = o.peak_utilization;
        r.ruckig_us = o.compute_us;
        us.push(o.compute_us);
        vio.push(((o.peak_utilization - 1.0) * 100.0).max(0.0));
        to_opt += o.duration / r.optimal_duration;
        if r.plan_duration.is_finite() {
            to_learned += o.duration / r.plan_duration;
            n_learned += 1;
        }
        if r.limit_duration.is_finite() {
            to_scaled += o.duration / r.limit_duration;
            n_scaled += 1;
        }
    }
    let within = vio.iter().filter(|v| **v <= margin * 100.0 + 1e-9).count();
    Ok(RuckigReport {
        accel_limits: tuning.limits.acceleration.clone(),
        tuning,
        mean_duration_ratio_to_learned: to_learned / n_learned.max(1) as f64,
        mean_duration_ratio_to_learned_scaled: to_scaled / n_scaled.max(1) as f64,
        mean_duration_ratio_to_optimal: to_opt / results.len().max(1) as f64,
        torque_violation_pct: MeanMax::of(&vio),
        within_margin_pct: 100.0 * within as f64 / vio.len().max(1) as f64,
        compute_us: latency(&us),
    })
}

fn warm_start(
    l: &Loaded,
    planner: &Planner,
    results: &[QueryResult],
    n: usize,
    quiet: bool,
) -> Result<WarmStart> {
    let d = l.model.nv;
    let settings = l.optimal_settings(1.0)?;
    let mut dy = l.optimal_dynamics()?;
    let mut ws = Workspace::new(d, &settings);
    let (lower, upper) = (l.model.lower.clone(), l.model.upper.clone());
    let picked: Vec<&QueryResult> = results
        .iter()
        .filter(|r| r.error.is_none())
        .take(n)
        .collect();
    let b = bar(quiet, picked.len(), "warm start");
    let (mut cold_ms, mut warm_ms, mut cold_it, mut warm_it, mut diff) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut failures = 0;
    let knots = settings.intervals;
    for r in picked {
        b.inc(1);
        let (q0, q1) = (&r.x[..d], &r.x[d..2 * d]);
        dy.model.lower.copy_from_slice(&lower);
        dy.model.upper.copy_from_slice(&upper);
        dy.set_payload(r.x[2 * d], l.payload_com())?;
        let t = Instant::now();
        let cold = ws.solve(&mut dy, q0, q1, &settings)?;
        let cold_t = t.elapsed().as_secs_f64() * 1e3;
        if cold.status != Status::Solved {
            continue;
        }
        // The learned prediction (as shipped) on the solver's knots.
        let p = planner.plan(&input_of(&r.x, d))?;
        let dur = p.duration;
        let (mut q, mut qd, mut qdd) = (vec![], vec![], vec![]);
        let (mut a, mut v, mut c) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        for k in 0..=knots {
            let t = dur * k as f64 / knots as f64;
            p.trajectory.at_time_into(t, &mut a, &mut v, &mut c);
            q.extend_from_slice(&a);
            qd.extend_from_slice(&v);
            qdd.extend_from_slice(&c);
        }
        let guess = tomp_optimal::Trajectory::from_knots(dur, d, q, qd, qdd)
            .context("learned trajectory on the knots")?;
        let t = Instant::now();
        let warm = ws.solve_from(&mut dy, q0, q1, &guess, &settings)?;
        let warm_t = t.elapsed().as_secs_f64() * 1e3;
        if warm.status != Status::Solved {
            failures += 1;
            continue;
        }
        cold_ms.push(cold_t);
        warm_ms.push(warm_t);
        cold_it.push(cold.iterations as f64);
        warm_it.push(warm.iterations as f64);
        diff.push(
            ((warm.trajectory.duration - cold.trajectory.duration) / cold.trajectory.duration
                * 100.0)
                .abs(),
        );
    }
    b.finish_and_clear();
    Ok(WarmStart {
        queries: cold_ms.len(),
        cold_ms: latency(&cold_ms),
        warm_ms: latency(&warm_ms),
        cold_iterations: MeanMax::of(&cold_it),
        warm_iterations: MeanMax::of(&warm_it),
        duration_difference_pct: MeanMax::of(&diff),
        warm_failures: failures,
    })
}

fn outside(
    l: &Loaded,
    planner: &Planner,
    results: &[QueryResult],
    n: usize,
    seed: u64,
    quiet: bool,
) -> Result<Outside> {
    let d = l.model.nv;
    // Both boxes moved forward by a little more than their size: no point inside the trained boxes.
    let shift = l.scenario.regions[0].size[0] + 0.03;
    let offset = [shift, 0.0, 0.0];
    let queries = queries_around(l, n, !seed, offset)?;
    let refs = references(l, &queries, seed, None, quiet)?;
    let mut out = Vec::new();
    for r in &refs {
        let p = planner.plan(&input_of(&r.x, d));
        out.push(OutsideQuery {
            x: r.x.clone(),
            novelty: p.as_ref().map_or(f64::NAN, |p| p.novelty),
            flagged: flagged(&p),
            plan_duration: p.as_ref().map_or(f64::NAN, |p| p.duration),
            optimal_duration: r.duration,
            error: p.as_ref().err().map(|e| e.to_string()),
        });
    }
    let pct = |v: &[bool]| 100.0 * v.iter().filter(|b| **b).count() as f64 / v.len().max(1) as f64;
    let in_box: Vec<bool> = results.iter().map(|r| r.flagged).collect();
    let sub = |only_unflagged: bool| {
        let v: Vec<f64> = out
            .iter()
            .filter(|q| q.plan_duration.is_finite() && q.optimal_duration.is_finite())
            .filter(|q| !(only_unflagged && q.flagged))
            .map(|q| (q.plan_duration - q.optimal_duration) / q.optimal_duration * 100.0)
            .collect();
        MeanMax::of(&v)
    };
    let finite = |v: Vec<f64>| v.into_iter().filter(|x| x.is_finite()).collect::<Vec<_>>();
    Ok(Outside {
        offset_m: offset,
        flagged_pct: pct(&out.iter().map(|q| q.flagged).collect::<Vec<_>>()),
        in_box_flagged_pct: pct(&in_box),
        novelty: MeanMax::of(&finite(out.iter().map(|q| q.novelty).collect())),
        in_box_novelty: MeanMax::of(&finite(results.iter().map(|r| r.novelty).collect())),
        subopt_pct: sub(false),
        unflagged_subopt_pct: sub(true),
        queries: out,
    })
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
    }
}

/// Runs `tomp eval`.
pub fn run(a: &EvalArgs) -> Result<()> {
    let l = pipeline::load(&a.scenario)?;
    let load = |p: &Path| Planner::load(p).with_context(|| format!("loading {}", p.display()));
    let mut planner = load(&a.model)?;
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
    let o = EvalOptions {
        count: a.test_queries,
        seed: a.seed,
        reference: a.reference.clone(),
        ruckig: a.ruckig,
        warm_start: a.warm_start,
        outside: a.outside,
        quiet: a.quiet,
    };
    let mut e = evaluate(&l, &planner, nominal.as_ref(), &o)?;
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
