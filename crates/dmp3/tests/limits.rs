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
        dof: 2,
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

/// Rest-to-rest move of `dist` rad in `t_f` s with a cruise: smooth acceleration pulses
/// (sin^2) over the first and last `ramp` s, constant speed between.
fn cruise(dist: f64, t_f: f64, ramp: f64) -> Trajectory {
    let dt = 0.004;
    let k = (t_f / dt).round() as usize + 1;
    let v = dist / (t_f - ramp);
    let a_peak = 2.0 * v / ramp;
    let pi = std::f64::consts::PI;
    let (mut times, mut q, mut qd, mut qdd) = (vec![], vec![], vec![], vec![]);
    for i in 0..k {
        let t = (i as f64 * dt).min(t_f);
        times.push(t);
        // Acceleration a_peak sin^2(pi t / ramp) on [0, ramp], mirrored at the end.
        let up = |t: f64| -> (f64, f64, f64) {
            let t = t.clamp(0.0, ramp);
            let w = pi / ramp;
            let acc = a_peak * (w * t).sin().powi(2);
            let vel = a_peak * (t / 2.0 - (2.0 * w * t).sin() / (4.0 * w));
            let pos = a_peak * (t * t / 4.0 + ((2.0 * w * t).cos() - 1.0) / (8.0 * w * w));
            (pos, vel, acc)
        };
        let (p1, v1, a1) = up(t);
        let (p2, v2, a2) = up(t_f - t);
        let cruise_pos = v * (t - ramp).clamp(0.0, t_f - 2.0 * ramp);
        let pos = if t <= t_f - ramp {
            p1 + cruise_pos
        } else {
            dist - p2
        };
        q.push(0.1 + pos);
        qd.push(if t <= ramp {
            v1
        } else if t >= t_f - ramp {
            v2
        } else {
            v
        });
        qdd.push(if t <= ramp {
            a1
        } else if t >= t_f - ramp {
            -a2
        } else {
            0.0
        });
    }
    Trajectory {
        dof: 1,
        times,
        q,
        qd,
        qdd,
        jerk: vec![0.0; k],
    }
}

#[test]
fn speed_over_its_limit_is_capped_with_the_end_state_kept() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let traj = cruise(3.0, 0.6, 0.15);
    let mut prim = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
    let before = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    let vpeak = before.qd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // A limit 4 % under the encoded cruise speed, as a prediction that overshoots would meet.
    let vmax = [vpeak / 1.04];
    let r = dmp
        .keep_within(
            &mut prim,
            &tomp_dmp3::PathLimits {
                lower: &[-10.0],
                upper: &[10.0],
                guard: 0.0,
                max_velocity: Some(&vmax),
                velocity_guard: 1e-3,
                max_nodes: 40,
                metric: tomp_dmp3::CorrectionMetric::Acceleration,
                node_bounds: &[],
            },
        )
        .unwrap();
    assert_eq!(r.joints, 1);
    assert!((r.max_velocity_excess - 0.041).abs() < 3e-3, "{r:?}");
    // What is left on the grid after 40 nodes is far inside the 1e-3 guard.
    assert!(r.velocity_residual < 1e-5, "{r:?}");
    assert_eq!(r.max_excursion, 0.0);
    let after = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    let k = after.len() - 1;
    let v_after = after.qd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // On the output samples too (they fall between grid nodes), within a small interpolation
    // allowance.
    assert!(v_after <= vmax[0] * (1.0 + 1e-4), "{v_after} > {}", vmax[0]);
    // Same distance in the same time: the end state is kept.
    assert!((after.q_at(k, 0) - before.q_at(k, 0)).abs() < 1e-9);
    assert!(after.qd[k].abs() < 1e-6 && after.qdd[k].abs() < 1e-4);
    // Speed limits of the wrong length or sign are errors, naming the field.
    let e = dmp
        .keep_within(
            &mut prim,
            &tomp_dmp3::PathLimits {
                lower: &[-10.0],
                upper: &[10.0],
                guard: 0.0,
                max_velocity: Some(&[-1.0]),
                velocity_guard: 0.0,
                max_nodes: 4,
                metric: tomp_dmp3::CorrectionMetric::Acceleration,
                node_bounds: &[],
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("max_velocity"), "{e}");
}

/// Largest |qdd| change between two decodes, joint `j`.
fn max_acc_change(a: &Trajectory, b: &Trajectory, j: usize) -> f64 {
    let nj = a.dof;
    (0..a.len())
        .map(|k| (a.qdd[k * nj + j] - b.qdd[k * nj + j]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_acceleration_metric_bends_the_path_less_than_the_weight_metric() {
    use tomp_dmp3::{CorrectionMetric, PathLimits};
    let dmp = Dmp::new(Settings::default()).unwrap();
    let traj = bump(0.5, 0.5);
    let prim0 = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
    let before = dmp.decode(&prim0, &DecodeOptions::default()).unwrap();
    let peak = (0..before.len())
        .map(|k| before.q_at(k, 0))
        .fold(f64::MIN, f64::max);
    let upper = [peak - 0.02, 10.0];
    let mut changes = Vec::new();
    for metric in [CorrectionMetric::Weights, CorrectionMetric::Acceleration] {
        let mut prim = prim0.clone();
        let r = dmp
            .keep_within(
                &mut prim,
                &PathLimits {
                    lower: &[-10.0, -10.0],
                    upper: &upper,
                    guard: 0.0,
                    max_velocity: None,
                    velocity_guard: 0.0,
                    max_nodes: 12,
                    metric,
                    node_bounds: &[],
                },
            )
            .unwrap();
        let after = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        let top = (0..after.len())
            .map(|k| after.q_at(k, 0))
            .fold(f64::MIN, f64::max);
        assert!(top <= upper[0] + 1e-4, "{metric:?}: {top} > {}", upper[0]);
        let k = after.len() - 1;
        assert!(
            (after.q_at(k, 0) - before.q_at(k, 0)).abs() < 1e-9,
            "{metric:?}: {r:?}"
        );
        changes.push(max_acc_change(&after, &before, 0));
    }
    assert!(
        changes[1] < changes[0],
        "acceleration metric {} vs weight metric {} rad/s^2",
        changes[1],
        changes[0]
    );
}

#[test]
fn an_acceleration_bound_at_one_instant_is_met_with_the_end_state_kept() {
    use tomp_dmp3::{CorrectionMetric, NodeBound, PathLimits};
    let dmp = Dmp::new(Settings::default()).unwrap();
    let traj = cruise(2.0, 0.5, 0.15);
    let mut prim = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
    let before = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    // The acceleration peak of the ramp-up, capped 10 % lower there (as a torque limit would).
    let k = (0..before.len() / 2)
        .max_by(|&a, &b| before.qdd[a].total_cmp(&before.qdd[b]))
        .unwrap();
    let t_f = before.times[before.len() - 1];
    let cap = 0.9 * before.qdd[k];
    let bound = NodeBound {
        joint: 0,
        s: before.times[k] / t_f,
        derivative: 2,
        lower: f64::NEG_INFINITY,
        upper: cap,
    };
    let bounds = [bound];
    let limits = PathLimits {
        lower: &[-10.0],
        upper: &[10.0],
        guard: 0.0,
        max_velocity: None,
        velocity_guard: 0.0,
        max_nodes: 8,
        metric: CorrectionMetric::Acceleration,
        node_bounds: &bounds,
    };
    let r = dmp.keep_within(&mut prim, &limits).unwrap();
    assert!(
        (r.max_node_excess - 0.1 * before.qdd[k]).abs() < 0.02 * before.qdd[k],
        "{r:?}"
    );
    assert!(r.node_residual < 1e-6 * cap, "{r:?}");
    let after = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    // At the sample (which the grid node is within a grid step of) the cap holds to a percent.
    assert!(after.qdd[k] <= cap * 1.01, "{} > {cap}", after.qdd[k]);
    let last = after.len() - 1;
    assert!((after.q_at(last, 0) - before.q_at(last, 0)).abs() < 1e-9);
    assert!(after.qd[last].abs() < 1e-6);
    // Bad bounds are errors that name the field.
    let e = dmp
        .keep_within(
            &mut prim,
            &PathLimits {
                node_bounds: &[NodeBound { joint: 3, ..bound }],
                ..limits
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("node_bounds"), "{e}");
}
