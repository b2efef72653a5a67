//! Encoding: the three fits, the end-state constraint and the terminal correction.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::linalg::dot;
use crate::model::{Gains, solve_spd, symmetrize_and_ridge};
use crate::response::Response;
use crate::types::differentiate;
use crate::{Demo, Dmp, Error, FitMethod, FitSettings, Primitive, RowScale, Weights};

/// End state of a primitive at \(t = \tau T\) per joint, from the decoder's affine map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EndState {
    /// Position minus goal per joint (rad).
    pub position_error: Vec<f64>,
    /// Velocity per joint at \(\tau = 1\) (rad/s).
    pub velocity: Vec<f64>,
    /// Acceleration per joint at \(\tau = 1\) (rad/s²).
    pub acceleration: Vec<f64>,
}

impl EndState {
    /// Largest absolute position error (rad).
    pub fn max_position_error(&self) -> f64 {
        max_abs(&self.position_error)
    }
    /// Largest absolute velocity (rad/s).
    pub fn max_velocity(&self) -> f64 {
        max_abs(&self.velocity)
    }
    /// Largest absolute acceleration (rad/s²).
    pub fn max_acceleration(&self) -> f64 {
        max_abs(&self.acceleration)
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// What [`Dmp::correct_end_state`] did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EndCorrection {
    /// End state before the correction.
    pub before: EndState,
    /// Largest absolute change of a weight (weight units).
    pub max_weight_change: f64,
}

/// A factorised normal matrix with its end-state constraint pieces.
struct Factor {
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    gi_ct: DMatrix<f64>,
    s_inv: DMatrix<f64>,
}

impl Dmp {
    /// Encodes a demonstration with the fit in the settings.
    pub fn encode(&self, demo: &Demo) -> Result<Primitive, Error> {
        self.encode_with(demo, &self.settings.fit)
    }

    /// Encodes a demonstration with an explicit fit. The start and goal are the first and last
    /// positions, the duration the last sample time. Velocities, accelerations and jerks missing
    /// from the demo are estimated by three-point differences.
    pub fn encode_with(&self, demo: &Demo, fit: &FitSettings) -> Result<Primitive, Error> {
        fit.validate()?;
        demo.check()?;
        let nj = demo.dof;
        let k = demo.times.len();
        let tf = demo.duration();
        let m = self.n_basis();
        let qd = match &demo.qd {
            Some(v) => v.clone(),
            None => differentiate(&demo.times, &demo.q, nj),
        };
        let qdd = match &demo.qdd {
            Some(v) => v.clone(),
            None => differentiate(&demo.times, &qd, nj),
        };
        let y_init = demo.q[..nj].to_vec();
        let goal = demo.q[(k - 1) * nj..].to_vec();
        let s: Vec<f64> = demo.times.iter().map(|t| (t / tf).min(1.0)).collect();
        let kappa: Vec<f64> = (0..nj)
            .map(|j| self.kappa(y_init[j], goal[j], tf))
            .collect();
        let resp = self.response_for(tf)?;
        let mut weights = Weights::zeros(nj, m);
        match fit.method {
            FitMethod::Decoder => {
                self.fit_decoder(
                    &resp,
                    fit,
                    demo,
                    &qd,
                    &qdd,
                    &s,
                    &y_init,
                    &goal,
                    &kappa,
                    &mut weights,
                )?;
            }
            FitMethod::Pointwise | FitMethod::Lwr => {
                let jerk = match &demo.jerk {
                    Some(v) => v.clone(),
                    None => differentiate(&demo.times, &qdd, nj),
                };
                let g = Gains::new(self.p_eff(tf));
                // Forcing target (eq. 9) in normalised time, per sample and joint.
                let mut target = vec![0.0; k * nj];
                for i in 0..k {
                    for j in 0..nj {
                        let ix = i * nj + j;
                        let e = demo.q[ix] - goal[j];
                        let v = tf * qd[ix];
                        let a = tf * tf * qdd[ix];
                        let jk = tf * tf * tf * jerk[ix];
                        target[ix] = jk + g.k2 * a + g.k1 * v + g.k0 * e;
                    }
                }
                if fit.method == FitMethod::Pointwise {
                    self.fit_pointwise(fit, &s, &target, &kappa, &mut weights)?;
                } else {
                    self.fit_lwr(&s, &target, &kappa, &mut weights);
                }
            }
        }
        let mut prim = Primitive {
            duration: tf,
            y_init,
            goal,
            weights,
        };
        if fit.exact_end_state && fit.method != FitMethod::Decoder {
            self.correct_end_state(&mut prim)?;
        }
        Ok(prim)
    }

    /// The decoder fit (crate docs, "Encoding"): the least-squares problem at the sample
    /// times, then one solve shared by all joints, or Lawson's iteration per joint.
    #[allow(clippy::too_many_arguments)]
    fn fit_decoder(
        &self,
        resp: &Response,
        fit: &FitSettings,
        demo: &Demo,
        qd: &[f64],
        qdd: &[f64],
        s: &[f64],
        y_init: &[f64],
        goal: &[f64],
        kappa: &[f64],
        weights: &mut Weights,
    ) -> Result<(), Error> {
        let ls = DecoderFit::new(resp, fit, demo, qd, qdd, s, y_init, goal, kappa);
        if fit.minimax_iterations == 0 {
            ls.fit_shared(weights)
        } else {
            ls.fit_minimax(weights)
        }
    }

    fn fit_pointwise(
        &self,
        fit: &FitSettings,
        s: &[f64],
        target: &[f64],
        kappa: &[f64],
        weights: &mut Weights,
    ) -> Result<(), Error> {
        let m = self.n_basis();
        let nj = kappa.len();
        let mut phi = vec![0.0; m];
        let mut gm = DMatrix::<f64>::zeros(m, m);
        let mut rhs = DMatrix::<f64>::zeros(m, nj);
        for (i, &si) in s.iter().enumerate() {
            self.basis.eval(si, &mut phi);
            for a in 0..m {
                for b in a..m {
                    gm[(a, b)] += phi[a] * phi[b];
                }
                for j in 0..nj {
                    rhs[(a, j)] += phi[a] * target[i * nj + j] / kappa[j];
                }
            }
        }
        symmetrize_and_ridge(&mut gm, fit.ridge);
        let (_, w) = solve_spd(gm, &rhs, "pointwise fit")?;
        for j in 0..nj {
            let wj = weights.joint_mut(j);
            for a in 0..m {
                wj[a] = w[(a, j)];
            }
        }
        Ok(())
    }

    fn fit_lwr(&self, s: &[f64], target: &[f64], kappa: &[f64], weights: &mut Weights) {
        let m = self.n_basis();
        let nj = kappa.len();
        let mut psi = vec![0.0; m];
        let mut num = vec![0.0; m * nj];
        let mut den = vec![0.0; m * nj];
        for (i, &si) in s.iter().enumerate() {
            self.basis.psi(si, &mut psi);
            let gate = self.basis.gate(si);
            for j in 0..nj {
                let xi = gate * kappa[j];
                for a in 0..m {
                    num[j * m + a] += psi[a] * xi * target[i * nj + j];
                    den[j * m + a] += psi[a] * xi * xi;
                }
            }
        }
        for j in 0..nj {
            let wj = weights.joint_mut(j);
            for a in 0..m {
                let d = den[j * m + a];
                wj[a] = if d > 0.0 { num[j * m + a] / d } else { 0.0 };
            }
        }
    }

    /// End state at \(t = \tau T\) (exact to rounding: the decoder is affine in the weights and
    /// the response at the last grid node is precomputed). Velocity and acceleration at \(\tau = 1\);
    /// they scale with \(1/\tau\) and \(1/\tau^2\).
    pub fn end_state(&self, prim: &Primitive) -> Result<EndState, Error> {
        self.check_primitive(prim)?;
        let resp = self.response_for(prim.duration)?;
        Ok(self.end_state_with(&resp, prim))
    }

    fn end_state_with(&self, resp: &Response, prim: &Primitive) -> EndState {
        let nj = prim.dof();
        let tf = prim.duration;
        let mut out = EndState {
            position_error: vec![0.0; nj],
            velocity: vec![0.0; nj],
            acceleration: vec![0.0; nj],
        };
        for j in 0..nj {
            let e = self.end_error_joint(resp, prim, j);
            out.position_error[j] = e[0];
            out.velocity[j] = e[1] / tf;
            out.acceleration[j] = e[2] / (tf * tf);
        }
        out
    }

    /// End state \((e, e', e'')\) of joint `j` at \(s = 1\) in normalised time (no allocation).
    fn end_error_joint(&self, resp: &Response, prim: &Primitive, j: usize) -> [f64; 3] {
        let m = resp.m;
        let e0 = prim.y_init[j] - prim.goal[j];
        let kj = self.kappa(prim.y_init[j], prim.goal[j], prim.duration);
        let w = prim.weights.joint(j);
        let mut e = [0.0; 3];
        for (d, ed) in e.iter_mut().enumerate() {
            let row = resp.end_row(d);
            *ed = e0 * row[m] + kj * dot(&row[..m], w);
        }
        e
    }

    /// Applies the terminal correction in place; returns the largest \(|\Delta w|\).
    fn correct_with(&self, resp: &Response, prim: &mut Primitive) -> f64 {
        let tf = prim.duration;
        let mut max_change: f64 = 0.0;
        for j in 0..prim.dof() {
            let kj = self.kappa(prim.y_init[j], prim.goal[j], tf);
            let e = self.end_error_joint(resp, prim, j).map(|v| v / kj);
            let wj = prim.weights.joint_mut(j);
            for (a, w) in wj.iter_mut().enumerate() {
                let k = &resp.corr[a * 3..a * 3 + 3];
                let dw = k[0] * e[0] + k[1] * e[1] + k[2] * e[2];
                *w -= dw;
                max_change = max_change.max(dw.abs());
            }
        }
        max_change
    }

    /// Terminal correction: changes the weights so that the decoded motion ends exactly at rest
    /// at the goal at \(t = \tau T\) (for every \(\tau\)), by the smallest change of the decoded
    /// trajectory in the fit's norm (positions, velocities, accelerations on the RK4 grid, plus
    /// the ridge). Use it on weights predicted by a regression before decoding. With
    /// [`crate::TimeScale::Duration`] the \(M \times 3\) correction matrix is precomputed (about
    /// 1 µs for 6 joints); with [`crate::TimeScale::Seconds`] the responses depend on the duration
    /// and are integrated on each call (\(M + 1\) RK4 passes, allocating). Also reports the end
    /// state before the correction (allocating); [`Dmp::correct_end_state_in_place`] does not.
    pub fn correct_end_state(&self, prim: &mut Primitive) -> Result<EndCorrection, Error> {
        self.check_primitive(prim)?;
        let resp = self.response_for(prim.duration)?;
        let before = self.end_state_with(&resp, prim);
        let max_weight_change = self.correct_with(&resp, prim);
        Ok(EndCorrection {
            before,
            max_weight_change,
        })
    }

    /// [`Dmp::correct_end_state`] without the report: returns the largest absolute change of a
    /// weight (weight units). Allocates nothing with [`crate::TimeScale::Duration`] (the
    /// default); with [`crate::TimeScale::Seconds`] it integrates and allocates the
    /// duration-dependent responses on each call.
    pub fn correct_end_state_in_place(&self, prim: &mut Primitive) -> Result<f64, Error> {
        self.check_primitive(prim)?;
        let resp = self.response_for(prim.duration)?;
        Ok(self.correct_with(&resp, prim))
    }

    pub(crate) fn check_primitive(&self, prim: &Primitive) -> Result<(), Error> {
        prim.check()?;
        if prim.weights.n_basis != self.n_basis() {
            return Err(Error::Shape {
                expected_joints: prim.dof(),
                expected_basis: self.n_basis(),
                got_joints: prim.weights.dof,
                got_basis: prim.weights.n_basis,
            });
        }
        Ok(())
    }
}

/// Squared row weights of positions, velocities and accelerations, with [`RowScale::Peak`]
/// divided by the squared peaks over joints and samples of |e|, |T qd|, |T^2 qdd| (1 for a
/// motion at rest).
fn row_weights(fit: &FitSettings, demo: &Demo, qd: &[f64], qdd: &[f64], goal: &[f64]) -> [f64; 3] {
    let nj = demo.dof;
    let k = demo.times.len();
    let tf = demo.duration();
    let mut w2 = [
        fit.weight_position.powi(2),
        fit.weight_velocity.powi(2),
        fit.weight_acceleration.powi(2),
    ];
    if fit.row_scale == RowScale::Peak {
        let mut peak = [0.0f64; 3];
        for i in 0..k {
            for j in 0..nj {
                let ix = i * nj + j;
                peak[0] = peak[0].max((demo.q[ix] - goal[j]).abs());
                peak[1] = peak[1].max((tf * qd[ix]).abs());
                peak[2] = peak[2].max((tf * tf * qdd[ix]).abs());
            }
        }
        for d in 0..3 {
            if peak[d] > 1e-12 {
                w2[d] /= peak[d] * peak[d];
            }
        }
    }
    w2
}

/// The least-squares problem of the decoder fit: the decoder rows at the sample times, the
/// right-hand sides of every joint and the end-state constraint.
struct DecoderFit<'a> {
    fit: &'a FitSettings,
    nj: usize,
    /// Basis functions, columns per row (M + 1: the free response last) and samples.
    m: usize,
    c: usize,
    k: usize,
    /// Squared row weights ([`row_weights`]).
    w2: [f64; 3],
    /// Decoder rows at the sample times: `rows[(i * 3 + d) * c + col]`.
    rows: Vec<f64>,
    /// Right-hand sides `b[(j * k + i) * 3 + d]`: demo minus free response, over kappa.
    b: Vec<f64>,
    /// End-state rows (3 x M), transposed.
    ct: DMatrix<f64>,
    /// End-state target `end[j * 3 + d]` of each joint.
    end: Vec<f64>,
}

impl<'a> DecoderFit<'a> {
    #[allow(clippy::too_many_arguments)]
    fn new(
        resp: &Response,
        fit: &'a FitSettings,
        demo: &Demo,
        qd: &[f64],
        qdd: &[f64],
        s: &[f64],
        y_init: &[f64],
        goal: &[f64],
        kappa: &[f64],
    ) -> Self {
        let nj = demo.dof;
        let m = resp.m;
        let c = m + 1;
        let k = s.len();
        let tf = demo.duration();
        let w2 = row_weights(fit, demo, qd, qdd, goal);
        let mut rows = vec![0.0; k * 3 * c];
        let mut tmp = vec![0.0; 4 * c];
        for (i, &si) in s.iter().enumerate() {
            resp.rows_at(si, &mut tmp);
            rows[i * 3 * c..(i + 1) * 3 * c].copy_from_slice(&tmp[..3 * c]);
        }
        let mut b = vec![0.0; nj * k * 3];
        for i in 0..k {
            for j in 0..nj {
                let ix = i * nj + j;
                let targets = [demo.q[ix] - goal[j], tf * qd[ix], tf * tf * qdd[ix]];
                for d in 0..3 {
                    let free = rows[(i * 3 + d) * c + m];
                    b[(j * k + i) * 3 + d] = (targets[d] - (y_init[j] - goal[j]) * free) / kappa[j];
                }
            }
        }
        let mut ct = DMatrix::<f64>::zeros(m, 3);
        for d in 0..3 {
            for a in 0..m {
                ct[(a, d)] = resp.at(resp.n, d, a);
            }
        }
        let end = (0..nj * 3)
            .map(|i| {
                let (j, d) = (i / 3, i % 3);
                -(y_init[j] - goal[j]) * resp.at(resp.n, d, m) / kappa[j]
            })
            .collect();
        DecoderFit {
            fit,
            nj,
            m,
            c,
            k,
            w2,
            rows,
            b,
            ct,
            end,
        }
    }

    /// Weight of sample `i`'s row of derivative `d` with acceleration-row weights `omega`
    /// (None: all 1).
    fn row_weight(&self, i: usize, d: usize, omega: Option<&[f64]>) -> f64 {
        self.w2[d]
            * if d == 2 {
                omega.map_or(1.0, |o| o[i])
            } else {
                1.0
            }
    }

    /// Row `(i, d)`'s basis columns.
    fn row(&self, i: usize, d: usize) -> &[f64] {
        let c = self.c;
        &self.rows[(i * 3 + d) * c..(i * 3 + d) * c + self.m]
    }

    /// Normal matrix with acceleration-row weights `omega` (None: all 1).
    fn gram(&self, omega: Option<&[f64]>) -> DMatrix<f64> {
        let m = self.m;
        let mut gm = DMatrix::<f64>::zeros(m, m);
        for i in 0..self.k {
            for d in 0..3 {
                let wt = self.row_weight(i, d, omega);
                if wt == 0.0 {
                    continue;
                }
                let r = self.row(i, d);
                for a in 0..m {
                    let ra = r[a] * wt;
                    if ra == 0.0 {
                        continue;
                    }
                    for bb in a..m {
                        gm[(a, bb)] += ra * r[bb];
                    }
                }
            }
        }
        symmetrize_and_ridge(&mut gm, self.fit.ridge);
        gm
    }

    /// Right-hand side of joint `j`'s normal equations.
    fn rhs_of(&self, j: usize, omega: Option<&[f64]>) -> DMatrix<f64> {
        let (m, k) = (self.m, self.k);
        let mut rhs = DMatrix::<f64>::zeros(m, 1);
        for i in 0..k {
            for d in 0..3 {
                let wt = self.row_weight(i, d, omega);
                let bv = self.b[(j * k + i) * 3 + d] * wt;
                if bv == 0.0 {
                    continue;
                }
                let r = self.row(i, d);
                for a in 0..m {
                    rhs[(a, 0)] += r[a] * bv;
                }
            }
        }
        rhs
    }

    /// Least squares with the end state as equality constraint:
    /// w = w_u - G^-1 C^T (C G^-1 C^T)^-1 (C w_u - d). One factor per normal matrix.
    fn factor(&self, gm: DMatrix<f64>) -> Result<Factor, Error> {
        let chol = gm.cholesky().ok_or(Error::Singular {
            what: "decoder fit",
        })?;
        let gi_ct = chol.solve(&self.ct);
        let s_inv = (self.ct.transpose() * &gi_ct)
            .try_inverse()
            .ok_or(Error::Singular {
                what: "end-state constraint",
            })?;
        Ok(Factor { chol, gi_ct, s_inv })
    }

    /// Joint `j`'s weights from a factor and its right-hand side.
    fn solve(&self, f: &Factor, rhs: DMatrix<f64>, j: usize) -> Vec<f64> {
        let m = self.m;
        let mut w = f.chol.solve(&rhs);
        if self.fit.exact_end_state {
            let mut res = DMatrix::<f64>::zeros(3, 1);
            for d in 0..3 {
                let cw: f64 = (0..m).map(|a| self.ct[(a, d)] * w[(a, 0)]).sum();
                res[(d, 0)] = cw - self.end[j * 3 + d];
            }
            w -= &f.gi_ct * (&f.s_inv * res);
        }
        w.column(0).iter().copied().collect()
    }

    /// One normal matrix and one factorisation shared by all joints.
    fn fit_shared(&self, weights: &mut Weights) -> Result<(), Error> {
        let f = self.factor(self.gram(None))?;
        for j in 0..self.nj {
            let w = self.solve(&f, self.rhs_of(j, None), j);
            weights.joint_mut(j).copy_from_slice(&w);
        }
        Ok(())
    }

    /// Lawson's iteration towards the smallest maximum acceleration error, per joint.
    fn fit_minimax(&self, weights: &mut Weights) -> Result<(), Error> {
        let k = self.k;
        let mut omega = vec![1.0; k];
        for j in 0..self.nj {
            omega.fill(1.0);
            let solve = |omega: &[f64]| -> Result<Vec<f64>, Error> {
                let f = self.factor(self.gram(Some(omega)))?;
                Ok(self.solve(&f, self.rhs_of(j, Some(omega)), j))
            };
            let mut w = solve(&omega)?;
            for _ in 0..self.fit.minimax_iterations {
                let mut sum = 0.0;
                for i in 0..k {
                    let r = self.row(i, 2);
                    let pred: f64 = r.iter().zip(&w).map(|(x, y)| x * y).sum();
                    let res = (pred - self.b[(j * k + i) * 3 + 2]).abs();
                    omega[i] *= res + 1e-12;
                    sum += omega[i];
                }
                let scale = k as f64 / sum;
                for o in &mut omega {
                    *o = (*o * scale).max(1e-6);
                }
                w = solve(&omega)?;
            }
            weights.joint_mut(j).copy_from_slice(&w);
        }
        Ok(())
    }
}
