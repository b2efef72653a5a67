//! Planning the references with the learned planner, and the rows of Table 1.

use super::reference::Reference;
use super::report::{MeanMax, QueryResult, Row, Traj};
use crate::error::Result;
use tomp_planner::clock::thread_cpu_time;
use tomp_planner::{Fallback, PlanInput, PlanOutput, PlanSettings, Planner, Source, TimeScaling};

pub(crate) fn traj_of(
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

pub(crate) fn rows_of(p: &PlanOutput, d: usize, limits: &[f64]) -> Traj {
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
/// fraction of a percent), never for torque; uniformly, as in the paper (no local slow-down).
pub fn raw_planner(p: &Planner) -> Result<Planner> {
    Ok(
        Planner::from_trained(p.model().clone())?.with_settings(PlanSettings {
            torque_margin: 1e9,
            time_scaling: TimeScaling::Prolong,
            slowdown_ramp: 0.0,
            fallback: Fallback::Warn,
            ..p.settings().clone()
        })?,
    )
}

/// The plan request of query `x = (q_start, q_goal, mass)`.
pub fn input_of(x: &[f64], d: usize) -> PlanInput {
    PlanInput::new(x[..d].to_vec(), x[d..2 * d].to_vec(), x[2 * d])
}

/// Raw (duration, peak utilisation) of `planner` (made raw by [`raw_planner`]) on `x`.
pub(crate) fn raw_of(raw: &Planner, x: &[f64], d: usize) -> (f64, f64) {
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
            gauge_cpu_us: f64::NAN,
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
            plan_source: Source::Learned,
            topp_duration: f64::NAN,
            topp_jerk_duration: f64::NAN,
            topp_jerk_peak_utilization: f64::NAN,
            topp_jerk_us: f64::NAN,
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
                q.flagged = !out.warnings.is_empty() || out.source == Source::Optimal;
                q.plan_source = out.source;
            }
            Err(e) => q.error = Some(e.to_string()),
        }
        results.push(q);
    }
    // Latency: the shipped planner alone over the queries, as a server would run it (the loop
    // above interleaves three planners, whose weights would evict each other from the cache),
    // each call followed by the gauge (a learned plan planned again, into its own buffers).
    let gauge = gauge_query(&results).map(|i| input_of(&results[i].x, d));
    let (mut gauge_scratch, mut gauge_out) = (planner.scratch(), planner.output());
    for q in results.iter_mut() {
        let input = input_of(&q.x, d);
        let c0 = thread_cpu_time();
        let r = planner.plan_into(&input, &mut scratch, &mut out);
        let cpu_us = (thread_cpu_time() - c0) * 1e6;
        if r.is_ok() {
            q.plan_us = out.calculation_duration;
            q.plan_cpu_us = cpu_us;
        }
        if let Some(g) = &gauge {
            let g0 = thread_cpu_time();
            let _ = planner.plan_into(g, &mut gauge_scratch, &mut gauge_out);
            q.gauge_cpu_us = (thread_cpu_time() - g0) * 1e6;
        }
    }
    Ok(results)
}

/// The query planned again after every timed call as the machine's gauge
/// ([`crate::eval::Gauge`]): the first one the shipped planner answered with a learned plan (a
/// refusal or the optimal fallback would time another code path, the fallback tens of ms).
pub(crate) fn gauge_query(results: &[QueryResult]) -> Option<usize> {
    results
        .iter()
        .position(|q| q.error.is_none() && q.plan_source == Source::Learned)
}

/// Flagged by the planner: a warning or a refusal.
pub(crate) fn flagged(r: &Result<PlanOutput, tomp_planner::PlanError>) -> bool {
    match r {
        Ok(p) => !p.warnings.is_empty(),
        Err(_) => true,
    }
}
