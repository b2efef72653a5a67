//! Selection benchmarks at the paper's size: the 4.2 pool (|U| = 1225 joint vectors of the IRB 1100,
//! 6-D inputs, from `fixtures/scenarios/variable.toml`), s = 70 picks, with the scenario's kernel; MI,
//! entropy and random (entropy shares MI's numerator updates but needs no precision matrix, so MI minus
//! entropy is the cost of the precision matrix). Plus fast vs naive MI on 60 members of the same pool.
//!
//! Run: `cargo bench -p tomp-pipeline --bench select`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tomp_active::{Method, build_pools, select, select_mi, select_mi_naive};
use tomp_dynamics::Model;
use tomp_pipeline::scenario::Scenario;

fn pool() -> (Vec<[f64; 6]>, tomp_active::SelectionSettings) {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/scenarios/variable.toml");
    let sc = Scenario::from_toml_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let model = Model::from_urdf_file(path.parent().unwrap().join(&sc.robot.urdf)).unwrap();
    let pools = build_pools(&sc, &model, &sc.robot.urdf).unwrap();
    (pools.regions[0].q.clone(), pools.selection.to_settings())
}

fn bench_paper_size(c: &mut Criterion) {
    let (pts, s) = pool();
    assert_eq!(pts.len(), 1225);
    let mut g = c.benchmark_group("select_1225x6_s70");
    g.sample_size(10);
    for method in [Method::Mi, Method::Entropy, Method::Random] {
        g.bench_function(BenchmarkId::from_parameter(method), |b| {
            b.iter(|| select(black_box(&pts), &s, method, 70, 0).unwrap())
        });
    }
    g.finish();
}

fn bench_fast_vs_naive(c: &mut Criterion) {
    let (pts, s) = pool();
    let sub: Vec<[f64; 6]> = pts.iter().step_by(20).take(60).copied().collect();
    let mut g = c.benchmark_group("mi_60x6_s20");
    g.sample_size(10);
    g.bench_function("fast", |b| {
        b.iter(|| select_mi(black_box(&sub), &s, 20).unwrap())
    });
    g.bench_function("naive", |b| {
        b.iter(|| select_mi_naive(black_box(&sub), &s, 20).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench_paper_size, bench_fast_vs_naive);
criterion_main!(benches);
