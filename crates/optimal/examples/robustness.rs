//! Solves random IRB 1100 queries on one thread and reports what a user of the ground truth
//! cares about: status counts, first-attempt rate, solve CPU time (median / p99 / max),
//! iterations, and the exact-friction 1 kHz torque peak of every `Solved` trajectory.
//!
//! ```text
//! cargo run --release -p tomp-optimal --example robustness -- [count=1000] [set=mixed] [intervals] [seed=14]
//! ```
//!
//! `set` is `scenario` (box to box in `fixtures/scenarios/fixed.toml`'s boxes), `workspace`
//! (joint vectors uniform within the limits) or `mixed` (alternately); payloads uniform in
//! 0-4 kg, 3 cm along the tool axis. `OUT_JSON=path` writes every query with its duration,
//! status and CPU time (the input of `tools/ipopt_reference.py`); `ROBOT=ur5e` or `ROBOT=panda`
//! solves the workspace set on that fixture robot instead of the IRB 1100; `SLOW_MS=x` prints every
//! solve slower than x ms of CPU; `JERK_PENALTY`, `FRICTION_WINDOW` and `TOL_STEP` override
//! those settings (and `TORQUE_SCALE` the torque scale); `QUERIES=file.json` solves the queries
//! of an `OUT_JSON` file instead of random ones; `PRESET=fine` starts from `Settings::fine()` instead of the default.
#[path = "../benches/box_queries.rs"]
mod box_queries;
#[path = "common/cpu.rs"]
mod cpu;

use box_queries::QuerySet;
use cpu::thread_cpu_ns;
use std::collections::BTreeMap;
use tomp_optimal::{RobotDynamics, Settings, Status, Workspace};

fn pct(v: &[f64], p: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn read_queries(path: &str) -> Vec<tomp_optimal::Query> {
    let text = std::fs::read_to_string(path).expect("QUERIES file");
    let rows: Vec<serde_json::Value> = serde_json::from_str(&text).expect("a JSON list");
    let vec = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .expect("a list")
            .iter()
            .map(|x| x.as_f64().expect("a number"))
            .collect()
    };
    rows.iter()
        .map(|r| {
            let com = r.get("payload_com").map(vec).unwrap_or(vec![0.0; 3]);
            tomp_optimal::Query {
                q_start: vec(&r["q_start"]),
                q_goal: vec(&r["q_goal"]),
                payload_mass: r["payload_mass"].as_f64().expect("payload_mass"),
                payload_com: [com[0], com[1], com[2]],
            }
        })
        .collect()
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let count: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let set = a
        .get(2)
        .map(|s| QuerySet::parse(s).expect("set: scenario | workspace | mixed"))
        .unwrap_or(QuerySet::Mixed);
    let intervals: Option<usize> = a.get(3).and_then(|s| s.parse().ok());
    let seed: u64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(14);
    let slow_ms: f64 = std::env::var("SLOW_MS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::INFINITY);
    let env = |name: &str, default: f64| -> f64 {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    // PRESET=fine starts from Settings::fine() (the intervals argument still applies).
    let d = match std::env::var("PRESET").as_deref() {
        Ok("fine") => Settings::fine(),
        _ => Settings::default(),
    };
    let settings = Settings {
        intervals: intervals.unwrap_or(d.intervals),
        verbose: std::env::var("VERBOSE_SQP").is_ok(),
        jerk_penalty: env("JERK_PENALTY", d.jerk_penalty),
        friction_window: env("FRICTION_WINDOW", d.friction_window),
        tol_step: env("TOL_STEP", d.tol_step),
        torque_scale: env("TORQUE_SCALE", d.torque_scale),
        ..d
    };
    // ONLY=i solves query i alone (with VERBOSE_SQP=1 to watch its SQP).
    let only: Option<usize> = std::env::var("ONLY").ok().and_then(|v| v.parse().ok());
    // ROBOT=ur5e|panda solves workspace queries on another fixture robot (default irb1100).
    let robot_name = std::env::var("ROBOT").unwrap_or_else(|_| "irb1100".into());
    let mut robot = box_queries::fixture(&robot_name).expect("ROBOT: irb1100 | ur5e | panda");
    // QUERIES=file.json solves the queries of an OUT_JSON file instead (q_start, q_goal,
    // payload_mass, payload_com of each), e.g. to re-solve the ones a run found slow.
    let queries = match std::env::var("QUERIES") {
        Ok(path) => read_queries(&path),
        Err(_) => box_queries::queries(&robot.model, set, count, seed),
    };
    let count = queries.len();
    let mut ws = Workspace::new(robot.nv(), &settings);
    let mut status: BTreeMap<String, usize> = BTreeMap::new();
    let (mut cpu, mut iters, mut rows) = (vec![], vec![], vec![]);
    let (mut first, mut worst_tau, mut mean_t) = (0usize, 0.0f64, 0.0);
    let limits = robot.effort_limit().to_vec();
    for (i, q) in queries.iter().enumerate() {
        if only.is_some_and(|o| o != i) {
            continue;
        }
        robot.set_payload(q.payload_mass, q.payload_com).unwrap();
        let c0 = thread_cpu_ns();
        let sol = ws
            .solve(&mut robot, &q.q_start, &q.q_goal, &settings)
            .expect("valid query");
        let ms = match (c0, thread_cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-6,
            _ => sol.solve_time * 1e3,
        };
        cpu.push(ms);
        iters.push(sol.iterations as f64);
        *status.entry(format!("{:?}", sol.status)).or_default() += 1;
        if sol.status == Status::Solved && sol.attempts == 1 {
            first += 1;
        }
        // An independent re-check at 1 kHz (the sampler, not the solver's check): exact friction.
        let smp = sol.trajectory.sample(&mut robot, 1e-3);
        let peak = smp
            .tau
            .iter()
            .flat_map(|t| t.iter().zip(&limits).map(|(x, l)| x.abs() / l))
            .fold(0.0, f64::max);
        if sol.status == Status::Solved {
            worst_tau = worst_tau.max(peak);
        }
        mean_t += sol.trajectory.duration / count as f64;
        if ms > slow_ms || sol.status != Status::Solved {
            println!(
                "{i:5} m {:.2} T {:.4} {:?} it {} ref {} att {} cpu {ms:.1} ms tau {peak:.4} {}",
                q.payload_mass,
                sol.trajectory.duration,
                sol.status,
                sol.iterations,
                sol.refinements,
                sol.attempts,
                sol.message
            );
        }
        rows.push(format!(
            "{{\"q_start\": {:?}, \"q_goal\": {:?}, \"payload_mass\": {}, \"payload_com\": {:?}, \"duration\": {}, \"status\": \"{:?}\", \"attempts\": {}, \"iterations\": {}, \"cpu_ms\": {ms}, \"peak_torque_1khz\": {peak}}}",
            q.q_start,
            q.q_goal,
            q.payload_mass,
            q.payload_com,
            sol.trajectory.duration,
            sol.status,
            sol.attempts,
            sol.iterations
        ));
    }
    let med = pct(&cpu, 0.5);
    println!(
        "{count} {set:?} queries (seed {seed}), N = {}, check {} Hz, friction window {} rad/s, jerk penalty {:e}",
        settings.intervals,
        1.0 / settings.check_dt,
        settings.friction_window,
        settings.jerk_penalty
    );
    println!("status: {status:?}");
    println!(
        "first attempt: {first} / {count} ({:.1} %)",
        100.0 * first as f64 / count as f64
    );
    println!(
        "cpu ms per solve: median {med:.2} p99 {:.2} (p99 / median {:.2}) max {:.2} mean {:.2}",
        pct(&cpu, 0.99),
        pct(&cpu, 0.99) / med,
        pct(&cpu, 1.0),
        cpu.iter().sum::<f64>() / count as f64
    );
    println!(
        "SQP iterations: median {} p99 {} max {}",
        pct(&iters, 0.5),
        pct(&iters, 0.99),
        pct(&iters, 1.0)
    );
    println!(
        "mean duration {mean_t:.5} s; worst exact-friction 1 kHz torque of a Solved trajectory {worst_tau:.5}"
    );
    if let Ok(path) = std::env::var("OUT_JSON") {
        std::fs::write(&path, format!("[{}]\n", rows.join(",\n"))).expect("OUT_JSON");
    }
}
