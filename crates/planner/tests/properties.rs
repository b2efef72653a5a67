//! Property test of `plan` over thousands of random requests, good and bad: it never panics,
//! every `Ok` plan passes a check this test computes itself from the dynamics crate (torque with
//! the request's payload and exact friction, velocity, position, end state), and every `Err`
//! is a typed error that names its cause.

#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dynamics::{Data, Model};
use tomp_planner::{Fallback, PlanError, PlanInput, PlanSettings, Planner, Source};

/// One random request: mostly plausible, often broken in one way.
fn request(rng: &mut ChaCha8Rng, good: &[PlanInput], lower: &[f64], upper: &[f64]) -> PlanInput {
    let mut q = good[rng.random_range(0..good.len())].clone();
    let j = rng.random_range(0..6);
    match rng.random_range(0..12) {
        0 => q.q_goal = q.q_start.clone(), // start = goal
        1 => {
            // one joint moving
            let k = rng.random_range(0..6);
            for i in 0..6 {
                if i != k {
                    q.q_goal[i] = q.q_start[i];
                }
            }
        }
        2 => q.q_start[j] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.random_range(0..3)],
        3 => q.q_goal[j] = upper[j] + rng.random_range(1e-6..1.0), // past a joint limit
        4 => q.q_start[j] = lower[j] - rng.random_range(1e-6..1.0),
        5 => q.payload.mass = [4.0, 0.0, 4.5, 7.0, -0.1, f64::NAN][rng.random_range(0..6)],
        6 => q.q_goal.truncate(rng.random_range(0..6)), // wrong length
        7 => q.q_goal[j] = rng.random_range(lower[j]..upper[j]), // anywhere in the limits
        8 => {
            q.payload.com = Some([
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(0.0..0.15),
            ])
        }
        9 => q.payload.inertia = Some([rng.random_range(-0.01..0.05), 0.02, 0.02, 0.0, 0.0, 0.0]),
        _ => {}
    }
    q
}

/// The check of an `Ok` plan, from scratch.
fn verify(q: &PlanInput, out: &tomp_planner::PlanOutput, m: &mut Model, data: &mut Data) {
    let tr = &out.trajectory;
    let d = 6;
    assert_eq!(tr.dof, d);
    assert!(!tr.is_empty());
    assert!(out.duration.is_finite() && out.duration >= 0.0);
    m.set_payload(&payload_of(q)).unwrap();
    let mut peak = 0.0f64;
    for k in 0..tr.len() {
        let r = k * d..(k + 1) * d;
        let tau = tomp_dynamics::rnea(m, data, &tr.q[r.clone()], &tr.qd[r.clone()], &tr.qdd[r]);
        for j in 0..d {
            let (qv, v) = (tr.q[k * d + j], tr.qd[k * d + j]);
            assert!(qv.is_finite() && v.is_finite() && tau[j].is_finite());
            assert!(
                qv >= m.lower[j] - 1e-9 && qv <= m.upper[j] + 1e-9,
                "joint {j} at {qv}"
            );
            assert!(
                v.abs() <= m.velocity_limit[j] * (1.0 + 1e-9),
                "joint {j} speed {v}"
            );
            peak = peak.max(tau[j].abs() / m.effort_limit[j]);
        }
    }
    assert!(peak <= 1.05 + 1e-9, "peak torque utilisation {peak}");
    assert!(peak <= out.peak_torque_utilization + 1e-9);
    // As a 1 kHz controller runs it: the states `at_time` interpolates between the samples.
    let (mut qi, mut vi, mut ai) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let n = (tr.duration() * 1000.0).ceil() as usize;
    let mut fine = 0.0f64;
    for i in 0..=n {
        tr.at_time_into(
            (i as f64 * 1e-3).min(tr.duration()),
            &mut qi,
            &mut vi,
            &mut ai,
        );
        let tau = tomp_dynamics::rnea(m, data, &qi, &vi, &ai);
        for j in 0..d {
            fine = fine.max(tau[j].abs() / m.effort_limit[j]);
            assert!(
                vi[j].abs() <= m.velocity_limit[j] * (1.0 + 1e-9),
                "1 kHz speed"
            );
            assert!(qi[j] >= m.lower[j] - 1e-9 && qi[j] <= m.upper[j] + 1e-9);
        }
    }
    assert!(fine <= 1.05 + 1e-9, "1 kHz peak torque utilisation {fine}");
    assert!(
        fine <= out.peak_torque_utilization + 1e-6,
        "reported {} < 1 kHz peak {fine}",
        out.peak_torque_utilization
    );
    let last = (tr.len() - 1) * d;
    for j in 0..d {
        assert!((tr.q[j] - q.q_start[j]).abs() < 1e-12);
        assert!((tr.q[last + j] - q.q_goal[j]).abs() <= 1e-4);
        assert!(tr.qd[j].abs() < 1e-12 && tr.qd[last + j].abs() <= 1e-3);
    }
}

fn run(p: &Planner, n: usize, seed: u64) -> (usize, usize, [usize; 3]) {
    let good = queries(64, seed);
    let mut m = Model::from_urdf_str(IRB).unwrap();
    let (lower, upper) = (m.lower.clone(), m.upper.clone());
    let mut data = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut ok, mut err, mut sources) = (0, 0, [0usize; 3]);
    for _ in 0..n {
        let q = request(&mut rng, &good, &lower, &upper);
        match p.plan(&q) {
            Ok(out) => {
                verify(&q, &out, &mut m, &mut data);
                sources[match out.source {
                    Source::Learned => 0,
                    Source::Optimal => 1,
                    Source::AtRest => 2,
                }] += 1;
                ok += 1;
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(!msg.is_empty());
                assert!(
                    matches!(
                        e,
                        PlanError::WrongLength { .. }
                            | PlanError::NonFinite { .. }
                            | PlanError::JointLimit { .. }
                            | PlanError::PayloadRange { .. }
                            | PlanError::Dynamics(_)
                            | PlanError::OutsideTrainingRange { .. }
                            | PlanError::Novel { .. }
                            | PlanError::Infeasible { .. }
                            | PlanError::Fallback { .. }
                    ),
                    "unexpected error kind: {msg}"
                );
                err += 1;
            }
        }
    }
    (ok, err, sources)
}

#[test]
fn thousands_of_random_requests_never_panic_and_every_plan_checks_out() {
    let p = Planner::from_trained(standin().clone())
        .unwrap()
        .with_settings(PlanSettings {
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })
        .unwrap();
    let (ok, err, sources) = run(&p, 3000, 11);
    eprintln!("{ok} plans ({sources:?} learned / optimal / at rest), {err} errors");
    assert!(
        ok > 1000 && err > 500,
        "{ok} ok, {err} errors: the mix did not test both"
    );
    assert!(sources[2] > 100 && sources[1] == 0);
}

#[test]
fn random_requests_with_the_fallback_on_are_answered_and_checked() {
    let p = Planner::from_trained(standin().clone()).unwrap();
    let (ok, _, sources) = run(&p, 40, 12);
    eprintln!("{ok} plans ({sources:?} learned / optimal / at rest)");
    assert!(sources[1] > 0, "no query took the fallback");
}

/// Whether `a` and `b` plan alike: the same source, durations within `1e-6` relative.
fn alike(a: &tomp_planner::PlanOutput, b: &tomp_planner::PlanOutput) -> bool {
    a.source == b.source && (a.duration - b.duration).abs() <= 1e-6 * a.duration.max(b.duration)
}

/// The plan is continuous in its inputs: a start read from encoders is never the exact start,
/// and a plan that sits on a pass/fail boundary of one of its stages (a correction that lands on
/// the limit, a slow-down that takes one plateau or two) must not jump to a much slower
/// alternative for a change of its input by a rounding error. For random queries in the trained
/// range (away from the novelty threshold, where the source changes by design), each input in
/// turn is moved by 1e-9 both ways, and along a random move of the start (+-0.02 rad, so that
/// the segment crosses some boundaries) the two ends are bisected toward the largest duration
/// change down to 1e-9 apart: a cliff on that segment is found there (a fixed 0.25 % margin of
/// the local slow-down, what it had before, fails here).
#[test]
fn a_change_of_an_input_by_1e_9_changes_neither_the_duration_nor_the_source() {
    // The default settings, no torque margin, and no margin nor torque correction: a share of
    // the stand-in plans is then slowed down (the local slow-down and the uniform factor decide).
    let planner = |torque_margin: f64, max_torque_correction: f64| {
        Planner::from_trained(standin().clone())
            .unwrap()
            .with_settings(PlanSettings {
                fallback: Fallback::Refuse,
                torque_margin,
                max_torque_correction,
                ..PlanSettings::default()
            })
            .unwrap()
    };
    let input = |x: &[f64]| PlanInput::new(x[..6].to_vec(), x[6..12].to_vec(), x[12]);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let (mut compared, mut slowed) = (0, 0);
    for (p, q) in [planner(0.05, 1.0), planner(0.0, 1.0), planner(0.0, 0.0)]
        .iter()
        .flat_map(|p| queries(40, 7).into_iter().map(move |q| (p, q)))
    {
        let threshold = p.settings().novelty_threshold;
        let x0: Vec<f64> = q
            .q_start
            .iter()
            .chain(&q.q_goal)
            .copied()
            .chain([q.payload.mass])
            .collect();
        let Ok(base) = p.plan(&input(&x0)) else {
            continue;
        };
        if (base.novelty - threshold).abs() <= 0.01 * threshold {
            continue;
        }
        compared += 1;
        slowed += usize::from(base.time_scaling > 1.0 || !base.time_warp.is_empty());
        for i in 0..x0.len() {
            for step in [1e-9, -1e-9] {
                let mut x = x0.clone();
                x[i] += step;
                let out = p.plan(&input(&x)).unwrap();
                assert!(
                    alike(&base, &out),
                    "input {i} moved by {step}: {:?} {} s -> {:?} {} s",
                    base.source,
                    base.duration,
                    out.source,
                    out.duration
                );
            }
        }
        // The start moved; the segment's ends bisected toward the largest change.
        let mut x1 = x0.clone();
        for v in &mut x1[..6] {
            *v += rng.random_range(-2e-2..2e-2);
        }
        let Ok(b) = p.plan(&input(&x1)) else {
            continue;
        };
        let (mut lo, mut hi, mut a, mut b) = (x0.clone(), x1, base, b);
        while lo.iter().zip(&hi).any(|(u, v)| (u - v).abs() > 1e-9) {
            if alike(&a, &b) && (a.duration - b.duration).abs() <= 1e-9 * a.duration {
                break;
            }
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(u, v)| 0.5 * (u + v)).collect();
            let m = p.plan(&input(&mid)).unwrap();
            if (m.duration - a.duration).abs() >= (b.duration - m.duration).abs() {
                (hi, b) = (mid, m);
            } else {
                (lo, a) = (mid, m);
            }
        }
        assert!(
            alike(&a, &b),
            "a cliff at {lo:?}: {:?} {} s, 1e-9 away {:?} {} s",
            a.source,
            a.duration,
            b.source,
            b.duration
        );
    }
    eprintln!("{compared} queries compared, {slowed} of them slowed down");
    assert!(
        compared >= 100 && slowed >= 8,
        "{compared} compared, {slowed} slowed"
    );
}
