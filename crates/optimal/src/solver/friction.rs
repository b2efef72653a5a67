//! The conservative Coulomb bound of the knot torque rows.
//!
//! The physics is exact-sign Coulomb friction, `c sign(q̇)` with `sign(0) = 0`, which jumps by
//! `2c` where a joint reverses. The knot rows bound it by two C¹ functions of `q̇` on a window of
//! width `ε` (`Settings::friction_window`): with the smoothstep `S(x) = 3x² − 2x³`,
//!
//! ```text
//! U(q̇) = sign⁺(q̇) ≥ sign(q̇):  1 for q̇ ≥ 0,  2 S(1 + q̇/ε) − 1 on (−ε, 0),  −1 for q̇ ≤ −ε
//! L(q̇) = −U(−q̇) ≤ sign(q̇)
//! ```
//!
//! The upper torque limit is imposed on `τ − c sign(q̇) + c U(q̇)`, the lower on
//! `τ − c sign(q̇) + c L(q̇)`; outside the window both equal the exact torque, inside it the row
//! keeps room for either sign. Written as a centre and a half-width, the two rows of a joint are
//! `|τ_mid| ≤ s τ_max − c w(q̇)` with
//!
//! ```text
//! m(q̇) = (U + L)/2 = sign(q̇) S(|q̇|/ε),    w(q̇) = (U − L)/2 = 1 − S(|q̇|/ε)
//! ```
//!
//! The two rows of a joint share one gradient (the structured backend pairs them): the exact
//! gradient of the side the centre torque leans to, `c (m' + w') = c m' (1 − sign q̇)` for the
//! upper row when `τ_mid ≥ 0`, `c m' (1 + sign q̇)` for the lower one otherwise, added to the
//! RNEA Jacobian. The side that can be active is so linearised exactly; the other one is about
//! `2 s τ_max` from its limit. (Linearising only the centre, with the half-width held fixed within
//! a QP, let the SQP cycle between two iterates whose knots hop across the window.)

/// Smoothstep `3x² − 2x³` on `[0, 1]`, clamped outside.
#[inline]
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Exact sign with `sign(0) = 0` (and `sign(NaN) = 0`): the dynamics crate's.
pub(super) use tomp_dynamics::sign0;

/// `(m(q̇), m'(q̇), w(q̇))` of the bound for window `eps` (rad/s, > 0).
#[inline]
pub(super) fn bound(qd: f64, eps: f64) -> (f64, f64, f64) {
    let x = qd.abs() / eps;
    if x >= 1.0 {
        return (sign0(qd), 0.0, 0.0);
    }
    let s = smoothstep(x);
    let ds = 6.0 * x * (1.0 - x) / eps;
    (sign0(qd) * s, ds, 1.0 - s)
}

/// The upper and lower bounds `(U(q̇), L(q̇))` of `sign(q̇)`.
#[inline]
pub(super) fn upper_lower(qd: f64, eps: f64) -> (f64, f64) {
    let (m, _, w) = bound(qd, eps);
    (m + w, m - w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_enclose_the_exact_sign_and_are_c1() {
        let eps = 0.05;
        let mut prev: Option<(f64, f64, f64)> = None;
        for i in -2000..=2000 {
            let qd = i as f64 * 1e-4;
            let (u, l) = upper_lower(qd, eps);
            let s = sign0(qd);
            assert!(l <= s && s <= u, "qd {qd}: {l} <= {s} <= {u}");
            // Outside the window both are the exact sign.
            if qd.abs() >= eps {
                assert_eq!((u, l), (s, s));
            }
            // m' is the derivative of m (central differences; where m'' jumps, at |q̇| = 0 and ε,
            // their error is up to h |m''| / 2 = h 3 / ε² = 1.2e-4).
            let (m, dm, _) = bound(qd, eps);
            let h = 1e-7;
            let fd = (bound(qd + h, eps).0 - bound(qd - h, eps).0) / (2.0 * h);
            if qd.abs() > 2.0 * h {
                assert!(
                    (fd - dm).abs() < 1.5 * h * 3.0 / (eps * eps),
                    "qd {qd}: {fd} vs {dm}"
                );
            }
            // Continuity: a step of 1e-4 moves U, L and m by at most their largest slope times it.
            if let Some((pu, pl, pm)) = prev {
                // Largest slope of 2 S(x): 3 per unit of x = q̇/ε.
                let step = 3.0 * 1e-4 / eps * (1.0 + 1e-9);
                assert!((u - pu).abs() <= step && (l - pl).abs() <= step && (m - pm).abs() <= step);
            }
            prev = Some((u, l, m));
        }
        assert_eq!(upper_lower(0.0, eps), (1.0, -1.0));
    }
}
