//! A reused [`DecodeScratch`] keeps the integrated grid of the primitive it decoded last and
//! samples it again when only the time scaling, the warp or the output rate change: every
//! decode must equal, bit for bit, the decode of a fresh scratch, and a changed primitive (a
//! single weight, the goal, the duration) or another codec must integrate anew.

use tomp_dmp3::profiles::{Profile, sample};
use tomp_dmp3::{
    DecodeOptions, DecodeScratch, Demo, Dmp, Primitive, Settings, TimeWarp, Trajectory, WarpSegment,
};

fn primitive(dmp: &Dmp) -> Primitive {
    let joints = [(0.2, 80.0), (-0.5, -60.0), (1.0, 110.0)]
        .iter()
        .map(|&(start, a)| Profile::bang_bang(start, 0.4, 5000.0, a, 0.5, 0.0).unwrap())
        .collect::<Vec<_>>();
    let mut prim = dmp
        .encode(&Demo::from_trajectory(&sample(&joints, 0.004)))
        .unwrap();
    dmp.correct_end_state(&mut prim).unwrap();
    prim
}

fn decode_with(
    dmp: &Dmp,
    prim: &Primitive,
    opts: &DecodeOptions,
    warp: &TimeWarp,
    scratch: &mut DecodeScratch,
) -> Trajectory {
    let mut out = Trajectory::default();
    dmp.decode_warped_into_with(prim, opts, warp, &mut out, scratch)
        .unwrap();
    out
}

fn bits(t: &Trajectory) -> Vec<u64> {
    [&t.times, &t.q, &t.qd, &t.qdd, &t.jerk]
        .iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()))
        .collect()
}

#[test]
fn a_reused_grid_decodes_exactly_what_a_fresh_scratch_decodes() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = primitive(&dmp);
    let none = TimeWarp::default();
    let local = TimeWarp {
        segments: vec![WarpSegment {
            start: 0.3,
            end: 0.4,
            ramp: 0.1,
            height: 0.2,
        }],
    };
    let mut changed = prim.clone();
    changed.weights.data[7] += 1e-9;
    let mut moved = prim.clone();
    moved.goal[2] += 1e-12;
    let mut longer = prim.clone();
    longer.duration *= 1.0 + 1e-15;
    let other = Dmp::new(Settings::default()).unwrap();

    let mut reused = DecodeScratch::new(prim.dof());
    // (codec, primitive, options, warp, whether the grid of the decode before can be reused).
    let cases: Vec<(&Dmp, &Primitive, DecodeOptions, &TimeWarp, bool)> = vec![
        (&dmp, &prim, DecodeOptions::default(), &none, false),
        (
            &dmp,
            &prim,
            DecodeOptions {
                tau: 1.3,
                ..Default::default()
            },
            &none,
            true,
        ),
        (
            &dmp,
            &prim,
            DecodeOptions {
                tau: 1.1,
                ..Default::default()
            },
            &local,
            true,
        ),
        (
            &dmp,
            &prim,
            DecodeOptions {
                dt: 0.001,
                tau: 0.9,
                tail: 0.05,
            },
            &none,
            true,
        ),
        (&dmp, &changed, DecodeOptions::default(), &none, false),
        (&dmp, &prim, DecodeOptions::default(), &none, false),
        (&dmp, &moved, DecodeOptions::default(), &none, false),
        (&dmp, &longer, DecodeOptions::default(), &none, false),
        (&other, &longer, DecodeOptions::default(), &none, false),
        (
            &other,
            &longer,
            DecodeOptions {
                tau: 1.7,
                ..Default::default()
            },
            &local,
            true,
        ),
    ];
    for (i, (codec, p, opts, warp, reuse)) in cases.iter().enumerate() {
        let a = decode_with(codec, p, opts, warp, &mut reused);
        assert_eq!(reused.reused_grid(), *reuse, "case {i}: grid reuse");
        let b = decode_with(codec, p, opts, warp, &mut DecodeScratch::new(p.dof()));
        assert!(!a.q.is_empty());
        assert_eq!(
            bits(&a),
            bits(&b),
            "case {i}: the reused grid changed the decode"
        );
    }
    // The decodes do differ where the primitive does (the comparison above can fail).
    let a = decode_with(&dmp, &prim, &DecodeOptions::default(), &none, &mut reused);
    let b = decode_with(
        &dmp,
        &changed,
        &DecodeOptions::default(),
        &none,
        &mut reused,
    );
    assert_ne!(bits(&a), bits(&b));
}

/// A decode after a change to some joints integrates only the four-joint blocks that hold
/// them and keeps the others: with six joints (two blocks), changing a joint of either block,
/// or of both, decodes exactly what a fresh scratch decodes.
#[test]
fn a_partly_changed_primitive_decodes_exactly() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let joints = (0..6)
        .map(|j| {
            let a = if j % 2 == 0 { 70.0 } else { -55.0 };
            Profile::bang_bang(0.15 * j as f64 - 0.3, 0.45, 5000.0, a, 0.5, 0.0).unwrap()
        })
        .collect::<Vec<_>>();
    let mut prim = dmp
        .encode(&Demo::from_trajectory(&sample(&joints, 0.004)))
        .unwrap();
    dmp.correct_end_state(&mut prim).unwrap();
    let m = prim.weights.n_basis;
    let none = TimeWarp::default();
    let opts = DecodeOptions::default();
    let mut reused = DecodeScratch::new(6);
    let _ = decode_with(&dmp, &prim, &opts, &none, &mut reused);
    for changed in [vec![1], vec![5], vec![0, 4], vec![2, 3]] {
        let before = decode_with(&dmp, &prim, &opts, &none, &mut DecodeScratch::new(6));
        for &j in &changed {
            prim.weights.data[j * m + 9] += 25.0;
        }
        let a = decode_with(&dmp, &prim, &opts, &none, &mut reused);
        assert!(!reused.reused_grid());
        let b = decode_with(&dmp, &prim, &opts, &none, &mut DecodeScratch::new(6));
        assert_eq!(bits(&a), bits(&b), "joints {changed:?} changed");
        assert_ne!(bits(&a), bits(&before), "the change must show");
    }
}
