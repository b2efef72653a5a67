//! The correction of a training target (`Planner::correct_target`): a motion over its torque and
//! speed limits comes back at the same duration, start, goal and end state, within the speed
//! and joint limits and with a lower torque peak, as an independent decode and RNEA find.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use tomp_dmp3::{DecodeOptions, Dmp};
use tomp_dynamics::{Data, Model};
use tomp_planner::{PlanError, Planner};

/// Peak |tau_j| / tau_max_j and |qd_j| / qd_max_j of `prim` decoded at the model's rate,
/// recomputed here: the codec's own decoder and a fresh dynamics model (scalar RNEA).
fn utilisation(planner: &Planner, prim: &tomp_dmp3::Primitive, payload: f64) -> (f64, f64, f64) {
    let model = planner.model();
    let dmp = Dmp::new(model.dmp).unwrap();
    let tr = dmp
        .decode(
            prim,
            &DecodeOptions {
                dt: model.dt,
                tau: 1.0,
                tail: 0.0,
            },
        )
        .unwrap();
    let mut m = Model::from_urdf_str(IRB).unwrap();
    m.set_payload(&model.robot.payload(payload)).unwrap();
    let mut data = Data::new(&m);
    let d = m.nv;
    let (mut tp, mut vp, mut end) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..tr.len() {
        let r = i * d..(i + 1) * d;
        let tau = tomp_dynamics::rnea(
            &m,
            &mut data,
            &tr.q[r.clone()],
            &tr.qd[r.clone()],
            &tr.qdd[r.clone()],
        );
        for j in 0..d {
            tp = tp.max(tau[j].abs() / m.effort_limit[j]);
            vp = vp.max(tr.qd[i * d + j].abs() / m.velocity_limit[j]);
            assert!(
                (m.lower[j]..=m.upper[j]).contains(&tr.q[i * d + j]),
                "joint {j} leaves its limits at sample {i}"
            );
        }
    }
    let last = (tr.len() - 1) * d;
    for j in 0..d {
        end = end.max((tr.q[last + j] - prim.goal[j]).abs() + tr.qd[last + j].abs());
    }
    (tp, vp, end)
}

/// The model's payload convention (its centre of mass) with the request's mass.
fn payload(q: &tomp_planner::PlanInput) -> tomp_dynamics::Payload {
    standin().robot.payload(q.payload.mass)
}

#[test]
fn a_target_over_its_limits_is_corrected_at_its_own_duration() {
    let planner = Planner::from_trained(standin().clone()).unwrap();
    let (mut s, mut out) = (planner.scratch(), planner.output());
    let (mut over, mut lowered, mut within) = (0, 0, 0);
    for q in queries(24, 11) {
        let Ok(plan) = planner.plan(&q) else { continue };
        // The plan's primitive run 25 % faster than it was predicted: over the limits.
        let mut prim = plan.primitive.clone();
        prim.duration /= 1.25;
        let given = prim.clone();
        let (tp0, vp0, _) = utilisation(&planner, &prim, q.payload.mass);
        let c = planner
            .correct_target(&mut prim, &payload(&q), 1.0, 4, &mut s, &mut out)
            .unwrap();
        // What it measured before is what an independent RNEA measures.
        assert!(
            (c.torque_before - tp0).abs() <= 1e-9 * tp0,
            "{c:?} vs {tp0}"
        );
        assert!((c.speed_before - vp0).abs() <= 1e-9 * vp0, "{c:?} vs {vp0}");
        // Same motion ends, same duration.
        assert_eq!(prim.duration, given.duration);
        assert_eq!((&prim.y_init, &prim.goal), (&given.y_init, &given.goal));
        let (tp, vp, end) = utilisation(&planner, &prim, q.payload.mass);
        assert!(end < 1e-6, "end state off by {end}");
        assert!((c.torque_after - tp).abs() <= 1e-9 * tp, "{c:?} vs {tp}");
        assert!((c.speed_after - vp).abs() <= 1e-9 * vp, "{c:?} vs {vp}");
        assert!(vp <= 1.0 + 1e-6, "speed {vp} after {c:?}");
        if tp0 > 1.0 {
            over += 1;
            lowered += usize::from(tp < tp0);
            within += usize::from(tp <= 1.0 + 1e-3);
        }
    }
    // Measured: 21 of 24 over, all lowered, 20 within 0.1 % of the limits.
    assert!(over >= 12, "only {over} targets over their torque limits");
    assert!(lowered == over, "{lowered} of {over} lowered");
    assert!(
        within * 4 >= over * 3,
        "{within} of {over} within the limits"
    );
}

#[test]
fn a_target_correction_with_a_bad_goal_is_a_setting_error() {
    let planner = Planner::from_trained(standin().clone()).unwrap();
    let (mut s, mut out) = (planner.scratch(), planner.output());
    let q = &queries(1, 3)[0];
    let mut prim = planner.plan(q).unwrap().primitive;
    let before = prim.clone();
    for goal in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = planner
            .correct_target(&mut prim, &payload(q), goal, 2, &mut s, &mut out)
            .unwrap_err();
        assert!(matches!(e, PlanError::Setting { name: "goal", .. }), "{e}");
        assert_eq!(prim, before);
    }
}
