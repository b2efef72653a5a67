//! The ARD RBF kernel of eq. (3): `k(x, x') = s_f^2 exp(-(x - x')^T W (x - x'))`, `W = diag(1 / l_i^2)`.
//!
//! Note: there is no factor 1/2 in the exponent (the paper's convention), so a length scale here is
//! `1 / sqrt(2)` times the length scale of the more common `exp(-r^2 / (2 l^2))` convention.

use serde::{Deserialize, Serialize};

/// Anisotropic (ARD) squared-exponential kernel without the factor 1/2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArdRbf {
    /// Length scale `l_i` per input dimension (input units, > 0).
    pub length_scales: Vec<f64>,
    /// Signal variance `s_f^2` (output units squared, > 0).
    pub signal_variance: f64,
}

impl ArdRbf {
    /// A kernel with the given length scales and signal variance.
    pub fn new(length_scales: Vec<f64>, signal_variance: f64) -> Self {
        Self {
            length_scales,
            signal_variance,
        }
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.length_scales.len()
    }

    /// `k(a, b)`; `a` and `b` have `dim()` entries.
    #[inline]
    pub fn eval(&self, a: &[f64], b: &[f64]) -> f64 {
        debug_assert_eq!(a.len(), self.length_scales.len());
        debug_assert_eq!(b.len(), self.length_scales.len());
        let mut r2 = 0.0;
        for ((x, y), l) in a.iter().zip(b).zip(&self.length_scales) {
            let d = (x - y) / l;
            r2 += d * d;
        }
        self.signal_variance * (-r2).exp()
    }
}

/// `exp(-r2)` for `r2 >= 0` in straight-line code that the compiler vectorises (libm's `exp` is a
/// call per value and was 0.06 ms of a 0.33 ms query at m = 8,500). Written here rather than
/// taken from a crate because the kernel loop needs it inlined into its own SIMD loop.
///
/// Method: `x = -r2 = n ln 2 + r` with `n = round(x / ln 2)` (by the 1.5 * 2^52 rounding trick,
/// which also leaves `n` in the low mantissa bits), `|r| <= ln 2 / 2`, `ln 2` split in a high
/// part exact in double and a low correction; `e^r` by its Taylor series to degree 13 (truncation
/// below 2e-18 relative), in Horner form; `2^n` assembled in the exponent bits. Relative error
/// about 2e-16 for `r2 <= 708` (tested against `f64::exp`); 0 for `r2 > 708` (true value below
/// 3e-308, a denormal the kernel has no use for). `NaN` stays `NaN`.
#[inline(always)]
pub fn exp_neg(r2: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    // ln 2 with the low 21 bits of its mantissa zero (so n * LN2_HI is exact), and the rest.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // Not `max`: it would turn NaN into -708.
    let x = if r2 > 708.0 { -708.0 } else { -r2 };
    let t = x.mul_add(std::f64::consts::LOG2_E, MAGIC);
    let n = t - MAGIC;
    let r = n.mul_add(-LN2_LO, n.mul_add(-LN2_HI, x));
    // Taylor coefficients 1 / k!, k = 13 .. 0.
    let mut p: f64 = 1.0 / 6_227_020_800.0;
    p = p.mul_add(r, 1.0 / 479_001_600.0);
    p = p.mul_add(r, 1.0 / 39_916_800.0);
    p = p.mul_add(r, 1.0 / 3_628_800.0);
    p = p.mul_add(r, 1.0 / 362_880.0);
    p = p.mul_add(r, 1.0 / 40_320.0);
    p = p.mul_add(r, 1.0 / 5_040.0);
    p = p.mul_add(r, 1.0 / 720.0);
    p = p.mul_add(r, 1.0 / 120.0);
    p = p.mul_add(r, 1.0 / 24.0);
    p = p.mul_add(r, 1.0 / 6.0);
    p = p.mul_add(r, 0.5);
    p = p.mul_add(r, 1.0);
    p = p.mul_add(r, 1.0);
    // n is in [-1022, 0]: 2^n from the low bits of t (two's complement in the mantissa).
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    let v = p * scale;
    if r2 > 708.0 { 0.0 } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_half_factor_and_signal_variance() {
        let k = ArdRbf::new(vec![2.0, 0.5], 3.0);
        assert_eq!(k.eval(&[1.0, 1.0], &[1.0, 1.0]), 3.0);
        // d/l = (1, 1): r^2 = 2, k = 3 e^-2 (a factor 1/2 would give 3 e^-1).
        let v = k.eval(&[0.0, 0.0], &[2.0, 0.5]);
        assert!((v - 3.0 * (-2.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn exp_neg_matches_libm() {
        let mut worst = 0.0f64;
        // Dense near 0 (where the kernel lives), then out to the cut-off.
        let xs = (0..200_000)
            .map(|i| i as f64 * 1e-4)
            .chain((0..70_800).map(|i| i as f64 * 1e-2 + 0.003_7));
        for r2 in xs {
            let (a, b) = (exp_neg(r2), (-r2).exp());
            assert!(a.is_finite() && a > 0.0, "exp_neg({r2}) = {a}");
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 5e-16, "worst relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(709.0), 0.0);
        assert_eq!(exp_neg(f64::INFINITY), 0.0);
        assert!(exp_neg(f64::NAN).is_nan());
    }
}
