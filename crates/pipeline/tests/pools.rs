//! Pools of the paper scenarios on the IRB 1100 fixture: sizes, IK round trip, one configuration,
//! rejection reporting, JSON round trip and selection on the real pools.

use std::path::PathBuf;
use tomp_active::{
    Method, PoolFile, PoseSolver, RegionPool, RejectReason, build_pools, build_region_pool,
    select_pools,
};
use tomp_dynamics::Model;
use tomp_dynamics::ik::OpwParameters;
use tomp_pipeline::scenario::Scenario;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load(name: &str) -> (Scenario, Model, String) {
    let path = root().join("fixtures/scenarios").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = Scenario::from_toml_str(&text).unwrap();
    let urdf = path.parent().unwrap().join(&sc.robot.urdf);
    let model = Model::from_urdf_file(&urdf).unwrap();
    (sc, model, urdf.display().to_string())
}

fn check_pool(pools: &PoolFile, model: &Model, expect: usize) {
    let params = OpwParameters::from_model(model).unwrap();
    let config = pools.robot.configuration.to_ik();
    for r in &pools.regions {
        println!(
            "{}: {} of {} poses accepted, {} rejected, max FK error {:.2e} m, joint spans (deg) {:?}",
            r.name,
            r.q.len(),
            r.tried,
            r.rejected.len(),
            r.max_position_error,
            r.joint_span.map(|x| (x.to_degrees() * 10.0).round() / 10.0)
        );
        assert_eq!(r.q.len(), expect, "{}", r.name);
        assert!(r.rejected.is_empty(), "{}: {:?}", r.name, &r.rejected[..1]);
        assert!(r.max_position_error < 1e-9);
        for (q, p) in r.q.iter().zip(&r.poses) {
            // One configuration for the whole pool, within limits, and the pose reproduced by the
            // model's own forward kinematics (not only the OPW closed form).
            assert_eq!(params.configuration(q), config);
            assert!(params.within_limits(q));
            let mut data = tomp_dynamics::Data::new(model);
            let fk = tomp_dynamics::tool_pose(model, &mut data, q);
            let target = p.isometry();
            assert!((fk.translation.vector - target.translation.vector).norm() < 1e-9);
            assert!(fk.rotation.angle_to(&target.rotation) < 1e-9);
        }
        // Distinct joint vectors (distinct poses map to distinct configurations).
        for i in 0..r.q.len().min(200) {
            for j in 0..i {
                let d: f64 = (0..6).map(|k| (r.q[i][k] - r.q[j][k]).abs()).sum();
                assert!(d > 1e-6, "{}: pool entries {i} and {j} coincide", r.name);
            }
        }
    }
}

#[test]
fn fixed_scenario_gives_64_poses_per_box() {
    let (sc, model, label) = load("fixed.toml");
    let pools = build_pools(&sc, &model, &label).unwrap();
    assert_eq!(pools.regions.len(), 2);
    check_pool(&pools, &model, 64);
    // Tool z vertical: every pose has the base orientation.
    assert!(pools.regions[0].poses.iter().all(|p| p.orientation == 0));
}

#[test]
fn variable_scenario_gives_1225_poses_per_box() {
    let (sc, model, label) = load("variable.toml");
    let pools = build_pools(&sc, &model, &label).unwrap();
    check_pool(&pools, &model, 1225);
    // Tilts: the tool z axis leans 10 deg from the vertical for orientations 1..4.
    for p in &pools.regions[1].poses[..10] {
        let z = p.isometry().rotation * nalgebra::Vector3::z();
        let tilt = (-z.z).acos().to_degrees();
        let expect = if p.orientation == 0 { 0.0 } else { 10.0 };
        assert!((tilt - expect).abs() < 1e-9, "{tilt} vs {expect}");
    }
}

#[test]
fn demo_scenario_and_json_round_trip_and_selection() {
    let (sc, model, label) = load("demo.toml");
    let pools = build_pools(&sc, &model, &label).unwrap();
    check_pool(&pools, &model, 27);
    let text = pools.to_json().unwrap();
    let back = PoolFile::from_json(&text).unwrap();
    assert_eq!(back, pools);
    let chosen = select_pools(&back, Method::Mi, 10, 0).unwrap();
    assert_eq!(chosen.regions.len(), 2);
    assert_eq!(
        tomp_active::ChosenFile::from_json(&chosen.to_json().unwrap()).unwrap(),
        chosen
    );
    for r in &chosen.regions {
        assert_eq!(r.indices.len(), 10);
        assert!(r.scores.iter().all(|s| s.is_finite() && *s > 0.0));
    }
    // Recomputing from the record alone gives the same picks.
    let settings = chosen.kernel.to_settings();
    let again = tomp_active::select_mi(&pools.regions[0].q, &settings, 10).unwrap();
    assert_eq!(again.indices, chosen.regions[0].indices);
    assert!(select_pools(&back, Method::Entropy, 28, 0).is_err());
}

#[test]
fn unreachable_and_out_of_limit_poses_are_reported() {
    let (sc, model, _) = load("fixed.toml");
    let params = OpwParameters::from_model(&model).unwrap();
    // A box that reaches from inside the workspace (x 0.3) to far outside it (x 0.9).
    let mut far = sc.regions[0].clone();
    far.centre = Some([0.6, 0.0, 0.2]);
    far.size = [0.6, 0.0, 0.0];
    far.grid = [7, 1, 1];
    let mut solver = PoseSolver::new(&sc, &model).unwrap();
    let pool: RegionPool = build_region_pool(&far, &mut solver, None).unwrap();
    let unreachable = pool
        .rejected
        .iter()
        .filter(|r| r.reason == RejectReason::Unreachable)
        .count();
    println!(
        "far box: {} accepted, {} unreachable",
        pool.q.len(),
        unreachable
    );
    assert!(unreachable >= 3 && !pool.q.is_empty());
    assert_eq!(pool.q.len() + pool.rejected.len(), 7);
    // Forearm horizontal in front, tool pointing back at the robot (tool z = -x): the wrist would
    // have to bend 180 deg, beyond axis 5's +120 deg. Reachable, but out of limits on joint 5.
    let mut back = sc.regions[0].clone();
    back.centre = Some([0.35 - 0.064, 0.0, 0.617]);
    back.size = [0.0, 0.0, 0.0];
    back.grid = [1, 1, 1];
    back.orientation.rpy_deg = [0.0, -90.0, 0.0];
    back.orientation.tilt_x_deg.clear();
    back.orientation.tilt_y_deg.clear();
    let pool: RegionPool = build_region_pool(&back, &mut solver, None).unwrap();
    println!("tool-back pose: {:?}", pool.rejected);
    assert!(pool.q.is_empty());
    match &pool.rejected[0].reason {
        RejectReason::OutOfLimits { joints, q } => {
            assert!(joints.contains(&4), "{joints:?}");
            for &j in joints {
                assert!(q[j] < params.lower[j] || q[j] > params.upper[j]);
            }
        }
        other => panic!("expected out of limits, got {other:?}"),
    }
}

#[test]
fn selection_on_the_paper_pools() {
    // Share of chosen poses on the faces of the box grid, MI vs entropy, on the real joint-space pools
    // (printed with --nocapture; the crate docs record the numbers).
    for (file, count) in [("fixed.toml", 31), ("variable.toml", 70)] {
        let (sc, model, label) = load(file);
        let pools = build_pools(&sc, &model, &label).unwrap();
        let grid = sc.regions[0].grid;
        let pool = &pools.regions[0];
        let on_face = |idx: &[usize]| {
            idx.iter()
                .filter(|&&i| {
                    let g = pool.poses[i].grid;
                    (0..3).any(|k| g[k] == 0 || g[k] == grid[k] - 1)
                })
                .count() as f64
                / idx.len() as f64
        };
        let all: Vec<usize> = (0..pool.q.len()).collect();
        let mut shares = Vec::new();
        for method in [Method::Mi, Method::Entropy, Method::Random] {
            let chosen = select_pools(&pools, method, count, 1).unwrap();
            let r = &chosen.regions[0];
            assert!(r.scores.iter().all(|s| s.is_finite() && *s > 0.0));
            shares.push(on_face(&r.indices));
        }
        println!(
            "{file}: s = {count}: share on the box faces: MI {:.1}%, entropy {:.1}%, random {:.1}% (pool {:.1}%)",
            100.0 * shares[0],
            100.0 * shares[1],
            100.0 * shares[2],
            100.0 * on_face(&all)
        );
        assert!(
            shares[0] < shares[1],
            "{file}: MI {} entropy {}",
            shares[0],
            shares[1]
        );
    }
}

#[test]
fn fast_mi_equals_naive_on_real_joint_space_pools() {
    // The demo pool (27 joint vectors) in full, and 60 evenly strided members of the 4.2 pool.
    let (sc, model, label) = load("demo.toml");
    let pools = build_pools(&sc, &model, &label).unwrap();
    let s = pools.selection.to_settings();
    let q = &pools.regions[0].q;
    let fast = tomp_active::select_mi(q, &s, q.len()).unwrap();
    let naive = tomp_active::select_mi_naive(q, &s, q.len()).unwrap();
    assert_eq!(fast.indices, naive.indices);
    let (sc, model, label) = load("variable.toml");
    let pools = build_pools(&sc, &model, &label).unwrap();
    let sub: Vec<[f64; 6]> = pools.regions[1]
        .q
        .iter()
        .step_by(20)
        .take(60)
        .copied()
        .collect();
    assert_eq!(sub.len(), 60);
    let fast = tomp_active::select_mi(&sub, &s, 30).unwrap();
    let naive = tomp_active::select_mi_naive(&sub, &s, 30).unwrap();
    assert_eq!(fast.indices, naive.indices);
    for (a, b) in fast.scores.iter().zip(&naive.scores) {
        assert!(((a - b) / b).abs() < 1e-6, "{a} vs {b}");
    }
}

#[test]
fn fast_mi_scores_on_the_full_4_2_pool_match_direct_conditioning() {
    // At |U| = 1225 the naive loop is out of reach, but each reported pick can be checked directly:
    // numerator = latent variance given the earlier picks, denominator = latent variance given every
    // other unchosen candidate, both from a fresh nalgebra Cholesky factorisation.
    use nalgebra::{DMatrix, DVector};
    let (sc, model, label) = load("variable.toml");
    let pools = build_pools(&sc, &model, &label).unwrap();
    let s = pools.selection.to_settings();
    let q = &pools.regions[0].q;
    let sel = tomp_active::select_mi(q, &s, 70).unwrap();
    let k = |i: usize, j: usize| s.kernel.eval(&q[i], &q[j]);
    let latent_given = |a: usize, set: &[usize]| -> f64 {
        let m = set.len();
        if m == 0 {
            return k(a, a);
        }
        let km = DMatrix::from_fn(m, m, |r, c| {
            k(set[r], set[c]) + if r == c { s.noise_variance } else { 0.0 }
        });
        let kv = DVector::from_fn(m, |r, _| k(set[r], a));
        k(a, a) - kv.dot(&km.cholesky().unwrap().solve(&kv))
    };
    for t in [0usize, 1, 35, 69] {
        let a = sel.indices[t];
        let chosen = &sel.indices[..t];
        let rest: Vec<usize> = (0..q.len())
            .filter(|i| *i != a && !chosen.contains(i))
            .collect();
        let num = latent_given(a, chosen);
        let den = latent_given(a, &rest);
        let ratio = num / den;
        println!(
            "pick {t}: index {a}, score {:.6e}, direct {ratio:.6e}",
            sel.scores[t]
        );
        assert!((sel.variances[t] - num).abs() < 1e-9, "pick {t}: numerator");
        assert!(
            ((sel.scores[t] - ratio) / ratio).abs() < 1e-5,
            "pick {t}: {} vs {ratio}",
            sel.scores[t]
        );
    }
}
