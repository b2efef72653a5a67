//! Shared test fixtures: a stand-in ground truth on the IRB1100 fixture (tomp-optimal is not used
//! here so that these tests stay fast and independent of the solver).
//!
//! The stand-in: quintic (minimum-jerk) rest-to-rest motions between two joint-space boxes,
//! duration smooth in the query, T = 0.25 + 0.35 sqrt(sum_j (dq_j / r_j)^2 / n) (1 + 0.04 mu) s
//! with per-joint reference ranges r_j. Not time-optimal, but smooth and rest-to-rest like the
//! real ground truth; torque feasibility is left to the planner's check and time scaling.
#![allow(dead_code)]

#[path = "../../../planner/tests/common/mod.rs"]
mod runtime;
pub use runtime::*;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;
use tomp_pipeline::dataset::{DATASET_VERSION, Dataset, DatasetMeta, Record, status};
use tomp_pipeline::{HyperparameterChoice, TrainReport, TrainSettings, train};
use tomp_planner::{RobotDescription, TrainedModel};

pub fn quintic_record(index: usize, a: &[f64], b: &[f64], mu: f64) -> Record {
    quintic_record_in(index, a, b, mu, duration(a, b, mu))
}

/// [`quintic_record`] of duration `tf`.
pub fn quintic_record_in(index: usize, a: &[f64], b: &[f64], mu: f64, tf: f64) -> Record {
    let k = (tf / DT - 1e-6).ceil() as usize;
    let times: Vec<f64> = (0..k).map(|i| i as f64 * DT).chain([tf]).collect();
    let (mut q, mut qd, mut qdd) = (vec![], vec![], vec![]);
    for t in &times {
        let s = t / tf;
        let (p, v, acc) = (
            10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
            (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / tf,
            (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (tf * tf),
        );
        for j in 0..a.len() {
            let dq = b[j] - a[j];
            q.push(a[j] + dq * p);
            qd.push(dq * v);
            qdd.push(dq * acc);
        }
    }
    let mut x = a.to_vec();
    x.extend_from_slice(b);
    x.push(mu);
    Record {
        index,
        x,
        status: status::SOLVED,
        duration: tf,
        q,
        qd,
        qdd,
    }
}

/// `per_box` random points per box, every pair in both directions, every payload, plus one
/// failed record (skipped by training).
pub fn dataset(per_box: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a: Vec<Vec<f64>> = (0..per_box).map(|_| box_point(&mut rng, &BOX_A)).collect();
    let b: Vec<Vec<f64>> = (0..per_box).map(|_| box_point(&mut rng, &BOX_B)).collect();
    let mut records = Vec::new();
    for pa in &a {
        for pb in &b {
            for &mu in &PAYLOADS {
                let i = records.len();
                records.push(quintic_record(i, pa, pb, mu));
                let i = records.len();
                records.push(quintic_record(i, pb, pa, mu));
            }
        }
    }
    let i = records.len();
    records.push(Record {
        index: i,
        x: vec![0.0; 13],
        status: status::MAX_ITERATIONS,
        duration: f64::NAN,
        q: vec![],
        qd: vec![],
        qdd: vec![],
    });
    let meta = DatasetMeta {
        format: "tomp-dataset".into(),
        version: DATASET_VERSION,
        robot_name: "irb1100".into(),
        urdf_sha256: tomp_planner::file::sha256_hex(IRB),
        scenario: "test".into(),
        dof: 6,
        dt: DT,
        torque_scale: 1.0,
        total_queries: records.len(),
        chunk_size: 64,
        shard: (0, 1),
        generator: serde_json::json!({"stand-in": "quintic"}),
    };
    Dataset { meta, records }
}

pub fn settings() -> TrainSettings {
    TrainSettings {
        hyper: HyperparameterChoice::Fixed(tomp_sgpr::Hyperparameters::isotropic(
            13, 3.0, 1.0, 1e-5,
        )),
        ..TrainSettings::default()
    }
}

pub fn trained() -> &'static (TrainedModel, TrainReport) {
    static M: OnceLock<(TrainedModel, TrainReport)> = OnceLock::new();
    M.get_or_init(|| {
        train(
            &dataset(6, 1),
            RobotDescription::from_urdf(IRB),
            "test",
            &settings(),
        )
        .expect("train")
    })
}

pub const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><origin xyz="0.2 0 0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="10" effort="50"/></joint>
</robot>"#;

/// The crate example's pendulum model: six quintic motions of one joint, payload 0.5 kg.
pub fn pendulum() -> (TrainedModel, TrainReport) {
    let mut records = Vec::new();
    for (i, (a, b)) in [
        (-1.0, 1.0),
        (0.0, 1.5),
        (0.5, -0.5),
        (1.0, -1.0),
        (-0.5, 0.0),
        (0.2, 1.2),
    ]
    .into_iter()
    .enumerate()
    {
        let mut r = quintic_record(i, &[a], &[b], 0.5);
        // Duration law of the example: 0.3 + 0.2 |b - a| s.
        let tf: f64 = 0.3 + 0.2 * f64::abs(b - a);
        let k = (tf / DT - 1e-6).ceil() as usize;
        let times: Vec<f64> = (0..k).map(|i| i as f64 * DT).chain([tf]).collect();
        r.q.clear();
        r.qd.clear();
        r.qdd.clear();
        for t in &times {
            let s = t / tf;
            r.q.push(a + (b - a) * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5)));
            r.qd.push((b - a) * (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / tf);
            r.qdd
                .push((b - a) * (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (tf * tf));
        }
        r.duration = tf;
        records.push(r);
    }
    let meta = DatasetMeta {
        format: "tomp-dataset".into(),
        version: DATASET_VERSION,
        robot_name: "pendulum".into(),
        urdf_sha256: tomp_planner::file::sha256_hex(PENDULUM),
        scenario: "doc".into(),
        dof: 1,
        dt: DT,
        torque_scale: 1.0,
        total_queries: records.len(),
        chunk_size: 8,
        shard: (0, 1),
        generator: serde_json::Value::Null,
    };
    let settings = TrainSettings {
        hyper: HyperparameterChoice::Fixed(tomp_sgpr::Hyperparameters::isotropic(
            3, 2.0, 1.0, 1e-4,
        )),
        ..TrainSettings::default()
    };
    train(
        &Dataset { meta, records },
        RobotDescription::from_urdf(PENDULUM),
        "doc",
        &settings,
    )
    .expect("train the pendulum")
}
