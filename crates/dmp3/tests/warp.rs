//! The warped decode: a warp that covers the whole motion is the uniform time scaling, a local
//! one keeps the path, the start and the goal at rest, and its velocities, accelerations and
//! jerks are the time derivatives of its positions.

use tomp_dmp3::profiles::{Profile, sample};
use tomp_dmp3::{
    DecodeOptions, DecodeScratch, Demo, Dmp, Settings, TimeWarp, Trajectory, WarpSegment,
};

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Three joints of a jerk-limited rest-to-rest motion, encoded.
fn primitive(dmp: &Dmp) -> tomp_dmp3::Primitive {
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

fn decode(
    dmp: &Dmp,
    prim: &tomp_dmp3::Primitive,
    dt: f64,
    tau: f64,
    warp: &TimeWarp,
) -> Trajectory {
    let mut out = Trajectory::default();
    let mut scratch = DecodeScratch::new(prim.dof());
    let opts = DecodeOptions { dt, tau, tail: 0.0 };
    dmp.decode_warped_into_with(prim, &opts, warp, &mut out, &mut scratch)
        .unwrap();
    out
}

#[test]
fn a_warp_over_the_whole_motion_is_the_uniform_scaling() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = primitive(&dmp);
    // Plateau over [-0.5, 1.5]: w = 1.25 on all of [0, 1].
    let warp = TimeWarp {
        segments: vec![WarpSegment {
            start: -0.5,
            end: 1.5,
            ramp: 0.1,
            height: 0.25,
        }],
    };
    assert!((warp.total() - 1.25).abs() < 1e-14);
    let a = decode(&dmp, &prim, 0.004, 1.25, &TimeWarp::default());
    let b = decode(&dmp, &prim, 0.004, 1.0, &warp);
    assert_eq!(a.len(), b.len());
    assert!(max_abs_diff(&a.times, &b.times) < 1e-12);
    assert!(max_abs_diff(&a.q, &b.q) < 1e-10);
    assert!(max_abs_diff(&a.qd, &b.qd) < 1e-9 * peak(&a.qd));
    assert!(max_abs_diff(&a.qdd, &b.qdd) < 1e-9 * peak(&a.qdd));
    assert!(max_abs_diff(&a.jerk, &b.jerk) < 1e-8 * peak(&a.jerk));
}

#[test]
fn a_local_warp_keeps_the_path_and_its_derivatives_are_consistent() {
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = primitive(&dmp);
    let warp = TimeWarp {
        segments: vec![
            WarpSegment {
                start: 0.15,
                end: 0.3,
                ramp: 0.1,
                height: 0.2,
            },
            WarpSegment {
                start: 0.8,
                end: 0.85,
                ramp: 0.08,
                height: 0.1,
            },
        ],
    };
    // 10 kHz: central differences across a ramp's edge (where d^4 q / dt^4 jumps) stay accurate.
    let h = 1e-4;
    let base = decode(&dmp, &prim, h, 1.0, &TimeWarp::default());
    let w = decode(&dmp, &prim, h, 1.0, &warp);
    let nj = prim.dof();
    // Longer by exactly the warp's integral; ends at the goal at rest like the unwarped motion.
    assert!((w.duration() - base.duration() * warp.total()).abs() < 1e-12);
    let (kb, kw) = (base.len() - 1, w.len() - 1);
    for j in 0..nj {
        assert!((w.q[kw * nj + j] - base.q[kb * nj + j]).abs() < 1e-12);
        assert!(w.qd[kw * nj + j].abs() < 1e-9 && w.qdd[kw * nj + j].abs() < 1e-6);
    }
    // Before the first ramp (s < 0.05) the motion is unchanged.
    let early = (0.04 * base.duration() / h) as usize;
    for k in 0..early * nj {
        assert!((w.q[k] - base.q[k]).abs() < 1e-12 && (w.qd[k] - base.qd[k]).abs() < 1e-9);
    }
    // Central differences of q, qd, qdd against qd, qdd, jerk.
    let (pv, pa, pj) = (peak(&w.qd), peak(&w.qdd), peak(&w.jerk));
    for k in 1..w.len() - 2 {
        for j in 0..nj {
            let at = |v: &[f64], i: usize| v[i * nj + j];
            let fd_v = (at(&w.q, k + 1) - at(&w.q, k - 1)) / (2.0 * h);
            let fd_a = (at(&w.qd, k + 1) - at(&w.qd, k - 1)) / (2.0 * h);
            let fd_j = (at(&w.qdd, k + 1) - at(&w.qdd, k - 1)) / (2.0 * h);
            assert!(
                (fd_v - at(&w.qd, k)).abs() < 1e-3 * pv,
                "qd, sample {k}, joint {j}"
            );
            assert!(
                (fd_a - at(&w.qdd, k)).abs() < 2e-3 * pa,
                "qdd, sample {k}, joint {j}"
            );
            assert!(
                (fd_j - at(&w.jerk, k)).abs() < 2e-2 * pj,
                "jerk, sample {k}, joint {j}: {fd_j} vs {} (peak {pj})",
                at(&w.jerk, k)
            );
        }
    }
    // Inside the first plateau the speed is the unwarped speed at the same path point / 1.2.
    let s_mid = 0.22;
    assert!((warp.stretch(s_mid).0 - 1.2).abs() < 1e-15);
    let t_base = s_mid * base.duration();
    let t_warp = warp.elapsed(s_mid) * base.duration();
    let (ib, iw) = ((t_base / h).round() as usize, (t_warp / h).round() as usize);
    // Compare at the nearest samples' path points (both within half a sample of s_mid).
    for j in 0..nj {
        let (vb, vw) = (base.qd[ib * nj + j], w.qd[iw * nj + j]);
        assert!(
            (vw - vb / 1.2).abs() < 0.02 * pv,
            "joint {j}: {vw} vs {}",
            vb / 1.2
        );
    }
}
