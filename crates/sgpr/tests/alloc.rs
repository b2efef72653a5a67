//! The single-query prediction paths allocate nothing (counting global allocator).

use tomp_sgpr::*;
use tomp_test_support::{CountingAllocator, allocations};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn single_query_prediction_allocates_nothing() {
    let (n, d, p) = (200, 3, 5);
    let x: Vec<f64> = (0..n * d)
        .map(|i| ((i * 7919) % 1000) as f64 / 500.0)
        .collect();
    let y: Vec<f64> = (0..n * p)
        .map(|i| ((i * 104729) % 997) as f64 / 997.0)
        .collect();
    let data = Samples::new(&x, d, &y, p).unwrap();
    let hyper = Hyperparameters::isotropic(d, 0.7, 1.0, 0.05);
    let gp = SparseGp::fit(
        &data,
        &hyper,
        &SparseSettings {
            num_inducing: 50,
            ..Default::default()
        },
    )
    .unwrap();
    let mut scratch = gp.scratch();
    let (mut mean, mut var) = (vec![0.0; p], vec![0.0; p]);
    let q = [0.3, 0.9, 1.4];
    let before = allocations();
    for _ in 0..100 {
        gp.predict_mean_into(&q, &mut scratch, &mut mean).unwrap();
        gp.predict_into(&q, &mut scratch, &mut mean, &mut var)
            .unwrap();
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "prediction allocated {} times",
        after - before
    );
    assert!(mean.iter().chain(&var).all(|v| v.is_finite()));
}
