//! Joint-limit correction: the smallest weight change that keeps a decoded path inside its
//! limits, with the end state unchanged.

use tomp_dmp3::{DecodeOptions, Demo, Dmp, Settings, Trajectory};

/// Joint 0 swings up by `a` and back (`a sin^4(pi t / T)`, at rest to third order at both ends);
/// joint 1 moves 0.8 rad by a quintic.
fn bump(a: f64, t_f: f64) -> Trajectory {
    let dt = 0.004;
    let k = (t_f / dt).round() as usize + 1;
    let (mut times, mut q, mut qd, mut qdd) = (vec![], vec![], vec![], vec![]);
    for i in 0..k {
        let t = (i as f64 * dt).min(t_f);
        times.push(t);
        let w = std::f64::consts::PI / t_f;
        let (s, c) = ((w * t).sin(), (w * t).cos());
        q.push(0.3 + a * s.powi(4));
        let u = t / t_f;
        q.push(-0.2 + 0.8 * (10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5)));
        qd.push(4.0 * a * w * s.powi(3) * c);
        qd.push(0.8 / t_f * (30.0 * u.powi(2) - 60.0 * u.powi(3) + 30.0 * u.powi(4)));
        qdd.push(4.0 * a * w * w * (3.0 * s * s * c * c - s.powi(4)));
        qdd.push(0.8 / (t_f * t_f) * (60.0 * u - 180.0 * u * u + 120.0 * u.powi(3)));
    }
    Trajectory {
        n_joints: 2,
        times,
        q,
        qd,
        qdd,
        jerk: vec![0.0; 2 * k],
    }
}

#[test]
fn path_over_a_limit_is_pulled_back_and_the_end_state_is_kept() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let traj = bump(0.5, 0.5);
    let mut prim = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
    let before = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    let peak = (0..before.len())
        .map(|k| before.q_at(k, 0))
        .fold(f64::MIN, f64::max);
    assert!(peak > 0.79, "peak {peak}");
    let upper = [peak - 0.01, 10.0];
    let lower = [-10.0, -10.0];
    let w1 = prim.weights.joint(1).to_vec();
    let r = dmp
        .keep_within_limits(&mut prim, &lower, &upper, 0.0, 12)
        .unwrap();
    assert_eq!(r.joints, 1);
    assert!((r.max_excursion - 0.01).abs() < 2e-3, "{r:?}");
    assert!(r.residual < 1e-6, "{r:?}");
    assert_eq!(
        prim.weights.joint(1),
        &w1[..],
        "the joint inside its limits is untouched"
    );
    let after = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    let k = after.len() - 1;
    let mut max_after = f64::MIN;
    for i in 0..=k {
        max_after = max_after.max(after.q_at(i, 0));
        // Away from the swing (first and last 15 %), the path barely moves.
        let t = after.times[i] / after.times[k];
        if !(0.15..=0.85).contains(&t) {
            assert!(
                (after.q_at(i, 0) - before.q_at(i, 0)).abs() < 2.5e-3,
                "sample {i}"
            );
        }
    }
    assert!(max_after <= upper[0] + 1e-4, "{max_after} > {}", upper[0]);
    // End state unchanged: at the goal, at rest.
    for j in 0..2 {
        assert!((after.q_at(k, j) - before.q_at(k, j)).abs() < 1e-9);
        assert!(after.qd[k * 2 + j].abs() < 1e-6 && after.qdd[k * 2 + j].abs() < 1e-4);
    }
}

#[test]
fn a_path_inside_its_limits_is_left_alone_and_bad_lengths_are_errors() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let mut prim = dmp.encode(&Demo::from_trajectory(&bump(0.2, 0.4))).unwrap();
    let w = prim.weights.clone();
    let r = dmp
        .keep_within_limits(&mut prim, &[-3.0, -3.0], &[3.0, 3.0], 0.01, 8)
        .unwrap();
    assert_eq!((r.joints, r.max_excursion), (0, 0.0));
    assert_eq!(prim.weights, w);
    assert!(
        dmp.keep_within_limits(&mut prim, &[-3.0], &[3.0, 3.0], 0.0, 8)
            .is_err()
    );
}
