//! The evaluation's results: rows, per-query results, baselines, latency statistics.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What [`super::evaluate`] does besides the main rows.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// Number of test queries (drawn at random; ignored with [`EvalOptions::queries`]).
    pub count: usize,
    /// The test queries themselves, x = (q_start, q_goal, mass) each (for example from an
    /// independent IK, [`super::read_queries`]); `None`: drawn in the boxes.
    pub queries: Option<Vec<Vec<f64>>>,
    /// Measurement noise on every start joint (rad, >= 0): each is moved by a uniform draw in
    /// `[-start_noise, start_noise]`, as a start read from encoders is, before anything is
    /// planned or solved; 0 asks from the exact poses. Default [`DEFAULT_START_NOISE`].
    pub start_noise: f64,
    /// Seed of the test queries.
    pub seed: u64,
    /// Reference cache file.
    pub reference: Option<PathBuf>,
    /// Tune and evaluate Ruckig.
    pub ruckig: bool,
    /// Evaluate the TOPP-RA straight-line baseline (unlimited and jerk-limited).
    pub topp: bool,
    /// Warm-start experiment size.
    pub warm_start: usize,
    /// Outside-the-boxes queries.
    pub outside: usize,
}

/// The default [`EvalOptions::start_noise`] (rad): an encoder's noise and quantisation.
pub const DEFAULT_START_NOISE: f64 = 1e-5;

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            count: 0,
            queries: None,
            start_noise: DEFAULT_START_NOISE,
            seed: 0,
            reference: None,
            ruckig: false,
            topp: false,
            warm_start: 0,
            outside: 0,
        }
    }
}

/// The test queries asked with a start perturbed by measurement noise, against the same
/// queries asked from the exact start ([`EvalOptions::start_noise`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StartNoise {
    /// Amplitude of the uniform noise on every start joint (rad).
    pub amplitude_rad: f64,
    /// Queries compared (those the optimal reference solved).
    pub queries: usize,
    /// Perturbed queries answered by the learned model (`source` learned).
    pub learned: usize,
    /// The same queries from the exact start answered by the learned model.
    pub learned_unperturbed: usize,
    /// Queries learned both ways (the durations compared).
    pub compared: usize,
    /// |T(perturbed) - T(exact)| / T(exact) over those (%).
    pub duration_change_pct: MeanMax,
    /// Of those, how many changed by at most 0.1 %.
    pub within_0_1_pct: usize,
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
    /// Plan scaled to the torque limit both ways ([`tomp_planner::TimeScaling::ToLimit`]): duration (s), NaN
    /// when refused.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub limit_duration: f64,
    /// Its peak torque utilisation.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub limit_peak_utilization: f64,
    /// Thread CPU time of the shipped plan (µs), NaN when refused.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub plan_cpu_us: f64,
    /// Thread CPU time of the gauge plan (the first learned query again) right after this one
    /// (µs; [`Eval::machine_gauge`]).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub gauge_cpu_us: f64,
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
    /// What produced the shipped plan (`learned`, `optimal` for the fallback, `at_rest`).
    #[serde(default)]
    pub plan_source: tomp_planner::Source,
    /// TOPP-RA on the straight line, no jerk bound: duration (s), NaN without the baseline.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub topp_duration: f64,
    /// TOPP-RA on the straight line with the jerk bound: duration (s).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub topp_jerk_duration: f64,
    /// Its peak torque utilisation at the 1 kHz exact-friction check.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub topp_jerk_peak_utilization: f64,
    /// Its compute time (µs).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub topp_jerk_us: f64,
    /// Planner error, if it refused.
    pub error: Option<String>,
}

fn nan() -> f64 {
    f64::NAN
}

/// JSON has no NaN: serde_json writes it as `null`; read `null` back as NaN.
pub(crate) fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The Ruckig baseline's results.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RuckigReport {
    /// Tuned acceleration limits per joint (rad/s^2).
    pub accel_limits: Vec<f64>,
    /// The tuning (reference accelerations, worst-case and final scales, all limits).
    pub tuning: crate::ruckig::Tuning,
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
    /// Duration of the learned plan with the fallback off (warnings only, the planner before
    /// the fallback existed) (s), NaN when refused.
    #[serde(deserialize_with = "f64_or_nan")]
    pub plan_duration: f64,
    /// Thread CPU time of that learned plan (µs).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub plan_cpu_us: f64,
    /// Duration of the shipped plan (fallback on) (s), NaN when refused.
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub shipped_duration: f64,
    /// What produced the shipped plan.
    #[serde(default)]
    pub shipped_source: tomp_planner::Source,
    /// Thread CPU time of the shipped plan (µs).
    #[serde(default = "nan", deserialize_with = "f64_or_nan")]
    pub shipped_cpu_us: f64,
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
    /// Sub-optimality of the shipped outside plans (fallback on) (%).
    #[serde(default)]
    pub shipped_subopt_pct: MeanMax,
    /// Share of the outside queries the fallback answered (%).
    #[serde(default)]
    pub fallback_pct: f64,
    /// Thread CPU time of the learned outside plans (fallback off) (µs).
    #[serde(default)]
    pub learned_cpu_us: Latency,
    /// Thread CPU time of the fallback's plans (µs).
    #[serde(default)]
    pub fallback_cpu_us: Latency,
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
    /// The machine's speed during that measurement (the first learned query planned again after
    /// every call) and the learned plans' thread CPU divided by it (`eval::gauge`).
    #[serde(default)]
    pub machine_gauge: Option<super::gauge::Gauge>,
    /// Optimal planner solve time (ms).
    pub optimal_solve_ms: Latency,
    /// Queries the planner refused (error), with reasons.
    pub refused: usize,
    /// Queries the shipped planner answered with the optimal fallback.
    #[serde(default)]
    pub fallback: usize,
    /// Thread CPU time of the fallback's plans (µs); the latency rows above count learned plans
    /// only.
    #[serde(default)]
    pub fallback_latency_cpu_us: Latency,
    /// The Ruckig baseline.
    #[serde(default)]
    pub ruckig: Option<RuckigReport>,
    /// The active-learning sweep (`tomp sweep`).
    #[serde(default)]
    pub active_learning: Option<serde_json::Value>,
    /// The TOPP-RA straight-line baseline.
    #[serde(default)]
    pub topp: Option<super::topp::ToppReport>,
    /// Warm start against cold start.
    #[serde(default)]
    pub warm_start: Option<WarmStart>,
    /// Queries outside the boxes.
    #[serde(default)]
    pub outside: Option<Outside>,
    /// The test queries' start noise and what it changed.
    #[serde(default)]
    pub start_noise: Option<StartNoise>,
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
