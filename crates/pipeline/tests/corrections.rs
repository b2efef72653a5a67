//! The speed and torque corrections: a prediction slightly over a velocity or torque limit is
//! fixed by changing its weights (same duration, end state kept) instead of slowing the whole
//! motion down.

mod common;

use tomp_planner::{PlanSettings, Planner};

/// The fixture URDF with joint `j`'s velocity limit replaced by `v[j]`.
fn with_speed_limits(urdf: &str, v: &[f64]) -> String {
    let mut out = String::new();
    let mut j = 0;
    for line in urdf.lines() {
        if let (Some(a), true) = (line.find("velocity=\""), line.contains("<limit")) {
            let b = a + 10 + line[a + 10..].find('"').unwrap();
            out.push_str(&line[..a + 10]);
            out.push_str(&format!("{}", v[j]));
            out.push_str(&line[b..]);
            j += 1;
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    assert_eq!(j, v.len(), "every joint's limit replaced");
    out
}

#[test]
fn a_speed_overshoot_is_corrected_instead_of_prolonging_the_motion() {
    let (model, _) = common::trained();
    // The weight corrections against the uniform time scaling they replace (the local
    // slow-down, which would take some of the overshoot too, is off in this file).
    let uniform = || PlanSettings {
        slowdown_ramp: 0.0,
        ..Default::default()
    };
    let free = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(uniform())
        .unwrap();
    let mut checked = 0;
    for q in common::queries(12, 5) {
        let Ok(p) = free.plan(&q) else { continue };
        if p.time_scaling > 1.0 {
            continue; // torque-bound: the speed is not what limits this one
        }
        let d = p.trajectory.dof;
        let peak: Vec<f64> = (0..d)
            .map(|j| {
                p.trajectory.qd[j..]
                    .iter()
                    .step_by(d)
                    .fold(0.0f64, |a, v| a.max(v.abs()))
            })
            .collect();
        // Limits 4 % under this plan's own peak speed of every moving joint.
        let limits: Vec<f64> = peak.iter().map(|v| (v / 1.04).max(0.05)).collect();
        let mut tight = model.clone();
        tight.robot.urdf = with_speed_limits(&tight.robot.urdf, &limits);
        let corrected = Planner::from_trained(tight.clone())
            .unwrap()
            .with_settings(uniform())
            .unwrap();
        let slowed = Planner::from_trained(tight)
            .unwrap()
            .with_settings(PlanSettings {
                max_speed_correction: 0.0,
                ..uniform()
            })
            .unwrap();
        let (a, b) = (corrected.plan(&q).unwrap(), slowed.plan(&q).unwrap());
        // Both are within every limit they were checked against.
        for r in [&a, &b] {
            assert!(
                r.peak_velocity_utilization <= 1.0 + 1e-9,
                "{}",
                r.peak_velocity_utilization
            );
            assert!(r.peak_torque_utilization <= 1.05 + 1e-9);
        }
        // The slowed plan pays the whole overshoot; the corrected one keeps (nearly) the
        // predicted duration.
        assert!(b.time_scaling > 1.03, "slowed by {}", b.time_scaling);
        assert!(
            (a.speed_correction - 0.04).abs() < 0.01,
            "overshoot {}",
            a.speed_correction
        );
        assert!(b.speed_correction == 0.0);
        assert!(
            a.duration < b.duration - 0.02 * p.duration,
            "corrected {} s vs slowed {} s",
            a.duration,
            b.duration
        );
        // Same start and goal, at rest at the end.
        let k = a.trajectory.len() - 1;
        for j in 0..d {
            assert!((a.trajectory.q[k * d + j] - q.q_goal[j]).abs() < 1e-4);
            assert!(a.trajectory.qd[k * d + j].abs() < 1e-3);
        }
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} speed-bound test queries");
}

#[test]
fn a_torque_spike_is_corrected_before_the_motion_is_prolonged() {
    let (model, _) = common::trained();
    // A tight margin so that the stand-in motions are over their torque goal; against the
    // uniform time scaling (no local slow-down).
    let settings = |max_torque_correction: f64| PlanSettings {
        torque_margin: 0.0,
        max_torque_correction,
        slowdown_ramp: 0.0,
        ..Default::default()
    };
    let corrected = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(settings(0.5))
        .unwrap();
    let plain = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(settings(0.0))
        .unwrap();
    let (mut over, mut shorter) = (0, 0);
    for q in common::queries(40, 9) {
        let (Ok(a), Ok(b)) = (corrected.plan(&q), plain.plan(&q)) else {
            continue;
        };
        assert!(a.peak_torque_utilization <= 1.0 + 1e-9 && b.peak_torque_utilization <= 1.0 + 1e-9);
        assert_eq!(b.torque_correction, 0.0);
        // Torque-bound plans within the correction's range (the others are prolonged as before).
        if b.time_scaling <= 1.0 || a.torque_correction == 0.0 {
            continue;
        }
        over += 1;
        assert!(
            a.torque_correction > 1.0 && a.torque_correction <= 1.5,
            "{}",
            a.torque_correction
        );
        // Never meaningfully longer (a change that does not lower the peak is undone) ...
        assert!(
            a.duration <= b.duration * 1.002,
            "{} > {}",
            a.duration,
            b.duration
        );
        if a.duration < 0.99 * b.duration {
            shorter += 1;
        }
        let d = a.trajectory.dof;
        let k = a.trajectory.len() - 1;
        for j in 0..d {
            assert!((a.trajectory.q[k * d + j] - q.q_goal[j]).abs() < 1e-4);
        }
    }
    // ... and shorter by more than 1 % on some.
    assert!(
        over >= 3 && shorter >= 1,
        "{over} over the limit, {shorter} shortened"
    );
}
