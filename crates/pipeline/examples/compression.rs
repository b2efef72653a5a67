//! How many principal components the DMP³ weights of a real ground-truth dataset need, and how
//! the compression error compares with the GP's own prediction error on held-out records.
//!
//! ```text
//! cargo run --release -p tomp-planner --example compression -- DATASET_DIR [N_TRAIN] [M]
//! ```
//! Reads the completed chunks of `DATASET_DIR` (a `tomp generate` output, complete or not),
//! DMP³-encodes every solved record, prints k and the training reconstruction error for a sweep
//! of tolerances, then trains models on `N_TRAIN` (default 4000) random solved records with `M`
//! (default 2000) inducing points and the same hyperparameters (optimised once, sgpr's Titsias
//! bound on 1000 records): uncompressed and with several compression tolerances; and reports
//! the weight errors on the other records in units of each weight's spread, against the truth
//! (the GP's own error) and against the uncompressed model (the error the compression adds).

use std::path::PathBuf;
use tomp_pipeline::dataset::Dataset;
use tomp_pipeline::{
    HyperparameterChoice, OutputCompression, TrainSettings, fit_output_basis, train,
};
use tomp_planner::RobotDescription;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(
        args.get(1)
            .ok_or("usage: compression DATASET_DIR [N_TRAIN] [M]")?,
    );
    let n_train: usize = args.get(2).map_or(Ok(4000), |s| s.parse())?;
    let m: usize = args.get(3).map_or(Ok(2000), |s| s.parse())?;
    let ds = Dataset::open(&dir, false)?;
    let urdf = std::fs::read_to_string(dir.join("robot.urdf"))?;
    let robot = RobotDescription::from_urdf(urdf);
    let dof = ds.meta.dof;
    let settings = TrainSettings::default();
    let dmp = tomp_dmp3::Dmp::new(settings.dmp)?;
    let nb = settings.dmp.n_basis;
    let nw = dof * nb;
    // Encode every solved record like `train` does.
    let solved: Vec<_> = ds.solved().cloned().collect();
    let t0 = std::time::Instant::now();
    let mut w = Vec::with_capacity(solved.len() * nw);
    for r in &solved {
        let k = r.q.len() / dof;
        let mut times = tomp_dmp3::DecodeOptions {
            dt: ds.meta.dt,
            tau: 1.0,
            tail: 0.0,
        }
        .sample_times(r.duration);
        if times.len() != k {
            times = (0..k).map(|i| i as f64 * ds.meta.dt).collect();
            *times.last_mut().unwrap() = r.duration;
        }
        let demo = tomp_dmp3::Demo {
            dof,
            times,
            q: r.q.clone(),
            qd: Some(r.qd.clone()),
            qdd: Some(r.qdd.clone()),
            jerk: None,
        };
        let mut prim = dmp.encode(&demo)?;
        prim.y_init.copy_from_slice(&r.x[..dof]);
        prim.goal.copy_from_slice(&r.x[dof..2 * dof]);
        w.extend_from_slice(&prim.weights.data);
    }
    let n = solved.len();
    println!(
        "dataset {}: {} records, {n} solved, encoded in {:.1} s",
        dir.display(),
        ds.records.len(),
        t0.elapsed().as_secs_f64()
    );
    for tol in [1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-5] {
        let (_, _, c) = fit_output_basis(&w, nw, tol, None)?;
        println!(
            "tolerance {tol:.0e}: k = {:3} of {}, explained variance {:.9}, training RMS {:.3e} max {:.3e} std, max weight error {:.3e}",
            c.components,
            c.outputs,
            c.explained_variance,
            c.rms_error,
            c.max_error,
            c.max_weight_error
        );
    }
    if n < n_train + 100 {
        println!(
            "not enough solved records for the held-out comparison ({n} < {} + 100)",
            n_train
        );
        return Ok(());
    }
    // Random train / test split (seeded): n_train records / the rest.
    let mut perm: Vec<usize> = (0..n).collect();
    {
        use rand::seq::SliceRandom;
        perm.shuffle(&mut <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5));
    }
    let mut train_ds = ds.clone();
    train_ds.records = perm[..n_train].iter().map(|&i| solved[i].clone()).collect();
    let test: Vec<_> = perm[n_train..].iter().map(|&i| solved[i].clone()).collect();
    let wt: Vec<f64> = perm[n_train..]
        .iter()
        .flat_map(|&i| w[i * nw..(i + 1) * nw].iter().copied())
        .collect();
    let t1 = std::time::Instant::now();
    let hyper_settings = TrainSettings {
        num_inducing: 300,
        hyper: HyperparameterChoice::Optimize {
            init: tomp_sgpr::Hyperparameters::isotropic(1, 1.5, 1.0, 1e-3),
            subset: 1000.min(n_train),
            num_inducing: 300,
            iterations: 30,
            seed: 0,
        },
        compression: OutputCompression::None,
        ..TrainSettings::default()
    };
    let (_, hrep) = train(&train_ds, robot.clone(), "compression", &hyper_settings)?;
    println!(
        "hyperparameters in {:.1} s: {:?} ({})",
        t1.elapsed().as_secs_f64(),
        hrep.hyperparameters,
        hrep.hyper_status.unwrap_or_default()
    );
    let mut models = Vec::new();
    let pca = |tolerance| OutputCompression::Pca {
        tolerance,
        max_components: None,
    };
    let variants = [
        OutputCompression::None,
        pca(3e-2),
        pca(1e-2),
        pca(3e-3),
        pca(1e-3),
    ];
    for c in variants {
        let s = TrainSettings {
            num_inducing: m,
            hyper: HyperparameterChoice::Fixed(hrep.hyperparameters.clone()),
            compression: c,
            ..TrainSettings::default()
        };
        let t = std::time::Instant::now();
        let (model, rep) = train(&train_ds, robot.clone(), "compression", &s)?;
        println!(
            "trained {c:?}: n = {}, m = {}, GP outputs {}, {:.1} s; compression {:?}",
            rep.n,
            rep.m,
            model.gp.n_outputs(),
            t.elapsed().as_secs_f64(),
            rep.compression
        );
        models.push(model);
    }
    // Held-out errors in units of each weight's spread over the test records.
    let nt = test.len();
    let mut sd = vec![0.0; nw];
    for j in 0..nw {
        let mean = (0..nt).map(|i| wt[i * nw + j]).sum::<f64>() / nt as f64;
        sd[j] = ((0..nt)
            .map(|i| (wt[i * nw + j] - mean).powi(2))
            .sum::<f64>()
            / nt as f64)
            .sqrt()
            .max(1e-300);
    }
    let preds: Vec<Vec<Vec<f64>>> = models
        .iter()
        .map(|m| test.iter().map(|r| m.predict_mean(&r.x)).collect())
        .collect::<Result<_, _>>()?;
    let c = (nt * nw) as f64;
    for (v, (c_v, p)) in variants.iter().zip(&preds).enumerate() {
        let (mut e_truth, mut e_full) = (0.0, 0.0);
        let mut dur = Vec::with_capacity(nt);
        for (i, r) in test.iter().enumerate() {
            for j in 0..nw {
                e_truth += ((p[i][j] - wt[i * nw + j]) / sd[j]).powi(2);
                e_full += ((p[i][j] - preds[0][i][j]) / sd[j]).powi(2);
            }
            dur.push(((p[i][nw] - r.duration) / r.duration).abs());
        }
        dur.sort_by(f64::total_cmp);
        println!(
            "held-out {nt} records, {c_v:?} (GP outputs {}): weight error vs truth RMS {:.4e} spreads, vs uncompressed model RMS {:.4e}; duration |rel err| median {:.4}, p95 {:.4}",
            models[v].gp.n_outputs(),
            (e_truth / c).sqrt(),
            (e_full / c).sqrt(),
            dur[nt / 2],
            dur[nt * 95 / 100]
        );
    }
    Ok(())
}
