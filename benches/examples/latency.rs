//! Plan latency distribution of a trained model on a fixed list of queries: every query planned
//! `REPS` times on one thread with a pooled scratch and output, thread CPU time and wall time per
//! call, median / p99 / max over all calls, plus what the plans did (corrections, sources).
//! Criterion's benches report means of a cycle of queries; a controller cares about the tail.
//!
//! ```text
//! cargo run --release -p tomp-benches --example latency -- MODEL EVAL_JSON [COUNT] [REPS] [K] [RAMP]
//! ```
//!
//! `EVAL_JSON` is `tomp eval --json`'s output (its `queries[].x` are the test queries: start,
//! goal, payload mass); `COUNT` (default all) takes the first ones, `REPS` (default 3) repeats
//! the whole list, `K` keeps only the model's first `K` principal-component scores
//! ([`tomp_planner::TrainedModel::keep_components`]; `-` keeps them all), `RAMP` sets
//! [`tomp_planner::PlanSettings::slowdown_ramp`] (0: uniform time scaling only). Prints one JSON
//! object: all calls, then the learned plans and the optimal fallback's separately, and the five
//! slowest calls (query index, repetition), and what the learned plans did on average
//! ([`tomp_planner::PlanWork`]: all of them, the slowest 10 % and 1 %). With the environment
//! variable `TOMP_LATENCY_DURATIONS=FILE` it also writes the plan durations of the first
//! repetition (JSON array, `null` for an error), to compare two builds plan by plan;
//! `TOMP_LATENCY_TIMES=FILE` their thread CPU, `TOMP_LATENCY_PLANS=FILE` what each did (thread
//! CPU, [`tomp_planner::PlanWork`], corrections, time scaling, warp segments).
//!
//! A shared machine has phases in which every plan is slower (on the 2-core KVM machine of
//! BENCHMARKS.md, 1.3-2x slower for seconds at a time). With `TOMP_LATENCY_GAUGE=Q`
//! query `Q` is planned again after every call, as a gauge of the machine's speed at that moment
//! (not counted in the statistics): the report adds the gauge relative to its fast time and the
//! learned plans' times normalised by it ([`tomp_pipeline::eval::normalise_by_gauge`], as `tomp
//! eval` does). A run in a slow phase from start to end has no fast phase to compare with:
//! `TOMP_LATENCY_GAUGE_FAST=US` takes the gauge's fast time from an earlier run instead.

use std::time::Instant;
use tomp_planner::clock::thread_cpu_time;
use tomp_planner::{PlanInput, Planner, Source};

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, queries, rest @ ..] = &args[..] else {
        return Err("usage: latency MODEL EVAL_JSON [COUNT] [REPS] [K] [RAMP]".into());
    };
    let count: Option<usize> = rest.first().map(|s| s.parse()).transpose()?;
    let reps: usize = rest.get(1).map(|s| s.parse()).transpose()?.unwrap_or(3);
    let components: Option<usize> = rest
        .get(2)
        .filter(|s| s.as_str() != "-")
        .map(|s| s.parse())
        .transpose()?;
    let ramp: Option<f64> = rest.get(3).map(|s| s.parse()).transpose()?;
    let (_, mut trained) = tomp_planner::TrainedModel::load(model)?;
    if let Some(k) = components {
        let rms = trained.keep_components(k)?;
        eprintln!("kept {k} components (added RMS reconstruction error {rms:.2e} weight std)");
    }
    let mut planner = Planner::from_trained(trained)?;
    if let Some(r) = ramp {
        let settings = tomp_planner::PlanSettings {
            slowdown_ramp: r,
            ..planner.settings().clone()
        };
        planner = planner.with_settings(settings)?;
    }
    // Other settings for an experiment: `TOMP_LATENCY_SETTINGS` holds a TOML table of
    // `PlanSettings` fields (the others keep their defaults).
    if let Ok(text) = std::env::var("TOMP_LATENCY_SETTINGS") {
        let mut table = toml::Table::try_from(planner.settings())?;
        table.extend(text.parse::<toml::Table>()?);
        let settings: tomp_planner::PlanSettings = table.try_into()?;
        planner = planner.with_settings(settings)?;
    }
    let d = planner.robot().nv;
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(queries)?)?;
    let list = doc["queries"]
        .as_array()
        .ok_or_else(|| format!("{queries}: no `queries` array"))?;
    let mut inputs = Vec::new();
    for (i, q) in list.iter().take(count.unwrap_or(usize::MAX)).enumerate() {
        let x: Vec<f64> = q["x"]
            .as_array()
            .ok_or_else(|| format!("{queries}: queries[{i}] has no `x`"))?
            .iter()
            .map(|v| v.as_f64().ok_or("non-numeric x"))
            .collect::<Result<_, _>>()?;
        if x.len() != 2 * d + 1 {
            return Err(format!(
                "{queries}: queries[{i}].x has {} values, not {}",
                x.len(),
                2 * d + 1
            )
            .into());
        }
        inputs.push(PlanInput::new(
            x[..d].to_vec(),
            x[d..2 * d].to_vec(),
            x[2 * d],
        ));
    }
    let gauge: Option<usize> = std::env::var("TOMP_LATENCY_GAUGE")
        .ok()
        .map(|v| v.parse())
        .transpose()?;
    if let Some(g) = gauge
        && g >= inputs.len()
    {
        return Err(format!("TOMP_LATENCY_GAUGE={g}: only {} queries", inputs.len()).into());
    }
    let mut scratch = planner.scratch();
    let mut out = planner.output();
    // Thread CPU of the gauge plan after each call, and of each call if it was a learned plan
    // (NaN otherwise), for the normalisation.
    let mut gauges: Vec<f64> = Vec::new();
    let (mut gauge_scratch, mut gauge_out) = (planner.scratch(), planner.output());
    let mut learned_or_nan: Vec<f64> = Vec::new();
    let (mut cpu, mut wall) = (Vec::new(), Vec::new());
    // Thread CPU of the learned plans alone, and of the optimal fallback's.
    let (mut learned_cpu, mut fallback_cpu) = (Vec::new(), Vec::new());
    let mut warped = 0usize;
    let (mut speed, mut limit, mut torque, mut scaled, mut optimal, mut errors) =
        (0, 0, 0, 0, 0, 0);
    // (thread CPU, query index, repetition) of every call, for the slowest ones.
    let mut calls: Vec<(f64, usize, usize)> = Vec::new();
    // (thread CPU, work) of every learned call, for what the slow ones did.
    let mut works: Vec<(f64, tomp_planner::PlanWork)> = Vec::new();
    // Durations of the first repetition (NaN: an error), written to `TOMP_LATENCY_DURATIONS`.
    let mut durations = Vec::new();
    // Thread CPU of the first repetition, written to `TOMP_LATENCY_TIMES`.
    let mut first_cpu = Vec::new();
    // What each plan of the first repetition did, written to `TOMP_LATENCY_PLANS`.
    let mut plans = Vec::new();
    // Why queries went to the fallback, or failed (the start of the reason), with their count.
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for rep in 0..reps {
        for (qi, input) in inputs.iter().enumerate() {
            let (c0, w0) = (thread_cpu_time(), Instant::now());
            let r = planner.plan_into(input, &mut scratch, &mut out);
            wall.push(w0.elapsed().as_secs_f64() * 1e6);
            let c = (thread_cpu_time() - c0) * 1e6;
            cpu.push(c);
            calls.push((c, qi, rep));
            match (&r, out.source) {
                (Ok(()), Source::Optimal) => fallback_cpu.push(c),
                (Ok(()), _) => {
                    learned_cpu.push(c);
                    works.push((c, out.work));
                }
                _ => {}
            }
            if let Some(g) = gauge {
                let learned = r.is_ok() && out.source != Source::Optimal;
                learned_or_nan.push(if learned { c } else { f64::NAN });
                // Planned into its own buffers: the call's output is still read below.
                let g0 = thread_cpu_time();
                let _ = planner.plan_into(&inputs[g], &mut gauge_scratch, &mut gauge_out);
                gauges.push((thread_cpu_time() - g0) * 1e6);
            }
            if rep > 0 {
                continue;
            }
            durations.push(if r.is_ok() { out.duration } else { f64::NAN });
            first_cpu.push(c);
            plans.push(serde_json::json!({
                "cpu_us": c,
                "work": out.work,
                "speed_correction": out.speed_correction,
                "limit_correction": out.limit_correction,
                "torque_correction": out.torque_correction,
                "time_scaling": out.time_scaling,
                "warp_segments": out.time_warp.segments.len(),
                "ok": r.is_ok(),
            }));
            let reason = match &r {
                Err(e) => Some(e.to_string()),
                Ok(()) => out.fallback_reason.clone(),
            };
            if let Some(why) = reason {
                let key: String = why
                    .chars()
                    .take(
                        std::env::var("TOMP_LATENCY_REASON_CHARS")
                            .ok()
                            .and_then(|v| v.parse().ok())
                            .unwrap_or(48),
                    )
                    .collect();
                *reasons.entry(key).or_default() += 1;
            }
            match r {
                Err(_) => errors += 1,
                Ok(()) => {
                    speed += usize::from(out.speed_correction > 0.0);
                    limit += usize::from(out.limit_correction > 0.0);
                    torque += usize::from(out.torque_correction > 0.0);
                    scaled += usize::from(out.time_scaling > 1.0);
                    warped += usize::from(!out.time_warp.is_empty());
                    optimal += usize::from(out.source == Source::Optimal);
                }
            }
        }
    }
    if let Ok(path) = std::env::var("TOMP_LATENCY_DURATIONS") {
        std::fs::write(&path, serde_json::to_string(&durations)?)?;
    }
    if let Ok(path) = std::env::var("TOMP_LATENCY_PLANS") {
        std::fs::write(&path, serde_json::to_string(&plans)?)?;
    }
    if let Ok(path) = std::env::var("TOMP_LATENCY_TIMES") {
        std::fs::write(&path, serde_json::to_string(&first_cpu)?)?;
    }
    let fast = match std::env::var("TOMP_LATENCY_GAUGE_FAST") {
        Ok(v) => match v.parse::<f64>() {
            Ok(f) if f > 0.0 && f.is_finite() => Some(f),
            _ => return Err(format!("TOMP_LATENCY_GAUGE_FAST={v}: not a time > 0").into()),
        },
        Err(_) => None,
    };
    let gauge_report = gauge
        .and_then(|g| tomp_pipeline::eval::normalise_by_gauge(g, &learned_or_nan, &gauges, fast));
    for v in [&mut cpu, &mut wall, &mut learned_cpu, &mut fallback_cpu] {
        v.sort_by(f64::total_cmp);
    }
    calls.sort_by(|a, b| b.0.total_cmp(&a.0));
    let slowest: Vec<_> = calls
        .iter()
        .take(5)
        .map(|&(c, q, r)| serde_json::json!({"cpu_us": c, "query": q, "rep": r}))
        .collect();
    let stats = |v: &[f64]| {
        if v.is_empty() {
            return serde_json::Value::Null;
        }
        serde_json::json!({
            "median": quantile(v, 0.5),
            "p99": quantile(v, 0.99),
            "max": v[v.len() - 1],
            "calls": v.len(),
        })
    };
    // Mean work of the learned calls by latency band: all, the slowest 10 % and 1 %.
    works.sort_by(|a, b| b.0.total_cmp(&a.0));
    let band = |frac: f64| {
        let n = ((works.len() as f64 * frac).ceil() as usize).clamp(1, works.len().max(1));
        let w = &works[..n.min(works.len())];
        let mean = |f: &dyn Fn(&tomp_planner::PlanWork) -> u32| {
            w.iter().map(|(_, x)| f64::from(f(x))).sum::<f64>() / w.len().max(1) as f64
        };
        serde_json::json!({
            "calls": w.len(),
            "cpu_us": w.iter().map(|x| x.0).sum::<f64>() / w.len().max(1) as f64,
            "decodes": mean(&|x| x.decodes),
            "integrations": mean(&|x| x.integrations),
            "corrections": mean(&|x| x.corrections),
            "between_checks": mean(&|x| x.between_checks),
            "full_checks": mean(&|x| x.full_checks),
            "splits": mean(&|x| x.splits),
            "dynamics_states": mean(&|x| x.dynamics_states),
        })
    };
    let work =
        serde_json::json!({"all": band(1.0), "slowest_10pc": band(0.1), "slowest_1pc": band(0.01)});
    let report = serde_json::json!({
        "work": work,
        "model": model,
        "queries": inputs.len(),
        "reps": reps,
        "cpu_us": stats(&cpu),
        "wall_us": stats(&wall),
        "learned_cpu_us": stats(&learned_cpu),
        "fallback_cpu_us": stats(&fallback_cpu),
        "gauge": gauge_report,
        "speed_correction": speed,
        "limit_correction": limit,
        "torque_correction": torque,
        "time_scaled": scaled,
        "locally_slowed": warped,
        "optimal_fallback": optimal,
        "errors": errors,
        "fallback_or_error_reasons": reasons,
        "slowest": slowest,
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
