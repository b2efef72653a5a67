//! Random moving-start queries on a fixture robot: the accurate preset's durations (the input of
//! `tools/ipopt_reference.py`) and the solve CPU time of moving starts against the same queries
//! from rest.
//!
//! ```text
//! OUT_JSON=/tmp/moving_ur5e.json cargo run --release -p tomp-optimal --example moving_start -- ur5e [count=4] [seed=3]
//! tools/ipopt_reference.py fixtures/robots/ur5e.urdf /tmp/moving_ur5e.json
//! ```
//!
//! Each query: start and goal uniform in the middle 60 % of each joint's range (within ±3 rad),
//! start velocity uniform within ±60 % of the limit (`V_FRAC`), start acceleration uniform within
//! ±4 rad/s² (`A_MAX`), no payload (`PAYLOAD=kg`: a point mass at the flange); starts that are
//! refused, or that the torque limits make infeasible, are drawn again. `OUT_JSON` lists every query with `q_start`, `qd_start`, `qdd_start`, `q_goal`,
//! `payload_mass` and the accurate preset's `duration`, `status`, `cpu_ms` and its trajectory's
//! `knots` (`q`, `qd`, `qdd`, knot-major).
#[path = "../benches/box_queries.rs"]
mod box_queries;
#[path = "common/cpu.rs"]
mod cpu;

use cpu::thread_cpu_ns;
use rand::{Rng, SeedableRng};
use tomp_optimal::{Preset, RobotDynamics, Settings, StartState, Status, Workspace};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map(String::as_str).unwrap_or("ur5e");
    let count: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let seed: u64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let mut robot = box_queries::fixture(name).expect("robot: irb1100 | ur5e | panda");
    // PAYLOAD=kg: a point mass at the flange for every query.
    let payload: f64 = std::env::var("PAYLOAD")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    robot.set_payload(payload, [0.0; 3]).expect("PAYLOAD");
    // V_FRAC and A_MAX: the start velocity's fraction of the limit (0.6) and the start
    // acceleration's bound (4 rad/s²).
    let env = |k: &str, d: f64| -> f64 {
        std::env::var(k)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (v_frac, a_max) = (env("V_FRAC", 0.6), env("A_MAX", 4.0));
    let n = robot.nv();
    let (lo, hi, vl) = (
        robot.lower().to_vec(),
        robot.upper().to_vec(),
        robot.velocity_limit().to_vec(),
    );
    let accurate = Settings::preset(Preset::Accurate);
    // VERBOSE=1 prints the SQP iterations of the default settings' moving solves.
    let fast = Settings {
        verbose: std::env::var("VERBOSE").is_ok(),
        ..Settings::default()
    };
    let (mut ws_acc, mut ws_fast) = (Workspace::new(n, &accurate), Workspace::new(n, &fast));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut rows, mut cpu_moving, mut cpu_rest) = (Vec::new(), Vec::new(), Vec::new());
    let (mut draws, mut refused, mut unsolved) = (0, 0, 0);
    let mut iters = (Vec::new(), Vec::new());
    while rows.len() < count && draws < 50 * count {
        draws += 1;
        let pos = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<f64> {
            (0..n)
                .map(|j| {
                    let (l, h) = (lo[j].max(-3.0), hi[j].min(3.0));
                    l + (h - l) * (0.2 + 0.6 * rng.random::<f64>())
                })
                .collect()
        };
        let (q0, q1) = (pos(&mut rng), pos(&mut rng));
        let qd: Vec<f64> = (0..n)
            .map(|j| vl[j] * v_frac * (2.0 * rng.random::<f64>() - 1.0))
            .collect();
        let qdd: Vec<f64> = (0..n)
            .map(|_| a_max * (2.0 * rng.random::<f64>() - 1.0))
            .collect();
        let start = StartState::new(&q0, &qd, &qdd);
        let t0 = thread_cpu_ns();
        let sol = match ws_acc.solve_state(&mut robot, &start, &q1, &accurate) {
            Ok(sol) => sol,
            Err(e) => {
                eprintln!("refused: {e}");
                refused += 1;
                continue;
            }
        };
        let t1 = thread_cpu_ns();
        if sol.status != Status::Solved {
            eprintln!("skipped: {:?} {}", sol.status, sol.message);
            unsolved += 1;
            continue;
        }
        let cpu_ms = match (t0, t1) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-6,
            _ => sol.solve_time * 1e3,
        };
        // The same query with the default settings, moving and from rest.
        let c0 = thread_cpu_ns();
        let moving = ws_fast.solve_state(&mut robot, &start, &q1, &fast).unwrap();
        let c1 = thread_cpu_ns();
        let rest = ws_fast
            .solve(
                &mut robot,
                &q0,
                &q1,
                &Settings {
                    verbose: false,
                    ..fast.clone()
                },
            )
            .unwrap();
        let c2 = thread_cpu_ns();
        if moving.status != Status::Solved || rest.status != Status::Solved {
            eprintln!(
                "default settings: moving {:?} {}, rest {:?} {}",
                moving.status, moving.message, rest.status, rest.message
            );
        }
        iters.0.push(moving.iterations as f64);
        iters.1.push(rest.iterations as f64);
        if let (Some(c0), Some(c1), Some(c2)) = (c0, c1, c2) {
            cpu_moving.push((c1 - c0) as f64 * 1e-6);
            cpu_rest.push((c2 - c1) as f64 * 1e-6);
        }
        println!(
            "query {}: accurate {:.5} s ({:.0} ms CPU, {} iterations); default moving {:.5} s {:?}, from rest {:.5} s {:?}",
            rows.len(),
            sol.trajectory.duration,
            cpu_ms,
            sol.iterations,
            moving.trajectory.duration,
            moving.status,
            rest.trajectory.duration,
            rest.status
        );
        let tr = &sol.trajectory;
        rows.push(format!(
            "{{\"q_start\": {q0:?}, \"qd_start\": {qd:?}, \"qdd_start\": {qdd:?}, \"q_goal\": {q1:?}, \"payload_mass\": {payload:?}, \"duration\": {:?}, \"status\": \"{:?}\", \"cpu_ms\": {cpu_ms:?}, \"knots\": {{\"q\": {:?}, \"qd\": {:?}, \"qdd\": {:?}}}}}",
            tr.duration, sol.status, tr.q, tr.qd, tr.qdd
        ));
    }
    println!(
        "{draws} drawn: {refused} refused, {unsolved} not solved with the accurate preset; SQP iterations median (default settings): moving {}, from rest {}",
        median(&mut iters.0),
        median(&mut iters.1)
    );
    if !cpu_moving.is_empty() {
        println!(
            "default settings, thread CPU median: moving start {:.1} ms, the same queries from rest {:.1} ms ({} queries)",
            median(&mut cpu_moving),
            median(&mut cpu_rest),
            cpu_rest.len()
        );
    }
    if let Ok(path) = std::env::var("OUT_JSON") {
        std::fs::write(&path, format!("[\n{}\n]\n", rows.join(",\n"))).expect("OUT_JSON");
    }
}
