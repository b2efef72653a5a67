//! Output compression (principal components of the DMP³ weights) against the uncompressed
//! model, the novelty read from the GP's kernel vector, and the model file's version check.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use tomp_pipeline::{OutputCompression, TrainSettings, train};
use tomp_planner::file::{self, FileError};
use tomp_planner::{PlanError, Planner, RobotDescription, TrainedModel};

fn train_with(compression: OutputCompression) -> (TrainedModel, tomp_pipeline::TrainReport) {
    train_noise(compression, 1e-5)
}

/// The test settings with GP noise variance `noise` (standardised).
fn train_noise(
    compression: OutputCompression,
    noise: f64,
) -> (TrainedModel, tomp_pipeline::TrainReport) {
    let s = TrainSettings {
        compression,
        hyper: tomp_pipeline::HyperparameterChoice::Fixed(tomp_sgpr::Hyperparameters::isotropic(
            13, 3.0, 1.0, noise,
        )),
        ..settings()
    };
    train(&dataset(6, 1), RobotDescription::from_urdf(IRB), "test", &s).expect("train")
}

/// Per-output spread of the uncompressed predictions over the test queries (the scale the
/// errors are measured in).
fn spread(ys: &[Vec<f64>]) -> Vec<f64> {
    let p = ys[0].len();
    let n = ys.len() as f64;
    (0..p)
        .map(|j| {
            let m = ys.iter().map(|y| y[j]).sum::<f64>() / n;
            (ys.iter().map(|y| (y[j] - m).powi(2)).sum::<f64>() / n)
                .sqrt()
                .max(1e-12)
        })
        .collect()
}

#[test]
fn all_components_reproduce_the_uncompressed_prediction() {
    // The identity is algebraic (the GP mean is linear in its training outputs); what is left
    // is rounding amplified by the conditioning of the m = n solve: measured 2.0e-10 spreads
    // with noise 1e-3 (2.3e-9 with the other tests' noise 1e-5), hence the 1e-9 bound.
    let noise = 1e-3;
    let (full, rep_full) = train_noise(OutputCompression::None, noise);
    assert!(full.output_basis.is_none() && rep_full.compression.is_none());
    assert_eq!(full.gp.n_outputs(), 181);
    let (all, rep) = train_noise(
        OutputCompression::Pca {
            tolerance: 0.0,
            max_components: None,
        },
        noise,
    );
    let c = rep.compression.as_ref().unwrap();
    assert_eq!(c.components, 180);
    assert_eq!(all.gp.n_outputs(), 181);
    assert!(c.rms_error < 1e-12 && c.max_error < 1e-10, "{c:?}");
    let qs = queries(40, 21);
    let yf: Vec<Vec<f64>> = qs
        .iter()
        .map(|q| full.predict_mean(&q.query()).unwrap())
        .collect();
    let sd = spread(&yf);
    let mut worst = 0.0f64;
    for q in &qs {
        let a = full.predict_mean(&q.query()).unwrap();
        let b = all.predict_mean(&q.query()).unwrap();
        for j in 0..a.len() {
            worst = worst.max((a[j] - b[j]).abs() / sd[j]);
        }
    }
    eprintln!("k = all vs uncompressed: worst {worst:e} spreads");
    assert!(
        worst < 1e-9,
        "k = all differs from uncompressed by {worst:e} spreads"
    );
    // The planners agree too (same primitive up to rounding, same duration).
    let (pf, pa) = (
        Planner::from_trained(full).unwrap(),
        Planner::from_trained(all).unwrap(),
    );
    for q in qs.iter().take(5) {
        let (a, b) = (pf.plan(q).unwrap(), pa.plan(q).unwrap());
        assert!((a.duration - b.duration).abs() < 1e-9 * a.duration);
        assert_eq!(a.trajectory.len(), b.trajectory.len());
    }
}

#[test]
fn default_compression_meets_its_tolerance() {
    let OutputCompression::Pca { tolerance, .. } = OutputCompression::default() else {
        panic!("default is PCA");
    };
    let (full, _) = train_with(OutputCompression::None);
    let (pca, rep) = trained().clone();
    let c = rep.compression.as_ref().expect("default compresses");
    let basis = pca.output_basis.as_ref().unwrap();
    eprintln!("default compression on the stand-in data: {c:?}");
    assert_eq!(basis.components, c.components);
    assert_eq!(pca.gp.n_outputs(), c.components + 1);
    // Stand-in quintic weights are highly redundant: far fewer components than outputs.
    assert!(c.components < 60, "k = {}", c.components);
    assert!(c.rms_error <= tolerance, "{c:?}");
    assert!(c.explained_variance > 1.0 - 1e-3 && c.explained_variance <= 1.0 + 1e-12);
    // One component fewer would not have met the tolerance (k is the smallest), unless k = 1.
    if c.components > 1 {
        let (_, r1) = train_with(OutputCompression::Pca {
            tolerance,
            max_components: Some(c.components - 1),
        });
        let c1 = r1.compression.unwrap();
        assert!(c1.rms_error > tolerance, "{c1:?}");
    }
    // At fresh queries, the compressed prediction is the projection of the uncompressed one:
    // its deviation stays below the tolerance (RMS, in spreads of each weight).
    let qs = queries(60, 22);
    let yf: Vec<Vec<f64>> = qs
        .iter()
        .map(|q| full.predict_mean(&q.query()).unwrap())
        .collect();
    let sd = spread(&yf);
    let (mut ss, mut cnt) = (0.0, 0usize);
    for (q, a) in qs.iter().zip(&yf) {
        let b = pca.predict_mean(&q.query()).unwrap();
        assert!((a[180] - b[180]).abs() < 1e-9 * a[180], "duration differs");
        for j in 0..180 {
            ss += ((a[j] - b[j]) / sd[j]).powi(2);
            cnt += 1;
        }
    }
    let rms = (ss / cnt as f64).sqrt();
    eprintln!("compressed vs uncompressed prediction at test queries: RMS {rms:e} spreads");
    assert!(
        rms <= tolerance,
        "prediction RMS error {rms:e} > {tolerance:e}"
    );
}

#[test]
fn bad_compression_settings_are_rejected() {
    for bad in [
        OutputCompression::Pca {
            tolerance: -1.0,
            max_components: None,
        },
        OutputCompression::Pca {
            tolerance: f64::NAN,
            max_components: None,
        },
        OutputCompression::Pca {
            tolerance: 1e-3,
            max_components: Some(0),
        },
    ] {
        let s = TrainSettings {
            compression: bad,
            ..settings()
        };
        assert!(
            matches!(
                s.validate(),
                Err(tomp_pipeline::PipelineError::Setting { .. })
            ),
            "{bad:?}"
        );
    }
}

#[test]
fn novelty_is_one_minus_the_largest_kernel_correlation() {
    let (model, _) = trained();
    let planner = Planner::from_trained(model.clone()).unwrap();
    // Independent recomputation over the inducing inputs (solved records in order).
    let ds = dataset(6, 1);
    let xs: Vec<Vec<f64>> = ds.solved().map(|r| r.x.clone()).collect();
    let n = xs.len() as f64;
    let d = 13;
    let mean: Vec<f64> = (0..d)
        .map(|k| xs.iter().map(|x| x[k]).sum::<f64>() / n)
        .collect();
    let sd: Vec<f64> = (0..d)
        .map(|k| (xs.iter().map(|x| (x[k] - mean[k]).powi(2)).sum::<f64>() / n).sqrt())
        .collect();
    let ls = &model.gp.hyperparameters().kernel.length_scales;
    for q in queries(6, 23) {
        let x = q.query();
        let best = model
            .gp
            .inducing_indices()
            .iter()
            .map(|&i| {
                let r2: f64 = (0..d)
                    .map(|k| ((x[k] - xs[i][k]) / (sd[k] * ls[k])).powi(2))
                    .sum();
                (-r2).exp()
            })
            .fold(0.0, f64::max);
        let out = planner.plan(&q).unwrap();
        assert!(
            (out.novelty - (1.0 - best)).abs() < 1e-12,
            "novelty {} vs {}",
            out.novelty,
            1.0 - best
        );
    }
}

#[test]
fn older_model_files_are_refused_with_a_version_error() {
    let (model, _) = trained();
    assert_eq!(file::FORMAT_VERSION, 3);
    for old in [1u32, 2] {
        let mut bytes = model.to_bytes().unwrap();
        bytes[8..12].copy_from_slice(&old.to_le_bytes());
        let e = TrainedModel::from_bytes(std::path::Path::new("old.tomp"), &bytes).unwrap_err();
        assert!(
            matches!(
                e,
                PlanError::File(FileError::Version { found, expected: 3, .. }) if found == old
            ),
            "{e}"
        );
        assert!(e.to_string().contains("old.tomp") && e.to_string().contains("retrain"));
    }
}

/// Max |qdd| difference (rad/s^2) between two models' decoded predictions at `x`.
fn acceleration_gap(a: &TrainedModel, b: &TrainedModel, x: &[f64]) -> f64 {
    let dmp = tomp_dmp3::Dmp::new(a.dmp).unwrap();
    let opts = tomp_dmp3::DecodeOptions {
        dt: a.dt,
        tau: 1.0,
        tail: 0.0,
    };
    let decode = |m: &TrainedModel| {
        let mut y = m.predict_mean(x).unwrap();
        // The same duration for both, so that the samples line up.
        *y.last_mut().unwrap() = a.predict_mean(x).unwrap()[180];
        let p = tomp_dmp3::Primitive::from_output_vector(&y, 30, &x[..6], &x[6..12]).unwrap();
        dmp.decode(&p, &opts).unwrap().qdd
    };
    let (qa, qb) = (decode(a), decode(b));
    qa.iter()
        .zip(&qb)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()))
}

#[test]
fn components_in_the_acceleration_metric_keep_the_acceleration_closer() {
    use tomp_pipeline::CompressionMetric;
    // The same few components, chosen in the standardised weights or in the decoded
    // acceleration; both against the uncompressed model, at the test queries.
    let s = |metric| TrainSettings {
        compression: OutputCompression::Pca {
            tolerance: 0.0,
            max_components: Some(12),
        },
        compression_metric: metric,
        ..settings()
    };
    let ds = dataset(6, 1);
    let fit = |metric| train(&ds, RobotDescription::from_urdf(IRB), "test", &s(metric)).unwrap();
    let (full, _) = train_with(OutputCompression::None);
    let (w, rw) = fit(CompressionMetric::Weights);
    let (a, ra) = fit(CompressionMetric::Acceleration);
    assert_eq!(rw.compression.unwrap().metric, CompressionMetric::Weights);
    let ca = ra.compression.unwrap();
    assert_eq!(
        (ca.metric, ca.components),
        (CompressionMetric::Acceleration, 12)
    );
    let (mut ew, mut ea) = (0.0f64, 0.0f64);
    for q in queries(30, 4) {
        ew += acceleration_gap(&full, &w, &q.query()).powi(2);
        ea += acceleration_gap(&full, &a, &q.query()).powi(2);
    }
    let (ew, ea) = ((ew / 30.0).sqrt(), (ea / 30.0).sqrt());
    // Measured: 0.0025 against 0.0001 rad/s^2 (RMS over the queries of the largest error).
    assert!(
        ea * 5.0 < ew,
        "acceleration metric {ea} not well below weights {ew}"
    );
}
