//! tomp-dynamics against Pinocchio (an independent implementation) on the fixtures and the reference URDFs.
//!
//! The reference numbers come from `tools/pinocchio_reference.py` (run by hand; see its header), stored in
//! `tests/data/pinocchio_reference.json`: RNEA, gravity, nonlinear effects, CRBA, ABA, joint and tool poses,
//! the tool Jacobian, RNEA derivatives and RNEA with a payload, at seeded random states, friction off,
//! armature from Drake's tags. Files under `../shared/refs/urdf` are skipped with a notice when absent.

use std::path::PathBuf;

use nalgebra::{DMatrix, Isometry3, Matrix3, Vector3};
use serde::Deserialize;
use tomp_dynamics::{
    ChainSpec, Data, Friction, Model, Payload, aba, compute_rnea_derivatives, crba,
    forward_kinematics, gravity, jacobian, nonlinear_effects, rnea,
};

/// Required agreement: max-norm error relative to the max-norm of Pinocchio's value.
const TOL: f64 = 1e-9;

#[derive(Deserialize)]
struct Reference {
    pinocchio_version: String,
    gravity: [f64; 3],
    payload: PayloadRef,
    robots: Vec<Robot>,
}

#[derive(Deserialize)]
struct PayloadRef {
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
}

#[derive(Deserialize)]
struct Robot {
    file: String,
    location: String,
    base: String,
    tip: String,
    nv: usize,
    joint_names: Vec<String>,
    armature: Vec<f64>,
    states: Vec<State>,
}

#[derive(Deserialize)]
struct Pose {
    translation: [f64; 3],
    rotation: [[f64; 3]; 3],
}

#[derive(Deserialize)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau_in: Vec<f64>,
    rnea: Vec<f64>,
    gravity: Vec<f64>,
    nonlinear_effects: Vec<f64>,
    crba: Vec<Vec<f64>>,
    aba: Vec<f64>,
    joint_poses: Vec<Pose>,
    tool_pose: Pose,
    jacobian: Vec<Vec<f64>>,
    dtau_dq: Vec<Vec<f64>>,
    dtau_dqd: Vec<Vec<f64>>,
    dtau_dqdd: Vec<Vec<f64>>,
    rnea_payload: Vec<f64>,
}

fn rel(ours: impl Iterator<Item = f64>, theirs: impl Iterator<Item = f64>) -> f64 {
    let (mut diff, mut scale) = (0.0f64, 0.0f64);
    for (a, b) in ours.zip(theirs) {
        diff = diff.max((a - b).abs());
        scale = scale.max(b.abs());
        assert!(a.is_finite(), "non-finite result");
    }
    if scale > 0.0 { diff / scale } else { diff }
}

fn rel_mat(ours: &DMatrix<f64>, theirs: &[Vec<f64>]) -> f64 {
    assert_eq!(ours.nrows(), theirs.len());
    let flat: Vec<f64> = theirs.iter().flat_map(|r| r.iter().copied()).collect();
    let ours_rows: Vec<f64> = (0..ours.nrows())
        .flat_map(|i| (0..ours.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| ours[(i, j)])
        .collect();
    assert_eq!(flat.len(), ours_rows.len());
    rel(ours_rows.into_iter(), flat.into_iter())
}

fn rel_pose(ours: &Isometry3<f64>, theirs: &Pose) -> f64 {
    let r = ours.rotation.to_rotation_matrix().into_inner();
    let ours_v: Vec<f64> = ours
        .translation
        .vector
        .iter()
        .copied()
        .chain((0..3).flat_map(|i| (0..3).map(move |j| r[(i, j)])))
        .collect();
    let theirs_v: Vec<f64> = theirs
        .translation
        .iter()
        .copied()
        .chain(theirs.rotation.iter().flat_map(|r| r.iter().copied()))
        .collect();
    rel(ours_v.into_iter(), theirs_v.into_iter())
}

fn load(robot: &Robot) -> Option<Model> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let path = match robot.location.as_str() {
        "project" => manifest.join("../..").join(&robot.file),
        _ => manifest.join("../../../shared/refs/urdf").join(&robot.file),
    };
    if !path.exists() {
        eprintln!("skipping {}: {} not found", robot.file, path.display());
        return None;
    }
    let spec = ChainSpec {
        base: Some(robot.base.clone()),
        tip: Some(robot.tip.clone()),
    };
    let mut model =
        Model::from_urdf_file_with(&path, &spec).unwrap_or_else(|e| panic!("{}: {e}", robot.file));
    model.set_friction(Friction::Off).unwrap();
    Some(model)
}

const QUANTITIES: [&str; 11] = [
    "rnea",
    "gravity",
    "nle",
    "crba",
    "aba",
    "joint_poses",
    "tool_pose",
    "jacobian",
    "dtau_dq",
    "dtau_dqd",
    "rnea_payload",
];

#[test]
fn agrees_with_pinocchio() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/pinocchio_reference.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let reference: Reference = serde_json::from_str(&text).unwrap();
    eprintln!("reference: Pinocchio {}", reference.pinocchio_version);
    eprintln!(
        "max relative error per quantity (max-norm of the difference / max-norm of Pinocchio's value):"
    );
    eprintln!(
        "{:<28} {}",
        "file",
        QUANTITIES.map(|q| format!("{q:>13}")).join("")
    );
    let payload = Payload {
        mass: reference.payload.mass,
        com: Vector3::from(reference.payload.com),
        inertia: Matrix3::from_fn(|i, j| reference.payload.inertia[i][j]),
    };
    let mut failures = Vec::new();
    let mut checked = 0;
    for robot in &reference.robots {
        let Some(mut model) = load(robot) else {
            continue;
        };
        checked += 1;
        assert_eq!(model.nv, robot.nv, "{}", robot.file);
        assert_eq!(model.joint_names, robot.joint_names, "{}", robot.file);
        assert_eq!(
            model.gravity(),
            Vector3::from(reference.gravity),
            "{}",
            robot.file
        );
        for (a, b) in model.armature.iter().zip(&robot.armature) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{}: armature {:?} vs {:?}",
                robot.file,
                model.armature,
                robot.armature
            );
        }
        let mut data = Data::new(&model);
        let mut worst = [0.0f64; QUANTITIES.len()];
        for s in &robot.states {
            let mut e = [0.0f64; QUANTITIES.len()];
            e[0] = rel(
                rnea(&model, &mut data, &s.q, &s.qd, &s.qdd).iter().copied(),
                s.rnea.iter().copied(),
            );
            // The four-lane RNEA (its own sine and cosine) must equal Pinocchio's too: the state
            // in every lane.
            let four = |v: &[f64]| v.repeat(tomp_dynamics::LANES);
            let mut tau4 = vec![0.0; tomp_dynamics::LANES * model.nv];
            tomp_dynamics::rnea4(
                &model,
                &mut data,
                &four(&s.q),
                &four(&s.qd),
                &four(&s.qdd),
                &mut tau4,
            );
            for lane in tau4.chunks_exact(model.nv) {
                e[0] = e[0].max(rel(lane.iter().copied(), s.rnea.iter().copied()));
            }
            e[1] = rel(
                gravity(&model, &mut data, &s.q).iter().copied(),
                s.gravity.iter().copied(),
            );
            e[2] = rel(
                nonlinear_effects(&model, &mut data, &s.q, &s.qd)
                    .iter()
                    .copied(),
                s.nonlinear_effects.iter().copied(),
            );
            e[3] = rel_mat(crba(&model, &mut data, &s.q), &s.crba);
            e[4] = rel(
                aba(&model, &mut data, &s.q, &s.qd, &s.tau_in)
                    .iter()
                    .copied(),
                s.aba.iter().copied(),
            );
            forward_kinematics(&model, &mut data, &s.q);
            e[5] = data
                .joint_poses
                .iter()
                .zip(&s.joint_poses)
                .map(|(a, b)| rel_pose(a, b))
                .fold(0.0, f64::max);
            e[6] = rel_pose(&data.tool_pose, &s.tool_pose);
            let jac = DMatrix::from_iterator(
                6,
                model.nv,
                jacobian(&model, &mut data, &s.q).iter().copied(),
            );
            e[7] = rel_mat(&jac, &s.jacobian);
            compute_rnea_derivatives(&model, &mut data, &s.q, &s.qd, &s.qdd);
            e[8] = rel_mat(&data.dtau_dq, &s.dtau_dq);
            e[9] = rel_mat(&data.dtau_dqd, &s.dtau_dqd);
            // d tau / d qdd is M (checked as crba above) and must equal Pinocchio's too
            let e_dqdd = rel_mat(&data.dtau_dqdd, &s.dtau_dqdd);
            e[3] = e[3].max(e_dqdd);
            model.set_payload(&payload).unwrap();
            e[10] = rel(
                rnea(&model, &mut data, &s.q, &s.qd, &s.qdd).iter().copied(),
                s.rnea_payload.iter().copied(),
            );
            model.set_payload(&Payload::default()).unwrap();
            for (w, x) in worst.iter_mut().zip(e) {
                *w = w.max(x);
            }
        }
        eprintln!(
            "{:<28} {}",
            robot.file.rsplit('/').next().unwrap(),
            worst.map(|x| format!("{x:>13.1e}")).join("")
        );
        for (q, w) in QUANTITIES.iter().zip(worst) {
            if w.is_nan() || w > TOL {
                failures.push(format!("{} {q}: {w:e}", robot.file));
            }
        }
    }
    assert!(checked >= 2, "the two fixtures must always be checked");
    assert!(
        failures.is_empty(),
        "disagreement with Pinocchio beyond {TOL:e}: {failures:#?}"
    );
}
