//! The solver on the IRB 1100 fixture through the `tomp_dynamics` adapter.
#[path = "../benches/box_queries.rs"]
mod box_queries;

use tomp_optimal::{QpSolver, RobotDynamics, Settings, Status, Workspace};

#[test]
fn adapter_jacobians_are_column_major_and_match_finite_differences() {
    let mut r = box_queries::irb1100();
    r.set_payload(2.0, [0.01, 0.0, 0.05]).unwrap();
    let q = [0.3, -0.4, 0.5, -0.6, 0.7, -0.8];
    let qd = [1.0, -0.5, 0.8, 2.0, -1.5, 3.0];
    let qdd = [5.0, -4.0, 3.0, -20.0, 15.0, -30.0];
    let (mut tau, mut a, mut b, mut c) = ([0.0; 6], [0.0; 36], [0.0; 36], [0.0; 36]);
    r.inverse_dynamics_derivatives(&q, &qd, &qdd, &mut tau, &mut a, &mut b, &mut c);
    let h = 1e-6;
    for (which, jac) in [(0, &a), (1, &b), (2, &c)] {
        for col in 0..6 {
            let mut x = [q, qd, qdd];
            x[which][col] += h;
            let mut tp = [0.0; 6];
            r.inverse_dynamics(&x[0], &x[1], &x[2], &mut tp);
            x[which][col] -= 2.0 * h;
            let mut tm = [0.0; 6];
            r.inverse_dynamics(&x[0], &x[1], &x[2], &mut tm);
            for row in 0..6 {
                let fd = (tp[row] - tm[row]) / (2.0 * h);
                let an = jac[row + 6 * col];
                assert!(
                    (fd - an).abs() < 1e-5 * (1.0 + an.abs()),
                    "d{which}[{row},{col}]: fd {fd} vs {an}"
                );
            }
        }
    }
}

#[test]
fn irb1100_payload_monotonicity_and_sampled_limits() {
    let mut r = box_queries::irb1100();
    let q = &box_queries::box_queries(&r.model, 1, 5)[0];
    let s = Settings::default();
    let mut ws = Workspace::new(6, &s);
    let mut last = 0.0;
    for m in [0.0, 2.0, 4.0] {
        r.set_payload(m, [0.0; 3]).unwrap();
        let sol = ws.solve(&mut r, &q.q_start, &q.q_goal, &s).unwrap();
        assert_eq!(sol.status, Status::Solved, "{m} kg: {}", sol.message);
        let t = sol.trajectory.duration;
        // Solver tolerance: the SLP tail stops within a few 1e-3 of the optimum.
        assert!(t >= last * (1.0 - 3e-3), "{m} kg: {t} < {last}");
        last = t;
        // Re-check the torques independently at 0.5 ms.
        let smp = sol.trajectory.sample(&mut r, 5e-4);
        let lim = r.effort_limit().to_vec();
        let peak = smp
            .tau
            .iter()
            .flat_map(|t| t.iter().zip(&lim).map(|(a, l)| a.abs() / l))
            .fold(0.0, f64::max);
        assert!(peak <= 1.0015, "{m} kg: peak torque utilisation {peak}");
        assert!(
            peak > 0.95,
            "{m} kg: a time-optimal motion saturates some joint, peak {peak}"
        );
    }
}

#[cfg(feature = "clarabel")]
#[test]
fn structured_and_clarabel_backends_give_the_same_durations() {
    let mut r = box_queries::irb1100();
    let queries = box_queries::box_queries(&r.model, 3, 11);
    let structured = Settings::default();
    assert_eq!(structured.qp_solver, QpSolver::Structured);
    let clarabel = Settings {
        qp_solver: QpSolver::Clarabel,
        ..Settings::default()
    };
    let mut ws = Workspace::new(6, &structured);
    for (i, q) in queries.iter().enumerate() {
        r.set_payload(q.payload_mass, q.payload_com).unwrap();
        let a = ws
            .solve(&mut r, &q.q_start, &q.q_goal, &structured)
            .unwrap();
        let b = ws.solve(&mut r, &q.q_start, &q.q_goal, &clarabel).unwrap();
        assert_eq!(a.status, Status::Solved, "query {i}: {}", a.message);
        assert_eq!(b.status, Status::Solved, "query {i}: {}", b.message);
        let rel = a.trajectory.duration / b.trajectory.duration - 1.0;
        assert!(
            rel.abs() < 5e-4,
            "query {i}: structured {} s vs Clarabel {} s",
            a.trajectory.duration,
            b.trajectory.duration
        );
        // A workspace's history does not change a solve.
        let again = ws
            .solve(&mut r, &q.q_start, &q.q_goal, &structured)
            .unwrap();
        assert_eq!(
            again.trajectory, a.trajectory,
            "query {i}: not reproducible"
        );
    }
}

#[cfg(not(feature = "clarabel"))]
#[test]
fn clarabel_backend_is_refused_without_its_feature() {
    let s = Settings {
        qp_solver: QpSolver::Clarabel,
        ..Settings::default()
    };
    let err = s.validate(6).unwrap_err().to_string();
    assert!(err.contains("clarabel"), "{err}");
}
