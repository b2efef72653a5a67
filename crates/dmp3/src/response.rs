//! The basis responses on the RK4 grid, the affine map from a joint's weights to its decoded
//! states, and what the limit correction builds from them: the Cholesky factor of the
//! acceleration metric, the scan grid of a joint (positions and velocities at every node) and
//! the grid kernel that moves the scan grid with the correction.

use crate::Error;
use crate::hermite::{hermite, locate};
use crate::linalg::{back_subst_t, forward_subst};
use tomp_simd::cpu_dispatch;

/// Decoded responses on the RK4 grid for one pole magnitude: the response to each basis function
/// with unit weight (from rest at the goal) and the free response from unit offset, all affine
/// pieces of the decoder.
#[derive(Debug, Clone)]
pub(crate) struct Response {
    pub m: usize,
    pub n: usize,
    /// `data[(node * 4 + d) * (m + 1) + col]`: d-th s-derivative at node, column `m` = free response.
    pub data: Vec<f64>,
    /// Minimal-change terminal correction, M x 3 row-major: `dw = -corr * end_error`.
    pub corr: Vec<f64>,
    /// Cholesky factor of the acceleration metric of the limit correction
    /// ([`acceleration_metric`], built on first use).
    pub acc_metric: std::sync::OnceLock<Vec<f64>>,
    /// Grid responses of the acceleration-metric correction rows (see [`GridKernel`]), built on
    /// first use.
    pub grid_kernel: std::sync::OnceLock<GridKernel>,
}

impl Response {
    /// Derivative `d` of all columns at node `node` (the M basis columns, then the free one).
    #[inline]
    pub fn row(&self, node: usize, d: usize) -> &[f64] {
        let c = self.m + 1;
        let start = (node * 4 + d) * c;
        &self.data[start..start + c]
    }

    /// Value of column `col`, derivative `d` at node `node`.
    #[inline]
    pub fn at(&self, node: usize, d: usize, col: usize) -> f64 {
        self.data[(node * 4 + d) * (self.m + 1) + col]
    }

    /// Derivative `d` of all columns at the last grid node (\(s = 1\)), length M + 1.
    #[inline]
    pub fn end_row(&self, d: usize) -> &[f64] {
        let c = self.m + 1;
        let start = (self.n * 4 + d) * c;
        &self.data[start..start + c]
    }

    /// The Cholesky factor of the acceleration metric ([`acceleration_metric`]), built on first
    /// use.
    pub fn acceleration_factor(&self) -> Result<Option<&[f64]>, Error> {
        if self.acc_metric.get().is_none() {
            let g = acceleration_metric(&self.data, self.m, self.n)?;
            let _ = self.acc_metric.set(g);
        }
        Ok(self.acc_metric.get().map(|g| &g[..]))
    }

    /// Interpolation rows at normalised time `s` in [0, 1]: `out[d * (m+1) + col]` is the d-th
    /// s-derivative (d = 0..3) of column `col`.
    pub fn rows_at(&self, s: f64, out: &mut [f64]) {
        let (idx, theta) = locate(s, self.n);
        let idx = idx.min(self.n - 1);
        let hs = 1.0 / self.n as f64;
        let hw = hermite(theta);
        let scale = [1.0, hs, hs * hs, hs * hs * hs];
        let c = self.m + 1;
        for d in 0..4 {
            let inv = 1.0 / scale[d];
            for col in 0..c {
                let mut acc = 0.0;
                for k in 0..4 {
                    acc += hw[d][k] * scale[k] * self.at(idx, k, col);
                    acc += hw[d][4 + k] * scale[k] * self.at(idx + 1, k, col);
                }
                out[d * c + col] = acc * inv;
            }
        }
    }
}

/// Cholesky factor (lower, row-major) of `R2^T R2 / (n + 1) + ridge I`, `R2` the acceleration
/// responses of the `m` basis functions at the `n + 1` grid nodes, ridge `1e-9` of the mean
/// diagonal.
pub(crate) fn acceleration_metric(data: &[f64], m: usize, n: usize) -> Result<Vec<f64>, Error> {
    let c = m + 1;
    let mut h = vec![0.0; m * m];
    for k in 0..=n {
        let a = &data[(k * 4 + 2) * c..(k * 4 + 2) * c + m];
        for r in 0..m {
            for q in 0..=r {
                h[r * m + q] += a[r] * a[q];
            }
        }
    }
    let scale = 1.0 / (n + 1) as f64;
    let mean_diag = (0..m).map(|r| h[r * m + r]).sum::<f64>() * scale / m as f64;
    for r in 0..m {
        for q in 0..=r {
            h[r * m + q] *= scale;
        }
        h[r * m + r] += 1e-9 * mean_diag;
    }
    // In-place Cholesky of the lower triangle.
    for r in 0..m {
        for q in 0..=r {
            let mut v = h[r * m + q];
            for k in 0..q {
                v -= h[r * m + k] * h[q * m + k];
            }
            if r == q {
                if v.is_nan() || v <= 0.0 {
                    return Err(Error::InvalidSetting {
                        name: "metric",
                        value: v,
                        reason: "acceleration metric is not positive definite",
                    });
                }
                h[r * m + r] = v.sqrt();
            } else {
                h[r * m + q] = v / h[q * m + q];
            }
        }
    }
    Ok(h)
}

/// The scan's grid responses of every correction row, for the acceleration metric.
///
/// A row of \(C\) is a basis response \(\alpha\, r^{(d)}(s_k)\) (scaled by \(\kappa_j\) and
/// \(T^{-d}\), or an end row at \(k = n\)); the minimiser is \(\Delta w = H^{-1} C^T z\), so the
/// scanned grid (positions and velocities of every node) moves by
/// \(\kappa_j \sum_r z_r \alpha_r K_{(k_r, d_r)}\) with \(K_{(k, d)} = R_{0,1} H^{-1} r^{(d)}(s_k)^T\).
/// With \(K\) stored for every node and derivative, a pinned node costs `2 (n + 1)` multiply-adds
/// per active row instead of a new grid evaluation over all `M` weights (`2 (n + 1) M`). Single
/// precision (1.6 MB at n = 256), the grid change summed in single precision too (eight entries
/// per AVX2 register): the scan only chooses the next node; the weights are computed in double
/// precision (and the planner re-decodes and checks every corrected path).
#[derive(Debug, Clone)]
pub(crate) struct GridKernel {
    /// Column `3 k + d` holds `K_(k, d)`, `2 (n + 1)` entries in the grid's order.
    cols: Vec<f32>,
    len: usize,
    /// Row `3 k + d` holds `G^-1 r^(d)(s_k)` (`m` entries): the correction's rows in metric
    /// space, so that a pinned node needs no triangular solve.
    rows: Vec<f64>,
    m: usize,
}

impl GridKernel {
    /// From a response and the Cholesky factor `g` of its acceleration metric.
    pub(crate) fn build(resp: &Response, g: &[f64]) -> GridKernel {
        let (m, n) = (resp.m, resp.n);
        let len = 2 * (n + 1);
        let mut cols = Vec::with_capacity(3 * (n + 1) * len);
        let mut rows = Vec::with_capacity(3 * (n + 1) * m);
        let (mut u, mut col) = (vec![0.0; m], Vec::with_capacity(len));
        for k in 0..=n {
            for d in 0..3 {
                u.copy_from_slice(&resp.row(k, d)[..m]);
                forward_subst(g, m, &mut u);
                rows.extend_from_slice(&u);
                back_subst_t(g, m, &mut u);
                grid_values(resp, &u, 0.0, 1.0, true, &mut col);
                cols.extend(col.iter().map(|&v| v as f32));
            }
        }
        GridKernel { cols, len, rows, m }
    }

    /// `G^-1 r^(d)(s_k)` (`d < 3`).
    #[inline]
    pub(crate) fn row(&self, k: usize, d: usize) -> &[f64] {
        &self.rows[(3 * k + d) * self.m..(3 * k + d + 1) * self.m]
    }

    cpu_dispatch! {
        /// `grid = grid0 + kj sum_r z_r alpha_r K_(k_r, d_r)` for the rows `(k_r, d_r, alpha_r)`.
        pub(crate) fn combine / combine_avx2 ["avx2"] (
            &self,
            grid0: &[f64],
            rows: &[(usize, usize, f64)],
            z: &[f64],
            kj: f64,
            grid: &mut [f64],
        ) => combine_body
    }

    /// [`GridKernel::combine`]: the change `sum_r c_r K_r` a block of [`COMBINE_BLOCK`] grid
    /// entries at a time in single precision (the kernel's own; accumulators that stay in
    /// registers, eight entries per AVX2 register), added to `grid0` in double precision.
    #[inline(always)]
    fn combine_body(
        &self,
        grid0: &[f64],
        rows: &[(usize, usize, f64)],
        z: &[f64],
        kj: f64,
        grid: &mut [f64],
    ) {
        let len = self.len;
        let (grid0, grid) = (&grid0[..len], &mut grid[..len]);
        // Each row's column offset and coefficient, computed once.
        let mut terms = [(0usize, 0.0f32); COMBINE_ROWS];
        let nr = rows.len().min(z.len());
        if nr > COMBINE_ROWS {
            grid.copy_from_slice(grid0);
            for (&(k, d, alpha), &zr) in rows.iter().zip(z) {
                let c = kj * zr * alpha;
                let x = &self.cols[(3 * k + d) * len..(3 * k + d + 1) * len];
                for (y, &xi) in grid.iter_mut().zip(x) {
                    *y += c * f64::from(xi);
                }
            }
            return;
        }
        for (t, (&(k, d, alpha), &zr)) in terms.iter_mut().zip(rows.iter().zip(z)) {
            *t = ((3 * k + d) * len, (kj * zr * alpha) as f32);
        }
        let terms = &terms[..nr];
        let full = len / COMBINE_BLOCK * COMBINE_BLOCK;
        for i in (0..full).step_by(COMBINE_BLOCK) {
            let mut acc = [0.0f32; COMBINE_BLOCK];
            for &(off, c) in terms {
                let x = &self.cols[off + i..off + i + COMBINE_BLOCK];
                for (a, &xi) in acc.iter_mut().zip(x) {
                    *a += c * xi;
                }
            }
            for ((y, &y0), &a) in grid[i..i + COMBINE_BLOCK]
                .iter_mut()
                .zip(&grid0[i..i + COMBINE_BLOCK])
                .zip(&acc)
            {
                *y = y0 + f64::from(a);
            }
        }
        for i in full..len {
            let mut a = 0.0f32;
            for &(off, c) in terms {
                a += c * self.cols[off + i];
            }
            grid[i] = grid0[i] + f64::from(a);
        }
    }
}

/// Rows [`GridKernel::combine`] takes in one sweep of the grid (three end rows and the active
/// nodes; more take the row-by-row path).
const COMBINE_ROWS: usize = 64;

/// Grid entries per block of [`GridKernel::combine`] (eight AVX2 registers of accumulators).
const COMBINE_BLOCK: usize = 64;

/// `grid[2 k + d] = e0 r_free^{(d)}(s_k) + kj sum_a w_a r_a^{(d)}(s_k)` for d = 0, 1 at every grid
/// node k (the position before adding the goal, the velocity before dividing by T); all zeros
/// when `needed` is false. Four rows at a time with independent sums (one row's sum is bound
/// by the add latency), with AVX2 and FMA when the CPU has them: the scan of every node is
/// most of a correction's time, once per pinned node.
pub(crate) fn grid_values(
    resp: &Response,
    w: &[f64],
    e0: f64,
    kj: f64,
    needed: bool,
    grid: &mut Vec<f64>,
) {
    let n = resp.n;
    if !needed {
        grid.clear();
        grid.resize(2 * (n + 1), 0.0);
        return;
    }
    // Every entry is written below: no zeroing first.
    grid.resize(2 * (n + 1), 0.0);
    cpu_dispatch!(
        ["avx2", "fma"] => grid_values_fma(resp, w, e0, kj, grid),
        grid_values_body(resp, w, e0, kj, grid)
    )
}

/// The AVX2 kernel of [`grid_values`]: one 4-wide accumulator per row, the weights loaded once
/// per chunk for the four rows of two nodes. Written with intrinsics because the compiler
/// vectorises the portable body across the four rows instead (a transpose per chunk, measured:
/// 62 k instructions per grid of 257 nodes at M = 40 against 27 k here, callgrind).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn grid_values_fma(resp: &Response, w: &[f64], e0: f64, kj: f64, grid: &mut [f64]) {
    use std::arch::x86_64::*;
    let (m, n) = (resp.m, resp.n);
    let w = &w[..m];
    let c = m + 1;
    let chunks = m / 4;
    let data = &resp.data;
    assert!(data.len() >= (n + 1) * 4 * c && grid.len() >= 2 * (n + 1));
    let hsum = |v: __m256d| {
        let lo = _mm256_castpd256_pd128(v);
        let hi = _mm256_extractf128_pd::<1>(v);
        let s = _mm_add_pd(lo, hi);
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
    };
    let mut k = 0;
    while k <= n {
        let kk = if k < n { [k, k + 1] } else { [k, k] };
        let starts = [
            kk[0] * 4 * c,
            kk[0] * 4 * c + c,
            kk[1] * 4 * c,
            kk[1] * 4 * c + c,
        ];
        let mut acc = [_mm256_setzero_pd(); 4];
        for ch in 0..chunks {
            let i = 4 * ch;
            // SAFETY: i + 4 <= m < c, and every row start + c is within `data` (asserted above).
            let wv = unsafe { _mm256_loadu_pd(w.as_ptr().add(i)) };
            for q in 0..4 {
                let r = unsafe { _mm256_loadu_pd(data.as_ptr().add(starts[q] + i)) };
                acc[q] = _mm256_fmadd_pd(r, wv, acc[q]);
            }
        }
        let mut out = [0.0f64; 4];
        for q in 0..4 {
            let row = &data[starts[q]..starts[q] + c];
            let mut sum = hsum(acc[q]);
            for i in 4 * chunks..m {
                sum = row[i].mul_add(w[i], sum);
            }
            out[q] = e0 * row[m] + kj * sum;
        }
        grid[2 * kk[0]] = out[0];
        grid[2 * kk[0] + 1] = out[1];
        grid[2 * kk[1]] = out[2];
        grid[2 * kk[1] + 1] = out[3];
        k += 2;
    }
}

#[inline(always)]
fn grid_values_body(resp: &Response, w: &[f64], e0: f64, kj: f64, grid: &mut [f64]) {
    let (m, n) = (resp.m, resp.n);
    let w = &w[..m];
    let c = m + 1;
    let madd = |a: f64, b: f64, acc: f64| acc + a * b;
    // Rows (k, 0), (k, 1) are adjacent in `resp.data`: the two derivatives of two nodes per block.
    let mut k = 0;
    while k <= n {
        let kk = if k < n { [k, k + 1] } else { [k, k] };
        let rows = [
            &resp.data[(kk[0] * 4) * c..(kk[0] * 4) * c + c],
            &resp.data[(kk[0] * 4 + 1) * c..(kk[0] * 4 + 1) * c + c],
            &resp.data[(kk[1] * 4) * c..(kk[1] * 4) * c + c],
            &resp.data[(kk[1] * 4 + 1) * c..(kk[1] * 4 + 1) * c + c],
        ];
        let mut acc = [[0.0f64; 4]; 4];
        let chunks = m / 4;
        for ch in 0..chunks {
            let i = 4 * ch;
            let wv = &w[i..i + 4];
            for q in 0..4 {
                let r = &rows[q][i..i + 4];
                for l in 0..4 {
                    acc[q][l] = madd(r[l], wv[l], acc[q][l]);
                }
            }
        }
        let mut out = [0.0f64; 4];
        for q in 0..4 {
            let mut sum = (acc[q][0] + acc[q][1]) + (acc[q][2] + acc[q][3]);
            for i in 4 * chunks..m {
                sum = madd(rows[q][i], w[i], sum);
            }
            out[q] = e0 * rows[q][m] + kj * sum;
        }
        grid[2 * kk[0]] = out[0];
        grid[2 * kk[0] + 1] = out[1];
        grid[2 * kk[1]] = out[2];
        grid[2 * kk[1] + 1] = out[3];
        k += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Dmp;

    #[test]
    fn blocked_grid_values_match_one_dot_per_node() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let resp = dmp.response_for(0.7).unwrap();
        let m = resp.m;
        let w: Vec<f64> = (0..m).map(|a| (a as f64 * 0.37).sin() * 1e3).collect();
        let (e0, kj) = (-0.8, 1.3e-3);
        let mut fast = Vec::new();
        grid_values(&resp, &w, e0, kj, true, &mut fast);
        let mut plain = vec![0.0; fast.len()];
        grid_values_body(&resp, &w, e0, kj, &mut plain);
        for k in 0..=resp.n {
            for d in 0..2 {
                let row = resp.row(k, d);
                let naive =
                    e0 * row[m] + kj * row[..m].iter().zip(&w).map(|(r, x)| r * x).sum::<f64>();
                let scale = naive.abs().max(1e-3);
                for v in [fast[2 * k + d], plain[2 * k + d]] {
                    assert!(
                        (v - naive).abs() <= 1e-12 * scale,
                        "node {k} d {d}: {v} vs {naive}"
                    );
                }
            }
        }
        grid_values(&resp, &w, e0, kj, false, &mut fast);
        assert!(fast.iter().all(|&v| v == 0.0));
    }

    /// The blocked single-precision change of `GridKernel::combine` equals the row-by-row sum
    /// in double precision to single-precision rounding, for every entry (the blocks and the
    /// entries after the last whole block) and for more rows than one sweep takes.
    #[test]
    fn combine_in_blocks_matches_the_row_by_row_sum() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let resp = dmp.response_for(0.7).unwrap();
        let n = resp.n;
        let g = resp
            .acc_metric
            .get()
            .expect("fixed codec builds its metric");
        let kern = GridKernel::build(&resp, g);
        let len = kern.len;
        assert_ne!(
            len % COMBINE_BLOCK,
            0,
            "the test needs a partial last block"
        );
        let kj = 0.8;
        for nr in [5, COMBINE_ROWS + 6] {
            let rows: Vec<(usize, usize, f64)> = (0..nr)
                .map(|r| ((r * 37) % (n + 1), r % 3, 1.0 + 0.1 * r as f64))
                .collect();
            let z: Vec<f64> = (0..nr).map(|r| ((r as f64) * 1.7).sin()).collect();
            let grid0: Vec<f64> = (0..len).map(|i| (i as f64 * 0.01).cos()).collect();
            let mut fast = vec![0.0; len];
            kern.combine(&grid0, &rows, &z, kj, &mut fast);
            let mut sum = vec![0.0; len];
            let mut size = vec![0.0f64; len];
            for (&(k, d, alpha), &zr) in rows.iter().zip(&z) {
                let col = &kern.cols[(3 * k + d) * len..(3 * k + d + 1) * len];
                for i in 0..len {
                    let t = kj * zr * alpha * f64::from(col[i]);
                    sum[i] += t;
                    size[i] += t.abs();
                }
            }
            let top = size.iter().fold(0.0f64, |a, &b| a.max(b));
            assert!(top > 0.0);
            for i in 0..len {
                let err = (fast[i] - (grid0[i] + sum[i])).abs();
                assert!(
                    err <= 1e-6 * top + 1e-15,
                    "{nr} rows, entry {i}: {} against {} (terms up to {top})",
                    fast[i],
                    grid0[i] + sum[i]
                );
            }
        }
    }

    /// The kernel's grid change equals the grid of the weight change it stands for:
    /// `grid(w0 + H^-1 C^T z) - grid(w0) = kj sum_r z_r alpha_r K_r`.
    #[test]
    fn grid_kernel_combination_equals_the_grid_of_the_weight_change() {
        let dmp = Dmp::new(crate::Settings::default()).unwrap();
        let resp = dmp.response_for(0.7).unwrap();
        let (m, n) = (resp.m, resp.n);
        let g = resp
            .acc_metric
            .get()
            .expect("fixed codec builds its metric");
        let kern = GridKernel::build(&resp, g);
        let w0: Vec<f64> = (0..m).map(|a| (a as f64 * 0.37).sin() * 1e3).collect();
        let (e0, kj) = (-0.8, 1.3e-3);
        let rows = [
            (n, 0, 1.0),
            (n, 1, 1.0),
            (n, 2, 1.0),
            (40, 1, 2.0),
            (131, 0, -0.5),
            (200, 2, 0.1),
        ];
        let z = [0.3, -1.1, 0.02, 4.0, -2.5, 0.7];
        // dw = H^-1 sum_r z_r alpha_r r_(k_r, d_r), H = G G^T.
        let mut dw = vec![0.0; m];
        for (&(k, d, alpha), &zr) in rows.iter().zip(&z) {
            for a in 0..m {
                dw[a] += zr * alpha * resp.row(k, d)[a];
            }
        }
        forward_subst(g, m, &mut dw);
        back_subst_t(g, m, &mut dw);
        let w1: Vec<f64> = w0.iter().zip(&dw).map(|(a, b)| a + b).collect();
        let (mut grid0, mut exact) = (Vec::new(), Vec::new());
        grid_values(&resp, &w0, e0, kj, true, &mut grid0);
        grid_values(&resp, &w1, e0, kj, true, &mut exact);
        let mut fast = vec![0.0; grid0.len()];
        kern.combine(&grid0, &rows, &z, kj, &mut fast);
        let scale = exact
            .iter()
            .zip(&grid0)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(scale > 0.0);
        for i in 0..fast.len() {
            assert!(
                (fast[i] - exact[i]).abs() <= 1e-5 * scale,
                "entry {i}: kernel {} exact {}",
                fast[i],
                exact[i]
            );
        }
    }
}
