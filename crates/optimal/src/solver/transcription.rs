//! The transcription: decision variables, initial guesses, constraint violation, linearisation
//! of the torques, QP assembly and the physical trajectory of an iterate.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

use super::friction::{bound, sign0, upper_lower};
use super::{KINDS, Workspace};
use crate::{RobotDynamics, Trajectory};

impl Workspace {
    pub(super) fn load_guess(&mut self, g: &Trajectory) {
        let n = self.nv;
        let big_n = self.big_n;
        let t = g.duration;
        self.z[0] = t;
        let (mut q, mut qd, mut qdd, mut jk) = (
            vec![0.0; g.dof],
            vec![0.0; g.dof],
            vec![0.0; g.dof],
            vec![0.0; g.dof],
        );
        for k in 0..=big_n {
            g.at_time(
                t * k as f64 / big_n as f64,
                &mut q,
                &mut qd,
                &mut qdd,
                &mut jk,
            );
            for j in 0..n {
                let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                self.z[iq] = q[j] - self.q_start[j];
                self.z[iv] = qd[j] * t;
                self.z[ia] = qdd[j] * t * t;
            }
        }
        if self.moving {
            // The guess starts in the start state (checked to 1e-6): take it exactly.
            for j in 0..n {
                let (iq, iv, ia) = (self.ix(0, 0, j), self.ix(0, 1, j), self.ix(0, 2, j));
                self.z[iq] = 0.0;
                self.z[iv] = self.qd_start[j] * t;
                self.z[ia] = self.qdd_start[j] * t * t;
            }
        }
    }

    /// Time-scaled minimum-jerk straight line; the duration grows from the kinematic bound until
    /// every knot torque is at most 95 % of the (scaled) limit. `stretch` multiplies the result.
    pub(super) fn robust_guess<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        stretch: f64,
    ) -> Option<()> {
        if self.moving {
            return self.robust_guess_moving(dynamics, stretch);
        }
        let n = self.nv;
        let big_n = self.big_n;
        let [ps, pv, pa, pj] = &self.shape;
        let pv_max = pv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pj_max = pj.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut t_kin = 1e-9f64;
        for j in 0..n {
            let a = self.dq[j].abs();
            t_kin = t_kin.max(a * pv_max / self.vmax[j]);
            t_kin = t_kin.max((a * pj_max / self.jmax[j]).cbrt());
        }
        for k in 0..=big_n {
            for j in 0..n {
                let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                self.z[iq] = self.dq[j] * ps[k];
                self.z[iv] = self.dq[j] * pv[k];
                self.z[ia] = self.dq[j] * pa[k];
            }
        }
        let mut t = t_kin * 1.02;
        for _ in 0..120 {
            let mut worst = 0.0f64;
            for k in 1..big_n {
                for j in 0..n {
                    self.s_q[j] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                    self.s_qd[j] = self.z[self.ix(k, 1, j)] / t;
                    self.s_qdd[j] = self.z[self.ix(k, 2, j)] / (t * t);
                }
                dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
                for j in 0..n {
                    worst = worst.max(self.s_tau[j].abs() / self.tmax[j]);
                }
            }
            if worst.is_finite() && worst <= 0.95 {
                self.z[0] = t * stretch;
                return Some(());
            }
            t *= 1.15;
        }
        None
    }

    /// Duration (s) for the time variable `u = (T_ref / T)²`.
    #[inline]
    pub(super) fn duration(&self, u: f64) -> f64 {
        self.tref / u.sqrt()
    }

    /// Scaled constraint violation of the current `z`: (sum over rows, max over rows).
    pub(super) fn violation<D: RobotDynamics + ?Sized>(&mut self, dynamics: &mut D) -> (f64, f64) {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let z = &self.z;
        let t = self.tref / z[0].sqrt();
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        let mut add = |v: f64| {
            let v = if v.is_nan() { f64::INFINITY } else { v };
            sum += v;
            max = max.max(v);
        };
        let qs = self.qs;
        let ix = |k: usize, kind: usize, j: usize| 1 + k * KINDS * n + kind * n + j;
        for j in 0..n {
            add(z[ix(0, 0, j)].abs() / qs);
            if self.moving {
                // The start rows v'_0 = T qd_0, a'_0 = T² qdd_0 at this iterate's T.
                add((z[ix(0, 1, j)] - t * self.qd_start[j]).abs() / qs);
                add((z[ix(0, 2, j)] - t * t * self.qdd_start[j]).abs() / qs);
            } else {
                add(z[ix(0, 1, j)].abs() / qs);
                add(z[ix(0, 2, j)].abs() / qs);
            }
            add((z[ix(big_n, 0, j)] - self.dq[j]).abs() / qs);
            add(z[ix(big_n, 1, j)].abs() / qs);
            add(z[ix(big_n, 2, j)].abs() / qs);
        }
        for k in 0..big_n {
            for j in 0..n {
                let (q0, v0, a0) = (z[ix(k, 0, j)], z[ix(k, 1, j)], z[ix(k, 2, j)]);
                let (q1, v1, a1) = (z[ix(k + 1, 0, j)], z[ix(k + 1, 1, j)], z[ix(k + 1, 2, j)]);
                add((v1 - v0 - sigma * 0.5 * (a0 + a1)).abs() / qs);
                add((q1 - q0 - sigma * v0 - sigma * sigma * (a0 / 3.0 + a1 / 6.0)).abs() / qs);
                let jr = (a1 - a0).abs() - sigma * self.jmax[j] * t * t * t;
                add((jr / (sigma * self.jmax[j] * self.tref.powi(3))).max(0.0));
                let vin = v0 + sigma * (0.375 * a0 + 0.125 * a1);
                let fac = self.vel_fac[k * n + j].min(self.vel_fac[(k + 1) * n + j]);
                let vv = vin.abs() - self.vmax[j] * fac * t;
                add((vv / (self.vmax[j] * self.tref)).max(0.0));
            }
        }
        for k in 1..big_n {
            for j in 0..n {
                let i = k * n + j;
                let qv = z[ix(k, 0, j)];
                add(((qv - self.pos_hi[i]) / qs).max(0.0));
                add(((self.pos_lo[i] - qv) / qs).max(0.0));
                let vv = z[ix(k, 1, j)].abs() - self.vmax[j] * self.vel_fac[i] * t;
                add((vv / (self.vmax[j] * self.tref)).max(0.0));
            }
        }
        if t.is_nan() || t <= 0.0 {
            return (f64::INFINITY, f64::INFINITY);
        }
        for k in 1..big_n {
            for j in 0..n {
                self.s_q[j] = self.q_start[j] + z[ix(k, 0, j)];
                self.s_qd[j] = z[ix(k, 1, j)] / t;
                self.s_qdd[j] = z[ix(k, 2, j)] / (t * t);
            }
            dynamics.inverse_dynamics(&self.s_q, &self.s_qd, &self.s_qdd, &mut self.s_tau);
            for j in 0..n {
                let lim = self.tmax[j] * self.tau_fac[k * n + j];
                // The exact torque with its Coulomb term replaced by the conservative bounds.
                let c = self.coulomb[j];
                let qd = self.s_qd[j];
                let (up, lo) = upper_lower(qd, self.fric_eps);
                let base = self.s_tau[j] - c * sign0(qd);
                add(((base + c * up) / lim - 1.0).max(0.0));
                add((-(base + c * lo) / lim - 1.0).max(0.0));
            }
        }
        (sum, max)
    }

    pub(super) fn linearize<D: RobotDynamics + ?Sized>(&mut self, dynamics: &mut D) {
        let n = self.nv;
        let t = self.duration(self.z[0]);
        for k in 1..self.big_n {
            for j in 0..n {
                self.s_q[j] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                self.s_qd[j] = self.z[self.ix(k, 1, j)] / t;
                self.s_qdd[j] = self.z[self.ix(k, 2, j)] / (t * t);
            }
            let nn = n * n;
            dynamics.inverse_dynamics_derivatives(
                &self.s_q,
                &self.s_qd,
                &self.s_qdd,
                &mut self.tau[k * n..(k + 1) * n],
                &mut self.jq[k * nn..(k + 1) * nn],
                &mut self.jqd[k * nn..(k + 1) * nn],
                &mut self.jqdd[k * nn..(k + 1) * nn],
            );
            // Centre and half-width of the Coulomb bound (super::friction): the torque rows
            // linearise the centre and keep the half-width fixed within one QP.
            for j in 0..n {
                let c = self.coulomb[j];
                let i = k * n + j;
                if c > 0.0 {
                    let qd = self.s_qd[j];
                    let (m, dm, w) = bound(qd, self.fric_eps);
                    self.tau[i] += c * (m - sign0(qd));
                    // Both rows of the pair share one gradient: the exact one of the side the
                    // centre torque leans to (the upper bound U for τ ≥ 0, the lower L else; the
                    // other side is then about 2 s τ_max from its limit). d(m ± w)/dq̇ =
                    // m' (1 ∓ sign q̇).
                    let side = if self.tau[i] >= 0.0 { 1.0 } else { -1.0 };
                    self.jqd[k * nn + j + j * n] += c * dm * (1.0 - side * sign0(qd));
                    self.tau_w[i] = c * w;
                } else {
                    self.tau_w[i] = 0.0;
                }
            }
        }
    }

    /// Fills P, q, A, b of the QP around the current `z`. The push sequence does not depend on
    /// the data, so the sparsity pattern is fixed.
    pub(super) fn assemble(&mut self, rho: f64, t_lo: f64, t_hi: f64) {
        let u0 = self.z[0];
        self.objective_model(rho, u0);
        if self.moving {
            self.start_linearization(u0);
        }
        // ---- A, b ----
        self.a.begin();
        let row = self.boundary_rows(0);
        let row = self.integration_rows(row);
        debug_assert_eq!(row, self.m_eq);
        let row = self.trust_rows(row, t_lo, t_hi);
        debug_assert_eq!(row, self.r_pos);
        let row = self.position_rows(row);
        debug_assert_eq!(row, self.r_vel);
        // Velocity limits |v'| <= vmax T = vmax T_ref u^{-1/2}; the convex right-hand side is
        // replaced by its tangent at u0 (conservative).
        let g0 = u0.powf(-0.5);
        let g1 = -0.5 * u0.powf(-1.5);
        let row = self.knot_velocity_rows(row, u0, g0, g1);
        debug_assert_eq!(row, self.r_vel_inner);
        let row = self.interior_velocity_rows(row, u0, g0, g1);
        debug_assert_eq!(row, self.r_jerk);
        let row = self.jerk_rows(row, u0);
        debug_assert_eq!(row, self.r_tau);
        let row = self.torque_rows(row, u0);
        debug_assert_eq!(row, self.m);
        self.a.finish();
    }

    /// P (upper triangle) and q: the quadratic model of the objective about `u0` plus the
    /// proximal term of weight `rho`.
    fn objective_model(&mut self, rho: f64, u0: f64) {
        let n = self.nv;
        let big_n = self.big_n;
        self.p.begin();
        for c in 0..self.nz {
            // Diagonal: proximal term plus the jerk penalty's diagonal.
            let mut v = rho * self.w2[c];
            if c == 0 {
                // Exact curvature of the objective T/T_ref = u^{-1/2}.
                v += 0.75 * u0.powf(-2.5);
            }
            if c >= 1 {
                let rel = (c - 1) % (KINDS * n);
                let k = (c - 1) / (KINDS * n);
                if rel >= 2 * n {
                    let pen = 2.0 * self.wj[rel - 2 * n] * big_n as f64;
                    let cnt = if k == 0 || k == big_n { 1.0 } else { 2.0 };
                    v += pen * cnt;
                    if k >= 1 {
                        // Off-diagonal with the same joint's acceleration at knot k - 1 (row < col).
                        let r = c - KINDS * n;
                        self.p.push(r, c, -pen);
                    }
                }
            }
            self.p.push(c, c, v);
        }
        self.p.finish();
        for i in 0..self.nz {
            self.qv[i] = -rho * self.w2[i] * self.z[i];
        }
        // Linear term of the quadratic model of u^{-1/2} about u0.
        self.qv[0] += -0.5 * u0.powf(-1.5) - 0.75 * u0.powf(-2.5) * u0;
    }

    /// Boundary conditions (scaled by 1/qs) from `row`; returns the next row.
    fn boundary_rows(&mut self, mut row: usize) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let qs = self.qs;
        for kind in 0..3 {
            for j in 0..n {
                let c = self.ix(0, kind, j);
                self.a.push(row, c, 1.0 / qs);
                self.b[row] = 0.0;
                if self.moving && kind > 0 {
                    // v'_0 (a'_0) = value + slope (u - u0), the tangent at u0.
                    let l = &self.start_lin[4 * j + 2 * (kind - 1)..];
                    self.a.push(row, 0, -l[1] / qs);
                    self.b[row] = (l[0] - l[1] * self.z[0]) / qs;
                }
                row += 1;
            }
        }
        for kind in 0..3 {
            for j in 0..n {
                let c = self.ix(big_n, kind, j);
                self.a.push(row, c, 1.0 / qs);
                self.b[row] = if kind == 0 { self.dq[j] / qs } else { 0.0 };
                row += 1;
            }
        }
        row
    }

    /// Exact integration of piecewise-constant jerk in normalised time, from `row`; returns
    /// the next row.
    fn integration_rows(&mut self, mut row: usize) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let qs = self.qs;
        for k in 0..big_n {
            for j in 0..n {
                let (q0, v0, a0) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                let (q1, v1, a1) = (
                    self.ix(k + 1, 0, j),
                    self.ix(k + 1, 1, j),
                    self.ix(k + 1, 2, j),
                );
                self.a.push(row, v1, 1.0 / qs);
                self.a.push(row, v0, -1.0 / qs);
                self.a.push(row, a0, -0.5 * sigma / qs);
                self.a.push(row, a1, -0.5 * sigma / qs);
                self.b[row] = 0.0;
                row += 1;
                self.a.push(row, q1, 1.0 / qs);
                self.a.push(row, q0, -1.0 / qs);
                self.a.push(row, v0, -sigma / qs);
                self.a.push(row, a0, -sigma * sigma / 3.0 / qs);
                self.a.push(row, a1, -sigma * sigma / 6.0 / qs);
                self.b[row] = 0.0;
                row += 1;
            }
        }
        row
    }

    /// Trust region on T (as bounds `t_lo ≤ u ≤ t_hi`), from `row`; returns the next row.
    fn trust_rows(&mut self, mut row: usize, t_lo: f64, t_hi: f64) -> usize {
        self.a.push(row, 0, -1.0);
        self.b[row] = -t_lo;
        row += 1;
        self.a.push(row, 0, 1.0);
        self.b[row] = t_hi;
        row += 1;
        row
    }

    /// Position limits at interior knots, from `row`; returns the next row.
    fn position_rows(&mut self, mut row: usize) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let qs = self.qs;
        for k in 1..big_n {
            for j in 0..n {
                let c = self.ix(k, 0, j);
                let i = k * n + j;
                self.a.push(row, c, 1.0 / qs);
                self.b[row] = self.pos_hi[i] / qs;
                row += 1;
                self.a.push(row, c, -1.0 / qs);
                self.b[row] = -self.pos_lo[i] / qs;
                row += 1;
            }
        }
        row
    }

    /// Velocity limits at interior knots, tangent `g0 + g1 (u - u0)` of `u^{-1/2}`, from `row`;
    /// returns the next row.
    fn knot_velocity_rows(&mut self, mut row: usize, u0: f64, g0: f64, g1: f64) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let tref = self.tref;
        for k in 1..big_n {
            for j in 0..n {
                let c = self.ix(k, 1, j);
                let sc = 1.0 / (self.vmax[j] * tref);
                let vm = self.vmax[j] * self.vel_fac[k * n + j] * tref;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, c, sgn * sc);
                    self.a.push(row, 0, -vm * g1 * sc);
                    self.b[row] = vm * (g0 - g1 * u0) * sc;
                    row += 1;
                }
            }
        }
        row
    }

    /// Velocity limits inside the intervals. With piecewise-constant jerk the velocity is
    /// quadratic on each interval, v'(s) = v'_k + a'_k s + (a'_{k+1} - a'_k) s² / (2σ), and
    /// peaks between the knots where the acceleration changes sign: a motion that rides its
    /// velocity limit would cross it there by up to J h² / 8 with only the knot rows, by a
    /// quarter of that with a row at each midpoint. A row at the peak of the current iterate
    /// would be exact, but it moves with the iterate, and on a plateau, where the acceleration
    /// flickers around zero, the SQP cycled between such rows; fixed rows converge, and the
    /// sampled check tightens what they leave.
    /// From `row`; returns the next row.
    fn interior_velocity_rows(&mut self, mut row: usize, u0: f64, g0: f64, g1: f64) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let tref = self.tref;
        for k in 0..big_n {
            for j in 0..n {
                let (cv, ca0, ca1) = (self.ix(k, 1, j), self.ix(k, 2, j), self.ix(k + 1, 2, j));
                // v'(σ/2) = v'_k + σ (3 a'_k + a'_{k+1}) / 8.
                let (w0, w1) = (0.375 * sigma, 0.125 * sigma);
                let sc = 1.0 / (self.vmax[j] * tref);
                let fac = self.vel_fac[k * n + j].min(self.vel_fac[(k + 1) * n + j]);
                let vm = self.vmax[j] * fac * tref;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, 0, -vm * g1 * sc);
                    self.a.push(row, cv, sgn * sc);
                    self.a.push(row, ca0, sgn * w0 * sc);
                    self.a.push(row, ca1, sgn * w1 * sc);
                    self.b[row] = vm * (g0 - g1 * u0) * sc;
                    row += 1;
                }
            }
        }
        row
    }

    /// Jerk limits |Δa'| <= σ jmax T³ = σ jmax T_ref³ u^{-3/2}, convex right-hand side replaced
    /// by its tangent at u0 (conservative). From `row`; returns the next row.
    fn jerk_rows(&mut self, mut row: usize, u0: f64) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let tref = self.tref;
        let h0 = u0.powf(-1.5);
        let h1 = -1.5 * u0.powf(-2.5);
        for k in 0..big_n {
            for j in 0..n {
                let (a0, a1) = (self.ix(k, 2, j), self.ix(k + 1, 2, j));
                let lim = sigma * self.jmax[j] * tref.powi(3);
                let sc = 1.0 / lim;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, a1, sgn * sc);
                    self.a.push(row, a0, -sgn * sc);
                    self.a.push(row, 0, -h1);
                    self.b[row] = h0 - h1 * u0;
                    row += 1;
                }
            }
        }
        row
    }

    /// Torque limits, linearised: τ0 + J (z − z0), J by the chain rule through
    /// qd = v' √u / T_ref and qdd = a' u / T_ref² (bilinear in u: the main nonlinearity in T is
    /// gone). From `row`; returns the next row.
    fn torque_rows(&mut self, mut row: usize, u0: f64) -> usize {
        let n = self.nv;
        let big_n = self.big_n;
        let tref = self.tref;
        let su = u0.sqrt();
        let nn = n * n;
        for k in 1..big_n {
            for i in 0..n {
                let lim = self.tmax[i] * self.tau_fac[k * n + i];
                let sc = 1.0 / lim;
                // Room kept for the Coulomb sign near a reversal (super::friction).
                let room = 1.0 - self.tau_w[k * n + i] * sc;
                let mut jz0 = 0.0;
                let mut dt = 0.0;
                for j in 0..n {
                    let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                    let gq = self.jq[k * nn + i + j * n];
                    let gv = self.jqd[k * nn + i + j * n] * su / tref;
                    let ga = self.jqdd[k * nn + i + j * n] * u0 / (tref * tref);
                    dt += self.jqd[k * nn + i + j * n] * self.z[iv] / (2.0 * su * tref)
                        + self.jqdd[k * nn + i + j * n] * self.z[ia] / (tref * tref);
                    jz0 += gq * self.z[iq] + gv * self.z[iv] + ga * self.z[ia];
                }
                jz0 += dt * u0;
                let c0 = self.tau[k * n + i] - jz0;
                for sgn in [1.0, -1.0] {
                    self.a.push(row, 0, sgn * dt * sc);
                    for j in 0..n {
                        let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                        self.a.push(row, iq, sgn * self.jq[k * nn + i + j * n] * sc);
                        self.a
                            .push(row, iv, sgn * self.jqd[k * nn + i + j * n] * su / tref * sc);
                        self.a.push(
                            row,
                            ia,
                            sgn * self.jqdd[k * nn + i + j * n] * u0 / (tref * tref) * sc,
                        );
                    }
                    self.b[row] = room - sgn * c0 * sc;
                    row += 1;
                }
            }
        }
        row
    }

    /// Physical-unit trajectory from the current iterate; the end states are snapped exactly.
    pub(super) fn trajectory(&self, q_goal: &[f64]) -> Trajectory {
        let n = self.nv;
        let big_n = self.big_n;
        let t = self.duration(self.z[0]);
        let kn = (big_n + 1) * n;
        let (mut q, mut qd, mut qdd) = (vec![0.0; kn], vec![0.0; kn], vec![0.0; kn]);
        let mut jerk = vec![0.0; big_n * n];
        for k in 0..=big_n {
            for j in 0..n {
                let i = k * n + j;
                q[i] = self.q_start[j] + self.z[self.ix(k, 0, j)];
                qd[i] = self.z[self.ix(k, 1, j)] / t;
                qdd[i] = self.z[self.ix(k, 2, j)] / (t * t);
                if k == 0 {
                    q[i] = self.q_start[j];
                    qd[i] = self.qd_start[j];
                    qdd[i] = self.qdd_start[j];
                } else if k == big_n {
                    q[i] = q_goal[j];
                    qd[i] = 0.0;
                    qdd[i] = 0.0;
                }
            }
        }
        let h = t / big_n as f64;
        for k in 0..big_n {
            for j in 0..n {
                jerk[k * n + j] = (qdd[(k + 1) * n + j] - qdd[k * n + j]) / h;
            }
        }
        Trajectory {
            duration: t,
            dof: n,
            intervals: big_n,
            q,
            qd,
            qdd,
            jerk,
        }
    }
}

/// The discrete minimum-jerk rest-to-rest shape on `N` intervals of `σ = 1/N`: the jerk sequence
/// of least norm taking `(p, p', p'')` from `(0, 0, 0)` to `(1, 0, 0)` under exact integration.
/// Returns `[p, p', p'', p''']` (knots, knots, knots, intervals).
pub(super) fn min_jerk_shape(big_n: usize) -> [Vec<f64>; 4] {
    least_norm_jerk(big_n, [0.0; 3], [1.0, 0.0, 0.0])
}

/// The least-norm-jerk responses to a unit start velocity and a unit start acceleration: from
/// `(0, 1, 0)` and `(0, 0, 1)` to rest at 0, as [`min_jerk_shape`].
pub(super) fn start_responses(big_n: usize) -> [[Vec<f64>; 4]; 2] {
    [
        least_norm_jerk(big_n, [0.0, 1.0, 0.0], [0.0; 3]),
        least_norm_jerk(big_n, [0.0, 0.0, 1.0], [0.0; 3]),
    ]
}

/// The jerk sequence of least norm on `N` intervals taking `(p, p', p'')` from `from` to `to`
/// under exact integration, with its knot values (the end snapped to `to` exactly).
fn least_norm_jerk(big_n: usize, from: [f64; 3], to: [f64; 3]) -> [Vec<f64>; 4] {
    let sigma = 1.0 / big_n as f64;
    // Effect of a unit jerk on interval i on the final (a, v, p).
    let col = |i: usize| {
        let r = 1.0 - (i + 1) as f64 * sigma;
        [
            sigma,
            sigma * sigma / 2.0 + sigma * r,
            sigma.powi(3) / 6.0 + sigma * sigma / 2.0 * r + sigma * r * r / 2.0,
        ]
    };
    let mut g = [[0.0f64; 3]; 3];
    for i in 0..big_n {
        let c = col(i);
        for r in 0..3 {
            for s in 0..3 {
                g[r][s] += c[r] * c[s];
            }
        }
    }
    // What the jerk must add to the motion without jerk from `from` (unit duration), as (a, v, p).
    let [p0, v0, a0] = from;
    let rhs = if from == [0.0; 3] {
        [to[2], to[1], to[0]]
    } else {
        [to[2] - a0, to[1] - v0 - a0, to[0] - p0 - v0 - a0 / 2.0]
    };
    // Solve g y = rhs by Cramer's rule (3 x 3, well conditioned for N >= 4).
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let dg = det(&g);
    let mut y = [0.0; 3];
    for (c, yc) in y.iter_mut().enumerate() {
        let mut m = g;
        for (r, row) in m.iter_mut().enumerate() {
            row[c] = rhs[r];
        }
        *yc = det(&m) / dg;
    }
    let jerk: Vec<f64> = (0..big_n)
        .map(|i| {
            let c = col(i);
            c[0] * y[0] + c[1] * y[1] + c[2] * y[2]
        })
        .collect();
    let (mut p, mut v, mut a) = (
        vec![0.0; big_n + 1],
        vec![0.0; big_n + 1],
        vec![0.0; big_n + 1],
    );
    (p[0], v[0], a[0]) = (p0, v0, a0);
    for k in 0..big_n {
        let jk = jerk[k];
        p[k + 1] = p[k] + sigma * v[k] + sigma * sigma / 2.0 * a[k] + sigma.powi(3) / 6.0 * jk;
        v[k + 1] = v[k] + sigma * a[k] + sigma * sigma / 2.0 * jk;
        a[k + 1] = a[k] + sigma * jk;
    }
    // Remove the round-off at the end exactly.
    p[big_n] = to[0];
    v[big_n] = to[1];
    a[big_n] = to[2];
    [p, v, a, jerk]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PlanarTwoLink, Settings};

    /// The null-space basis and the particular solution satisfy the QP's equality rows, at rest
    /// and from moving starts (whose `u` column, ζ plus the unit entry of `u`, too).
    #[test]
    fn reduced_parametrisation_satisfies_the_equalities() {
        for (qd, qdd) in [
            ([0.0, 0.0], [0.0, 0.0]),
            ([1.2, -0.8], [0.0, 0.0]),
            ([-0.5, 1.0], [4.0, -6.0]),
        ] {
            equalities_hold(qd, qdd);
        }
    }

    fn equalities_hold(qd: [f64; 2], qdd: [f64; 2]) {
        let mut arm = PlanarTwoLink::default();
        let settings = Settings {
            intervals: 9,
            ..Settings::default()
        };
        let mut ws = Workspace::new(2, &settings);
        ws.cross_check = Some(Vec::new());
        let start = crate::StartState::new(&[0.1, 0.2], &qd, &qdd);
        let sol = ws
            .solve_state(&mut arm, &start, &[0.9, -0.4], &settings)
            .unwrap();
        assert_eq!(sol.status, crate::Status::Solved);
        let a = ws.a.csc.as_ref().unwrap();
        let xp = ws.reduced.particular();
        let mut ax = vec![0.0; ws.m];
        for c in 0..a.n {
            for e in a.colptr[c]..a.colptr[c + 1] {
                ax[a.rowval[e]] += a.nzval[e] * xp[c];
            }
        }
        for r in 0..ws.m_eq {
            assert!(
                (ax[r] - ws.b[r]).abs() < 1e-12,
                "row {r}: {} vs {}",
                ax[r],
                ws.b[r]
            );
        }
        // Each basis column (unit θ) leaves every equality row unchanged, and so does u's
        // column of a moving start.
        let last = if ws.moving {
            ws.reduced.nb() + 1
        } else {
            ws.reduced.nb()
        };
        for t in 0..last {
            let zc = ws.reduced.basis_column(t);
            let mut az = vec![0.0; ws.m];
            for c in 0..a.n {
                for e in a.colptr[c]..a.colptr[c + 1] {
                    az[a.rowval[e]] += a.nzval[e] * zc[c];
                }
            }
            assert!(
                az[..ws.m_eq].iter().all(|v| v.abs() < 1e-12),
                "column {t} violates an equality: {:?}",
                az[..ws.m_eq].iter().fold(0.0f64, |m, v| m.max(v.abs()))
            );
        }
    }

    #[test]
    fn min_jerk_shape_is_rest_to_rest_and_monotone() {
        for big_n in [4, 7, 32] {
            let [p, v, a, j] = min_jerk_shape(big_n);
            let sigma = 1.0 / big_n as f64;
            // Recompute the end without the snap: must already be there up to round-off.
            let (mut pp, mut vv, mut aa) = (0.0, 0.0, 0.0);
            for jk in &j {
                pp += sigma * vv + sigma * sigma / 2.0 * aa + sigma.powi(3) / 6.0 * jk;
                vv += sigma * aa + sigma * sigma / 2.0 * jk;
                aa += sigma * jk;
            }
            assert!(
                (pp - 1.0).abs() < 1e-10 && vv.abs() < 1e-10 && aa.abs() < 1e-10,
                "{pp} {vv} {aa}"
            );
            assert!(p.windows(2).all(|w| w[1] >= w[0] - 1e-12));
            assert!(v.iter().all(|x| *x >= -1e-12));
            assert_eq!(a.len(), big_n + 1);
        }
    }
}
