//! Accuracy study of the codec settings on real time-optimal trajectories (a copy of a tomp
//! dataset in a flat binary file) and on the synthetic jerk-limited motions of `roundtrip`.
//!
//! ```text
//! cargo run --release -p tomp-dmp3 --example study -- --real /tmp/real.bin [options]
//! ```
//! The real file: `u64` count, then per trajectory `u64` samples `k`, `f64` duration `T`, and
//! `k x 6` positions, velocities, accelerations (`f64`, little endian, row-major), sampled at
//! 4 ms with the last sample at `T` (the tomp dataset layout).
//! Options: `--m M` `--width h` `--centres beta` `--uniform` `--rowscale peak|abs` `--wp/--wv/--wa x`
//! `--ridge r` `--minimax it` `--phase linear|exp:a` `--free-end` `--nreal n` `--nsyn n`
//! `--label text`.
//!
//! One output line (markdown table row) per run: median (max) over motions of the maximum over
//! joints and samples of the position error and of the acceleration error relative to the
//! motion's peak acceleration, for both sets; the synthetic set also at 1 kHz against the exact
//! motion; where the worst acceleration error sits (fraction of real motions with it in the
//! first / last 10 % of the motion); the end state; weight magnitudes (max, 99th percentile of
//! |w|); and the weight roughness across neighbouring real motions (median of
//! \|w_a - w_b\| / mean(\|w_a\|, \|w_b\|) over consecutive trajectories of the file).

use std::io::Read;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dmp3::profiles::{Profile, sample, time_optimal_like};
use tomp_dmp3::{
    Centres, DecodeOptions, Demo, Dmp, FitMethod, Phase, Primitive, RowScale, Settings, Trajectory,
};

fn read_real(path: &str, limit: usize) -> Vec<Trajectory> {
    let mut buf = Vec::new();
    std::fs::File::open(path)
        .expect("open real trajectories")
        .read_to_end(&mut buf)
        .expect("read");
    let mut pos = 0usize;
    let u64_at = |pos: &mut usize| {
        let v = u64::from_le_bytes(buf[*pos..*pos + 8].try_into().unwrap());
        *pos += 8;
        v
    };
    let n = u64_at(&mut pos) as usize;
    let mut out = Vec::new();
    let f64s = |buf: &[u8], pos: &mut usize, cnt: usize| -> Vec<f64> {
        let v = buf[*pos..*pos + 8 * cnt]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        *pos += 8 * cnt;
        v
    };
    for _ in 0..n {
        let k = u64::from_le_bytes(buf[pos..pos + 8].try_into().unwrap()) as usize;
        pos += 8;
        let t = f64s(&buf, &mut pos, 1)[0];
        let q = f64s(&buf, &mut pos, k * 6);
        let qd = f64s(&buf, &mut pos, k * 6);
        let qdd = f64s(&buf, &mut pos, k * 6);
        let times = (0..k)
            .map(|i| if i + 1 == k { t } else { i as f64 * 0.004 })
            .collect();
        if out.len() < limit {
            out.push(Trajectory {
                dof: 6,
                times,
                q,
                qd,
                qdd,
                jerk: vec![0.0; k * 6],
            });
        }
    }
    out
}

#[derive(Default)]
struct Stat(Vec<f64>);
impl Stat {
    fn push(&mut self, x: f64) {
        self.0.push(x)
    }
    fn q(&self, f: f64) -> f64 {
        let mut v = self.0.clone();
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * f).round() as usize]
    }
    fn med(&self) -> f64 {
        self.q(0.5)
    }
    fn max(&self) -> f64 {
        self.0.iter().copied().fold(0.0, f64::max)
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// Errors of one round trip at the demo samples: (pos, acc / peak, s of the worst acc error,
/// end pos, end vel).
fn roundtrip(dmp: &Dmp, traj: &Trajectory) -> (Primitive, f64, f64, f64, f64, f64) {
    let demo = Demo {
        jerk: None,
        ..Demo::from_trajectory(traj)
    };
    let prim = dmp.encode(&demo).expect("encode");
    let dec = dmp
        .decode(&prim, &DecodeOptions::default())
        .expect("decode");
    assert_eq!(dec.times.len(), traj.times.len());
    let nj = traj.dof;
    let peak = traj.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (mut worst, mut at) = (0.0, 0.0);
    for (i, t) in traj.times.iter().enumerate() {
        let e = max_abs_diff(
            &dec.qdd[i * nj..(i + 1) * nj],
            &traj.qdd[i * nj..(i + 1) * nj],
        );
        if e > worst {
            worst = e;
            at = t / traj.duration();
        }
    }
    let k = dec.len() - 1;
    let endp = (0..nj)
        .map(|j| (dec.q_at(k, j) - prim.goal[j]).abs())
        .fold(0.0, f64::max);
    let endv = dec.qd[k * nj..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let pos = max_abs_diff(&dec.q, &traj.q);
    (prim, pos, 100.0 * worst / peak, at, endp, endv)
}

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut s = Settings::default();
    let (mut real, mut nreal, mut nsyn, mut label) = (String::new(), 200usize, 100usize, None);
    let mut i = 0;
    while i < argv.len() {
        let v = argv.get(i + 1).cloned().unwrap_or_default();
        match argv[i].as_str() {
            "--real" => real = v,
            "--nreal" => nreal = v.parse().unwrap(),
            "--nsyn" => nsyn = v.parse().unwrap(),
            "--label" => label = Some(v),
            "--m" => s.n_basis = v.parse().unwrap(),
            "--width" => s.width = v.parse().unwrap(),
            "--centres" => {
                s.centres = Centres::Clustered {
                    strength: v.parse().unwrap(),
                }
            }
            "--uniform" => {
                s.centres = Centres::Uniform;
                i -= 1;
            }
            "--rowscale" => {
                s.fit.row_scale = if v == "peak" {
                    RowScale::Peak
                } else {
                    RowScale::Absolute
                }
            }
            "--wp" => s.fit.weight_position = v.parse().unwrap(),
            "--wv" => s.fit.weight_velocity = v.parse().unwrap(),
            "--wa" => s.fit.weight_acceleration = v.parse().unwrap(),
            "--ridge" => s.fit.ridge = v.parse().unwrap(),
            "--minimax" => s.fit.minimax_iterations = v.parse().unwrap(),
            "--steps" => s.rk4_steps = v.parse().unwrap(),
            "--method" => {
                s.fit.method = match v.as_str() {
                    "pointwise" => FitMethod::Pointwise,
                    "lwr" => FitMethod::Lwr,
                    _ => FitMethod::Decoder,
                }
            }
            "--phase" => {
                s.phase = if v == "linear" {
                    Phase::Linear
                } else {
                    Phase::Exponential {
                        decay: v.trim_start_matches("exp:").parse().unwrap(),
                    }
                }
            }
            "--free-end" => {
                s.fit.exact_end_state = false;
                i -= 1;
            }
            o => panic!("unknown option {o}"),
        }
        i += 2;
    }
    let dmp = Dmp::new(s).expect("settings");
    let label = label.unwrap_or_else(|| argv.join(" "));

    // Real trajectories.
    let (mut rp, mut ra, mut endp, mut endv, mut wabs) = (
        Stat::default(),
        Stat::default(),
        Stat::default(),
        Stat::default(),
        Stat::default(),
    );
    let (mut rough, mut early, mut late) = (Stat::default(), 0usize, 0usize);
    let trajs = if real.is_empty() {
        Vec::new()
    } else {
        read_real(&real, nreal)
    };
    let cpu0 = cpu_time();
    let mut prev: Option<Vec<f64>> = None;
    for t in &trajs {
        let (prim, p, a, at, ep, ev) = roundtrip(&dmp, t);
        rp.push(p);
        ra.push(a);
        endp.push(ep);
        endv.push(ev);
        if at < 0.1 {
            early += 1;
        } else if at > 0.9 {
            late += 1;
        }
        let w = prim.weights.to_flat();
        for x in &w {
            wabs.push(x.abs());
        }
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if let Some(pw) = &prev {
            let d: Vec<f64> = w.iter().zip(pw).map(|(a, b)| a - b).collect();
            rough.push(norm(&d) / (0.5 * (norm(&w) + norm(pw))));
        }
        prev = Some(w);
    }
    let enc_cpu = (cpu_time() - cpu0) / trajs.len().max(1) as f64;

    // Synthetic motions (the roundtrip example's set, seed 7).
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let syn: Vec<Vec<Profile>> = (0..nsyn)
        .map(|_| {
            let t: f64 = rng.random_range(0.2..0.8);
            time_optimal_like(rng.random(), 6, t, 5000.0).expect("feasible")
        })
        .collect();
    let (mut sp, mut sa, mut sd) = (Stat::default(), Stat::default(), Stat::default());
    for joints in &syn {
        let traj = sample(joints, 0.004);
        let (prim, p, a, ..) = roundtrip(&dmp, &traj);
        sp.push(p);
        sa.push(a);
        let peak = traj.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let fine = dmp
            .decode(
                &prim,
                &DecodeOptions {
                    dt: 0.001,
                    ..DecodeOptions::default()
                },
            )
            .expect("decode");
        let mut e: f64 = 0.0;
        for (i, &t) in fine.times.iter().enumerate() {
            for (j, p) in joints.iter().enumerate() {
                let ex = if t >= p.duration() { 0.0 } else { p.eval(t)[2] };
                e = e.max((fine.qdd[i * 6 + j] - ex).abs());
            }
        }
        sd.push(100.0 * e / peak);
        for x in prim.weights.as_flat() {
            wabs.push(x.abs());
        }
    }
    let n = trajs.len().max(1) as f64;
    println!(
        "| {label} | {:.1e} ({:.1e}) | {:.2} ({:.2}) | {:.0}/{:.0} | {:.0e}/{:.0e} | {:.1e} ({:.1e}) | {:.2} ({:.2}) | {:.2} ({:.2}) | {:.1e} / {:.1e} | {:.3} | {:.0} |",
        if trajs.is_empty() { 0.0 } else { rp.med() },
        rp.max(),
        if trajs.is_empty() { 0.0 } else { ra.med() },
        ra.max(),
        100.0 * early as f64 / n,
        100.0 * late as f64 / n,
        endp.max(),
        endv.max(),
        if syn.is_empty() { 0.0 } else { sp.med() },
        sp.max(),
        if syn.is_empty() { 0.0 } else { sa.med() },
        sa.max(),
        if syn.is_empty() { 0.0 } else { sd.med() },
        sd.max(),
        wabs.max(),
        wabs.q(0.99),
        if rough.0.is_empty() { 0.0 } else { rough.med() },
        enc_cpu * 1e6,
    );
}

/// Process CPU time (s), from /proc/self/stat (utime + stime, clock ticks of 10 ms).
fn cpu_time() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks: f64 = f.get(11).and_then(|x| x.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}
