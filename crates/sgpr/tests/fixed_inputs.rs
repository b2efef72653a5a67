//! Inputs left out of the model (a column that carries only rounding noise) and the floor on
//! the fitted length scales.

mod common;
use common::uniform;
use tomp_sgpr::*;

/// `n` samples of y = sin(x0) with a second input that is 1.5e-16 plus rounding noise, as a
/// joint that an IK leaves at "zero" is.
fn noisy_constant_column(n: usize) -> (Vec<f64>, Vec<f64>) {
    let x0 = uniform(n, 1, -2.0, 2.0, 7);
    let noise = uniform(n, 1, 1.06e-16, 1.99e-16, 8);
    let mut x = Vec::with_capacity(2 * n);
    let mut y = Vec::with_capacity(n);
    for i in 0..n {
        x.extend_from_slice(&[x0[i], noise[i]]);
        y.push(x0[i].sin());
    }
    (x, y)
}

#[test]
fn a_fixed_input_cannot_move_the_prediction() {
    let (x, y) = noisy_constant_column(80);
    let fixed = [false, true];
    let data = Samples::new(&x, 2, &y, 1)
        .unwrap()
        .with_fixed_inputs(&fixed)
        .unwrap();
    let h = Hyperparameters::isotropic(2, 1.0, 1.0, 1e-4);
    let settings = SparseSettings {
        num_inducing: 40,
        ..Default::default()
    };
    let gp = SparseGp::fit(&data, &h, &settings).unwrap();
    assert!(gp.input_scaler().is_fixed(1) && !gp.input_scaler().is_fixed(0));
    let base = gp.predict_mean(&[0.3, 1.5e-16]).unwrap()[0];
    assert!((base - 0.3f64.sin()).abs() < 1e-2, "{base}");
    for v in [0.0, 1e-12, 1e-6, 1e-4, -0.5] {
        let p = gp.predict_mean(&[0.3, v]).unwrap()[0];
        assert_eq!(p, base, "input 1 = {v}");
    }
    // Without the mask the same data standardises the noise to unit spread, and an offset of
    // 1e-12 (a trillionth of a radian) looks like many standard deviations.
    let plain = Samples::new(&x, 2, &y, 1).unwrap();
    let gp = SparseGp::fit(&plain, &h, &settings).unwrap();
    let a = gp.predict_mean(&[0.3, 1.5e-16]).unwrap()[0];
    let b = gp.predict_mean(&[0.3, 1.5e-16 + 1e-12]).unwrap()[0];
    assert!((a - b).abs() > 0.1, "{a} vs {b}");
}

#[test]
fn every_input_fixed_or_a_wrong_mask_is_an_error() {
    let (x, y) = noisy_constant_column(10);
    let s = Samples::new(&x, 2, &y, 1).unwrap();
    assert!(s.with_fixed_inputs(&[true, true]).is_err());
    assert!(s.with_fixed_inputs(&[true]).is_err());
}

#[test]
fn fitted_length_scales_stay_above_the_floor() {
    // Pure noise in the outputs: the likelihood prefers ever shorter length scales (every
    // sample its own bump); the floor stops them.
    let (n, d) = (120, 2);
    let x = uniform(n, d, 0.0, 1.0, 3);
    let y = uniform(n, 1, -1.0, 1.0, 4);
    let data = Samples::new(&x, d, &y, 1).unwrap();
    let init = Hyperparameters::isotropic(d, 1.0, 1.0, 1e-4);
    for floor in [0.05, 0.3] {
        let settings = OptimizeSettings {
            objective: Objective::Exact,
            min_length_scale: floor,
            max_iters: 60,
            ..Default::default()
        };
        let r = optimize_hyperparameters(&data, &init, &settings).unwrap();
        let ls = &r.hyperparameters.kernel.length_scales;
        eprintln!("floor {floor}: {ls:?}");
        assert!(ls.iter().all(|&l| l >= floor * (1.0 - 1e-12)), "{ls:?}");
    }
    let bad = OptimizeSettings {
        min_length_scale: 0.0,
        ..Default::default()
    };
    assert!(optimize_hyperparameters(&data, &init, &bad).is_err());
}
