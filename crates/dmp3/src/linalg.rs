//! Small dense linear algebra shared by the fits and the corrections.

use tomp_simd::cpu_dispatch;

/// Dot product with four accumulators (lets the compiler vectorise the strict-order sum): the
/// four accumulators in one AVX2 register when the CPU has it (the same sums, bit for bit).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    cpu_dispatch!(["avx2"] => dot_avx2(a, b), dot_body(a, b))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dot_avx2(a: &[f64], b: &[f64]) -> f64 {
    use std::arch::x86_64::*;
    let n = a.len().min(b.len());
    let chunks = n / 4;
    // SAFETY: every load reads four values below `4 chunks <= n`.
    let acc = unsafe {
        let mut acc = _mm256_setzero_pd();
        for q in 0..chunks {
            let x = _mm256_loadu_pd(a.as_ptr().add(4 * q));
            let y = _mm256_loadu_pd(b.as_ptr().add(4 * q));
            acc = _mm256_add_pd(acc, _mm256_mul_pd(x, y));
        }
        let mut lanes = [0.0f64; 4];
        _mm256_storeu_pd(lanes.as_mut_ptr(), acc);
        lanes
    };
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..n {
        s += a[i] * b[i];
    }
    s
}

#[inline(always)]
fn dot_body(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Appends row `r` (length `m`) to the row-major `rows` and the matching row to the packed
/// lower Cholesky factor `l` of `rows rows^T` (row `i` holds `i + 1` entries), with a relative
/// ridge of 1e-12 on the new diagonal; `new` is a work buffer. Returns `false` (and appends
/// nothing) when the row is numerically dependent on the earlier ones.
pub(crate) fn push_row(
    rows: &mut Vec<f64>,
    l: &mut Vec<f64>,
    new: &mut Vec<f64>,
    m: usize,
    r: &[f64],
) -> bool {
    let nr = rows.len() / m;
    new.clear();
    let mut start = 0;
    for i in 0..nr {
        let c = dot(&rows[i * m..(i + 1) * m], r);
        let li = &l[start..start + i + 1];
        let v = (c - dot(&li[..i], &new[..i])) / li[i];
        new.push(v);
        start += i + 1;
    }
    let rr = dot(r, r) * (1.0 + 1e-12);
    let d2 = rr - dot(new, new);
    if d2.is_nan() || d2 <= 1e-10 * rr {
        return false;
    }
    new.push(d2.sqrt());
    rows.extend_from_slice(r);
    l.extend_from_slice(new);
    true
}

/// Appends the next entry of `y = L^-1 b` (`y` holds the first `y.len()`) for the packed lower
/// factor `l` (see [`push_row`]) once its row and `b`'s entry are there: the earlier entries do
/// not change when a row is added, so each solve of the correction forward-substitutes one row.
pub(crate) fn forward_step(l: &[f64], b: &[f64], y: &mut Vec<f64>) {
    let i = y.len();
    let li = &l[i * (i + 1) / 2..i * (i + 1) / 2 + i + 1];
    y.push((b[i] - dot(&li[..i], y)) / li[i]);
}

/// Solves `L^T z = y` into `z` for the packed lower factor `l` of order `y.len()`: with `y`
/// from [`forward_step`], `z` solves `L L^T z = b`.
pub(crate) fn solve_back(l: &[f64], y: &[f64], z: &mut Vec<f64>) {
    let n = y.len();
    assert!(l.len() >= n * (n + 1) / 2, "factor of order {n} too short");
    z.clear();
    z.extend_from_slice(y);
    for i in (0..n).rev() {
        let mut v = z[i];
        // Column i below the diagonal: entry i of row k sits at k (k + 1) / 2 + i.
        let mut at = (i + 1) * (i + 2) / 2 + i;
        for (k, &zk) in z.iter().enumerate().skip(i + 1) {
            v -= l[at] * zk;
            at += k + 1;
        }
        z[i] = v / l[i * (i + 1) / 2 + i];
    }
}

/// `x <- G^-1 x` for the lower factor `g` (m x m, row-major).
pub(crate) fn forward_subst(g: &[f64], m: usize, x: &mut [f64]) {
    for r in 0..m {
        let v = x[r] - dot(&g[r * m..r * m + r], &x[..r]);
        x[r] = v / g[r * m + r];
    }
}

/// `x <- G^-T x` for the lower factor `g` (m x m, row-major).
pub(crate) fn back_subst_t(g: &[f64], m: usize, x: &mut [f64]) {
    for r in (0..m).rev() {
        let mut v = x[r];
        for k in r + 1..m {
            v -= g[k * m + r] * x[k];
        }
        x[r] = v / g[r * m + r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 and the portable dot product give the same bits, for every length.
    #[test]
    fn the_portable_and_the_avx2_dot_agree_bit_for_bit() {
        let a: Vec<f64> = (0..61)
            .map(|i| ((i * 7919 % 1013) as f64 - 506.0) * 1.3e-2)
            .collect();
        let b: Vec<f64> = (0..61)
            .map(|i| ((i * 104_729 % 997) as f64 - 498.0) * 2.9e1)
            .collect();
        for n in 0..a.len() {
            let (x, y) = (&a[..n], &b[..a.len() - n]);
            assert_eq!(dot(x, y).to_bits(), dot_body(x, y).to_bits(), "length {n}");
        }
        assert!(dot(&a, &b).abs() > 1.0);
    }
}
