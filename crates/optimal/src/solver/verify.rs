//! The sampled check of a trajectory against every limit, and the local tightening of the knot
//! limits next to the intervals that fail it.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

use super::{Check, Workspace};
use crate::{RobotDynamics, Settings, Trajectory};

impl Workspace {
    /// Samples the current iterate at `check_dt` and at interval midpoints and velocity extrema;
    /// tightens the knot limits next to every failing interval. Returns whether anything was
    /// tightened.
    pub(super) fn sampled_check<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        settings: &Settings,
    ) -> (Check, bool) {
        let traj = self.trajectory(&self.goal_vec());
        let (check, per) = self.sampled_check_only(dynamics, settings, &traj);
        if check.passed {
            return (check, false);
        }
        let n = self.nv;
        let tol = settings.check_tolerance;
        let mut any = false;
        for (k, row) in per.iter().enumerate() {
            for j in 0..n {
                let (tu, vu, phi, plo) = row[j];
                if tu > tol {
                    // Tighten both knots below what they carry now: a knot row that is not
                    // active would not move the interior peak otherwise (a reversal inside the
                    // interval, where the exact Coulomb term jumps, peaks between the knots).
                    // The first interval of a moving start has one knot fixed by the start
                    // state: the other carries the whole correction, tightened by the cube of
                    // the excess (measured: a Panda start at 97 % of its torque limit peaking at
                    // 1.004 a quarter into the first interval still failed after six refinements
                    // with the plain factor).
                    let tu_k = if self.moving && k == 0 {
                        tu * tu * tu
                    } else {
                        tu
                    };
                    for kk in [k, k + 1] {
                        let i = kk * n + j;
                        let carried = self.knot_util[i].max(0.5);
                        self.tau_fac[i] = self.tau_fac[i].min(carried) / tu_k * (1.0 - 2e-4);
                    }
                    any = true;
                }
                if vu > tol {
                    for kk in [k, k + 1] {
                        self.vel_fac[kk * n + j] *= (1.0 / vu) * (1.0 - 2e-4);
                    }
                    any = true;
                }
                if phi > 0.0 {
                    for kk in [k, k + 1] {
                        self.pos_hi[kk * n + j] -= 1.5 * phi + 1e-6;
                    }
                    any = true;
                }
                if plo > 0.0 {
                    for kk in [k, k + 1] {
                        self.pos_lo[kk * n + j] += 1.5 * plo + 1e-6;
                    }
                    any = true;
                }
            }
        }
        (check, any)
    }

    pub(super) fn goal_vec(&self) -> Vec<f64> {
        (0..self.nv).map(|j| self.q_start[j] + self.dq[j]).collect()
    }

    /// The check itself; also returns per interval and joint (scaled torque utilisation,
    /// velocity utilisation, excess over the upper and under the lower position limit).
    #[allow(clippy::type_complexity)]
    pub(super) fn sampled_check_only<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        settings: &Settings,
        traj: &Trajectory,
    ) -> (Check, Vec<Vec<(f64, f64, f64, f64)>>) {
        let n = self.nv;
        let big_n = self.big_n;
        let t = traj.duration;
        let h = t / big_n as f64;
        let lower = dynamics.lower().to_vec();
        let upper = dynamics.upper().to_vec();
        let effort = dynamics.effort_limit().to_vec();
        let s = settings.torque_scale;
        let mut per = vec![vec![(0.0f64, 0.0f64, 0.0f64, 0.0f64); n]; big_n];
        let mut c = Check {
            min_position_margin: f64::INFINITY,
            ..Default::default()
        };
        c.friction = dynamics.friction_model();
        c.rate_hz = 1.0 / settings.check_dt;
        let dt = settings.check_dt;
        // Check points of an interval: (time offset, joint whose velocity reverses there or
        // NONE, sign of that joint's velocity to evaluate the exact friction with).
        const NONE: usize = usize::MAX;
        let mut times: Vec<(f64, usize, f64)> = Vec::new();
        for k in 0..big_n {
            let ta = k as f64 * h;
            let last = k + 1 == big_n;
            times.clear();
            // The knot at the start of the interval (the end of the motion with the last one;
            // the knots themselves are exact, so no round-off decides a sign there).
            times.push((0.0, NONE, 0.0));
            times.push((0.5 * h, NONE, 0.0));
            if last {
                times.push((h, NONE, 0.0));
            }
            let mut i = (ta / dt).ceil() as usize;
            while (i as f64) * dt < ta + h {
                let tau = i as f64 * dt - ta;
                if tau > 0.0 {
                    times.push((tau, NONE, 0.0));
                }
                i += 1;
            }
            for j in 0..n {
                let i0 = k * n + j;
                let (v0, a0, jk) = (traj.qd[i0], traj.qdd[i0], traj.jerk[i0]);
                if jk != 0.0 {
                    let tau = -a0 / jk;
                    if tau > 0.0 && tau < h {
                        times.push((tau, NONE, 0.0));
                    }
                }
                c.peak_jerk_utilization = c
                    .peak_jerk_utilization
                    .max(jk.abs() / settings.jerk_limit_of(j));
                // Velocity reversals: the exact Coulomb torque jumps there, so both one-sided
                // limits are checked (only the side after the start and before the goal at the
                // ends of the motion: at the goal the joint rests; a start at zero velocity that
                // accelerates is checked on the side it moves to, and a start in motion is a
                // knot with its own velocity's exact sign, no reversal).
                let (roots, count) = velocity_roots(v0, a0, jk, h);
                for &(tau, before, after) in &roots[..count] {
                    let at_start = k == 0 && tau == 0.0;
                    let at_goal = last && tau == h;
                    if before != 0.0 && !at_start {
                        times.push((tau, j, before));
                    }
                    if after != 0.0 && !at_goal {
                        times.push((tau, j, after));
                    }
                }
            }
            for &(tau, jr, side) in &times {
                // Evaluate on interval k explicitly; the knots use their stored values.
                for j in 0..n {
                    let i0 = k * n + j;
                    let jk = traj.jerk[i0];
                    if tau == 0.0 || (last && tau == h) {
                        let kk = if tau == 0.0 { k } else { k + 1 };
                        self.s_q[j] = traj.q[kk * n + j];
                        self.s_qd[j] = traj.qd[kk * n + j];
                        self.s_qdd[j] = traj.qdd[kk * n + j];
                    } else {
                        self.s_q[j] = traj.q[i0]
                            + tau * (traj.qd[i0] + tau * (traj.qdd[i0] / 2.0 + tau * jk / 6.0));
                        self.s_qd[j] = traj.qd[i0] + tau * (traj.qdd[i0] + tau * jk / 2.0);
                        self.s_qdd[j] = traj.qdd[i0] + tau * jk;
                    }
                }
                if jr != NONE {
                    // The one-sided limit: zero speed, the friction sign of that side.
                    self.s_qd[jr] = side * REVERSAL_SPEED;
                }
                dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
                c.samples += 1;
                let knot = if jr != NONE {
                    None
                } else if tau == 0.0 {
                    Some(k)
                } else if last && tau == h {
                    Some(k + 1)
                } else {
                    None
                };
                for j in 0..n {
                    let tu = self.s_tau[j].abs() / (s * effort[j]);
                    let tu = if tu.is_nan() { f64::INFINITY } else { tu };
                    if let Some(kk) = knot {
                        self.knot_util[kk * n + j] = tu;
                    }
                    let vu = self.s_qd[j].abs() / self.vmax[j];
                    let e = &mut per[k][j];
                    e.0 = e.0.max(tu);
                    e.1 = e.1.max(vu);
                    e.2 = e.2.max(self.s_q[j] - upper[j]);
                    e.3 = e.3.max(lower[j] - self.s_q[j]);
                    if tu * s > c.peak_torque_utilization {
                        c.peak_torque_utilization = tu * s;
                        c.worst_torque_joint = j;
                    }
                    c.peak_scaled_torque_utilization = c.peak_scaled_torque_utilization.max(tu);
                    c.peak_velocity_utilization = c.peak_velocity_utilization.max(vu);
                    c.min_position_margin = c
                        .min_position_margin
                        .min(self.s_q[j] - lower[j])
                        .min(upper[j] - self.s_q[j]);
                }
            }
        }
        let tol = settings.check_tolerance;
        c.passed = c.peak_scaled_torque_utilization <= tol
            && c.peak_velocity_utilization <= tol
            && c.peak_jerk_utilization <= tol
            && c.min_position_margin >= 0.0;
        (c, per)
    }
}

/// Speed standing in for "just before / after a reversal" (rad/s): it only fixes the sign of the
/// Coulomb term; its viscous and Coriolis contributions are below 1e-10 N·m.
const REVERSAL_SPEED: f64 = 1e-12;

/// Zeros of the velocity `v + a τ + j τ²/2` on `[0, h]` (at most 3 and how many), each with the
/// sign of the velocity just before and just after it (0 where it stays zero, or outside the
/// interval). Fixed-size, so the check does not allocate per interval.
fn velocity_roots(v: f64, a: f64, j: f64, h: f64) -> ([(f64, f64, f64); 3], usize) {
    let acc = |t: f64| a + t * j;
    let mut roots = [f64::NAN; 3];
    let mut nr = 0;
    fn push(roots: &mut [f64; 3], nr: &mut usize, t: f64) {
        roots[*nr] = t;
        *nr += 1;
    }
    if j != 0.0 {
        let disc = a * a - 2.0 * j * v;
        if disc >= 0.0 {
            // Numerically stable pair of roots of (j/2) τ² + a τ + v.
            let sq = disc.sqrt();
            let qq = -(a + a.signum() * sq);
            if qq != 0.0 {
                push(&mut roots, &mut nr, qq / j);
                push(&mut roots, &mut nr, 2.0 * v / qq);
            } else {
                push(&mut roots, &mut nr, 0.0);
            }
        }
    } else if a != 0.0 {
        push(&mut roots, &mut nr, -v / a);
    } else if v == 0.0 {
        return ([(0.0, 0.0, 0.0); 3], 0);
    }
    if v == 0.0 && !roots[..nr].contains(&0.0) {
        push(&mut roots, &mut nr, 0.0);
    }
    let mut out = [(0.0, 0.0, 0.0); 3];
    let mut count = 0;
    for &t in &roots[..nr] {
        if !(t.is_finite() && (0.0..=h).contains(&t)) {
            continue;
        }
        // The sign on either side: the velocity's own sign a little away from the root, or the
        // sign of its first non-zero derivative when it touches zero.
        let side = |dir: f64| {
            let d = dir * acc(t);
            if d != 0.0 {
                d.signum()
            } else if j != 0.0 {
                j.signum()
            } else {
                0.0
            }
        };
        let before = if t > 0.0 { side(-1.0) } else { 0.0 };
        let after = if t < h { side(1.0) } else { 0.0 };
        // A touching root (the velocity keeps its sign) is checked the same way: its sides
        // differ from the root itself, where the exact sign is 0.
        out[count] = (t, before, after);
        count += 1;
    }
    (out, count)
}

#[cfg(test)]
mod tests {
    fn velocity_roots(v: f64, a: f64, j: f64, h: f64) -> Vec<(f64, f64, f64)> {
        let (r, n) = super::velocity_roots(v, a, j, h);
        r[..n].to_vec()
    }

    #[test]
    fn velocity_roots_and_their_sides() {
        // v = (τ - 0.2)(τ - 0.5) = 0.1 - 0.7 τ + τ² on [0, 1]: + before 0.2, - between, + after.
        let mut r = velocity_roots(0.1, -0.7, 2.0, 1.0);
        r.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(r.len(), 2);
        assert!((r[0].0 - 0.2).abs() < 1e-12 && (r[1].0 - 0.5).abs() < 1e-12);
        assert_eq!((r[0].1, r[0].2), (1.0, -1.0));
        assert_eq!((r[1].1, r[1].2), (-1.0, 1.0));
        // Roots outside the interval are dropped; a linear velocity has one.
        assert!(velocity_roots(0.1, -0.7, 2.0, 0.1).is_empty());
        let r = velocity_roots(-1.0, 4.0, 0.0, 1.0);
        assert_eq!(r.len(), 1);
        assert!((r[0].0 - 0.25).abs() < 1e-15 && r[0].1 == -1.0 && r[0].2 == 1.0);
        // Starting from rest: the root at 0 only has an after side.
        let r = velocity_roots(0.0, 0.0, -3.0, 1.0);
        assert!(
            r.iter().all(|x| x.0 == 0.0 && x.1 == 0.0 && x.2 == -1.0),
            "{r:?}"
        );
    }
}
