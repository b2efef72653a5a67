//! Inverse kinematics against the model's own forward kinematics (an independent implementation):
//! OPW on the IRB 1100 fixture and a synthetic ortho-parallel arm, DLS on UR5e, Panda and iiwa chains.

use std::f64::consts::PI;
use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dynamics::ik::{
    Configuration, DlsSettings, DlsStatus, DlsWorkspace, Elbow, IkError, OpwParameters, Shoulder,
    Wrist, ik_dls, ik_dls_in_place, opw_inverse, opw_inverse_with,
};
use tomp_dynamics::{ChainSpec, Data, Model, tool_pose};
use tomp_test_support::{CountingAllocator, thread_allocations as allocations};

/// Counts heap allocations made by the current thread, to show the hot paths allocate nothing.
#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/robots")
        .join(name);
    Model::from_urdf_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A reference URDF from ../shared/refs/urdf, or None (with a notice) when the folder is absent.
fn reference(name: &str, tip: &str) -> Option<Model> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/refs/urdf")
        .join(name);
    if !path.exists() {
        eprintln!("skipping {name}: {} not found", path.display());
        return None;
    }
    let xml = std::fs::read_to_string(&path).unwrap();
    let spec = ChainSpec {
        base: None,
        tip: Some(tip.into()),
    };
    Some(Model::from_urdf_str_with(&xml, &spec).unwrap_or_else(|e| panic!("{name}: {e}")))
}

fn errors(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

fn random_q(rng: &mut ChaCha8Rng, model: &Model) -> Vec<f64> {
    random_q_inside(rng, model, 0.0)
}

/// Uniform joint positions at least `margin` inside the limits (and within ±2π).
fn random_q_inside(rng: &mut ChaCha8Rng, model: &Model, margin: f64) -> Vec<f64> {
    (0..model.nv)
        .map(|j| {
            let lo = model.lower[j].max(-2.0 * PI) + margin;
            let hi = model.upper[j].min(2.0 * PI) - margin;
            rng.random_range(lo..hi)
        })
        .collect()
}

fn q6(q: &[f64]) -> [f64; 6] {
    q.try_into().unwrap()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    ((a - b + PI).rem_euclid(2.0 * PI) - PI).abs()
}

#[test]
fn irb1100_parameters_from_model_match_published_figures() {
    let model = fixture("irb1100_4_058.urdf");
    let p = OpwParameters::from_model(&model).unwrap();
    let published = [0.0, -0.010, 0.0, 0.327, 0.280, 0.300, 0.064];
    let got = [p.a1, p.a2, p.b, p.c1, p.c2, p.c3, p.c4];
    for (g, e) in got.iter().zip(published) {
        assert!((g - e).abs() < 1e-12, "{got:?} vs {published:?}");
    }
    assert_eq!(p.signs, [1.0; 6]);
    let offsets = [0.0, 0.0, -PI / 2.0, 0.0, 0.0, 0.0];
    for (g, e) in p.offsets.iter().zip(offsets) {
        assert!((g - e).abs() < 1e-12, "{:?}", p.offsets);
    }
    assert!(p.base_yaw.abs() < 1e-12);
    assert!(p.tool_rotation.angle() < 1e-12);
    // the hand-written parameters give the same forward kinematics as the model
    let explicit =
        OpwParameters::new(0.0, -0.010, 0.0, 0.327, 0.280, 0.300, 0.064).with_offsets(offsets);
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let q = random_q(&mut rng, &model);
        let (ep, er) = errors(
            &explicit.forward(&q6(&q)),
            &tool_pose(&model, &mut data, &q),
        );
        assert!(ep < 1e-12 && er < 1e-12, "{ep} {er}");
    }
}

#[test]
fn irb1100_every_solution_reproduces_the_pose() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut worst_p, mut worst_r, mut in_limits) = (0.0f64, 0.0f64, 0usize);
    for _ in 0..500 {
        let q = random_q(&mut rng, &model);
        let pose = tool_pose(&model, &mut data, &q);
        let sols = opw_inverse(&params, &pose).unwrap();
        // a1 = b = 0: every branch reaches every reachable pose
        assert_eq!(sols.len(), 8, "q = {q:?}");
        let mut seen = [false; 8];
        for s in &sols {
            assert!(
                !seen[s.config.index()],
                "configuration {:?} twice",
                s.config
            );
            seen[s.config.index()] = true;
            assert!(s.q.iter().all(|x| x.is_finite()));
            let (ep, er) = errors(&tool_pose(&model, &mut data, &s.q), &pose);
            worst_p = worst_p.max(ep);
            worst_r = worst_r.max(er);
            // the flags of each solution are the flags of its branch
            assert_eq!(params.configuration(&s.q), s.config);
            let inside = (0..6).all(|j| s.q[j] >= model.lower[j] && s.q[j] <= model.upper[j]);
            assert_eq!(inside, s.within_limits);
            in_limits += inside as usize;
        }
    }
    assert!(
        worst_p < 1e-9 && worst_r < 1e-9,
        "position {worst_p:e} m, orientation {worst_r:e} rad"
    );
    // the random q themselves are within limits, so each pose has at least one solution inside
    assert!(in_limits >= 500, "{in_limits}");
    eprintln!(
        "IRB1100: worst FK(IK) error {worst_p:e} m, {worst_r:e} rad; {in_limits}/4000 solutions within limits"
    );
}

#[test]
fn irb1100_own_configuration_returns_the_joint_vector() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..500 {
        let q = random_q(&mut rng, &model);
        let pose = tool_pose(&model, &mut data, &q);
        let config = params.configuration(&q6(&q));
        let s = opw_inverse_with(&params, &pose, config)
            .unwrap()
            .expect("own branch must reach the pose");
        for (j, qj) in q.iter().enumerate() {
            assert!(
                angle_diff(s.q[j], *qj) < 1e-8,
                "joint {j}: {} vs {} ({config:?})",
                s.q[j],
                q[j]
            );
        }
        // the 2π representation nearest to q itself is q (A6 spans ±400°, A1 and A4 ±230°)
        let back = params.closest_equivalent(&s.q, &q6(&q)).unwrap();
        for j in 0..6 {
            assert!((back[j] - q[j]).abs() < 1e-8);
        }
        // any other configuration gives a different joint vector
        for other in Configuration::ALL.iter().filter(|c| **c != config) {
            let o = opw_inverse_with(&params, &pose, *other).unwrap().unwrap();
            let d = (0..6).map(|j| angle_diff(o.q[j], q[j])).fold(0.0, f64::max);
            assert!(d > 1e-6, "{other:?} repeats {config:?}");
        }
    }
}

#[test]
fn zero_pose_is_front_up_noflip() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let c = params.configuration(&[0.0, 0.0, 0.0, 0.0, 0.3, 0.0]);
    assert_eq!(
        c,
        Configuration {
            shoulder: Shoulder::Front,
            elbow: Elbow::Up,
            wrist: Wrist::NoFlip
        }
    );
    assert_eq!(c.index(), 0);
    let c = params.configuration(&[0.0, 0.0, 0.0, 0.0, -0.3, 0.0]);
    assert_eq!(c.wrist, Wrist::Flip);
}

#[test]
fn wrist_and_shoulder_singularities_give_finite_exact_solutions() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    // wrist singular: q5 = 0 (axes 4 and 6 aligned)
    for q in [
        [0.3, 0.2, -0.4, 0.7, 0.0, -0.5],
        [0.0; 6],
        [1.0, -0.5, 0.3, 0.0, 0.0, 2.0],
    ] {
        let pose = tool_pose(&model, &mut data, &q);
        let sols = opw_inverse(&params, &pose).unwrap();
        assert_eq!(sols.len(), 8);
        for s in &sols {
            assert!(s.q.iter().all(|x| x.is_finite()), "{:?}", s.q);
            let (ep, er) = errors(&tool_pose(&model, &mut data, &s.q), &pose);
            assert!(ep < 1e-9 && er < 1e-9, "{ep} {er}");
        }
        // at the exact singularity the split between axes 4 and 6 is fixed by q4 = 0
        let noflip = sols.get(params.configuration(&q)).unwrap();
        assert!(noflip.q[3].abs() < 1e-12, "{:?}", noflip.q);
    }
    // shoulder singular: wrist centre on axis 1
    let rot = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.9);
    let centre = Vector3::new(0.0, 0.0, 0.75);
    let p = centre + rot * Vector3::new(0.0, 0.0, params.c4);
    let pose = Isometry3::from_parts(Translation3::from(p), rot);
    let sols = opw_inverse(&params, &pose).unwrap();
    assert_eq!(sols.len(), 8);
    for s in &sols {
        let (ep, er) = errors(&tool_pose(&model, &mut data, &s.q), &pose);
        assert!(ep < 1e-9 && er < 1e-9, "{ep} {er}");
    }
}

#[test]
fn unreachable_and_invalid_targets() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    assert!(opw_inverse(&params, &far).unwrap().is_empty());
    assert!(
        opw_inverse_with(&params, &far, Configuration::ALL[0])
            .unwrap()
            .is_none()
    );
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert_eq!(
        opw_inverse(&params, &nan).unwrap_err(),
        IkError::NonFiniteTarget
    );
    let mut bad = params.clone();
    bad.c2 = 0.0;
    assert!(matches!(
        opw_inverse(&bad, &far),
        Err(IkError::InvalidParameter { name: "c2", .. })
    ));
    bad = params.clone();
    bad.signs[2] = 0.5;
    assert!(matches!(
        bad.validate(),
        Err(IkError::InvalidParameter { name: "signs", .. })
    ));
}

/// A KUKA-like ortho-parallel arm with every complication `from_model` must absorb: shoulder offset a1,
/// lateral offset b, axis 1 pointing down, negative axis senses, upper arm horizontal at q = 0, base
/// turned about z, axis 5 turned about axis 4 at q = 0, a rotated tool frame.
const SYNTHETIC: &str = r#"<?xml version="1.0"?>
<robot name="synthetic_opw">
  <link name="base_link"/>
  <link name="base_turned"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0.02 0.01 0.2"/><mass value="5"/><inertia ixx="0.05" iyy="0.05" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0.01"/><mass value="4"/><inertia ixx="0.02" iyy="0.06" izz="0.06" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.05 0 0.03"/><mass value="2"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/><inertia ixx="0.004" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l5"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l6"><inertial><mass value="0.1"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool0"/>
  <joint name="turn" type="fixed"><parent link="base_link"/><child link="base_turned"/><origin rpy="0 0 0.4"/></joint>
  <joint name="a1" type="revolute"><parent link="base_turned"/><child link="l1"/><origin xyz="0 0 0.05"/><axis xyz="0 0 -1"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
  <joint name="a2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.025 0.08 0.35"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
  <joint name="a3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.455 -0.05 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
  <joint name="a4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.1 0 0.035"/><axis xyz="-1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="3"/></joint>
  <joint name="a5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0.32 0 0" rpy="0.7 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
  <joint name="a6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0.08 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-6" upper="6" effort="10" velocity="3"/></joint>
  <joint name="t" type="fixed"><parent link="l6"/><child link="tool0"/><origin xyz="0.02 0 0" rpy="0.3 1.1 -0.5"/></joint>
</robot>"#;

#[test]
fn synthetic_arm_with_offsets_signs_and_rotations() {
    let model = Model::from_urdf_str(SYNTHETIC).unwrap();
    let params = OpwParameters::from_model(&model).unwrap();
    assert!((params.a1 - 0.025).abs() < 1e-12, "{params:?}");
    assert!((params.a2 + 0.035).abs() < 1e-12, "{params:?}");
    assert!((params.b - 0.03).abs() < 1e-12, "{params:?}");
    assert!((params.c1 - 0.40).abs() < 1e-12 && (params.c2 - 0.455).abs() < 1e-12);
    assert!(
        (params.c3 - 0.42).abs() < 1e-12 && (params.c4 - 0.10).abs() < 1e-12,
        "{params:?}"
    );
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut counts = [0usize; 9];
    for _ in 0..300 {
        let q = random_q(&mut rng, &model);
        let pose = tool_pose(&model, &mut data, &q);
        let sols = opw_inverse(&params, &pose).unwrap();
        counts[sols.len()] += 1;
        for s in &sols {
            let (ep, er) = errors(&tool_pose(&model, &mut data, &s.q), &pose);
            assert!(ep < 1e-9 && er < 1e-9, "{ep} {er} {:?}", s.config);
        }
        let own = sols.get(params.configuration(&q6(&q))).expect("own branch");
        for (j, qj) in q.iter().enumerate() {
            assert!(angle_diff(own.q[j], *qj) < 1e-8, "joint {j}");
        }
    }
    // with a1 != 0 the back-shoulder branches do not reach everything the front ones do
    assert!(counts[4] + counts[8] == 300 && counts[8] > 0, "{counts:?}");
}

#[test]
fn non_ortho_parallel_arms_are_rejected() {
    let ur5e = fixture("ur5e.urdf");
    match OpwParameters::from_model(&ur5e) {
        Err(IkError::NotOrthoParallel { what, .. }) => eprintln!("UR5e rejected: {what}"),
        other => panic!("UR5e accepted as OPW: {other:?}"),
    }
    // a wrist that is not spherical: move axis 5 off axis 4
    let shifted = SYNTHETIC.replace(
        r#"<origin xyz="0.32 0 0" rpy="0.7 0 0"/>"#,
        r#"<origin xyz="0.32 0 0.01" rpy="0.7 0 0"/>"#,
    );
    let model = Model::from_urdf_str(&shifted).unwrap();
    assert!(matches!(
        OpwParameters::from_model(&model),
        Err(IkError::NotOrthoParallel { .. })
    ));
    if let Some(panda) = reference("panda.urdf", "panda_hand_tcp") {
        assert_eq!(
            OpwParameters::from_model(&panda).unwrap_err(),
            IkError::WrongJointCount { nv: 7 }
        );
    }
}

fn dls_converges_from_nearby_seeds(model: &Model, name: &str, seed: u64) {
    let mut data = Data::new(model);
    let mut work = DlsWorkspace::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let settings = DlsSettings::default();
    let (mut worst_it, mut worst_p, mut worst_r) = (0, 0.0f64, 0.0f64);
    for _ in 0..100 {
        // away from the limits: a seed clamped at a limit next to a singularity (UR5e elbow at -π) can
        // legitimately stall on the far side of it
        let q = random_q_inside(&mut rng, model, 0.3);
        let target = tool_pose(model, &mut data, &q);
        let mut x: Vec<f64> = q
            .iter()
            .enumerate()
            .map(|(j, v)| (v + rng.random_range(-0.2..0.2)).clamp(model.lower[j], model.upper[j]))
            .collect();
        let report =
            ik_dls_in_place(model, &mut data, &mut work, &target, &mut x, &settings).unwrap();
        assert_eq!(report.status, DlsStatus::Converged, "{name}: {report:?}");
        let (ep, er) = errors(&tool_pose(model, &mut data, &x), &target);
        assert!(ep <= 1e-10 && er <= 1e-10, "{name}: {ep} {er}");
        assert!((ep - report.position_error).abs() < 1e-15);
        worst_it = worst_it.max(report.iterations);
        worst_p = worst_p.max(ep);
        worst_r = worst_r.max(er);
    }
    eprintln!("{name}: DLS worst {worst_it} iterations, {worst_p:e} m, {worst_r:e} rad");
}

#[test]
fn dls_converges_on_ur5e_panda_iiwa_and_irb1100() {
    dls_converges_from_nearby_seeds(&fixture("ur5e.urdf"), "ur5e", 21);
    dls_converges_from_nearby_seeds(&fixture("irb1100_4_058.urdf"), "irb1100", 22);
    if let Some(m) = reference("panda.urdf", "panda_hand_tcp") {
        dls_converges_from_nearby_seeds(&m, "panda", 23);
    }
    if let Some(m) = reference("iiwa14_no_collision.urdf", "iiwa_link_ee") {
        dls_converges_from_nearby_seeds(&m, "iiwa14", 24);
    }
    if let Some(m) = reference("ur5e.urdf", "tool0") {
        dls_converges_from_nearby_seeds(&m, "ur5e (refs)", 25);
    }
}

#[test]
fn dls_agrees_with_opw_on_the_irb1100() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for _ in 0..50 {
        let q = random_q_inside(&mut rng, &model, 0.3);
        let target = tool_pose(&model, &mut data, &q);
        let seed: Vec<f64> = q
            .iter()
            .map(|v| v + rng.random_range(-0.05..0.05))
            .collect();
        let sol = ik_dls(&model, &mut data, &target, &seed, &DlsSettings::default()).unwrap();
        assert_eq!(sol.report.status, DlsStatus::Converged);
        // the DLS answer is one of the OPW solutions (near elbow or wrist singularities the seed may sit
        // closer to a neighbouring branch than to q's own)
        let dist = |s: &[f64; 6]| {
            (0..6)
                .map(|j| angle_diff(sol.q[j], s[j]))
                .fold(0.0, f64::max)
        };
        let nearest = opw_inverse(&params, &target)
            .unwrap()
            .iter()
            .map(|s| dist(&s.q))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-7,
            "DLS {:?} is {nearest:e} from every OPW solution",
            sol.q
        );
    }
}

#[test]
fn dls_reports_unreachable_targets_and_rejects_bad_input() {
    let model = fixture("ur5e.urdf");
    let mut data = Data::new(&model);
    let far = Isometry3::translation(3.0, 0.0, 0.0);
    let sol = ik_dls(&model, &mut data, &far, &[0.1; 6], &DlsSettings::default()).unwrap();
    assert_ne!(sol.report.status, DlsStatus::Converged);
    assert!(sol.q.iter().all(|x| x.is_finite()));
    assert!(sol.report.position_error > 1.9, "{:?}", sol.report);
    let s = DlsSettings::default();
    assert!(matches!(
        ik_dls(&model, &mut data, &far, &[0.0; 5], &s),
        Err(IkError::WrongLength {
            name: "seed",
            got: 5,
            expected: 6
        })
    ));
    let mut nan = [0.0; 6];
    nan[2] = f64::NAN;
    assert!(matches!(
        ik_dls(&model, &mut data, &far, &nan, &s),
        Err(IkError::NonFinite { index: 2, .. })
    ));
    let bad = DlsSettings {
        damping: -1.0,
        ..DlsSettings::default()
    };
    assert!(matches!(
        ik_dls(&model, &mut data, &far, &[0.0; 6], &bad),
        Err(IkError::InvalidSetting { .. })
    ));
}

#[test]
fn opw_and_dls_in_place_do_not_allocate() {
    let model = fixture("irb1100_4_058.urdf");
    let params = OpwParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let mut work = DlsWorkspace::new(&model);
    let q = [0.3, 0.2, -0.4, 0.5, 0.6, -0.7];
    let target = tool_pose(&model, &mut data, &q);
    let mut x = [0.35, 0.15, -0.35, 0.45, 0.65, -0.75];
    let settings = DlsSettings::default();
    let before = allocations();
    let sols = opw_inverse(&params, &target).unwrap();
    let report = ik_dls_in_place(&model, &mut data, &mut work, &target, &mut x, &settings).unwrap();
    let after = allocations();
    assert_eq!(sols.len(), 8);
    assert_eq!(report.status, DlsStatus::Converged);
    assert_eq!(
        after - before,
        0,
        "hot paths allocated {} times",
        after - before
    );
}

#[test]
fn cad_export_has_the_fixture_geometry() {
    // The CAD-derived IRB 1100 file has axes 2, 3, 5 about −y, axis 4 about −x and a flange turned by
    // 1.57 (not π/2) rad; from_model must absorb all of it and find the fixture's lengths.
    let Some(cad) = reference("IRB1100_4kg_580_STD.urdf", "tool0") else {
        return;
    };
    let p = OpwParameters::from_model(&cad).unwrap();
    let f = OpwParameters::from_model(&fixture("irb1100_4_058.urdf")).unwrap();
    for (name, a, b) in [
        ("a1", p.a1, f.a1),
        ("a2", p.a2, f.a2),
        ("b", p.b, f.b),
        ("c1", p.c1, f.c1),
        ("c2", p.c2, f.c2),
        ("c3", p.c3, f.c3),
    ] {
        assert!((a - b).abs() < 1e-9, "{name}: CAD {a} vs fixture {b}");
    }
    // the CAD flange sits at x 0.3634 instead of the published 0.364
    assert!((p.c4 - 0.0634).abs() < 1e-9, "{}", p.c4);
    assert_eq!(p.signs, [1.0, -1.0, -1.0, -1.0, -1.0, 1.0]);
    assert!(p.base_yaw.abs() < 1e-12);
    let c0 = p.configuration(&[0.0, 0.0, 0.0, 0.0, -0.3, 0.0]);
    assert_eq!(
        c0,
        Configuration {
            shoulder: Shoulder::Front,
            elbow: Elbow::Up,
            wrist: Wrist::NoFlip
        }
    );
    let mut data = Data::new(&cad);
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    for _ in 0..200 {
        let q = random_q(&mut rng, &cad);
        let pose = tool_pose(&cad, &mut data, &q);
        let sols = opw_inverse(&p, &pose).unwrap();
        assert_eq!(sols.len(), 8);
        for s in &sols {
            let (ep, er) = errors(&tool_pose(&cad, &mut data, &s.q), &pose);
            assert!(ep < 1e-9 && er < 1e-9, "{ep} {er}");
        }
        let own = sols.get(p.configuration(&q6(&q))).unwrap();
        for (j, qj) in q.iter().enumerate() {
            assert!(angle_diff(own.q[j], *qj) < 1e-8, "joint {j}");
        }
    }
}

#[test]
fn dls_with_a_locked_joint_solves_the_seven_joint_fixture() {
    // the Panda fixture with joint 3 held (a fixed redundancy parameter): the other six reach the pose
    let model = fixture("franka_panda_dh.urdf");
    assert_eq!(model.nv, 7);
    let mut data = Data::new(&model);
    let mut work = DlsWorkspace::new(&model);
    let settings = DlsSettings {
        locked_joints: vec![2],
        ..DlsSettings::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(51);
    let mut worst = 0usize;
    for _ in 0..100 {
        let q = random_q_inside(&mut rng, &model, 0.3);
        let target = tool_pose(&model, &mut data, &q);
        let mut x: Vec<f64> = q
            .iter()
            .enumerate()
            .map(|(j, v)| {
                if j == 2 {
                    *v
                } else {
                    v + rng.random_range(-0.1..0.1)
                }
            })
            .collect();
        let report =
            ik_dls_in_place(&model, &mut data, &mut work, &target, &mut x, &settings).unwrap();
        assert_eq!(report.status, DlsStatus::Converged, "{report:?}");
        assert_eq!(x[2], q[2], "the locked joint moved");
        let (ep, er) = errors(&tool_pose(&model, &mut data, &x), &target);
        assert!(ep <= 1e-10 && er <= 1e-10);
        worst = worst.max(report.iterations);
    }
    eprintln!("panda fixture, joint 3 locked: DLS worst {worst} iterations");
    let bad = DlsSettings {
        locked_joints: vec![7],
        ..DlsSettings::default()
    };
    assert_eq!(
        ik_dls(&model, &mut data, &Isometry3::identity(), &[0.0; 7], &bad).unwrap_err(),
        IkError::NoSuchJoint { index: 7, nv: 7 }
    );
}
