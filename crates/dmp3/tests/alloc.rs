//! The hot paths allocate nothing after warm-up (counting global allocator): the stepwise
//! decoder, `decode_into_with` with a reused scratch and output, and the in-place terminal
//! correction. Allocations are counted per thread, so the test harness and concurrently running
//! tests (which allocate on their own threads) cannot disturb a measurement.

use tomp_dmp3::profiles::{Profile, sample};
use tomp_dmp3::{
    DecodeOptions, DecodeScratch, Decoder, Demo, Dmp, Primitive, SampleMut, Settings, Trajectory,
};
use tomp_test_support::{CountingAllocator, thread_allocations as allocs};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// A 6-joint jerk-limited motion of `duration` s, encoded with `dmp`.
fn primitive(dmp: &Dmp, duration: f64, shift: f64) -> Primitive {
    let joints: Vec<Profile> = (0..6)
        .map(|j| {
            let a = if j % 2 == 0 { 50.0 } else { -70.0 };
            Profile::bang_bang(0.1 * j as f64 + shift, duration, 5000.0, a, 0.45, 0.1).unwrap()
        })
        .collect();
    dmp.encode(&Demo::from_trajectory(&sample(&joints, 0.004)))
        .unwrap()
}

#[test]
fn stepwise_decode_and_reused_batch_decode_allocate_nothing() {
    let joints: Vec<Profile> = (0..6)
        .map(|j| {
            let a = if j % 2 == 0 { 50.0 } else { -70.0 };
            Profile::bang_bang(0.1 * j as f64, 0.4, 5000.0, a, 0.45, 0.1).unwrap()
        })
        .collect();
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = dmp
        .encode(&Demo::from_trajectory(&sample(&joints, 0.004)))
        .unwrap();
    let mut dec = Decoder::new(&dmp, &prim, 0.004, 1.2).unwrap();
    let (mut q, mut qd, mut qdd, mut jk) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);

    let before = allocs();
    let mut steps = 0;
    // Through the end of the motion and 0.2 s of settling, then once more after a reset.
    for _ in 0..2 {
        dec.reset();
        for _ in 0..((0.4 * 1.2 + 0.2) / 0.004) as usize {
            dec.step(SampleMut {
                q: &mut q,
                qd: &mut qd,
                qdd: &mut qdd,
                jerk: &mut jk,
            })
            .unwrap();
            steps += 1;
        }
    }
    let after = allocs();
    assert_eq!(after - before, 0, "stepwise decoding allocated");
    assert!(steps > 300);
    assert!(dec.finished());
    assert!((q[0] - prim.goal[0]).abs() < 1e-9);

    // A counting allocator that cannot see allocations would make this test vacuous: check it.
    let probe = allocs();
    let v: Vec<f64> = std::hint::black_box(vec![1.0; 16]);
    assert!(allocs() > probe && v.len() == 16);

    // Batch decode into a trajectory whose buffers are already large enough.
    let opts = DecodeOptions::default();
    let mut traj: Trajectory = dmp.decode(&prim, &opts).unwrap();
    let before = allocs();
    dmp.decode_into(&prim, &opts, &mut traj).unwrap();
    let during = allocs() - before;
    // decode_into builds one Decoder (its 5 small per-joint vectors); nothing per sample.
    assert!(during <= 5, "{during} allocations");
}

#[test]
fn decode_into_with_a_reused_scratch_allocates_nothing() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prims = [primitive(&dmp, 0.4, 0.0), primitive(&dmp, 0.3, 0.2)];
    let opts = [
        DecodeOptions {
            tau: 1.2,
            tail: 0.05,
            ..DecodeOptions::default()
        },
        DecodeOptions {
            dt: 0.001,
            ..DecodeOptions::default()
        },
    ];
    // Warm-up: one decode of each case sizes the output and the scratch.
    let mut scratch = DecodeScratch::new(6);
    let mut out = Trajectory::default();
    for p in &prims {
        for o in &opts {
            dmp.decode_into_with(p, o, &mut out, &mut scratch).unwrap();
        }
    }
    let before = allocs();
    let mut samples = 0;
    for _ in 0..3 {
        for p in &prims {
            for o in &opts {
                dmp.decode_into_with(p, o, &mut out, &mut scratch).unwrap();
                samples += out.len();
            }
        }
    }
    let during = allocs() - before;
    assert_eq!(during, 0, "decode_into_with allocated {during} times");
    assert!(samples > 3 * (100 + 300), "{samples} samples");
    // The last decode is real: it ends exactly at the goal (exact end state of the fit).
    let k = out.len() - 1;
    for j in 0..6 {
        assert!((out.q_at(k, j) - prims[1].goal[j]).abs() < 1e-9);
    }
    // Control: the plain decode_into does allocate its scratch, and the counter sees it.
    let before = allocs();
    dmp.decode_into(&prims[0], &opts[0], &mut out).unwrap();
    assert!(allocs() > before);
}

#[test]
fn in_place_terminal_correction_allocates_nothing_and_matches_correct_end_state() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let good = primitive(&dmp, 0.4, 0.0);
    let scale = good.weights.max_abs();
    let mut noisy = good.clone();
    // Deterministic perturbation that breaks the end state.
    let perturb = |p: &mut Primitive, round: usize| {
        for (i, w) in p.weights.data.iter_mut().enumerate() {
            *w += 0.02 * scale * (((i * 7 + round * 13) % 11) as f64 / 5.0 - 1.0);
        }
    };
    perturb(&mut noisy, 0);
    let mut reference = noisy.clone();
    let report = dmp.correct_end_state(&mut reference).unwrap();
    assert!(report.before.max_position_error() > 1e-3);

    let mut prim = noisy.clone();
    dmp.correct_end_state_in_place(&mut prim).unwrap(); // warm-up
    let mut changes = [0.0; 8];
    let before = allocs();
    for (round, c) in changes.iter_mut().enumerate() {
        prim.weights.data.copy_from_slice(&noisy.weights.data);
        perturb(&mut prim, round + 1);
        *c = dmp.correct_end_state_in_place(&mut prim).unwrap();
    }
    let during = allocs() - before;
    assert_eq!(
        during, 0,
        "correct_end_state_in_place allocated {during} times"
    );
    assert!(changes.iter().all(|c| *c > 0.0 && c.is_finite()));

    // Same maths as the reporting version: identical weights and weight change.
    let mut same = noisy.clone();
    let max_dw = dmp.correct_end_state_in_place(&mut same).unwrap();
    assert_eq!(max_dw, report.max_weight_change);
    assert_eq!(same.weights, reference.weights);
    let end = dmp.end_state(&same).unwrap();
    assert!(end.max_position_error() < 1e-12 && end.max_velocity() < 1e-10);
    let end = dmp.end_state(&prim).unwrap();
    assert!(end.max_position_error() < 1e-12 && end.max_velocity() < 1e-10);
}

#[test]
fn limit_and_speed_correction_with_a_reused_scratch_allocates_nothing() {
    use tomp_dmp3::{CorrectionMetric, LimitCorrection, LimitScratch, PathLimits};
    let dmp = Dmp::new(Settings::default()).unwrap();
    let base = primitive(&dmp, 0.4, 0.0);
    let traj = dmp.decode(&base, &DecodeOptions::default()).unwrap();
    let nj = traj.dof;
    let peak = |j: usize, v: &[f64]| {
        (0..traj.len())
            .map(|k| v[k * nj + j].abs())
            .fold(0.0, f64::max)
    };
    // Speed limits 3 % under each joint's peak (the position rows share the code path).
    let vmax: Vec<f64> = (0..nj).map(|j| peak(j, &traj.qd) / 1.03).collect();
    let (lower, upper) = (vec![-10.0; nj], vec![10.0; nj]);
    let limits = PathLimits {
        lower: &lower,
        upper: &upper,
        guard: 0.0,
        max_velocity: Some(&vmax),
        velocity_guard: 2e-3,
        max_nodes: 24,
        metric: CorrectionMetric::Acceleration,
        node_bounds: &[],
    };
    let mut scratch = LimitScratch::default();
    let mut prim = base.clone();
    dmp.keep_within_with(&mut prim, &limits, &mut scratch)
        .unwrap(); // warm-up
    let mut reports = [LimitCorrection::default(); 4];
    let before = allocs();
    for r in reports.iter_mut() {
        prim.weights.data.copy_from_slice(&base.weights.data);
        *r = dmp
            .keep_within_with(&mut prim, &limits, &mut scratch)
            .unwrap();
    }
    let during = allocs() - before;
    assert_eq!(during, 0, "keep_within_with allocated {during} times");
    // The calls did the work: every joint was over its speed limit and is corrected.
    let r = reports[3];
    assert_eq!(r.joints, nj, "{r:?}");
    assert!(
        r.max_velocity_excess > 0.02 && r.velocity_residual < 1e-3,
        "{r:?}"
    );
    assert_eq!(prim.weights.data.len(), base.weights.data.len());
    assert_ne!(prim.weights.data, base.weights.data);
}
