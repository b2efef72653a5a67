//! The dense and banded kernels of the interior-point method: band triangular solves, the
//! bordered band product, and the short-vector dot product and axpy they are built on.

// Banded kernels index several arrays with the same offsets; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

/// Solves `L Lᵀ x = b` in place for the band factor `l` (layout of [`super::BandQp::pb`]).
pub(super) fn band_solve(l: &[f64], dinv: &[f64], n: usize, bw: usize, x: &mut [f64]) {
    let w = bw + 1;
    for i in 0..n {
        let j0 = i.saturating_sub(bw);
        let bi = i * w + bw - i;
        let acc = x[i] - dot(&l[bi + j0..bi + i], &x[j0..i]);
        x[i] = acc * dinv[i];
    }
    for i in (0..n).rev() {
        let j0 = i.saturating_sub(bw);
        let bi = i * w + bw - i;
        let xi = x[i] * dinv[i];
        x[i] = xi;
        axpy(-xi, &l[bi + j0..bi + i], &mut x[j0..i]);
    }
}

/// Dot product with four partial sums (the band rows are short; one serial chain of adds
/// would bound the factorisation by the add latency).
#[inline]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

#[inline]
pub(super) fn axpy(k: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += k * xi;
    }
}

/// `out = A x` for the symmetric bordered band matrix `A` stored as `band` (lower band, row `i`
/// at `band[i * (bw + 1) + bw - i + j]` for `j` in `i - bw ..= i`), `border` (the last column,
/// length `nb`) and `corner` (the last diagonal entry); `x` and `out` have `nb + 1` entries.
pub(super) fn bordered_band_times(
    band: &[f64],
    border: &[f64],
    corner: f64,
    nb: usize,
    bw: usize,
    x: &[f64],
    out: &mut [f64],
) {
    let w = bw + 1;
    out.fill(0.0);
    for i in 0..nb {
        let j0 = i.saturating_sub(bw);
        let row = &band[i * w + bw - i..];
        let mut acc = 0.0;
        for j in j0..i {
            acc += row[j] * x[j];
            out[j] += row[j] * x[i];
        }
        out[i] += acc + row[i] * x[i] + border[i] * x[nb];
        out[nb] += border[i] * x[i];
    }
    out[nb] += corner * x[nb];
}
