//! The immutable codec model: basis functions, the RK4 forcing table and the basis responses.

use std::borrow::Cow;

use nalgebra::DMatrix;

use crate::response::{GridKernel, Response, acceleration_metric};
use crate::{Centres, Error, Phase, Settings, TimeScale};

/// Gains of the third-order system in normalised time, from the pole magnitude `p`:
/// \(\dddot e = -p^3 e - 3p^2 \dot e - 3p \ddot e + f\).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Gains {
    pub k0: f64,
    pub k1: f64,
    pub k2: f64,
}

impl Gains {
    pub fn new(p: f64) -> Self {
        Self {
            k0: p * p * p,
            k1: 3.0 * p * p,
            k2: 3.0 * p,
        }
    }

    #[inline(always)]
    pub fn jerk(&self, e: f64, v: f64, a: f64, f: f64) -> f64 {
        f - self.k0 * e - self.k1 * v - self.k2 * a
    }
}

/// Radial basis functions on the phase, normalised and optionally gated by the phase.
#[derive(Debug, Clone)]
pub(crate) struct Basis {
    phase: Phase,
    phase_factor: bool,
    /// Centres in phase space, length M.
    centres: Vec<f64>,
    /// 1 / (2 sigma_i^2), length M.
    inv2var: Vec<f64>,
}

impl Basis {
    pub fn new(s: &Settings) -> Self {
        let m = s.n_basis;
        let ds = 1.0 / (m as f64 - 1.0);
        let mut centres = Vec::with_capacity(m);
        let mut inv2var = Vec::with_capacity(m);
        for i in 0..m {
            let u = i as f64 * ds;
            // Centre in time and the local centre spacing there.
            let (si, ds) = match s.centres {
                Centres::Uniform => (u, ds),
                Centres::Clustered { strength } => {
                    let w = 2.0 * std::f64::consts::PI * u;
                    (
                        (u - strength * w.sin() / (2.0 * std::f64::consts::PI)).clamp(0.0, 1.0),
                        (1.0 - strength * w.cos()) * ds,
                    )
                }
            };
            // sigma_i = |dx/ds|(s_i) * ds / sqrt(2h): locally psi_i ~ exp(-h (s - s_i)^2 / ds^2).
            let (c, slope) = match s.phase {
                Phase::Linear => (1.0 - si, 1.0),
                Phase::Exponential { decay } => {
                    let c = (-decay * si).exp();
                    (c, decay * c)
                }
            };
            centres.push(c);
            inv2var.push(s.width / (slope * ds).powi(2));
        }
        Self {
            phase: s.phase,
            phase_factor: s.phase_factor,
            centres,
            inv2var,
        }
    }

    /// Phase x at normalised time s (clamped to the end of the motion).
    pub fn phase(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, 1.0);
        match self.phase {
            Phase::Linear => 1.0 - s,
            Phase::Exponential { decay } => (-decay * s).exp(),
        }
    }

    /// Unnormalised RBF values psi_i(x(s)).
    pub fn psi(&self, s: f64, out: &mut [f64]) {
        let x = self.phase(s);
        for ((o, c), k) in out.iter_mut().zip(&self.centres).zip(&self.inv2var) {
            *o = (-(x - c) * (x - c) * k).exp();
        }
    }

    /// Gate factor multiplying the normalised basis (x or 1).
    pub fn gate(&self, s: f64) -> f64 {
        if self.phase_factor {
            self.phase(s)
        } else {
            1.0
        }
    }

    /// Normalised, gated basis phi_i(s) = gate(s) psi_i / sum psi (the active forcing for s <= 1;
    /// at s = 1 this is the left limit).
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        let x = self.phase(s);
        // Exponents relative to the smallest, so the normalisation never underflows.
        let mut emin = f64::INFINITY;
        for ((o, c), k) in out.iter_mut().zip(&self.centres).zip(&self.inv2var) {
            *o = (x - c) * (x - c) * k;
            emin = emin.min(*o);
        }
        let mut sum = 0.0;
        for o in out.iter_mut() {
            *o = (emin - *o).exp();
            sum += *o;
        }
        let g = self.gate(s) / sum;
        for o in out.iter_mut() {
            *o *= g;
        }
    }
}

/// The DMP³ codec model: settings, basis, the forcing table of the RK4 grid and (for
/// [`TimeScale::Duration`]) the basis responses. Built once, shared by encoding and decoding.
#[derive(Debug, Clone)]
pub struct Dmp {
    pub(crate) settings: Settings,
    pub(crate) basis: Basis,
    /// Basis values at the grid nodes, (N+1) x M; node N holds the left limit at s = 1.
    pub(crate) nodes: Vec<f64>,
    /// Basis values at the interval midpoints, N x M.
    pub(crate) mids: Vec<f64>,
    /// Non-zero range `[lo, hi)` of each node row (entries below 1e-16 of the row maximum are
    /// set to exactly zero; encoding and decoding use the same table).
    pub(crate) node_range: Vec<(usize, usize)>,
    /// Non-zero range of each midpoint row.
    pub(crate) mid_range: Vec<(usize, usize)>,
    /// Responses for the duration-independent time scale.
    pub(crate) fixed: Option<Response>,
    /// Identity of this codec (unique per [`Dmp::new`], kept by clones, which are identical and
    /// immutable): a [`crate::DecodeScratch`] reuses an integrated grid only for the codec that
    /// made it.
    pub(crate) id: u64,
}

/// Source of [`Dmp`] identities.
static NEXT_DMP_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Dmp {
    /// Builds the codec (validates the settings, tabulates the basis on the RK4 grid and, for
    /// [`TimeScale::Duration`], precomputes the basis responses used by encoding and the terminal
    /// correction).
    pub fn new(settings: Settings) -> Result<Self, Error> {
        settings.validate()?;
        let basis = Basis::new(&settings);
        let m = settings.n_basis;
        let n = settings.rk4_steps;
        let hs = 1.0 / n as f64;
        let mut nodes = vec![0.0; (n + 1) * m];
        let mut mids = vec![0.0; n * m];
        for k in 0..=n {
            let s = if k == n { 1.0 } else { k as f64 * hs };
            basis.eval(s, &mut nodes[k * m..(k + 1) * m]);
        }
        for k in 0..n {
            basis.eval((k as f64 + 0.5) * hs, &mut mids[k * m..(k + 1) * m]);
        }
        let node_range = truncate_rows(&mut nodes, m);
        let mid_range = truncate_rows(&mut mids, m);
        let mut dmp = Self {
            settings,
            basis,
            nodes,
            mids,
            node_range,
            mid_range,
            fixed: None,
            id: NEXT_DMP_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        };
        if settings.time_scale == TimeScale::Duration {
            let r = dmp.compute_response(settings.p)?;
            // The limit correction's metric, built here so that no correction allocates it.
            let g = acceleration_metric(&r.data, r.m, r.n)?;
            let _ = r.acc_metric.set(g);
            dmp.fixed = Some(r);
        }
        Ok(dmp)
    }

    /// Builds what the first limit correction would otherwise build on first use (the grid
    /// responses of the acceleration metric, about 30 M instructions at the default size), so that
    /// no correction pays for it: a runtime calls this once after loading. A codec without a fixed
    /// response (its time scale depends on the duration) has nothing to prepare.
    pub fn prepare_corrections(&self) {
        if let Some(r) = &self.fixed
            && let Some(g) = r.acc_metric.get()
        {
            r.grid_kernel.get_or_init(|| GridKernel::build(r, g));
        }
    }

    /// The settings this codec was built with.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Number of basis functions per joint.
    pub fn n_basis(&self) -> usize {
        self.settings.n_basis
    }

    /// Pole magnitude in normalised time for a motion of duration `duration` (s).
    pub(crate) fn p_eff(&self, duration: f64) -> f64 {
        match self.settings.time_scale {
            TimeScale::Duration => self.settings.p,
            TimeScale::Seconds => self.settings.p * duration,
        }
    }

    /// Factor from weight units to the forcing in normalised time.
    pub(crate) fn time_factor(&self, duration: f64) -> f64 {
        match self.settings.time_scale {
            TimeScale::Duration => 1.0,
            TimeScale::Seconds => duration.powi(3),
        }
    }

    /// Forcing scale of one joint: spatial factor (with floor) times the time factor.
    pub(crate) fn kappa(&self, y_init: f64, goal: f64, duration: f64) -> f64 {
        let spatial = if self.settings.spatial_factor {
            let d = goal - y_init;
            let fl = self.settings.spatial_floor;
            if d.abs() >= fl {
                d
            } else if d < 0.0 {
                -fl
            } else {
                fl
            }
        } else {
            1.0
        };
        spatial * self.time_factor(duration)
    }

    pub(crate) fn response_for(&self, duration: f64) -> Result<Cow<'_, Response>, Error> {
        match &self.fixed {
            Some(r) => Ok(Cow::Borrowed(r)),
            None => Ok(Cow::Owned(self.compute_response(self.p_eff(duration))?)),
        }
    }

    /// Integrates all basis responses and the free response on the RK4 grid (the same arithmetic
    /// as the decoder, column by column), then builds the terminal-correction matrix.
    fn compute_response(&self, p: f64) -> Result<Response, Error> {
        let m = self.settings.n_basis;
        let n = self.settings.rk4_steps;
        let c = m + 1;
        let g = Gains::new(p);
        let hs = 1.0 / n as f64;
        let mut data = vec![0.0; (n + 1) * 4 * c];
        // Node 0: basis columns start at rest at the goal, the free column at unit offset.
        for col in 0..c {
            let (e, f) = if col == m {
                (1.0, 0.0)
            } else {
                (0.0, self.nodes[col])
            };
            data[col] = e;
            data[3 * c + col] = g.jerk(e, 0.0, 0.0, f);
        }
        let tr = Transition::new(&g, hs);
        for k in 0..n {
            let (cur, next) = data.split_at_mut((k + 1) * 4 * c);
            let cur = &cur[k * 4 * c..];
            for col in 0..c {
                let (f1, fm, fe) = if col == m {
                    (0.0, 0.0, 0.0)
                } else {
                    (
                        self.nodes[k * m + col],
                        self.mids[k * m + col],
                        self.nodes[(k + 1) * m + col],
                    )
                };
                let y = [cur[col], cur[c + col], cur[2 * c + col]];
                let ny = tr.apply(y, f1, fm, fe);
                next[col] = ny[0];
                next[c + col] = ny[1];
                next[2 * c + col] = ny[2];
                next[3 * c + col] = g.jerk(ny[0], ny[1], ny[2], fe);
            }
        }
        let mut r = Response {
            m,
            n,
            data,
            corr: vec![0.0; m * 3],
            acc_metric: std::sync::OnceLock::new(),
            grid_kernel: std::sync::OnceLock::new(),
        };
        r.corr = self.correction_matrix(&r)?;
        Ok(r)
    }

    /// `G^{-1} C^T (C G^{-1} C^T)^{-1}` with `G` the fit's normal matrix over all grid nodes and
    /// `C` the end state (3 x M).
    fn correction_matrix(&self, r: &Response) -> Result<Vec<f64>, Error> {
        let fit = &self.settings.fit;
        let m = r.m;
        let wts = [
            fit.weight_position,
            fit.weight_velocity,
            fit.weight_acceleration,
        ];
        let mut gm = DMatrix::<f64>::zeros(m, m);
        for node in 0..=r.n {
            for (d, wd) in wts.iter().enumerate() {
                let w2 = wd * wd / (r.n + 1) as f64;
                if w2 == 0.0 {
                    continue;
                }
                for a in 0..m {
                    let ra = r.at(node, d, a) * w2;
                    for b in a..m {
                        gm[(a, b)] += ra * r.at(node, d, b);
                    }
                }
            }
        }
        symmetrize_and_ridge(&mut gm, fit.ridge.max(1e-12));
        let chol = gm.cholesky().ok_or(Error::Singular {
            what: "terminal correction",
        })?;
        let mut ct = DMatrix::<f64>::zeros(m, 3);
        for d in 0..3 {
            for a in 0..m {
                ct[(a, d)] = r.at(r.n, d, a);
            }
        }
        let gi_ct = chol.solve(&ct);
        let s = ct.transpose() * &gi_ct;
        let s_inv = s.try_inverse().ok_or(Error::Singular {
            what: "end-state constraint",
        })?;
        let k = gi_ct * s_inv;
        let mut out = vec![0.0; m * 3];
        for a in 0..m {
            for d in 0..3 {
                out[a * 3 + d] = k[(a, d)];
            }
        }
        Ok(out)
    }
}

/// Zeroes entries below 1e-16 of each row's maximum and returns each row's non-zero range.
fn truncate_rows(rows: &mut [f64], m: usize) -> Vec<(usize, usize)> {
    rows.chunks_exact_mut(m)
        .map(|row| {
            let mx = row.iter().fold(0.0f64, |a, b| a.max(*b));
            let cut = 1e-16 * mx;
            for v in row.iter_mut() {
                if *v < cut {
                    *v = 0.0;
                }
            }
            let lo = row.iter().position(|v| *v != 0.0).unwrap_or(0);
            let hi = row.iter().rposition(|v| *v != 0.0).map_or(lo, |i| i + 1);
            (lo, hi)
        })
        .collect()
}

/// Adds the relative ridge and mirrors the upper triangle.
pub(crate) fn symmetrize_and_ridge(g: &mut DMatrix<f64>, ridge: f64) {
    let m = g.nrows();
    let mean = (0..m).map(|i| g[(i, i)]).sum::<f64>() / m as f64;
    let lam = ridge * if mean > 0.0 { mean } else { 1.0 };
    for a in 0..m {
        g[(a, a)] += lam;
        for b in 0..a {
            g[(a, b)] = g[(b, a)];
        }
    }
}

/// Solves with a Cholesky factor, or reports the system.
pub(crate) fn solve_spd(
    g: DMatrix<f64>,
    rhs: &DMatrix<f64>,
    what: &'static str,
) -> Result<(nalgebra::Cholesky<f64, nalgebra::Dyn>, DMatrix<f64>), Error> {
    let chol = g.cholesky().ok_or(Error::Singular { what })?;
    let x = chol.solve(rhs);
    Ok((chol, x))
}

/// One classical RK4 step of the third-order error system over `h` (normalised time), with the
/// derivative at the start (`y[1], y[2], j1`) given and the forcing at the midpoint `fm` and the
/// end `fe`; returns the new state and its jerk with forcing `fe`.
#[inline(always)]
pub(crate) fn rk4_step(
    g: &Gains,
    y: [f64; 3],
    j1: f64,
    fm: f64,
    fe: f64,
    h: f64,
) -> ([f64; 3], f64) {
    let [e, v, a] = y;
    let hh = 0.5 * h;
    // k1 = (v, a, j1)
    let (e2, v2, a2) = (e + hh * v, v + hh * a, a + hh * j1);
    let j2 = g.jerk(e2, v2, a2, fm);
    let (e3, v3, a3) = (e + hh * v2, v + hh * a2, a + hh * j2);
    let j3 = g.jerk(e3, v3, a3, fm);
    let (e4, v4, a4) = (e + h * v3, v + h * a3, a + h * j3);
    let j4 = g.jerk(e4, v4, a4, fe);
    let h6 = h / 6.0;
    let ne = e + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4);
    let nv = v + h6 * (a + 2.0 * a2 + 2.0 * a3 + a4);
    let na = a + h6 * (j1 + 2.0 * j2 + 2.0 * j3 + j4);
    ([ne, nv, na], g.jerk(ne, nv, na, fe))
}

/// The classical RK4 step of the (linear, time-invariant) third-order system written as its exact
/// algebraic equivalent: \(y_{n+1} = P y_n + q_1 f(s_n) + q_2 f(s_n + h/2) + q_4 f(s_n + h)\).
/// Built by applying [`rk4_step`] to unit inputs, so it is the same polynomial in `h`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Transition {
    pub p: [[f64; 3]; 3],
    pub q1: [f64; 3],
    pub q2: [f64; 3],
    pub q4: [f64; 3],
}

impl Transition {
    pub fn new(g: &Gains, h: f64) -> Self {
        let mut p = [[0.0; 3]; 3];
        for c in 0..3 {
            let mut y = [0.0; 3];
            y[c] = 1.0;
            let j1 = g.jerk(y[0], y[1], y[2], 0.0);
            let (ny, _) = rk4_step(g, y, j1, 0.0, 0.0, h);
            for r in 0..3 {
                p[r][c] = ny[r];
            }
        }
        let z = [0.0; 3];
        Self {
            p,
            q1: rk4_step(g, z, 1.0, 0.0, 0.0, h).0,
            q2: rk4_step(g, z, 0.0, 1.0, 0.0, h).0,
            q4: rk4_step(g, z, 0.0, 0.0, 1.0, h).0,
        }
    }

    #[inline(always)]
    pub fn apply(&self, y: [f64; 3], f1: f64, fm: f64, fe: f64) -> [f64; 3] {
        let p = &self.p;
        let mut out = [0.0; 3];
        for r in 0..3 {
            out[r] = p[r][0] * y[0]
                + p[r][1] * y[1]
                + p[r][2] * y[2]
                + self.q1[r] * f1
                + self.q2[r] * fm
                + self.q4[r] * fe;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_a_partition_of_unity_without_gate() {
        for phase in [Phase::Linear, Phase::Exponential { decay: 3.0 }] {
            let s = Settings {
                phase,
                ..Settings::default()
            };
            let b = Basis::new(&s);
            let mut out = vec![0.0; s.n_basis];
            for k in 0..=20 {
                b.eval(k as f64 / 20.0, &mut out);
                let sum: f64 = out.iter().sum();
                assert!((sum - 1.0).abs() < 1e-14);
                assert!(out.iter().all(|v| *v >= 0.0));
            }
        }
    }

    #[test]
    fn clustered_centres_are_symmetric_denser_at_the_ends_and_uniform_at_zero() {
        let uni = Basis::new(&Settings {
            centres: Centres::Uniform,
            ..Settings::default()
        });
        let zero = Basis::new(&Settings {
            centres: Centres::Clustered { strength: 0.0 },
            ..Settings::default()
        });
        assert_eq!(uni.centres, zero.centres);
        assert_eq!(uni.inv2var, zero.inv2var);
        let beta = 0.3;
        let b = Basis::new(&Settings {
            centres: Centres::Clustered { strength: beta },
            ..Settings::default()
        });
        let m = b.centres.len();
        // Linear phase: x = 1 - s, so the centres run from 1 down to 0.
        assert_eq!((b.centres[0], b.centres[m - 1]), (1.0, 0.0));
        for i in 0..m {
            assert!((b.centres[i] + b.centres[m - 1 - i] - 1.0).abs() < 1e-14);
            assert!((b.inv2var[i] - b.inv2var[m - 1 - i]).abs() < 1e-9 * b.inv2var[i]);
        }
        for w in b.centres.windows(2) {
            assert!(w[1] < w[0]);
        }
        // Spacing ratio middle / ends close to (1 + beta) / (1 - beta) (sampled, so a bit less).
        let end = b.centres[0] - b.centres[1];
        let mid = b.centres[m / 2 - 1] - b.centres[m / 2];
        let ratio = mid / end;
        assert!(
            (1.7..=(1.0 + beta) / (1.0 - beta)).contains(&ratio),
            "{ratio}"
        );
        // Narrower basis functions where the centres are denser.
        assert!(b.inv2var[0] > 3.0 * b.inv2var[m / 2]);
    }

    #[test]
    fn transition_matrix_equals_the_stagewise_rk4_step() {
        let g = Gains::new(11.0);
        let h = 1.0 / 200.0;
        let tr = Transition::new(&g, h);
        let y = [0.3, -1.7, 4.2];
        let (f1, fm, fe) = (12.0, -3.0, 7.5);
        let j1 = g.jerk(y[0], y[1], y[2], f1);
        let (a, _) = rk4_step(&g, y, j1, fm, fe, h);
        let b = tr.apply(y, f1, fm, fe);
        for r in 0..3 {
            assert!(
                (a[r] - b[r]).abs() < 1e-13 * a[r].abs().max(1.0),
                "{a:?} {b:?}"
            );
        }
    }
}
