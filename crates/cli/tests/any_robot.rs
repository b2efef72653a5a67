//! Bring your own robot: `tomp sample -> generate -> train -> plan` through the binary at very small
//! size on the UR5e (analytic UR IK) and on the 7-joint Panda fixture (numeric IK, joint 3 held),
//! asserting what the results must be: every pose in the pools, every query solved, the dataset's and
//! the model's joint count, a plan that ends at the goal at rest within the torque margin.

mod common;

use common::*;
use std::path::Path;

fn joints(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The whole chain on one scenario; `nv` joints expected.
/// The whole pipeline on a small scenario; `held` lists the joints the cell never moves.
fn pipeline(scenario: &str, nv: usize, payload: f64, held: &[usize]) {
    let dir = scratch("any-robot", scenario.trim_end_matches(".toml"));
    let sc = root().join("fixtures/scenarios").join(scenario);
    let sc = sc.to_str().unwrap();
    let d = |x: &str| dir.join(x).to_str().unwrap().to_string();

    // sample: every grid pose of both boxes in the pools, with nv joints each
    run(&["sample", "--scenario", sc, "--out", &d("pools.json")]);
    let pools = json(&dir.join("pools.json"));
    let regions = pools["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 2);
    for r in regions {
        assert_eq!(
            r["q"].as_array().unwrap().len(),
            r["tried"].as_u64().unwrap() as usize
        );
        assert!(r["rejected"].as_array().unwrap().is_empty());
        assert!(r["max_position_error"].as_f64().unwrap() < 1e-9);
        assert_eq!(joints(&r["q"][0]).len(), nv);
    }

    // generate: every query solved, the dataset records nv joints
    run(&["generate", "--scenario", sc, "--out", &d("data"), "--quiet"]);
    let meta = json(&dir.join("data/dataset.json"));
    assert_eq!(meta["dof"].as_u64(), Some(nv as u64));
    let n_queries = meta["total_queries"].as_u64().unwrap();
    assert!(n_queries >= 32, "{n_queries}");

    // train at tiny size
    let (ok, _, err) = tomp(&[
        "train",
        "--dataset",
        &d("data"),
        "--out",
        &d("model.tomp"),
        "--inducing",
        "64",
        "--hyper-subset",
        "64",
        "--hyper-inducing",
        "64",
        "--hyper-iterations",
        "10",
    ]);
    assert!(ok, "train: {err}");
    let report = json(&dir.join("model.report.json"));
    assert_eq!(
        report["failed_records_skipped"].as_u64(),
        Some(0),
        "{report}"
    );
    assert_eq!(report["n"].as_u64(), Some(n_queries));

    // model info: every input's range and tolerance; the joints the cell holds are constants
    let info: serde_json::Value =
        serde_json::from_str(&run(&["model", "info", &d("model.tomp"), "--json"])).unwrap();
    assert_eq!(info["joint_names"].as_array().unwrap().len(), nv);
    let inputs = info["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 2 * nv + 1);
    let constant: Vec<&str> = inputs
        .iter()
        .filter(|i| i["constant"].as_bool().unwrap())
        .map(|i| i["name"].as_str().unwrap())
        .collect();
    let expected: Vec<String> = held
        .iter()
        .flat_map(|j| [format!("q_start[{j}]"), format!("q_goal[{j}]")])
        .collect();
    let mut constant_sorted = constant.clone();
    constant_sorted.sort();
    let mut expected_sorted: Vec<&str> = expected.iter().map(|s| s.as_str()).collect();
    expected_sorted.sort();
    assert_eq!(constant_sorted, expected_sorted, "{info}");
    for i in inputs {
        assert!(i["min"].as_f64().unwrap() <= i["max"].as_f64().unwrap());
        assert!(i["tolerance"].as_f64().unwrap() > 0.0);
        assert_eq!(
            i["length_scale"].is_null(),
            i["constant"].as_bool().unwrap()
        );
    }
    let text = run(&["model", "info", &d("model.tomp")]);
    assert!(
        text.contains("inputs") && text.contains("q_goal[0]"),
        "{text}"
    );

    // plan between a pool point of each box
    let q_start = joints(&regions[0]["q"][0]);
    let last = regions[1]["q"].as_array().unwrap().len() - 1;
    let q_goal = joints(&regions[1]["q"][last]);
    let out = d("plan.json");
    run(&[
        "plan",
        "--model",
        &d("model.tomp"),
        "--q-start",
        &csv(&q_start),
        "--q-goal",
        &csv(&q_goal),
        "--payload-mass",
        &format!("{payload}"),
        "--out",
        &out,
    ]);
    let plan = json(Path::new(&out));
    let traj = &plan["trajectory"];
    assert_eq!(traj["dof"].as_u64(), Some(nv as u64));
    let q = joints(&traj["q"]);
    assert_eq!(q.len() % nv, 0);
    let end = &q[q.len() - nv..];
    for j in 0..nv {
        assert!((q[j] - q_start[j]).abs() < 1e-9, "start joint {j}");
        assert!(
            (end[j] - q_goal[j]).abs() < 1e-6,
            "goal joint {j}: {} vs {}",
            end[j],
            q_goal[j]
        );
    }
    assert!(
        plan["end_position_error"].as_f64().unwrap() < 1e-6,
        "{}",
        plan["end_position_error"]
    );
    assert!(plan["end_velocity"].as_f64().unwrap() < 1e-6);
    // the planner checks every sample against the real limits: within its 5 % torque margin
    let tau = plan["peak_torque_utilization"].as_f64().unwrap();
    assert!(tau > 0.1 && tau <= 1.05, "peak torque utilisation {tau}");
    assert!(plan["peak_velocity_utilization"].as_f64().unwrap() <= 1.0 + 1e-9);
    assert!(plan["duration"].as_f64().unwrap() > 0.05);

    // the same start as encoders read it (every joint 5e-5 rad off): still the learned plan,
    // of nearly the same duration (this 64-point model's predictions are 1.5x over the torque
    // limit before the corrections, and which correction and slow-down passes run can change
    // with the start: 1.3 % measured on the Panda query; the shipped models' figure is the
    // evaluation's `start_noise` block)
    let measured: Vec<f64> = q_start
        .iter()
        .enumerate()
        .map(|(j, q)| q + if j % 2 == 0 { 5e-5 } else { -5e-5 })
        .collect();
    let out2 = d("plan_measured.json");
    run(&[
        "plan",
        "--model",
        &d("model.tomp"),
        "--q-start",
        &csv(&measured),
        "--q-goal",
        &csv(&q_goal),
        "--payload-mass",
        &format!("{payload}"),
        "--out",
        &out2,
    ]);
    let plan2 = json(Path::new(&out2));
    assert_eq!(
        plan["source"], plan2["source"],
        "{}",
        plan2["fallback_reason"]
    );
    let (t1, t2) = (
        plan["duration"].as_f64().unwrap(),
        plan2["duration"].as_f64().unwrap(),
    );
    assert!(
        ((t2 - t1) / t1).abs() < 0.02,
        "{t1} s from the exact start, {t2} s measured"
    );

    // the model file knows its joint count: a start of nv - 1 joints is refused, naming nv
    let (ok, _, err) = tomp(&[
        "plan",
        "--model",
        &d("model.tomp"),
        "--q-start",
        &csv(&q_start[..nv - 1]),
        "--q-goal",
        &csv(&q_goal),
    ]);
    assert!(!ok);
    assert!(
        err.contains(&format!("expected {nv}")) || err.contains(&format!("{nv} joints")),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ur5e_end_to_end_with_the_analytic_ur_solver() {
    // ur5e_demo.toml: 8 poses per box, 2 payloads (128 queries); the 5 kg rated payload
    // (tool vertical: the wrist's joint 5 is held at -pi/2)
    pipeline("ur5e_demo.toml", 6, 5.0, &[4]);
}

#[test]
fn seven_joint_chain_end_to_end_with_the_numeric_solver() {
    // panda_demo.toml: joint 3 held at 0, 8 poses per box, 2 payloads (128 queries)
    // (joint 3 by the scenario; joint 5 by the vertical tool, at 0 plus the IK's rounding noise)
    pipeline("panda_demo.toml", 7, 3.0, &[2, 4]);
}
