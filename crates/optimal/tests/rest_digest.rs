//! A digest of 50 random rest-to-rest solves (UR5e fixture, default settings, seeded): every
//! duration printed with `{:?}` and one hash over the bits of every returned number. Run with
//! `--ignored --nocapture` before and after a change that must leave rest-to-rest solves bit for
//! bit identical, and compare the two outputs.
//!
//! Recorded for the moving start (`Workspace::solve_state`): the same 50 durations and the digest
//! `0xf3ca5deac6e15d95` before and after (x86_64 Linux). Also identical in every field but the
//! CPU time: the `robustness` example's `OUT_JSON` of 200 IRB 1100 queries (default settings,
//! `200 mixed`) and of 30 with `PRESET=fine`, built from the commit before and after.

use rand::{Rng, SeedableRng};
use tomp_dynamics::Model;
use tomp_optimal::{ModelDynamics, Settings, Workspace};

#[test]
#[ignore = "a digest to compare by hand before and after a change"]
fn rest_to_rest_digest() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/robots/ur5e.urdf");
    let model = Model::from_urdf_file(path).expect("fixture robot");
    let n = model.nv;
    let (lo, hi) = (model.lower.clone(), model.upper.clone());
    let mut robot = ModelDynamics::new(model);
    let settings = Settings::default();
    let mut ws = Workspace::new(n, &settings);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            hash ^= b as u64;
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut durations = Vec::new();
    for _ in 0..50 {
        let draw = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<f64> {
            (0..n)
                .map(|j| {
                    let (a, b) = (lo[j].max(-3.0), hi[j].min(3.0));
                    a + (b - a) * rng.random::<f64>()
                })
                .collect()
        };
        let (q0, q1) = (draw(&mut rng), draw(&mut rng));
        let sol = ws.solve(&mut robot, &q0, &q1, &settings).unwrap();
        let tr = &sol.trajectory;
        eat(tr.duration);
        eat(sol.iterations as f64);
        eat(sol.constraint_violation);
        eat(sol.check.peak_torque_utilization);
        for v in tr.q.iter().chain(&tr.qd).chain(&tr.qdd).chain(&tr.jerk) {
            eat(*v);
        }
        durations.push((tr.duration, sol.status, sol.iterations));
    }
    println!("durations {durations:?}");
    println!("digest {hash:#018x}");
}
