//! A primal-dual interior-point method (Mehrotra predictor-corrector) for convex QPs whose
//! Hessian is banded apart from one dense "border" variable, with two-sided sparse rows:
//!
//! ```text
//! min ½ yᵀ P y + cᵀ y   s.t.   lo_r ≤ g_rᵀ y ≤ hi_r   (lo_r or hi_r may be infinite),
//! y = (θ, u),  θ ∈ R^nb,  P = [[B, p], [pᵀ, p_uu]],  B banded (half-bandwidth bw).
//! ```
//!
//! Every row's θ-part must fit in the band (`max index - min index ≤ bw`). Each interior-point
//! iteration forms the normal matrix `M = P + Gᵀ Σ G` (`Σ = Z S⁻¹`; both sides of a two-sided row
//! share one rank-one term), factors its banded block by a band Cholesky, eliminates the border
//! by a scalar Schur complement, and solves twice (predictor and corrector).
//!
//! Why hand-written: the SQP's QPs (595 variables, 2306 rows for 6 joints and 32 intervals) have,
//! after the equality constraints are eliminated by a local (B-spline) null-space basis, a
//! 175-variable normal matrix of half-bandwidth 18 plus the global time variable. A general
//! sparse interior-point solver (Clarabel, measured: 99 % of the SQP time) factors the full
//! 2517-row KKT system instead; no maintained Rust crate solves banded/multi-stage QPs
//! (HPIPM/acados-style solvers are C and need the stage-wise OCP form, which the global duration
//! and the terminal constraints do not have).

// Banded kernels index several arrays with the same offsets; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

mod kernels;

use kernels::{axpy, band_solve, bordered_band_times, dot};

/// Fraction of the step to the boundary taken per iteration (Clarabel's `max_step_fraction`
/// in the SQP's settings). Measured with the warm start on 100 queries: 0.99 / 0.995 / 0.999
/// gave 4.9 / 4.8 / 4.5 iterations per QP, durations identical.
const STEP_FRACTION: f64 = 0.995;

/// Tolerances of [`BandQp::solve`] (same meaning as Clarabel's `tol_gap_abs`, `tol_gap_rel`,
/// `tol_feas`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tolerances {
    pub gap_abs: f64,
    pub gap_rel: f64,
    pub feas: f64,
    pub max_iter: usize,
    /// One step of iterative refinement on the normal equations per solve.
    pub refine: bool,
}

/// Outcome of [`BandQp::solve`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum QpStatus {
    Solved,
    MaxIterations,
    NumericalError,
}

/// Problem data and interior-point workspace; all buffers are sized by [`BandQp::resize`] and
/// reused (no allocation in [`BandQp::solve`]).
#[derive(Clone, Debug, Default)]
pub(crate) struct BandQp {
    /// Banded dimension.
    pub nb: usize,
    /// Half-bandwidth.
    pub bw: usize,
    /// `B` lower band, row-major: `pb[i * (bw + 1) + bw - (i - j)] = B[i][j]`, `i - bw ≤ j ≤ i`.
    pub pb: Vec<f64>,
    /// Border column `P[θ_i][u]`, length `nb`.
    pub pu: Vec<f64>,
    /// `P[u][u]`.
    pub puu: f64,
    /// Linear term, length `nb + 1` (`u` last).
    pub c: Vec<f64>,
    /// Row pointers into `ri`/`rv` (CSR of the θ-parts, indices ascending within a row).
    pub rp: Vec<usize>,
    /// θ indices of the rows.
    pub ri: Vec<usize>,
    /// Values of the rows.
    pub rv: Vec<f64>,
    /// `u` coefficient of each row.
    pub ru: Vec<f64>,
    /// Whether a row's θ indices are consecutive (dense kernels), set in `solve`.
    contig: Vec<bool>,
    /// Lower bounds (`-inf` when absent).
    pub lo: Vec<f64>,
    /// Upper bounds (`+inf` when absent).
    pub hi: Vec<f64>,
    // one-sided constraints sgn * g_r^T y <= h, built in `solve`
    c_row: Vec<usize>,
    c_sgn: Vec<f64>,
    c_h: Vec<f64>,
    /// Primal solution, length `nb + 1`.
    pub y: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    /// Multiplier of each row's upper bound (0 if absent), after `solve`.
    pub z_hi: Vec<f64>,
    /// Multiplier of each row's lower bound (0 if absent), after `solve`.
    pub z_lo: Vec<f64>,
    /// Interior-point iterations of the last `solve`.
    pub iterations: usize,
    /// Warm start when positive: start from the caller's `y` and the previous solve's
    /// multipliers, slacks and multipliers raised to at least this value (without previous
    /// multipliers: slacks at least 1, multipliers 0.1). Zero: least-squares cold start.
    pub warm: f64,
    /// Whether a previous solve left multipliers of the current layout.
    pub have_prev: bool,
    // workspace
    mb: Vec<f64>,
    lb: Vec<f64>,
    /// Reciprocals of the factor's diagonal.
    dinv: Vec<f64>,
    /// `z / s` per one-sided constraint (this iteration).
    zs: Vec<f64>,
    mu_b: Vec<f64>,
    muu: f64,
    wb: Vec<f64>,
    schur: f64,
    gy: Vec<f64>,
    rw: Vec<f64>,
    rd: Vec<f64>,
    rpv: Vec<f64>,
    t: Vec<f64>,
    rhs: Vec<f64>,
    dy: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
    ds_a: Vec<f64>,
    dz_a: Vec<f64>,
    gdy: Vec<f64>,
    tmp: Vec<f64>,
    res: Vec<f64>,
}

impl BandQp {
    /// Sizes the buffers for `nb` banded variables, half-bandwidth `bw` and `nrows` rows with
    /// `nnz` θ-entries in total.
    pub fn resize(&mut self, nb: usize, bw: usize, nrows: usize, nnz: usize) {
        self.nb = nb;
        self.bw = bw;
        let w = bw + 1;
        let ny = nb + 1;
        self.pb.resize(nb * w, 0.0);
        self.pu.resize(nb, 0.0);
        self.c.resize(ny, 0.0);
        self.rp.resize(nrows + 1, 0);
        self.ri.resize(nnz, 0);
        self.rv.resize(nnz, 0.0);
        for v in [
            &mut self.ru,
            &mut self.lo,
            &mut self.hi,
            &mut self.z_hi,
            &mut self.z_lo,
            &mut self.gy,
            &mut self.rw,
            &mut self.tmp,
        ] {
            v.resize(nrows, 0.0);
        }
        for v in [
            &mut self.y,
            &mut self.rd,
            &mut self.rhs,
            &mut self.dy,
            &mut self.res,
        ] {
            v.resize(ny, 0.0);
        }
        self.mb.resize(nb * w, 0.0);
        self.lb.resize(nb * w, 0.0);
        self.dinv.resize(nb, 0.0);
        self.mu_b.resize(nb, 0.0);
        self.wb.resize(nb, 0.0);
        let m1 = 2 * nrows;
        self.c_row.reserve(m1);
        self.c_sgn.reserve(m1);
        self.c_h.reserve(m1);
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.rpv,
            &mut self.t,
            &mut self.ds,
            &mut self.dz,
            &mut self.ds_a,
            &mut self.dz_a,
            &mut self.gdy,
        ] {
            v.reserve(m1);
        }
    }

    fn nrows(&self) -> usize {
        self.rp.len() - 1
    }

    /// `out_r = g_rᵀ x` for every row.
    fn rows_times(&self, x: &[f64], out: &mut [f64]) {
        let nb = self.nb;
        let (rp, ri, rv, ru, contig) = (
            &self.rp[..],
            &self.ri[..],
            &self.rv[..],
            &self.ru[..],
            &self.contig[..],
        );
        let xu = x[nb];
        for r in 0..rp.len() - 1 {
            let (e0, e1) = (rp[r], rp[r + 1]);
            let g = &rv[e0..e1];
            let idx = &ri[e0..e1];
            let mut acc = ru[r] * xu;
            if contig[r] && e1 > e0 {
                let s0 = idx[0];
                acc += dot(g, &x[s0..s0 + g.len()]);
            } else {
                for (&i, &v) in idx.iter().zip(g) {
                    acc += v * x[i];
                }
            }
            out[r] = acc;
        }
    }

    /// `out += Σ_r coef_r g_r`.
    fn rows_transpose_add(&self, coef: &[f64], out: &mut [f64]) {
        let nb = self.nb;
        let (rp, ri, rv, ru, contig) = (
            &self.rp[..],
            &self.ri[..],
            &self.rv[..],
            &self.ru[..],
            &self.contig[..],
        );
        let mut ou = 0.0;
        for r in 0..rp.len() - 1 {
            let k = coef[r];
            if k == 0.0 {
                continue;
            }
            ou += k * ru[r];
            let (e0, e1) = (rp[r], rp[r + 1]);
            let g = &rv[e0..e1];
            let idx = &ri[e0..e1];
            if contig[r] && e1 > e0 {
                let s0 = idx[0];
                axpy(k, g, &mut out[s0..s0 + g.len()]);
            } else {
                for (&i, &v) in idx.iter().zip(g) {
                    out[i] += k * v;
                }
            }
        }
        out[nb] += ou;
    }

    /// `out = P x`.
    fn p_times(&self, x: &[f64], out: &mut [f64]) {
        bordered_band_times(&self.pb, &self.pu, self.puu, self.nb, self.bw, x, out);
    }

    /// Builds `M = P + Σ_r w_r g_r g_rᵀ` (w in `self.rw`) and factors it.
    fn factor(&mut self) -> bool {
        self.form_normal();
        self.cholesky()
    }

    /// `M = P + Σ_r w_r g_r g_rᵀ` into `mb`, `mu_b`, `muu`.
    fn form_normal(&mut self) {
        let (bw, w) = (self.bw, self.bw + 1);
        self.mb.copy_from_slice(&self.pb);
        self.mu_b.copy_from_slice(&self.pu);
        let mut muu = self.puu;
        {
            // Locals: disjoint borrows let the compiler keep the pointers in registers.
            let (rp, ri, rv, ru, rw, contig) = (
                &self.rp[..],
                &self.ri[..],
                &self.rv[..],
                &self.ru[..],
                &self.rw[..],
                &self.contig[..],
            );
            let mb = &mut self.mb[..];
            let mu_b = &mut self.mu_b[..];
            for r in 0..rp.len() - 1 {
                let wr = rw[r];
                if wr == 0.0 {
                    continue;
                }
                let (e0, e1) = (rp[r], rp[r + 1]);
                let ur = ru[r];
                let g = &rv[e0..e1];
                if contig[r] && e1 > e0 {
                    let s0 = ri[e0];
                    for (a, &ga) in g.iter().enumerate() {
                        let ia = s0 + a;
                        let va = wr * ga;
                        let base = ia * w + bw - ia;
                        axpy(va, &g[..=a], &mut mb[base + s0..=base + ia]);
                        mu_b[ia] += va * ur;
                    }
                } else {
                    let idx = &ri[e0..e1];
                    for (a, (&ia, &ga)) in idx.iter().zip(g).enumerate() {
                        let va = wr * ga;
                        let base = ia * w + bw - ia;
                        for (&ib, &gb) in idx[..=a].iter().zip(&g[..=a]) {
                            mb[base + ib] += va * gb;
                        }
                        mu_b[ia] += va * ur;
                    }
                }
                muu += wr * ur * ur;
            }
        }
        self.muu = muu;
    }

    /// Band Cholesky of `mb` into `lb` and the border's Schur complement.
    fn cholesky(&mut self) -> bool {
        let (nb, bw) = (self.nb, self.bw);
        let w = bw + 1;
        // Band Cholesky B = L Lᵀ (row-oriented; rows of L are contiguous in `lb`).
        self.lb.copy_from_slice(&self.mb);
        let lb = &mut self.lb[..];
        let dinv = &mut self.dinv[..];
        for i in 0..nb {
            let j0 = i.saturating_sub(bw);
            let bi = i * w + bw - i;
            let (head, tail) = lb.split_at_mut(i * w);
            // Row i of L: tail[col(k)] for k in j0..=i (col(k) = bw + k - i, never negative
            // there since k >= j0 >= i - bw; written in this order so no step underflows).
            let col = |k: usize| bw + k - i;
            let row_i = &mut tail[..w];
            for j in j0..i {
                let bj = j * w + bw - j;
                let k0 = j0.max(j.saturating_sub(bw));
                let acc = row_i[col(j)] - dot(&row_i[col(k0)..col(j)], &head[bj + k0..bj + j]);
                row_i[col(j)] = acc * dinv[j];
            }
            let li = &row_i[col(j0)..bw];
            let mut d = row_i[bw] - dot(li, li);
            let orig = self.mb[bi + i];
            if !d.is_finite() || !orig.is_finite() {
                return false;
            }
            if d <= 1e-13 * orig.abs().max(1e-300) {
                // Collapsed pivot: drop the direction (standard normal-equations safeguard).
                d = 1e64;
            }
            let l = d.sqrt();
            row_i[bw] = l;
            dinv[i] = 1.0 / l;
        }
        // Border: w = B⁻¹ p, Schur complement of u.
        self.wb.copy_from_slice(&self.mu_b);
        band_solve(&self.lb, &self.dinv, nb, bw, &mut self.wb);
        let mut s = self.muu;
        for i in 0..nb {
            s -= self.mu_b[i] * self.wb[i];
        }
        if !s.is_finite() {
            return false;
        }
        if s <= 1e-14 * self.muu.abs() {
            s = 1e-14 * self.muu.abs().max(1e-300);
        }
        self.schur = s;
        true
    }

    /// Solves `M x = rhs` in place (after [`Self::factor`]).
    fn solve_m(&self, x: &mut [f64]) {
        let nb = self.nb;
        let (xb, xu) = x.split_at_mut(nb);
        band_solve(&self.lb, &self.dinv, nb, self.bw, xb);
        let mut t = xu[0];
        for i in 0..nb {
            t -= self.mu_b[i] * xb[i];
        }
        t /= self.schur;
        for i in 0..nb {
            xb[i] -= self.wb[i] * t;
        }
        xu[0] = t;
    }

    /// `out = M x` with the formed (unfactored) `M`.
    fn m_times(&self, x: &[f64], out: &mut [f64]) {
        bordered_band_times(&self.mb, &self.mu_b, self.muu, self.nb, self.bw, x, out);
    }

    /// Newton direction for complementarity target `rc` (in `self.t` on entry:
    /// `t_c = (rc_c - z_c rp_c) / s_c`); writes `dy`, `ds`, `dz`.
    fn direction(&mut self, refine: bool) {
        let m1 = self.c_row.len();
        // rhs = -rd + Gᵀ t
        for i in 0..self.rhs.len() {
            self.rhs[i] = -self.rd[i];
        }
        self.tmp.fill(0.0);
        for c in 0..m1 {
            self.tmp[self.c_row[c]] += self.c_sgn[c] * self.t[c];
        }
        let (tmp, mut rhs) = (std::mem::take(&mut self.tmp), std::mem::take(&mut self.rhs));
        self.rows_transpose_add(&tmp, &mut rhs);
        self.dy.copy_from_slice(&rhs);
        let mut dy = std::mem::take(&mut self.dy);
        self.solve_m(&mut dy);
        if refine {
            let mut res = std::mem::take(&mut self.res);
            self.m_times(&dy, &mut res);
            for i in 0..res.len() {
                res[i] = rhs[i] - res[i];
            }
            self.solve_m(&mut res);
            for i in 0..res.len() {
                dy[i] += res[i];
            }
            self.res = res;
        }
        self.tmp = tmp;
        self.rhs = rhs;
        let mut gy = std::mem::take(&mut self.gy);
        self.rows_times(&dy, &mut gy);
        for c in 0..m1 {
            let g = self.c_sgn[c] * gy[self.c_row[c]];
            self.gdy[c] = g;
            self.ds[c] = -self.rpv[c] - g;
            self.dz[c] = self.zs[c] * g - self.t[c];
        }
        self.gy = gy;
        self.dy = dy;
    }

    fn max_step(&self) -> f64 {
        let mut a = 1.0f64;
        for c in 0..self.c_row.len() {
            if self.ds[c] < 0.0 {
                a = a.min(-self.s[c] / self.ds[c]);
            }
            if self.dz[c] < 0.0 {
                a = a.min(-self.z[c] / self.dz[c]);
            }
        }
        a
    }

    /// Start: (P + GᵀG) y = -c + Gᵀh, s = h - G y, z = G y - h, both shifted positive.
    fn cold_start(&mut self) -> bool {
        let m1 = self.c_row.len();
        let ny = self.nb + 1;
        self.rw.fill(0.0);
        for c in 0..m1 {
            self.rw[self.c_row[c]] += 1.0;
        }
        if !self.factor() {
            return false;
        }
        for i in 0..ny {
            self.y[i] = -self.c[i];
        }
        self.tmp.fill(0.0);
        for c in 0..m1 {
            self.tmp[self.c_row[c]] += self.c_sgn[c] * self.c_h[c];
        }
        let (tmp, mut y) = (std::mem::take(&mut self.tmp), std::mem::take(&mut self.y));
        self.rows_transpose_add(&tmp, &mut y);
        self.solve_m(&mut y);
        self.tmp = tmp;
        let mut gy = std::mem::take(&mut self.gy);
        self.rows_times(&y, &mut gy);
        self.y = y;
        let mut smin = f64::INFINITY;
        for c in 0..m1 {
            self.s[c] = self.c_h[c] - self.c_sgn[c] * gy[self.c_row[c]];
            smin = smin.min(self.s[c]);
        }
        self.gy = gy;
        let shift = if smin <= 0.0 { 1.0 - smin } else { 0.0 };
        for c in 0..m1 {
            self.z[c] = -self.s[c];
            self.s[c] += shift;
        }
        let zmin = self.z.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        let zshift = if zmin <= 0.0 { 1.0 - zmin } else { 0.0 };
        for c in 0..m1 {
            self.z[c] += zshift;
        }
        true
    }

    /// Solves the QP from the standard (least-squares) starting point, or warm (see `warm`).
    pub fn solve(&mut self, tol: &Tolerances) -> QpStatus {
        self.one_sided_rows();
        let m1 = self.c_row.len();
        let warm_ok = self.warm > 0.0 && self.z.len() == m1 && self.have_prev;
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.rpv,
            &mut self.t,
            &mut self.ds,
            &mut self.dz,
            &mut self.ds_a,
            &mut self.dz_a,
            &mut self.gdy,
            &mut self.zs,
        ] {
            v.resize(m1, 0.0);
        }
        self.iterations = 0;
        let norm_c = self.c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let norm_h = self.c_h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !self.start(warm_ok) {
            return QpStatus::NumericalError;
        }
        let mut status = QpStatus::MaxIterations;
        for it in 0..tol.max_iter {
            self.iterations = it;
            // Residuals. The primal residual is computed once; a step scales it by (1 - α)
            // exactly (ds = -rp - G dy by construction), so later iterations update it.
            if it == 0 {
                self.primal_residual();
            }
            let mu = match self.termination(tol, norm_c, norm_h) {
                Ok(mu) => mu,
                Err(done) => {
                    status = done;
                    break;
                }
            };
            if !self.predictor_corrector(mu, tol.refine) {
                status = QpStatus::NumericalError;
                break;
            }
            self.iterations = it + 1;
        }
        self.store_multipliers(status);
        status
    }

    /// Marks the rows with consecutive θ indices and splits the two-sided rows into one-sided
    /// constraints `sgn g_rᵀ y ≤ h`.
    fn one_sided_rows(&mut self) {
        let nrows = self.nrows();
        self.contig.clear();
        for r in 0..nrows {
            let (e0, e1) = (self.rp[r], self.rp[r + 1]);
            self.contig
                .push(e1 == e0 || self.ri[e1 - 1] - self.ri[e0] == e1 - 1 - e0);
        }
        // One-sided constraints.
        self.c_row.clear();
        self.c_sgn.clear();
        self.c_h.clear();
        for r in 0..nrows {
            if self.hi[r].is_finite() {
                self.c_row.push(r);
                self.c_sgn.push(1.0);
                self.c_h.push(self.hi[r]);
            }
            if self.lo[r].is_finite() {
                self.c_row.push(r);
                self.c_sgn.push(-1.0);
                self.c_h.push(-self.lo[r]);
            }
        }
    }

    /// Starting slacks and multipliers (and `y` for the cold start); `warm_ok` when the
    /// previous multipliers fit the current layout. False on a failed factorisation.
    fn start(&mut self, warm_ok: bool) -> bool {
        let m1 = self.c_row.len();
        if warm_ok {
            // Warm start: the caller's y, the previous multipliers, both pushed inside.
            let eps = self.warm;
            let mut gy = std::mem::take(&mut self.gy);
            self.rows_times(&self.y, &mut gy);
            for c in 0..m1 {
                self.s[c] = (self.c_h[c] - self.c_sgn[c] * gy[self.c_row[c]]).max(eps);
                self.z[c] = self.z[c].max(eps);
            }
            self.gy = gy;
        } else if self.warm > 0.0 {
            // No previous multipliers: the caller's y, slacks raised to at least 1, all
            // multipliers 0.1 (measured on 100 IRB 1100 queries: 4.5 iterations per QP and at
            // most 10 on the first QP of a solve, against 4.9 and 15 from the least-squares
            // start below).
            let mut gy = std::mem::take(&mut self.gy);
            self.rows_times(&self.y, &mut gy);
            for c in 0..m1 {
                self.s[c] = (self.c_h[c] - self.c_sgn[c] * gy[self.c_row[c]]).max(1.0);
                self.z[c] = 0.1;
            }
            self.gy = gy;
        } else if !self.cold_start() {
            return false;
        }
        true
    }

    /// Primal residual `rp = sgn G y + s - h` of the current point.
    fn primal_residual(&mut self) {
        let m1 = self.c_row.len();
        let mut gy = std::mem::take(&mut self.gy);
        self.rows_times(&self.y, &mut gy);
        for c in 0..m1 {
            self.rpv[c] = self.c_sgn[c] * gy[self.c_row[c]] + self.s[c] - self.c_h[c];
        }
        self.gy = gy;
    }

    /// Dual residual into `rd`, then the termination test: `Err` with the final status when
    /// converged or non-finite, else `Ok` with the complementarity `μ = sᵀz / m`.
    fn termination(&mut self, tol: &Tolerances, norm_c: f64, norm_h: f64) -> Result<f64, QpStatus> {
        let m1 = self.c_row.len();
        let ny = self.nb + 1;
        let (mut rp_max, mut sz, mut hz) = (0.0f64, 0.0, 0.0);
        let (mut norm_s, mut norm_z) = (0.0f64, 0.0f64);
        for c in 0..m1 {
            let (sc, zc) = (self.s[c], self.z[c]);
            rp_max = rp_max.max(self.rpv[c].abs());
            sz += sc * zc;
            hz += self.c_h[c] * zc;
            norm_s = norm_s.max(sc);
            norm_z = norm_z.max(zc);
        }
        let mut rd = std::mem::take(&mut self.rd);
        self.p_times(&self.y, &mut rd);
        let mut ypy = 0.0;
        let mut cy = 0.0;
        for i in 0..ny {
            ypy += self.y[i] * rd[i];
            cy += self.c[i] * self.y[i];
            rd[i] += self.c[i];
        }
        self.tmp.fill(0.0);
        for c in 0..m1 {
            self.tmp[self.c_row[c]] += self.c_sgn[c] * self.z[c];
        }
        self.rows_transpose_add(&self.tmp, &mut rd);
        let rd_max = rd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.rd = rd;
        let norm_y = self.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pobj = 0.5 * ypy + cy;
        let dobj = -0.5 * ypy - hz;
        let gap_abs = (pobj - dobj).abs();
        let gap_rel = gap_abs / 1f64.max(pobj.abs().min(dobj.abs()));
        let res_p = rp_max / 1f64.max(norm_h + norm_y + norm_s);
        let res_d = rd_max / 1f64.max(norm_c + norm_y + norm_z);
        if !(res_p.is_finite() && res_d.is_finite() && sz.is_finite()) {
            return Err(QpStatus::NumericalError);
        }
        if res_p <= tol.feas
            && res_d <= tol.feas
            && (gap_abs <= tol.gap_abs || gap_rel <= tol.gap_rel)
        {
            return Err(QpStatus::Solved);
        }
        Ok(sz / m1 as f64)
    }

    /// One Mehrotra iteration at complementarity `mu`: normal matrix, predictor, corrector and
    /// the step. False when the normal matrix does not factor.
    fn predictor_corrector(&mut self, mu: f64, refine: bool) -> bool {
        let m1 = self.c_row.len();
        let ny = self.nb + 1;
        // Normal matrix.
        self.rw.fill(0.0);
        for c in 0..m1 {
            let zs = self.z[c] / self.s[c];
            self.zs[c] = zs;
            self.rw[self.c_row[c]] += zs;
        }
        if !self.factor() {
            return false;
        }
        // Predictor (affine scaling): rc = s∘z.
        for c in 0..m1 {
            self.t[c] = self.z[c] - self.zs[c] * self.rpv[c];
        }
        self.direction(refine);
        let a_aff = self.max_step();
        let mut mu_aff = 0.0;
        for c in 0..m1 {
            mu_aff += (self.s[c] + a_aff * self.ds[c]) * (self.z[c] + a_aff * self.dz[c]);
        }
        mu_aff /= m1 as f64;
        let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
        self.ds_a.copy_from_slice(&self.ds);
        self.dz_a.copy_from_slice(&self.dz);
        // Corrector: rc = s∘z + ds_a∘dz_a - σμ.
        for c in 0..m1 {
            let rc = self.s[c] * self.z[c] + self.ds_a[c] * self.dz_a[c] - sigma * mu;
            self.t[c] = rc / self.s[c] - self.zs[c] * self.rpv[c];
        }
        self.direction(refine);
        let alpha = (STEP_FRACTION * self.max_step()).min(1.0);
        for i in 0..ny {
            self.y[i] += alpha * self.dy[i];
        }
        for c in 0..m1 {
            self.s[c] += alpha * self.ds[c];
            self.z[c] += alpha * self.dz[c];
            self.rpv[c] *= 1.0 - alpha;
        }
        true
    }

    /// Each row's bound multipliers from the one-sided ones; keeps them for the next warm
    /// start when the solve succeeded.
    fn store_multipliers(&mut self, status: QpStatus) {
        let m1 = self.c_row.len();
        self.have_prev = status == QpStatus::Solved;
        self.z_hi.fill(0.0);
        self.z_lo.fill(0.0);
        for c in 0..m1 {
            if self.c_sgn[c] > 0.0 {
                self.z_hi[self.c_row[c]] = self.z[c];
            } else {
                self.z_lo[self.c_row[c]] = self.z[c];
            }
        }
    }
}

#[cfg(test)]
mod tests;
