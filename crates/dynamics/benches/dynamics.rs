//! Criterion benchmarks of the dynamics algorithms on the two fixture robots.
//!
//! Groups `rnea`, `crba`, `aba`, `rnea_derivatives`, `fk` with function ids `irb1100` and `ur5e`
//! (payload, Smooth friction and armature switched on). Baselines measured in the same run:
//! `rnea_derivatives/<robot>_finite_diff` (central differences, `4 nv` RNEA calls plus one CRBA) and
//! `payload/<robot>` (cost of `Model::set_payload`).
//! Falls back to the reference URDFs in `../shared/refs/urdf/` until the fixtures exist.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use tomp_dynamics::*;

fn find(fixture: &str, reference: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let f = root.join("../../fixtures/robots").join(fixture);
    if f.is_file() {
        return f;
    }
    let r = root.join("../../../shared/refs/urdf").join(reference);
    eprintln!("fixture {} missing, using {}", f.display(), r.display());
    r
}

fn robots() -> Vec<(&'static str, Model)> {
    let mut out = Vec::new();
    for (id, fixture, reference) in [
        ("irb1100", "irb1100_4_058.urdf", "IRB1100_4kg_580_STD.urdf"),
        ("ur5e", "ur5e.urdf", "ur5e.urdf"),
    ] {
        let mut m = Model::from_urdf_file(find(fixture, reference)).expect("load robot");
        m.set_payload(&Payload {
            mass: 2.0,
            com: Vector3::new(0.0, 0.02, 0.05),
            inertia: Matrix3::identity() * 1e-3,
        })
        .unwrap();
        for j in 0..m.nv {
            if m.viscous[j] == 0.0 {
                m.viscous[j] = 0.5;
            }
            if m.coulomb[j] == 0.0 {
                m.coulomb[j] = 1.0;
            }
            if m.armature[j] == 0.0 {
                m.set_armature(j, 0.05).unwrap();
            }
        }
        m.set_friction(Friction::Smooth {
            velocity_scale: 0.01,
        })
        .unwrap();
        out.push((id, m));
    }
    out
}

fn state(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
    let qd = (0..n).map(|i| 0.5 - 0.2 * i as f64).collect();
    let qdd = (0..n).map(|i| 1.0 + 0.3 * i as f64).collect();
    (q, qd, qdd)
}

fn fd_derivatives(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) {
    let n = model.nv;
    let h = 1e-6;
    let mut x = q.to_vec();
    let mut y = qd.to_vec();
    for k in 0..n {
        x[k] = q[k] + h;
        let tp = rnea(model, data, &x, qd, qdd)[0];
        x[k] = q[k] - h;
        let tm = rnea(model, data, &x, qd, qdd)[0];
        x[k] = q[k];
        y[k] = qd[k] + h;
        let sp = rnea(model, data, q, &y, qdd)[0];
        y[k] = qd[k] - h;
        let sm = rnea(model, data, q, &y, qdd)[0];
        y[k] = qd[k];
        out[k] = (tp - tm + sp - sm) / (2.0 * h);
    }
    out[0] += crba(model, data, q)[(0, 0)];
}

fn benches(c: &mut Criterion) {
    let robots = robots();
    let mut g = c.benchmark_group("rnea");
    for (id, m) in &robots {
        let mut d = Data::new(m);
        let (q, qd, qdd) = state(m.nv);
        g.bench_function(*id, |b| {
            b.iter(|| rnea(m, &mut d, black_box(&q), black_box(&qd), black_box(&qdd))[0])
        });
    }
    g.finish();
    // Four states per call (`rnea4`) against four scalar calls on the same states.
    let mut g = c.benchmark_group("rnea_x4");
    for (id, m) in &robots {
        let mut d = Data::new(m);
        let n = m.nv;
        let (q, qd, qdd) = state(n);
        let four = |v: &[f64]| -> Vec<f64> {
            (0..LANES)
                .flat_map(|l| v.iter().map(move |x| x + 0.1 * l as f64))
                .collect()
        };
        let (q4, qd4, qdd4) = (four(&q), four(&qd), four(&qdd));
        let mut tau = vec![0.0; LANES * n];
        g.bench_function(format!("{id}_rnea4"), |b| {
            b.iter(|| {
                rnea4(
                    m,
                    &mut d,
                    black_box(&q4),
                    black_box(&qd4),
                    black_box(&qdd4),
                    &mut tau,
                );
                tau[0]
            })
        });
        g.bench_function(format!("{id}_scalar"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for l in 0..LANES {
                    let r = l * n..(l + 1) * n;
                    acc += rnea(
                        m,
                        &mut d,
                        black_box(&q4[r.clone()]),
                        &qd4[r.clone()],
                        &qdd4[r],
                    )[0];
                }
                acc
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("crba");
    for (id, m) in &robots {
        let mut d = Data::new(m);
        let (q, _, _) = state(m.nv);
        g.bench_function(*id, |b| b.iter(|| crba(m, &mut d, black_box(&q))[(0, 0)]));
    }
    g.finish();
    let mut g = c.benchmark_group("aba");
    for (id, m) in &robots {
        let mut d = Data::new(m);
        let (q, qd, qdd) = state(m.nv);
        g.bench_function(*id, |b| {
            b.iter(|| aba(m, &mut d, black_box(&q), black_box(&qd), black_box(&qdd))[0])
        });
    }
    g.finish();
    let mut g = c.benchmark_group("rnea_derivatives");
    for (id, m) in &robots {
        let mut d = Data::new(m);
        let (q, qd, qdd) = state(m.nv);
        g.bench_function(*id, |b| {
            b.iter(|| {
                compute_rnea_derivatives(m, &mut d, black_box(&q), black_box(&qd), black_box(&qdd));
                d.dtau_dq[(0, 0)]
            })
        });
        let mut out = vec![0.0; m.nv];
        g.bench_function(format!("{id}_finite_diff"), |b| {
            b.iter(|| {
                fd_derivatives(
                    m,
                    &mut d,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &mut out,
                );
                out[0]
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("fk");
    for (id, m) in &robots {
        let mut d = Data::new(m);
        let (q, _, _) = state(m.nv);
        g.bench_function(*id, |b| b.iter(|| tool_pose(m, &mut d, black_box(&q))));
    }
    g.finish();
    let mut g = c.benchmark_group("payload");
    for (id, m) in &robots {
        let mut m = m.clone();
        let p = Payload::point_mass(3.0, Vector3::new(0.0, 0.0, 0.1));
        g.bench_function(*id, |b| b.iter(|| m.set_payload(black_box(&p)).unwrap()));
    }
    g.finish();
}

criterion_group! {
    name = dynamics;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(dynamics);
