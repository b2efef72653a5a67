//! Septic Hermite interpolation on the RK4 grid: the weights that map the two nodes of an
//! interval (value and first three derivatives at each) to any point of it, and the kernel that
//! interpolates every joint at once.

use tomp_simd::cpu_dispatch;

/// Hermite interpolation on one RK4 interval: `H[d][m]` maps the 8 scaled node values
/// `[L0, h L1, h^2 L2, h^3 L3, R0, h R1, h^2 R2, h^3 R3]` (value and first three derivatives at
/// the left and right node) to `h^d` times the d-th derivative at `theta` (septic Hermite).
#[inline]
pub(crate) fn hermite(theta: f64) -> [[f64; 8]; 4] {
    let p = hermite_powers(theta);
    let mut h = [[0.0; 8]; 4];
    for d in 0..4 {
        for m in 0..8 {
            let mut acc = if m < 4 { p[d][m] * HERMITE_D[m] } else { 0.0 };
            for r in 0..4 {
                acc += p[d][4 + r] * HERMITE_T[r][m];
            }
            h[d][m] = acc;
        }
    }
    h
}

/// Coefficients of theta^4..theta^7 of [`hermite`] in terms of the 8 scaled node values (exact
/// rationals).
const HERMITE_T: [[f64; 8]; 4] = [
    [-35.0, -20.0, -5.0, -2.0 / 3.0, 35.0, -15.0, 2.5, -1.0 / 6.0],
    [84.0, 45.0, 10.0, 1.0, -84.0, 39.0, -7.0, 0.5],
    [-70.0, -36.0, -7.5, -2.0 / 3.0, 70.0, -34.0, 6.5, -0.5],
    [20.0, 10.0, 2.0, 1.0 / 6.0, -20.0, 10.0, -2.0, 1.0 / 6.0],
];

/// Taylor factors of the node values in [`hermite`] (theta^0..theta^3).
const HERMITE_D: [f64; 4] = [1.0, 1.0, 0.5, 1.0 / 6.0];

/// The d-th derivatives of theta^k, k = 0..7, d = 0..3 (the monomials [`hermite`] combines).
#[inline(always)]
fn hermite_powers(theta: f64) -> [[f64; 8]; 4] {
    let t = theta;
    let t2 = t * t;
    let t3 = t2 * t;
    let t4 = t3 * t;
    let t5 = t4 * t;
    let t6 = t5 * t;
    let t7 = t6 * t;
    [
        [1.0, t, t2, t3, t4, t5, t6, t7],
        [
            0.0,
            1.0,
            2.0 * t,
            3.0 * t2,
            4.0 * t3,
            5.0 * t4,
            6.0 * t5,
            7.0 * t6,
        ],
        [
            0.0,
            0.0,
            2.0,
            6.0 * t,
            12.0 * t2,
            20.0 * t3,
            30.0 * t4,
            42.0 * t5,
        ],
        [
            0.0,
            0.0,
            0.0,
            6.0,
            24.0 * t,
            60.0 * t2,
            120.0 * t3,
            210.0 * t4,
        ],
    ]
}

/// Interval index and local coordinate for normalised time `s >= 0` on a grid of `n` steps per
/// unit: a point on a node belongs to the interval on its left (so s = 1 is the end of the
/// forced motion).
#[inline]
pub(crate) fn locate(s: f64, n: usize) -> (usize, f64) {
    let u = s * n as f64;
    let idx = (u.ceil() as usize).max(1) - 1;
    (idx, u - idx as f64)
}

/// The four septic Hermite derivatives of every joint: `out[d][j] = sum_r hw[d][r] x_r` with
/// `x_r = node_r[j] sc[r % 4]`, summed in the order of `r`; `left` and `right` hold the two nodes'
/// four derivatives, derivative-major over the joints.
#[inline(always)]
pub(crate) fn interp_all(
    theta: f64,
    sc: &[f64; 4],
    left: &[f64],
    right: &[f64],
    out: [&mut [f64]; 4],
) {
    cpu_dispatch!(
        ["avx2"] => interp_all_avx2(theta, sc, left, right, out),
        interp_all_body(&hermite(theta), sc, left, right, out)
    )
}

/// [`interp_all`] with the four derivatives of one joint in one register: per joint one vector
/// product per node value instead of four scalar ones (the same operations lane by lane).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn interp_all_avx2(
    theta: f64,
    sc: &[f64; 4],
    left: &[f64],
    right: &[f64],
    out: [&mut [f64]; 4],
) {
    use std::arch::x86_64::*;
    let nj = out[0].len();
    // The columns of `hermite(theta)`, the four derivatives in one register, each lane by the
    // same operations as `hermite` (the sum over the four monomials in order).
    let p = hermite_powers(theta);
    let pc: [__m256d; 8] =
        std::array::from_fn(|k| _mm256_setr_pd(p[0][k], p[1][k], p[2][k], p[3][k]));
    let h: [__m256d; 8] = std::array::from_fn(|m| {
        let mut acc = if m < 4 {
            _mm256_mul_pd(pc[m], _mm256_set1_pd(HERMITE_D[m]))
        } else {
            _mm256_setzero_pd()
        };
        for r in 0..4 {
            acc = _mm256_add_pd(
                acc,
                _mm256_mul_pd(pc[4 + r], _mm256_set1_pd(HERMITE_T[r][m])),
            );
        }
        acc
    });
    let [q, qd, qdd, jerk] = out;
    let mut o = [0.0f64; 4];
    for j in 0..nj {
        let x = |src: &[f64], k: usize| _mm256_set1_pd(src[k * nj + j] * sc[k]);
        let mut acc = _mm256_mul_pd(h[0], x(left, 0));
        for k in 1..4 {
            acc = _mm256_add_pd(acc, _mm256_mul_pd(h[k], x(left, k)));
        }
        for k in 0..4 {
            acc = _mm256_add_pd(acc, _mm256_mul_pd(h[4 + k], x(right, k)));
        }
        // SAFETY: `o` holds four values.
        unsafe { _mm256_storeu_pd(o.as_mut_ptr(), acc) };
        q[j] = o[0];
        qd[j] = o[1];
        qdd[j] = o[2];
        jerk[j] = o[3];
    }
}

/// The portable [`interp_all`]: joint rows, one derivative at a time.
fn interp_all_body(
    hw: &[[f64; 8]; 4],
    sc: &[f64; 4],
    left: &[f64],
    right: &[f64],
    out: [&mut [f64]; 4],
) {
    for (row, o) in hw.iter().zip(out) {
        let nj = o.len();
        for (j, o) in o.iter_mut().enumerate() {
            // The first term starts the sum (0 + x would differ from x for x = -0).
            let mut acc = row[0] * (left[j] * sc[0]);
            for k in 1..4 {
                acc += row[k] * (left[k * nj + j] * sc[k]);
            }
            for k in 0..4 {
                acc += row[4 + k] * (right[k * nj + j] * sc[k]);
            }
            *o = acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_septic_polynomials() {
        // p(theta) = sum c_k theta^k; the scaled node data are the theta-derivatives at 0 and 1.
        let c = [0.3, -1.2, 0.7, 2.0, -0.4, 1.1, -0.9, 0.25];
        let der = |t: f64, d: usize| -> f64 {
            let mut acc = 0.0;
            for (k, ck) in c.iter().enumerate().skip(d) {
                let f: f64 = (0..d).map(|i| (k - i) as f64).product();
                acc += ck * f * t.powi((k - d) as i32);
            }
            acc
        };
        let mut data = [0.0; 8];
        for k in 0..4 {
            data[k] = der(0.0, k);
            data[4 + k] = der(1.0, k);
        }
        for &t in &[0.0, 0.17, 0.5, 0.83, 1.0] {
            let hw = hermite(t);
            for d in 0..4 {
                let v: f64 = (0..8).map(|m| hw[d][m] * data[m]).sum();
                let exact = der(t, d);
                assert!(
                    (v - exact).abs() <= 1e-12 * exact.abs().max(1.0),
                    "{t} {d} {v} {exact}"
                );
            }
        }
    }

    #[test]
    fn locate_assigns_nodes_to_the_left_interval() {
        assert_eq!(locate(0.0, 10), (0, 0.0));
        let (i, t) = locate(1.0, 10);
        assert_eq!(i, 9);
        assert!((t - 1.0).abs() < 1e-15);
        let (i, t) = locate(0.55, 10);
        assert_eq!(i, 5);
        assert!((t - 0.5).abs() < 1e-12);
    }

    /// The AVX2 and the portable Hermite evaluation give the same bits (on a CPU with AVX2).
    #[test]
    fn the_portable_and_the_avx2_hermite_agree_bit_for_bit() {
        for nj in [1, 2, 6, 7] {
            let val = |i: usize| ((i * 7919 % 1013) as f64 - 506.0) * 1.7e-3;
            let left: Vec<f64> = (0..4 * nj).map(val).collect();
            let right: Vec<f64> = (0..4 * nj).map(|i| val(i + 31)).collect();
            let sc = [1.0, 0.25, 0.0625, 0.015625 * 1.1];
            for theta in [0.0, 0.13, 0.5, 0.97, 1.0] {
                let hw = hermite(theta);
                let mut a = vec![vec![0.0; nj]; 4];
                let mut b = vec![vec![0.0; nj]; 4];
                let [a0, a1, a2, a3] = &mut a[..] else {
                    unreachable!()
                };
                interp_all_body(&hw, &sc, &left, &right, [a0, a1, a2, a3]);
                let [b0, b1, b2, b3] = &mut b[..] else {
                    unreachable!()
                };
                interp_all(theta, &sc, &left, &right, [b0, b1, b2, b3]);
                let bits = |v: &[Vec<f64>]| {
                    v.iter()
                        .flat_map(|r| r.iter().map(|x| x.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert!(a.iter().flatten().any(|x| x.abs() > 1e-6));
                assert_eq!(bits(&a), bits(&b), "{nj} joints, theta {theta}");
            }
        }
    }
}
