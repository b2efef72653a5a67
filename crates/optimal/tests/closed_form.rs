//! The accurate preset against closed-form and independent optima on the fixture robots.
//!
//! One joint moving alone, far from its torque limits, has the jerk-limited optimum of a velocity
//! plateau between two ramps (no acceleration bound):
//!
//! ```text
//! T = d / v_max + 2 sqrt(v_max / J)      (for d >= 2 v_max sqrt(v_max / J))
//! ```
//!
//! Every joint of every fixture robot is tried from the middle of its range; the test first checks
//! with the dynamics that this profile stays below the torque limits (every joint, exact
//! friction, 1 kHz), at the default jerk bound or else at 1000 rad/s³, and solves only those
//! cases. The planner knows nothing of the case: no special
//! path for one moving joint.

mod common;

use common::{fixture, ramp};
use tomp_dynamics::Model;
use tomp_optimal::{ModelDynamics, Preset, Settings, Status, Workspace};

/// Position, velocity and acceleration at `t` of the plateau profile from 0 to `d > 0`.
fn plateau_profile(d: f64, v: f64, jerk: f64, t: f64) -> (f64, f64, f64) {
    let t1 = (v / jerk).sqrt();
    let total = d / v + 2.0 * t1;
    if t <= 2.0 * t1 {
        ramp(v, jerk, t)
    } else if t >= total - 2.0 * t1 {
        let (q, qd, qdd) = ramp(v, jerk, (total - t).max(0.0));
        (d - q, qd, -qdd)
    } else {
        (v * t1 + v * (t - 2.0 * t1), v, 0.0)
    }
}

/// The largest torque utilisation of the profile of joint `j` from `q0` by `d` (1 kHz).
fn profile_torque(model: &Model, q0: &[f64], j: usize, d: f64, jerk: f64) -> f64 {
    let v = model.velocity_limit[j];
    let total = d / v + 2.0 * (v / jerk).sqrt();
    common::profile_torque(model, q0, j, total, |t| plateau_profile(d, v, jerk, t))
}

#[test]
fn one_joint_at_its_velocity_limit_matches_the_closed_form() {
    let settings = Settings::preset(Preset::Accurate);
    let mut solved = 0;
    for file in ["franka_panda_dh.urdf", "ur5e.urdf", "irb1100_4_058.urdf"] {
        let model = fixture(file);
        let n = model.nv;
        let mid: Vec<f64> = (0..n)
            .map(|j| 0.5 * (model.lower[j].max(-3.0) + model.upper[j].min(3.0)))
            .collect();
        let mut ws = Workspace::new(n, &settings);
        let mut robot = ModelDynamics::new(model.clone());
        let mut per_robot = 0;
        for j in 0..n {
            let range = model.upper[j].min(3.0) - model.lower[j].max(-3.0);
            let d = (0.6 * range).min(1.5);
            let v = model.velocity_limit[j];
            let mut q0 = mid.clone();
            q0[j] -= 0.5 * d;
            // The default jerk bound first; a lower one where its ramps need more torque than the
            // joint has (the optimum is then torque-bound, not this closed form).
            let Some(jerk) = [settings.jerk_limit, 1000.0].into_iter().find(|&jerk| {
                d >= 2.0 * v * (v / jerk).sqrt() && profile_torque(&model, &q0, j, d, jerk) <= 0.98
            }) else {
                eprintln!(
                    "{file} joint {}: no plateau within the torque limits, skipped",
                    j + 1
                );
                continue;
            };
            let settings = Settings {
                jerk_limit: jerk,
                ..settings.clone()
            };
            let mut q1 = q0.clone();
            q1[j] += d;
            let sol = ws.solve(&mut robot, &q0, &q1, &settings).unwrap();
            let closed = d / v + 2.0 * (v / jerk).sqrt();
            let t = sol.trajectory.duration;
            eprintln!(
                "{file} joint {}: d {d:.3} v {v:.3} J {jerk}: {t:.5} s against {closed:.5} ({:+.3} %), {} iterations",
                j + 1,
                100.0 * (t / closed - 1.0),
                sol.iterations
            );
            assert_eq!(sol.status, Status::Solved, "{file} joint {}", j + 1);
            assert!(
                (t / closed - 1.0).abs() <= 1e-3,
                "{file} joint {}: {t} s against the closed form {closed} s",
                j + 1
            );
            per_robot += 1;
        }
        assert!(per_robot >= 1, "{file}: only {per_robot} joints to test");
        solved += per_robot;
    }
    assert!(solved >= 5, "{solved} cases");
}

/// A UR5e motion bound by both: joint 1 swings 3 rad carrying 5 kg on a reaching arm (its ramps
/// into the velocity plateau are torque-bound) while joint 6 turns 3 rad at its velocity limit.
/// The reference is `tools/ipopt_reference.py` on this query (IPOPT on 96 intervals, no
/// regulariser, the same exact-friction 1 kHz check; 36 s of CPU):
///
/// ```text
/// tools/ipopt_reference.py fixtures/robots/ur5e.urdf QUERY.json   # T_ref 1.10448 s, peak 1.0007
/// ```
#[test]
fn a_torque_and_velocity_bound_motion_is_within_0_3_percent_of_ipopt() {
    const IPOPT_96: f64 = 1.104483598463714;
    let mut model = fixture("ur5e.urdf");
    model
        .set_payload(&tomp_dynamics::Payload::point_mass(
            5.0,
            nalgebra::Vector3::zeros(),
        ))
        .unwrap();
    let settings = Settings::preset(Preset::Accurate);
    let mut ws = Workspace::new(6, &settings);
    let mut robot = ModelDynamics::new(model);
    let q0 = [-1.5, -0.5, 0.3, -1.57, -1.57, -1.0];
    let q1 = [1.5, -0.5, 0.3, -1.57, -1.57, 2.0];
    let sol = ws.solve(&mut robot, &q0, &q1, &settings).unwrap();
    let t = sol.trajectory.duration;
    eprintln!(
        "{t:.5} s against IPOPT {IPOPT_96:.5} ({:+.3} %), peak torque {:.4}, peak velocity {:.4}",
        100.0 * (t / IPOPT_96 - 1.0),
        sol.check.peak_torque_utilization,
        sol.check.peak_velocity_utilization
    );
    assert_eq!(sol.status, Status::Solved, "{}", sol.message);
    // Both limits bind: a motion that is bound by only one of them is not this test.
    assert!(sol.check.peak_torque_utilization > 0.99);
    assert!(sol.check.peak_velocity_utilization > 0.99);
    assert!(
        (t / IPOPT_96 - 1.0).abs() <= 3e-3,
        "{t} s against {IPOPT_96} s"
    );
}
