//! Random queries on the IRB 1100 fixture, shared by the bench, the examples and the tests:
//! box-to-box in the boxes of an earlier scenario draft (two 22 cm cubes at x 0.28, y ∓0.18,
//! z 0.20 m; the historical benchmark set), box-to-box in the boxes of
//! `fixtures/scenarios/fixed.toml` (22 cm cubes at x 0, y ∓0.30, z 0.42 m), and workspace-wide
//! (joint vectors uniform within the limits). Tool z pointing down, elbow-up/front/no-flip IK.
#![allow(dead_code)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use tomp_dynamics::ik::{Configuration, Elbow, OpwParameters, Shoulder, Wrist, opw_inverse};
use tomp_dynamics::{Friction, Model};
use tomp_optimal::{ModelDynamics, Query};

/// Path of the IRB 1100 fixture.
pub fn irb1100_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/robots/irb1100_4_058.urdf")
}

/// A fixture robot by name: `irb1100` (the default of the examples), `ur5e` or `panda`
/// (`fixtures/robots/franka_panda_dh.urdf`), as loaded.
pub fn fixture(name: &str) -> Option<ModelDynamics> {
    let file = match name {
        "irb1100" => "irb1100_4_058.urdf",
        "ur5e" => "ur5e.urdf",
        "panda" => "franka_panda_dh.urdf",
        _ => return None,
    };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/robots")
        .join(file);
    Some(ModelDynamics::new(
        Model::from_urdf_file(path).expect("fixture robot"),
    ))
}

/// The IRB 1100 as loaded (viscous + exact-sign Coulomb friction, armature from the URDF).
pub fn irb1100() -> ModelDynamics {
    let model = Model::from_urdf_file(irb1100_path()).expect("IRB 1100 fixture");
    assert_eq!(model.friction, Friction::Exact);
    ModelDynamics::new(model)
}

/// Payload centre of mass of the scenario and workspace queries: 3 cm along the tool axis.
pub const PAYLOAD_COM: [f64; 3] = [0.0, 0.0, 0.03];

/// Which random query set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuerySet {
    /// Box to box in the boxes of `fixtures/scenarios/fixed.toml`.
    Scenario,
    /// Joint vectors uniform within the limits (axes 1, 4 and 6 within ±180°).
    Workspace,
    /// Alternately one of each.
    Mixed,
}

impl QuerySet {
    /// Parses `scenario`, `workspace` or `mixed`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "scenario" => Some(Self::Scenario),
            "workspace" => Some(Self::Workspace),
            "mixed" => Some(Self::Mixed),
            _ => None,
        }
    }
}

/// `count` random queries of `set`, payload uniform in [0, 4] kg at [`PAYLOAD_COM`]. Workspace
/// queries whose holding torque at the start or goal exceeds 90 % of a limit are redrawn (no
/// motion exists when the robot cannot hold itself). The box sets need the IRB 1100 (its OPW
/// inverse kinematics); the workspace set takes any robot.
pub fn queries(model: &Model, set: QuerySet, count: usize, seed: u64) -> Vec<Query> {
    let params = if set == QuerySet::Workspace {
        None
    } else {
        Some(
            OpwParameters::from_model(model)
                .expect("OPW parameters (box queries need the IRB 1100)"),
        )
    };
    let config = Configuration {
        shoulder: Shoulder::Front,
        elbow: Elbow::Up,
        wrist: Wrist::NoFlip,
    };
    let rot = UnitQuaternion::from_euler_angles(0.0, PI, 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let in_box = |cy: f64, rng: &mut ChaCha8Rng| -> Vec<f64> {
        loop {
            let p = [
                rng.random_range(-0.11..0.11),
                cy + rng.random_range(-0.11..0.11),
                0.42 + rng.random_range(-0.11..0.11),
            ];
            let pose = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rot);
            if let Ok(sols) = opw_inverse(params.as_ref().expect("OPW parameters"), &pose)
                && let Some(s) = sols.get(config)
                && s.within_limits
            {
                return s.q.to_vec();
            }
        }
    };
    let mut m = model.clone();
    let mut data = tomp_dynamics::Data::new(&m);
    let zero = vec![0.0; m.nv];
    let mut holds = |m: &Model, q: &[f64]| -> bool {
        let tau = tomp_dynamics::rnea(m, &mut data, q, &zero, &zero);
        tau.iter()
            .zip(&m.effort_limit)
            .all(|(t, l)| t.abs() <= 0.9 * l)
    };
    (0..count)
        .map(|i| {
            let mass = rng.random_range(0.0..4.0);
            let workspace = match set {
                QuerySet::Scenario => false,
                QuerySet::Workspace => true,
                QuerySet::Mixed => i % 2 == 1,
            };
            let (q_start, q_goal) = if workspace {
                m.set_payload(&tomp_dynamics::Payload::point_mass(
                    mass,
                    nalgebra::Vector3::new(PAYLOAD_COM[0], PAYLOAD_COM[1], PAYLOAD_COM[2]),
                ))
                .expect("payload");
                let mut draw = |rng: &mut ChaCha8Rng| loop {
                    let q: Vec<f64> = (0..m.nv)
                        .map(|j| {
                            let (lo, hi) = (m.lower[j].max(-PI), m.upper[j].min(PI));
                            rng.random_range(lo..hi)
                        })
                        .collect();
                    if holds(&m, &q) {
                        return q;
                    }
                };
                (draw(&mut rng), draw(&mut rng))
            } else {
                let a = in_box(-0.30, &mut rng);
                let b = in_box(0.30, &mut rng);
                if (i / 2) % 2 == 0 { (a, b) } else { (b, a) }
            };
            Query {
                q_start,
                q_goal,
                payload_mass: mass,
                payload_com: PAYLOAD_COM,
            }
        })
        .collect()
}

/// `count` random queries: start in the in-feed box, goal in the out-feed box (or the reverse on
/// odd indices), payload uniform in [0, 4] kg at the flange origin.
pub fn box_queries(model: &Model, count: usize, seed: u64) -> Vec<Query> {
    let params = OpwParameters::from_model(model).expect("OPW parameters");
    let config = Configuration {
        shoulder: Shoulder::Front,
        elbow: Elbow::Up,
        wrist: Wrist::NoFlip,
    };
    let rot = UnitQuaternion::from_euler_angles(0.0, PI, 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let sample = |cy: f64, rng: &mut ChaCha8Rng| -> Vec<f64> {
        loop {
            let p = [
                0.28 + rng.random_range(-0.11..0.11),
                cy + rng.random_range(-0.11..0.11),
                0.20 + rng.random_range(-0.11..0.11),
            ];
            let pose = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rot);
            if let Ok(sols) = opw_inverse(&params, &pose)
                && let Some(s) = sols.get(config)
                && s.within_limits
            {
                return s.q.to_vec();
            }
        }
    };
    (0..count)
        .map(|i| {
            let a = sample(-0.18, &mut rng);
            let b = sample(0.18, &mut rng);
            let m = rng.random_range(0.0..4.0);
            let (q_start, q_goal) = if i % 2 == 0 { (a, b) } else { (b, a) };
            Query {
                q_start,
                q_goal,
                payload_mass: m,
                payload_com: [0.0; 3],
            }
        })
        .collect()
}
