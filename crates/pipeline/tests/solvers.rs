//! The scenario's solver choice: UR pools of the UR5e cell agree with numeric (DLS) pools of the same
//! cell, and the 7-joint fixture's numeric pools hold their redundancy parameter and reproduce every pose.

use std::path::PathBuf;
use tomp_active::{IkSolver, PoolFile, build_pools, build_pools_as};
use tomp_dynamics::{Data, Model, tool_pose};
use tomp_pipeline::scenario::Scenario;

fn load(name: &str) -> (Scenario, Model) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/scenarios")
        .join(name);
    let sc = Scenario::from_toml_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let model = Model::from_urdf_file(path.parent().unwrap().join(&sc.robot.urdf)).unwrap();
    (sc, model)
}

#[test]
fn ur5e_cell_pools_agree_between_the_analytic_and_the_numeric_solver() {
    let (sc, model) = load("ur5e.toml");
    assert_eq!(sc.robot.ik, IkSolver::Ur);
    let ur = build_pools(&sc, &model, "ur5e").unwrap();
    for r in &ur.regions {
        assert_eq!(r.q.len(), 64, "{}: {:?}", r.name, r.rejected);
        assert!(r.max_position_error < 1e-12, "{}", r.max_position_error);
    }
    // the same cell through DLS, seeded at the analytic solution of the first box's first pose
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios/ur5e.toml"),
    )
    .unwrap();
    let seed: Vec<String> = ur.regions[0].q[0]
        .iter()
        .map(|x| format!("{x:?}"))
        .collect();
    let numeric_text = text.replace("ik = \"ur\"", "ik = \"numeric\"").replace(
        "continuous_regions = true",
        &format!(
            "continuous_regions = true\n\n[robot.numeric]\nseed = [{}]",
            seed.join(", ")
        ),
    );
    let nsc = Scenario::from_toml_str(&numeric_text).unwrap();
    let numeric: PoolFile<Vec<f64>> = build_pools_as(&nsc, &model, "ur5e").unwrap();
    let mut worst = 0.0f64;
    for (a, b) in ur.regions.iter().zip(&numeric.regions) {
        assert_eq!(b.q.len(), 64, "{}: {:?}", b.name, b.rejected);
        for (qa, qb) in a.q.iter().zip(&b.q) {
            for j in 0..6 {
                worst = worst.max((qa[j] - qb[j]).abs());
            }
        }
    }
    eprintln!("UR5e cell: analytic vs numeric pools differ by at most {worst:e} rad");
    assert!(worst < 1e-7, "{worst:e}");
    // the 6-joint pool type refuses nothing here, the Vec one gives the same JSON arrays
    let back: PoolFile = PoolFile::from_json(&numeric.to_json().unwrap()).unwrap();
    assert_eq!(back.regions[0].q.len(), 64);
}

#[test]
fn seven_joint_fixture_pools_hold_the_redundancy_parameter() {
    let (sc, model) = load("panda_demo.toml");
    assert_eq!(model.nv, 7);
    // the fixed-size default pool type cannot hold 7 joints: a clear error, not a truncation
    let err = build_pools(&sc, &model, "panda").unwrap_err().to_string();
    assert!(err.contains("7 joints"), "{err}");
    let pools: PoolFile<Vec<f64>> = build_pools_as(&sc, &model, "panda").unwrap();
    let mut data = Data::new(&model);
    for r in &pools.regions {
        assert_eq!(r.q.len(), 8, "{}: {:?}", r.name, r.rejected);
        assert_eq!(r.joint_span.len(), 7);
        assert_eq!(r.joint_span[2], 0.0, "joint 3 is held");
        for (q, p) in r.q.iter().zip(&r.poses) {
            assert_eq!(q[2], 0.0);
            let got = tool_pose(&model, &mut data, q);
            let want = p.isometry();
            assert!((got.translation.vector - want.translation.vector).norm() < 1e-9);
            assert!(got.rotation.angle_to(&want.rotation) < 1e-9);
            for ((x, lo), hi) in q.iter().zip(&model.lower).zip(&model.upper) {
                assert!(x >= lo && x <= hi);
            }
        }
        // one branch: neighbouring corners are close in joint space (no jump to another solution)
        for (j, span) in r.joint_span.iter().enumerate() {
            assert!(*span < 1.5, "{}: joint {j} spans {span} rad", r.name);
        }
    }
    // a hold that is not a joint, a seed of the wrong length: errors naming them
    let bad = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/scenarios/panda_demo.toml"),
    )
    .unwrap();
    let sc2 = Scenario::from_toml_str(&bad.replace("hold = [\"joint3\"]", "hold = [\"joint33\"]"))
        .unwrap();
    let err = build_pools_as::<Vec<f64>>(&sc2, &model, "x")
        .unwrap_err()
        .to_string();
    assert!(err.contains("joint33"), "{err}");
    let sc3 = Scenario::from_toml_str(&bad.replace("0.7853981633974483]", "]")).unwrap();
    let err = build_pools_as::<Vec<f64>>(&sc3, &model, "x")
        .unwrap_err()
        .to_string();
    assert!(err.contains("6 entries"), "{err}");
    // numeric without [robot.numeric]: the defaults (no seed: found at the first box's centre, no
    // hold); analytic without a configuration: a parse error
    let none = bad.replace("[robot.numeric]", "[nothing]");
    let sc4 = Scenario::from_toml_str(&none).unwrap();
    let n = sc4.robot.numeric.as_ref().unwrap();
    assert!(n.seed.is_none() && n.hold.is_empty());
    let free: PoolFile<Vec<f64>> = build_pools_as(&sc4, &model, "panda").unwrap();
    for r in &free.regions {
        assert_eq!(r.q.len(), 8, "{}: {:?}", r.name, r.rejected);
    }
    let opw = bad.replace("ik = \"numeric\"", "ik = \"opw\"");
    let err = Scenario::from_toml_str(&opw).unwrap_err().to_string();
    assert!(err.contains("configuration"), "{err}");
}
