//! `tomp plan`'s outputs: the FollowJointTrajectory goal (file and stdout) against the CSV of the
//! same resampled plan, and arguments checked before any work, a failed command leaving no file.
//! The model is the IRB 1100 stand-in of `crates/planner/tests/data`, queried between the centres
//! of its two joint-space boxes (a learned plan in well under a millisecond).

mod common;

use common::{scratch, tomp};
use std::path::{Path, PathBuf};

const Q_START: &str = "-0.6,0.2,0.1,0.0,0.5,0.0";
const Q_GOAL: &str = "0.6,0.4,-0.1,0.3,0.3,0.5";

fn model() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../planner/tests/data/irb1100_standin.tomp")
        .to_str()
        .unwrap()
        .to_string()
}

/// `tomp plan` of the test query (2 kg) with `extra` arguments: (success, stdout, stderr).
fn plan(extra: &[&str]) -> (bool, String, String) {
    plan_carrying("2", extra)
}

/// [`plan`] with another payload mass (kg).
fn plan_carrying(mass: &str, extra: &[&str]) -> (bool, String, String) {
    let m = model();
    let mut args = vec![
        "plan",
        "--model",
        &m,
        "--q-start",
        Q_START,
        "--q-goal",
        Q_GOAL,
        "--payload-mass",
        mass,
    ];
    args.extend_from_slice(extra);
    tomp(&args)
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn floats(list: &str) -> Vec<f64> {
    let inner = list.trim().trim_start_matches('[').trim_end_matches(']');
    if inner.trim().is_empty() {
        return vec![];
    }
    inner
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect()
}

/// One point of the goal YAML as `tomp plan` writes it.
#[derive(Debug, Default)]
struct Point {
    positions: Vec<f64>,
    velocities: Vec<f64>,
    accelerations: Vec<f64>,
    effort: Vec<f64>,
    sec: i64,
    nanosec: i64,
}

/// Reads back the layout `tomp plan` writes (one key per line), not YAML in general.
fn read_goal(yaml: &str) -> (Vec<String>, Vec<Point>) {
    let mut names = vec![];
    let mut points: Vec<Point> = vec![];
    let mut lines = yaml.lines();
    assert_eq!(lines.next(), Some("trajectory:"));
    for line in lines {
        let (key, value) = line
            .trim_start_matches([' ', '-'])
            .split_once(": ")
            .unwrap_or((line.trim(), ""));
        if line.starts_with("  - ") {
            points.push(Point::default());
        }
        match key {
            "joint_names" => {
                let inner = value.trim_start_matches('[').trim_end_matches(']');
                names = inner
                    .split(", ")
                    .map(|s| s.trim_matches('"').to_string())
                    .collect();
            }
            "points:" | "points" => {}
            "positions" => points.last_mut().unwrap().positions = floats(value),
            "velocities" => points.last_mut().unwrap().velocities = floats(value),
            "accelerations" => points.last_mut().unwrap().accelerations = floats(value),
            "effort" => points.last_mut().unwrap().effort = floats(value),
            "time_from_start" => {
                let p = points.last_mut().unwrap();
                let v = value.trim_start_matches('{').trim_end_matches('}');
                let (s, ns) = v.split_once(", ").unwrap();
                p.sec = s.trim_start_matches("sec: ").parse().unwrap();
                p.nanosec = ns.trim_start_matches("nanosec: ").parse().unwrap();
            }
            other => panic!("unexpected line {line:?} (key {other:?})"),
        }
    }
    (names, points)
}

/// The goal at 250 Hz: one point per resampled sample (the CSV of the same command), the joint
/// names of the URDF chain, times to the nanosecond and strictly increasing, the last point at
/// rest at the goal, effort empty unless asked for; `--format follow-joint-trajectory` prints
/// the same text.
#[test]
fn the_goal_is_the_resampled_plan() {
    let dir = scratch("plan-output", "goal");
    let (yaml_path, csv_path) = (dir.join("traj.yaml"), dir.join("traj.csv"));
    let (ok, _, err) = plan(&["--rate", "250", "--out", yaml_path.to_str().unwrap()]);
    assert!(ok, "{err}");
    let (ok, _, err) = plan(&["--rate", "250", "--out", csv_path.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert_eq!(files(&dir), ["traj.csv", "traj.yaml"]);
    let yaml = std::fs::read_to_string(&yaml_path).unwrap();
    let (names, points) = read_goal(&yaml);
    let expected: Vec<String> = (1..=6).map(|j| format!("joint_{j}")).collect();
    assert_eq!(names, expected);

    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(points.len(), rows.len());
    assert!(points.len() > 100, "{} points", points.len());
    let last = points.len() - 1;
    for (k, (p, r)) in points.iter().zip(&rows).enumerate() {
        assert_eq!(p.positions, r[1..7], "point {k}");
        if k < last {
            assert_eq!(p.velocities, r[7..13], "point {k}");
            assert_eq!(p.accelerations, r[13..19], "point {k}");
        }
        assert!(p.effort.is_empty());
        assert!((0..1_000_000_000).contains(&p.nanosec));
        let t = p.sec as f64 + p.nanosec as f64 * 1e-9;
        assert!((t - r[0]).abs() <= 0.5e-9, "point {k}: {t} vs {}", r[0]);
    }
    for w in points.windows(2) {
        assert!((w[1].sec, w[1].nanosec) > (w[0].sec, w[0].nanosec));
    }
    assert_eq!(points[1].sec * 1_000_000_000 + points[1].nanosec, 4_000_000);
    let end = &points[last];
    assert_eq!(end.velocities, [0.0; 6]);
    assert_eq!(end.accelerations, [0.0; 6]);
    for (q, g) in end.positions.iter().zip(floats(Q_GOAL)) {
        assert!((q - g).abs() < 1e-4);
    }

    let (ok, stdout, err) = plan(&["--rate", "250", "--format", "follow-joint-trajectory"]);
    assert!(ok, "{err}");
    assert_eq!(stdout, yaml);
    assert!(err.contains("source: learned"), "{err}");
    let (ok, stdout, err) = plan(&[
        "--rate",
        "250",
        "--format",
        "follow-joint-trajectory",
        "--with-effort",
    ]);
    assert!(ok, "{err}");
    let (_, with) = read_goal(&stdout);
    for (p, r) in with.iter().zip(&rows) {
        assert_eq!(p.effort, r[19..25]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad arguments are errors before any work, and a failed command writes nothing: no output
/// file, no temporary file, an existing file untouched.
#[test]
fn a_failed_command_leaves_no_file() {
    let dir = scratch("plan-output", "fail");
    let d = |x: &str| dir.join(x).to_str().unwrap().to_string();
    let cases: [(&[&str], &str); 6] = [
        (&["--out", &d("traj.txt")], "extension"),
        (&["--rate", "0", "--out", &d("traj.yaml")], "--rate 0"),
        (&["--rate", "-250", "--out", &d("traj.csv")], "--rate -250"),
        (&["--rate", "inf", "--out", &d("traj.json")], "--rate inf"),
        (&["--with-effort", "--out", &d("traj.csv")], "--with-effort"),
        (&["--out", &d("missing/traj.yaml")], "does not exist"),
    ];
    for (args, says) in cases {
        let (ok, stdout, err) = plan(args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(
            stdout.is_empty(),
            "{args:?} worked before failing: {stdout}"
        );
        assert!(files(&dir).is_empty(), "{args:?} left {:?}", files(&dir));
    }
    // Checked before planning, with the model's joint count.
    let m = model();
    let y = d("traj.yaml");
    let bad = [
        "plan",
        "--model",
        &m,
        "--q-start",
        "0,0",
        "--q-goal",
        Q_GOAL,
    ];
    let (ok, _, err) = tomp(&[&bad[..], &["--payload-mass", "nan", "--out", &y]].concat());
    assert!(!ok);
    assert!(err.contains("--payload-mass"));
    let (ok, _, err) = tomp(&[&bad[..], &["--out", &y]].concat());
    assert!(!ok);
    assert!(err.contains("--q-start has 2 values"));
    assert!(files(&dir).is_empty());
    // A plan that fails after the work started (payload outside the trained range, no
    // fallback) does not touch an existing file either.
    std::fs::write(dir.join("traj.yaml"), "before\n").unwrap();
    let (ok, _, err) = plan_carrying("40", &["--no-fallback", "--out", &d("traj.yaml")]);
    assert!(!ok);
    assert!(err.contains("outside the training range"), "{err}");
    assert_eq!(files(&dir), ["traj.yaml"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("traj.yaml")).unwrap(),
        "before\n"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_payload_above_the_trained_range_comes_from_the_optimal_planner_without_nan() {
    // The stand-in was trained on 0..4 kg: 4.5 kg is answered by the optimal fallback, which
    // says why; the summary and the JSON hold only what applies (no prediction, no novelty).
    let dir = scratch("plan-output", "heavy");
    let json = dir.join("plan.json");
    let (ok, stdout, stderr) = plan_carrying("4.5", &["--out", json.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let text = format!("{stdout}{stderr}");
    assert!(text.contains("source: optimal"), "{text}");
    assert!(
        text.contains("payload") && text.contains("outside the training range"),
        "{text}"
    );
    assert!(!text.contains("NaN"), "{text}");
    let body = std::fs::read_to_string(&json).unwrap();
    assert!(
        !body.contains("NaN") && !body.contains("null"),
        "a NaN or null in the plan JSON"
    );
    let v: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(v["source"], "optimal");
    assert!(v.get("predicted_duration").is_none() && v.get("novelty").is_none());
    assert!(v["duration"].as_f64().unwrap() > 0.0);
    assert!(v["peak_torque_utilization"].as_f64().unwrap() <= 1.05);
    // Without the fallback the same query is refused, naming the input.
    let (ok, _, stderr) = plan_carrying("4.5", &["--no-fallback"]);
    assert!(!ok && stderr.contains("payload"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_model_file_is_one_message_naming_it_once() {
    let (ok, _, err) = tomp(&[
        "plan",
        "--model",
        "/nonexistent/cell.tomp",
        "--q-start",
        Q_START,
        "--q-goal",
        Q_GOAL,
    ]);
    assert!(!ok);
    assert_eq!(err.matches("/nonexistent/cell.tomp").count(), 1, "{err}");
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// From a moving start: the optimal planner answers (the model plans from rest) and the CSV
/// resampled at 1 kHz and the JSON both start at the given state; a start no motion can follow
/// is refused naming the joint.
#[test]
fn a_moving_start_is_planned_from_its_state() {
    const QD: &str = "2.4,1.9,-1.5,2.9,-2.2,3.9";
    const QDD: &str = "4,-1.5,1.3,-0.75,0.8,-0.5";
    let dir = scratch("plan-output", "moving");
    let (csv_path, json_path) = (dir.join("traj.csv"), dir.join("plan.json"));
    let (c, j) = (csv_path.to_str().unwrap(), json_path.to_str().unwrap());
    let moving = ["--qd-start", QD, "--qdd-start", QDD];
    let (ok, out, err) = plan(&[&moving[..], &["--rate", "1000", "--out", c]].concat());
    assert!(ok, "{out}\n{err}");
    assert!(
        out.contains("source: optimal") && out.contains("moving start: the model plans from rest"),
        "{out}"
    );
    let (q0, qd0, qdd0) = (floats(Q_START), floats(QD), floats(QDD));
    let text = std::fs::read_to_string(&csv_path).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let first = &rows[0];
    assert_eq!(first[0], 0.0);
    for k in 0..6 {
        assert!(
            (first[1 + k] - q0[k]).abs() <= 1e-9,
            "q{k}: {}",
            first[1 + k]
        );
        assert!(
            (first[7 + k] - qd0[k]).abs() <= 1e-9,
            "qd{k}: {}",
            first[7 + k]
        );
        assert!(
            (first[13 + k] - qdd0[k]).abs() <= 1e-9,
            "qdd{k}: {}",
            first[13 + k]
        );
    }
    let (last, goal) = (&rows[rows.len() - 1], floats(Q_GOAL));
    for k in 0..6 {
        assert!((last[1 + k] - goal[k]).abs() <= 1e-4 && last[7 + k].abs() <= 1e-3);
    }
    assert!((rows[1][0] - 1e-3).abs() < 1e-12, "1 kHz: {}", rows[1][0]);
    // The whole output as JSON: the plan's own first sample is the start state too.
    let (ok, out, err) = plan(&[&moving[..], &["--out", j]].concat());
    assert!(ok, "{out}\n{err}");
    let v = common::json(&json_path);
    assert_eq!(v["source"], "optimal");
    let tr = &v["trajectory"];
    for k in 0..6 {
        let at = |key: &str| tr[key][k].as_f64().unwrap();
        assert!((at("q") - q0[k]).abs() <= 1e-9);
        assert!((at("qd") - qd0[k]).abs() <= 1e-9);
        assert!((at("qdd") - qdd0[k]).abs() <= 1e-9);
    }
    // Refused: joint 2 over its velocity limit (4.89 rad/s), and a list of the wrong length.
    let (ok, _, err) = plan(&["--qd-start", "0,0,-5.2,0,0,0"]);
    assert!(
        !ok && err.contains("joint 2") && err.contains("velocity limit"),
        "{err}"
    );
    let (ok, _, err) = plan(&["--qdd-start", "1,2"]);
    assert!(!ok && err.contains("--qdd-start has 2 values"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
