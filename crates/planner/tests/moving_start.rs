//! Plans from a moving start (Ruckig's current state): the optimal fallback answers them, the
//! first sample is the start state, the motion is jerk-bounded and passes the exact-friction
//! check at 1 kHz; refused starts name the joint; a start at rest is the plan it always was.

mod common;

use common::{queries, standin};
use std::time::Instant;
use tomp_planner::{Fallback, PlanError, PlanInput, PlanOutput, PlanSettings, Planner, Source};

const REASON: &str = "moving start: the model plans from rest";

fn planner() -> Planner {
    Planner::from_trained(standin().clone()).unwrap()
}

/// Query `i` of the test set, moving at `frac` of each joint's velocity limit toward its goal
/// and accelerating (a few rad/s², alternating in sign).
fn moving(planner: &Planner, i: usize, frac: f64) -> PlanInput {
    let q = queries(i + 1, 7).remove(i);
    let vmax = planner.velocity_limits();
    let qd: Vec<f64> = (0..6)
        .map(|j| frac * vmax[j] * (q.q_goal[j] - q.q_start[j]).signum())
        .collect();
    let qdd: Vec<f64> = (0..6)
        .map(|j| if j % 2 == 0 { 4.0 } else { -3.0 } / (1.0 + j as f64))
        .collect();
    q.with_start_motion(qd, qdd)
}

/// The largest |jerk| / J between consecutive samples of `tr` (differences of the
/// accelerations) and of its jerk column.
fn jerk_ratios(planner: &Planner, tr: &tomp_planner::Trajectory) -> (f64, f64) {
    let jmax = planner.settings().fallback_settings.jerk_limit;
    let d = tr.dof;
    let mut diff = 0.0f64;
    for k in 1..tr.len() {
        let h = tr.times[k] - tr.times[k - 1];
        for j in 0..d {
            let jerk = (tr.qdd[k * d + j] - tr.qdd[(k - 1) * d + j]) / h;
            diff = diff.max(jerk.abs() / jmax);
        }
    }
    let column = tr.jerk.iter().fold(0.0f64, |m, v| m.max(v.abs() / jmax));
    (diff, column)
}

/// The peak exact-friction torque utilisation at 1 kHz and the peak velocity utilisation.
fn peaks_at_1khz(planner: &Planner, input: &PlanInput, out: &PlanOutput) -> (f64, f64) {
    let tr = planner.resample(input, &out.trajectory, 1000.0).unwrap();
    let torque = tr.peak_torque_utilization(planner.torque_limits());
    let vmax = planner.velocity_limits();
    let speed = tr
        .qd
        .chunks_exact(tr.dof)
        .flat_map(|v| v.iter().zip(vmax).map(|(x, l)| x.abs() / l))
        .fold(0.0, f64::max);
    (torque, speed)
}

#[test]
fn a_moving_start_is_planned_by_the_optimal_planner_from_its_state() {
    let planner = planner();
    let allowed = 1.0 + planner.settings().torque_margin;
    let mut times = Vec::new();
    for (i, frac) in [(0, 0.3), (1, 0.5), (2, 0.15), (3, 0.4), (4, 0.25)] {
        let input = moving(&planner, i, frac);
        let t0 = Instant::now();
        let out = planner.plan(&input).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        assert_eq!(out.source, Source::Optimal);
        assert_eq!(out.fallback_reason.as_deref(), Some(REASON));
        assert!(out.predicted_duration.is_nan() && out.novelty.is_nan());
        let tr = &out.trajectory;
        let mut first = 0.0f64;
        for j in 0..6 {
            first = first
                .max((tr.q[j] - input.q_start[j]).abs())
                .max((tr.qd[j] - input.qd_start[j]).abs())
                .max((tr.qdd[j] - input.qdd_start[j]).abs());
        }
        assert!(first <= 1e-9, "query {i}: first sample off by {first}");
        let k = tr.len() - 1;
        for j in 0..6 {
            assert!((tr.q[k * 6 + j] - input.q_goal[j]).abs() <= 1e-4);
            assert!(tr.qd[k * 6 + j].abs() <= 1e-3);
        }
        // The optimiser's sampled check allows 1.001 x the jerk bound.
        let (ratio, column) = jerk_ratios(&planner, tr);
        assert!(ratio <= 1.001, "query {i}: jerk {ratio} x the bound");
        assert!(
            column <= 1.001,
            "query {i}: jerk column {column} x the bound"
        );
        let at_1khz = planner.resample(&input, tr, 1000.0).unwrap();
        let (resampled, _) = jerk_ratios(&planner, &at_1khz);
        let (torque, speed) = peaks_at_1khz(&planner, &input, &out);
        assert!(torque <= allowed + 1e-9, "query {i}: torque {torque}");
        assert!(torque <= out.peak_torque_utilization + 1e-9);
        assert!(speed <= 1.0 + 1e-9, "query {i}: speed {speed}");
        eprintln!(
            "query {i} at {frac} x v_max: {:.4} s, first sample off {first:.1e}, jerk {ratio:.4} x J \
             ({resampled:.4} resampled at 1 kHz), torque {torque:.4} at 1 kHz (reported {:.4}), \
             speed {speed:.4}, {:.1} ms",
            out.duration,
            out.peak_torque_utilization,
            times[times.len() - 1]
        );
    }
    times.sort_by(f64::total_cmp);
    eprintln!("median moving-start plan {:.1} ms", times[times.len() / 2]);
}

#[test]
fn a_moving_start_at_its_goal_still_moves_and_comes_back() {
    let planner = planner();
    let mut input = moving(&planner, 0, 0.2);
    input.q_goal = input.q_start.clone();
    let out = planner.plan(&input).unwrap();
    assert_eq!(out.source, Source::Optimal);
    assert!(out.duration > 0.0);
    assert_eq!(&out.trajectory.qd[..6], &input.qd_start[..]);
}

#[test]
fn a_start_at_rest_through_the_moving_api_is_the_plan_it_always_was() {
    let planner = planner();
    for q in queries(4, 11) {
        let old = planner.plan(&q).unwrap();
        let rest = q.clone().with_start_motion(vec![0.0; 6], vec![0.0; 6]);
        assert!(rest.starts_at_rest());
        let new = planner.plan(&rest).unwrap();
        assert_eq!(new.source, Source::Learned);
        assert_eq!(new.trajectory, old.trajectory);
        assert_eq!(new.duration, old.duration);
        assert_eq!(new.time_scaling, old.time_scaling);
        assert_eq!(new.peak_torque_utilization, old.peak_torque_utilization);
    }
}

#[test]
fn refused_starts_name_the_joint() {
    let planner = planner();
    let base = moving(&planner, 0, 0.3);
    let vmax = planner.velocity_limits().to_vec();
    // Over the velocity limit.
    let mut q = base.clone();
    q.qd_start[2] = -1.01 * vmax[2];
    let e = planner.plan(&q).unwrap_err();
    assert!(
        matches!(e, PlanError::StartVelocity { joint: 2, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("joint 2"), "{e}");
    assert!(planner.validate(&q).is_err());
    // At 99 % of the limit and still accelerating outward at 200 rad/s²: the speed peaks over it.
    let mut q = base.clone();
    q.qd_start[1] = 0.99 * vmax[1];
    q.qdd_start[1] = 200.0;
    let e = planner.plan(&q).unwrap_err();
    assert!(
        matches!(e, PlanError::StartVelocityPeak { joint: 1, .. }),
        "{e}"
    );
    // Near the upper limit and moving toward it too fast to stop.
    let upper = planner.robot().upper[0];
    let mut q = base.clone();
    q.q_start[0] = upper - 0.05;
    q.qd_start[0] = 0.9 * vmax[0];
    q.qdd_start[0] = 0.0;
    let e = planner.plan(&q).unwrap_err();
    match &e {
        PlanError::StartCannotStop {
            joint: 0,
            reach,
            limit,
            ..
        } => assert!(*reach > *limit && *limit == upper, "{e}"),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("joint 0"), "{e}");
    // Lengths and numbers.
    let mut q = base.clone();
    q.qd_start.pop();
    assert!(matches!(
        planner.plan(&q),
        Err(PlanError::WrongLength {
            what: "qd_start",
            expected: 6,
            got: 5
        })
    ));
    let mut q = base.clone();
    q.qdd_start[4] = f64::NAN;
    assert!(matches!(
        planner.plan(&q),
        Err(PlanError::NonFinite {
            what: "qdd_start",
            index: 4,
            ..
        })
    ));
    // Without the fallback a moving start is refused, the reason named.
    let refusing = planner
        .clone()
        .with_settings(PlanSettings {
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })
        .unwrap();
    let e = refusing.plan(&base).unwrap_err();
    assert!(matches!(e, PlanError::MovingStart), "{e}");
    assert_eq!(e.to_string(), REASON);
}
