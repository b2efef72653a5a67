//! Helpers shared by the closed-form tests: the fixture robots and the jerk-limited ramp.

#![allow(dead_code)]

use tomp_dynamics::{Data, Model, rnea};

pub fn fixture(file: &str) -> Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/robots")
        .join(file);
    Model::from_urdf_file(path).expect("fixture robot")
}

/// Jerk-only ramp from rest to the velocity `v` (jerk `+J` on `[0, t1]`, `-J` on `[t1, 2 t1]`,
/// `t1 = sqrt(v / J)`): position, velocity and acceleration at `t` (clamped to the ramp).
pub fn ramp(v: f64, jerk: f64, t: f64) -> (f64, f64, f64) {
    let t1 = (v / jerk).sqrt();
    let t = t.clamp(0.0, 2.0 * t1);
    if t <= t1 {
        (jerk * t.powi(3) / 6.0, jerk * t * t / 2.0, jerk * t)
    } else {
        let s = t - t1;
        let (q1, v1, a1) = (jerk * t1.powi(3) / 6.0, jerk * t1 * t1 / 2.0, jerk * t1);
        (
            q1 + v1 * s + a1 * s * s / 2.0 - jerk * s.powi(3) / 6.0,
            v1 + a1 * s - jerk * s * s / 2.0,
            a1 - jerk * s,
        )
    }
}

/// The largest torque utilisation (every joint, 1 kHz) of joint `j` following `profile`
/// (offset from `q0[j]`, velocity, acceleration at `t`) over `[0, total]`, the others at rest.
pub fn profile_torque(
    model: &Model,
    q0: &[f64],
    j: usize,
    total: f64,
    profile: impl Fn(f64) -> (f64, f64, f64),
) -> f64 {
    let mut data = Data::new(model);
    let n = model.nv;
    let (mut q, mut qd, mut qdd) = (q0.to_vec(), vec![0.0; n], vec![0.0; n]);
    let mut peak = 0.0f64;
    let steps = (total / 1e-3).ceil() as usize;
    for i in 0..=steps {
        let (p, pv, pa) = profile((i as f64 * 1e-3).min(total));
        q[j] = q0[j] + p;
        qd[j] = pv;
        qdd[j] = pa;
        let tau = rnea(model, &mut data, &q, &qd, &qdd);
        for (t, l) in tau.iter().zip(&model.effort_limit) {
            peak = peak.max(t.abs() / l);
        }
    }
    peak
}
