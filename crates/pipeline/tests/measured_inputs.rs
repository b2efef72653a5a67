//! A model asked the way a robot asks: a start read from encoders (noise of 1e-6 to 1e-4 rad)
//! and inputs that the cell never varies. The stand-in ground truth (see `common`) with axis 4
//! held by the cell at a value carrying rounding noise only, as an IK leaves it (1.06e-16 to
//! 1.99e-16 rad in the 4.1 cell), and hyperparameters fitted to it.

#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;
use tomp_pipeline::dataset::Dataset;
use tomp_pipeline::{HyperparameterChoice, InputTolerance, TrainSettings, train};
use tomp_planner::{
    Fallback, ModelInfo, PlanError, PlanInput, PlanSettings, Planner, RobotDescription, Source,
    TrainedModel,
};

/// Axis 4 (index 3) of every record at a rounding-noise value in [1.06e-16, 1.99e-16].
fn held_axis_dataset() -> Dataset {
    let mut ds = dataset(5, 11);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for r in &mut ds.records {
        if r.q.is_empty() {
            continue;
        }
        let (a, b) = (
            1.06e-16 + 0.93e-16 * rng.random::<f64>(),
            1.06e-16 + 0.93e-16 * rng.random::<f64>(),
        );
        let (mut qs, mut qg) = (r.x[..6].to_vec(), r.x[6..12].to_vec());
        qs[3] = a;
        qg[3] = b;
        *r = quintic_record(r.index, &qs, &qg, r.x[12]);
    }
    ds
}

fn settings(joint_tolerance: f64) -> TrainSettings {
    TrainSettings {
        hyper: HyperparameterChoice::Optimize {
            init: tomp_sgpr::Hyperparameters::isotropic(1, 2.0, 1.0, 1e-3),
            subset: 150,
            num_inducing: 150,
            iterations: 20,
            seed: 2,
        },
        num_inducing: 150,
        input_tolerance: InputTolerance {
            joint: joint_tolerance,
            ..InputTolerance::default()
        },
        ..TrainSettings::default()
    }
}

fn model() -> &'static TrainedModel {
    static M: OnceLock<TrainedModel> = OnceLock::new();
    M.get_or_init(|| {
        let s = settings(InputTolerance::default().joint);
        train(
            &held_axis_dataset(),
            RobotDescription::from_urdf(IRB),
            "held",
            &s,
        )
        .expect("train")
        .0
    })
}

/// The learned planner alone: a query it cannot take is an error, not a fallback plan.
fn planner(m: &TrainedModel) -> Planner {
    Planner::from_trained(m.clone())
        .unwrap()
        .with_settings(PlanSettings {
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })
        .unwrap()
}

/// Queries in the boxes with axis 4 at its training value (start and goal) that the learned
/// model answers from their exact start with a novelty at least 0.05 under the threshold (the
/// stand-in's training set is sparse: 150 motions in a 13-dimensional input space).
fn held_queries(m: &TrainedModel, n: usize, seed: u64) -> Vec<PlanInput> {
    let p = planner(m);
    let limit = p.settings().novelty_threshold - 0.05;
    queries(20 * n, seed)
        .into_iter()
        .map(|mut q| {
            q.q_start[3] = m.input_min[3];
            q.q_goal[3] = m.input_max[9];
            q
        })
        .filter(|q| {
            (0..6).all(|j| {
                (m.input_min[j]..=m.input_max[j]).contains(&q.q_start[j])
                    && (m.input_min[6 + j]..=m.input_max[6 + j]).contains(&q.q_goal[j])
            })
        })
        .filter(|q| p.plan(q).is_ok_and(|o| o.novelty < limit))
        .take(n)
        .collect()
}

#[test]
fn a_held_joint_is_a_constant_of_the_model_with_its_tolerance_on_record() {
    let m = model();
    let fixed = m.fixed_inputs();
    for k in 0..13 {
        assert_eq!(fixed[k], k == 3 || k == 9, "input {k}");
    }
    assert_eq!(m.input_tolerance[3], 1e-3);
    assert_eq!(m.input_tolerance[12], InputTolerance::default().payload);
    let info = ModelInfo::new(&m.header(), m).unwrap();
    assert_eq!(info.inputs.len(), 13);
    assert_eq!(info.inputs[3].name, "q_start[3]");
    assert!(info.inputs[3].constant && info.inputs[3].length_scale.is_none());
    assert!(info.inputs[9].constant);
    for i in info.inputs.iter().filter(|i| !i.constant) {
        // Fitted, floored, and stated in the input's own units.
        let l = i.length_scale.unwrap();
        assert!(l.is_finite() && l > 0.0, "{}: {l}", i.name);
    }
    // The model file round trip keeps the tolerances.
    let bytes = m.to_bytes().unwrap();
    let (_, back) = TrainedModel::from_bytes(std::path::Path::new("mem"), &bytes).unwrap();
    assert_eq!(back.input_tolerance, m.input_tolerance);
    assert_eq!(back.fixed_inputs(), fixed);
}

#[test]
fn encoder_noise_on_the_start_keeps_the_learned_plan_and_its_duration() {
    let m = model();
    let p = planner(m);
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let qs = held_queries(m, 40, 3);
    assert_eq!(qs.len(), 40);
    let mut worst = 0.0f64;
    for q in &qs {
        let exact = p.plan(q).expect("exact start");
        assert_eq!(exact.source, Source::Learned);
        let mut noisy = q.clone();
        for j in 0..6 {
            noisy.q_start[j] += rng.random_range(-1e-4..1e-4);
        }
        let out = p
            .plan(&noisy)
            .unwrap_or_else(|e| panic!("a start 1e-4 rad off the exact one is refused: {e}"));
        assert_eq!(out.source, Source::Learned);
        check_trajectory(&noisy, &out, 1.05);
        let change = ((out.duration - exact.duration) / exact.duration).abs();
        worst = worst.max(change);
    }
    assert!(worst < 1e-3, "duration changed by {worst:e} relative");
}

#[test]
fn the_held_joint_measured_off_its_value_is_planned_within_the_tolerance_and_refused_past_it() {
    let m = model();
    let p = planner(m);
    let q = &held_queries(m, 1, 9)[0];
    for off in [1e-12, 1e-6, 1e-4, 9e-4] {
        let mut x = q.clone();
        x.q_start[3] += off;
        let out = p.plan(&x).unwrap_or_else(|e| panic!("{off:e} off: {e}"));
        assert_eq!(out.source, Source::Learned);
        // The plan ends at the goal asked for, not at the training value.
        let last = out.trajectory.len() - 1;
        assert!((out.trajectory.q[last * 6 + 3] - x.q_goal[3]).abs() < 1e-6);
    }
    let mut x = q.clone();
    x.q_start[3] += 0.05;
    match p.plan(&x) {
        Err(PlanError::OutsideTrainingRange { index, slack, .. }) => {
            assert_eq!(index, 3);
            assert_eq!(slack, 1e-3);
        }
        other => panic!("0.05 rad off the held value: {other:?}"),
    }
}

#[test]
fn without_the_tolerance_the_same_noise_is_refused() {
    // The check above could fail: the model trained with a tolerance below the rounding noise
    // treats the held axis as an input standardised by its 1e-17 spread, and refuses a start
    // 1e-6 rad off it, as the models before the tolerance did.
    let s = settings(1e-20);
    let (m, _) = train(
        &held_axis_dataset(),
        RobotDescription::from_urdf(IRB),
        "held",
        &s,
    )
    .unwrap();
    assert!(m.fixed_inputs().iter().all(|f| !f));
    let p = planner(&m);
    let mut x = held_queries(&m, 1, 9)[0].clone();
    x.q_start[3] += 1e-6;
    assert!(p.plan(&x).is_err(), "a 1e-6 rad offset was planned");
}

#[test]
fn a_change_of_1e_9_in_any_input_moves_the_duration_by_less_than_1e_6() {
    let m = model();
    let p = Planner::from_trained(m.clone()).unwrap();
    let threshold = p.settings().novelty_threshold;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut checked = 0;
    for q in held_queries(m, 30, 21) {
        let base = p.plan(&q).unwrap();
        if (base.novelty - threshold).abs() < 0.01 {
            continue;
        }
        for k in 0..13 {
            let mut x = q.clone();
            let e = if rng.random::<bool>() { 1e-9 } else { -1e-9 };
            match k {
                k if k < 6 => x.q_start[k] += e,
                k if k < 12 => x.q_goal[k - 6] += e,
                _ => x.payload.mass = (x.payload.mass + e).abs(),
            }
            let out = p.plan(&x).unwrap();
            assert_eq!(out.source, base.source, "input {k}");
            let change = ((out.duration - base.duration) / base.duration).abs();
            assert!(change < 1e-6, "input {k}: duration changed by {change:e}");
            checked += 1;
        }
    }
    assert!(checked >= 300, "{checked} perturbations checked");
}
