//! Round trip of jerk-limited, time-optimal-like rest-to-rest motions through the codec:
//! encode each demonstration, decode it, and report errors against the exact motion.
//!
//! ```text
//! cargo run --release -p tomp-dmp3 --example roundtrip                 # the table in the docs
//! cargo run --release -p tomp-dmp3 --example roundtrip -- --method pointwise --m 30
//! ```
//! Options: `--m 10,20,30,50` `--method decoder|pointwise|lwr` `--phase linear|exp:<decay>`
//! `--width h` `--centres beta` `--uniform` `--steps N` `--ridge r` `--wp/--wv/--wa x` `--spatial` `--gate` `--seconds`
//! `--free-end` `--minimax <iterations>` `--rk4-study` `--n <demos>` `--seed s` `--jerk J`
//! `--tmin/--tmax s` `--dt s`.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dmp3::profiles::{Profile, sample, time_optimal_like};
use tomp_dmp3::{Centres, DecodeOptions, Demo, Dmp, FitMethod, Phase, Settings, TimeScale};

struct Args {
    ms: Vec<usize>,
    settings: Settings,
    n: usize,
    seed: u64,
    jerk: f64,
    tmin: f64,
    tmax: f64,
    dt: f64,
    rk4_study: bool,
}

fn parse() -> Args {
    let mut a = Args {
        ms: vec![10, 20, 30, 50],
        settings: Settings::default(),
        n: 100,
        seed: 7,
        jerk: 5000.0,
        tmin: 0.2,
        tmax: 0.8,
        dt: 0.004,
        rk4_study: false,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    let val = |i: usize| -> &str { argv.get(i + 1).map(String::as_str).expect("missing value") };
    while i < argv.len() {
        let s = &mut a.settings;
        match argv[i].as_str() {
            "--m" => {
                a.ms = val(i).split(',').map(|x| x.parse().unwrap()).collect();
                i += 1;
            }
            "--method" => {
                s.fit.method = match val(i) {
                    "decoder" => FitMethod::Decoder,
                    "pointwise" => FitMethod::Pointwise,
                    "lwr" => FitMethod::Lwr,
                    o => panic!("unknown method {o}"),
                };
                i += 1;
            }
            "--phase" => {
                let v = val(i);
                s.phase = if v == "linear" {
                    Phase::Linear
                } else {
                    Phase::Exponential {
                        decay: v.trim_start_matches("exp:").parse().unwrap(),
                    }
                };
                i += 1;
            }
            "--width" => {
                s.width = val(i).parse().unwrap();
                i += 1;
            }
            "--steps" => {
                s.rk4_steps = val(i).parse().unwrap();
                i += 1;
            }
            "--ridge" => {
                s.fit.ridge = val(i).parse().unwrap();
                i += 1;
            }
            "--wp" => {
                s.fit.weight_position = val(i).parse().unwrap();
                i += 1;
            }
            "--wv" => {
                s.fit.weight_velocity = val(i).parse().unwrap();
                i += 1;
            }
            "--wa" => {
                s.fit.weight_acceleration = val(i).parse().unwrap();
                i += 1;
            }
            "--centres" => {
                s.centres = Centres::Clustered {
                    strength: val(i).parse().unwrap(),
                };
                i += 1;
            }
            "--uniform" => s.centres = Centres::Uniform,
            "--spatial" => s.spatial_factor = true,
            "--gate" => s.phase_factor = true,
            "--seconds" => s.time_scale = TimeScale::Seconds,
            "--free-end" => s.fit.exact_end_state = false,
            "--rk4-study" => a.rk4_study = true,
            "--minimax" => {
                s.fit.minimax_iterations = val(i).parse().unwrap();
                i += 1;
            }
            "--n" => {
                a.n = val(i).parse().unwrap();
                i += 1;
            }
            "--seed" => {
                a.seed = val(i).parse().unwrap();
                i += 1;
            }
            "--jerk" => {
                a.jerk = val(i).parse().unwrap();
                i += 1;
            }
            "--tmin" => {
                a.tmin = val(i).parse().unwrap();
                i += 1;
            }
            "--tmax" => {
                a.tmax = val(i).parse().unwrap();
                i += 1;
            }
            "--dt" => {
                a.dt = val(i).parse().unwrap();
                i += 1;
            }
            o => panic!("unknown option {o}"),
        }
        i += 1;
    }
    a
}

/// Six-joint motions from [`time_optimal_like`], durations uniform in [tmin, tmax).
fn demos(a: &Args) -> Vec<Vec<Profile>> {
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    (0..a.n)
        .map(|_| {
            let t: f64 = rng.random_range(a.tmin..a.tmax);
            time_optimal_like(rng.random(), 6, t, a.jerk).expect("feasible motion")
        })
        .collect()
}

#[derive(Default, Clone)]
struct Stat {
    v: Vec<f64>,
}
impl Stat {
    fn push(&mut self, x: f64) {
        self.v.push(x)
    }
    fn median(&self) -> f64 {
        let mut v = self.v.clone();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
    fn max(&self) -> f64 {
        self.v.iter().copied().fold(0.0, f64::max)
    }
}

/// Integration accuracy: fixed weights (fitted with the settings), decoded with N RK4 steps
/// against N = 8192, at 1 kHz.
fn rk4_study(a: &Args, demos: &[Vec<Profile>]) {
    let fitter = Dmp::new(a.settings).expect("settings");
    let fine = Dmp::new(Settings {
        rk4_steps: 8192,
        ..a.settings
    })
    .expect("settings");
    let opts = DecodeOptions {
        dt: 0.001,
        ..DecodeOptions::default()
    };
    println!("| RK4 steps N | max pos err (rad) | max vel err (rad/s) | max acc err / peak (%) |");
    println!("| --- | --- | --- | --- |");
    for n in [32usize, 64, 128, 256, 512, 1024] {
        let dmp = Dmp::new(Settings {
            rk4_steps: n.max(a.settings.n_basis),
            ..a.settings
        })
        .expect("settings");
        let (mut pos, mut vel, mut acc) = (Stat::default(), Stat::default(), Stat::default());
        for joints in demos {
            let prim = fitter
                .encode(&Demo::from_trajectory(&sample(joints, a.dt)))
                .expect("encode");
            let r = fine.decode(&prim, &opts).expect("decode");
            let d = dmp.decode(&prim, &opts).expect("decode");
            let err = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
            };
            let peak = r.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            pos.push(err(&d.q, &r.q));
            vel.push(err(&d.qd, &r.qd));
            acc.push(100.0 * err(&d.qdd, &r.qdd) / peak);
        }
        println!(
            "| {n} | {:.1e} ({:.1e}) | {:.1e} ({:.1e}) | {:.1e} ({:.1e}) |",
            pos.median(),
            pos.max(),
            vel.median(),
            vel.max(),
            acc.median(),
            acc.max()
        );
    }
}

fn main() {
    let a = parse();
    let demos = demos(&a);
    if a.rk4_study {
        rk4_study(&a, &demos);
        return;
    }
    println!(
        "{} demos, 6 joints, T in [{}, {}] s, jerk bound {} rad/s^3, dt {} s; settings: {:?}",
        demos.len(),
        a.tmin,
        a.tmax,
        a.jerk,
        a.dt,
        a.settings
    );
    println!(
        "| M | max pos err (rad) | max vel err (rad/s) | max acc err / peak (%) | acc err / peak, 1 kHz (%) | end pos err (rad) | end vel (rad/s) | max abs w | encode (us) |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for &m in &a.ms {
        let settings = Settings {
            n_basis: m,
            rk4_steps: a.settings.rk4_steps.max(m),
            ..a.settings
        };
        let dmp = Dmp::new(settings).expect("settings");
        let (mut pos, mut vel, mut acc, mut acc_dense, mut endp, mut endv, mut wmax, mut enc) = (
            Stat::default(),
            Stat::default(),
            Stat::default(),
            Stat::default(),
            Stat::default(),
            Stat::default(),
            Stat::default(),
            Stat::default(),
        );
        for joints in &demos {
            let traj = sample(joints, a.dt);
            let demo = Demo::from_trajectory(&traj);
            let t0 = Instant::now();
            let prim = dmp.encode(&demo).expect("encode");
            enc.push(t0.elapsed().as_secs_f64() * 1e6);
            wmax.push(prim.weights.max_abs());
            let dec = dmp
                .decode(
                    &prim,
                    &DecodeOptions {
                        dt: a.dt,
                        ..DecodeOptions::default()
                    },
                )
                .expect("decode");
            assert_eq!(dec.times.len(), traj.times.len());
            let peak = traj.qdd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let err = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
            };
            pos.push(err(&dec.q, &traj.q));
            vel.push(err(&dec.qd, &traj.qd));
            acc.push(100.0 * err(&dec.qdd, &traj.qdd) / peak);
            let k = dec.times.len() - 1;
            let nj = 6;
            endp.push(err(&dec.q[k * nj..], &traj.q[k * nj..]));
            endv.push(dec.qd[k * nj..].iter().fold(0.0f64, |m, x| m.max(x.abs())));
            // Between the samples the fit never saw: decode at 1 kHz, compare to the exact motion.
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
                    e = e.max((fine.qdd[i * nj + j] - ex).abs());
                }
            }
            acc_dense.push(100.0 * e / peak);
        }
        println!(
            "| {m} | {:.2e} ({:.2e}) | {:.2e} ({:.2e}) | {:.2} ({:.2}) | {:.2} ({:.2}) | {:.1e} ({:.1e}) | {:.1e} ({:.1e}) | {:.2e} | {:.0} |",
            pos.median(),
            pos.max(),
            vel.median(),
            vel.max(),
            acc.median(),
            acc.max(),
            acc_dense.median(),
            acc_dense.max(),
            endp.median(),
            endp.max(),
            endv.median(),
            endv.max(),
            wmax.max(),
            enc.median(),
        );
    }
    println!("(median over demos, max in brackets; errors are maxima over joints and samples)");
}
