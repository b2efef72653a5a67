//! The planner's branches besides the learned plan: start = goal, still joints, the fallback to
//! the optimal planner (taken, not taken, refused, warned), and a payload with its own centre of
//! mass and inertia, each checked against an independent RNEA.

#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use tomp_dynamics::{Data, Model};
use tomp_planner::{Fallback, PlanError, PlanInput, PlanSettings, Planner, Source};

fn planner(fallback: Fallback) -> Planner {
    Planner::from_trained(standin().clone())
        .unwrap()
        .with_settings(PlanSettings {
            fallback,
            ..PlanSettings::default()
        })
        .unwrap()
}

/// A query between the boxes: q_start[1] and q_goal[0] far outside the training range.
fn far() -> PlanInput {
    PlanInput::new(
        vec![0.0, -0.3, 0.6, -0.8, 1.2, -1.0],
        vec![1.8, 0.4, -0.1, 0.3, 0.3, 0.5],
        1.0,
    )
}

#[test]
fn start_equal_to_goal_is_one_sample_at_rest() {
    let p = planner(Fallback::Optimal);
    let q = queries(1, 3)[0].clone();
    let rest = PlanInput::new(q.q_start.clone(), q.q_start.clone(), 2.0);
    let out = p.plan(&rest).unwrap();
    assert_eq!(out.source, Source::AtRest);
    assert_eq!(out.trajectory.len(), 1);
    assert_eq!(out.duration(), 0.0);
    assert_eq!(out.trajectory.q, rest.q_start);
    assert!(out.trajectory.qd.iter().all(|v| *v == 0.0));
    // The torque is the one holding the arm and payload still (gravity; friction is 0 at rest).
    let mut m = Model::from_urdf_str(IRB).unwrap();
    m.set_payload(&payload_of(&rest)).unwrap();
    let mut data = Data::new(&m);
    let g = tomp_dynamics::rnea(&m, &mut data, &rest.q_start, &[0.0; 6], &[0.0; 6]).to_vec();
    for j in 0..6 {
        assert!((out.trajectory.tau[j] - g[j]).abs() <= 1e-9 * (1.0 + g[j].abs()));
    }
    let u = (0..6)
        .map(|j| g[j].abs() / m.effort_limit[j])
        .fold(0.0, f64::max);
    assert!((out.peak_torque_utilization - u).abs() < 1e-12);
    // A goal within the still tolerance of the start is the same query.
    let mut near = rest.clone();
    near.q_goal[2] += 1e-12;
    assert_eq!(p.plan(&near).unwrap().source, Source::AtRest);
}

#[test]
fn a_joint_whose_start_is_its_goal_stays_exactly_still() {
    let p = planner(Fallback::Refuse);
    let mut checked = 0;
    for (i, mut q) in queries(12, 5).into_iter().enumerate() {
        let j = i % 6;
        q.q_goal[j] = q.q_start[j];
        // Outside the training range now and then (the goal moved): those are refused here.
        let Ok(out) = p.plan(&q) else { continue };
        assert_eq!(out.source, Source::Learned);
        let tr = &out.trajectory;
        for k in 0..tr.len() {
            assert_eq!(
                tr.q[k * 6 + j],
                q.q_start[j],
                "joint {j} moved at sample {k}"
            );
            assert_eq!(tr.qd[k * 6 + j], 0.0);
            assert_eq!(tr.qdd[k * 6 + j], 0.0);
        }
        check_trajectory(&q, &out, 1.05);
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} of 12 planned");
}

#[test]
fn still_joints_follow_the_prediction_when_not_held() {
    let p = Planner::from_trained(standin().clone())
        .unwrap()
        .with_settings(PlanSettings {
            hold_still_joints: false,
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })
        .unwrap();
    let mut moved = 0.0f64;
    for mut q in queries(6, 5) {
        q.q_goal[3] = q.q_start[3];
        let Ok(out) = p.plan(&q) else { continue };
        check_trajectory(&q, &out, 1.05);
        let tr = &out.trajectory;
        for k in 0..tr.len() {
            moved = moved.max((tr.q[k * 6 + 3] - q.q_start[3]).abs());
        }
    }
    // The stand-in ground truth never moves a joint with start = goal, but the prediction of a
    // GP trained on other goals does a little; not held, the joint follows it.
    assert!(moved > 0.0, "joint 4 never moved");
}

#[test]
fn the_fallback_is_taken_only_when_the_learned_plan_cannot_be_trusted() {
    let p = planner(Fallback::Optimal);
    for q in queries(3, 4) {
        let out = p.plan(&q).unwrap();
        assert_eq!(out.source, Source::Learned);
        assert!(out.fallback_reason.is_none());
    }
    let q = far();
    let out = p.plan(&q).unwrap();
    assert_eq!(out.source, Source::Optimal);
    let reason = out.fallback_reason.clone().unwrap();
    assert!(reason.contains("outside the training range"), "{reason}");
    // Checked like any plan: torque (independent RNEA, exact friction), ends at the goal at rest.
    check_trajectory(&q, &out, 1.05);
    let end = out.trajectory.at_time(out.duration());
    for j in 0..6 {
        assert!((end.q[j] - q.q_goal[j]).abs() < 1e-4 && end.qd[j].abs() < 1e-3);
    }
    // The same query solved directly by the optimal planner has the same duration.
    let mut m = Model::from_urdf_str(IRB).unwrap();
    m.set_payload(&payload_of(&q)).unwrap();
    let mut dy = tomp_optimal::ModelDynamics::new(m);
    let sol = tomp_optimal::solve(
        &mut dy,
        &q.q_start,
        &q.q_goal,
        &tomp_optimal::Settings::default(),
    )
    .unwrap();
    assert_eq!(sol.status, tomp_optimal::Status::Solved);
    let rel = (out.duration - sol.trajectory.duration).abs() / sol.trajectory.duration;
    assert!(
        rel < 0.01,
        "fallback {} vs optimal {}",
        out.duration,
        sol.trajectory.duration
    );
}

#[test]
fn with_the_fallback_off_an_untrusted_query_is_an_error_naming_the_cause() {
    let e = planner(Fallback::Refuse).plan(&far()).unwrap_err();
    assert!(
        matches!(e, PlanError::OutsideTrainingRange { index: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("q_start[1]"), "{e}");
    // The explicit strict settings refuse even with the fallback on.
    let strict = planner(Fallback::Optimal)
        .with_settings(PlanSettings {
            out_of_range_is_error: true,
            ..PlanSettings::default()
        })
        .unwrap();
    assert!(matches!(
        strict.plan(&far()),
        Err(PlanError::OutsideTrainingRange { .. })
    ));
    let novel = planner(Fallback::Optimal)
        .with_settings(PlanSettings {
            novelty_is_error: true,
            range_tolerance: 10.0, // only novelty decides
            ..PlanSettings::default()
        })
        .unwrap();
    assert!(matches!(novel.plan(&far()), Err(PlanError::Novel { .. })));
    // Warn: the learned plan with its warnings (the behaviour before the fallback).
    match planner(Fallback::Warn).plan(&far()) {
        Ok(out) => {
            assert_eq!(out.source, Source::Learned);
            assert_eq!(
                out.warnings.outside_training_range & (1 << 1 | 1 << 6),
                1 << 1 | 1 << 6
            );
            assert!(out.warnings.high_novelty, "novelty {}", out.novelty);
        }
        Err(e) => assert!(e.is_refusal(), "{e}"),
    }
}

#[test]
fn a_payload_off_the_flange_is_checked_with_its_own_centre_of_mass_and_inertia() {
    let p = planner(Fallback::Refuse);
    for (i, mut q) in queries(6, 9).into_iter().enumerate() {
        q.payload.mass = 3.0;
        q.payload.com = Some([0.10, -0.03 * i as f64, 0.08]);
        q.payload.inertia = Some([0.02, 0.025, 0.015, 0.001, -0.0005, 0.0]);
        let out = p.plan(&q).unwrap();
        // Independent RNEA with the same payload: the planner's torques are those.
        let mut m = Model::from_urdf_str(IRB).unwrap();
        m.set_payload(&payload_of(&q)).unwrap();
        let mut data = Data::new(&m);
        let tr = &out.trajectory;
        let mut point = Model::from_urdf_str(IRB).unwrap();
        point
            .set_payload(&tomp_dynamics::Payload::point_mass(
                3.0,
                nalgebra::Vector3::zeros(),
            ))
            .unwrap();
        let mut pdata = Data::new(&point);
        let mut differs = 0.0f64;
        for k in 0..tr.len() {
            let r = k * 6..(k + 1) * 6;
            let tau = tomp_dynamics::rnea(
                &m,
                &mut data,
                &tr.q[r.clone()],
                &tr.qd[r.clone()],
                &tr.qdd[r.clone()],
            );
            for j in 0..6 {
                let t = tr.tau[k * 6 + j];
                assert!(
                    (t - tau[j]).abs() <= 1e-9 * (1.0 + tau[j].abs()),
                    "sample {k} joint {j}"
                );
            }
            let tp = tomp_dynamics::rnea(
                &point,
                &mut pdata,
                &tr.q[r.clone()],
                &tr.qd[r.clone()],
                &tr.qdd[r],
            );
            for j in 0..6 {
                differs = differs.max((tr.tau[k * 6 + j] - tp[j]).abs());
            }
        }
        assert!(
            differs > 0.1,
            "the offset payload changed the torque by only {differs} N m"
        );
        check_trajectory(&q, &out, 1.05);
    }
    // A non-physical inertia is a typed error, not a plan.
    let mut q = queries(1, 9)[0].clone();
    q.payload.inertia = Some([-1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(matches!(p.plan(&q), Err(PlanError::Dynamics(_))));
    q.payload.inertia = None;
    q.payload.com = Some([f64::NAN, 0.0, 0.0]);
    assert!(matches!(p.plan(&q), Err(PlanError::Dynamics(_))));
}
