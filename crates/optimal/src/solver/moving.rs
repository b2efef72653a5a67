//! A start in motion: the start rows' linearisation, the initial guess, the motion's scale and
//! the torque of the start state (see the crate docs, "Moving start").

// Index loops over knots and joints address several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use super::{Solution, Workspace};
use crate::RobotDynamics;
use crate::start::{braking_time, excursion};

/// Sign given to a joint at rest in the start state but accelerating (its side in motion) when
/// the start state's torque is evaluated with the exact friction (rad/s).
const SIDE_SPEED: f64 = 1e-12;

impl Workspace {
    /// The start rows `v'_0 = T_ref qd_0 u^{-1/2}` and `a'_0 = T_ref² qdd_0 u^{-1}`, linearised at
    /// `u0` (value and slope per joint, into `start_lin`).
    pub(super) fn start_linearization(&mut self, u0: f64) {
        let tref = self.tref;
        let (g0, g1) = (u0.powf(-0.5), -0.5 * u0.powf(-1.5));
        let (h0, h1) = (1.0 / u0, -1.0 / (u0 * u0));
        for j in 0..self.nv {
            let (v, a) = (tref * self.qd_start[j], tref * tref * self.qdd_start[j]);
            self.start_lin[4 * j..4 * j + 4].copy_from_slice(&[v * g0, v * g1, a * h0, a * h1]);
        }
    }

    /// The motion's scale of a moving start: the largest of the displacement and of each
    /// joint's quickest stop (either direction), so that a start that returns to its own
    /// position still has a scale.
    pub(super) fn moving_scale(&self) -> f64 {
        let mut qs = self.dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for j in 0..self.nv {
            let (v, a, jm) = (self.qd_start[j], self.qdd_start[j], self.jmax[j]);
            qs = qs.max(excursion(v, a, jm)).max(excursion(-v, -a, jm));
        }
        qs.max(1e-9)
    }

    /// The knots of the guess `Δq shape + T qd_0 h_v + T² qdd_0 h_a` at duration `t`.
    fn moving_guess_at(&mut self, t: f64) {
        let n = self.nv;
        let [ps, pv, pa, _] = &self.shape;
        let [hv, ha] = &self.start_shapes;
        for k in 0..=self.big_n {
            for j in 0..n {
                let (dq, v, a) = (self.dq[j], t * self.qd_start[j], t * t * self.qdd_start[j]);
                let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                self.z[iq] = dq * ps[k] + v * hv[0][k] + a * ha[0][k];
                self.z[iv] = dq * pv[k] + v * hv[1][k] + a * ha[1][k];
                self.z[ia] = dq * pa[k] + v * hv[2][k] + a * ha[2][k];
            }
        }
    }

    /// The robust guess of a moving start: the minimum-jerk straight line plus the least-norm
    /// jerk responses to the start velocity and acceleration, re-formed for each duration of
    /// the stretching loop from the kinematic bound (the straight line's and twice the quickest
    /// stop's); accepted when every knot torque is at most 95 % of its limit and every interval's
    /// jerk within its limit. Unlike a start at rest, a longer duration need not help (the
    /// response to a start acceleration keeps its size in physical units and its velocity grows
    /// with `T`), so without an acceptable duration the best one seen is taken and the SQP
    /// decides. The knot velocities are not required within their limits (measured on 90
    /// random moving starts on the three fixture robots: that drove the guess to up to three
    /// times the optimal duration, median SQP iterations 22 instead of 18 on the IRB 1100).
    pub(super) fn robust_guess_moving<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        stretch: f64,
    ) -> Option<()> {
        let n = self.nv;
        let big_n = self.big_n;
        let pv_max = self.shape[1].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pj_max = self.shape[3].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut t_kin = 1e-9f64;
        for j in 0..n {
            let a = self.dq[j].abs();
            t_kin = t_kin.max(a * pv_max / self.vmax[j]);
            t_kin = t_kin.max((a * pj_max / self.jmax[j]).cbrt());
            let tb = braking_time(self.qd_start[j], self.qdd_start[j], self.jmax[j]);
            t_kin = t_kin.max(2.0 * tb);
        }
        let mut t = t_kin * 1.02;
        let (mut best, mut best_t, mut best_it) = (f64::INFINITY, t, 0);
        for it in 0..120 {
            self.moving_guess_at(t);
            let mut worst = 0.0f64;
            for k in 0..big_n {
                for j in 0..n {
                    let (a0, a1) = (self.z[self.ix(k, 2, j)], self.z[self.ix(k + 1, 2, j)]);
                    let jerk = (a1 - a0).abs() * big_n as f64 / (t * t * t);
                    worst = worst.max(jerk / self.jmax[j]);
                }
            }
            for k in 1..big_n {
                for j in 0..n {
                    self.s_q[j] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                    self.s_qd[j] = self.z[self.ix(k, 1, j)] / t;
                    self.s_qdd[j] = self.z[self.ix(k, 2, j)] / (t * t);
                }
                dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
                for j in 0..n {
                    worst = worst.max(self.s_tau[j].abs() / self.tmax[j] / 0.95);
                }
            }
            if worst.is_finite() && worst <= 1.0 {
                best_t = t;
                break;
            }
            if worst < best {
                (best, best_t, best_it) = (worst, t, it);
            }
            if it > best_it + 20 {
                break;
            }
            t *= 1.15;
        }
        if !best_t.is_finite() {
            return None;
        }
        let t = best_t * stretch;
        self.moving_guess_at(t);
        self.z[0] = t;
        Some(())
    }

    /// Puts the trial point `z_try` back on the start rows: the QP's step satisfies their
    /// tangents at `u0`, off the rows by the tangents' error at the new `u`. Adding the
    /// least-norm-jerk responses to that error in `v'_0` and `a'_0` (no net displacement,
    /// ending at rest) restores the start rows exactly and keeps every other equality row (a
    /// second-order correction along the search path).
    pub(super) fn snap_start_rows(&mut self) {
        let n = self.nv;
        let t = self.duration(self.z_try[0]);
        if !(t.is_finite() && t > 0.0) {
            return;
        }
        let [hv, ha] = &self.start_shapes;
        for j in 0..n {
            let (iv, ia) = (self.ix(0, 1, j), self.ix(0, 2, j));
            let dv = t * self.qd_start[j] - self.z_try[iv];
            let da = t * t * self.qdd_start[j] - self.z_try[ia];
            for k in 0..=self.big_n {
                for kind in 0..3 {
                    let i = self.ix(k, kind, j);
                    self.z_try[i] += dv * hv[kind][k] + da * ha[kind][k];
                }
            }
            self.z_try[iv] = t * self.qd_start[j];
            self.z_try[ia] = t * t * self.qdd_start[j];
        }
    }

    /// The exact torque of the start state against the (scaled) limits times `tolerance`; false
    /// (with the reason in `report`) when a joint exceeds it: no motion can start there.
    pub(super) fn start_torque_ok<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        tolerance: f64,
        report: &mut Solution,
    ) -> bool {
        let n = self.nv;
        for j in 0..n {
            self.s_q[j] = self.q_start[j];
            let (v, a) = (self.qd_start[j], self.qdd_start[j]);
            // A joint at rest but accelerating is checked on its side in motion, as the
            // sampled check does.
            self.s_qd[j] = if v == 0.0 && a != 0.0 {
                a.signum() * SIDE_SPEED
            } else {
                v
            };
            self.s_qdd[j] = a;
        }
        dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
        for j in 0..n {
            let util = self.s_tau[j].abs() / self.tmax[j];
            if util.is_nan() || util > tolerance {
                report.message = format!(
                    "the torque of the start state exceeds the limit of joint index {j} (0-based): |{:.4}| > {:.4} N·m",
                    self.s_tau[j], self.tmax[j]
                );
                return false;
            }
        }
        true
    }
}
