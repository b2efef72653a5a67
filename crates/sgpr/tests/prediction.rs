//! Single-query prediction paths: the kernel values exposed by the scratch, and the optional
//! fast paths (single-precision weights, two-thread split) against the f64 one-thread mean.

mod common;

use common::*;
use tomp_sgpr::*;

fn model(n: usize, d: usize, p: usize, m: usize) -> (SparseGp, Vec<f64>) {
    let x = uniform(n, d, -1.0, 1.0, 3);
    let y = smooth_outputs(&x, d, p, 0.01, 4);
    let data = Samples::new(&x, d, &y, p).unwrap();
    let hyper = Hyperparameters::new((0..d).map(|k| 0.8 + 0.1 * k as f64).collect(), 1.7, 1e-3);
    let gp = SparseGp::fit(
        &data,
        &hyper,
        &SparseSettings {
            num_inducing: m,
            keep_variance: true,
            ..Default::default()
        },
    )
    .unwrap();
    (gp, x)
}

#[test]
fn kernel_values_match_the_kernel_against_the_inducing_inputs() {
    let (n, d, p, m) = (300, 4, 3, 60);
    let (gp, x) = model(n, d, p, m);
    // The kernel acts on standardised inputs: rebuild them independently.
    let sc = Standardizer::fit(&x, d);
    let xs = sc.apply(&x);
    let kern = &gp.hyperparameters().kernel;
    let sf2 = kern.signal_variance;
    let mut s = gp.scratch();
    let mut mean = vec![0.0; p];
    let mut var = vec![0.0; p];
    for (qi, q) in uniform(5, d, -1.2, 1.2, 9).chunks_exact(d).enumerate() {
        let qs: Vec<f64> = (0..d).map(|k| (q[k] - sc.mean[k]) / sc.scale[k]).collect();
        let want: Vec<f64> = gp
            .inducing_indices()
            .iter()
            .map(|&i| kern.eval(&qs, &xs[i * d..(i + 1) * d]) / sf2)
            .collect();
        // After the mean path and after the mean + variance path alike.
        for variance in [false, true] {
            if variance {
                gp.predict_into(q, &mut s, &mut mean, &mut var).unwrap();
            } else {
                gp.predict_mean_into(q, &mut s, &mut mean).unwrap();
            }
            let got = s.kernel_values();
            assert_eq!(got.len(), m);
            let worst = got
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-12,
                "query {qi}: kernel values differ by {worst:e}"
            );
            let max = got.iter().cloned().fold(0.0, f64::max);
            assert_eq!(s.max_kernel_value(), max);
            let want_max = want.iter().cloned().fold(0.0, f64::max);
            assert!((max - want_max).abs() < 1e-12);
        }
    }
    // On an inducing input itself the largest correlation is 1.
    let i = gp.inducing_indices()[7];
    gp.predict_mean_into(&x[i * d..(i + 1) * d], &mut s, &mut mean)
        .unwrap();
    assert!((s.max_kernel_value() - 1.0).abs() < 1e-12);
}

#[test]
fn split_mean_equals_the_one_thread_mean() {
    // m not a multiple of 8, so the halves and the 4-row tails are all exercised.
    let (n, d, p, m) = (400, 5, 7, 203);
    let (mut gp, _) = model(n, d, p, m);
    let qs = uniform(30, d, -1.1, 1.1, 12);
    let mut s = gp.scratch();
    let mut one = vec![0.0; p];
    let mut two = vec![0.0; p];
    let mut k_one = vec![0.0; m];
    for single in [false, true] {
        gp.set_single_precision_weights(single);
        for q in qs.chunks_exact(d) {
            gp.set_split_mean(false);
            gp.predict_mean_into(q, &mut s, &mut one).unwrap();
            k_one.copy_from_slice(s.kernel_values());
            gp.set_split_mean(true);
            assert!(gp.split_mean());
            gp.predict_mean_into(q, &mut s, &mut two).unwrap();
            for (a, b) in one.iter().zip(&two) {
                assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
            }
            // The split path leaves the same kernel values in the scratch.
            assert_eq!(s.kernel_values(), &k_one[..]);
        }
    }
    // A scratch without the second buffer falls back to one thread (same result).
    gp.set_single_precision_weights(false);
    let mut small = PredictScratch::new(d, m);
    gp.predict_mean_into(&qs[..d], &mut small, &mut two)
        .unwrap();
    gp.set_split_mean(false);
    gp.predict_mean_into(&qs[..d], &mut s, &mut one).unwrap();
    assert_eq!(one, two);
}

#[test]
fn selected_outputs_are_the_fit_on_those_columns_alone() {
    // Shared kernel and inducing points: dropping outputs must give what a fit on the kept
    // columns gives with the same hyperparameters (a cross-check of the claim in the docs).
    let (n, d, p, m) = (300, 4, 3, 60);
    let (mut gp, x) = model(n, d, p, m);
    let y = smooth_outputs(&x, d, p, 0.01, 4);
    let keep = [2usize, 0];
    let y2: Vec<f64> = y
        .chunks_exact(p)
        .flat_map(|r| keep.iter().map(|&j| r[j]))
        .collect();
    let alone = SparseGp::fit(
        &Samples::new(&x, d, &y2, keep.len()).unwrap(),
        gp.hyperparameters(),
        &SparseSettings {
            num_inducing: m,
            keep_variance: true,
            ..Default::default()
        },
    )
    .unwrap();
    let full = gp.clone();
    gp.select_outputs(&keep).unwrap();
    assert_eq!(gp.n_outputs(), 2);
    let (mut s, mut s_alone, mut s_full) = (gp.scratch(), alone.scratch(), full.scratch());
    let (mut a, mut b, mut c) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; p]);
    let mut worst: f64 = 0.0;
    for q in uniform(20, d, -1.2, 1.2, 11).chunks_exact(d) {
        gp.predict_mean_into(q, &mut s, &mut a).unwrap();
        alone.predict_mean_into(q, &mut s_alone, &mut b).unwrap();
        full.predict_mean_into(q, &mut s_full, &mut c).unwrap();
        for (i, &j) in keep.iter().enumerate() {
            assert_eq!(a[i], c[j], "selected output {j} changed");
            worst = worst.max((a[i] - b[i]).abs() / (1.0 + b[i].abs()));
        }
    }
    assert!(worst < 1e-8, "selected vs fitted alone: {worst:e}");
    // Indices that do not exist, or nothing kept, are errors that say so.
    let e = gp.clone().select_outputs(&[5]).unwrap_err().to_string();
    assert!(e.contains("output 5") && e.contains("has 2"), "{e}");
    assert!(gp.clone().select_outputs(&[]).is_err());
}
