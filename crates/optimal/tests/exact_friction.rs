//! One physics for every verdict: a `Solved` trajectory meets the exact-friction torque limits
//! (viscous + Coulomb with `sign(0) = 0`, armature, payload) at 1 kHz, re-checked here
//! independently of the solver's own check, on queries where the smooth (tanh) and the exact
//! friction models differ: velocity reversals and starts under gravity load.
#[path = "../benches/box_queries.rs"]
mod box_queries;

use box_queries::QuerySet;
use nalgebra::Vector3;
use tomp_dynamics::{Data, Friction, Model, Payload, rnea};
use tomp_optimal::{
    FrictionModel, ModelDynamics, OptimalError, RobotDynamics, Settings, Status, Trajectory,
    Workspace,
};

/// The IRB 1100 with tanh-smoothed Coulomb friction (0.05 rad/s) as its *physics*: what the
/// solver checked against before exact friction. Used only to show that these queries tell the
/// two models apart.
struct SmoothPhysics(ModelDynamics);

impl RobotDynamics for SmoothPhysics {
    fn nv(&self) -> usize {
        self.0.model.nv
    }
    fn lower(&self) -> &[f64] {
        &self.0.model.lower
    }
    fn upper(&self) -> &[f64] {
        &self.0.model.upper
    }
    fn velocity_limit(&self) -> &[f64] {
        &self.0.model.velocity_limit
    }
    fn effort_limit(&self) -> &[f64] {
        &self.0.model.effort_limit
    }
    fn set_payload(&mut self, mass: f64, com: [f64; 3]) -> Result<(), OptimalError> {
        self.0.set_payload(mass, com)
    }
    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let (m, d) = (&mut self.0.model, &mut self.0.data);
        m.friction = Friction::Smooth {
            velocity_scale: 0.05,
        };
        tau.copy_from_slice(rnea(m, d, q, qd, qdd));
    }
    fn inverse_dynamics_derivatives(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
        dq: &mut [f64],
        dqd: &mut [f64],
        dqdd: &mut [f64],
    ) {
        let (m, d) = (&mut self.0.model, &mut self.0.data);
        m.friction = Friction::Smooth {
            velocity_scale: 0.05,
        };
        tomp_dynamics::compute_rnea_derivatives(m, d, q, qd, qdd);
        tau.copy_from_slice(&d.tau);
        dq.copy_from_slice(d.dtau_dq.as_slice());
        dqd.copy_from_slice(d.dtau_dqd.as_slice());
        dqdd.copy_from_slice(d.dtau_dqdd.as_slice());
    }
}

/// At 1 kHz (and at `T`), from models of their own: the peak `|τ_j| / τ_max,j` under exact
/// friction, the same under tanh-smoothed friction (0.05 rad/s), and the largest difference
/// between the two models' torques at one sample, as a fraction of the limit.
fn check_at_1khz(traj: &Trajectory, payload: (f64, [f64; 3])) -> (f64, f64, f64) {
    let model = |friction: Friction| {
        let mut m = Model::from_urdf_file(box_queries::irb1100_path()).unwrap();
        m.set_friction(friction).unwrap();
        let c = payload.1;
        m.set_payload(&Payload::point_mass(
            payload.0,
            Vector3::new(c[0], c[1], c[2]),
        ))
        .unwrap();
        let d = Data::new(&m);
        (m, d)
    };
    let (me, mut de) = model(Friction::Exact);
    let (ms, mut ds) = model(Friction::Smooth {
        velocity_scale: 0.05,
    });
    let n = me.nv;
    let (mut q, mut qd, mut qdd, mut jk) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let count = (traj.duration / 1e-3).ceil() as usize;
    let (mut pe, mut ps, mut diff) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..=count {
        let t = (i as f64 * 1e-3).min(traj.duration);
        traj.at_time(t, &mut q, &mut qd, &mut qdd, &mut jk);
        let te = rnea(&me, &mut de, &q, &qd, &qdd).to_vec();
        let ts = rnea(&ms, &mut ds, &q, &qd, &qdd);
        for j in 0..n {
            let l = me.effort_limit[j];
            pe = pe.max(te[j].abs() / l);
            ps = ps.max(ts[j].abs() / l);
            diff = diff.max((te[j] - ts[j]).abs() / l);
        }
    }
    (pe, ps, diff)
}

/// Whether some joint reverses (its velocity changes sign with at least 0.05 rad/s on either
/// side) or starts under a gravity load of at least 20 % of its limit.
fn reverses_or_starts_loaded(traj: &Trajectory, hold: &[f64], limit: &[f64]) -> bool {
    let n = traj.dof;
    let (mut q, mut qd, mut qdd, mut jk) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut hi, mut lo) = (vec![0.0f64; n], vec![0.0f64; n]);
    let mut t = 0.0;
    while t <= traj.duration {
        traj.at_time(t, &mut q, &mut qd, &mut qdd, &mut jk);
        for j in 0..n {
            hi[j] = hi[j].max(qd[j]);
            lo[j] = lo[j].min(qd[j]);
        }
        t += 1e-3;
    }
    (0..n).any(|j| (hi[j] > 0.05 && lo[j] < -0.05) || hold[j].abs() > 0.2 * limit[j])
}

#[test]
fn solved_trajectories_meet_the_exact_friction_torque_limit_at_1khz() {
    let mut robot = box_queries::irb1100();
    let limits = robot.effort_limit().to_vec();
    let settings = Settings::default();
    assert_eq!(settings.check_dt, 1e-3);
    let mut ws = Workspace::new(6, &settings);
    let mut smooth = SmoothPhysics(box_queries::irb1100());
    let mut ws_smooth = Workspace::new(6, &settings);
    let mut queries = box_queries::queries(&robot.model, QuerySet::Scenario, 4, 3);
    queries.extend(box_queries::queries(
        &robot.model,
        QuerySet::Workspace,
        6,
        3,
    ));
    let (mut discriminating, mut smooth_violations, mut worst_smooth) = (0, 0, 0.0f64);
    for (i, q) in queries.iter().enumerate() {
        robot.set_payload(q.payload_mass, q.payload_com).unwrap();
        let sol = ws
            .solve(&mut robot, &q.q_start, &q.q_goal, &settings)
            .unwrap();
        assert_eq!(sol.status, Status::Solved, "query {i}: {}", sol.message);
        assert_eq!(sol.check.friction, FrictionModel::ExactCoulomb);
        assert_eq!(sol.check.rate_hz, 1000.0);
        let payload = (q.payload_mass, q.payload_com);
        let (exact, tanh, diff) = check_at_1khz(&sol.trajectory, payload);
        // The verdict: exact friction at 1 kHz within the check tolerance (the solver's own
        // check samples the same instants and more, so this is a re-check, not a bar lowered).
        assert!(
            exact <= settings.check_tolerance + 1e-12,
            "query {i}: Solved but the exact-friction 1 kHz peak is {exact}"
        );
        let mut hold = vec![0.0; 6];
        robot.inverse_dynamics(&q.q_start, &[0.0; 6], &[0.0; 6], &mut hold);
        // Somewhere along the motion the two models disagree by more than the tolerance.
        let differs = reverses_or_starts_loaded(&sol.trajectory, &hold, &limits)
            && diff > settings.check_tolerance - 1.0;
        discriminating += differs as usize;
        // The same query with the smooth model as physics (the old rule).
        smooth.set_payload(q.payload_mass, q.payload_com).unwrap();
        let old = ws_smooth
            .solve(&mut smooth, &q.q_start, &q.q_goal, &settings)
            .unwrap();
        if old.status == Status::Solved {
            let (e, _, _) = check_at_1khz(&old.trajectory, payload);
            worst_smooth = worst_smooth.max(e);
            smooth_violations += (e > settings.check_tolerance) as usize;
        }
        eprintln!(
            "query {i}: T {:.4} exact {exact:.5} tanh {tanh:.5} largest difference {diff:.4} differs {differs}; smooth-physics solve: T {:.4}",
            sol.trajectory.duration, old.trajectory.duration
        );
    }
    // The queries must be ones where the models differ, or the test shows nothing.
    assert!(
        discriminating >= queries.len() / 2,
        "only {discriminating} of {} queries tell smooth and exact friction apart",
        queries.len()
    );
    // And the old rule (smooth physics) does violate the exact limit on them.
    assert!(
        smooth_violations >= 1,
        "no smooth-physics solve violates exact friction (worst {worst_smooth}): the queries do not discriminate"
    );
    eprintln!(
        "{discriminating} discriminating queries; smooth-physics solves violating exact friction: {smooth_violations} (worst {worst_smooth:.4})"
    );
}
