//! Fit and query a sparse GP of the paper's shape (n = 36,864, d = 13, p = 181, m = 8,500) with
//! fixed hyperparameters, and report fit time, peak memory (VmHWM) and single-query mean latency.
//!
//! ```text
//! cargo run --release -p tomp-sgpr --example paper_scale -- [n] [m] [--direct] [--no-variance] [--save FILE | --load FILE] [--compare FILE]
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use tomp_sgpr::{Formulation, Hyperparameters, Samples, SparseGp, SparseSettings};

fn vm_hwm_mb() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// User + system CPU seconds of this process (from /proc/self/stat, clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (tick(11) + tick(12)) / 100.0
}

/// Process CPU time of all threads (Linux `CLOCK_PROCESS_CPUTIME_ID`), s, nanosecond resolution.
fn process_cpu() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clk: i32, ts: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec; CLOCK_PROCESS_CPUTIME_ID = 2 on Linux.
    let rc = unsafe { clock_gettime(2, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime failed");
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .trim()
        .to_string()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let nums: Vec<usize> = args
        .iter()
        .take_while(|a| !a.starts_with("--"))
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = nums.first().copied().unwrap_or(36_864);
    let m = nums.get(1).copied().unwrap_or(8_500);
    let (d, p) = (13, 181);
    let formulation = if args.iter().any(|a| a == "--direct") {
        Formulation::Direct
    } else {
        Formulation::Whitened
    };
    let keep_variance = !args.iter().any(|a| a == "--no-variance");
    println!(
        "n = {n}, m = {m}, d = {d}, p = {p}, {formulation:?}, keep_variance = {keep_variance}, threads = {}",
        rayon::current_num_threads()
    );

    // Queries shaped like the paper's: q_i, q_f in a joint box, payload from {0, 0.5, .., 4} kg.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = Vec::with_capacity(n * d);
    for _ in 0..n {
        for _ in 0..12 {
            x.push(rng.random_range(-1.0..1.0));
        }
        x.push(0.5 * rng.random_range(0..9) as f64);
    }
    // Smooth outputs: y_j = sum_k sin(w_jk x_k + phi_j) + small noise.
    let w: Vec<f64> = (0..p * d).map(|_| rng.random_range(-0.4..0.4)).collect();
    let phi: Vec<f64> = (0..p)
        .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
        .collect();
    let mut y = vec![0.0; n * p];
    for i in 0..n {
        let xi = &x[i * d..(i + 1) * d];
        for j in 0..p {
            let a: f64 = xi
                .iter()
                .zip(&w[j * d..(j + 1) * d])
                .map(|(a, b)| a * b)
                .sum();
            y[i * p + j] = (a + phi[j]).sin() + 1e-3 * rng.random_range(-1.0..1.0);
        }
    }
    let data = Samples::new(&x, d, &y, p).expect("valid data");
    let hyper = Hyperparameters::isotropic(d, 1.5, 1.0, 1e-3);
    let settings = SparseSettings {
        num_inducing: m,
        formulation,
        keep_variance,
        ..Default::default()
    };
    println!("data built, VmHWM {:.0} MB", vm_hwm_mb());

    let save = args
        .iter()
        .position(|a| a == "--save")
        .map(|i| args[i + 1].clone());
    let load = args
        .iter()
        .position(|a| a == "--load")
        .map(|i| args[i + 1].clone());
    let cfg = bincode::config::standard();
    println!("load average before fit: {}", load_average());
    let (cpu0, t) = (cpu_seconds(), Instant::now());
    let gp: SparseGp = match &load {
        Some(path) => {
            let bytes = std::fs::read(path).expect("read model");
            bincode::serde::decode_from_slice(&bytes, cfg)
                .expect("decode")
                .0
        }
        None => SparseGp::fit(&data, &hyper, &settings).expect("fit"),
    };
    let fit_s = t.elapsed().as_secs_f64();
    let fit_cpu = cpu_seconds() - cpu0;
    println!(
        "fit wall {fit_s:.2} s, process CPU {fit_cpu:.2} s ({} threads), load average after: {}",
        rayon::current_num_threads(),
        load_average()
    );
    if let Some(path) = &save {
        let bytes = bincode::serde::encode_to_vec(&gp, cfg).expect("encode");
        std::fs::write(path, &bytes).expect("write model");
        println!("saved {} MB to {path}", bytes.len() / (1 << 20));
    }
    let tm = gp.timings();
    println!(
        "fit {fit_s:.2} s (select {:.2}, K_mm {:.2}, accumulate K_mn K_nm {:.2}, solve {:.2}, pack {:.2}); jitter used {:e}",
        tm.select,
        tm.kmm,
        tm.accumulate,
        tm.solve,
        tm.pack,
        gp.jitter_used()
    );
    println!("peak memory (VmHWM) after fit: {:.0} MB", vm_hwm_mb());
    if let Some(b) = gp.titsias_bound() {
        println!("Titsias bound / (n p) = {:.4}", b / (n * p) as f64);
    }

    // Training residual on a few points (sanity).
    let mut scratch = gp.scratch();
    let mut out = vec![0.0; p];
    let mut se = 0.0;
    for i in (0..n).step_by(n / 200) {
        gp.predict_mean_into(&x[i * d..(i + 1) * d], &mut scratch, &mut out)
            .unwrap();
        se += out
            .iter()
            .zip(&y[i * p..(i + 1) * p])
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>();
    }
    println!(
        "training RMS error (200 points) {:.2e}",
        (se / (200 * p) as f64).sqrt()
    );

    // Single-query mean latency on fresh queries.
    let q = 2000;
    let qs: Vec<f64> = (0..q * d)
        .map(|i| {
            if i % d == 12 {
                0.5 * rng.random_range(0..9) as f64
            } else {
                rng.random_range(-1.0..1.0)
            }
        })
        .collect();
    for x in qs.chunks(d).take(50) {
        gp.predict_mean_into(x, &mut scratch, &mut out).unwrap();
    }
    let mut times = Vec::with_capacity(q);
    for x in qs.chunks(d) {
        let t = Instant::now();
        gp.predict_mean_into(x, &mut scratch, &mut out).unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(&out);
    }
    let med = median(&mut times);
    let (p10, p90) = (times[times.len() / 10], times[times.len() * 9 / 10]);
    println!(
        "single-query mean: median {med:.4} ms (min {:.4}, p10 {p10:.4}, p90 {p90:.4}) over {q} queries; load average {}",
        times[0],
        load_average()
    );

    // Same queries with single-precision weights: latency and deviation from the f64 mean.
    let mut gp = gp;
    let mut ref64 = vec![0.0; q * p];
    for (x, o) in qs.chunks(d).zip(ref64.chunks_mut(p)) {
        gp.predict_mean_into(x, &mut scratch, o).unwrap();
    }
    gp.set_single_precision_weights(true);
    let mut times32 = Vec::with_capacity(q);
    let mut worst: f64 = 0.0;
    let ystd = tomp_sgpr::Standardizer::fit(&y, p).scale;
    for (x, r) in qs.chunks(d).zip(ref64.chunks(p)) {
        let t = Instant::now();
        gp.predict_mean_into(x, &mut scratch, &mut out).unwrap();
        times32.push(t.elapsed().as_secs_f64() * 1e3);
        for ((a, b), s) in out.iter().zip(r).zip(&ystd) {
            worst = worst.max((a - b).abs() / s);
        }
    }
    let med32 = median(&mut times32);
    println!(
        "single-query mean, f32 weights: median {med32:.4} ms (min {:.4}); max |f32 - f64| / output std {worst:.2e}",
        times32[0]
    );
    gp.set_single_precision_weights(false);

    // All four single-query modes in one interleaved loop (same load for each): wall median
    // and process CPU time per query.
    let modes = [(false, false), (true, false), (false, true), (true, true)];
    let mut wall: Vec<Vec<f64>> = (0..4).map(|_| Vec::with_capacity(q)).collect();
    let mut cpu = [0.0f64; 4];
    let mut worst = [0.0f64; 4];
    for (x, r) in qs.chunks(d).zip(ref64.chunks(p)) {
        for (i, &(single, split)) in modes.iter().enumerate() {
            if gp.single_precision_weights() != single {
                gp.set_single_precision_weights(single);
            }
            gp.set_split_mean(split);
            let (c0, t) = (process_cpu(), Instant::now());
            gp.predict_mean_into(x, &mut scratch, &mut out).unwrap();
            wall[i].push(t.elapsed().as_secs_f64() * 1e3);
            cpu[i] += process_cpu() - c0;
            for ((a, b), s) in out.iter().zip(r).zip(&ystd) {
                worst[i] = worst[i].max((a - b).abs() / s);
            }
        }
    }
    for (i, &(single, split)) in modes.iter().enumerate() {
        let med = median(&mut wall[i]);
        println!(
            "MODE weights {} split {split}: wall median {med:.4} ms (p10 {:.4}, p90 {:.4}), process CPU {:.4} ms per query; max |mean - f64 one-thread mean| / output std {:.2e}",
            if single { "f32" } else { "f64" },
            wall[i][q / 10],
            wall[i][q * 9 / 10],
            cpu[i] * 1e3 / q as f64,
            worst[i]
        );
    }
    gp.set_single_precision_weights(false);
    gp.set_split_mean(false);

    let mut batch = vec![0.0; q * p];
    let t = Instant::now();
    gp.predict_mean_batch(&qs, &mut batch).unwrap();
    println!(
        "batch mean ({q} queries, rayon): {:.4} ms per query",
        t.elapsed().as_secs_f64() * 1e3 / q as f64
    );
    if gp.has_variance() {
        let mut var = vec![0.0; p];
        let mut vt = Vec::new();
        for x in qs.chunks(d).take(50) {
            let t = Instant::now();
            gp.predict_into(x, &mut scratch, &mut out, &mut var)
                .unwrap();
            vt.push(t.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "single-query mean + variance: median {:.2} ms over 50 queries (latent variance {:.3e})",
            median(&mut vt),
            var[0]
        );
    }
    // Optional: compare with another fitted model of the same data (e.g. the other formulation).
    if let Some(i) = args.iter().position(|a| a == "--compare") {
        let bytes = std::fs::read(&args[i + 1]).expect("read model");
        let other: SparseGp = bincode::serde::decode_from_slice(&bytes, cfg)
            .expect("decode")
            .0;
        drop(bytes);
        let ystd = tomp_sgpr::Standardizer::fit(&y, p).scale;
        let (mut o1, mut v1, mut o2, mut v2) =
            (vec![0.0; p], vec![0.0; p], vec![0.0; p], vec![0.0; p]);
        let mut s2 = other.scratch();
        let (mut dm, mut dv, mut rv): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for x in qs
            .chunks(d)
            .take(if gp.has_variance() && other.has_variance() {
                40
            } else {
                0
            })
        {
            gp.predict_into(x, &mut scratch, &mut o1, &mut v1).unwrap();
            other.predict_into(x, &mut s2, &mut o2, &mut v2).unwrap();
            for j in 0..p {
                dm = dm.max((o1[j] - o2[j]).abs() / ystd[j]);
                dv = dv.max((v1[j] - v2[j]).abs() / (ystd[j] * ystd[j]));
                rv = rv.max((v1[j] - v2[j]).abs() / v2[j].abs().max(1e-300));
            }
        }
        println!(
            "vs {} ({:?}) on 40 queries: max |mean diff| / std {dm:.2e}, max |var diff| / std^2 {dv:.2e} (relative {rv:.2e})",
            args[i + 1],
            other.formulation()
        );
    }
    println!("final VmHWM {:.0} MB", vm_hwm_mb());
}
