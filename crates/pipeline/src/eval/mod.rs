//! The evaluation behind Table 1 and Fig. 3-5: the learned planner against the optimal planner
//! (and the Ruckig baseline) on fresh test queries.
//!
//! Test queries are random poses anywhere inside each box (uniform in the volume, one of the
//! region's orientations at random), solved by IK with the scenario's configuration, and a random
//! payload from the scenario's set, so they are not grid points. Every query is solved by the
//! optimal planner with the robot's nominal limits (the reference; cached so that several models
//! share one reference) and planned by the learned planner twice: as trained (no time scaling,
//! the raw prediction's torque is measured) and as shipped (prolonged until within the margin).
//! Optional parts: a model trained on nominal-limit ground truth (the `no_intervention` row), the
//! tuned Ruckig baseline, the optimal planner warm-started from the learned prediction, and
//! queries outside the trained boxes.

mod baselines;
mod gauge;
mod queries;
mod reference;
mod report;
mod rows;
mod topp;

pub use gauge::{Gauge, Spread, normalise as normalise_by_gauge};
pub use queries::{perturb_starts, read_queries, test_queries};
pub use reference::{Reference, references};
pub use report::*;
pub use rows::{input_of, plan_references, raw_planner, row_of};
pub use topp::{ToppReport, ToppVariant, topp_baseline};

use crate::error::{Result, bail};
use crate::progress::Progress;
use crate::scenario::Loaded;
use baselines::{outside, ruckig_baseline, warm_start};
use rows::{raw_of, rows_of, traj_of};
use tomp_optimal::{Status, Workspace};
use tomp_planner::Planner;

/// Runs the evaluation of `planner` (and of `nominal`, the model trained on nominal limits).
pub fn evaluate(
    l: &Loaded,
    planner: &Planner,
    nominal: Option<&Planner>,
    o: &EvalOptions,
    progress: &dyn Progress,
) -> Result<Eval> {
    let d = l.model.nv;
    let exact = exact_queries(l, o, d)?;
    if !(o.start_noise.is_finite() && o.start_noise >= 0.0) {
        bail!("start noise {} rad: must be finite and >= 0", o.start_noise);
    }
    let (lower, upper) = (&l.model.lower[..d], &l.model.upper[..d]);
    let queries = perturb_starts(&exact, lower, upper, o.start_noise, o.seed);
    let refs = references(l, &queries, o.seed, o.reference.as_deref(), progress)?;
    let mut results = plan_references(planner, &refs)?;
    let margin = planner.settings().torque_margin;
    if let Some(nom) = nominal {
        let raw = raw_planner(nom)?;
        for r in &mut results {
            (r.nominal_raw_duration, r.nominal_raw_peak_utilization) = raw_of(&raw, &r.x, d);
        }
    }
    let ts = planner.model().torque_scale;
    let rows = variant_rows(&results, margin, nominal.is_some(), ts);

    // Ruckig baseline, tuned on the test queries as the paper did.
    let ruckig_report = if o.ruckig {
        Some(ruckig_baseline(l, planner, &mut results, margin)?)
    } else {
        None
    };

    let topp = if o.topp {
        progress.start("TOPP-RA baseline", 1);
        let t = topp_baseline(l, planner, &mut results)?;
        progress.finish();
        Some(t)
    } else {
        None
    };

    let example = fig3_example(l, planner, &results, d)?;

    let warm_start = if o.warm_start > 0 {
        Some(warm_start(l, planner, &results, o.warm_start, progress)?)
    } else {
        None
    };
    let outside = if o.outside > 0 {
        Some(outside(l, planner, &results, o.outside, o.seed, progress)?)
    } else {
        None
    };

    let start_noise = if o.start_noise > 0.0 {
        Some(start_noise_report(
            planner,
            &results,
            &queries,
            &exact,
            o.start_noise,
        )?)
    } else {
        None
    };
    let refused = results.iter().filter(|r| r.error.is_some()).count();
    let learned = |r: &&QueryResult| r.plan_source != tomp_planner::Source::Optimal;
    let lat: Vec<f64> = results.iter().filter(learned).map(|r| r.plan_us).collect();
    let fallback: Vec<f64> = results
        .iter()
        .filter(|r| r.plan_source == tomp_planner::Source::Optimal)
        .map(|r| r.plan_cpu_us)
        .collect();
    Ok(Eval {
        scenario: l.scenario.name.clone(),
        test_queries: queries.len(),
        evaluated: results.len(),
        model_torque_scale: ts,
        rows,
        plan_latency_us: latency(&lat),
        plan_latency_cpu_us: latency(
            &results
                .iter()
                .filter(learned)
                .map(|r| r.plan_cpu_us)
                .collect::<Vec<_>>(),
        ),
        machine_gauge: {
            let times: Vec<f64> = results
                .iter()
                .map(|r| if learned(&r) { r.plan_cpu_us } else { f64::NAN })
                .collect();
            let gauges: Vec<f64> = results.iter().map(|r| r.gauge_cpu_us).collect();
            rows::gauge_query(&results).and_then(|g| gauge::normalise(g, &times, &gauges, None))
        },
        fallback: fallback.len(),
        fallback_latency_cpu_us: latency(&fallback),
        optimal_solve_ms: latency(&results.iter().map(|r| r.optimal_ms).collect::<Vec<_>>()),
        refused,
        ruckig: ruckig_report,
        topp,
        active_learning: None,
        warm_start,
        outside,
        start_noise,
        queries: results,
        example,
    })
}

/// The exact test queries: `o.queries` (each checked to have `2 d + 1` numbers) or fresh random
/// ones.
fn exact_queries(l: &Loaded, o: &EvalOptions, d: usize) -> Result<Vec<Vec<f64>>> {
    let exact = match &o.queries {
        Some(q) => {
            if let Some((i, x)) = q.iter().enumerate().find(|(_, x)| x.len() != 2 * d + 1) {
                bail!(
                    "test query {i} has {} numbers, this {d}-joint robot's have {}",
                    x.len(),
                    2 * d + 1
                );
            }
            q.clone()
        }
        None => test_queries(l, o.count, o.seed)?,
    };
    Ok(exact)
}

/// The rows of the variants (`no_intervention` of the nominal model, the raw prediction, then
/// prolonged and scaled to the limit), from the results and the torque margin; `ts` is the
/// model's torque scale.
fn variant_rows(results: &[QueryResult], margin: f64, nominal: bool, ts: f64) -> Vec<Row> {
    let mut rows = Vec::new();
    if nominal {
        rows.push(row_of(
            "no_intervention",
            results,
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
    if !(nominal && raw_name == "no_intervention") {
        variants.push((raw_name, |r| r.raw_duration, |r| r.raw_peak_utilization));
    }
    variants.push(("prolong", |r| r.plan_duration, |r| r.plan_peak_utilization));
    variants.push((
        "scale_to_limit",
        |r| r.limit_duration,
        |r| r.limit_peak_utilization,
    ));
    for (name, dur, util) in variants {
        rows.push(row_of(name, results, margin, &dur, &util));
    }
    rows
}

/// Fig. 3: one query at the heaviest payload, re-solved by the optimal planner for its samples
/// and planned by `planner` (`None` when no such query was solved).
fn fig3_example(
    l: &Loaded,
    planner: &Planner,
    results: &[QueryResult],
    d: usize,
) -> Result<Option<Example>> {
    let heaviest = l.heaviest_payload();
    let limits = planner.torque_limits().to_vec();
    let mut example = None;
    if let Some(r) = results
        .iter()
        .find(|r| r.x[2 * d] == heaviest && r.error.is_none())
    {
        let nominal_settings = l.optimal_settings(1.0)?;
        let mut dy = l.optimal_dynamics()?;
        let mut ws = Workspace::new(d, &nominal_settings);
        let (_, sol) = crate::scenario::solve_record(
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
    Ok(example)
}

/// Each evaluated (perturbed) query planned again from its exact start: how many of either
/// the learned model answered, and how much the noise moved the durations.
fn start_noise_report(
    planner: &Planner,
    results: &[QueryResult],
    perturbed: &[Vec<f64>],
    exact: &[Vec<f64>],
    amplitude: f64,
) -> Result<StartNoise> {
    let d = planner.model().dof;
    let learned = |s: tomp_planner::Source| s != tomp_planner::Source::Optimal;
    let (mut n_learned, mut n_learned_exact) = (0, 0);
    let mut changes = Vec::new();
    for r in results {
        let Some(i) = perturbed.iter().position(|x| *x == r.x) else {
            bail!("an evaluated query is not among the test queries");
        };
        let p_learned = r.error.is_none() && learned(r.plan_source);
        n_learned += usize::from(p_learned);
        if let Ok(p) = planner.plan(&input_of(&exact[i], d))
            && learned(p.source)
        {
            n_learned_exact += 1;
            if p_learned {
                changes.push(100.0 * ((r.plan_duration - p.duration) / p.duration).abs());
            }
        }
    }
    Ok(StartNoise {
        amplitude_rad: amplitude,
        queries: results.len(),
        learned: n_learned,
        learned_unperturbed: n_learned_exact,
        compared: changes.len(),
        within_0_1_pct: changes.iter().filter(|&&c| c <= 0.1).count(),
        duration_change_pct: MeanMax::of(&changes),
    })
}
