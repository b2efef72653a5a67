//! Decode speed: 6 joints, 30 basis functions, a 0.5 s motion at 250 Hz (126 samples).
//!
//! `CARGO_TARGET_DIR=/work/targets/dmp3 cargo bench -p tomp-dmp3 --bench decode`
//!
//! Groups: `decode/batch` (`Dmp::decode_into`, buffers reused), `decode/stepwise`
//! (`Decoder::reset` + one `step` per control cycle), the same at other RK4 grid sizes, and a
//! baseline in the same run: a direct RK4 decoder that evaluates the 30 Gaussians with `exp` at
//! every stage (2 sub-steps per output sample), i.e. what the precomputed table saves; plus
//! `encode/decoder_fit_M30` (one trajectory) and `correct_end_state_M30`. Every group runs twice:
//! `decode` in wall time, `decode_cpu` in thread CPU time.

use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use tomp_dmp3::profiles::{Profile, sample};
use tomp_dmp3::{DecodeOptions, Decoder, Demo, Dmp, Primitive, SampleMut, Settings, Trajectory};

fn primitive(dmp: &Dmp) -> Primitive {
    let joints: Vec<Profile> = (0..6)
        .map(|j| {
            let a = 40.0 + 15.0 * j as f64;
            let a = if j % 2 == 0 { a } else { -a };
            Profile::bang_bang(0.1 * j as f64, 0.5, 5000.0, a, 0.4 + 0.03 * j as f64, 0.1).unwrap()
        })
        .collect();
    dmp.encode(&Demo::from_trajectory(&sample(&joints, 0.004)))
        .unwrap()
}

/// Baseline: RK4 at the output rate with `sub` sub-steps, basis by `exp` at every stage.
fn naive_decode(prim: &Primitive, dt: f64, sub: usize, out: &mut Trajectory) {
    let nj = prim.dof();
    let m = prim.weights.n_basis;
    let tf = prim.duration;
    let p: f64 = 11.0;
    let (k0, k1, k2) = (p * p * p, 3.0 * p * p, 3.0 * p);
    let ds = 1.0 / (m as f64 - 1.0);
    let inv2 = 1.0 / (ds * ds);
    let forcing = |s: f64, w: &[f64]| -> f64 {
        if s > 1.0 {
            return 0.0;
        }
        let x = 1.0 - s;
        let (mut num, mut den) = (0.0, 0.0);
        for (i, wi) in w.iter().enumerate() {
            let c = 1.0 - i as f64 * ds;
            let psi = (-(x - c) * (x - c) * inv2).exp();
            num += psi * wi;
            den += psi;
        }
        num / den
    };
    let n = (tf / dt).round() as usize + 1;
    out.q.clear();
    out.qd.clear();
    out.qdd.clear();
    let h = dt / tf / sub as f64;
    for j in 0..nj {
        let w = prim.weights.joint(j);
        let g = prim.goal[j];
        let (mut e, mut v, mut a) = (prim.y_init[j] - g, 0.0, 0.0);
        let jerk = |e: f64, v: f64, a: f64, f: f64| f - k0 * e - k1 * v - k2 * a;
        for k in 0..n {
            out.q.push(g + e);
            out.qd.push(v / tf);
            out.qdd.push(a / (tf * tf));
            for i in 0..sub {
                let s = (k * sub + i) as f64 * h;
                let (f1, f2, f4) = (forcing(s, w), forcing(s + 0.5 * h, w), forcing(s + h, w));
                let j1 = jerk(e, v, a, f1);
                let (e2, v2, a2) = (e + 0.5 * h * v, v + 0.5 * h * a, a + 0.5 * h * j1);
                let j2 = jerk(e2, v2, a2, f2);
                let (e3, v3, a3) = (e + 0.5 * h * v2, v + 0.5 * h * a2, a + 0.5 * h * j2);
                let j3 = jerk(e3, v3, a3, f2);
                let (e4, v4, a4) = (e + h * v3, v + h * a3, a + h * j3);
                let j4 = jerk(e4, v4, a4, f4);
                e += h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
                v += h / 6.0 * (a + 2.0 * a2 + 2.0 * a3 + a4);
                a += h / 6.0 * (j1 + 2.0 * j2 + 2.0 * j3 + j4);
            }
        }
    }
}

/// Thread CPU time (Linux `CLOCK_THREAD_CPUTIME_ID`): on this shared 2-core machine wall time
/// includes the time other processes hold the core; CPU time does not.
struct CpuTime;

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clk: i32, ts: *mut Timespec) -> i32;
}

fn thread_cpu_ns() -> u64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the call only writes into it.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

static WALL: WallTime = WallTime;

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns() - i
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

fn bench<M: Measurement>(c: &mut Criterion<M>, name: &str) {
    let opts = DecodeOptions::default();
    let mut group = c.benchmark_group(name);
    for steps in [128usize, 256, 512] {
        let dmp = Dmp::new(Settings {
            rk4_steps: steps,
            ..Settings::default()
        })
        .unwrap();
        let prim = primitive(&dmp);
        let mut traj = dmp.decode(&prim, &opts).unwrap();
        let samples = traj.len() as u64;
        group.throughput(Throughput::Elements(samples));
        group.bench_function(format!("batch/N{steps}"), |b| {
            b.iter(|| {
                dmp.decode_into(black_box(&prim), &opts, &mut traj).unwrap();
                black_box(traj.q[0])
            })
        });
        let mut dec = Decoder::new(&dmp, &prim, opts.dt, 1.0).unwrap();
        let (mut q, mut qd, mut qdd, mut jk) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
        group.bench_function(format!("stepwise/N{steps}"), |b| {
            b.iter(|| {
                dec.reset();
                for _ in 0..samples {
                    dec.step(SampleMut {
                        q: &mut q,
                        qd: &mut qd,
                        qdd: &mut qdd,
                        jerk: &mut jk,
                    })
                    .unwrap();
                }
                black_box(q[0])
            })
        });
        if steps == 256 {
            group.bench_function("baseline_exp_rk4/sub2", |b| {
                b.iter(|| {
                    naive_decode(black_box(&prim), opts.dt, 2, &mut traj);
                    black_box(traj.q[0])
                })
            });
        }
    }
    // Encoding one 6-joint, 0.5 s trajectory (decoder fit, M = 30, responses shared).
    let dmp = Dmp::new(Settings::default()).unwrap();
    let prim = primitive(&dmp);
    let demo = Demo::from_trajectory(&dmp.decode(&prim, &opts).unwrap());
    group.throughput(Throughput::Elements(1));
    group.bench_function("encode/decoder_fit_M30", |b| {
        b.iter(|| black_box(dmp.encode(black_box(&demo)).unwrap()))
    });
    let mut noisy = prim.clone();
    group.bench_function("correct_end_state_M30", |b| {
        b.iter(|| {
            noisy.weights.data[29] += 1e-3;
            black_box(dmp.correct_end_state(&mut noisy).unwrap())
        })
    });
    group.finish();
}

fn wall(c: &mut Criterion) {
    bench(c, "decode");
}

fn cpu(c: &mut Criterion<CpuTime>) {
    bench(c, "decode_cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(CpuTime);
    targets = cpu
}
criterion_main!(wall_time, cpu_time);
