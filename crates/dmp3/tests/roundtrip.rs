//! Round-trip targets on short time-optimal-like motions (the paper's box-scenario durations):
//! a smaller, faster version of `examples/roundtrip.rs`.

use tomp_dmp3::profiles::{sample, time_optimal_like};
use tomp_dmp3::{DecodeOptions, Demo, Dmp, Settings};

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn m30_meets_position_and_end_state_targets_on_short_motions() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let mut acc_errs = Vec::new();
    for seed in 0..16u64 {
        let duration = 0.2 + 0.1 * (seed as f64 / 16.0);
        let joints = time_optimal_like(seed, 6, duration, 5000.0).unwrap();
        let traj = sample(&joints, 0.004);
        let prim = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
        let dec = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        assert_eq!(dec.times.len(), traj.times.len());
        let pos = max_abs_diff(&dec.q, &traj.q);
        assert!(pos < 1e-3, "seed {seed}: position error {pos}");
        let k = dec.len() - 1;
        for (j, p) in joints.iter().enumerate() {
            assert!((dec.q_at(k, j) - p.goal()).abs() < 1e-4);
            assert!(dec.qd[k * 6 + j].abs() < 1e-3);
        }
        let peak = traj.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        acc_errs.push(max_abs_diff(&dec.qdd, &traj.qdd) / peak);
    }
    acc_errs.sort_by(f64::total_cmp);
    let median = acc_errs[acc_errs.len() / 2];
    // Measured with 100 motions (default clustered centres): median 6.2%, worst 12.6% (crate
    // docs; uniform centres: 4.8%, 10%, at a 1.8x larger position error on long motions).
    assert!(median < 0.07, "median acceleration error {median}");
    assert!(acc_errs[acc_errs.len() - 1] < 0.15, "{acc_errs:?}");
}

#[test]
fn more_basis_functions_fit_better() {
    let joints = time_optimal_like(99, 6, 0.4, 5000.0).unwrap();
    let traj = sample(&joints, 0.004);
    let err = |m: usize| {
        let dmp = Dmp::new(Settings {
            n_basis: m,
            ..Settings::default()
        })
        .unwrap();
        let prim = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
        let dec = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        (
            max_abs_diff(&dec.q, &traj.q),
            max_abs_diff(&dec.qdd, &traj.qdd),
        )
    };
    let (e10, e30, e50) = (err(10), err(30), err(50));
    assert!(e10.0 > e30.0 && e30.0 > e50.0, "{e10:?} {e30:?} {e50:?}");
    assert!(e10.1 > e30.1 && e30.1 > e50.1, "{e10:?} {e30:?} {e50:?}");
}

#[test]
fn m30_keeps_the_position_error_below_1e_3_on_long_motions() {
    // The long motions (0.5-0.8 s) are where uniform centres exceeded 1e-3 rad (1.8e-3 worst of
    // 100 motions); the clustered default stays below it (9.3e-4 worst of the same 100).
    let clustered = Dmp::new(Settings::default()).unwrap();
    let uniform = Dmp::new(Settings {
        centres: tomp_dmp3::Centres::Uniform,
        ..Settings::default()
    })
    .unwrap();
    let (mut worst_c, mut worst_u) = (0.0f64, 0.0f64);
    for seed in 0..12u64 {
        let duration = 0.5 + 0.3 * (seed as f64 / 12.0);
        let joints = time_optimal_like(100 + seed, 6, duration, 5000.0).unwrap();
        let traj = sample(&joints, 0.004);
        let demo = Demo::from_trajectory(&traj);
        for (dmp, worst) in [(&clustered, &mut worst_c), (&uniform, &mut worst_u)] {
            let prim = dmp.encode(&demo).unwrap();
            let dec = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
            *worst = worst.max(max_abs_diff(&dec.q, &traj.q));
        }
    }
    assert!(worst_c < 1e-3, "clustered: {worst_c}");
    assert!(
        worst_c < worst_u,
        "clustered {worst_c} vs uniform {worst_u}"
    );
}
