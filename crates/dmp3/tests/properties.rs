//! Properties of the codec: closed forms, time scaling, rate independence, RK4 convergence,
//! encode/decode inverses, terminal correction, degenerate joints and typed errors.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dmp3::profiles::{Profile, sample};
use tomp_dmp3::{
    DecodeOptions, DecodeScratch, Decoder, Demo, Dmp, Error, FitMethod, FitSettings, Phase,
    Primitive, SampleMut, Settings, TimeScale, Trajectory, Weights,
};

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// A 6-joint jerk-limited motion like the examples' (fixed parameters).
fn motion(duration: f64, seed: u64) -> Trajectory {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut joints = Vec::new();
    while joints.len() < 6 {
        let a: f64 = rng.random_range(40.0..120.0);
        let a = if rng.random_bool(0.5) { a } else { -a };
        let split = rng.random_range(0.4..0.6);
        let start = rng.random_range(-1.0..1.0);
        if let Ok(p) = Profile::bang_bang(start, duration, 5000.0, a, split, 0.0) {
            joints.push(p);
        }
    }
    sample(&joints, 0.004)
}

fn random_primitive(dmp: &Dmp, seed: u64, duration: f64) -> Primitive {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = dmp.n_basis();
    let nj = 6;
    let data = (0..nj * m)
        .map(|_| rng.random_range(-300.0..300.0))
        .collect();
    Primitive {
        duration,
        y_init: (0..nj).map(|_| rng.random_range(-1.0..1.0)).collect(),
        goal: (0..nj).map(|_| rng.random_range(-1.0..1.0)).collect(),
        weights: Weights::from_flat(nj, m, data).unwrap(),
    }
}

#[test]
fn zero_forcing_is_the_critically_damped_closed_form_and_monotone() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = Primitive {
        duration: 0.5,
        y_init: vec![0.3, -1.0, 2.0],
        goal: vec![1.3, -1.0, -0.5],
        weights: Weights::zeros(3, 30),
    };
    let opts = DecodeOptions {
        dt: 0.001,
        tau: 1.0,
        tail: 1.0,
    };
    let t = dmp.decode(&prim, &opts).unwrap();
    let p = 11.0;
    for (k, &tk) in t.times.iter().enumerate() {
        let s = tk / prim.duration;
        for j in 0..3 {
            let e0 = prim.y_init[j] - prim.goal[j];
            let exact = prim.goal[j] + e0 * (-p * s).exp() * (1.0 + p * s + 0.5 * p * p * s * s);
            // RK4 with 256 steps per unit of s: local error ~ 6 (p h)^5 / 120 = 7e-9 relative.
            assert!(
                (t.q_at(k, j) - exact).abs() <= 1e-7 * e0.abs() + 1e-15,
                "t={tk} j={j} {} {exact}",
                t.q_at(k, j)
            );
        }
    }
    // Monotone, no overshoot: the error keeps its sign and its magnitude never grows.
    for j in 0..3 {
        let e0 = prim.y_init[j] - prim.goal[j];
        let mut prev = e0.abs();
        for k in 0..t.len() {
            let e = t.q_at(k, j) - prim.goal[j];
            assert!(e * e0 >= 0.0, "overshoot on joint {j} at sample {k}");
            assert!(
                e.abs() <= prev + 1e-15,
                "not monotone on joint {j} at sample {k}"
            );
            prev = e.abs();
        }
    }
}

#[test]
fn tau_two_is_the_same_path_at_half_speed() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = dmp.encode(&Demo::from_trajectory(&motion(0.4, 1))).unwrap();
    let a = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    let b = dmp
        .decode(
            &prim,
            &DecodeOptions {
                dt: 0.008,
                tau: 2.0,
                tail: 0.0,
            },
        )
        .unwrap();
    assert_eq!(a.len(), b.len());
    assert!((b.duration() - 2.0 * a.duration()).abs() < 1e-12);
    let sv: Vec<f64> = a.qd.iter().map(|v| v / 2.0).collect();
    let sa: Vec<f64> = a.qdd.iter().map(|v| v / 4.0).collect();
    let sj: Vec<f64> = a.jerk.iter().map(|v| v / 8.0).collect();
    assert!(max_abs_diff(&a.q, &b.q) < 1e-12);
    assert!(max_abs_diff(&sv, &b.qd) < 1e-10 * peak(&sv).max(1.0));
    assert!(max_abs_diff(&sa, &b.qdd) < 1e-10 * peak(&sa).max(1.0));
    assert!(max_abs_diff(&sj, &b.jerk) < 1e-10 * peak(&sj).max(1.0));
}

#[test]
fn decoding_is_deterministic_rate_independent_and_fourth_order() {
    let base = Settings::default();
    let dmp = Dmp::new(base).unwrap();
    let prim = dmp.encode(&Demo::from_trajectory(&motion(0.5, 2))).unwrap();
    let slow = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    let again = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
    assert_eq!(slow, again, "decoding must be deterministic");
    let fast = dmp
        .decode(
            &prim,
            &DecodeOptions {
                dt: 0.001,
                ..DecodeOptions::default()
            },
        )
        .unwrap();
    // Every 4th sample at 1 kHz is a 250 Hz sample: the same grid, the same state.
    let nj = 6;
    for k in 0..slow.len() - 1 {
        for j in 0..nj {
            let (x, y) = (slow.qdd[k * nj + j], fast.qdd[4 * k * nj + j]);
            assert!((x - y).abs() <= 1e-9 * peak(&slow.qdd), "sample {k}");
        }
    }
    // RK4: against a fine grid, halving the step cuts the position error about 16x.
    let opts = DecodeOptions {
        dt: 0.001,
        ..DecodeOptions::default()
    };
    let dec = |n: usize| {
        Dmp::new(Settings {
            rk4_steps: n,
            ..base
        })
        .unwrap()
        .decode(&prim, &opts)
        .unwrap()
    };
    let reference = dec(4096);
    let e64 = max_abs_diff(&dec(64).q, &reference.q);
    let e128 = max_abs_diff(&dec(128).q, &reference.q);
    let e256 = max_abs_diff(&dec(256).q, &reference.q);
    let (r1, r2) = (e64 / e128, e128 / e256);
    assert!(
        (10.0..24.0).contains(&r1) && (10.0..24.0).contains(&r2),
        "{r1} {r2}"
    );
    // Default grid: integration error far below the fit error.
    assert!(max_abs_diff(&fast.qdd, &reference.qdd) < 1e-3 * peak(&reference.qdd));
}

#[test]
fn stepwise_equals_batch() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = dmp.encode(&Demo::from_trajectory(&motion(0.3, 3))).unwrap();
    let opts = DecodeOptions {
        dt: 0.002,
        tau: 1.3,
        tail: 0.1,
    };
    let batch = dmp.decode(&prim, &opts).unwrap();
    let mut dec = Decoder::new(&dmp, &prim, opts.dt, opts.tau).unwrap();
    let nj = 6;
    let (mut q, mut qd, mut qdd, mut jk) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
    let mut k = 0;
    while k < batch.len() && batch.times[k] < dec.end_time() - 1e-9 {
        let t = dec
            .step(SampleMut {
                q: &mut q,
                qd: &mut qd,
                qdd: &mut qdd,
                jerk: &mut jk,
            })
            .unwrap();
        assert!((t - batch.times[k]).abs() < 1e-12);
        assert_eq!(&q[..], &batch.q[k * nj..(k + 1) * nj]);
        assert_eq!(&qdd[..], &batch.qdd[k * nj..(k + 1) * nj]);
        assert_eq!(&jk[..], &batch.jerk[k * nj..(k + 1) * nj]);
        k += 1;
    }
    assert!(k > 100);
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn decode_into_with_a_dirty_scratch_is_bit_identical_to_decode_into() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let m = dmp.n_basis();
    let six = dmp.encode(&Demo::from_trajectory(&motion(0.3, 3))).unwrap();
    let random = random_primitive(&dmp, 11, 0.55);
    // Two joints taken from the random primitive: the scratch shrinks and grows again.
    let two = Primitive {
        duration: 0.45,
        y_init: random.y_init[..2].to_vec(),
        goal: random.goal[..2].to_vec(),
        weights: Weights::from_flat(2, m, random.weights.as_flat()[..2 * m].to_vec()).unwrap(),
    };
    let opts = [
        DecodeOptions {
            dt: 0.002,
            tau: 1.3,
            tail: 0.1,
        },
        DecodeOptions::default(),
        DecodeOptions {
            dt: 0.001,
            tau: 0.8,
            tail: 0.0,
        },
    ];
    let mut scratch = DecodeScratch::new(1);
    let mut with = Trajectory::default();
    let mut plain = Trajectory::default();
    let mut compared = 0;
    for o in &opts {
        for p in [&six, &two, &random, &six] {
            dmp.decode_into_with(p, o, &mut with, &mut scratch).unwrap();
            dmp.decode_into(p, o, &mut plain).unwrap();
            assert_eq!(with.dof, p.dof());
            assert_eq!(bits(&with.times), bits(&plain.times));
            assert_eq!(bits(&with.q), bits(&plain.q));
            assert_eq!(bits(&with.qd), bits(&plain.qd));
            assert_eq!(bits(&with.qdd), bits(&plain.qdd));
            assert_eq!(bits(&with.jerk), bits(&plain.jerk));
            compared += with.q.len();
        }
    }
    assert!(compared > 1000);
    // A bad primitive is still a typed error through the scratch path.
    let mut bad = two.clone();
    bad.duration = -1.0;
    assert!(matches!(
        dmp.decode_into_with(&bad, &opts[0], &mut with, &mut scratch),
        Err(Error::NotPositive {
            what: "duration",
            ..
        })
    ));
}

#[test]
fn in_place_terminal_correction_equals_the_reporting_one_in_both_time_scales() {
    for time_scale in [TimeScale::Duration, TimeScale::Seconds] {
        let dmp = Dmp::new(Settings {
            time_scale,
            ..Settings::default()
        })
        .unwrap();
        let prim = random_primitive(&dmp, 5, 0.35);
        let mut a = prim.clone();
        let mut b = prim.clone();
        let report = dmp.correct_end_state(&mut a).unwrap();
        let max_dw = dmp.correct_end_state_in_place(&mut b).unwrap();
        assert!(report.before.max_position_error() > 1e-3);
        assert_eq!(max_dw, report.max_weight_change);
        assert_eq!(a.weights, b.weights);
        let end = dmp.end_state(&b).unwrap();
        assert!(
            end.max_position_error() < 1e-10 && end.max_velocity() < 1e-8,
            "{time_scale:?}: {end:?}"
        );
    }
}

#[test]
fn encoding_a_decoded_trajectory_returns_the_weights() {
    for settings in [
        Settings::default(),
        Settings {
            phase: Phase::Exponential { decay: 3.0 },
            phase_factor: true,
            spatial_factor: true,
            time_scale: TimeScale::Seconds,
            ..Settings::default()
        },
    ] {
        let dmp = Dmp::new(settings).unwrap();
        let mut prim = random_primitive(&dmp, 4, 0.45);
        if settings.time_scale == TimeScale::Seconds {
            // Weights in rad/s^3 for this variant.
            for w in &mut prim.weights.data {
                *w /= 0.45f64.powi(3);
            }
        }
        // Weights on the end-state constraint, so the constrained fit can reproduce them.
        dmp.correct_end_state(&mut prim).unwrap();
        let traj = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        let fit = FitSettings {
            ridge: 0.0,
            ..FitSettings::default()
        };
        let back = dmp
            .encode_with(&Demo::from_trajectory(&traj), &fit)
            .unwrap();
        let scale = prim.weights.max_abs();
        let err = max_abs_diff(prim.weights.as_flat(), back.weights.as_flat());
        assert!(err < 1e-6 * scale, "{settings:?}: {err} vs {scale}");
        assert!((back.duration - prim.duration).abs() < 1e-12);
        // The paper's eq. 9 fit recovers them approximately (it targets the exact ODE, not
        // the RK4 decode, and differentiates nothing here: jerks come from the decode).
        let pw = dmp
            .encode_with(
                &Demo::from_trajectory(&traj),
                &FitSettings {
                    method: FitMethod::Pointwise,
                    ridge: 0.0,
                    exact_end_state: false,
                    ..FitSettings::default()
                },
            )
            .unwrap();
        let err = max_abs_diff(prim.weights.as_flat(), pw.weights.as_flat());
        assert!(
            err < 2e-2 * scale,
            "pointwise {settings:?}: {err} vs {scale}"
        );
    }
}

#[test]
fn terminal_correction_makes_the_end_state_exact_for_any_tau() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let good = dmp
        .encode(&Demo::from_trajectory(&motion(0.35, 5)))
        .unwrap();
    // A regression's prediction: the fitted weights with 2% noise.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut noisy = good.clone();
    let scale = good.weights.max_abs();
    for w in &mut noisy.weights.data {
        *w += 0.02 * scale * rng.random_range(-1.0..1.0);
    }
    let before = dmp.end_state(&noisy).unwrap();
    assert!(
        before.max_position_error() > 1e-3,
        "noise must break the end state"
    );
    let corr = dmp.correct_end_state(&mut noisy).unwrap();
    assert_eq!(corr.before, before);
    for tau in [1.0, 1.7] {
        let t = dmp
            .decode(
                &noisy,
                &DecodeOptions {
                    tau,
                    ..DecodeOptions::default()
                },
            )
            .unwrap();
        let k = t.len() - 1;
        for j in 0..6 {
            assert!((t.q_at(k, j) - noisy.goal[j]).abs() < 1e-9);
            assert!(t.qd[k * 6 + j].abs() < 1e-8);
            assert!(t.qdd[k * 6 + j].abs() < 1e-6);
        }
    }
    let after = dmp.end_state(&noisy).unwrap();
    assert!(after.max_position_error() < 1e-12 && after.max_velocity() < 1e-10);
    // The correction is small: the corrected motion stays close to the uncorrected noisy one.
    assert!(corr.max_weight_change < 0.5 * scale);
}

#[test]
fn settling_tail_stays_at_rest_after_an_exact_end() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = dmp.encode(&Demo::from_trajectory(&motion(0.3, 6))).unwrap();
    let t = dmp
        .decode(
            &prim,
            &DecodeOptions {
                tail: 0.2,
                ..DecodeOptions::default()
            },
        )
        .unwrap();
    let end = t.times.iter().position(|&x| x >= 0.3 - 1e-12).unwrap();
    assert_eq!(t.len() - end - 1, 50);
    for k in end..t.len() {
        for j in 0..6 {
            assert!((t.q_at(k, j) - prim.goal[j]).abs() < 1e-9);
        }
    }
}

#[test]
fn start_equal_goal_keeps_weights_finite() {
    // Joint 0 goes out and comes back (start == goal), joint 1 stays still.
    let out = Profile::bang_bang(0.5, 0.2, 5000.0, 60.0, 0.5, 0.0).unwrap();
    let mut back = Profile::bang_bang(out.goal(), 0.2, 5000.0, -60.0, 0.5, 0.0).unwrap();
    let mut segs = out.segments.clone();
    segs.append(&mut back.segments);
    let loop_joint = Profile {
        start: 0.5,
        segments: segs,
    };
    let still = Profile {
        start: -0.2,
        segments: vec![(0.4, 0.0)],
    };
    let traj = sample(&[loop_joint, still], 0.004);
    for spatial in [false, true] {
        let dmp = Dmp::new(Settings {
            spatial_factor: spatial,
            ..Settings::default()
        })
        .unwrap();
        let prim = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
        assert!(prim.weights.as_flat().iter().all(|w| w.is_finite()));
        assert!(prim.weights.max_abs() < 1e7, "{}", prim.weights.max_abs());
        assert!(prim.weights.joint(1).iter().all(|w| w.abs() < 1e-6));
        let dec = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        let e = max_abs_diff(&dec.q, &traj.q);
        assert!(e < 5e-3, "spatial {spatial}: {e}");
    }
}

#[test]
fn decoder_fit_beats_pointwise_and_lwr_on_time_optimal_like_motions() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let (mut dec_err, mut pw_err, mut lwr_err) = (0.0f64, 0.0f64, 0.0f64);
    for seed in 0..5 {
        let traj = motion(0.25, 10 + seed);
        let demo = Demo::from_trajectory(&traj);
        let err = |method| {
            let prim = dmp
                .encode_with(
                    &demo,
                    &FitSettings {
                        method,
                        ..FitSettings::default()
                    },
                )
                .unwrap();
            let d = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
            let k = d.len() - 1;
            // Every fit ends exactly at rest at the goal (the default end constraint).
            assert!(max_abs_diff(&d.q[k * 6..], &traj.q[k * 6..]) < 1e-9);
            max_abs_diff(&d.qdd, &traj.qdd) / peak(&traj.qdd)
        };
        dec_err = dec_err.max(err(FitMethod::Decoder));
        pw_err = pw_err.max(err(FitMethod::Pointwise));
        lwr_err = lwr_err.max(err(FitMethod::Lwr));
    }
    assert!(
        dec_err < pw_err && pw_err < lwr_err,
        "{dec_err} {pw_err} {lwr_err}"
    );
}

#[test]
fn estimated_derivatives_give_a_comparable_fit() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let traj = motion(0.3, 20);
    let full = dmp.encode(&Demo::from_trajectory(&traj)).unwrap();
    let pos_only = dmp
        .encode(&Demo::from_positions(6, 0.004, traj.q.clone()))
        .unwrap();
    let a = dmp.decode(&full, &DecodeOptions::default()).unwrap();
    let b = dmp.decode(&pos_only, &DecodeOptions::default()).unwrap();
    // Positions alone (3-point differences) still reproduce the motion to about a milliradian.
    assert!(
        max_abs_diff(&a.q, &b.q) < 2e-3,
        "{}",
        max_abs_diff(&a.q, &b.q)
    );
}

#[test]
fn bad_input_gives_typed_errors() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let mut traj = motion(0.3, 30);
    traj.q[7] = f64::NAN;
    assert!(matches!(
        dmp.encode(&Demo::from_trajectory(&traj)),
        Err(Error::NonFinite {
            what: "q",
            index: 7
        })
    ));
    let mut traj = motion(0.3, 30);
    traj.times[5] = traj.times[4];
    assert!(matches!(
        dmp.encode(&Demo::from_trajectory(&traj)),
        Err(Error::BadTimes { index: 5 })
    ));
    let mut prim = random_primitive(&dmp, 1, 0.3);
    prim.weights = Weights::zeros(6, 20);
    assert!(matches!(
        dmp.decode(&prim, &DecodeOptions::default()),
        Err(Error::Shape { .. })
    ));
    let prim = random_primitive(&dmp, 1, 0.3);
    assert!(matches!(
        dmp.decode(
            &prim,
            &DecodeOptions {
                tau: 0.0,
                ..DecodeOptions::default()
            }
        ),
        Err(Error::NotPositive { what: "tau", .. })
    ));
    let mut p2 = prim.clone();
    p2.duration = -1.0;
    assert!(matches!(
        dmp.correct_end_state(&mut p2),
        Err(Error::NotPositive {
            what: "duration",
            ..
        })
    ));
    let mut dec = Decoder::new(&dmp, &prim, 0.004, 1.0).unwrap();
    let (mut q, mut qd, mut qdd, mut jk) = ([0.0; 5], [0.0; 6], [0.0; 6], [0.0; 6]);
    assert!(matches!(
        dec.step(SampleMut {
            q: &mut q,
            qd: &mut qd,
            qdd: &mut qdd,
            jerk: &mut jk
        }),
        Err(Error::LengthMismatch { what: "q", .. })
    ));
    let mut buf = [[0.0; 6]; 4];
    let mut at = |dec: &mut Decoder<'_>, t: f64| {
        let [q, qd, qdd, jerk] = &mut buf;
        dec.sample_at(t, SampleMut { q, qd, qdd, jerk })
    };
    at(&mut dec, 0.1).unwrap();
    assert!(matches!(
        at(&mut dec, 0.05),
        Err(Error::TimeWentBack { .. })
    ));
    dec.reset();
    at(&mut dec, 0.05).unwrap();
    assert!(matches!(
        Dmp::new(Settings {
            width: 0.0,
            ..Settings::default()
        }),
        Err(Error::InvalidSetting { name: "width", .. })
    ));
}

#[test]
fn weights_and_primitives_serialize() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = dmp
        .encode(&Demo::from_trajectory(&motion(0.3, 40)))
        .unwrap();
    let json = serde_json::to_string(&prim).unwrap();
    let back: Primitive = serde_json::from_str(&json).unwrap();
    // serde_json's default float parser may differ in the last bit.
    assert!(max_abs_diff(back.weights.as_flat(), prim.weights.as_flat()) < 1e-9);
    assert!(max_abs_diff(&back.goal, &prim.goal) < 1e-15);
    assert_eq!(back.weights.n_basis, 30);
    let w: Weights = serde_json::from_str(&serde_json::to_string(&prim.weights).unwrap()).unwrap();
    assert!(max_abs_diff(w.as_flat(), prim.weights.as_flat()) < 1e-9);
    let flat = prim.weights.to_flat();
    assert_eq!(flat.len(), 180);
    assert_eq!(&flat[30..60], prim.weights.joint(1));
    assert_eq!(Weights::from_flat(6, 30, flat).unwrap(), prim.weights);
    assert_eq!(prim.output_vector().len(), 181);
}

#[test]
fn minimax_reweighting_lowers_the_peak_acceleration_error() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let traj = sample(
        &tomp_dmp3::profiles::time_optimal_like(5, 6, 0.25, 5000.0).unwrap(),
        0.004,
    );
    let demo = Demo::from_trajectory(&traj);
    let err = |iters: usize| {
        let prim = dmp
            .encode_with(
                &demo,
                &FitSettings {
                    minimax_iterations: iters,
                    ..FitSettings::default()
                },
            )
            .unwrap();
        let d = dmp.decode(&prim, &DecodeOptions::default()).unwrap();
        let k = d.len() - 1;
        assert!(max_abs_diff(&d.q[k * 6..], &traj.q[k * 6..]) < 1e-9);
        max_abs_diff(&d.qdd, &traj.qdd)
    };
    let (plain, minimax) = (err(0), err(3));
    assert!(minimax < 0.9 * plain, "{minimax} vs {plain}");
}

#[test]
fn peak_row_scaling_equals_absolute_rows_with_hand_scaled_weights() {
    let traj = motion(0.45, 21);
    let demo = Demo::from_trajectory(&traj);
    let dmp = Dmp::new(Settings::default()).unwrap();
    let nj = traj.dof;
    let k = traj.times.len();
    let tf = traj.duration();
    let (mut pe, mut pv, mut pa) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..k {
        for j in 0..nj {
            let ix = i * nj + j;
            pe = pe.max((traj.q[ix] - traj.q[(k - 1) * nj + j]).abs());
            pv = pv.max((tf * traj.qd[ix]).abs());
            pa = pa.max((tf * tf * traj.qdd[ix]).abs());
        }
    }
    let peak = FitSettings {
        row_scale: tomp_dmp3::RowScale::Peak,
        weight_position: 1.0,
        weight_velocity: 0.5,
        weight_acceleration: 2.0,
        ..FitSettings::default()
    };
    let by_hand = FitSettings {
        row_scale: tomp_dmp3::RowScale::Absolute,
        weight_position: 1.0 / pe,
        weight_velocity: 0.5 / pv,
        weight_acceleration: 2.0 / pa,
        ..peak
    };
    let a = dmp.encode_with(&demo, &peak).unwrap();
    let b = dmp.encode_with(&demo, &by_hand).unwrap();
    let scale = a.weights.max_abs();
    let diff = max_abs_diff(a.weights.as_flat(), b.weights.as_flat());
    assert!(diff < 1e-9 * scale, "{diff} vs {scale}");
    // And it is a different fit from the default absolute rows (the scaling matters).
    let c = dmp.encode(&demo).unwrap();
    assert!(max_abs_diff(a.weights.as_flat(), c.weights.as_flat()) > 1e-3 * scale);
}
