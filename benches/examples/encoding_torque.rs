//! How far over the torque limits a model's DMP³ encoding alone takes the ground truth: every
//! `STRIDE`-th solved record of a dataset is encoded with the model's DMP³ settings (as `tomp
//! train` does), decoded at the model's control period, and its peak `|tau_j| / tau_max_j` (full
//! RNEA with friction, the record's payload) compared with the ground truth's own peak at its
//! samples. The part of a raw prediction's torque overshoot that no GP can remove.
//!
//! ```text
//! cargo run --release -p tomp-benches --example encoding_torque -- MODEL DATASET_DIR [COUNT] [STRIDE]
//! ```
//!
//! `COUNT` (default 500) records, `STRIDE` (default 37) apart. Prints one JSON object.

use tomp_dmp3::{DecodeOptions, Demo, Dmp};
use tomp_dynamics::{Data, Model};
use tomp_planner::TrainedModel;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Peak torque utilisation over the samples (row-major, `d` per row).
fn peak(robot: &Model, data: &mut Data, limits: &[f64], q: &[f64], qd: &[f64], qdd: &[f64]) -> f64 {
    let d = robot.nv;
    let mut p: f64 = 0.0;
    for i in 0..q.len() / d {
        let r = i * d..(i + 1) * d;
        let tau = tomp_dynamics::rnea(robot, data, &q[r.clone()], &qd[r.clone()], &qdd[r]);
        for j in 0..d {
            p = p.max(tau[j].abs() / limits[j]);
        }
    }
    p
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, dataset, rest @ ..] = &args[..] else {
        return Err("usage: encoding_torque MODEL DATASET_DIR [COUNT] [STRIDE]".into());
    };
    let count: usize = rest.first().map(|s| s.parse()).transpose()?.unwrap_or(500);
    let stride: usize = rest.get(1).map(|s| s.parse()).transpose()?.unwrap_or(37);
    if count == 0 || stride == 0 {
        return Err("COUNT and STRIDE must be > 0".into());
    }
    let (_, m) = TrainedModel::load(model)?;
    let ds = tomp_pipeline::dataset::Dataset::open(std::path::Path::new(dataset), false)?;
    let mut robot = m.robot.build()?;
    let dmp = Dmp::new(m.dmp)?;
    let mut data = Data::new(&robot);
    let d = m.dof;
    let limits = robot.effort_limit.clone();
    let opts = DecodeOptions {
        dt: m.dt,
        tau: 1.0,
        tail: 0.0,
    };
    let (mut truth, mut encoded) = (Vec::new(), Vec::new());
    for r in ds.solved().step_by(stride).take(count) {
        let k = r.q.len() / d;
        let times: Vec<f64> = (0..k).map(|i| (i as f64 * m.dt).min(r.duration)).collect();
        let demo = Demo {
            dof: d,
            times,
            q: r.q.clone(),
            qd: Some(r.qd.clone()),
            qdd: Some(r.qdd.clone()),
            jerk: None,
        };
        let mut prim = dmp.encode(&demo)?;
        prim.y_init.copy_from_slice(&r.x[..d]);
        prim.goal.copy_from_slice(&r.x[d..2 * d]);
        let out = dmp.decode(&prim, &opts)?;
        robot.set_payload(&m.robot.payload(r.x[2 * d]))?;
        truth.push(peak(&robot, &mut data, &limits, &r.q, &r.qd, &r.qdd));
        encoded.push(peak(&robot, &mut data, &limits, &out.q, &out.qd, &out.qdd));
    }
    if truth.is_empty() {
        return Err(format!("{dataset}: no solved records").into());
    }
    let mut ratio: Vec<f64> = encoded.iter().zip(&truth).map(|(e, g)| e / g).collect();
    let over = encoded.iter().filter(|&&e| e > 1.05).count();
    for v in [&mut truth, &mut encoded, &mut ratio] {
        v.sort_by(f64::total_cmp);
    }
    let stats = |v: &[f64]| {
        serde_json::json!({
            "median": quantile(v, 0.5),
            "p90": quantile(v, 0.9),
            "max": v[v.len() - 1],
        })
    };
    let report = serde_json::json!({
        "model": model,
        "dataset": dataset,
        "records": truth.len(),
        "ground_truth_peak": stats(&truth),
        "encoded_peak": stats(&encoded),
        "encoded_over_ground_truth": stats(&ratio),
        "encoded_over_1_05": over,
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
