//! Time-optimal solves of random box-to-box IRB 1100 queries (scenario 4.1 geometry, 0-4 kg).
//!
//! `cargo bench -p tomp-optimal --bench solve`. One workspace is reused across solves, as in
//! batch generation; each iteration solves the next query of a fixed set of 16 (seed 7). The
//! default (structured) QP solver at N = 24 and 32, and Clarabel at N = 32 as the baseline
//! measured in the same run.
mod box_queries;

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tomp_optimal::{QpSolver, RobotDynamics, Settings, Workspace};

fn bench(c: &mut Criterion) {
    let mut robot = box_queries::irb1100();
    let queries = box_queries::box_queries(&robot.model, 16, 7);
    let mut g = c.benchmark_group("solve");
    g.sample_size(20);
    for (intervals, qp_solver, name) in [
        (24, QpSolver::Structured, "irb1100_box_to_box_N24"),
        (32, QpSolver::Structured, "irb1100_box_to_box_N32"),
        (32, QpSolver::Clarabel, "irb1100_box_to_box_N32_clarabel"),
    ] {
        let settings = Settings {
            intervals,
            qp_solver,
            ..Settings::default()
        };
        let mut ws = Workspace::new(robot.nv(), &settings);
        let mut i = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let q = &queries[i % queries.len()];
                i += 1;
                robot.set_payload(q.payload_mass, q.payload_com).unwrap();
                black_box(
                    ws.solve(&mut robot, &q.q_start, &q.q_goal, &settings)
                        .unwrap(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
