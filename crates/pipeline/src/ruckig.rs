//! The kinematic baseline of the paper's comparison: Ruckig (rsruckig) with fixed velocity,
//! acceleration and jerk limits, time-synchronised over the joints.
//!
//! A kinematic planner knows nothing of the payload or the dynamics, so its acceleration limits
//! are a compromise. Tuning, as the paper describes it:
//! 1. Worst case: axis 1 turns 180 deg with the arm stretched horizontally
//!    ([`worst_case_pose`]) and the heaviest payload. The acceleration limits are
//!    `c * a_ref` with `a_ref_j = tau_max_j / M_jj(q_stretched, heaviest payload)` (the
//!    acceleration each motor could give its own joint alone, gravity ignored); the largest `c`
//!    whose worst-case motion stays within the torque margin (5 %) is found by bisection.
//! 2. Adjusted: from there `c` is moved (bisection again) to the largest value whose mean
//!    per-trajectory violation over the test queries is within the margin. The paper raised it;
//!    when the axis-1 worst case is not conservative for the gravity-loaded axes 2 and 3, the
//!    search goes down instead.
//!
//! Velocity limits are the robot's, jerk limits the ground truth's (so both planners share the
//! jerk bound). The torque of a Ruckig trajectory is computed with the same model, payload and
//! 250 Hz sampling as the learned planner's check.

use crate::error::{PipelineError, Result};
use rsruckig::prelude::*;
use std::time::Instant;
use tomp_dynamics::{Data, Model, Payload, crba, rnea};

/// Per-joint limits of the kinematic planner (rad/s, rad/s^2, rad/s^3).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// Velocity limits, one per joint (rad/s).
    pub velocity: Vec<f64>,
    /// Acceleration limits, one per joint (rad/s^2).
    pub acceleration: Vec<f64>,
    /// Jerk limits, one per joint (rad/s^3).
    pub jerk: Vec<f64>,
}

/// One Ruckig plan and its torque check.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    /// Motion duration (s).
    pub duration: f64,
    /// Peak |tau_j| / tau_max_j over the samples.
    pub peak_utilization: f64,
    /// Time spent in Ruckig's `calculate` (µs), without the torque check.
    pub compute_us: f64,
}

/// A reusable Ruckig planner with a torque checker.
pub struct Baseline {
    otg: Ruckig<0, ThrowErrorHandler>,
    input: InputParameter<0>,
    traj: Trajectory<0>,
    model: Model,
    data: Data,
    tau_max: Vec<f64>,
    dt: f64,
    q: DataArrayOrVec<f64, 0>,
    qd: DataArrayOrVec<f64, 0>,
    qdd: DataArrayOrVec<f64, 0>,
}

impl Baseline {
    /// A planner for `model` (its friction model is the one torques are checked with), sampled
    /// at `dt` (s) for the torque check.
    pub fn new(model: &Model, limits: &Limits, dt: f64) -> Self {
        let d = model.nv;
        let mut b = Baseline {
            otg: Ruckig::new(Some(d), dt),
            input: InputParameter::new(Some(d)),
            traj: Trajectory::new(Some(d)),
            model: model.clone(),
            data: Data::new(model),
            tau_max: model.effort_limit.clone(),
            dt,
            q: DataArrayOrVec::new(Some(d), 0.0),
            qd: DataArrayOrVec::new(Some(d), 0.0),
            qdd: DataArrayOrVec::new(Some(d), 0.0),
        };
        b.set_limits(limits);
        b
    }

    /// Replaces the limits.
    pub fn set_limits(&mut self, l: &Limits) {
        for j in 0..self.model.nv {
            self.input.max_velocity[j] = l.velocity[j];
            self.input.max_acceleration[j] = l.acceleration[j];
            self.input.max_jerk[j] = l.jerk[j];
        }
    }

    /// Plans rest to rest from `q0` to `q1` carrying `payload` and checks the torque at every
    /// sample (and at the end time).
    pub fn plan(&mut self, q0: &[f64], q1: &[f64], payload: &Payload) -> Result<Outcome> {
        let d = self.model.nv;
        for j in 0..d {
            self.input.current_position[j] = q0[j];
            self.input.target_position[j] = q1[j];
            self.input.current_velocity[j] = 0.0;
            self.input.current_acceleration[j] = 0.0;
            self.input.target_velocity[j] = 0.0;
            self.input.target_acceleration[j] = 0.0;
        }
        let t0 = Instant::now();
        self.otg
            .calculate(&self.input, &mut self.traj)
            .map_err(|e| PipelineError::Invalid(format!("ruckig: {e}")))?;
        let compute_us = t0.elapsed().as_secs_f64() * 1e6;
        let duration = self.traj.get_duration();
        self.model.set_payload(payload)?;
        let n = (duration / self.dt).ceil() as usize;
        let mut peak = 0.0f64;
        for k in 0..=n {
            let t = (k as f64 * self.dt).min(duration);
            let mut section = None;
            self.traj.at_time(
                t,
                &mut Some(&mut self.q),
                &mut Some(&mut self.qd),
                &mut Some(&mut self.qdd),
                &mut None,
                &mut section,
            );
            let tau = rnea(&self.model, &mut self.data, &self.q, &self.qd, &self.qdd);
            for (t, lim) in tau.iter().zip(&self.tau_max) {
                peak = peak.max(t.abs() / lim);
            }
        }
        Ok(Outcome {
            duration,
            peak_utilization: peak,
            compute_us,
        })
    }
}

/// The worst-case pose of the tuning: the arm stretched out as far from axis 1 as its joints
/// allow, i.e. the pose that maximises axis 1's inertia `M_00(q)` with `payload`. Found for any
/// arm, with no kinematic family assumed, by coordinate ascent over joints 2.. (sweeps of a
/// 2.5 deg grid over each joint's range until no sweep improves) from 25 starts (zero and 24
/// seeded random poses; one start alone stops in local maxima such as the arm stretched
/// backwards over a joint limit): on the IRB 1100 the arm stretched horizontally backwards (axis 2
/// -90 deg, axis 3 -87.5 deg), on the UR5e shoulder and elbow at 0 with the wrist bent outwards.
/// About 10^5 CRBAs (0.1 s), once per tuning.
pub fn worst_case_pose(model: &Model, payload: &Payload) -> Result<Vec<f64>> {
    let mut m = model.clone();
    m.set_payload(payload)?;
    let mut data = Data::new(&m);
    let n = m.nv;
    let step = 2.5f64.to_radians();
    let range = |j: usize| {
        let lo = m.lower[j].max(-std::f64::consts::PI);
        let hi = m.upper[j].min(std::f64::consts::PI);
        (lo, hi)
    };
    // A small deterministic generator (splitmix64): the pose must not depend on a crate's RNG.
    let mut state = 0x0005_eed0_fa11_u64;
    let mut uniform = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut best_q = Vec::new();
    let mut best = f64::NEG_INFINITY;
    for start in 0..25 {
        let mut q: Vec<f64> = (0..n)
            .map(|j| {
                let (lo, hi) = range(j);
                if start == 0 || j == 0 {
                    0.0f64.clamp(lo, hi)
                } else {
                    lo + uniform() * (hi - lo)
                }
            })
            .collect();
        let mut value = crba(&m, &mut data, &q)[(0, 0)];
        for _ in 0..10 {
            let before = value;
            for j in 1..n {
                let (lo, hi) = range(j);
                let mut arg = q[j];
                for i in (lo / step).ceil() as i64..=(hi / step).floor() as i64 {
                    q[j] = i as f64 * step;
                    let v = crba(&m, &mut data, &q)[(0, 0)];
                    if v > value * (1.0 + 1e-9) {
                        (value, arg) = (v, q[j]);
                    }
                }
                q[j] = arg;
            }
            if value <= before * (1.0 + 1e-9) {
                break;
            }
        }
        if value > best * (1.0 + 1e-9) {
            (best, best_q) = (value, q);
        }
    }
    // Joints that do not matter (a flange turn under a point payload) go back to zero.
    for j in 1..n {
        let keep = best_q[j];
        best_q[j] = 0.0f64.clamp(range(j).0, range(j).1);
        if crba(&m, &mut data, &best_q)[(0, 0)] < best * (1.0 - 1e-9) {
            best_q[j] = keep;
        }
    }
    Ok(best_q)
}

/// `a_ref_j = tau_max_j / M_jj(q, payload)`.
pub fn reference_accelerations(model: &Model, q: &[f64], payload: &Payload) -> Result<Vec<f64>> {
    let mut m = model.clone();
    m.set_payload(payload)?;
    let mut data = Data::new(&m);
    let mass = crba(&m, &mut data, q);
    Ok((0..m.nv)
        .map(|j| m.effort_limit[j] / mass[(j, j)])
        .collect())
}

/// The result of [`tune`].
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Tuning {
    /// Reference accelerations `a_ref` (rad/s^2).
    pub reference_accelerations: Vec<f64>,
    /// Scale of the worst-case stage.
    pub worst_case_scale: f64,
    /// Peak violation of the worst-case motion at that scale (%).
    pub worst_case_violation_pct: f64,
    /// Final scale (the largest whose mean violation over the queries is within the margin).
    pub scale: f64,
    /// The final limits.
    pub limits: Limits,
}

/// Tunes the acceleration limits as described in the module docs. `queries` are
/// `(q_start, q_goal, payload)`; `margin` is the allowed violation (0.05).
pub fn tune(
    model: &Model,
    velocity: &[f64],
    jerk: &[f64],
    heaviest: &Payload,
    queries: &[(Vec<f64>, Vec<f64>, Payload)],
    margin: f64,
    dt: f64,
) -> Result<Tuning> {
    let q_ref = worst_case_pose(model, heaviest)?;
    let a_ref = reference_accelerations(model, &q_ref, heaviest)?;
    let limits_at = |c: f64| Limits {
        velocity: velocity.to_vec(),
        acceleration: a_ref.iter().map(|a| a * c).collect(),
        jerk: jerk.to_vec(),
    };
    let mut b = Baseline::new(model, &limits_at(1.0), dt);
    // Stage 1: axis 1 by 180 deg (centred on the pose), stretched, heaviest payload.
    let mut q0 = q_ref.clone();
    let mut q1 = q_ref.clone();
    q0[0] = -std::f64::consts::FRAC_PI_2;
    q1[0] = std::f64::consts::FRAC_PI_2;
    let worst = |b: &mut Baseline, c: f64| -> Result<f64> {
        b.set_limits(&limits_at(c));
        Ok(b.plan(&q0, &q1, heaviest)?.peak_utilization - 1.0)
    };
    let allowed = margin;
    let (mut lo, mut hi) = (1e-3, 1.0);
    while worst(&mut b, hi)? <= allowed && hi < 1e3 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if worst(&mut b, mid)? <= allowed {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi / lo < 1.0 + 1e-4 {
            break;
        }
    }
    let c_worst = lo;
    let worst_violation = worst(&mut b, c_worst)?;
    // Stage 2: the largest scale whose mean violation over the queries is within the margin
    // (raised from the worst case when that is conservative, lowered when it is not: the
    // worst case of axis 1 says nothing about the gravity-loaded axes 2 and 3).
    let mean_violation = |b: &mut Baseline, c: f64| -> Result<f64> {
        b.set_limits(&limits_at(c));
        let mut s = 0.0;
        for (a, z, p) in queries {
            s += (b.plan(a, z, p)?.peak_utilization - 1.0).max(0.0);
        }
        Ok(s / queries.len().max(1) as f64)
    };
    let (mut lo, mut hi) = (c_worst, c_worst);
    if mean_violation(&mut b, c_worst)? <= allowed {
        while mean_violation(&mut b, hi)? <= allowed && hi < 1e3 * c_worst {
            lo = hi;
            hi *= 2.0;
        }
    } else {
        while mean_violation(&mut b, lo)? > allowed && lo > 1e-3 * c_worst {
            hi = lo;
            lo *= 0.5;
        }
    }
    for _ in 0..30 {
        if hi / lo < 1.0 + 1e-3 {
            break;
        }
        let mid = (lo * hi).sqrt();
        if mean_violation(&mut b, mid)? <= allowed {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let limits = limits_at(lo);
    Ok(Tuning {
        reference_accelerations: a_ref,
        worst_case_scale: c_worst,
        worst_case_violation_pct: 100.0 * worst_violation.max(0.0),
        scale: lo,
        limits,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> Model {
        let path = format!(
            "{}/../../fixtures/robots/{name}",
            env!("CARGO_MANIFEST_DIR")
        );
        Model::from_urdf_file(path).expect("fixture")
    }

    fn robot() -> Model {
        fixture("irb1100_4_058.urdf")
    }

    #[test]
    fn worst_case_pose_maximises_the_base_inertia_on_any_arm() {
        // Against the stretched poses a user would pick by hand for each family, and random poses.
        let p = Payload::point_mass(3.0, nalgebra::Vector3::zeros());
        let h = std::f64::consts::FRAC_PI_2;
        for (name, by_hand) in [
            ("irb1100_4_058.urdf", vec![0.0, h, -h, 0.0, 0.0, 0.0]),
            ("ur5e.urdf", vec![0.0; 6]),
            (
                "franka_panda_dh.urdf",
                vec![0.0, h, 0.0, -0.07, 0.0, h, 0.0],
            ),
        ] {
            let m = fixture(name);
            let q = worst_case_pose(&m, &p).unwrap();
            let mut mp = m.clone();
            mp.set_payload(&p).unwrap();
            let mut data = Data::new(&mp);
            let mut m00 = |q: &[f64]| crba(&mp, &mut data, q)[(0, 0)];
            let found = m00(&q);
            let hand: Vec<f64> = by_hand
                .iter()
                .enumerate()
                .map(|(j, v)| v.clamp(m.lower[j], m.upper[j]))
                .collect();
            assert!(
                found >= m00(&hand) * (1.0 - 1e-9),
                "{name}: {found} < {}",
                m00(&hand)
            );
            let mut rng = 0x9e3779b97f4a7c15u64;
            for _ in 0..200 {
                let r: Vec<f64> = (0..m.nv)
                    .map(|j| {
                        rng = rng
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let u = (rng >> 11) as f64 / (1u64 << 53) as f64;
                        m.lower[j] + u * (m.upper[j] - m.lower[j])
                    })
                    .collect();
                assert!(
                    found >= m00(&r) * 0.999,
                    "{name}: a random pose has more base inertia"
                );
            }
            assert!(
                q.iter()
                    .enumerate()
                    .all(|(j, v)| (m.lower[j]..=m.upper[j]).contains(v))
            );
        }
    }

    #[test]
    fn stretched_pose_is_horizontal() {
        // Tool and axis 2 at about the same height, tool far out: the arm is stretched out.
        let m = robot();
        let q = worst_case_pose(&m, &Payload::point_mass(4.0, nalgebra::Vector3::zeros())).unwrap();
        let mut data = Data::new(&m);
        let tool = tomp_dynamics::tool_pose(&m, &mut data, &q);
        let shoulder = m.joint_placement(1).translation.vector;
        assert!(
            (tool.translation.z - shoulder.z).abs() < 0.1,
            "tool z {} vs shoulder z {}",
            tool.translation.z,
            shoulder.z
        );
        let reach = tool.translation.x.hypot(tool.translation.y);
        assert!(reach > 0.45, "tool {:?}", tool.translation);
    }

    #[test]
    fn ruckig_duration_grows_as_limits_shrink_and_torque_follows() {
        let m = robot();
        let v = m.velocity_limit.clone();
        let j = vec![5000.0; 6];
        let q0 = vec![-1.0, 0.2, 0.1, 0.0, 1.2, 0.0];
        let q1 = vec![1.0, 0.4, -0.2, 0.0, 1.0, 0.5];
        let p = Payload::point_mass(2.0, nalgebra::Vector3::zeros());
        let mut out = Vec::new();
        for c in [0.25, 0.5, 1.0] {
            let lim = Limits {
                velocity: v.clone(),
                acceleration: vec![20.0 * c; 6],
                jerk: j.clone(),
            };
            let mut b = Baseline::new(&m, &lim, 0.004);
            out.push(b.plan(&q0, &q1, &p).unwrap());
        }
        assert!(out[0].duration > out[1].duration && out[1].duration > out[2].duration);
        assert!(out[0].peak_utilization < out[2].peak_utilization);
        // Rest to rest between the two poses: at least the velocity-limited time of axis 1.
        assert!(out[2].duration >= 2.0 / v[0]);
    }

    #[test]
    fn tuning_meets_its_own_criteria() {
        let m = robot();
        let heavy = Payload::point_mass(4.0, nalgebra::Vector3::zeros());
        let queries: Vec<(Vec<f64>, Vec<f64>, Payload)> = (0..6)
            .map(|k| {
                let s = k as f64 / 5.0;
                (
                    vec![-1.4 + 0.1 * s, 0.1, 0.2, 0.0, 1.1, 0.0],
                    vec![1.4, 0.3 - 0.2 * s, 0.0, 0.0, 1.3, 0.2],
                    Payload::point_mass(4.0 * s, nalgebra::Vector3::zeros()),
                )
            })
            .collect();
        let t = tune(
            &m,
            &m.velocity_limit.clone(),
            &[5000.0; 6],
            &heavy,
            &queries,
            0.05,
            0.004,
        )
        .unwrap();
        assert!(t.worst_case_violation_pct <= 5.0 + 1e-9);
        let mut b = Baseline::new(&m, &t.limits, 0.004);
        let mean = queries
            .iter()
            .map(|(a, z, p)| (b.plan(a, z, p).unwrap().peak_utilization - 1.0).max(0.0))
            .sum::<f64>()
            / queries.len() as f64;
        assert!(mean <= 0.05 + 1e-9, "mean violation {mean}");
    }
}
