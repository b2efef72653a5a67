//! Integration tests of the model file and the planner on the stand-in model (see `common`).
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use rayon::prelude::*;
use tomp_planner::file::{self, FileError, ModelHeader};
use tomp_planner::{Fallback, PlanError, PlanSettings, Planner, Source, TimeScaling, TrainedModel};

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!(
        "tomp-planner-test-{name}-{}.tomp",
        std::process::id()
    ))
}

#[test]
fn model_file_round_trips_bit_exactly() {
    let model = standin();
    let p = tmp("roundtrip");
    model.save(&p).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let (h, back) = TrainedModel::load(&p).unwrap();
    assert_eq!(h, model.header());
    assert_eq!(&back, model);
    let p2 = tmp("roundtrip2");
    back.save(&p2).unwrap();
    assert_eq!(
        std::fs::read(&p2).unwrap(),
        bytes,
        "save(load(save(m))) differs"
    );
    // A loaded planner plans exactly like the in-memory one.
    let q = &queries(3, 9)[0];
    let a = Planner::from_trained(model.clone())
        .unwrap()
        .plan(q)
        .unwrap();
    let b = Planner::load(&p).unwrap().plan(q).unwrap();
    assert_eq!(a.trajectory, b.trajectory);
    let _ = std::fs::remove_file(p);
    let _ = std::fs::remove_file(p2);
}

#[test]
fn corrupted_truncated_and_foreign_files_fail_with_the_right_error() {
    let model = standin();
    let bytes = model.to_bytes().unwrap();
    let p = std::path::Path::new("m.tomp");
    let n = bytes.len();
    // Truncated.
    let e = TrainedModel::from_bytes(p, &bytes[..n - 10]).unwrap_err();
    assert!(
        matches!(e, PlanError::File(FileError::Truncated { .. })),
        "{e}"
    );
    // Corrupted body byte.
    let mut c = bytes.clone();
    c[n / 2] ^= 0x40;
    let e = TrainedModel::from_bytes(p, &c).unwrap_err();
    assert!(
        matches!(e, PlanError::File(FileError::Checksum { .. })),
        "{e}"
    );
    // Another format version.
    let mut c = bytes.clone();
    c[8..12].copy_from_slice(&(file::FORMAT_VERSION + 1).to_le_bytes());
    let e = TrainedModel::from_bytes(p, &c).unwrap_err();
    assert!(
        matches!(e, PlanError::File(FileError::Version { .. })),
        "{e}"
    );
    // Not a model file at all.
    let e = TrainedModel::from_bytes(p, b"<robot name=\"x\"/>").unwrap_err();
    assert!(
        matches!(e, PlanError::File(FileError::BadMagic { .. })),
        "{e}"
    );
    // A header claiming another robot (valid checksum): the body's URDF does not match it.
    let mut h: ModelHeader = model.header();
    h.urdf_sha256 = file::sha256_hex(UR5E);
    let forged = file::to_bytes(p, &h, model).unwrap();
    let e = TrainedModel::from_bytes(p, &forged).unwrap_err();
    assert!(matches!(e, PlanError::RobotMismatch { .. }), "{e}");
    // A valid file for the IRB1100 asked for as a UR5e model.
    let path = tmp("foreign");
    model.save(&path).unwrap();
    let e = Planner::load_for_robot(&path, UR5E).unwrap_err();
    assert!(matches!(e, PlanError::RobotMismatch { .. }), "{e}");
    assert!(Planner::load_for_robot(&path, IRB).is_ok());
    // A missing file is an I/O error naming the path.
    let e = Planner::load(std::path::Path::new("/nonexistent/x.tomp")).unwrap_err();
    assert!(matches!(e, PlanError::File(FileError::Io { .. })) && e.to_string().contains("x.tomp"));
    let _ = std::fs::remove_file(path);
}

#[test]
fn every_planned_trajectory_is_within_the_margin_and_ends_at_rest() {
    let model = standin();
    let planner = Planner::from_trained(model.clone()).unwrap();
    let qs = queries(40, 2);
    let mut prolonged = 0;
    let mut err = 0.0f64;
    let mut errs = Vec::new();
    for q in &qs {
        let out = planner.plan(q).unwrap();
        check_trajectory(q, &out, 1.05);
        prolonged += (out.time_scaling > 1.0) as usize;
        let truth = duration(&q.q_start, &q.q_goal, q.payload.mass);
        err = err.max((out.predicted_duration - truth).abs() / truth);
        errs.push((out.predicted_duration - truth).abs() / truth);
        assert!(out.calculation_duration > 0.0);
    }
    // The GP learned the stand-in's duration law (216 training queries in 13 dimensions,
    // fresh queries inside the boxes).
    errs.sort_by(f64::total_cmp);
    eprintln!(
        "relative duration error: median {:.4}, max {err:.4}",
        errs[errs.len() / 2]
    );
    assert!(
        errs[errs.len() / 2] < 0.05 && err < 0.15,
        "duration error {err}"
    );
    // A strict margin forces prolonging on some queries and is still met.
    let strict = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(PlanSettings {
            torque_margin: 0.0,
            ..PlanSettings::default()
        })
        .unwrap();
    let mut tight = 0;
    for q in &qs {
        let loose = planner.plan(q).unwrap();
        let out = strict.plan(q).unwrap();
        check_trajectory(q, &out, 1.0);
        if loose.peak_torque_utilization > 1.0 {
            tight += 1;
            // Brought within by the torque correction (weights), the time scaling, or both.
            assert!(
                out.time_scaling > 1.0 || !out.time_warp.is_empty() || out.torque_correction > 1.0
            );
        }
    }
    eprintln!("prolonged at 5%: {prolonged}/40, needed prolonging at 0%: {tight}/40");
}

#[test]
fn scaling_to_the_limit_gives_back_the_backoff_and_stays_within_the_margin() {
    // The stand-in ground truth is 3 % under the limits, so most predictions peak below 1: the
    // ToLimit rule speeds them up to the target, never past the margin, and is never slower than
    // the paper's rule (uniform prolonging) when the target is the margin itself.
    let model = standin();
    let prolong = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(PlanSettings {
            slowdown_ramp: 0.0,
            ..PlanSettings::default()
        })
        .unwrap();
    let to_limit = |target: f64| {
        Planner::from_trained(model.clone())
            .unwrap()
            .with_settings(PlanSettings {
                time_scaling: TimeScaling::ToLimit,
                target_utilization: target,
                ..PlanSettings::default()
            })
            .unwrap()
    };
    let (at_one, at_margin) = (to_limit(1.0), to_limit(1.05));
    let mut sped_up = 0;
    for q in &queries(30, 9) {
        let p = prolong.plan(q).unwrap();
        let a = at_one.plan(q).unwrap();
        check_scaled(q, &a, 1.05, 0.8);
        // On target unless clamped by the speed-up bound.
        assert!(
            (a.peak_torque_utilization - 1.0).abs() < 0.01 || a.time_scaling <= 0.8 + 1e-9,
            "peak {} at scale {}",
            a.peak_torque_utilization,
            a.time_scaling
        );
        sped_up += (a.time_scaling < 1.0) as usize;
        let b = at_margin.plan(q).unwrap();
        check_scaled(q, &b, 1.05, 0.8);
        assert!(
            b.duration <= p.duration * (1.0 + 4e-3),
            "{} > {}",
            b.duration,
            p.duration
        );
    }
    assert!(sped_up > 0, "no prediction was under the limit");
    // Bad settings are refused.
    let bad = PlanSettings {
        time_scaling: TimeScaling::ToLimit,
        min_time_scaling: 0.0,
        ..PlanSettings::default()
    };
    assert!(
        Planner::from_trained(model.clone())
            .unwrap()
            .with_settings(bad)
            .is_err()
    );
}

#[test]
fn single_precision_weights_change_plans_by_less_than_the_scaling_tolerance() {
    let model = standin();
    let f32 = Planner::from_trained(model.clone()).unwrap();
    assert!(f32.settings().single_precision_weights);
    let f64 = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(PlanSettings {
            single_precision_weights: false,
            ..PlanSettings::default()
        })
        .unwrap();
    let mut worst: f64 = 0.0;
    for q in &queries(30, 11) {
        let (a, b) = (f32.plan(q).unwrap(), f64.plan(q).unwrap());
        check_trajectory(q, &a, 1.05);
        worst = worst.max(((a.duration - b.duration) / b.duration).abs());
        assert!((a.peak_torque_utilization - b.peak_torque_utilization).abs() < 5e-3);
    }
    assert!(worst < 1e-3, "durations differ by {worst}");
}

#[test]
fn time_scaling_slows_the_same_path() {
    // Limits scaled down so that every plan must be prolonged; the path stays the same.
    let model = standin();
    let base = Planner::from_trained(model.clone()).unwrap();
    let q = &queries(1, 5)[0];
    let fast = base.plan(q).unwrap();
    let strict = base
        .clone()
        .with_settings(PlanSettings {
            torque_margin: 0.0,
            ..PlanSettings::default()
        })
        .unwrap();
    let out = strict.plan(q).unwrap();
    if out.time_scaling > 1.0 {
        let s = out.time_scaling;
        // Position at t on the slow trajectory equals the fast one at t / s.
        for &t in &[0.1, 0.2, 0.3] {
            let a = out.trajectory.at_time(t * s);
            let b = fast.trajectory.at_time(t);
            for j in 0..6 {
                assert!((a.q[j] - b.q[j]).abs() < 1e-6, "t {t} joint {j}");
                assert!((a.qd[j] * s - b.qd[j]).abs() < 1e-4);
            }
        }
    }
    // An impossible cap is an error, never a bad trajectory.
    let cap = base
        .with_settings(PlanSettings {
            torque_margin: 0.0,
            max_time_scaling: 1.0,
            ..PlanSettings::default()
        })
        .unwrap();
    if fast.peak_torque_utilization > 1.0 {
        assert!(matches!(cap.plan(q), Err(PlanError::Infeasible { .. })));
    }
}

#[test]
fn at_time_interpolates_the_samples_and_the_decoder() {
    let model = standin();
    let planner = Planner::from_trained(model.clone()).unwrap();
    let out = planner.plan(&queries(1, 7)[0]).unwrap();
    let tr = &out.trajectory;
    for i in [0, 1, tr.len() / 2, tr.len() - 1] {
        let s = tr.at_time(tr.times[i]);
        for j in 0..6 {
            assert!((s.q[j] - tr.q[i * 6 + j]).abs() < 1e-12);
            assert!((s.qd[j] - tr.qd[i * 6 + j]).abs() < 1e-9);
            assert!((s.qdd[j] - tr.qdd[i * 6 + j]).abs() < 1e-6);
        }
    }
    // Between samples: against the decoder at 1 kHz.
    let fine = planner
        .dmp()
        .decode(
            &out.primitive,
            &tomp_dmp3::DecodeOptions {
                dt: 0.001,
                tau: out.time_scaling,
                tail: 0.0,
            },
        )
        .unwrap();
    let mut worst = [0.0f64; 3];
    for (k, &t) in fine.times.iter().enumerate() {
        let s = tr.at_time(t);
        for j in 0..6 {
            worst[0] = worst[0].max((s.q[j] - fine.q[k * 6 + j]).abs());
            worst[1] = worst[1].max((s.qd[j] - fine.qd[k * 6 + j]).abs());
            worst[2] = worst[2].max((s.qdd[j] - fine.qdd[k * 6 + j]).abs());
        }
    }
    assert!(
        worst[0] < 1e-7 && worst[1] < 1e-4 && worst[2] < 0.05,
        "{worst:?}"
    );
    // Clamped outside the motion.
    let after = tr.at_time(tr.duration() + 1.0);
    assert_eq!(after.q, tr.at_time(tr.duration()).q);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let model = standin();
    let planner = Planner::from_trained(model.clone()).unwrap();
    let good = queries(1, 3).remove(0);
    let mut q = good.clone();
    q.q_start.pop();
    assert!(matches!(
        planner.plan(&q),
        Err(PlanError::WrongLength {
            what: "q_start",
            expected: 6,
            got: 5
        })
    ));
    let mut q = good.clone();
    q.q_goal[2] = f64::NAN;
    assert!(matches!(
        planner.plan(&q),
        Err(PlanError::NonFinite {
            what: "q_goal",
            index: 2,
            ..
        })
    ));
    let mut q = good.clone();
    q.payload.mass = f64::INFINITY;
    assert!(matches!(
        planner.plan(&q),
        Err(PlanError::NonFinite {
            what: "payload",
            ..
        })
    ));
    let mut q = good.clone();
    q.q_start[1] = 10.0;
    let e = planner.plan(&q).unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::JointLimit {
                what: "q_start",
                joint: 1,
                ..
            }
        ),
        "{e}"
    );
    // A payload above the trained range is a query like a joint outside its range: the optimal
    // fallback answers it and says why; without the fallback it is refused with the input named.
    let mut q = good.clone();
    q.payload.mass = 5.0;
    let out = planner.plan(&q).unwrap();
    assert_eq!(out.source, Source::Optimal);
    let reason = out.fallback_reason.as_deref().unwrap();
    assert!(
        reason.contains("payload") && reason.contains("[0, 4]"),
        "{reason}"
    );
    let refusing = Planner::from_trained(model.clone())
        .unwrap()
        .with_settings(PlanSettings {
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })
        .unwrap();
    assert!(matches!(
        refusing.plan(&q),
        Err(PlanError::OutsideTrainingRange { index: 12, .. })
    ));
    q.payload.mass = -0.5;
    assert!(matches!(
        planner.plan(&q),
        Err(PlanError::PayloadRange { .. })
    ));
}

#[test]
fn plan_batch_equals_one_plan_at_a_time() {
    let planner = Planner::from_trained(standin().clone()).unwrap();
    let mut qs = queries(24, 31);
    qs[5].payload.mass = f64::NAN; // one refused query keeps its place
    let batch = planner.plan_batch(&qs);
    assert_eq!(batch.len(), qs.len());
    for (q, b) in qs.iter().zip(&batch) {
        match (planner.plan(q), b) {
            (Ok(a), Ok(b)) => assert_eq!(a.trajectory, b.trajectory),
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            (a, b) => panic!("single {a:?} vs batch {b:?}"),
        }
    }
    assert!(matches!(batch[5], Err(PlanError::NonFinite { .. })));
}

#[test]
fn one_model_many_threads_gives_identical_results() {
    let model = standin();
    let planner = Planner::from_trained(model.clone()).unwrap();
    let qs = queries(24, 11);
    let serial: Vec<_> = qs.iter().map(|q| planner.plan(q).unwrap()).collect();
    let parallel: Vec<_> = qs
        .par_iter()
        .map_init(
            || (planner.scratch(), planner.output()),
            |(s, o), q| {
                planner.plan_into(q, s, o).unwrap();
                o.clone()
            },
        )
        .collect();
    for (a, b) in serial.iter().zip(&parallel) {
        assert_eq!(a.trajectory, b.trajectory);
        assert_eq!(a.time_scaling.to_bits(), b.time_scaling.to_bits());
        assert_eq!(
            a.peak_torque_utilization.to_bits(),
            b.peak_torque_utilization.to_bits()
        );
    }
    fn is_sync<T: Sync + Send>() {}
    is_sync::<Planner>();
}

#[test]
fn fewer_components_drop_exactly_their_share_of_the_weights() {
    // Keeping k of the model's principal components: the predicted weights lose exactly the
    // dropped components' scores times their rows, the duration is unchanged, plans still pass
    // the checks, and the added RMS error is the dropped eigenvalues' (sqrt(sum / p)).
    let full = standin().clone();
    let b = full
        .output_basis
        .as_ref()
        .expect("the stand-in model is compressed");
    let (p, kc) = (b.outputs, b.components);
    assert!(kc >= 4, "{kc} components");
    let k = kc / 2;
    let mut cut = full.clone();
    let rms = cut.keep_components(k).unwrap();
    let expected = (b.variances[k..].iter().sum::<f64>() / p as f64).sqrt();
    assert!(
        (rms - expected).abs() <= 1e-12 * expected.max(1.0),
        "{rms} vs {expected}"
    );
    let nw = full.n_weights();
    let (mut sf, mut sc) = (full.gp.scratch(), cut.gp.scratch());
    let (mut gf, mut gc) = (vec![0.0; kc + 1], vec![0.0; k + 1]);
    let (mut wf, mut wc) = (vec![0.0; nw + 1], vec![0.0; nw + 1]);
    for q in &queries(10, 5) {
        let x: Vec<f64> = q
            .q_start
            .iter()
            .chain(&q.q_goal)
            .copied()
            .chain([q.payload.mass])
            .collect();
        full.predict_mean_into(&x, &mut sf, &mut gf, &mut wf)
            .unwrap();
        cut.predict_mean_into(&x, &mut sc, &mut gc, &mut wc)
            .unwrap();
        assert_eq!(wf[nw], wc[nw], "the duration output changed");
        for j in 0..nw {
            let dropped: f64 = (k..kc).map(|c| gf[c] * b.rows[c * p + j]).sum();
            let d = wf[j] - wc[j] - dropped;
            assert!(d.abs() <= 1e-9 * (1.0 + wf[j].abs()), "weight {j}: {d:e}");
        }
    }
    let planner = Planner::from_trained(cut.clone()).unwrap();
    for q in &queries(20, 6) {
        check_trajectory(q, &planner.plan(q).unwrap(), 1.05);
    }
    for bad in [0, kc + 1] {
        let e = full.clone().keep_components(bad).unwrap_err().to_string();
        assert!(
            e.contains("components") && e.contains(&kc.to_string()),
            "{e}"
        );
    }
}

#[test]
fn the_local_slow_down_is_checked_and_beats_the_uniform_one() {
    // A zero margin (and no torque correction) makes stand-in predictions too fast somewhere;
    // slowing down only there
    // (the warp) must give plans that pass the same independent checks as the uniform rule and
    // are no longer than it on average.
    let model = standin();
    let with = |ramp: f64| {
        Planner::from_trained(model.clone())
            .unwrap()
            .with_settings(PlanSettings {
                torque_margin: 0.0,
                max_torque_correction: 0.0,
                slowdown_ramp: ramp,
                ..PlanSettings::default()
            })
            .unwrap()
    };
    let (local, uniform) = (with(0.05), with(0.0));
    let (mut warped, mut saved, mut slowed) = (0, 0.0, 0);
    for q in &queries(60, 21) {
        let a = local.plan(q).unwrap();
        let b = uniform.plan(q).unwrap();
        check_trajectory(q, &a, 1.0);
        check_trajectory(q, &b, 1.0);
        assert!(b.time_warp.is_empty());
        if !a.time_warp.is_empty() {
            warped += 1;
            assert!(a.time_warp.total() > 1.0);
        }
        if b.time_scaling > 1.0 {
            slowed += 1;
            saved += (b.duration - a.duration) / b.duration;
        }
    }
    eprintln!(
        "warped {warped}, uniformly slowed {slowed}, mean saving {:.4}",
        saved / slowed.max(1) as f64
    );
    assert!(warped > 0 && slowed > 0);
    assert!(
        saved > 0.0,
        "the local slow-down was longer on average: {saved}"
    );
}

/// Every plan's work record covers at least one whole check of the plan it returns (its samples
/// and every state between them at the check rate), and the returned trajectory passes an
/// independent check at the control rate (`Trajectory::at_time` every millisecond, a fresh
/// model, full RNEA with exact friction), also when the check between the samples raised the
/// time scaling (each raised factor is first probed around the last peak).
#[test]
fn the_work_record_covers_a_whole_check_and_the_control_rate_check_passes() {
    let model = standin();
    let mut raised = 0;
    let mut planned = 0;
    for margin in [PlanSettings::default().torque_margin, 0.0] {
        let settings = PlanSettings {
            torque_margin: margin,
            ..PlanSettings::default()
        };
        let p = Planner::from_trained(model.clone())
            .unwrap()
            .with_settings(settings)
            .unwrap();
        let allowed = 1.0 + margin;
        let rate = p.settings().check_rate_hz;
        for q in &queries(150, 77) {
            let Ok(out) = p.plan(q) else { continue };
            planned += 1;
            let w = out.work;
            let tr = &out.trajectory;
            let k = tr.len();
            assert!(w.decodes >= 1 && w.full_checks >= 1, "{w:?}");
            assert!(w.integrations >= 1 && w.integrations <= w.decodes, "{w:?}");
            let between: usize = tr
                .times
                .windows(2)
                .map(|t| (((t[1] - t[0]) * rate - 1e-9).ceil().max(1.0) as usize) - 1)
                .sum();
            assert!(
                w.dynamics_states as usize >= k + between,
                "{w:?} for {k} samples and {between} states between them"
            );
            raised += usize::from(w.between_checks > 1);
            let mut m = tomp_dynamics::Model::from_urdf_str(IRB).unwrap();
            m.set_payload(&payload_of(q)).unwrap();
            let mut data = tomp_dynamics::Data::new(&m);
            let steps = (tr.duration() * 1000.0).floor() as usize;
            for i in 0..=steps {
                let s = tr.at_time(i as f64 * 1e-3);
                let tau = tomp_dynamics::rnea(&m, &mut data, &s.q, &s.qd, &s.qdd);
                for j in 0..6 {
                    let u = tau[j].abs() / m.effort_limit[j];
                    assert!(u <= allowed + 1e-9, "t {} ms joint {j}: {u}", i);
                    assert!(
                        u <= out.peak_torque_utilization + 1e-9,
                        "t {} ms joint {j}",
                        i
                    );
                }
            }
        }
    }
    assert!(planned > 200, "{planned} plans");
    // The probe path is exercised (2 of these 300 plans with the stand-in model).
    assert!(
        raised >= 1,
        "no plan raised its scaling between the samples"
    );
    println!("{raised} of {planned} plans raised their scaling in the check between samples");
}

/// A speed overshoot of at most 3 % is removed by the first torque correction together with the
/// torque peaks (one correction for both, when one pass suffices), a larger one by a correction
/// of its own; either way the plan is within the speed and torque limits. The stand-in's speed
/// limits are lowered to just under its typical peak speeds, so that most plans overshoot.
#[test]
fn a_small_speed_overshoot_is_corrected_with_the_torque_peaks() {
    let model = standin();
    let qs = queries(150, 77);
    let nominal = Planner::from_trained(model.clone()).unwrap();
    let mut peaks: Vec<f64> = qs
        .iter()
        .filter_map(|q| nominal.plan(q).ok())
        .map(|o| o.peak_velocity_utilization)
        .collect();
    peaks.sort_by(f64::total_cmp);
    let c = 0.99 * peaks[peaks.len() / 2];
    let mut slow = model.clone();
    let mut urdf = String::new();
    let mut rest = slow.robot.urdf.as_str();
    while let Some(i) = rest.find("velocity=\"") {
        let (head, tail) = rest.split_at(i + 10);
        let end = tail.find('"').unwrap();
        let v: f64 = tail[..end].parse().unwrap();
        urdf += head;
        urdf += &format!("{}", v * c);
        rest = &tail[end..];
    }
    urdf += rest;
    slow.robot.urdf = urdf;
    let limits = tomp_dynamics::Model::from_urdf_str(&slow.robot.urdf)
        .unwrap()
        .velocity_limit;
    let (mut small, mut one_correction, mut large) = (0, 0, 0);
    for margin in [PlanSettings::default().torque_margin, 0.0] {
        let p = Planner::from_trained(slow.clone())
            .unwrap()
            .with_settings(PlanSettings {
                torque_margin: margin,
                ..PlanSettings::default()
            })
            .unwrap();
        for q in &qs {
            let Ok(out) = p.plan(q) else { continue };
            check_trajectory(q, &out, 1.0 + margin);
            let tr = &out.trajectory;
            for (i, v) in tr.qd.iter().enumerate() {
                assert!(v.abs() <= limits[i % 6] * (1.0 + 1e-12), "sample {}", i / 6);
            }
            if out.speed_correction <= 0.0 || out.limit_correction > 0.0 {
                continue;
            }
            if out.speed_correction <= 0.03 && out.torque_correction > 0.0 {
                small += 1;
                one_correction += usize::from(out.work.corrections == 1);
            } else {
                large += 1;
            }
        }
    }
    println!("{small} small overshoots ({one_correction} with one correction), {large} others");
    assert!(
        small >= 1 && one_correction >= 1 && large >= 1,
        "{small} / {one_correction} / {large}"
    );
}
