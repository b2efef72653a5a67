//! What limits a dataset's time-optimal motions, joint by joint: for every `STRIDE`-th solved
//! record, the peak torque utilisation `|tau_j| / tau_max_j` of each joint (full RNEA with
//! friction and the record's payload, at the record's samples), which joint sets the peak, and the
//! share of the motion each joint spends at its speed limit (`|qd_j| >= 0.98 qd_max_j`) or at its
//! torque bound (`|tau_j| >= 0.98` of the dataset's torque scale times `tau_max_j`). A motion that
//! cruises at a speed limit for most of its duration is one a kinematic planner (Ruckig) with the
//! same speed limits nearly matches: the dynamics only decide the short speed-up and slow-down.
//!
//! ```text
//! cargo run --release -p tomp-benches --example utilisation -- MODEL DATASET_DIR [COUNT] [STRIDE]
//! ```
//!
//! `MODEL` gives the robot and its payload convention (any model trained on the dataset); `COUNT`
//! (default 1000) records, `STRIDE` (default 13) apart. Prints one JSON object.

use tomp_dynamics::Data;
use tomp_planner::TrainedModel;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, dataset, rest @ ..] = &args[..] else {
        return Err("usage: utilisation MODEL DATASET_DIR [COUNT] [STRIDE]".into());
    };
    let count: usize = rest.first().map(|s| s.parse()).transpose()?.unwrap_or(1000);
    let stride: usize = rest.get(1).map(|s| s.parse()).transpose()?.unwrap_or(13);
    if count == 0 || stride == 0 {
        return Err("COUNT and STRIDE must be > 0".into());
    }
    let (_, m) = TrainedModel::load(model)?;
    let ds = tomp_pipeline::dataset::Dataset::open(std::path::Path::new(dataset), false)?;
    let mut robot = m.robot.build()?;
    let mut data = Data::new(&robot);
    let d = m.dof;
    let tau_max = robot.effort_limit.clone();
    let qd_max = robot.velocity_limit.clone();
    let bound = 0.98 * ds.meta.torque_scale;
    // Per joint: peak utilisation per record, share of samples at the speed / torque bound.
    let mut peak = vec![Vec::new(); d];
    let mut at_speed = vec![Vec::new(); d];
    let mut at_torque = vec![Vec::new(); d];
    let mut sets_peak = vec![0usize; d];
    let (mut any_speed, mut any_torque, mut neither) = (Vec::new(), Vec::new(), Vec::new());
    // Per payload: (mass, records, records whose peak joint is each joint).
    let mut by_payload: Vec<(f64, usize, Vec<usize>)> = Vec::new();
    for r in ds.solved().step_by(stride).take(count) {
        let k = r.q.len() / d;
        if k == 0 {
            continue;
        }
        let mass = r.x[2 * d];
        robot.set_payload(&m.robot.payload(mass))?;
        let mut p = vec![0.0f64; d];
        let (mut ns, mut nt) = (vec![0usize; d], vec![0usize; d]);
        let (mut s_any, mut t_any, mut none) = (0usize, 0usize, 0usize);
        for i in 0..k {
            let rr = i * d..(i + 1) * d;
            let tau = tomp_dynamics::rnea(
                &robot,
                &mut data,
                &r.q[rr.clone()],
                &r.qd[rr.clone()],
                &r.qdd[rr.clone()],
            );
            let (mut sa, mut ta) = (false, false);
            for j in 0..d {
                let u = tau[j].abs() / tau_max[j];
                p[j] = p[j].max(u);
                if r.qd[i * d + j].abs() >= 0.98 * qd_max[j] {
                    ns[j] += 1;
                    sa = true;
                }
                if u >= bound {
                    nt[j] += 1;
                    ta = true;
                }
            }
            s_any += sa as usize;
            t_any += ta as usize;
            none += (!sa && !ta) as usize;
        }
        let top = (0..d).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap_or(0);
        sets_peak[top] += 1;
        match by_payload.iter_mut().find(|e| e.0 == mass) {
            Some(e) => {
                e.1 += 1;
                e.2[top] += 1;
            }
            None => {
                let mut c = vec![0; d];
                c[top] = 1;
                by_payload.push((mass, 1, c));
            }
        }
        for j in 0..d {
            peak[j].push(p[j]);
            at_speed[j].push(ns[j] as f64 / k as f64);
            at_torque[j].push(nt[j] as f64 / k as f64);
        }
        any_speed.push(s_any as f64 / k as f64);
        any_torque.push(t_any as f64 / k as f64);
        neither.push(none as f64 / k as f64);
    }
    let n = any_speed.len();
    if n == 0 {
        return Err(format!("{dataset}: no solved records").into());
    }
    by_payload.sort_by(|a, b| a.0.total_cmp(&b.0));
    let joints: Vec<_> = (0..d)
        .map(|j| {
            serde_json::json!({
                "joint": j + 1,
                "peak_utilization_median": median(&mut peak[j]),
                "sets_peak_pct": 100.0 * sets_peak[j] as f64 / n as f64,
                "time_at_speed_limit_pct": 100.0 * mean(&at_speed[j]),
                "time_at_torque_bound_pct": 100.0 * mean(&at_torque[j]),
            })
        })
        .collect();
    let payloads: Vec<_> = by_payload
        .iter()
        .map(|(mass, c, top)| {
            serde_json::json!({
                "payload_kg": mass,
                "records": c,
                "peak_joint_pct": top.iter().map(|&t| 100.0 * t as f64 / *c as f64).collect::<Vec<_>>(),
            })
        })
        .collect();
    let report = serde_json::json!({
        "model": model,
        "dataset": dataset,
        "records": n,
        "torque_bound": bound,
        "joints": joints,
        "time_any_joint_at_speed_limit_pct": 100.0 * mean(&any_speed),
        "time_any_joint_at_torque_bound_pct": 100.0 * mean(&any_torque),
        "time_at_neither_pct": 100.0 * mean(&neither),
        "by_payload": payloads,
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
