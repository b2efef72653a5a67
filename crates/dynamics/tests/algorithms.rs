//! Cross-checks of the dynamics algorithms against each other, finite differences, closed forms and
//! energy conservation, on seeded random states.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dynamics::*;

/// A random serial chain written as URDF: general and coordinate axes, rotated inertial frames, fixed
/// links in between (merged), one prismatic joint, a continuous joint.
fn random_urdf(seed: u64, n: usize) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = String::from("<robot name=\"random\">\n<link name=\"l0\"/>\n");
    let mut parent = "l0".to_string();
    for i in 1..=n {
        let mut r = |a: f64| rng.random_range(-a..a);
        let kind = if i == 3 {
            "prismatic"
        } else if i == 5 {
            "continuous"
        } else {
            "revolute"
        };
        let axis = match i % 3 {
            0 => "0 0 1".to_string(),
            1 => "0 -1 0".to_string(),
            _ => {
                let v = Vector3::new(r(1.0), r(1.0), r(1.0)).normalize();
                format!("{} {} {}", v.x, v.y, v.z)
            }
        };
        // principal moments satisfying the triangle inequality
        let a = 0.02 + r(0.01).abs();
        let b = 0.02 + r(0.01).abs();
        let c = (a + b) * (0.3 + 0.6 * r(1.0).abs());
        let m = 0.5 + 3.0 * r(1.0).abs();
        s += &format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"{a}\" ixy=\"0\" ixz=\"0\" iyy=\"{b}\" iyz=\"0\" izz=\"{c}\"/></inertial></link>\n",
            r(0.2),
            r(0.2),
            r(0.2),
            r(3.0),
            r(1.5),
            r(3.0)
        );
        // fixed intermediate link with its own mass
        let fx = format!("f{i}");
        let a2 = 0.001 + r(0.001).abs();
        s += &format!(
            "<link name=\"{fx}\"><inertial><origin xyz=\"{} {} {}\" rpy=\"{} 0 {}\"/><mass value=\"0.3\"/>\
             <inertia ixx=\"{a2}\" ixy=\"0\" ixz=\"0\" iyy=\"{a2}\" iyz=\"0\" izz=\"{a2}\"/></inertial></link>\n",
            r(0.1),
            r(0.1),
            r(0.1),
            r(1.0),
            r(1.0)
        );
        s += &format!(
            "<joint name=\"fj{i}\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"{fx}\"/>\
             <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/></joint>\n",
            r(0.2),
            r(0.2),
            r(0.3),
            r(1.0),
            r(1.0),
            r(1.0)
        );
        s += &format!(
            "<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"{fx}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"-2\" upper=\"2\" effort=\"100\" velocity=\"3\"/>\
             <dynamics damping=\"{}\" friction=\"{}\"/></joint>\n",
            r(0.3),
            r(0.3),
            r(0.3),
            r(3.0),
            r(3.0),
            r(3.0),
            r(1.0).abs(),
            r(2.0).abs()
        );
        parent = format!("l{i}");
    }
    s += &format!(
        "<link name=\"tool\"/><joint name=\"tj\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"tool\"/>\
         <origin xyz=\"0.05 0.01 0.1\" rpy=\"0.1 0.2 0.3\"/></joint>\n</robot>"
    );
    s
}

fn ref_dir() -> Option<std::path::PathBuf> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/refs/urdf");
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!(
            "NOTICE: {} not found; reference-URDF cases skipped",
            p.display()
        );
        None
    }
}

fn fixture(name: &str) -> Option<std::path::PathBuf> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/robots")
        .join(name);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("NOTICE: fixture {} not present yet; skipped", p.display());
        None
    }
}

/// All models under test, with a label. Payload, armature and smooth friction are switched on.
fn models() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    for (seed, n) in [(1u64, 7), (2, 7), (3, 7), (4, 12), (6, 2)] {
        out.push((
            format!("random{seed}_{n}dof"),
            Model::from_urdf_str(&random_urdf(seed, n)).unwrap(),
        ));
    }
    if let Some(d) = ref_dir() {
        for (f, tip) in [
            ("ur5e.urdf", None),
            ("ur5_robot.urdf", None),
            ("iiwa14_no_collision.urdf", None),
            ("panda.urdf", Some("panda_hand_tcp")),
            ("IRB1100_4kg_580_STD.urdf", None),
        ] {
            let spec = ChainSpec {
                base: None,
                tip: tip.map(str::to_string),
            };
            out.push((
                f.to_string(),
                Model::from_urdf_file_with(d.join(f), &spec).unwrap(),
            ));
        }
    }
    for f in ["irb1100_4_058.urdf", "ur5e.urdf"] {
        if let Some(p) = fixture(f) {
            out.push((format!("fixture/{f}"), Model::from_urdf_file(p).unwrap()));
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for (_, m) in out.iter_mut() {
        m.set_payload(&Payload {
            mass: 2.5,
            com: Vector3::new(0.03, -0.02, 0.08),
            inertia: Matrix3::new(0.01, 0.001, 0.0, 0.001, 0.012, 0.0, 0.0, 0.0, 0.008),
        })
        .unwrap();
        for j in 0..m.nv {
            if m.armature[j] == 0.0 {
                m.set_armature(j, rng.random_range(0.0..0.3)).unwrap();
            }
            if m.viscous[j] == 0.0 {
                m.viscous[j] = rng.random_range(0.0..1.0);
            }
            if m.coulomb[j] == 0.0 {
                m.coulomb[j] = rng.random_range(0.0..2.0);
            }
        }
        m.set_friction(Friction::Smooth {
            velocity_scale: 0.05,
        })
        .unwrap();
    }
    out
}

fn rand_vec(rng: &mut ChaCha8Rng, n: usize, a: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-a..a)).collect()
}

fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

#[test]
fn mass_matrix_from_rnea_columns_equals_crba() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let n = model.nv;
        for _ in 0..5 {
            let q = rand_vec(&mut rng, n, 2.0);
            let qd = rand_vec(&mut rng, n, 2.0);
            let zero = vec![0.0; n];
            let base = rnea(&model, &mut data, &q, &qd, &zero).to_vec();
            let mut m_rnea = DMatrix::zeros(n, n);
            for k in 0..n {
                let mut e = zero.clone();
                e[k] = 1.0;
                let t = rnea(&model, &mut data, &q, &qd, &e);
                for j in 0..n {
                    m_rnea[(j, k)] = t[j] - base[j];
                }
            }
            let m = crba(&model, &mut data, &q).clone();
            let err = rel_err(&m_rnea, &m);
            assert!(err < 1e-10, "{name}: |M_rnea - M_crba| rel {err:e}");
            assert!(
                rel_err(&m.transpose(), &m) < 1e-14,
                "{name}: CRBA not symmetric"
            );
            assert!(
                m.clone().cholesky().is_some(),
                "{name}: M not positive definite"
            );
        }
    }
}

#[test]
fn aba_inverts_rnea() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for (name, mut model) in models() {
        let with_armature = model.armature.clone();
        for (friction, armature) in [
            (Friction::Exact, true),
            (
                Friction::Smooth {
                    velocity_scale: 0.05,
                },
                true,
            ),
            (Friction::Off, true),
            (Friction::Off, false),
        ] {
            model.set_friction(friction).unwrap();
            if armature {
                model.set_armatures(&with_armature).unwrap();
            } else {
                model.set_armatures(&vec![0.0; model.nv]).unwrap();
            }
            let mut data = Data::new(&model);
            let n = model.nv;
            for _ in 0..5 {
                let q = rand_vec(&mut rng, n, 2.0);
                let qd = rand_vec(&mut rng, n, 2.0);
                let qdd = rand_vec(&mut rng, n, 5.0);
                let tau = rnea(&model, &mut data, &q, &qd, &qdd).to_vec();
                let back = aba(&model, &mut data, &q, &qd, &tau).to_vec();
                let scale = qdd.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                let err = back
                    .iter()
                    .zip(&qdd)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / scale;
                assert!(
                    err < 1e-10,
                    "{name} {friction:?} armature {armature}: aba(rnea(qdd)) rel error {err:e}"
                );
            }
        }
    }
}

#[test]
fn gravity_and_nle_are_rnea_special_cases() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let n = model.nv;
        let q = rand_vec(&mut rng, n, 2.0);
        let qd = rand_vec(&mut rng, n, 2.0);
        let zero = vec![0.0; n];
        let g = gravity(&model, &mut data, &q).to_vec();
        let g2 = rnea(&model, &mut data, &q, &zero, &zero).to_vec();
        let h = nonlinear_effects(&model, &mut data, &q, &qd).to_vec();
        let h2 = rnea(&model, &mut data, &q, &qd, &zero).to_vec();
        for j in 0..n {
            assert!(
                (g[j] - g2[j]).abs() <= 1e-12 * (1.0 + g2[j].abs()),
                "{name}: gravity"
            );
            assert!(
                (h[j] - h2[j]).abs() <= 1e-12 * (1.0 + h2[j].abs()),
                "{name}: nle"
            );
        }
        let mut f = vec![0.0; n];
        friction_torque(&model, &qd, &mut f);
        let expect: Vec<f64> = (0..n)
            .map(|j| model.viscous[j] * qd[j] + model.coulomb[j] * (qd[j] / 0.05).tanh())
            .collect();
        for j in 0..n {
            assert!((f[j] - expect[j]).abs() < 1e-14, "{name}: friction formula");
        }
    }
}

#[test]
fn derivatives_match_central_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let mut d2 = Data::new(&model);
        let n = model.nv;
        for _ in 0..3 {
            let q = rand_vec(&mut rng, n, 2.0);
            let qd = rand_vec(&mut rng, n, 2.0);
            let qdd = rand_vec(&mut rng, n, 5.0);
            compute_rnea_derivatives(&model, &mut data, &q, &qd, &qdd);
            let tau = rnea(&model, &mut d2, &q, &qd, &qdd).to_vec();
            for j in 0..n {
                assert!(
                    (data.tau[j] - tau[j]).abs() < 1e-10 * (1.0 + tau[j].abs()),
                    "{name}: tau from derivatives"
                );
            }
            let h = 1e-6;
            let fd = |which: usize, d2: &mut Data| {
                let mut out = DMatrix::zeros(n, n);
                for k in 0..n {
                    let (mut a, mut b) = (
                        (q.clone(), qd.clone(), qdd.clone()),
                        (q.clone(), qd.clone(), qdd.clone()),
                    );
                    let (xa, xb) = match which {
                        0 => (&mut a.0, &mut b.0),
                        1 => (&mut a.1, &mut b.1),
                        _ => (&mut a.2, &mut b.2),
                    };
                    xa[k] += h;
                    xb[k] -= h;
                    let tp = rnea(&model, d2, &a.0, &a.1, &a.2).to_vec();
                    let tm = rnea(&model, d2, &b.0, &b.1, &b.2).to_vec();
                    for j in 0..n {
                        out[(j, k)] = (tp[j] - tm[j]) / (2.0 * h);
                    }
                }
                out
            };
            for (which, label, analytic) in [
                (0, "dtau_dq", data.dtau_dq.clone()),
                (1, "dtau_dqd", data.dtau_dqd.clone()),
                (2, "dtau_dqdd", data.dtau_dqdd.clone()),
            ] {
                let num = fd(which, &mut d2);
                let err = rel_err(&analytic, &num);
                assert!(
                    err < 1e-6,
                    "{name}: {label} vs finite differences: rel {err:e}"
                );
            }
            let m = crba(&model, &mut d2, &q).clone();
            assert!(
                rel_err(&data.dtau_dqdd, &m) < 1e-12,
                "{name}: dtau_dqdd != M"
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences_of_tool_pose() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let n = model.nv;
        let q = rand_vec(&mut rng, n, 2.0);
        let j = jacobian(&model, &mut data, &q).clone();
        let h = 1e-6;
        for k in 0..n {
            let mut qp = q.clone();
            qp[k] += h;
            let mut qm = q.clone();
            qm[k] -= h;
            let tp = tool_pose(&model, &mut data, &qp);
            let tm = tool_pose(&model, &mut data, &qm);
            let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            // angular velocity from R(q+h) R(q-h)^T ≈ exp([ω]× 2h)
            let dr = tp.rotation * tm.rotation.inverse();
            let ang = dr.scaled_axis() / (2.0 * h);
            for r in 0..3 {
                assert!(
                    (j[(r, k)] - lin[r]).abs() < 1e-7,
                    "{name}: J linear ({r},{k})"
                );
                assert!(
                    (j[(r + 3, k)] - ang[r]).abs() < 1e-7,
                    "{name}: J angular ({r},{k})"
                );
            }
        }
        // joint poses and tool pose agree with the model's placements
        forward_kinematics(&model, &mut data, &q);
        let last = data.joint_poses[n - 1] * model.tool_placement();
        assert!((last.translation.vector - data.tool_pose.translation.vector).norm() < 1e-12);
    }
}

/// Integrates `ẋ = (q̇, aba(q, q̇, τ(t)))` with RK4 together with the supplied power `q̇ᵀ(τ - τ_f)` and
/// checks `E(T) - E(0) = ∫ P dt`.
#[test]
fn energy_balance_along_simulated_motion() {
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let n = model.nv;
        let tau_of = |t: f64, j: usize| 3.0 * (1.3 * t + j as f64).sin();
        // state: q, qd, work
        let deriv = |data: &mut Data, t: f64, x: &[f64]| -> Vec<f64> {
            let (q, qd) = (&x[..n], &x[n..2 * n]);
            let tau: Vec<f64> = (0..n).map(|j| tau_of(t, j)).collect();
            let mut f = vec![0.0; n];
            friction_torque(&model, qd, &mut f);
            let qdd = aba(&model, data, q, qd, &tau).to_vec();
            let power: f64 = (0..n).map(|j| qd[j] * (tau[j] - f[j])).sum();
            let mut out = Vec::with_capacity(2 * n + 1);
            out.extend_from_slice(qd);
            out.extend_from_slice(&qdd);
            out.push(power);
            out
        };
        let mut x = vec![0.0; 2 * n + 1];
        for (j, xj) in x.iter_mut().take(n).enumerate() {
            *xj = 0.3 * (j as f64 + 1.0).sin();
        }
        let energy = |data: &mut Data, x: &[f64]| {
            kinetic_energy(&model, data, &x[..n], &x[n..2 * n])
                + potential_energy(&model, data, &x[..n])
        };
        let e0 = energy(&mut data, &x);
        let dt = 5e-4;
        let steps = 1000;
        let mut emax: f64 = 0.0;
        for s in 0..steps {
            let t = s as f64 * dt;
            let k1 = deriv(&mut data, t, &x);
            let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * dt * b).collect();
            let k2 = deriv(&mut data, t + 0.5 * dt, &x2);
            let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * dt * b).collect();
            let k3 = deriv(&mut data, t + 0.5 * dt, &x3);
            let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + dt * b).collect();
            let k4 = deriv(&mut data, t + dt, &x4);
            for i in 0..x.len() {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            emax = emax.max(kinetic_energy(&model, &mut data, &x[..n], &x[n..2 * n]));
        }
        let e1 = energy(&mut data, &x);
        let work = x[2 * n];
        let moved: f64 = x[n..2 * n].iter().map(|v| v.abs()).sum();
        assert!(moved > 1e-2, "{name}: the simulation did not move");
        assert!(emax > 1e-3, "{name}: no kinetic energy");
        let err = ((e1 - e0) - work).abs();
        assert!(
            err < 1e-6 * (1.0 + emax + work.abs()),
            "{name}: energy change {} vs work {work} (err {err:e})",
            e1 - e0
        );
    }
}

/// Two-link planar arm (links along x, joints about z, gravity along -y) against its textbook equations.
#[test]
fn two_link_planar_arm_closed_form() {
    let (m1, m2, l1, c1, c2, i1, i2) = (2.0, 1.5, 0.7, 0.3, 0.25, 0.05, 0.03);
    let urdf = format!(
        r#"<robot name="planar2">
  <link name="base"/>
  <link name="link1"><inertial><origin xyz="{c1} 0 0"/><mass value="{m1}"/>
    <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="{i1}"/></inertial></link>
  <link name="link2"><inertial><origin xyz="{c2} 0 0"/><mass value="{m2}"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="{i2}"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="continuous"><parent link="link1"/><child link="link2"/>
    <origin xyz="{l1} 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"#
    );
    let mut model = Model::from_urdf_str(&urdf).unwrap();
    let g0 = 9.81;
    model.set_gravity(Vector3::new(0.0, -g0, 0.0));
    let mut data = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..20 {
        let q = rand_vec(&mut rng, 2, 3.0);
        let qd = rand_vec(&mut rng, 2, 3.0);
        let qdd = rand_vec(&mut rng, 2, 3.0);
        let (s2, co2) = q[1].sin_cos();
        let m11 = i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * co2);
        let m12 = i2 + m2 * (c2 * c2 + l1 * c2 * co2);
        let m22 = i2 + m2 * c2 * c2;
        let hh = m2 * l1 * c2 * s2;
        let cor1 = -hh * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]);
        let cor2 = hh * qd[0] * qd[0];
        let g1 = (m1 * c1 + m2 * l1) * g0 * q[0].cos() + m2 * c2 * g0 * (q[0] + q[1]).cos();
        let g2 = m2 * c2 * g0 * (q[0] + q[1]).cos();
        let t1 = m11 * qdd[0] + m12 * qdd[1] + cor1 + g1;
        let t2 = m12 * qdd[0] + m22 * qdd[1] + cor2 + g2;
        let tau = rnea(&model, &mut data, &q, &qd, &qdd);
        assert!(
            (tau[0] - t1).abs() < 1e-12 * (1.0 + t1.abs()),
            "tau1 {} vs {t1}",
            tau[0]
        );
        assert!(
            (tau[1] - t2).abs() < 1e-12 * (1.0 + t2.abs()),
            "tau2 {} vs {t2}",
            tau[1]
        );
        let m = crba(&model, &mut data, &q);
        assert!(
            (m[(0, 0)] - m11).abs() < 1e-12
                && (m[(0, 1)] - m12).abs() < 1e-12
                && (m[(1, 1)] - m22).abs() < 1e-12
        );
        let tool = tool_pose(&model, &mut data, &q);
        // tip link is link2 (its origin is at the elbow)
        let ex = Vector3::new(l1 * q[0].cos(), l1 * q[0].sin(), 0.0);
        assert!((tool.translation.vector - ex).norm() < 1e-14);
    }
}

/// A payload of mass m at the tip equals a URDF with that mass added to the tip body.
#[test]
fn payload_equals_mass_added_to_tip_link() {
    let base = random_urdf(5, 6);
    let payload = Payload {
        mass: 3.0,
        com: Vector3::new(0.1, -0.05, 0.2),
        inertia: Matrix3::new(0.02, 0.0, 0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.04),
    };
    // The same payload written as an extra link fixed to the tip link "tool".
    let extra = format!(
        "<link name=\"load\"><inertial><origin xyz=\"{} {} {}\"/><mass value=\"{}\"/>\
         <inertia ixx=\"0.02\" ixy=\"0\" ixz=\"0\" iyy=\"0.03\" iyz=\"0\" izz=\"0.04\"/></inertial></link>\
         <joint name=\"lj\" type=\"fixed\"><parent link=\"tool\"/><child link=\"load\"/></joint></robot>",
        payload.com.x, payload.com.y, payload.com.z, payload.mass
    );
    let with_load = base.replace("</robot>", &extra);
    let spec = ChainSpec {
        base: None,
        tip: Some("tool".into()),
    };
    let mut a = Model::from_urdf_str_with(&base, &spec).unwrap();
    let b = Model::from_urdf_str_with(&with_load, &spec).unwrap();
    a.set_payload(&payload).unwrap();
    assert!((a.total_mass() - b.total_mass()).abs() < 1e-12);
    let mut da = Data::new(&a);
    let mut db = Data::new(&b);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..10 {
        let q = rand_vec(&mut rng, a.nv, 2.0);
        let qd = rand_vec(&mut rng, a.nv, 2.0);
        let qdd = rand_vec(&mut rng, a.nv, 2.0);
        let ta = rnea(&a, &mut da, &q, &qd, &qdd).to_vec();
        let tb = rnea(&b, &mut db, &q, &qd, &qdd).to_vec();
        for j in 0..a.nv {
            assert!(
                (ta[j] - tb[j]).abs() < 1e-11 * (1.0 + tb[j].abs()),
                "joint {j}: {} vs {}",
                ta[j],
                tb[j]
            );
        }
    }
    // removing the payload restores the original model
    a.set_payload(&Payload::default()).unwrap();
    let c = Model::from_urdf_str_with(&base, &spec).unwrap();
    assert!((a.total_mass() - c.total_mass()).abs() < 1e-14);
    assert!(
        a.set_payload(&Payload::point_mass(-1.0, Vector3::zeros()))
            .is_err()
    );
}

/// Four states at once ([`rnea4`]) against one at a time, on every model (general axes, a
/// prismatic joint, payloads, armature), with smooth and exact friction, some velocities exactly
/// zero (sign(0) = 0) and reused buffers.
#[test]
fn four_lane_rnea_equals_the_scalar_rnea() {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    for (name, mut model) in models() {
        let n = model.nv;
        let mut data = Data::new(&model);
        for friction in [
            Friction::Smooth {
                velocity_scale: 0.05,
            },
            Friction::Exact,
        ] {
            model.set_friction(friction).unwrap();
            for trial in 0..20 {
                let q = rand_vec(&mut rng, LANES * n, 3.0);
                let mut qd = rand_vec(&mut rng, LANES * n, 4.0);
                let qdd = rand_vec(&mut rng, LANES * n, 30.0);
                if trial % 2 == 0 {
                    for v in qd.iter_mut().step_by(3) {
                        *v = 0.0;
                    }
                }
                let mut tau = vec![f64::NAN; LANES * n];
                rnea4(&model, &mut data, &q, &qd, &qdd, &mut tau);
                for l in 0..LANES {
                    let r = l * n..(l + 1) * n;
                    let t = rnea(&model, &mut data, &q[r.clone()], &qd[r.clone()], &qdd[r]);
                    let scale = t.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                    for j in 0..n {
                        let e = (t[j] - tau[l * n + j]).abs();
                        assert!(
                            e <= 1e-12 * scale,
                            "{name} {friction:?} trial {trial} lane {l} joint {j}: {} vs {}",
                            tau[l * n + j],
                            t[j]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn repeated_calls_on_one_data_agree() {
    let model = Model::from_urdf_str(&random_urdf(4, 6)).unwrap();
    let mut data = Data::new(&model);
    let q = [0.1, -0.2, 0.05, 0.4, -0.5, 0.6];
    let qd = [0.3, 0.2, -0.1, 0.5, 0.1, -0.4];
    let qdd = [1.0, -1.0, 0.5, 0.2, 0.3, -0.6];
    let t1 = rnea(&model, &mut data, &q, &qd, &qdd).to_vec();
    let _ = aba(&model, &mut data, &q, &qd, &t1);
    compute_rnea_derivatives(&model, &mut data, &[0.0; 6], &[0.0; 6], &[0.0; 6]);
    let _ = crba(&model, &mut data, &qd);
    let t2 = rnea(&model, &mut data, &q, &qd, &qdd).to_vec();
    assert_eq!(t1, t2);
}

/// With exact (sign) friction the derivative with respect to q̇ is the viscous coefficient away from
/// q̇ = 0; checked against central differences at velocities bounded away from zero.
#[test]
fn derivatives_with_exact_friction_away_from_zero_velocity() {
    let mut model = Model::from_urdf_str(&random_urdf(8, 6)).unwrap();
    model.set_friction(Friction::Exact).unwrap();
    let mut data = Data::new(&model);
    let mut d2 = Data::new(&model);
    let q = [0.3, -0.2, 0.1, 0.7, -0.4, 0.9];
    let qd = [0.5, -0.6, 0.4, -0.8, 0.3, 0.7];
    let qdd = [1.0, 0.5, -0.5, 0.2, -1.0, 0.3];
    compute_rnea_derivatives(&model, &mut data, &q, &qd, &qdd);
    let h = 1e-6;
    let mut num = DMatrix::zeros(6, 6);
    for k in 0..6 {
        let (mut a, mut b) = (qd, qd);
        a[k] += h;
        b[k] -= h;
        let tp = rnea(&model, &mut d2, &q, &a, &qdd).to_vec();
        let tm = rnea(&model, &mut d2, &q, &b, &qdd).to_vec();
        for j in 0..6 {
            num[(j, k)] = (tp[j] - tm[j]) / (2.0 * h);
        }
    }
    let err = rel_err(&data.dtau_dqd, &num);
    assert!(err < 1e-6, "dtau_dqd with exact friction: rel {err:e}");
    assert!(model.coulomb.iter().any(|&c| c > 0.0) && model.viscous.iter().any(|&b| b > 0.0));
}

/// The mass matrix diagonal alone equals CRBA's diagonal bit for bit, on every model.
#[test]
fn the_mass_matrix_diagonal_is_crbas() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for (name, model) in models() {
        let n = model.nv;
        let mut data = Data::new(&model);
        let mut diag = vec![f64::NAN; n];
        for _ in 0..10 {
            let q = rand_vec(&mut rng, n, 3.0);
            tomp_dynamics::mass_matrix_diagonal(&model, &mut data, &q, &mut diag);
            let m = crba(&model, &mut data, &q).clone();
            for j in 0..n {
                assert_eq!(diag[j].to_bits(), m[(j, j)].to_bits(), "{name} joint {j}");
                assert!(diag[j] > 0.0);
            }
        }
    }
}
