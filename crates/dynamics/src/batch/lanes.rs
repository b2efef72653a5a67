//! The lane types of the four-state passes: a scalar, 3-vector and 3 x 3 matrix per lane, a joint's
//! rotation per lane ([`Frame`]), and a sine and cosine of four lanes ([`sin_cos4`]).

use crate::model::{AxisKind, JointKind};
use crate::spatial::{M3, V3};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// States per batch.
pub const LANES: usize = 4;

/// One scalar per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct X(pub(crate) [f64; LANES]);

impl X {
    #[inline(always)]
    pub(crate) fn splat(v: f64) -> X {
        X([v; LANES])
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for X {
            type Output = X;
            #[inline(always)]
            fn $f(self, o: X) -> X {
                X(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
        impl $tr<f64> for X {
            type Output = X;
            #[inline(always)]
            fn $f(self, o: f64) -> X {
                X(std::array::from_fn(|l| self.0[l] $op o))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);

impl Neg for X {
    type Output = X;
    #[inline(always)]
    fn neg(self) -> X {
        X(self.0.map(|v| -v))
    }
}

/// A 3-vector per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct XV(pub(crate) [X; 3]);

impl XV {
    #[inline(always)]
    pub(crate) fn splat(v: &V3) -> XV {
        XV([X::splat(v.x), X::splat(v.y), X::splat(v.z)])
    }
    #[inline(always)]
    pub(crate) fn cross(&self, o: &XV) -> XV {
        let (a, b) = (&self.0, &o.0);
        XV([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    /// `v × self` for a constant `v`.
    #[inline(always)]
    pub(crate) fn const_cross(v: &V3, b: &XV) -> XV {
        let b = &b.0;
        XV([
            b[2] * v.y - b[1] * v.z,
            b[0] * v.z - b[2] * v.x,
            b[1] * v.x - b[0] * v.y,
        ])
    }
    #[inline(always)]
    pub(crate) fn scale(v: &V3, s: X) -> XV {
        XV([s * v.x, s * v.y, s * v.z])
    }
    #[inline(always)]
    pub(crate) fn dot_const(&self, v: &V3) -> X {
        self.0[0] * v.x + self.0[1] * v.y + self.0[2] * v.z
    }
}

impl Add for XV {
    type Output = XV;
    #[inline(always)]
    fn add(self, o: XV) -> XV {
        XV([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl Sub for XV {
    type Output = XV;
    #[inline(always)]
    fn sub(self, o: XV) -> XV {
        XV([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}

impl AddAssign for XV {
    #[inline(always)]
    fn add_assign(&mut self, o: XV) {
        *self = *self + o;
    }
}

/// A 3 x 3 matrix per lane, column-major (`c[col][row]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct XM(pub(crate) [XV; 3]);

impl XM {
    #[inline(always)]
    pub(crate) fn col(r: &M3, j: usize) -> XV {
        XV([
            X::splat(r[(0, j)]),
            X::splat(r[(1, j)]),
            X::splat(r[(2, j)]),
        ])
    }
    /// `self * v`.
    #[inline(always)]
    pub(crate) fn mul(&self, v: &XV) -> XV {
        let c = &self.0;
        let v = &v.0;
        XV(std::array::from_fn(|i| {
            c[0].0[i] * v[0] + c[1].0[i] * v[1] + c[2].0[i] * v[2]
        }))
    }
    /// `selfᵀ * v`.
    #[inline(always)]
    pub(crate) fn tr_mul(&self, v: &XV) -> XV {
        let c = &self.0;
        let v = &v.0;
        XV(std::array::from_fn(|j| {
            c[j].0[0] * v[0] + c[j].0[1] * v[1] + c[j].0[2] * v[2]
        }))
    }
}

/// `M3 * v` for a constant matrix.
#[inline(always)]
pub(crate) fn const_mul(r: &M3, v: &XV) -> XV {
    let v = &v.0;
    XV(std::array::from_fn(|i| {
        v[0] * r[(i, 0)] + v[1] * r[(i, 1)] + v[2] * r[(i, 2)]
    }))
}

/// `R · Rot(axis, q)` per lane (see `kinematics::rot_about`).
#[inline(always)]
pub(crate) fn rot_about(r: &M3, k: AxisKind, axis: &V3, s: X, c: X) -> XM {
    let (c0, c1, c2) = (XM::col(r, 0), XM::col(r, 1), XM::col(r, 2));
    let lin = |a: &XV, ca: X, b: &XV, cb: X| {
        XV([
            a.0[0] * ca + b.0[0] * cb,
            a.0[1] * ca + b.0[1] * cb,
            a.0[2] * ca + b.0[2] * cb,
        ])
    };
    match k {
        AxisKind::Z | AxisKind::NegZ => {
            let s = if k == AxisKind::Z { s } else { -s };
            XM([lin(&c0, c, &c1, s), lin(&c1, c, &c0, -s), c2])
        }
        AxisKind::X | AxisKind::NegX => {
            let s = if k == AxisKind::X { s } else { -s };
            XM([c0, lin(&c1, c, &c2, s), lin(&c2, c, &c1, -s)])
        }
        AxisKind::Y | AxisKind::NegY => {
            let s = if k == AxisKind::Y { s } else { -s };
            XM([lin(&c0, c, &c2, -s), c1, lin(&c0, s, &c2, c)])
        }
        AxisKind::General => {
            // Rodrigues: A = I + s K + (1 - c) K², then R A column by column.
            let (x, y, z) = (axis.x, axis.y, axis.z);
            let one_c = X::splat(1.0) - c;
            let k2 = [
                [-(y * y + z * z), x * y, x * z],
                [x * y, -(x * x + z * z), y * z],
                [x * z, y * z, -(x * x + y * y)],
            ];
            let kk = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
            let a = |i: usize, j: usize| {
                let id = if i == j { 1.0 } else { 0.0 };
                s * kk[i][j] + one_c * k2[i][j] + id
            };
            XM(std::array::from_fn(|j| {
                let col = XV([a(0, j), a(1, j), a(2, j)]);
                const_mul(r, &col)
            }))
        }
    }
}

/// A joint's rotation `R = rot · Rot(axis, q)` per lane, as the recursion applies it.
///
/// For a revolute joint whose fixed rotation is exactly the identity and whose axis is a
/// coordinate axis (`Body::plane_axis`; every joint of an arm whose URDF origins have zero
/// `rpy`), `R` is a plane rotation by `(s, c)` about axis `axis` (the sine negated for a
/// negative axis, as in [`rot_about`]): its products skip the entries of the full matrix that
/// are exactly 0 or 1. They keep the full matrix's products and sums in the same order, minus
/// terms that are exactly zero, so they equal [`XM::tr_mul`] / [`XM::mul`] of the matrix
/// [`rot_about`] builds up to the sign of a zero result (tested bit for bit).
// Kept by value in a reused per-body buffer: boxing the full matrix would allocate per joint.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub(crate) enum Frame {
    Full(XM),
    Plane { axis: usize, s: X, c: X },
}

impl Default for Frame {
    fn default() -> Self {
        Frame::Full(XM::default())
    }
}

impl Frame {
    /// The frame of body `b` at joint positions `qi`, and its origin in the parent frame.
    #[inline(always)]
    pub(crate) fn of(b: &crate::model::Body, qi: X, general: bool) -> (Frame, XV) {
        match b.kind {
            JointKind::Prismatic => {
                let off = const_mul(&b.rot, &XV::scale(&b.axis, qi));
                (
                    Frame::Full(XM([
                        XM::col(&b.rot, 0),
                        XM::col(&b.rot, 1),
                        XM::col(&b.rot, 2),
                    ])),
                    XV::splat(&b.pos) + off,
                )
            }
            JointKind::Revolute | JointKind::Continuous => {
                let (s, c) = sin_cos4(qi);
                let frame = match b.plane_axis {
                    Some(k) if !general => {
                        let (axis, neg) = match k {
                            AxisKind::X => (0, false),
                            AxisKind::Y => (1, false),
                            AxisKind::Z => (2, false),
                            AxisKind::NegX => (0, true),
                            AxisKind::NegY => (1, true),
                            _ => (2, true),
                        };
                        let s = if neg { -s } else { s };
                        Frame::Plane { axis, s, c }
                    }
                    _ => Frame::Full(rot_about(&b.rot, b.axis_kind, &b.axis, s, c)),
                };
                (frame, XV::splat(&b.pos))
            }
        }
    }

    /// `Rᵀ v`.
    #[inline(always)]
    pub(crate) fn tr_mul(&self, v: &XV) -> XV {
        let [v0, v1, v2] = v.0;
        match *self {
            Frame::Full(ref r) => r.tr_mul(v),
            Frame::Plane { axis: 0, s, c } => XV([v0, c * v1 + s * v2, c * v2 - s * v1]),
            Frame::Plane { axis: 1, s, c } => XV([c * v0 - s * v2, v1, s * v0 + c * v2]),
            Frame::Plane { s, c, .. } => XV([c * v0 + s * v1, c * v1 - s * v0, v2]),
        }
    }

    /// `R v`.
    #[inline(always)]
    pub(crate) fn mul(&self, v: &XV) -> XV {
        let [v0, v1, v2] = v.0;
        match *self {
            Frame::Full(ref r) => r.mul(v),
            Frame::Plane { axis: 0, s, c } => XV([v0, c * v1 - s * v2, s * v1 + c * v2]),
            Frame::Plane { axis: 1, s, c } => XV([c * v0 + s * v2, v1, c * v2 - s * v0]),
            Frame::Plane { s, c, .. } => XV([c * v0 - s * v1, s * v0 + c * v1, v2]),
        }
    }
}

/// Largest |x| that [`sin_cos4`] reduces itself (k = round(2x/π) < 2^19 keeps every `k * PIO2_*`
/// product exact); beyond it, or for a non-finite x, the standard library's per lane.
const SINCOS_RANGE: f64 = 1e5;

/// `(sin x, cos x)` of four lanes without a call per lane: `x = k π/2 + r` with `|r| <= π/4`
/// (Cody–Waite: π/2 split into three parts, so that `x - k π/2` is exact to double precision),
/// Taylor series of sin and cos in `r` to degree 17 and 16 (truncation below 1e-20 at
/// `|r| = π/4`), then the quadrant `k mod 4`. Within a few units in the last place of the
/// standard library's (tested on a dense grid and at the quadrant boundaries).
#[inline(always)]
pub(crate) fn sin_cos4(x: X) -> (X, X) {
    if !x.0.iter().all(|v| v.abs() <= SINCOS_RANGE) {
        let mut s = X::default();
        let mut c = X::default();
        for l in 0..LANES {
            (s.0[l], c.0[l]) = x.0[l].sin_cos();
        }
        return (s, c);
    }
    // π/2 = PIO2_1 + PIO2_2 + PIO2_3 (33 + 33 + 53 significant bits).
    const PIO2_1: f64 = 1.570_796_326_734_125_6;
    const PIO2_2: f64 = 6.077_100_506_303_966e-11;
    const PIO2_3: f64 = 2.022_266_248_795_950_6e-21;
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    // Ties to even (one instruction for all lanes); either neighbour of a tie reduces correctly.
    let k = X(x.0.map(|v| (v * TWO_OVER_PI).round_ties_even()));
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    // sin r = r (1 - z/3! + z²/5! - ...), cos r = 1 - z/2! + z²/4! - ..., Horner from the top.
    const INV_FACT: [f64; 18] = {
        let mut f = [1.0; 18];
        let mut i = 1;
        while i < 18 {
            f[i] = f[i - 1] / i as f64;
            i += 1;
        }
        f
    };
    let mut ps = X::splat(-INV_FACT[17]);
    let mut pc = X::splat(INV_FACT[16]);
    for i in (0..8).rev() {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        ps = ps * z + sign * INV_FACT[2 * i + 1];
        pc = pc * z + sign * INV_FACT[2 * i];
    }
    let sr = r * ps;
    let cr = pc;
    // Quadrant k mod 4 (exact in floating point: |k| < 2^19), selected without branches so that
    // the lanes stay in one register: odd quadrants swap sine and cosine, quadrants 2 and 3
    // negate the sine, 1 and 2 the cosine.
    let q: [f64; LANES] = std::array::from_fn(|l| k.0[l] - 4.0 * (k.0[l] * 0.25).floor());
    let s = X(std::array::from_fn(|l| {
        let v = if q[l] == 1.0 || q[l] == 3.0 {
            cr.0[l]
        } else {
            sr.0[l]
        };
        if q[l] >= 2.0 { -v } else { v }
    }));
    let c = X(std::array::from_fn(|l| {
        let v = if q[l] == 1.0 || q[l] == 3.0 {
            sr.0[l]
        } else {
            cr.0[l]
        };
        if q[l] == 1.0 || q[l] == 2.0 { -v } else { v }
    }));
    (s, c)
}
