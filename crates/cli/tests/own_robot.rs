//! A user's own robot in three commands: `tomp init --urdf` on the third-party KUKA iiwa 14 URDF
//! (7 revolute joints, numeric IK, Drake armature tags), then `tomp demo --scenario` on the written
//! cell, held to what a user expects of it: at least 90 % of the test plans from the learned model,
//! every test plan within 5 % of the torque limits (checked by the planner at 1 kHz with exact
//! friction) and within the joint limits, and a mean sub-optimality against the optimal planner of
//! at most 3 %. Also `tomp init` on the fixtures (the IK kind each geometry has) and on a URDF
//! without torque limits.

mod common;

use common::*;
use std::path::PathBuf;

/// A reference URDF from ../shared/refs/urdf, or None (with a notice) where the folder is absent.
fn reference(name: &str) -> Option<PathBuf> {
    let p = root().join("../shared/refs/urdf").join(name);
    if !p.exists() {
        eprintln!("skipping {name}: {} not found", p.display());
        return None;
    }
    Some(p)
}

#[test]
fn init_then_demo_on_the_kuka_iiwa() {
    let Some(urdf) = reference("iiwa14_no_collision.urdf") else {
        return;
    };
    let started = std::time::Instant::now();
    let dir = scratch("own-robot", "iiwa");
    let cell = dir.join("cell.toml");
    let out = run(&[
        "init",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        cell.to_str().unwrap(),
    ]);
    eprintln!("{out}");
    assert!(out.contains("inverse kinematics: numeric"), "{out}");
    assert!(
        out.contains("check: every one of the 16 grid poses reachable"),
        "{out}"
    );
    let text = std::fs::read_to_string(&cell).unwrap();
    assert!(text.contains("ik = \"numeric\""), "{text}");
    assert!(text.contains("hold = [\"iiwa_joint_3\"]"), "{text}");
    assert!(text.contains("\nseed = ["), "{text}");
    let t_init = started.elapsed().as_secs_f64();

    let out_dir = dir.join("out");
    let demo = run(&[
        "demo",
        "--scenario",
        cell.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ]);
    eprintln!("{demo}");
    let e = json(&out_dir.join("eval.json"));
    let queries = e["queries"].as_array().unwrap();
    assert_eq!(queries.len(), 60);
    let learned = queries
        .iter()
        .filter(|q| q["plan_source"] == "learned")
        .count();
    assert!(
        learned * 10 >= queries.len() * 9,
        "only {learned} of {} test plans from the learned model",
        queries.len()
    );
    // every shipped plan within 5 % of the torque limits, as the planner checked it
    for (i, q) in queries.iter().enumerate() {
        let u = q["plan_peak_utilization"].as_f64().unwrap();
        assert!(
            u <= 1.05 + 1e-9,
            "test query {i}: peak torque utilisation {u}"
        );
    }
    let row = |v: &str| {
        e["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["variant"] == v)
            .unwrap()
            .clone()
    };
    let prolong = row("prolong");
    assert!(
        prolong["torque_violation_pct"]["max"].as_f64().unwrap() <= 5.0 + 1e-9,
        "{prolong}"
    );
    assert!(prolong["within_margin_pct"].as_f64().unwrap() >= 100.0 - 1e-9);
    let subopt = prolong["subopt_pct"]["mean"].as_f64().unwrap();
    assert!(subopt <= 3.0, "mean sub-optimality {subopt} %");

    // within the joint limits: every test query planned again with the demo's model
    let model = tomp_dynamics::Model::from_urdf_file(&urdf).unwrap();
    let nv = model.nv;
    let model_path = out_dir.join("model.tomp");
    let mut worst = f64::NEG_INFINITY;
    for (i, q) in queries.iter().enumerate() {
        let x: Vec<f64> = q["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let plan_path = dir.join("plan.json");
        run(&[
            "plan",
            "--model",
            model_path.to_str().unwrap(),
            "--q-start",
            &csv(&x[..nv]),
            "--q-goal",
            &csv(&x[nv..2 * nv]),
            "--payload-mass",
            &format!("{:?}", x[2 * nv]),
            "--out",
            plan_path.to_str().unwrap(),
        ]);
        let plan = json(&plan_path);
        let qs: Vec<f64> = plan["trajectory"]["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(qs.len() % nv, 0);
        for row in qs.chunks(nv) {
            for (j, v) in row.iter().enumerate() {
                let over = (model.lower[j] - v).max(v - model.upper[j]);
                worst = worst.max(over);
                assert!(
                    over <= 1e-9,
                    "test query {i}: joint {j} at {v} outside [{}, {}]",
                    model.lower[j],
                    model.upper[j]
                );
            }
        }
    }
    eprintln!(
        "iiwa: {learned} of {} learned, mean sub-optimality {subopt:.3} %, max torque violation \
         {:.2} %, closest approach to a joint limit {:.3} rad; init {t_init:.1} s, all {:.1} s",
        queries.len(),
        prolong["torque_violation_pct"]["max"].as_f64().unwrap(),
        -worst,
        started.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn init_names_the_ik_each_fixture_geometry_has() {
    let dir = scratch("own-robot", "fixtures");
    for (file, ik) in [
        ("irb1100_4_058.urdf", "opw"),
        ("ur5e.urdf", "ur"),
        ("franka_panda_dh.urdf", "numeric"),
    ] {
        let urdf = root().join("fixtures/robots").join(file);
        let cell = dir.join(format!("{file}.toml"));
        let out = run(&[
            "init",
            "--urdf",
            urdf.to_str().unwrap(),
            "--out",
            cell.to_str().unwrap(),
        ]);
        assert!(out.contains(&format!("inverse kinematics: {ik}")), "{out}");
        let text = std::fs::read_to_string(&cell).unwrap();
        assert!(text.contains(&format!("ik = \"{ik}\"")), "{text}");
        // the written file is what `tomp sample` reads: every pose of both boxes in the pools
        let pools = dir.join(format!("{file}.pools.json"));
        let (ok, _, err) = tomp(&[
            "sample",
            "--scenario",
            cell.to_str().unwrap(),
            "--out",
            pools.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        for r in json(&pools)["regions"].as_array().unwrap() {
            assert_eq!(r["q"].as_array().unwrap().len(), 8, "{file}: {err}");
        }
        // no overwrite without --force
        let (ok, _, err) = tomp(&[
            "init",
            "--urdf",
            urdf.to_str().unwrap(),
            "--out",
            cell.to_str().unwrap(),
        ]);
        assert!(!ok && err.contains("--force"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn init_names_what_the_urdf_lacks() {
    // the work_r IRB 1100 export has effort="0.0" on every joint
    let Some(urdf) = reference("IRB1100_4kg_580_STD.urdf") else {
        return;
    };
    let dir = scratch("own-robot", "lacks");
    let (ok, _, err) = tomp(&[
        "init",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        dir.join("cell.toml").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("no torque limit"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
