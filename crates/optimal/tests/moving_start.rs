//! Moving starts: closed form, Ruckig, the start state of the returned motion, the refusals and
//! rest-to-rest through the moving-start entry point.
//!
//! One joint moving alone, far from its torque limits, already on its velocity plateau toward
//! the goal (`v0 = v_max`, `a0 = 0`) has the jerk-limited optimum of the plateau followed by one
//! ramp down (no acceleration bound):
//!
//! ```text
//! T = d / v_max + sqrt(v_max / J)      (for d >= v_max sqrt(v_max / J))
//! ```

mod common;

use common::{fixture, ramp};
use rsruckig::prelude::*;
use tomp_optimal::{
    ModelDynamics, OptimalError, Preset, PrismaticAxes, Settings, StartState, Status, Workspace,
};

/// Position, velocity and acceleration at `t` of the profile from the plateau at `v` to rest at
/// `d > 0`.
fn plateau_end_profile(d: f64, v: f64, jerk: f64, t: f64) -> (f64, f64, f64) {
    let t1 = (v / jerk).sqrt();
    let total = d / v + t1;
    if t >= total - 2.0 * t1 {
        let (q, qd, qdd) = ramp(v, jerk, (total - t).max(0.0));
        (d - q, qd, -qdd)
    } else {
        (v * t, v, 0.0)
    }
}

#[test]
fn a_start_on_the_velocity_plateau_matches_the_closed_form() {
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
            let Some(jerk) = [settings.jerk_limit, 1000.0].into_iter().find(|&jerk| {
                let total = d / v + (v / jerk).sqrt();
                d >= v * (v / jerk).sqrt()
                    && common::profile_torque(&model, &q0, j, total, |t| {
                        plateau_end_profile(d, v, jerk, t)
                    }) <= 0.98
            }) else {
                eprintln!(
                    "{file} joint {}: no profile within the torque limits, skipped",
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
            let mut qd = vec![0.0; n];
            qd[j] = v;
            let qdd = vec![0.0; n];
            let start = StartState::new(&q0, &qd, &qdd);
            let sol = ws.solve_state(&mut robot, &start, &q1, &settings).unwrap();
            let closed = d / v + (v / jerk).sqrt();
            let t = sol.trajectory.duration;
            eprintln!(
                "{file} joint {}: d {d:.3} v {v:.3} J {jerk}: {t:.5} s against {closed:.5} ({:+.3} %), {} iterations",
                j + 1,
                100.0 * (t / closed - 1.0),
                sol.iterations
            );
            assert_eq!(
                sol.status,
                Status::Solved,
                "{file} joint {}: {}",
                j + 1,
                sol.message
            );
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

fn ruckig_duration(start: f64, v0: f64, a0: f64, goal: f64, v: f64, a: f64, j: f64) -> f64 {
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, 0.001);
    let mut input = InputParameter::new(None);
    input.current_position[0] = start;
    input.current_velocity[0] = v0;
    input.current_acceleration[0] = a0;
    input.target_position[0] = goal;
    input.max_velocity[0] = v;
    input.max_acceleration[0] = a;
    input.max_jerk[0] = j;
    let mut traj = rsruckig::prelude::Trajectory::new(None);
    otg.calculate(&input, &mut traj).expect("ruckig");
    traj.get_duration()
}

/// A prismatic axis without gravity or friction is a kinematic problem (acceleration limit =
/// force limit / mass): the optimum from a moving start is Ruckig's. The tolerance is
/// `tests/kinematic.rs`'s at the same grid (`N = 32`): not shorter than Ruckig by more than
/// 0.1 %, at most 1 % longer, since the uniform grid cannot place the profile's switching times
/// exactly.
#[test]
fn moving_starts_of_one_axis_match_ruckig() {
    // (start velocity, start acceleration, distance, v, F, m, jerk)
    let cases = [
        (-0.5, 0.0, 1.0, 1.0, 10.0, 2.0, 50.0),
        (-0.8, -2.0, 0.6, 1.0, 10.0, 2.0, 50.0),
        (0.3, 2.0, 1.0, 1.0, 10.0, 2.0, 50.0),
        (0.0, -3.0, 0.8, 1.5, 20.0, 2.0, 100.0),
        (0.9, -4.0, 0.3, 1.0, 10.0, 1.0, 60.0),
        (0.6, 3.0, 0.2, 1.0, 10.0, 2.0, 50.0),
    ];
    for (v0, a0, dist, v, f, m, j) in cases {
        let mut ax = PrismaticAxes::uniform(1, m, v, f);
        let settings = Settings {
            jerk_limit: j,
            ..Settings::default()
        };
        let mut ws = Workspace::new(1, &settings);
        let (q, qd, qdd) = ([0.2], [v0], [a0]);
        let start = StartState::new(&q, &qd, &qdd);
        let sol = ws
            .solve_state(&mut ax, &start, &[0.2 + dist], &settings)
            .unwrap();
        let r = ruckig_duration(0.2, v0, a0, 0.2 + dist, v, f / m, j);
        let t = sol.trajectory.duration;
        eprintln!(
            "v0 {v0} a0 {a0} dist {dist}: ours {t:.5} ruckig {r:.5} ratio {:.5} it {} status {:?} {}",
            t / r,
            sol.iterations,
            sol.status,
            sol.message
        );
        assert_eq!(sol.status, Status::Solved, "{}", sol.message);
        assert!(
            t >= r * (1.0 - 1e-3),
            "shorter than the time-optimal bound: {t} < {r}"
        );
        assert!(t <= r * 1.01, "more than 1% above Ruckig: {t} vs {r}");
    }
}

/// The returned motion starts exactly in the start state, and its jerk stays within the bound
/// between 1 kHz samples (a UR5e in motion on every joint).
#[test]
fn the_motion_starts_in_the_start_state() {
    let mut robot = ModelDynamics::new(fixture("ur5e.urdf"));
    let settings = Settings::default();
    let mut ws = Workspace::new(6, &settings);
    let q0 = [-1.0, -1.2, 1.0, -1.5, -1.4, 0.3];
    let qd = [0.8, -0.5, 0.6, 0.0, 1.2, -2.0];
    let qdd = [2.0, 1.0, -3.0, 4.0, 0.0, 5.0];
    let q1 = [0.5, -1.6, 1.5, -1.0, -1.0, 0.8];
    let start = StartState::new(&q0, &qd, &qdd);
    let sol = ws.solve_state(&mut robot, &start, &q1, &settings).unwrap();
    assert_eq!(sol.status, Status::Solved, "{}", sol.message);
    let tr = &sol.trajectory;
    let smp = tr.sample(&mut robot, 1e-3);
    for j in 0..6 {
        assert!((smp.q[0][j] - q0[j]).abs() <= 1e-9, "position {j}");
        assert!((smp.qd[0][j] - qd[j]).abs() <= 1e-9, "velocity {j}");
        assert!((smp.qdd[0][j] - qdd[j]).abs() <= 1e-9, "acceleration {j}");
        assert!((smp.q.last().unwrap()[j] - q1[j]).abs() <= 1e-9, "goal {j}");
    }
    let jmax = settings.jerk_limit;
    for w in smp.qdd.windows(2).zip(smp.t.windows(2)) {
        let ((a, b), dt) = ((&w.0[0], &w.0[1]), w.1[1] - w.1[0]);
        if dt < 1e-6 {
            continue;
        }
        for j in 0..6 {
            let jerk = (b[j] - a[j]).abs() / dt;
            assert!(jerk <= jmax * 1.001, "joint {j}: jerk {jerk} over {jmax}");
        }
    }
    assert!(sol.check.peak_jerk_utilization <= 1.001);
    assert!(sol.check.peak_velocity_utilization <= 1.001);
}

#[test]
fn starts_no_motion_can_follow_are_refused_naming_the_joint() {
    let mut ax = PrismaticAxes::uniform(2, 1.0, 1.0, 10.0);
    ax.lower = vec![-1.0; 2];
    ax.upper = vec![1.0; 2];
    let settings = Settings {
        jerk_limit: 50.0,
        ..Settings::default()
    };
    let mut ws = Workspace::new(2, &settings);
    let q0 = [0.0, 0.0];
    let goal = [0.5, 0.5];
    let mut run = |q: [f64; 2], qd: [f64; 2], qdd: [f64; 2]| {
        ws.solve_state(&mut ax, &StartState::new(&q, &qd, &qdd), &goal, &settings)
    };
    match run(q0, [0.0, 1.2], [0.0, 0.0]) {
        Err(OptimalError::StartVelocityOverLimit {
            joint: 1,
            value,
            limit,
        }) => {
            assert_eq!((value, limit), (1.2, 1.0))
        }
        other => panic!("{other:?}"),
    }
    // At 0.9 m/s accelerating outward at 5 m/s²: braking at 50 m/s³ it peaks at 1.15 m/s.
    match run(q0, [0.0, -0.9], [0.0, -5.0]) {
        Err(OptimalError::StartVelocityPeak {
            joint: 1,
            peak,
            limit,
        }) => {
            assert!((peak + 1.15).abs() < 1e-12 && limit == 1.0, "{peak}")
        }
        other => panic!("{other:?}"),
    }
    match run([0.0, 1.5], [0.0; 2], [0.0; 2]) {
        Err(OptimalError::OutsideLimits {
            what: "q_start",
            joint: 1,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // 0.9 m/s, 0.8 m from the limit: the quickest stop (0.9 sqrt(2 · 0.9 / 50) · 2/3 ≈ 0.114 m)
    // fits, and then 0.05 m from it no longer does.
    assert!(run([0.0, 0.2], [0.0, 0.9], [0.0; 2]).is_ok());
    match run([0.0, 0.95], [0.0, 0.9], [0.0; 2]) {
        Err(OptimalError::StartCannotStop {
            joint: 1,
            reach,
            limit,
        }) => {
            assert!(reach > 1.0 && limit == 1.0, "{reach}")
        }
        other => panic!("{other:?}"),
    }
    match run([-0.96, 0.0], [-0.2, 0.0], [-4.0, 0.0]) {
        Err(OptimalError::StartCannotStop {
            joint: 0,
            reach,
            limit,
        }) => {
            assert!(reach < -1.0 && limit == -1.0, "{reach}")
        }
        other => panic!("{other:?}"),
    }
    // Within the kinematic limits but over the force limit from the first instant: a solve
    // whose status says so.
    let sol = run(q0, [0.0, 0.5], [0.0, -12.0]).unwrap();
    assert_eq!(sol.status, Status::Infeasible, "{}", sol.message);
    assert!(sol.message.contains("joint index 1"), "{}", sol.message);
}

/// A start at rest through `solve_state` is `solve`, bit for bit, also after a moving start
/// on the same workspace (the QP pattern switches back).
#[test]
fn rest_to_rest_through_solve_state_is_solve() {
    let mut robot = ModelDynamics::new(fixture("ur5e.urdf"));
    let settings = Settings::default();
    let q0 = [-1.0, -1.2, 1.0, -1.5, -1.4, 0.3];
    let q1 = [0.5, -1.6, 1.5, -1.0, -1.0, 0.8];
    let zero = [0.0; 6];
    let strip = |mut s: tomp_optimal::Solution| {
        s.solve_time = 0.0;
        s.qp_time = 0.0;
        s
    };
    let fresh = strip(
        Workspace::new(6, &settings)
            .solve(&mut robot, &q0, &q1, &settings)
            .unwrap(),
    );
    let mut ws = Workspace::new(6, &settings);
    let rest = StartState::new(&q0, &zero, &zero);
    let via_state = strip(ws.solve_state(&mut robot, &rest, &q1, &settings).unwrap());
    assert_eq!(fresh, via_state);
    let qd = [0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
    let moving = ws
        .solve_state(
            &mut robot,
            &StartState::new(&q0, &qd, &zero),
            &q1,
            &settings,
        )
        .unwrap();
    assert_eq!(moving.status, Status::Solved, "{}", moving.message);
    let after = strip(ws.solve(&mut robot, &q0, &q1, &settings).unwrap());
    assert_eq!(fresh, after);
}

/// A warm start must begin in the moving start's state; one that does is solved.
#[test]
fn a_warm_start_must_begin_in_the_start_state() {
    let mut ax = PrismaticAxes::uniform(1, 2.0, 1.0, 10.0);
    let settings = Settings {
        jerk_limit: 50.0,
        ..Settings::default()
    };
    let mut ws = Workspace::new(1, &settings);
    let (q, qd, qdd) = ([0.2], [0.5], [1.0]);
    let start = StartState::new(&q, &qd, &qdd);
    let rest = ws.solve(&mut ax, &[0.2], &[1.0], &settings).unwrap();
    match ws.solve_state_from(&mut ax, &start, &[1.0], &rest.trajectory, &settings) {
        Err(OptimalError::GuessStartMismatch {
            what: "velocity",
            joint: 0,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    let first = ws.solve_state(&mut ax, &start, &[1.0], &settings).unwrap();
    assert_eq!(first.status, Status::Solved, "{}", first.message);
    let again = ws
        .solve_state_from(&mut ax, &start, &[1.0], &first.trajectory, &settings)
        .unwrap();
    assert_eq!(again.status, Status::Solved, "{}", again.message);
    let (t0, t1) = (first.trajectory.duration, again.trajectory.duration);
    assert!((t1 / t0 - 1.0).abs() < 1e-3, "{t0} vs {t1}");
}
