//! Quintic Hermite interpolation of sampled states (position, velocity, acceleration).

use tomp_simd::cpu_dispatch;

/// The state at time `t` of a trajectory known at `times` (sample-major arrays of `dof` values
/// per sample: `q[k * dof + j]`) by quintic Hermite interpolation of the two samples around `t`
/// (matches position, velocity and acceleration at every sample; between samples the error
/// against a smooth motion is O(dt^6) in position). Times outside [0, duration] (the last sample
/// time) are clamped, NaN is taken as 0; one sample gives its state at every time, none leaves
/// the outputs as they are. Output slices have length dof. No allocation.
pub fn hermite_state_into(
    (times, sq, sqd, sqdd): (&[f64], &[f64], &[f64], &[f64]),
    dof: usize,
    t: f64,
    (q, qd, qdd): (&mut [f64], &mut [f64], &mut [f64]),
) {
    let n = dof;
    let k = times.len();
    if k == 0 {
        return;
    }
    let duration = times.last().copied().unwrap_or(0.0);
    let t = if t.is_nan() {
        0.0
    } else {
        t.clamp(0.0, duration)
    };
    // Interval [i, i + 1] containing t.
    let i = match times.binary_search_by(|x| x.total_cmp(&t)) {
        Ok(i) => i.min(k.saturating_sub(2)),
        Err(i) => i.saturating_sub(1).min(k.saturating_sub(2)),
    };
    if k == 1 {
        q.copy_from_slice(&sq[..n]);
        qd.copy_from_slice(&sqd[..n]);
        qdd.copy_from_slice(&sqdd[..n]);
        return;
    }
    let (a, c) = (i * n, (i + 1) * n);
    hermite5(
        (times[i], times[i + 1]),
        (&sq[a..a + n], &sqd[a..a + n], &sqdd[a..a + n]),
        (&sq[c..c + n], &sqd[c..c + n], &sqdd[c..c + n]),
        t,
        (q, qd, qdd),
    );
}

/// The quintic Hermite interpolant on `[t0, t1]` matching position, velocity and acceleration
/// at both ends (`a` at `t0`, `b` at `t1`, slices of length dof), evaluated at `t` into `out`.
pub fn hermite5(
    (t0, t1): (f64, f64),
    a: (&[f64], &[f64], &[f64]),
    b: (&[f64], &[f64], &[f64]),
    t: f64,
    out: (&mut [f64], &mut [f64], &mut [f64]),
) {
    let (q, qd, qdd) = out;
    let w = Weights5::at((t0, t1), t);
    let h = w.h;
    let first = hermite5_blocks(&w, a, b, (&mut *q, &mut *qd, &mut *qdd));
    for j in first..q.len() {
        let v = [
            a.0[j],
            h * a.1[j],
            h * h * a.2[j],
            b.0[j],
            h * b.1[j],
            h * h * b.2[j],
        ];
        let dot = |w: &[f64; 6]| w.iter().zip(&v).map(|(x, y)| x * y).sum::<f64>();
        q[j] = dot(&w.w0);
        qd[j] = dot(&w.d1) / h;
        qdd[j] = dot(&w.d2) / (h * h);
    }
}

/// The joints that [`hermite5_avx2`] does when the CPU has AVX2 (a multiple of four; the rest
/// are left to the caller's loop), none otherwise.
#[inline(always)]
fn hermite5_blocks(
    w: &Weights5,
    a: (&[f64], &[f64], &[f64]),
    b: (&[f64], &[f64], &[f64]),
    out: (&mut [f64], &mut [f64], &mut [f64]),
) -> usize {
    cpu_dispatch!(["avx2"] => hermite5_avx2(w, a, b, out), {
        let _ = (w, a, b, out);
        0
    })
}

/// The quintic Hermite weights of one time (value, first and second derivative) and the
/// interval length.
struct Weights5 {
    w0: [f64; 6],
    d1: [f64; 6],
    d2: [f64; 6],
    h: f64,
}

impl Weights5 {
    /// The weights at `t` on `[t0, t1]` (clamped to the interval).
    fn at((t0, t1): (f64, f64), t: f64) -> Self {
        let h = t1 - t0;
        let s = ((t - t0) / h).clamp(0.0, 1.0);
        let (s2, s3, s4, s5) = (s * s, s * s * s, s * s * s * s, s * s * s * s * s);
        let w0 = [
            1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
            s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
            0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5,
            10.0 * s3 - 15.0 * s4 + 6.0 * s5,
            -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
            0.5 * s3 - s4 + 0.5 * s5,
        ];
        let d1 = [
            -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
            1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
            s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4,
            30.0 * s2 - 60.0 * s3 + 30.0 * s4,
            -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
            1.5 * s2 - 4.0 * s3 + 2.5 * s4,
        ];
        let d2 = [
            -60.0 * s + 180.0 * s2 - 120.0 * s3,
            -36.0 * s + 96.0 * s2 - 60.0 * s3,
            1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3,
            60.0 * s - 180.0 * s2 + 120.0 * s3,
            -24.0 * s + 84.0 * s2 - 60.0 * s3,
            3.0 * s - 12.0 * s2 + 10.0 * s3,
        ];
        Weights5 { w0, d1, d2, h }
    }
}

/// [`hermite5`]'s joint loop four joints at a time (the same operations per joint: the sums
/// start from their first product, as `-0 + x = x`); returns how many joints it did.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn hermite5_avx2(
    w: &Weights5,
    a: (&[f64], &[f64], &[f64]),
    b: (&[f64], &[f64], &[f64]),
    (q, qd, qdd): (&mut [f64], &mut [f64], &mut [f64]),
) -> usize {
    use std::arch::x86_64::*;
    let n = q.len();
    for s in [a.0, a.1, a.2, b.0, b.1, b.2] {
        assert!(
            s.len() >= n,
            "hermite5: a sample slice is shorter than the output"
        );
    }
    let blocks = n / 4 * 4;
    let bc = _mm256_set1_pd;
    let (h, hh) = (bc(w.h), bc(w.h * w.h));
    let dot = |c: &[f64; 6], v: &[__m256d; 6]| {
        let mut acc = _mm256_mul_pd(bc(c[0]), v[0]);
        for i in 1..6 {
            acc = _mm256_add_pd(acc, _mm256_mul_pd(bc(c[i]), v[i]));
        }
        acc
    };
    for j in (0..blocks).step_by(4) {
        // SAFETY: `j + 4 <= n` and every slice holds at least `n` values (asserted above).
        unsafe {
            let ld = |s: &[f64]| _mm256_loadu_pd(s.as_ptr().add(j));
            let v = [
                ld(a.0),
                _mm256_mul_pd(h, ld(a.1)),
                _mm256_mul_pd(hh, ld(a.2)),
                ld(b.0),
                _mm256_mul_pd(h, ld(b.1)),
                _mm256_mul_pd(hh, ld(b.2)),
            ];
            _mm256_storeu_pd(q.as_mut_ptr().add(j), dot(&w.w0, &v));
            _mm256_storeu_pd(qd.as_mut_ptr().add(j), _mm256_div_pd(dot(&w.d1, &v), h));
            _mm256_storeu_pd(qdd.as_mut_ptr().add(j), _mm256_div_pd(dot(&w.d2, &v), hh));
        }
    }
    blocks
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interpolant of every joint is the same number whichever path computed it (four
    /// joints per AVX2 register or one at a time): checked against the per-joint sums of the
    /// same weights for 1 to 9 joints at several times of an interval.
    #[test]
    fn hermite5_is_the_same_per_joint_formula_for_every_joint() {
        let val = |i: usize, k: usize| ((i * 7919 + k * 104_729) % 1013) as f64 * 3.1e-3 - 1.5;
        for n in 1..10 {
            let col = |k: usize| (0..n).map(|i| val(i, k)).collect::<Vec<f64>>();
            let (a0, a1, a2, b0, b1, b2) = (col(0), col(1), col(2), col(3), col(4), col(5));
            let (t0, t1) = (0.3, 0.304);
            for t in [0.3, 0.301, 0.3023, 0.304] {
                let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                hermite5(
                    (t0, t1),
                    (&a0, &a1, &a2),
                    (&b0, &b1, &b2),
                    t,
                    (&mut q, &mut qd, &mut qdd),
                );
                let w = Weights5::at((t0, t1), t);
                let h = w.h;
                for j in 0..n {
                    let v = [
                        a0[j],
                        h * a1[j],
                        h * h * a2[j],
                        b0[j],
                        h * b1[j],
                        h * h * b2[j],
                    ];
                    let dot = |w: &[f64; 6]| w.iter().zip(&v).map(|(x, y)| x * y).sum::<f64>();
                    assert_eq!(q[j], dot(&w.w0), "{n} joints, joint {j}, t {t}");
                    assert_eq!(qd[j], dot(&w.d1) / h, "{n} joints, joint {j}, t {t}");
                    assert_eq!(qdd[j], dot(&w.d2) / (h * h), "{n} joints, joint {j}, t {t}");
                }
            }
        }
    }
}
