//! The structured QP backend: the SQP's QP (as assembled for Clarabel) restated on the null
//! space of its equality constraints and solved by the banded interior-point method of
//! [`crate::bandqp`].
//!
//! # Null-space basis
//!
//! Per joint, the equalities are the exact integration of piecewise-constant jerk plus the rest
//! conditions at both ends. With `a'_0 = a'_N = 0` the end conditions reduce to two moments of
//! the interior accelerations, `Σ_m a'_m = 0` and `σ² Σ_m (N - m) a'_m = Δq`, whose null space
//! is spanned by second differences. A unit coefficient `θ_p` (`p = 2..N-2`) moves the knots
//! `p-1, p, p+1` by
//!
//! ```math
//! \delta q' = \sigma^2\left(\tfrac16, \tfrac23, \tfrac16\right),\quad
//! v' = \sigma\left(\tfrac12, 0, -\tfrac12\right),\quad
//! a' = (1, -2, 1)
//! ```
//!
//! (a uniform cubic B-spline), and changes nothing else. So every feasible point is
//! `x = x_p + Z θ` with a particular solution `x_p` (the current accelerations with the two
//! moments corrected, integrated exactly) and a basis `Z` whose columns touch three knots:
//! the reduced Hessian `Zᵀ (P + Gᵀ Σ G) Z` of a torque row (all joints at one knot) spans three
//! knots, a jerk row four knots of one joint, hence a half-bandwidth of `3 n`
//! (18 for 6 joints) on `n (N - 3)` variables, plus the global time variable `u` as a border.
//! The equality multipliers, which the SQP's merit penalty needs, are recovered afterwards from
//! the stationarity conditions by a recursion over the knots (least squares on the two
//! constants it leaves free).

// Knot/joint loops index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::bandqp::{BandQp, QpStatus, Tolerances};
use crate::sparse::Csc;

/// Warm start of each QP of an SQP attempt after the first: the interior point starts at the
/// current iterate (θ = 0) with the previous QP's multipliers, slacks and multipliers raised to
/// at least this (the first QP of an attempt starts at the iterate with slacks ≥ 1 and
/// multipliers 0.1). Measured on 100 IRB 1100 queries (interior-point iterations per QP, all
/// durations unchanged): least-squares cold start every QP 11.9; warm with floor 1e-1 6.4,
/// 1e-2 5.3, 1e-3 4.9, 1e-4 4.6 (first QPs cold); first QPs from the iterate as well 4.5.
const WARM_FLOOR: f64 = 1e-4;

/// Pattern-dependent data (built once per QP sparsity pattern) and buffers.
#[derive(Clone, Debug, Default)]
pub(crate) struct Reduced {
    nv: usize,
    big_n: usize,
    nz: usize,
    m: usize,
    m_eq: usize,
    /// Number of θ variables `nv (N - 3)`.
    nb: usize,
    /// Z rows: for x-index i, entries `zrow_ptr[i]..zrow_ptr[i + 1]` of (`zrow_idx`, `zrow_val`);
    /// the index `nb` is `u`.
    zrow_ptr: Vec<usize>,
    zrow_idx: Vec<usize>,
    zrow_val: Vec<f64>,
    /// CSR of A's rows: pointers, columns, and CSC position of each entry.
    csr_ptr: Vec<usize>,
    csr_col: Vec<usize>,
    csr_src: Vec<usize>,
    csr_val: Vec<f64>,
    /// Logical rows: first Clarabel row and whether the next row is its negation.
    lrow: Vec<(usize, bool)>,
    /// Fingerprint of the pattern the above was built for.
    pattern_nnz: (usize, usize),
    /// Whether the start is in motion: every knot entry's Z row then ends with a `u` entry
    /// (the start rows' response ζ, refreshed every QP; see `particular_solution`).
    moving: bool,
    /// Responses of the particular solution to a unit start velocity and a unit start
    /// acceleration (no interior accelerations, no displacement): `[q, v, a]` per knot.
    resp: [[Vec<f64>; 3]; 2],
    built: bool,
    /// Particular solution, length nz.
    xp: Vec<f64>,
    scratch: Vec<f64>,
    w: Vec<f64>,
    r: Vec<f64>,
    /// Per-knot scratch: accelerations (N + 1) and the multiplier recursion (5 × N).
    acc: Vec<f64>,
    rec: [Vec<f64>; 5],
    /// The band QP.
    pub qp: BandQp,
}

/// `(θ index, coefficient)` contributions of `θ_p` to knot `k` for `kind` (0 q, 1 v, 2 a).
fn basis_coef(kind: usize, o: isize, sigma: f64) -> f64 {
    let i = (o + 1) as usize;
    match kind {
        0 => [
            sigma * sigma / 6.0,
            2.0 * sigma * sigma / 3.0,
            sigma * sigma / 6.0,
        ][i],
        1 => [sigma / 2.0, 0.0, -sigma / 2.0][i],
        _ => [1.0, -2.0, 1.0][i],
    }
}

impl Reduced {
    #[inline]
    fn ix(&self, k: usize, kind: usize, j: usize) -> usize {
        1 + k * 3 * self.nv + kind * self.nv + j
    }

    /// Builds the pattern-dependent data for the QP shape and the given A pattern.
    fn build(&mut self, nv: usize, big_n: usize, m_eq: usize, p: &Csc, a: &Csc, moving: bool) {
        self.nv = nv;
        self.moving = moving;
        self.big_n = big_n;
        self.nz = a.n;
        self.m = a.m;
        self.m_eq = m_eq;
        let n = nv;
        let nb = n * (big_n - 3);
        self.nb = nb;
        let sigma = 1.0 / big_n as f64;
        // Z rows.
        self.zrow_ptr.clear();
        self.zrow_idx.clear();
        self.zrow_val.clear();
        self.zrow_ptr.push(0);
        self.zrow_idx.push(nb);
        self.zrow_val.push(1.0);
        self.zrow_ptr.push(1);
        for k in 0..=big_n {
            for kind in 0..3 {
                for j in 0..n {
                    for pp in [k as isize - 1, k as isize, k as isize + 1] {
                        if pp >= 2 && pp <= big_n as isize - 2 {
                            let c = basis_coef(kind, k as isize - pp, sigma);
                            if c != 0.0 {
                                self.zrow_idx.push((pp as usize - 2) * n + j);
                                self.zrow_val.push(c);
                            }
                        }
                    }
                    if moving {
                        self.zrow_idx.push(nb);
                        self.zrow_val.push(0.0);
                    }
                    self.zrow_ptr.push(self.zrow_idx.len());
                }
            }
        }
        debug_assert_eq!(self.zrow_ptr.len(), self.nz + 1);
        // CSR of A.
        let m = a.m;
        self.csr_ptr.clear();
        self.csr_ptr.resize(m + 1, 0);
        for &r in &a.rowval {
            self.csr_ptr[r + 1] += 1;
        }
        for r in 0..m {
            self.csr_ptr[r + 1] += self.csr_ptr[r];
        }
        let nnz = a.rowval.len();
        self.csr_col.resize(nnz, 0);
        self.csr_src.resize(nnz, 0);
        self.csr_val.resize(nnz, 0.0);
        let mut next = self.csr_ptr.clone();
        for c in 0..a.n {
            for e in a.colptr[c]..a.colptr[c + 1] {
                let r = a.rowval[e];
                self.csr_col[next[r]] = c;
                self.csr_src[next[r]] = e;
                next[r] += 1;
            }
        }
        for e in 0..nnz {
            self.csr_val[e] = a.nzval[self.csr_src[e]];
        }
        // Logical rows (pairs r, r+1 with r+1 = -r).
        self.lrow.clear();
        let mut r = m_eq;
        while r < m {
            let paired = r + 1 < m && self.is_negated_pair(r);
            self.lrow.push((r, paired));
            r += if paired { 2 } else { 1 };
        }
        // θ patterns of the logical rows, and the bandwidth.
        let nl = self.lrow.len();
        let mut ptr = Vec::with_capacity(nl + 1);
        let mut idx = Vec::new();
        let mut mark = vec![false; nb];
        let mut bw = 0usize;
        ptr.push(0);
        for &(r, _) in &self.lrow {
            let start = idx.len();
            for e in self.csr_ptr[r]..self.csr_ptr[r + 1] {
                let i = self.csr_col[e];
                for f in self.zrow_ptr[i]..self.zrow_ptr[i + 1] {
                    let t = self.zrow_idx[f];
                    if t < nb && !mark[t] {
                        mark[t] = true;
                        idx.push(t);
                    }
                }
            }
            idx[start..].sort_unstable();
            for &t in &idx[start..] {
                mark[t] = false;
            }
            if idx.len() > start {
                bw = bw.max(idx[idx.len() - 1] - idx[start]);
            }
            ptr.push(idx.len());
        }
        // The Hessian's reduced pattern.
        for c in 0..p.n {
            for e in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[e];
                for f in self.zrow_ptr[r]..self.zrow_ptr[r + 1] {
                    for g in self.zrow_ptr[c]..self.zrow_ptr[c + 1] {
                        let (ta, tb) = (self.zrow_idx[f], self.zrow_idx[g]);
                        if ta < nb && tb < nb {
                            bw = bw.max(ta.abs_diff(tb));
                        }
                    }
                }
            }
        }
        self.qp.resize(nb, bw, nl, idx.len());
        self.qp.rp.copy_from_slice(&ptr);
        self.qp.ri.copy_from_slice(&idx);
        self.xp.resize(self.nz, 0.0);
        self.scratch.resize(nb + 1, 0.0);
        self.w.resize(self.nz, 0.0);
        self.r.resize(self.nz, 0.0);
        self.acc.resize(big_n + 1, 0.0);
        if moving {
            self.resp = [
                particular_response(big_n, 1.0, 0.0),
                particular_response(big_n, 0.0, 1.0),
            ];
        }
        for v in &mut self.rec {
            v.resize(big_n, 0.0);
        }
        self.pattern_nnz = (p.rowval.len(), nnz);
        self.built = true;
    }

    fn is_negated_pair(&self, r: usize) -> bool {
        let (a0, a1) = (self.csr_ptr[r], self.csr_ptr[r + 1]);
        let (b0, b1) = (self.csr_ptr[r + 1], self.csr_ptr[r + 2]);
        a1 - a0 == b1 - b0
            && (0..a1 - a0).all(|e| {
                self.csr_col[a0 + e] == self.csr_col[b0 + e]
                    && self.csr_val[a0 + e] == -self.csr_val[b0 + e]
            })
    }

    /// The particular solution of the last QP (length nz).
    #[cfg(test)]
    pub fn particular(&self) -> &[f64] {
        &self.xp
    }

    /// Number of θ variables.
    #[cfg(test)]
    pub fn nb(&self) -> usize {
        self.nb
    }

    /// Column `t` of the basis Z in x-space (length nz).
    #[cfg(test)]
    pub fn basis_column(&self, t: usize) -> Vec<f64> {
        let mut col = vec![0.0; self.nz];
        for i in 0..self.nz {
            for f in self.zrow_ptr[i]..self.zrow_ptr[i + 1] {
                if self.zrow_idx[f] == t {
                    col[i] += self.zrow_val[f];
                }
            }
        }
        col
    }

    /// Forgets the previous multipliers: the next QP starts cold (each SQP attempt starts so,
    /// which keeps a solve independent of what the workspace solved before).
    pub fn forget_warm_start(&mut self) {
        self.qp.have_prev = false;
    }

    /// Solves the QP `min ½xᵀPx + qᵀx, A x + s = b, s ∈ {0}^m_eq × R₊` (P upper triangle),
    /// writing the primal solution to `x` (length nz) and the multipliers to `zc` (length m, in
    /// Clarabel's row order and sign convention). `z_cur` is the current SQP iterate (its
    /// accelerations seed the particular solution), `dq` the motion per joint and `qs` the row
    /// scale of the equalities. `start` is the start rows' linearisation of a moving start,
    /// per joint `(v'_0, dv'_0/du, a'_0, da'_0/du)` at `z_cur[0]` (`None` at rest).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        nv: usize,
        big_n: usize,
        m_eq: usize,
        p: &Csc,
        qv: &[f64],
        a: &Csc,
        b: &[f64],
        z_cur: &[f64],
        dq: &[f64],
        start: Option<&[f64]>,
        qs: f64,
        tol: &Tolerances,
        x: &mut [f64],
        zc: &mut [f64],
    ) -> (QpStatus, usize) {
        let rebuild = self.update_pattern(nv, big_n, m_eq, p, a, start.is_some());
        let nb = self.nb;
        match start {
            None => self.particular_solution(z_cur, dq),
            Some(lin) => self.particular_solution_moving(z_cur, dq, lin),
        }
        self.reduced_objective(p, qv);
        self.reduced_rows(b);
        // Warm start at the current iterate: θ = 0 is x_p, which is the iterate itself when the
        // iterate satisfies the equalities.
        self.qp.warm = WARM_FLOOR;
        if self.qp.warm > 0.0 {
            self.qp.y.fill(0.0);
            self.qp.y[nb] = z_cur[0];
        }
        if rebuild {
            self.qp.have_prev = false;
        }
        let status = self.qp.solve(tol);
        let iters = self.qp.iterations;
        self.expand_solution(x, zc);
        self.equality_multipliers(p, qv, a, x, zc, qs);
        (status, iters)
    }

    /// Refreshes the row values of A, rebuilding the pattern-dependent data when the shape or
    /// the pattern changed (or a row pair stopped being a negation); returns whether it did.
    fn update_pattern(
        &mut self,
        nv: usize,
        big_n: usize,
        m_eq: usize,
        p: &Csc,
        a: &Csc,
        moving: bool,
    ) -> bool {
        let rebuild = !self.built
            || self.nv != nv
            || self.big_n != big_n
            || self.m_eq != m_eq
            || self.moving != moving
            || self.pattern_nnz != (p.rowval.len(), a.rowval.len());
        if rebuild {
            self.build(nv, big_n, m_eq, p, a, moving);
        } else {
            for e in 0..self.csr_val.len() {
                self.csr_val[e] = a.nzval[self.csr_src[e]];
            }
            let ok = self
                .lrow
                .iter()
                .all(|&(r, paired)| !paired || self.is_negated_pair(r));
            if !ok {
                self.build(nv, big_n, m_eq, p, a, moving);
            }
        }
        rebuild
    }

    /// Particular solution `x_p`: interior accelerations of the iterate `z_cur`, two moments
    /// corrected so that the motion ends at `dq` at rest, integrated exactly.
    fn particular_solution(&mut self, z_cur: &[f64], dq: &[f64]) {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        self.xp.fill(0.0);
        for j in 0..n {
            let (mut s0, mut s1) = (0.0, 0.0);
            for mm in 1..big_n {
                let am = z_cur[self.ix(mm, 2, j)];
                s0 += am;
                s1 += (big_n - mm) as f64 * am;
            }
            let c1 = (dq[j] / (sigma * sigma) - s1 + s0) / (big_n as f64 - 2.0);
            let c2 = -s0 - c1;
            let mut acc = std::mem::take(&mut self.acc);
            acc[0] = 0.0;
            acc[big_n] = 0.0;
            for k in 1..big_n {
                acc[k] = z_cur[self.ix(k, 2, j)];
            }
            acc[1] += c1;
            acc[big_n - 1] += c2;
            let (mut qk, mut vk) = (0.0, 0.0);
            for k in 0..=big_n {
                if k > 0 {
                    let (a0, a1) = (acc[k - 1], acc[k]);
                    qk += sigma * vk + sigma * sigma * (a0 / 3.0 + a1 / 6.0);
                    vk += 0.5 * sigma * (a0 + a1);
                }
                let (iq, iv, ia) = (self.ix(k, 0, j), self.ix(k, 1, j), self.ix(k, 2, j));
                self.xp[iq] = qk;
                self.xp[iv] = vk;
                self.xp[ia] = acc[k];
            }
            self.acc = acc;
        }
    }

    /// Particular solution of a moving start: as [`Self::particular_solution`], from the start
    /// state `(v'_0, a'_0)` of the start rows' tangent at `u0 = z_cur[0]` (the end moments gain
    /// the start's terms, the integration starts from it). The start rows make `x_p` affine in
    /// `u`: `x = (x_p(u0) - ζ u0) + ζ u + Z θ` with ζ the response to the tangent's slopes,
    /// written into the knots' `u` entries of Z.
    fn particular_solution_moving(&mut self, z_cur: &[f64], dq: &[f64], lin: &[f64]) {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        let u0 = z_cur[0];
        self.xp.fill(0.0);
        for j in 0..n {
            let (v0, dv0, a0, da0) = (lin[4 * j], lin[4 * j + 1], lin[4 * j + 2], lin[4 * j + 3]);
            let (e0, e1) = start_moments(big_n, v0, a0);
            let (mut s0, mut s1) = (e0, e1);
            for mm in 1..big_n {
                let am = z_cur[self.ix(mm, 2, j)];
                s0 += am;
                s1 += (big_n - mm) as f64 * am;
            }
            let c1 = (dq[j] / (sigma * sigma) - s1 + s0) / (big_n as f64 - 2.0);
            let c2 = -s0 - c1;
            let mut acc = std::mem::take(&mut self.acc);
            acc[0] = a0;
            acc[big_n] = 0.0;
            for k in 1..big_n {
                acc[k] = z_cur[self.ix(k, 2, j)];
            }
            acc[1] += c1;
            acc[big_n - 1] += c2;
            let (mut qk, mut vk) = (0.0, v0);
            for k in 0..=big_n {
                if k > 0 {
                    let (a0, a1) = (acc[k - 1], acc[k]);
                    qk += sigma * vk + sigma * sigma * (a0 / 3.0 + a1 / 6.0);
                    vk += 0.5 * sigma * (a0 + a1);
                }
                for (kind, val) in [(0, qk), (1, vk), (2, acc[k])] {
                    let i = self.ix(k, kind, j);
                    let zeta = dv0 * self.resp[0][kind][k] + da0 * self.resp[1][kind][k];
                    self.xp[i] = val - zeta * u0;
                    // The u entry closes the knot's Z row (see `build`).
                    self.zrow_val[self.zrow_ptr[i + 1] - 1] = zeta;
                }
            }
            self.acc = acc;
        }
    }

    /// Reduced objective: Zᵀ P Z (band + border) and c = Zᵀ (P x_p + q).
    fn reduced_objective(&mut self, p: &Csc, qv: &[f64]) {
        let bw = self.qp.bw;
        let wd = bw + 1;
        self.qp.pb.fill(0.0);
        self.qp.pu.fill(0.0);
        self.qp.puu = 0.0;
        self.w.copy_from_slice(qv);
        for c in 0..p.n {
            for e in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[e];
                let v = p.nzval[e];
                self.w[r] += v * self.xp[c];
                if r != c {
                    self.w[c] += v * self.xp[r];
                }
                for f in self.zrow_ptr[r]..self.zrow_ptr[r + 1] {
                    for g in self.zrow_ptr[c]..self.zrow_ptr[c + 1] {
                        let (ta, tb) = (self.zrow_idx[f], self.zrow_idx[g]);
                        let val = v * self.zrow_val[f] * self.zrow_val[g];
                        if r == c {
                            if ta >= tb {
                                add_lower(&mut self.qp, wd, ta, tb, val);
                            }
                        } else if ta == tb {
                            add_lower(&mut self.qp, wd, ta, tb, 2.0 * val);
                        } else {
                            add_lower(&mut self.qp, wd, ta.max(tb), ta.min(tb), val);
                        }
                    }
                }
            }
        }
        self.qp.c.fill(0.0);
        for i in 0..self.nz {
            for f in self.zrow_ptr[i]..self.zrow_ptr[i + 1] {
                self.qp.c[self.zrow_idx[f]] += self.zrow_val[f] * self.w[i];
            }
        }
    }

    /// Reduced rows: θ-parts `G Z`, `u` coefficients and the bounds shifted by `G x_p`.
    fn reduced_rows(&mut self, b: &[f64]) {
        for (l, &(r, paired)) in self.lrow.iter().enumerate() {
            let mut hz = 0.0;
            let mut ru = 0.0;
            for e in self.csr_ptr[r]..self.csr_ptr[r + 1] {
                let i = self.csr_col[e];
                let v = self.csr_val[e];
                hz += v * self.xp[i];
                if i == 0 {
                    ru += v;
                    continue;
                }
                for f in self.zrow_ptr[i]..self.zrow_ptr[i + 1] {
                    self.scratch[self.zrow_idx[f]] += v * self.zrow_val[f];
                }
            }
            for e in self.qp.rp[l]..self.qp.rp[l + 1] {
                let t = self.qp.ri[e];
                self.qp.rv[e] = self.scratch[t];
                self.scratch[t] = 0.0;
            }
            if self.moving {
                // The knots' u entries (the start rows' response ζ) belong to u's coefficient.
                let nb = self.nb;
                ru += self.scratch[nb];
                self.scratch[nb] = 0.0;
            }
            self.qp.ru[l] = ru;
            self.qp.hi[l] = b[r] - hz;
            self.qp.lo[l] = if paired {
                -b[r + 1] - hz
            } else {
                f64::NEG_INFINITY
            };
        }
    }

    /// Back to x (`x_p + Z θ`) and Clarabel's inequality multipliers.
    fn expand_solution(&self, x: &mut [f64], zc: &mut [f64]) {
        for i in 0..self.nz {
            let mut v = self.xp[i];
            for f in self.zrow_ptr[i]..self.zrow_ptr[i + 1] {
                v += self.zrow_val[f] * self.qp.y[self.zrow_idx[f]];
            }
            x[i] = v;
        }
        zc.fill(0.0);
        for (l, &(r, paired)) in self.lrow.iter().enumerate() {
            zc[r] = self.qp.z_hi[l];
            if paired {
                zc[r + 1] = self.qp.z_lo[l];
            }
        }
    }

    /// Recovers the equality multipliers `zc[..m_eq]` from stationarity
    /// `P x + q + Aᵀ z = 0` (see the module docs).
    fn equality_multipliers(
        &mut self,
        p: &Csc,
        qv: &[f64],
        a: &Csc,
        x: &[f64],
        zc: &mut [f64],
        qs: f64,
    ) {
        let n = self.nv;
        let big_n = self.big_n;
        let sigma = 1.0 / big_n as f64;
        // r = P x + q + A_Iᵀ z_I.
        self.r.copy_from_slice(qv);
        for c in 0..p.n {
            for e in p.colptr[c]..p.colptr[c + 1] {
                let rr = p.rowval[e];
                self.r[rr] += p.nzval[e] * x[c];
                if rr != c {
                    self.r[c] += p.nzval[e] * x[rr];
                }
            }
        }
        for c in 0..a.n {
            for e in a.colptr[c]..a.colptr[c + 1] {
                let rr = a.rowval[e];
                if rr >= self.m_eq {
                    self.r[c] += a.nzval[e] * zc[rr];
                }
            }
        }
        // R_i = -qs r_i; per joint: yq_k = c1 + Yq_k, yv_k = c2 + Bv_k c1 + Yv_k.
        let big_r = |s: &Self, k: usize, kind: usize, j: usize| -qs * s.r[s.ix(k, kind, j)];
        let [mut yq, mut yv, mut yq_c, mut yv_c, mut bv] = std::mem::take(&mut self.rec);
        for j in 0..n {
            yq_c[0] = 0.0;
            yv_c[0] = 0.0;
            bv[0] = 0.0;
            for k in 1..big_n {
                yq_c[k] = yq_c[k - 1] - big_r(self, k, 0, j);
                bv[k] = bv[k - 1] - sigma;
                yv_c[k] = yv_c[k - 1] - sigma * yq_c[k] - big_r(self, k, 1, j);
            }
            // a_k rows, k = 1..N-1: α c1 + β c2 = γ; least squares.
            let (mut s11, mut s12, mut s22, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for k in 1..big_n {
                let al = -0.5 * sigma * (bv[k - 1] + bv[k]) - 0.5 * sigma * sigma;
                let be = -sigma;
                let cst = -0.5 * sigma * (yv_c[k - 1] + yv_c[k])
                    - sigma * sigma / 6.0 * yq_c[k - 1]
                    - sigma * sigma / 3.0 * yq_c[k];
                let ga = big_r(self, k, 2, j) - cst;
                s11 += al * al;
                s12 += al * be;
                s22 += be * be;
                t1 += al * ga;
                t2 += be * ga;
            }
            let det = s11 * s22 - s12 * s12;
            let (c1, c2) = if det.abs() > 0.0 {
                ((t1 * s22 - t2 * s12) / det, (s11 * t2 - s12 * t1) / det)
            } else {
                (0.0, 0.0)
            };
            for k in 0..big_n {
                yq[k] = c1 + yq_c[k];
                yv[k] = c2 + bv[k] * c1 + yv_c[k];
            }
            // Clarabel row order: BC0 (kind, joint), BCN, then per interval (v-eq, q-eq).
            for k in 0..big_n {
                zc[6 * n + (k * n + j) * 2] = yv[k];
                zc[6 * n + (k * n + j) * 2 + 1] = yq[k];
            }
            zc[j] = big_r(self, 0, 0, j) + yq[0];
            zc[n + j] = big_r(self, 0, 1, j) + yv[0] + sigma * yq[0];
            zc[2 * n + j] =
                big_r(self, 0, 2, j) + 0.5 * sigma * yv[0] + sigma * sigma / 3.0 * yq[0];
            let l = big_n - 1;
            zc[3 * n + j] = big_r(self, big_n, 0, j) - yq[l];
            zc[4 * n + j] = big_r(self, big_n, 1, j) - yv[l];
            zc[5 * n + j] =
                big_r(self, big_n, 2, j) + 0.5 * sigma * yv[l] + sigma * sigma / 6.0 * yq[l];
        }
        self.rec = [yq, yv, yq_c, yv_c, bv];
    }
}

/// The end conditions' moments `(Σ_m a'_m, Σ_m (N - m) a'_m)` (interior `m`) that the start
/// velocity `v0` and acceleration `a0` add: with them in place of the interior sums, the
/// rest-to-rest correction formula holds for a moving start (see the crate docs).
fn start_moments(big_n: usize, v0: f64, a0: f64) -> (f64, f64) {
    let nf = big_n as f64;
    let inv_sigma = nf;
    (
        v0 * inv_sigma + 0.5 * a0,
        nf * v0 * inv_sigma + a0 * (1.0 / 3.0 + 0.5 * (nf - 1.0)),
    )
}

/// The particular solution's response to a start velocity `v0` and acceleration `a0` alone
/// (interior accelerations and displacement zero): `[q, v, a]` per knot.
fn particular_response(big_n: usize, v0: f64, a0: f64) -> [Vec<f64>; 3] {
    let sigma = 1.0 / big_n as f64;
    let (s0, s1) = start_moments(big_n, v0, a0);
    let c1 = (s0 - s1) / (big_n as f64 - 2.0);
    let c2 = -s0 - c1;
    let mut acc = vec![0.0; big_n + 1];
    acc[0] = a0;
    acc[1] += c1;
    acc[big_n - 1] += c2;
    let (mut q, mut v) = (vec![0.0; big_n + 1], vec![0.0; big_n + 1]);
    v[0] = v0;
    for k in 1..=big_n {
        q[k] = q[k - 1] + sigma * v[k - 1] + sigma * sigma * (acc[k - 1] / 3.0 + acc[k] / 6.0);
        v[k] = v[k - 1] + 0.5 * sigma * (acc[k - 1] + acc[k]);
    }
    [q, v, acc]
}

#[inline]
fn add_lower(qp: &mut BandQp, wd: usize, ta: usize, tb: usize, val: f64) {
    let nb = qp.nb;
    if ta == nb && tb == nb {
        qp.puu += val;
    } else if ta == nb {
        qp.pu[tb] += val;
    } else {
        debug_assert!(ta - tb <= qp.bw);
        qp.pb[ta * wd + qp.bw - ta + tb] += val;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The start's moments against the exact integration: any accelerations from a start state
    /// `(v0, a0)` ending at `a'_N = 0` have `v'_N = v0 + σ (Σ a'_m + a0/2)` and
    /// `δq'_N = σ² (Σ (N-m) a'_m + N v0/σ + a0 (1/3 + (N-1)/2))`; the particular response ends
    /// at rest where it started.
    #[test]
    fn start_moments_match_the_exact_integration() {
        for big_n in [4, 9, 32] {
            let sigma = 1.0 / big_n as f64;
            for (v0, a0) in [(1.0, 0.0), (0.0, 1.0), (-0.7, 2.3)] {
                let mut acc: Vec<f64> = (0..=big_n)
                    .map(|k| ((k * 7 % 5) as f64 - 2.0) * 0.3)
                    .collect();
                acc[0] = a0;
                acc[big_n] = 0.0;
                let (mut q, mut v) = (0.0, v0);
                for k in 0..big_n {
                    q += sigma * v + sigma * sigma * (acc[k] / 3.0 + acc[k + 1] / 6.0);
                    v += 0.5 * sigma * (acc[k] + acc[k + 1]);
                }
                let s0: f64 = acc[1..big_n].iter().sum();
                let s1: f64 = (1..big_n).map(|m| (big_n - m) as f64 * acc[m]).sum();
                let (e0, e1) = start_moments(big_n, v0, a0);
                assert!((v - sigma * (s0 + e0)).abs() < 1e-12, "N {big_n}: v {v}");
                assert!(
                    (q - sigma * sigma * (s1 + e1)).abs() < 1e-12,
                    "N {big_n}: q {q}"
                );
                let [rq, rv, ra] = particular_response(big_n, v0, a0);
                assert!(rq[big_n].abs() < 1e-12 && rv[big_n].abs() < 1e-12);
                assert!(ra[big_n] == 0.0 && rv[0] == v0 && ra[0] == a0);
            }
        }
    }
}
