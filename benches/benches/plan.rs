//! End-to-end planning latency with a model of the paper's shape: IRB1100 fixture, m = 8500
//! inducing points on 13 inputs, 181 outputs (M = 30 basis functions x 6 joints + T_f).
//!
//! No real ground-truth dataset of that size exists in the repository, so the model is fit with
//! fixed hyperparameters on a synthetic stand-in dataset of the same shape: quintic rest-to-rest
//! motions between two joint-space boxes, each slowed to the shortest duration within 97% of the
//! torque limits (see `record`), 31 x 31 box pairs x 9 payloads = 8649 queries. The prediction
//! cost depends only on m, d and the number of GP outputs; the decode / torque-check / prolong
//! cost on the trajectory length and on how often the learned duration is too short.
//!
//! Two models are fitted and cached in the target directory (`plan-bench-m8500-v3-*.tomp`, so
//! later runs skip the fits): the default one, whose 180 weights are compressed to k principal
//! components (k + 1 GP outputs), and the uncompressed baseline (181 GP outputs). **The stand-in
//! weights are far more redundant than real time-optimal ones** (a quintic's DMP³ weights are
//! one fixed shape per joint scaled by the joint's travel), so k here is optimistic; see
//! `examples/compression.rs` for k on a real dataset.
//!
//! Besides criterion's estimates, manual loops over 2000 plans on one thread print the median
//! and the 99th percentile of the wall time (`calculation_duration`) and of the thread CPU time.
//!
//! `CARGO_TARGET_DIR=/work/targets/planner cargo bench -p tomp-planner --bench plan`

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::PathBuf;
use tomp_pipeline::dataset::{DATASET_VERSION, Dataset, DatasetMeta, Record, status};
use tomp_pipeline::{HyperparameterChoice, OutputCompression, TrainSettings, train};
use tomp_planner::clock::thread_cpu_time;
use tomp_planner::{PlanInput, PlanSettings, Planner, RobotDescription, TrainedModel};

const IRB: &str = include_str!("../../fixtures/robots/irb1100_4_058.urdf");
const DT: f64 = 0.004;
const BOX_A: [f64; 6] = [-0.6, 0.2, 0.1, 0.0, 0.5, 0.0];
const BOX_B: [f64; 6] = [0.6, 0.4, -0.1, 0.3, 0.3, 0.5];
const HALF: f64 = 0.15;
const M: usize = 8500;

fn duration(a: &[f64], b: &[f64], mu: f64) -> f64 {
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

/// Stand-in ground truth, torque-limited like the real one: a quintic rest-to-rest motion
/// (minimum jerk) between `a` and `b`, slowed to the shortest duration at which its RNEA torque
/// (payload `mu`, exact friction) stays within 97% of the limits (the paper's 3% backoff) and
/// its speed within the velocity limits, found exactly with the planner's own time-scaling split.
fn record(index: usize, a: &[f64], b: &[f64], mu: f64, gt: &mut GroundTruth) -> Record {
    let base = duration(a, b, mu) * 0.3;
    let (q, qd, qdd, _) = quintic(a, b, base, DT / 8.0);
    gt.full.set_payload(&gt.spec.payload(mu)).unwrap();
    gt.rigid.set_payload(&gt.spec.payload(mu)).unwrap();
    gt.split.compute(&gt.rigid, &mut gt.data, &q, &qd, &qdd);
    let s = gt
        .split
        .min_scale(&gt.full, &gt.limits, &gt.vmax, 1.0, 100.0, 1e-6)
        .expect("feasible stand-in");
    let tf = base * s;
    let (q, qd, qdd, _) = quintic(a, b, tf, DT);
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

struct GroundTruth {
    spec: RobotDescription,
    full: tomp_dynamics::Model,
    rigid: tomp_dynamics::Model,
    data: tomp_dynamics::Data,
    split: tomp_planner::scaling::TorqueSplit,
    limits: Vec<f64>,
    vmax: Vec<f64>,
}

impl GroundTruth {
    fn new() -> Self {
        let spec = RobotDescription::from_urdf(IRB);
        let full = spec.build().unwrap();
        let mut rigid = full.clone();
        rigid.set_friction(tomp_dynamics::Friction::Off).unwrap();
        let data = tomp_dynamics::Data::new(&full);
        let limits = full.effort_limit.iter().map(|t| 0.97 * t).collect();
        let vmax = full.velocity_limit.clone();
        Self {
            spec,
            full,
            rigid,
            data,
            split: tomp_planner::scaling::TorqueSplit::new(6, 4096),
            limits,
            vmax,
        }
    }
}

type Samples4 = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn quintic(a: &[f64], b: &[f64], tf: f64, dt: f64) -> Samples4 {
    let k = (tf / dt - 1e-6).ceil() as usize;
    let times: Vec<f64> = (0..k).map(|i| i as f64 * dt).chain([tf]).collect();
    let (mut q, mut qd, mut qdd) = (vec![], vec![], vec![]);
    for t in &times {
        let s = t / tf;
        let p = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
        let v = (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / tf;
        let acc = (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (tf * tf);
        for j in 0..6 {
            let dq = b[j] - a[j];
            q.push(a[j] + dq * p);
            qd.push(dq * v);
            qdd.push(dq * acc);
        }
    }
    (q, qd, qdd, times)
}

fn point(rng: &mut ChaCha8Rng, c: &[f64; 6]) -> Vec<f64> {
    c.iter()
        .map(|c| c + rng.random_range(-HALF..HALF))
        .collect()
}

fn dataset() -> Dataset {
    // 31 x 31 pairs x 9 payloads (0..4 kg in 0.5 kg steps) = 8649 >= m queries, box1 -> box2.
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let a: Vec<Vec<f64>> = (0..31).map(|_| point(&mut rng, &BOX_A)).collect();
    let b: Vec<Vec<f64>> = (0..31).map(|_| point(&mut rng, &BOX_B)).collect();
    let mut records = Vec::new();
    let mut gt = GroundTruth::new();
    for pa in &a {
        for pb in &b {
            for k in 0..9 {
                let i = records.len();
                records.push(record(i, pa, pb, 0.5 * k as f64, &mut gt));
            }
        }
    }
    let meta = DatasetMeta {
        format: "tomp-dataset".into(),
        version: DATASET_VERSION,
        robot_name: "irb1100".into(),
        urdf_sha256: tomp_planner::file::sha256_hex(IRB),
        scenario: "bench-standin".into(),
        dof: 6,
        dt: DT,
        torque_scale: 1.0,
        total_queries: records.len(),
        chunk_size: 1024,
        shard: (0, 1),
        generator: serde_json::json!({"stand-in": "quintic"}),
    };
    Dataset { meta, records }
}

fn model_path(tag: &str) -> PathBuf {
    let dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    dir.join(format!("plan-bench-m8500-v3-{tag}.tomp"))
}

/// The paper-shaped model with the given weight compression, fitted once and cached.
fn model(tag: &str, compression: OutputCompression) -> TrainedModel {
    let path = model_path(tag);
    if let Ok((_, m)) = TrainedModel::load(&path)
        && m.gp.num_inducing() == M
    {
        eprintln!("using cached model {}", path.display());
        return m;
    }
    let settings = TrainSettings {
        num_inducing: M,
        hyper: HyperparameterChoice::Fixed(tomp_sgpr::Hyperparameters::isotropic(
            13, 3.0, 1.0, 1e-5,
        )),
        keep_variance: false,
        compression,
        ..TrainSettings::default()
    };
    let t = std::time::Instant::now();
    let (m, rep) = train(
        &dataset(),
        RobotDescription::from_urdf(IRB),
        "bench-standin",
        &settings,
    )
    .expect("train");
    eprintln!(
        "trained {tag}: n = {}, m = {} in {:.1} s (encode {:.1} s, compression {:.2} s, fit {:.1} s); saving {}",
        rep.n,
        rep.m,
        t.elapsed().as_secs_f64(),
        rep.encode_seconds,
        rep.compression_seconds,
        rep.fit_seconds,
        path.display()
    );
    if let Some(c) = &rep.compression {
        println!(
            "COMPRESSION {tag}: k = {} of {} components (tolerance {:e}), explained variance {:.12}, training reconstruction RMS {:.3e} std, max {:.3e} std, max weight error {:.3e}",
            c.components,
            c.outputs,
            c.tolerance,
            c.explained_variance,
            c.rms_error,
            c.max_error,
            c.max_weight_error
        );
    }
    m.save(&path).expect("save");
    m
}

fn queries(n: usize) -> Vec<PlanInput> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .map(|_| {
            // Box 1 -> box 2, like the training set (fresh points, not on the training grid).
            let (q_start, q_goal) = (point(&mut rng, &BOX_A), point(&mut rng, &BOX_B));
            PlanInput::new(q_start, q_goal, rng.random_range(0.0..4.0))
        })
        .collect()
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)]
}

fn manual_loop(name: &str, planner: &Planner, qs: &[PlanInput]) {
    let mut s = planner.scratch();
    let mut o = planner.output();
    for q in qs.iter().take(50) {
        let _ = planner.plan_into(q, &mut s, &mut o);
    }
    let mut lat = Vec::with_capacity(qs.len());
    let mut cpu = Vec::with_capacity(qs.len());
    let mut prolonged = 0usize;
    let mut failed = 0usize;
    let mut first_error = None;
    let mut samples = 0usize;
    for q in qs {
        let c0 = thread_cpu_time();
        let r = planner.plan_into(q, &mut s, &mut o);
        let c1 = thread_cpu_time();
        match r {
            Ok(()) => {
                lat.push(o.calculation_duration);
                cpu.push((c1 - c0) * 1e6);
                prolonged += (o.time_scaling > 1.0) as usize;
                samples += o.trajectory.len();
            }
            Err(e) => {
                failed += 1;
                first_error.get_or_insert(e.to_string());
            }
        }
    }
    let ok = lat.len();
    let med = percentile(&mut lat, 0.5);
    let p99 = percentile(&mut lat, 0.99);
    let max = percentile(&mut lat, 1.0);
    let cmed = percentile(&mut cpu, 0.5);
    let cp99 = percentile(&mut cpu, 0.99);
    let cmax = percentile(&mut cpu, 1.0);
    println!(
        "MANUAL {name}: {ok} plans ({failed} errors, {prolonged} prolonged, {:.1} samples/plan): wall median {med:.1} us, p99 {p99:.1} us, max {max:.1} us; thread CPU median {cmed:.1} us, p99 {cp99:.1} us, max {cmax:.1} us",
        samples as f64 / ok.max(1) as f64
    );
    if let Some(e) = first_error {
        println!("  first error: {e}");
    }
}

/// Prediction accuracy against the stand-in ground truth on 300 fresh test queries: the
/// duration's relative error, and the weights' error in units of each weight's spread (standard
/// deviation of the true weights over the test queries), for the uncompressed model (the GP's
/// own error), the compressed one, and between the two (the error the compression adds).
fn accuracy(full: &TrainedModel, pca: &TrainedModel, qs: &[PlanInput]) {
    let mut gt = GroundTruth::new();
    let dmp = tomp_dmp3::Dmp::new(full.dmp).unwrap();
    let nw = full.n_weights();
    let (mut truth, mut yf, mut yp) = (Vec::new(), Vec::new(), Vec::new());
    let mut rel = Vec::new();
    for (i, q) in qs.iter().enumerate().take(300) {
        let r = record(i, &q.q_start, &q.q_goal, q.payload.mass, &mut gt);
        let k = r.q.len() / 6;
        let mut times: Vec<f64> = (0..k).map(|i| i as f64 * DT).collect();
        *times.last_mut().unwrap() = r.duration;
        let demo = tomp_dmp3::Demo {
            dof: 6,
            times,
            q: r.q.clone(),
            qd: Some(r.qd.clone()),
            qdd: Some(r.qdd.clone()),
            jerk: None,
        };
        let mut prim = dmp.encode(&demo).unwrap();
        prim.y_init.copy_from_slice(&q.q_start);
        prim.goal.copy_from_slice(&q.q_goal);
        truth.extend_from_slice(&prim.weights.data);
        let x = q.query();
        let a = full.predict_mean(&x).unwrap();
        let b = pca.predict_mean(&x).unwrap();
        rel.push((b[nw] - r.duration) / r.duration);
        yf.extend_from_slice(&a[..nw]);
        yp.extend_from_slice(&b[..nw]);
    }
    let n = truth.len() / nw;
    let mut sd = vec![0.0; nw];
    for j in 0..nw {
        let mean = (0..n).map(|i| truth[i * nw + j]).sum::<f64>() / n as f64;
        let v = (0..n)
            .map(|i| (truth[i * nw + j] - mean).powi(2))
            .sum::<f64>()
            / n as f64;
        sd[j] = v.sqrt().max(1e-300);
    }
    let err = |a: &[f64], b: &[f64]| {
        let (mut ss, mut mx) = (0.0f64, 0.0f64);
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            let e = (x - y).abs() / sd[i % nw];
            ss += e * e;
            mx = mx.max(e);
        }
        ((ss / a.len() as f64).sqrt(), mx)
    };
    let (gr, gm) = err(&yf, &truth);
    let (pr, pm) = err(&yp, &truth);
    let (cr, cm) = err(&yp, &yf);
    println!(
        "WEIGHTS vs stand-in truth (300 test queries, units of each weight's test std): uncompressed GP RMS {gr:.3e} max {gm:.3e}; compressed RMS {pr:.3e} max {pm:.3e}; compressed vs uncompressed RMS {cr:.3e} max {cm:.3e}"
    );
    let mut abs: Vec<f64> = rel.iter().map(|r| r.abs()).collect();
    let (med, p95, max) = (
        percentile(&mut abs, 0.5),
        percentile(&mut abs, 0.95),
        percentile(&mut abs, 1.0),
    );
    let short = rel.iter().filter(|r| **r < 0.0).count();
    println!(
        "DURATION (compressed model) vs stand-in truth (300 test queries): |rel err| median {med:.4}, p95 {p95:.4}, max {max:.4}; {short} predicted too short"
    );
}

/// GP mean alone (the model's own layout), thread CPU time over the queries.
fn gp_alone(name: &str, model: &TrainedModel, qs: &[PlanInput]) {
    let gp = &model.gp;
    let mut gs = gp.scratch();
    let mut y = vec![0.0; gp.n_outputs()];
    let mut cpu = Vec::with_capacity(qs.len());
    for q in qs {
        let x = q.query();
        let c0 = thread_cpu_time();
        gp.predict_mean_into(&x, &mut gs, &mut y).unwrap();
        cpu.push((thread_cpu_time() - c0) * 1e6);
        black_box(y[y.len() - 1]);
    }
    let med = percentile(&mut cpu, 0.5);
    let p99 = percentile(&mut cpu, 0.99);
    println!(
        "MANUAL GP mean alone, {name} ({} outputs): thread CPU median {med:.1} us, p99 {p99:.1} us",
        gp.n_outputs()
    );
}

/// The k that the default tolerance gives on real time-optimal data (14,336 IRB1100 records of
/// the `fixed` scenario, `examples/compression.rs`): the latency at a realistic k.
const K_REAL: usize = 82;

fn bench(c: &mut Criterion) {
    let full_model = model("none", OutputCompression::None);
    let pca_model = model("pca-default-3e-3", OutputCompression::default());
    let real_model = model(
        &format!("pca-k{K_REAL}"),
        OutputCompression::Pca {
            tolerance: 0.0,
            max_components: Some(K_REAL),
        },
    );
    let qs = queries(2000);
    accuracy(&full_model, &pca_model, &qs);
    let planner = Planner::from_trained(pca_model).expect("planner");
    let full = Planner::from_trained(full_model).expect("planner");
    let real = Planner::from_trained(real_model).expect("planner");
    let k = planner
        .model()
        .output_basis
        .as_ref()
        .map_or(0, |b| b.components);
    manual_loop(&format!("plan (5% margin, PCA k = {k})"), &planner, &qs);
    manual_loop(&format!("plan (5% margin, PCA k = {K_REAL})"), &real, &qs);
    manual_loop("plan (5% margin, uncompressed)", &full, &qs);
    let strict = planner
        .clone()
        .with_settings(PlanSettings {
            torque_margin: 0.0,
            max_time_scaling: 5.0,
            ..PlanSettings::default()
        })
        .unwrap();
    manual_loop(&format!("plan (0% margin, PCA k = {k})"), &strict, &qs);
    gp_alone(&format!("PCA k = {k}"), planner.model(), &qs);
    gp_alone(&format!("PCA k = {K_REAL}"), real.model(), &qs);
    gp_alone("uncompressed", full.model(), &qs);

    let mut g = c.benchmark_group("plan");
    g.sample_size(50);
    let mut s = planner.scratch();
    let mut o = planner.output();
    let mut i = 0usize;
    g.bench_function(
        format!("plan_into end-to-end (5% margin, PCA k = {k})"),
        |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(planner.plan_into(&qs[i], &mut s, &mut o).is_ok())
            })
        },
    );
    let mut sr = real.scratch();
    let mut or = real.output();
    g.bench_function(
        format!("plan_into end-to-end (5% margin, PCA k = {K_REAL})"),
        |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(real.plan_into(&qs[i], &mut sr, &mut or).is_ok())
            })
        },
    );
    let mut sf = full.scratch();
    let mut of = full.output();
    g.bench_function(
        "baseline: plan_into end-to-end (5% margin, uncompressed)",
        |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(full.plan_into(&qs[i], &mut sf, &mut of).is_ok())
            })
        },
    );
    let mut s2 = strict.scratch();
    let mut o2 = strict.output();
    g.bench_function(
        format!("plan_into end-to-end (0% margin, more prolonging, PCA k = {k})"),
        |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(strict.plan_into(&qs[i], &mut s2, &mut o2).is_ok())
            })
        },
    );
    // Baselines: the pieces alone.
    let xs: Vec<Vec<f64>> = qs.iter().map(PlanInput::query).collect();
    for (name, m) in [
        (format!("PCA k = {k}"), planner.model()),
        (format!("PCA k = {K_REAL}"), real.model()),
        ("uncompressed".to_string(), full.model()),
    ] {
        let gp = &m.gp;
        let mut gs = gp.scratch();
        let mut y = vec![0.0; gp.n_outputs()];
        g.bench_function(
            format!(
                "baseline: GP mean prediction alone (m = 8500, 13 -> {}, {name})",
                gp.n_outputs()
            ),
            |b| {
                b.iter(|| {
                    i = (i + 1) % xs.len();
                    gp.predict_mean_into(&xs[i], &mut gs, &mut y).unwrap();
                    black_box(y[y.len() - 1])
                })
            },
        );
    }
    {
        let gp = &planner.model().gp;
        let mut gs = gp.scratch();
        let mut y = vec![0.0; gp.n_outputs()];
        gp.predict_mean_into(&xs[0], &mut gs, &mut y).unwrap();
        g.bench_function(
            "baseline: novelty from the GP's kernel vector (max of m)",
            |b| b.iter(|| black_box(1.0 - black_box(&gs).max_kernel_value())),
        );
    }
    // A representative plan's primitive for decode / RNEA alone.
    let out = planner.plan(&qs[0]).unwrap();
    let prim = out.primitive.clone();
    let dmp = planner.dmp();
    let mut traj = tomp_dmp3::Trajectory::default();
    let opts = tomp_dmp3::DecodeOptions {
        dt: DT,
        tau: 1.0,
        tail: 0.0,
    };
    g.bench_function(
        format!(
            "baseline: decode alone at 250 Hz ({} samples)",
            out.trajectory.len()
        ),
        |b| {
            b.iter(|| {
                dmp.decode_into(&prim, &opts, &mut traj).unwrap();
                black_box(traj.q[0])
            })
        },
    );
    let mut robot = planner.robot().clone();
    robot
        .set_payload(&planner.model().robot.payload(qs[0].payload.mass))
        .unwrap();
    let mut data = tomp_dynamics::Data::new(&robot);
    g.bench_function("baseline: full RNEA at every sample alone", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in 0..traj.times.len() {
                let r = k * 6..(k + 1) * 6;
                let t = tomp_dynamics::rnea(
                    &robot,
                    &mut data,
                    &traj.q[r.clone()],
                    &traj.qd[r.clone()],
                    &traj.qdd[r],
                );
                acc += t[0];
            }
            black_box(acc)
        })
    });
    let mut p2 = prim.clone();
    g.bench_function("baseline: terminal correction alone", |b| {
        b.iter(|| {
            p2.weights.data.copy_from_slice(&prim.weights.data);
            black_box(dmp.correct_end_state(&mut p2).unwrap().max_weight_change)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
