//! Inverse dynamics of four states at once: the recursive Newton–Euler pass of [`crate::rnea`]
//! with every scalar replaced by four lanes, one state per lane.
//!
//! A planner checks a trajectory sample by sample: hundreds of independent RNEA calls on the same
//! model. The recursion has no branch that depends on the state (the joint kinds and axes are the
//! model's), so four states go through it in lock-step and each arithmetic operation becomes one
//! 4-wide vector operation (AVX2 where the CPU has it, checked at run time; two SSE2 halves
//! otherwise). The arithmetic is the scalar algorithm's, operation for operation, without fused
//! multiply-adds, so each lane equals [`crate::rnea`] of its state up to the summation order of a
//! few 3 x 3 products and a sine and cosine of four lanes ([`sin_cos4`](lanes::sin_cos4), within 1e-15 of the standard
//! library's) (tested to 1e-12 relative).
//!
//! Written by hand: `std::simd` is not stable, and nalgebra's SIMD scalars (simba's `AutoSimd`)
//! would need the whole model in lane types; four plain `[f64; 4]` lanes are what LLVM vectorises.

mod lanes;

pub use lanes::LANES;
use lanes::{Frame, X, XV, const_mul};

use crate::Data;
use crate::model::{JointKind, Model};
use tomp_simd::cpu_dispatch;

/// Lane buffers of [`rnea4`], kept in [`Data`].
#[derive(Clone, Debug, Default)]
pub(crate) struct BatchBuffers {
    f_n: Vec<XV>,
    f_f: Vec<XV>,
    r: Vec<Frame>,
    p: Vec<XV>,
}

impl BatchBuffers {
    pub(crate) fn new(n: usize) -> Self {
        BatchBuffers {
            f_n: vec![XV::default(); n],
            f_f: vec![XV::default(); n],
            r: vec![Frame::default(); n],
            p: vec![XV::default(); n],
        }
    }
}

/// Inverse dynamics of four states: `q`, `qd`, `qdd` hold four consecutive states of `nv`
/// values each (state-major, as a trajectory stores its samples), `tau` receives their four
/// torque vectors the same way. Each equals [`crate::rnea`] of its state (payload, armature and
/// friction included) to rounding.
///
/// # Panics
/// If a slice is not `4 nv` long.
pub fn rnea4(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
    batch(model, data, [q, qd, qdd], tau, None, Pass::Full);
}

/// [`rnea4`], and in `rigid` the same torques without friction: bit for bit what [`rnea4`]
/// gives for the model with [`crate::Friction::Off`] (up to the sign of a zero), from the same
/// pass (a planner that checks the torque with friction and splits it by time-scaling class
/// needs both).
///
/// # Panics
/// If a slice is not `4 nv` long.
pub fn rnea4_rigid(
    model: &Model,
    data: &mut Data,
    [q, qd, qdd]: [&[f64]; 3],
    tau: &mut [f64],
    rigid: &mut [f64],
) {
    assert_eq!(
        rigid.len(),
        LANES * model.nv,
        "rigid must hold {LANES} states"
    );
    batch(model, data, [q, qd, qdd], tau, Some(rigid), Pass::Full);
}

/// The gravity torques of four configurations `q` (state-major, as [`rnea4`]) into `tau`:
/// [`rnea4`] at zero velocity and acceleration (every friction model is zero at rest), with the
/// terms that are zero there left out (equal to it up to the sign of a zero).
///
/// # Panics
/// If a slice is not `4 nv` long.
pub fn gravity4(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) {
    batch(model, data, [q, q, q], tau, None, Pass::Gravity);
}

/// What a pass of [`batch`] computes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Inverse dynamics (plane frames where they apply).
    Full,
    /// Gravity only: velocities and accelerations taken as zero.
    Gravity,
    /// Inverse dynamics with every frame a full matrix (the reference of the tests).
    #[cfg(test)]
    General,
}

fn batch(
    model: &Model,
    data: &mut Data,
    [q, qd, qdd]: [&[f64]; 3],
    tau: &mut [f64],
    rigid: Option<&mut [f64]>,
    pass: Pass,
) {
    let n = model.nv;
    for (what, v) in [
        ("q", q.len()),
        ("qd", qd.len()),
        ("qdd", qdd.len()),
        ("tau", tau.len()),
    ] {
        assert_eq!(
            v,
            LANES * n,
            "{what} must hold {LANES} states of {n} values"
        );
    }
    if data.batch.f_n.len() != n {
        data.batch = BatchBuffers::new(n);
    }
    cpu_dispatch!(
        ["avx2"] => batch_avx2(model, &mut data.batch, [q, qd, qdd], tau, rigid, pass),
        batch_body(model, &mut data.batch, [q, qd, qdd], tau, rigid, pass)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn batch_avx2(
    model: &Model,
    b: &mut BatchBuffers,
    states: [&[f64]; 3],
    tau: &mut [f64],
    rigid: Option<&mut [f64]>,
    pass: Pass,
) {
    batch_body(model, b, states, tau, rigid, pass);
}

#[inline(always)]
fn batch_body(
    model: &Model,
    b: &mut BatchBuffers,
    states: [&[f64]; 3],
    tau: &mut [f64],
    rigid: Option<&mut [f64]>,
    pass: Pass,
) {
    match pass {
        Pass::Gravity => gravity4_body(model, b, states[0], tau),
        Pass::Full => rnea4_body(model, b, states, tau, rigid, false),
        #[cfg(test)]
        Pass::General => rnea4_body(model, b, states, tau, rigid, true),
    }
}

/// Joint `i` of the four states in `v` (`nv = n` values each).
#[inline(always)]
fn lane(v: &[f64], n: usize, i: usize) -> X {
    X([v[i], v[n + i], v[2 * n + i], v[3 * n + i]])
}

/// `(I_o w + h × v, m v - h × w)`: the body's spatial inertia times a motion.
#[inline(always)]
fn inertia_mul(inertia: &crate::spatial::SpatialInertia, w: &XV, v: &XV) -> (XV, XV) {
    (
        const_mul(&inertia.i_o, w) + XV::const_cross(&inertia.h, v),
        XV([v.0[0] * inertia.m, v.0[1] * inertia.m, v.0[2] * inertia.m])
            - XV::const_cross(&inertia.h, w),
    )
}

/// [`Model::friction_j`] of joint `i` at four velocities: the same operations in each lane.
#[inline(always)]
fn friction4(model: &Model, i: usize, qd: X) -> X {
    match model.friction {
        crate::Friction::Off => X::splat(0.0),
        crate::Friction::Exact => {
            qd * model.viscous[i] + X(qd.0.map(crate::model::sign0)) * model.coulomb[i]
        }
        crate::Friction::Smooth { .. } => X(qd.0.map(|v| model.friction_j(i, v))),
    }
}

/// The backward pass: body forces `buf.f_n`, `buf.f_f` (moment, force) projected on the joint
/// axes and carried to the parents. With `states = Some((qd, qdd))` each joint torque gets its
/// armature and friction terms (and `rigid`, if given, the torque without friction); without,
/// the torques are those at rest.
#[inline(always)]
fn backward(
    model: &Model,
    buf: &mut BatchBuffers,
    tau: &mut [f64],
    states: Option<(&[f64], &[f64])>,
    mut rigid: Option<&mut [f64]>,
) {
    let n = model.nv;
    for i in (0..n).rev() {
        let b = &model.bodies[i];
        let (fni, ffi) = (buf.f_n[i], buf.f_f[i]);
        let t = match b.kind {
            JointKind::Prismatic => ffi.dot_const(&b.axis),
            _ => fni.dot_const(&b.axis),
        };
        match (states, rigid.as_deref_mut()) {
            (None, _) => {
                for l in 0..LANES {
                    tau[l * n + i] = t.0[l];
                }
            }
            (Some((qd, qdd)), rigid) => {
                let a = lane(qdd, n, i) * model.armature[i];
                let full = t + (a + friction4(model, i, lane(qd, n, i)));
                for l in 0..LANES {
                    tau[l * n + i] = full.0[l];
                }
                if let Some(rigid) = rigid {
                    let r = t + a;
                    for l in 0..LANES {
                        rigid[l * n + i] = r.0[l];
                    }
                }
            }
        }
        if i > 0 {
            let r = &buf.r[i];
            let rf = r.mul(&ffi);
            buf.f_f[i - 1] += rf;
            buf.f_n[i - 1] += r.mul(&fni) + buf.p[i].cross(&rf);
        }
    }
}

#[inline(always)]
fn rnea4_body(
    model: &Model,
    buf: &mut BatchBuffers,
    [q, qd, qdd]: [&[f64]; 3],
    tau: &mut [f64],
    rigid: Option<&mut [f64]>,
    general: bool,
) {
    let n = model.nv;
    let zero = XV::default();
    let (mut w, mut v, mut dw) = (zero, zero, zero);
    let mut dv = XV::splat(&-model.gravity);
    for i in 0..n {
        let b = &model.bodies[i];
        let (r, p) = Frame::of(b, lane(q, n, i), general);
        let (qdi, qddi) = (lane(qd, n, i), lane(qdd, n, i));
        let aq = XV::scale(&b.axis, qdi);
        let mut wi = r.tr_mul(&w);
        let mut vi = r.tr_mul(&(v + w.cross(&p)));
        let mut dwi = r.tr_mul(&dw);
        let mut dvi = r.tr_mul(&(dv + dw.cross(&p)));
        match b.kind {
            JointKind::Prismatic => {
                vi += aq;
                dvi += XV::scale(&b.axis, qddi) + wi.cross(&aq);
            }
            _ => {
                wi += aq;
                dwi += XV::scale(&b.axis, qddi) + wi.cross(&aq);
                dvi += vi.cross(&aq);
            }
        }
        let inertia = &model.inertias[i];
        let (kn, kf) = inertia_mul(inertia, &wi, &vi);
        let (an, af) = inertia_mul(inertia, &dwi, &dvi);
        buf.f_n[i] = an + wi.cross(&kn) + vi.cross(&kf);
        buf.f_f[i] = af + wi.cross(&kf);
        buf.r[i] = r;
        buf.p[i] = p;
        (w, v, dw, dv) = (wi, vi, dwi, dvi);
    }
    backward(model, buf, tau, Some((qd, qdd)), rigid);
}

/// [`rnea4_body`] at zero velocity and acceleration: `w = v = dw = 0` all the way, so the
/// acceleration is gravity carried through the frames and each body's force is its weight
/// (`f_n = h × dv`, `f_f = m dv`).
#[inline(always)]
fn gravity4_body(model: &Model, buf: &mut BatchBuffers, q: &[f64], tau: &mut [f64]) {
    let n = model.nv;
    let mut dv = XV::splat(&-model.gravity);
    for i in 0..n {
        let b = &model.bodies[i];
        let (r, p) = Frame::of(b, lane(q, n, i), false);
        let dvi = r.tr_mul(&dv);
        let inertia = &model.inertias[i];
        buf.f_n[i] = XV::const_cross(&inertia.h, &dvi);
        buf.f_f[i] = XV([
            dvi.0[0] * inertia.m,
            dvi.0[1] * inertia.m,
            dvi.0[2] * inertia.m,
        ]);
        buf.r[i] = r;
        buf.p[i] = p;
        dv = dvi;
    }
    backward(model, buf, tau, None, None);
}

#[cfg(test)]
mod tests {
    use super::lanes::sin_cos4;
    use super::*;
    use crate::{Friction, Payload};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A chain of revolute joints about the given axes with zero-`rpy` origins (every joint a
    /// plane-frame joint), a prismatic joint in the middle, viscous and Coulomb friction.
    fn plane_chain(axes: &[&str]) -> String {
        let mut s = String::from("<robot name=\"plane\">\n<link name=\"l0\"/>\n");
        for (i, axis) in axes.iter().enumerate() {
            let kind = if i == 2 { "prismatic" } else { "revolute" };
            let (a, b) = (i + 1, 0.03 * (i as f64 + 1.0));
            s += &format!(
                "<link name=\"l{a}\"><inertial><origin xyz=\"{b} -0.02 0.05\" rpy=\"0 0 0\"/>\
                 <mass value=\"{}\"/><inertia ixx=\"0.03\" ixy=\"0.001\" ixz=\"-0.002\" \
                 iyy=\"0.04\" iyz=\"0.003\" izz=\"0.05\"/></inertial></link>\n\
                 <joint name=\"j{a}\" type=\"{kind}\"><parent link=\"l{i}\"/>\
                 <child link=\"l{a}\"/><origin xyz=\"0.1 {b} 0.2\" rpy=\"0 0 0\"/>\
                 <axis xyz=\"{axis}\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" \
                 velocity=\"3\"/><dynamics damping=\"0.4\" friction=\"1.5\"/></joint>\n",
                1.0 + i as f64
            );
        }
        s + "</robot>"
    }

    fn plane_models() -> Vec<(&'static str, crate::Model)> {
        let irb = include_str!("../../../fixtures/robots/irb1100_4_058.urdf");
        let axes = [
            "1 0 0", "0 1 0", "0 0 1", "-1 0 0", "0 -1 0", "0 0 -1", "0 0 1",
        ];
        let mut out = vec![
            ("irb1100", crate::Model::from_urdf_str(irb).unwrap()),
            (
                "plane chain",
                crate::Model::from_urdf_str(&plane_chain(&axes)).unwrap(),
            ),
        ];
        let mut with_payload = out[0].1.clone();
        with_payload
            .set_payload(&Payload::point_mass(
                3.0,
                crate::spatial::V3::new(0.05, -0.1, 0.08),
            ))
            .unwrap();
        out.push(("irb1100 + payload", with_payload));
        out
    }

    fn states(rng: &mut ChaCha8Rng, n: usize, a: f64) -> Vec<f64> {
        (0..LANES * n).map(|_| rng.random_range(-a..a)).collect()
    }

    /// Same values, a zero of either sign counting as equal (`==` on f64).
    fn assert_same(what: &str, a: &[f64], b: &[f64]) {
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(x == y, "{what}[{k}]: {x:e} vs {y:e}");
        }
    }

    /// The plane frames against the full matrices of `rot_about`, bit for bit, on models whose
    /// joints all have them (every positive and negative coordinate axis, a prismatic joint,
    /// the IRB 1100 with and without a payload), with each friction model.
    #[test]
    fn plane_frames_equal_the_full_rotation_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (name, mut model) in plane_models() {
            let n = model.nv;
            let planes = model
                .bodies
                .iter()
                .filter(|b| b.plane_axis.is_some())
                .count();
            assert!(
                planes + 1 >= n,
                "{name}: {planes} plane-frame joints of {n}"
            );
            let mut data = Data::new(&model);
            for friction in [Friction::Exact, Friction::Off] {
                model.set_friction(friction).unwrap();
                for _ in 0..50 {
                    let (q, qd, qdd) = (
                        states(&mut rng, n, 3.0),
                        states(&mut rng, n, 4.0),
                        states(&mut rng, n, 30.0),
                    );
                    let (mut fast, mut general) = (vec![0.0; LANES * n], vec![0.0; LANES * n]);
                    rnea4(&model, &mut data, &q, &qd, &qdd, &mut fast);
                    batch(
                        &model,
                        &mut data,
                        [&q, &qd, &qdd],
                        &mut general,
                        None,
                        Pass::General,
                    );
                    assert_same(name, &fast, &general);
                    assert!(fast.iter().all(|t| t.is_finite() && *t != 0.0));
                }
            }
        }
    }

    /// `rnea4_rigid`: the torques of `rnea4`, and the rigid part equal to `rnea4` of the model
    /// without friction; `gravity4` equal to `rnea4` at rest.
    #[test]
    fn rigid_part_and_gravity_equal_the_full_pass() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for (name, mut model) in plane_models() {
            let n = model.nv;
            let mut rigid_model = model.clone();
            rigid_model.set_friction(Friction::Off).unwrap();
            model.set_friction(Friction::Exact).unwrap();
            let mut data = Data::new(&model);
            let zeros = vec![0.0; LANES * n];
            for _ in 0..50 {
                let (q, qd, qdd) = (
                    states(&mut rng, n, 3.0),
                    states(&mut rng, n, 4.0),
                    states(&mut rng, n, 30.0),
                );
                let mut buf = [0, 1, 2, 3, 4].map(|_| vec![f64::NAN; LANES * n]);
                let [tau, rigid, tau_ref, rigid_ref, gravity] = &mut buf;
                rnea4_rigid(&model, &mut data, [&q, &qd, &qdd], tau, rigid);
                rnea4(&model, &mut data, &q, &qd, &qdd, tau_ref);
                rnea4(&rigid_model, &mut data, &q, &qd, &qdd, rigid_ref);
                assert_same(name, tau, tau_ref);
                assert_same(name, rigid, rigid_ref);
                assert!(
                    tau.iter().zip(rigid.iter()).any(|(a, b)| a != b),
                    "{name}: no friction"
                );
                gravity4(&rigid_model, &mut data, &q, gravity);
                rnea4(&rigid_model, &mut data, &q, &zeros, &zeros, rigid_ref);
                assert_same(name, gravity, rigid_ref);
                // At rest the friction model adds nothing either.
                gravity4(&model, &mut data, &q, rigid);
                assert_same(name, gravity, rigid);
            }
        }
    }

    /// Against the standard library on a dense grid over ±40 rad, at the multiples of π/4 (the
    /// reduction's boundaries) and their neighbours, and past the reduced range.
    #[test]
    fn four_lane_sin_cos_matches_the_standard_library() {
        let mut xs: Vec<f64> = (-400_000..=400_000).map(|i| i as f64 * 1e-4).collect();
        for k in -200..=200 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([b, b.next_up(), b.next_down(), b + 1e-9, b - 1e-9]);
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            3e4,
            -7.5e4,
            2e5,
            -3e7,
            f64::INFINITY,
            f64::NAN,
        ]);
        while !xs.len().is_multiple_of(LANES) {
            xs.push(0.5);
        }
        let mut worst = 0.0f64;
        for ch in xs.chunks(LANES) {
            let (s, c) = sin_cos4(X([ch[0], ch[1], ch[2], ch[3]]));
            for (l, &x) in ch.iter().enumerate() {
                let (es, ec) = x.sin_cos();
                if !x.is_finite() {
                    assert!(s.0[l].is_nan() && c.0[l].is_nan());
                    continue;
                }
                let e = (s.0[l] - es).abs().max((c.0[l] - ec).abs());
                worst = worst.max(e);
                assert!(
                    e <= 1e-15,
                    "x = {x}: ({}, {}) against ({es}, {ec})",
                    s.0[l],
                    c.0[l]
                );
            }
        }
        assert!(
            worst > 0.0,
            "an exact match everywhere would mean the test compares a function with itself"
        );
    }
}
