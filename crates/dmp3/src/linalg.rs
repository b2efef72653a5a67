//! Small dense linear algebra shared by the fits and the corrections.

/// Dot product with four accumulators (lets the compiler vectorise the strict-order sum): the
/// four accumulators in one AVX2 register when the CPU has it (the same sums, bit for bit).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has the feature the function is compiled for (checked above).
        return unsafe { dot_avx2(a, b) };
    }
    dot_body(a, b)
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
