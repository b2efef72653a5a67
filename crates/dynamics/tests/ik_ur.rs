//! Analytic UR inverse kinematics against the model's own forward kinematics (an independent
//! implementation: the URDF chain) and against damped least squares: the UR5e fixture, UR10e- and
//! UR3e-sized arms written here from Universal Robots' published DH tables, and one with turned frames and
//! reversed axes; unreachable, singular and non-UR inputs give typed errors.

use std::f64::consts::PI;
use std::path::PathBuf;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dynamics::ik::{
    Configuration, DlsSettings, DlsStatus, IkError, UrParameters, ik_dls, ur_inverse,
    ur_inverse_with,
};
use tomp_dynamics::{Data, Model, tool_pose};
use tomp_test_support::{CountingAllocator, thread_allocations as allocations};

/// Counts heap allocations made by the current thread, to show the solver allocates nothing.
#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/robots")
        .join(name);
    Model::from_urdf_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A UR-shaped URDF from a DH table `[d1, a2, a3, d4, d5, d6]` (alpha = pi/2, 0, 0, pi/2, -pi/2, 0),
/// built the way fixtures/robots/ur5e.urdf is: joint i+1 sits at Tz(d_i) Tx(a_i) Rx(alpha_i) in link i.
/// `axis_sign[i]` reverses joint i's axis; `base_rpy` turns the whole arm on its base; the tool frame is
/// turned by `tool_rpy` and moved by `tool_xyz` from the flange.
fn ur_urdf(
    dh: [f64; 6],
    axis_sign: [f64; 6],
    base_rpy: [f64; 3],
    tool: ([f64; 3], [f64; 3]),
) -> String {
    let [d1, a2, a3, d4, d5, d6] = dh;
    let origins = [
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, d1], [PI / 2.0, 0.0, 0.0]),
        ([a2, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([a3, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([0.0, 0.0, d4], [PI / 2.0, 0.0, 0.0]),
        ([0.0, 0.0, d5], [-PI / 2.0, 0.0, 0.0]),
    ];
    let mut s = String::from(
        "<robot name=\"ur_like\">\n<link name=\"base_link\"/>\n<link name=\"mount\"/>\n",
    );
    s += &format!(
        "<joint name=\"mount_joint\" type=\"fixed\"><parent link=\"base_link\"/><child link=\"mount\"/><origin xyz=\"0.05 -0.02 0.01\" rpy=\"{} {} {}\"/></joint>\n",
        base_rpy[0], base_rpy[1], base_rpy[2]
    );
    let mut parent = "mount".to_string();
    for (i, (xyz, rpy)) in origins.iter().enumerate() {
        let link = format!("l{}", i + 1);
        s += &format!(
            "<link name=\"{link}\"><inertial><origin xyz=\"0.01 0.02 0.03\"/><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n"
        );
        s += &format!(
            "<joint name=\"j{}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{link}\"/><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"0 0 {}\"/><limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" effort=\"10\" velocity=\"3\"/></joint>\n",
            i + 1,
            xyz[0],
            xyz[1],
            xyz[2],
            rpy[0],
            rpy[1],
            rpy[2],
            axis_sign[i]
        );
        parent = link;
    }
    let (txyz, trpy) = tool;
    s += &format!(
        "<link name=\"tool0\"/><joint name=\"flange\" type=\"fixed\"><parent link=\"l6\"/><child link=\"tool0\"/><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/></joint>\n</robot>\n",
        txyz[0],
        txyz[1],
        txyz[2] + d6,
        trpy[0],
        trpy[1],
        trpy[2]
    );
    s
}

/// Universal Robots' published DH tables ("DH parameters for calculations of kinematics and dynamics").
const UR10E: [f64; 6] = [0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655];
const UR3E: [f64; 6] = [0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921];
const UR5E: [f64; 6] = [0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996];

fn errors(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

fn angle_diff(a: f64, b: f64) -> f64 {
    ((a - b + PI).rem_euclid(2.0 * PI) - PI).abs()
}

fn random_q(rng: &mut ChaCha8Rng, model: &Model) -> [f64; 6] {
    std::array::from_fn(|j| {
        rng.random_range(model.lower[j].max(-2.0 * PI)..model.upper[j].min(2.0 * PI))
    })
}

/// FK(IK(FK(q))) against the model on `n` random joint vectors: every branch reproduces the pose, the
/// flags of each solution are its branch's, and q's own branch returns q (mod 2π). Returns the worst
/// position and orientation errors.
fn round_trip(model: &Model, params: &UrParameters, n: usize, seed: u64) -> (f64, f64) {
    let mut data = Data::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut wp, mut wr) = (0.0f64, 0.0f64);
    let mut solutions = 0;
    let mut singular = 0;
    for _ in 0..n {
        let q = random_q(&mut rng, model);
        let pose = tool_pose(model, &mut data, &q);
        let sols = ur_inverse(params, &pose).unwrap();
        assert!(
            sols.len() >= 2 && sols.len().is_multiple_of(2),
            "{} at {q:?}",
            sols.len()
        );
        solutions += sols.len();
        for s in &sols {
            assert!(s.q.iter().all(|x| x.is_finite()));
            let (ep, er) = errors(&tool_pose(model, &mut data, &s.q), &pose);
            wp = wp.max(ep);
            wr = wr.max(er);
            assert_eq!(params.configuration(&s.q), s.config, "q = {q:?}");
        }
        let config = params.configuration(&q);
        let own = *sols.get(config).expect("q's own branch reaches its pose");
        // the one-branch call agrees, unless the pose is within tolerance of a singularity
        match ur_inverse_with(params, &pose, config) {
            Ok(one) => assert_eq!(one.q, own.q),
            Err(IkError::Singular { .. }) => singular += 1,
            Err(e) => panic!("{e}"),
        }
        for j in 0..6 {
            assert!(
                angle_diff(own.q[j], q[j]) < 1e-8,
                "joint {j}: {:?} vs {q:?}",
                own.q
            );
        }
        // the 2π representation nearest to q itself is q
        let back = params.closest_equivalent(&own.q, &q).unwrap();
        for j in 0..6 {
            assert!((back[j] - q[j]).abs() < 1e-8);
        }
    }
    assert!(solutions > 6 * n, "{solutions} solutions for {n} poses");
    assert!(singular < n / 100, "{singular} of {n} poses singular");
    (wp, wr)
}

#[test]
fn ur5e_parameters_from_the_fixture_are_the_published_dh() {
    let model = fixture("ur5e.urdf");
    let p = UrParameters::from_model(&model).unwrap();
    eprintln!("UR5e: {p:?}");
    // from_model returns a2, a3 > 0 (UR publishes them negative); the other lengths keep their size
    let got = [p.d1, p.a2, p.a3, p.d4.abs(), p.d5.abs(), p.d6.abs()];
    let want = [0.1625, 0.425, 0.3922, 0.1333, 0.0997, 0.0996];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{got:?} vs {want:?}");
    }
    // and the hand-written published table gives the same tool poses as the model (its base and tool
    // frames are DH frames 0 and 6)
    let published = UrParameters::new(UR5E[0], UR5E[1], UR5E[2], UR5E[3], UR5E[4], UR5E[5]);
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let q = random_q(&mut rng, &model);
        let (ep, er) = errors(&published.forward(&q), &tool_pose(&model, &mut data, &q));
        assert!(ep < 1e-12 && er < 1e-12, "{ep} {er}");
    }
}

#[test]
fn ur5e_fk_ik_round_trip_on_random_poses() {
    let model = fixture("ur5e.urdf");
    let p = UrParameters::from_model(&model).unwrap();
    let (wp, wr) = round_trip(&model, &p, 5000, 11);
    eprintln!("UR5e: worst FK(IK) error over 5000 poses x all branches: {wp:e} m, {wr:e} rad");
    assert!(wp < 1e-10 && wr < 1e-10, "{wp:e} m, {wr:e} rad");
}

#[test]
fn ur10e_ur3e_and_a_turned_variant_round_trip() {
    let plain = [1.0; 6];
    let none = ([0.0; 3], [0.0; 3]);
    for (name, urdf) in [
        ("UR10e", ur_urdf(UR10E, plain, [0.0; 3], none)),
        ("UR3e", ur_urdf(UR3E, plain, [0.0; 3], none)),
        (
            // reversed axes, the arm tilted on its base (axis 1 not vertical), a tool with an offset TCP
            "UR5e turned",
            ur_urdf(
                UR5E,
                [-1.0, 1.0, -1.0, -1.0, 1.0, -1.0],
                [0.3, -0.2, 1.1],
                ([0.02, -0.01, 0.15], [0.4, -0.7, 2.0]),
            ),
        ),
    ] {
        let model = Model::from_urdf_str(&urdf).unwrap();
        let p = UrParameters::from_model(&model).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (wp, wr) = round_trip(&model, &p, 1000, 12);
        eprintln!("{name}: worst FK(IK) error {wp:e} m, {wr:e} rad");
        assert!(wp < 1e-10 && wr < 1e-10, "{name}: {wp:e} m, {wr:e} rad");
    }
    // the plain UR10e's lengths come back as published
    let model = Model::from_urdf_str(&ur_urdf(UR10E, plain, [0.0; 3], none)).unwrap();
    let p = UrParameters::from_model(&model).unwrap();
    let got = [
        p.d1 - 0.01,
        -p.a2,
        -p.a3,
        p.d4.abs(),
        p.d5.abs(),
        p.d6.abs(),
    ];
    for (g, w) in got.iter().zip(UR10E) {
        assert!((g.abs() - w.abs()).abs() < 1e-12, "{got:?} vs {UR10E:?}");
    }
}

#[test]
fn ur_agrees_with_dls_started_nearby() {
    let model = fixture("ur5e.urdf");
    let p = UrParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut checked = 0;
    for _ in 0..200 {
        let q = random_q(&mut rng, &model);
        let target = tool_pose(&model, &mut data, &q);
        let seed: Vec<f64> = q
            .iter()
            .map(|v| v + rng.random_range(-0.05..0.05))
            .collect();
        let sol = ik_dls(&model, &mut data, &target, &seed, &DlsSettings::default()).unwrap();
        assert_eq!(sol.report.status, DlsStatus::Converged, "{:?}", sol.report);
        let dist = |s: &[f64; 6]| {
            (0..6)
                .map(|j| angle_diff(sol.q[j], s[j]))
                .fold(0.0, f64::max)
        };
        // DLS lands on one of the analytic solutions ...
        let sols = ur_inverse(&p, &target).unwrap();
        let nearest = sols
            .iter()
            .map(|s| dist(&s.q))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-7,
            "DLS {:?} is {nearest:e} from every UR solution",
            sol.q
        );
        // ... and, away from the singularities (where a seed 0.05 rad off may sit nearer the neighbouring
        // branch), on q's own: shoulder (P5 · x1 = a2 c2 + a3 c23 + d5 s234), elbow (s3), wrist (s5)
        let th = p.to_dh(&q);
        let ahead = p.a2 * th[1].cos()
            + p.a3 * (th[1] + th[2]).cos()
            + p.d5 * (th[1] + th[2] + th[3]).sin();
        if th[2].sin().abs() < 0.1 || th[4].sin().abs() < 0.1 || ahead.abs() < 0.05 {
            continue;
        }
        let own = ur_inverse_with(&p, &target, p.configuration(&q)).unwrap();
        assert!(dist(&own.q) < 1e-7, "DLS {:?} vs UR {:?}", sol.q, own.q);
        checked += 1;
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn unreachable_poses_are_typed_errors() {
    let model = fixture("ur5e.urdf");
    let p = UrParameters::from_model(&model).unwrap();
    let config = Configuration::ALL[0];
    // far away: beyond the arm's reach
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    assert!(ur_inverse(&p, &far).unwrap().is_empty());
    match ur_inverse_with(&p, &far, config) {
        Err(IkError::Unreachable { value, limit, .. }) => assert!(value.abs() > limit),
        other => panic!("{other:?}"),
    }
    // wrist centre on axis 1: closer than the lateral offset d4 allows
    let down = UnitQuaternion::from_euler_angles(PI, 0.0, 0.0);
    let near_axis = Isometry3::from_parts(
        (Vector3::new(0.0, 0.0, 0.4) + down * Vector3::new(0.0, 0.0, p.d6)).into(),
        down,
    );
    assert!(ur_inverse(&p, &near_axis).unwrap().is_empty());
    match ur_inverse_with(&p, &near_axis, config) {
        Err(IkError::Unreachable {
            what, value, limit, ..
        }) => {
            assert!(what.contains("axis 1"), "{what}");
            assert!(value < limit, "{value} {limit}");
        }
        other => panic!("{other:?}"),
    }
    // non-finite input
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert_eq!(ur_inverse(&p, &nan).unwrap_err(), IkError::NonFiniteTarget);
    assert_eq!(
        ur_inverse_with(&p, &nan, config).unwrap_err(),
        IkError::NonFiniteTarget
    );
}

#[test]
fn singular_poses_give_exact_finite_solutions_or_a_typed_error() {
    let model = fixture("ur5e.urdf");
    let p = UrParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let zero5 = p.offsets[4]; // θ5 = 0: axis 6 parallel to axes 2-4
    let zero3 = p.offsets[2]; // θ3 = 0: arm stretched
    for (q, what) in [
        ([0.3, -1.2, 1.4, -0.7, zero5, 0.5], "wrist"),
        ([0.3, -1.2, zero3, -0.7, 1.1, 0.5], "elbow"),
        ([0.0; 6], "wrist"), // stretched and with axis 6 parallel to axes 2-4: the first one found
    ] {
        let pose = tool_pose(&model, &mut data, &q);
        let sols = ur_inverse(&p, &pose).unwrap();
        assert!(!sols.is_empty());
        for s in &sols {
            assert!(s.q.iter().all(|x| x.is_finite()), "{:?}", s.q);
            let (ep, er) = errors(&tool_pose(&model, &mut data, &s.q), &pose);
            assert!(ep < 1e-10 && er < 1e-10, "{what}: {ep:e} {er:e}");
        }
        match ur_inverse_with(&p, &pose, p.configuration(&q)) {
            Err(IkError::Singular {
                what: w,
                value,
                tolerance,
                ..
            }) => {
                assert!(w.starts_with(what), "{w}");
                assert!(value.abs() < tolerance);
            }
            other => panic!("{what}: {other:?}"),
        }
    }
}

#[test]
fn non_ur_arms_are_rejected_with_the_reason() {
    match UrParameters::from_model(&fixture("irb1100_4_058.urdf")) {
        Err(IkError::NotUrShaped { what, .. }) => eprintln!("IRB 1100 rejected: {what}"),
        other => panic!("IRB 1100 accepted as UR: {other:?}"),
    }
    // a UR with its axis 4 tilted
    let mut urdf = ur_urdf(UR5E, [1.0; 6], [0.0; 3], ([0.0; 3], [0.0; 3]));
    urdf = urdf.replacen(
        "<origin xyz=\"-0.3922 0 0\" rpy=\"0 0 0\"/>",
        "<origin xyz=\"-0.3922 0 0\" rpy=\"0.05 0 0\"/>",
        1,
    );
    let tilted = Model::from_urdf_str(&urdf).unwrap();
    match UrParameters::from_model(&tilted) {
        Err(IkError::NotUrShaped {
            what, deviation, ..
        }) => {
            assert!(what.contains("axis 4"), "{what}");
            assert!((deviation - 0.05f64.sin()).abs() < 1e-9, "{deviation}");
        }
        other => panic!("{other:?}"),
    }
    // a 7-joint chain
    let seven = fixture("franka_panda_dh.urdf");
    assert_eq!(
        UrParameters::from_model(&seven).unwrap_err(),
        IkError::WrongJointCount { nv: 7 }
    );
}

#[test]
fn ur_inverse_does_not_allocate() {
    let model = fixture("ur5e.urdf");
    let p = UrParameters::from_model(&model).unwrap();
    let mut data = Data::new(&model);
    let q = [0.3, -1.2, 1.4, -0.7, 1.1, 0.5];
    let target = tool_pose(&model, &mut data, &q);
    let config = p.configuration(&q);
    let before = allocations();
    let sols = ur_inverse(&p, &target).unwrap();
    let one = ur_inverse_with(&p, &target, config).unwrap();
    let after = allocations();
    assert_eq!(sols.len(), 8);
    assert_eq!(sols.get(config).unwrap().q, one.q);
    assert_eq!(after - before, 0, "allocated {} times", after - before);
}
