//! Lower bound study: the smallest possible *maximum* acceleration error at the samples that the
//! DMP³ span can reach for each real trajectory, with the position error bounded and the end
//! state exact, by linear programming (clarabel) on the exact affine map from the weights to the
//! decoded samples (built through the public API: one decode per basis function).
//!
//! ```text
//! cargo run --release -p tomp-dmp3 --example minimax_lp -- --real /tmp/real.bin [--nreal n]
//!     [--m M] [--uniform | --centres beta] [--pos-tol rad] [--syn n (synthetic set instead)]
//! ```
//! Per trajectory and joint: minimise \(t\) subject to
//! \(|\hat{\ddot q}_k - \ddot q_k| \le t\, a_{peak}\), \(|\hat q_k - q_k| \le\) `pos-tol` at every
//! sample, and decoded position, velocity and acceleration at \(T\) equal to the goal at rest.
//! Prints median (max) over trajectories of the worst joint's \(t\) (%), next to the least-squares
//! fit of the same settings (`Dmp::encode`). File format: see `examples/study.rs`.

// Row assembly indexes several parallel arrays with one loop variable.
#![allow(clippy::needless_range_loop)]

use std::io::Read;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dmp3::profiles::{Profile, sample, time_optimal_like};
use tomp_dmp3::{Centres, DecodeOptions, Demo, Dmp, Primitive, Settings, Trajectory, Weights};

fn read_real(path: &str, limit: usize) -> Vec<Trajectory> {
    let mut buf = Vec::new();
    std::fs::File::open(path)
        .expect("open")
        .read_to_end(&mut buf)
        .expect("read");
    let mut pos = 0usize;
    let mut next = |cnt: usize| -> Vec<[u8; 8]> {
        let v = buf[pos..pos + 8 * cnt]
            .chunks_exact(8)
            .map(|c| c.try_into().unwrap())
            .collect();
        pos += 8 * cnt;
        v
    };
    let n = u64::from_le_bytes(next(1)[0]) as usize;
    let mut out = Vec::new();
    for _ in 0..n.min(limit) {
        let k = u64::from_le_bytes(next(1)[0]) as usize;
        let t = f64::from_le_bytes(next(1)[0]);
        let mut f = |cnt| {
            next(cnt)
                .into_iter()
                .map(f64::from_le_bytes)
                .collect::<Vec<_>>()
        };
        let (q, qd, qdd) = (f(k * 6), f(k * 6), f(k * 6));
        out.push(Trajectory {
            dof: 6,
            times: (0..k)
                .map(|i| if i + 1 == k { t } else { i as f64 * 0.004 })
                .collect(),
            q,
            qd,
            qdd,
            jerk: vec![0.0; k * 6],
        });
    }
    out
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut s = Settings::default();
    let (mut real, mut nreal, mut tol) = (String::new(), 100usize, 5e-4);
    let mut nsyn = 0usize;
    let mut i = 0;
    while i < argv.len() {
        let v = argv.get(i + 1).cloned().unwrap_or_default();
        match argv[i].as_str() {
            "--real" => real = v,
            "--syn" => nsyn = v.parse().unwrap(),
            "--nreal" => nreal = v.parse().unwrap(),
            "--m" => s.n_basis = v.parse().unwrap(),
            "--pos-tol" => tol = v.parse().unwrap(),
            "--centres" => {
                s.centres = Centres::Clustered {
                    strength: v.parse().unwrap(),
                }
            }
            "--uniform" => {
                s.centres = Centres::Uniform;
                i -= 1;
            }
            o => panic!("unknown option {o}"),
        }
        i += 2;
    }
    let dmp = Dmp::new(s).expect("settings");
    let m = s.n_basis;
    // Synthetic motions (the roundtrip example's set) when --syn n is given.
    let profiles: Vec<Vec<Profile>> = {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        (0..nsyn)
            .map(|_| {
                let t: f64 = rng.random_range(0.2..0.8);
                time_optimal_like(rng.random(), 6, t, 5000.0).expect("feasible")
            })
            .collect()
    };
    let trajs: Vec<Trajectory> = if nsyn > 0 {
        profiles.iter().map(|p| sample(p, 0.004)).collect()
    } else {
        read_real(&real, nreal)
    };
    let (mut dense_lp, mut dense_ls) = (Vec::new(), Vec::new());
    let (mut lp, mut ls, mut lp_pos) = (Vec::new(), Vec::new(), Vec::new());
    let mut unsolved = 0usize;
    let (mut rough_lp, mut rough_ls) = (Vec::new(), Vec::new());
    let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
    let (mut dec_acc, mut dec_pos, mut dec_end, mut dec_endv, mut wmax) =
        (Vec::new(), Vec::new(), 0.0f64, 0.0f64, 0.0f64);
    for (ti, traj) in trajs.iter().enumerate() {
        let k = traj.times.len();
        let opts = DecodeOptions::default();
        let prim1 = |y0: f64, w: Vec<f64>| Primitive {
            duration: traj.duration(),
            y_init: vec![y0],
            goal: vec![0.0],
            weights: Weights::from_flat(1, m, w).unwrap(),
        };
        // Columns: response to each unit weight, and the free response from unit offset.
        let mut cols = Vec::with_capacity(m + 1);
        for c in 0..=m {
            let (y0, mut w) = (if c == m { 1.0 } else { 0.0 }, vec![0.0; m]);
            if c < m {
                w[c] = 1.0;
            }
            let d = dmp.decode(&prim1(y0, w), &opts).expect("decode");
            assert_eq!(d.times.len(), k);
            cols.push(d);
        }
        // Least squares with the same settings.
        let prim = dmp
            .encode(&Demo {
                jerk: None,
                ..Demo::from_trajectory(traj)
            })
            .unwrap();
        let dec = dmp.decode(&prim, &opts).unwrap();
        let peak = traj.qdd.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let e = dec
            .qdd
            .iter()
            .zip(&traj.qdd)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        ls.push(100.0 * e / peak);
        let mut lp_prim = prim.clone();
        let mut worst_lp: f64 = 0.0;
        let mut worst_pos: f64 = 0.0;
        for j in 0..6 {
            let goal = traj.q[(k - 1) * 6 + j];
            let e0 = traj.q[j] - goal;
            // Fit the correction z around the least-squares weights: w = w_ls + z / scale.
            let wls = prim.weights.joint(j).to_vec();
            let lin = |f: &dyn Fn(usize) -> f64| -> f64 { (0..m).map(|c| wls[c] * f(c)).sum() };
            // Rows: A x <= b with x = [w (m), t].
            let (mut ii, mut jj, mut vv, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            let mut row = 0;
            // Equalities first (zero cone): position, velocity, acceleration at T.
            for (what, target) in [(0usize, 0.0), (1, 0.0), (2, 0.0)] {
                let get = |c: usize| match what {
                    0 => cols[c].q[k - 1],
                    1 => cols[c].qd[k - 1],
                    _ => cols[c].qdd[k - 1],
                };
                // Row scaled to unit largest coefficient (conditioning).
                let sc = (0..m).fold(0.0f64, |a, c| a.max(get(c).abs())).max(1e-300);
                for c in 0..m {
                    ii.push(row);
                    jj.push(c);
                    vv.push(get(c) / sc);
                }
                b.push((target - e0 * get(m) - lin(&get)) / sc);
                row += 1;
            }
            for n in 0..k {
                let ix = n * 6 + j;
                let ra = traj.qdd[ix] - e0 * cols[m].qdd[n] - lin(&|c| cols[c].qdd[n]);
                let rp = (traj.q[ix] - goal) - e0 * cols[m].q[n] - lin(&|c| cols[c].q[n]);
                for sign in [1.0, -1.0] {
                    // Acceleration rows over the peak, position rows over the tolerance.
                    for c in 0..m {
                        ii.push(row);
                        jj.push(c);
                        vv.push(sign * cols[c].qdd[n] / peak);
                    }
                    ii.push(row);
                    jj.push(m);
                    vv.push(-1.0);
                    b.push(sign * ra / peak);
                    row += 1;
                    for c in 0..m {
                        ii.push(row);
                        jj.push(c);
                        vv.push(sign * cols[c].q[n] / tol);
                    }
                    b.push(1.0 + sign * rp / tol);
                    row += 1;
                }
            }
            // Change of variables for conditioning (the responses are nearly collinear): QR of the
            // weight block of the inequality rows, A_w = Q R, y = R dw.
            let mut dense = nalgebra::DMatrix::<f64>::zeros(row, m + 1);
            for ((r, c), v) in ii.iter().zip(&jj).zip(&vv) {
                dense[(*r, *c)] += v;
            }
            let aw = dense.view((3, 0), (row - 3, m)).clone_owned();
            let qr = aw.qr();
            let rmat = qr.r();
            let rinv = rmat.clone().try_inverse().expect("full rank");
            let qm = qr.q();
            let mut t2 = nalgebra::DMatrix::<f64>::zeros(row, m + 1);
            let eq = dense.view((0, 0), (3, m)) * &rinv;
            t2.view_mut((0, 0), (3, m)).copy_from(&eq);
            t2.view_mut((3, 0), (row - 3, m)).copy_from(&qm);
            for r in 0..row {
                t2[(r, m)] = dense[(r, m)];
            }
            let a = CscMatrix::from(
                &(0..row)
                    .map(|r| (0..=m).map(|c| t2[(r, c)]).collect::<Vec<_>>())
                    .collect::<Vec<_>>(),
            );
            let colscale: Vec<f64> = vec![1.0; m + 1];
            let p = CscMatrix::<f64>::zeros((m + 1, m + 1));
            let mut qv = vec![0.0; m + 1];
            qv[m] = 1.0 / colscale[m];
            let cones = [ZeroConeT(3), NonnegativeConeT(row - 3)];
            let settings = DefaultSettingsBuilder::default()
                .verbose(false)
                .max_iter(500)
                .tol_gap_abs(1e-7)
                .tol_gap_rel(1e-7)
                .tol_feas(1e-7)
                .build()
                .unwrap();
            let mut solver = DefaultSolver::new(&p, &qv, &a, &b, &cones, settings).unwrap();
            solver.solve();
            let sol = &solver.solution;
            if !matches!(
                sol.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            ) {
                unsolved += 1;
                if unsolved < 4 {
                    eprintln!("{:?} iters {} t {}", sol.status, sol.iterations, sol.x[m]);
                }
            }
            worst_lp = worst_lp.max(sol.x[m] / colscale[m]);
            let y = nalgebra::DVector::from_iterator(m, sol.x[..m].iter().copied());
            let dw = &rinv * y;
            let w: Vec<f64> = (0..m).map(|c| wls[c] + dw[c]).collect();
            lp_prim.weights.joint_mut(j).copy_from_slice(&w);
            // Position error of the LP solution.
            for n in 0..k {
                let mut pq = e0 * cols[m].q[n];
                for c in 0..m {
                    pq += w[c] * cols[c].q[n];
                }
                worst_pos = worst_pos.max((pq - (traj.q[n * 6 + j] - goal)).abs());
            }
        }
        lp.push(100.0 * worst_lp);
        // Cross-check by decoding the LP weights with the codec itself.
        let d = dmp.decode(&lp_prim, &opts).unwrap();
        let ea = d
            .qdd
            .iter()
            .zip(&traj.qdd)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        let ep =
            d.q.iter()
                .zip(&traj.q)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        let endq = (0..6)
            .map(|j| (d.q[(k - 1) * 6 + j] - traj.q[(k - 1) * 6 + j]).abs())
            .fold(0.0, f64::max);
        let endv = d.qd[(k - 1) * 6..]
            .iter()
            .fold(0.0f64, |a, x| a.max(x.abs()));
        dec_acc.push(100.0 * ea / peak);
        if let Some(joints) = profiles.get(ti) {
            let fine = DecodeOptions {
                dt: 0.001,
                ..DecodeOptions::default()
            };
            for (pr, out) in [(&lp_prim, &mut dense_lp), (&prim, &mut dense_ls)] {
                let f = dmp.decode(pr, &fine).unwrap();
                let mut e: f64 = 0.0;
                for (i, &t) in f.times.iter().enumerate() {
                    for (j, p) in joints.iter().enumerate() {
                        let ex = if t >= p.duration() { 0.0 } else { p.eval(t)[2] };
                        e = e.max((f.qdd[i * 6 + j] - ex).abs());
                    }
                }
                out.push(100.0 * e / peak);
            }
        }
        dec_pos.push(ep);
        dec_end = dec_end.max(endq);
        dec_endv = dec_endv.max(endv);
        wmax = wmax.max(lp_prim.weights.max_abs());
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let rel = |a: &[f64], b: &[f64]| {
            let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
            norm(&d) / (0.5 * (norm(a) + norm(b)))
        };
        if let Some((pl, ps)) = &prev {
            rough_lp.push(rel(lp_prim.weights.as_flat(), pl));
            rough_ls.push(rel(prim.weights.as_flat(), ps));
        }
        prev = Some((
            lp_prim.weights.as_flat().to_vec(),
            prim.weights.as_flat().to_vec(),
        ));
        lp_pos.push(worst_pos);
    }
    let mx = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    println!(
        "| {} | M {} | pos tol {:.0e} | LP minimax acc % {:.2} ({:.2}) | LP pos {:.1e} ({:.1e}) | LS acc % {:.2} ({:.2}) | n {} | not solved {} | decoded LP: acc % {:.2} ({:.2}) pos {:.1e} ({:.1e}) end {:.0e} rad {:.0e} rad/s max|w| {:.1e} | roughness LP {:.3} LS {:.3} | 1 kHz LP {:.2} ({:.2}) LS {:.2} ({:.2}) |",
        argv.join(" "),
        m,
        tol,
        median(&lp),
        mx(&lp),
        median(&lp_pos),
        mx(&lp_pos),
        median(&ls),
        mx(&ls),
        trajs.len(),
        unsolved,
        median(&dec_acc),
        mx(&dec_acc),
        median(&dec_pos),
        mx(&dec_pos),
        dec_end,
        dec_endv,
        wmax,
        median(&rough_lp),
        median(&rough_ls),
        if dense_lp.is_empty() {
            0.0
        } else {
            median(&dense_lp)
        },
        mx(&dense_lp),
        if dense_ls.is_empty() {
            0.0
        } else {
            median(&dense_ls)
        },
        mx(&dense_ls)
    );
}
