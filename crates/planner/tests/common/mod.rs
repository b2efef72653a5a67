//! Shared fixtures of the runtime's tests: the stand-in model file (see
//! `tests/data/README.md`) and random queries in its two joint-space boxes. The pipeline's tests
//! include this file too, so both crates query the same boxes.
#![allow(dead_code, clippy::needless_range_loop)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;
use tomp_dynamics::{Data, Model};
use tomp_planner::{RobotDescription, TrainedModel};

pub const IRB: &str = include_str!("../../../../fixtures/robots/irb1100_4_058.urdf");
pub const UR5E: &str = include_str!("../../../../fixtures/robots/ur5e.urdf");
pub const DT: f64 = 0.004;
pub const BOX_A: [f64; 6] = [-0.6, 0.2, 0.1, 0.0, 0.5, 0.0];
pub const BOX_B: [f64; 6] = [0.6, 0.4, -0.1, 0.3, 0.3, 0.5];
pub const HALF: f64 = 0.15;
pub const PAYLOADS: [f64; 3] = [0.0, 2.0, 4.0];

/// Duration law of the stand-in ground truth the stand-in model was trained on (s).
pub fn duration(a: &[f64], b: &[f64], mu: f64) -> f64 {
    let r = [1.2, 0.6, 0.6, 1.5, 1.0, 1.5];
    let s: f64 = a
        .iter()
        .zip(b)
        .zip(r)
        .map(|((x, y), r)| ((y - x) / r).powi(2))
        .sum::<f64>()
        / 6.0;
    (0.25 + 0.35 * s.sqrt()) * (1.0 + 0.04 * mu)
}

/// Path of a model file in `crates/planner/tests/data`.
pub fn data_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../planner/tests/data")
        .join(name)
}

/// The IRB 1100 stand-in model (written by `tomp-pipeline`'s `fixture_models` example).
pub fn standin() -> &'static TrainedModel {
    static M: OnceLock<TrainedModel> = OnceLock::new();
    M.get_or_init(|| {
        TrainedModel::load(data_path("irb1100_standin.tomp"))
            .expect("tests/data/irb1100_standin.tomp")
            .1
    })
}

pub fn box_point(rng: &mut ChaCha8Rng, centre: &[f64; 6]) -> Vec<f64> {
    centre
        .iter()
        .map(|c| c + rng.random_range(-HALF..HALF))
        .collect()
}

/// Random test queries inside the boxes (off the training points) and inside the stand-in
/// model's training range (so that the learned model answers them, not the fallback), random
/// payload in [0, 4].
pub fn queries(n: usize, seed: u64) -> Vec<tomp_planner::PlanInput> {
    let m = standin();
    let inside = |v: &[f64], offset: usize| {
        v.iter()
            .enumerate()
            .all(|(j, x)| (m.input_min[offset + j]..=m.input_max[offset + j]).contains(x))
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let (a, b) = (box_point(&mut rng, &BOX_A), box_point(&mut rng, &BOX_B));
        let (q_start, q_goal) = if out.len() % 2 == 0 { (a, b) } else { (b, a) };
        let payload = rng.random_range(0.0..4.0);
        if inside(&q_start, 0) && inside(&q_goal, 6) {
            out.push(tomp_planner::PlanInput::new(q_start, q_goal, payload));
        }
    }
    out
}

/// The request's whole payload, built here from its fields (not by the planner).
pub fn payload_of(q: &tomp_planner::PlanInput) -> tomp_dynamics::Payload {
    let c = q
        .payload
        .com
        .unwrap_or(RobotDescription::from_urdf(IRB).payload_com);
    let [xx, yy, zz, xy, xz, yz] = q.payload.inertia.unwrap_or([0.0; 6]);
    tomp_dynamics::Payload {
        mass: q.payload.mass,
        com: nalgebra::Vector3::new(c[0], c[1], c[2]),
        inertia: nalgebra::Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
    }
}

/// Independent torque recomputation with a fresh dynamics model.
pub fn check_trajectory(q: &tomp_planner::PlanInput, out: &tomp_planner::PlanOutput, allowed: f64) {
    check_scaled(q, out, allowed, 1.0)
}

/// As [`check_trajectory`], for a planner that may speed up down to `min_scale`.
pub fn check_scaled(
    q: &tomp_planner::PlanInput,
    out: &tomp_planner::PlanOutput,
    allowed: f64,
    min_scale: f64,
) {
    let mut m = Model::from_urdf_str(IRB).unwrap();
    m.set_payload(&payload_of(q)).unwrap();
    let mut data = Data::new(&m);
    let tr = &out.trajectory;
    let d = 6;
    let k = tr.len();
    assert!(k >= 3);
    let mut peak: f64 = 0.0;
    for i in 0..k {
        let r = i * d..(i + 1) * d;
        let tau = tomp_dynamics::rnea(
            &m,
            &mut data,
            &tr.q[r.clone()],
            &tr.qd[r.clone()],
            &tr.qdd[r.clone()],
        );
        for j in 0..d {
            let u = tau[j].abs() / m.effort_limit[j];
            assert!(u <= allowed + 1e-9, "sample {i} joint {j}: utilisation {u}");
            assert!((tau[j] - tr.tau[i * d + j]).abs() <= 1e-9 * (1.0 + tau[j].abs()));
            assert!(tr.qd[i * d + j].abs() <= m.velocity_limit[j] * (1.0 + 1e-12));
            peak = peak.max(u);
        }
    }
    // The reported peak covers the samples and the 1 kHz check between them.
    assert!(peak <= out.peak_torque_utilization + 1e-9);
    assert!(out.peak_torque_utilization <= allowed + 1e-9);
    // Starts at the start at rest, ends at the goal at rest.
    for j in 0..d {
        assert!((tr.q[j] - q.q_start[j]).abs() < 1e-12);
        assert!(tr.qd[j].abs() < 1e-12);
        assert!((tr.q[(k - 1) * d + j] - q.q_goal[j]).abs() <= 1e-4);
        assert!(tr.qd[(k - 1) * d + j].abs() <= 1e-3);
    }
    assert!((tr.duration() - out.duration).abs() < 1e-12);
    if out.source == tomp_planner::Source::Learned {
        assert!(
            (out.duration
                - out.predicted_duration.max(out.primitive.duration)
                    * out.time_scaling
                    * out.time_warp.total())
            .abs()
                < 1e-9
        );
    }
    assert!(out.time_scaling >= min_scale);
}
