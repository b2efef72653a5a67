//! The whole RK4 grid of a primitive in one pass, all joints at once.
//!
//! The stepwise decoder integrates one interval at a time, joint by joint, as it samples. A
//! decode that keeps the grid ([`crate::DecodeScratch`]) integrates it here instead: the forcing
//! of every interval (two dot products per joint, at the midpoint and at the right node) and the
//! RK4 transition run as loops over the joints, four joints per instruction, with the weights
//! transposed so that each basis value multiplies a contiguous row of joints. Every joint sees
//! the same operations in the same order as in the stepwise decoder (the four-accumulator dot
//! product, the transition's left-to-right sums), so the grid is the same bit for bit (tested in
//! `tests/grid_reuse.rs` against the uncached decode).

use crate::model::{Gains, Transition};
use crate::{Dmp, Primitive};
use tomp_simd::cpu_dispatch;

/// Lanes the joint loops are padded to.
const LANES: usize = 4;

/// Buffers of [`integrate_grid`], grown once to the largest primitive.
#[derive(Debug, Clone, Default)]
pub(crate) struct GridBuffers {
    /// Weights transposed, `M x jp` (basis-major, joints padded with zeros to `jp`).
    wt: Vec<f64>,
    /// Forcing scale per (padded) joint.
    kappa: Vec<f64>,
    /// State `[e, e', e'']` and forcing at the left node, `jp` each.
    state: Vec<f64>,
    /// Four dot-product accumulators, `jp` each.
    acc: Vec<f64>,
    /// Midpoint and right-node forcing of the current interval, `jp` each.
    force: Vec<f64>,
}

/// What the integration needs besides the primitive.
pub(crate) struct GridInputs<'a> {
    pub kappa: &'a [f64],
    pub gains: &'a Gains,
    pub tr: &'a Transition,
    /// Left-node data at node 0 (`[e, e', e'', e''']`, derivative-major, `J` each) and its
    /// forcing (`J`).
    pub left: &'a [f64],
    pub f_left: &'a [f64],
}

/// Writes the forced intervals `0..N` of `prim` into `grid` (`5 J` values each: the right
/// node's `[e, e', e'', e''']`, derivative-major, then its forcing), as
/// `DecodeScratch::integrate_right` would compute them one by one. Only the joints marked in
/// `dirty` need to be written: the others hold the grid of the same joint data already (when
/// `grid` has the full size; otherwise every joint is integrated). A joint's grid depends on its
/// own data only, so integrating a clean joint again would give the same values.
pub(crate) fn integrate_grid(
    dmp: &Dmp,
    prim: &Primitive,
    inp: &GridInputs<'_>,
    dirty: &[bool],
    buf: &mut GridBuffers,
    grid: &mut Vec<f64>,
) {
    cpu_dispatch!(
        ["avx2"] => integrate_grid_avx2(dmp, prim, inp, dirty, buf, grid),
        integrate_grid_body(dmp, prim, inp, buf, grid)
    )
}

/// [`integrate_grid_body`] with AVX2 intrinsics, four joints per register (the portable body is
/// not vectorised by the compiler across the joints: 2.8 k instructions per interval against
/// 1.5 k for the stepwise decoder and 1.0 k here, callgrind).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn integrate_grid_avx2(
    dmp: &Dmp,
    prim: &Primitive,
    inp: &GridInputs<'_>,
    dirty: &[bool],
    buf: &mut GridBuffers,
    grid: &mut Vec<f64>,
) {
    use std::arch::x86_64::*;
    let (nj, jp) = prepare(prim, inp, buf, dmp.n_basis());
    let m = dmp.n_basis();
    let n = dmp.settings.rk4_steps;
    let (p, q1, q2, q4) = (&inp.tr.p, &inp.tr.q1, &inp.tr.q2, &inp.tr.q4);
    let g = inp.gains;
    // Every entry of a block of dirty joints is written below: no zeroing when the size is
    // already right (then the clean joints' entries are kept), all blocks otherwise.
    let all = grid.len() != n * 5 * nj;
    if all {
        grid.clear();
        grid.resize(n * 5 * nj, 0.0);
    }
    let wt = buf.wt.as_ptr();
    let kappa = buf.kappa.as_ptr();
    // SAFETY (all loads and stores below): `wt` holds `M x jp` values, `kappa` and every
    // `state` row `jp`, `jb + 4 <= jp`, and the row ranges come from the codec's tables.
    let st = buf.state.as_mut_ptr();
    let bc = _mm256_set1_pd;
    // SAFETY: `lo + row.len() <= M` (the codec's row ranges) and `jb + 4 <= jp`.
    let forcing = |row: &[f64], lo: usize, jb: usize| -> __m256d {
        unsafe {
            forcing_avx2(
                row,
                wt.add(lo * jp + jb),
                jp,
                _mm256_loadu_pd(kappa.add(jb)),
            )
        }
    };
    // Lanes of the last block that hold joints (the sign bit set).
    let tail = nj % 4;
    let mask = _mm256_setr_epi64x(
        -1,
        if tail == 0 || tail > 1 { -1 } else { 0 },
        if tail == 0 || tail > 2 { -1 } else { 0 },
        if tail == 0 { -1 } else { 0 },
    );
    for k in 0..n {
        let (mlo, mhi) = dmp.mid_range[k];
        let (nlo, nhi) = dmp.node_range[k + 1];
        let mid = &dmp.mids[k * m + mlo..k * m + mhi];
        let end = &dmp.nodes[(k + 1) * m + nlo..(k + 1) * m + nhi];
        let out = &mut grid[k * 5 * nj..(k + 1) * 5 * nj];
        for jb in (0..jp).step_by(4) {
            if !all && !dirty[jb..(jb + 4).min(nj)].contains(&true) {
                continue;
            }
            let fm = forcing(mid, mlo, jb);
            let fe = forcing(end, nlo, jb);
            let ld = |r: usize| unsafe { _mm256_loadu_pd(st.add(r * jp + jb)) };
            let (e, v, a, f1) = (ld(0), ld(1), ld(2), ld(3));
            let row = |r: usize| {
                let mut t = _mm256_mul_pd(bc(p[r][0]), e);
                t = _mm256_add_pd(t, _mm256_mul_pd(bc(p[r][1]), v));
                t = _mm256_add_pd(t, _mm256_mul_pd(bc(p[r][2]), a));
                t = _mm256_add_pd(t, _mm256_mul_pd(bc(q1[r]), f1));
                t = _mm256_add_pd(t, _mm256_mul_pd(bc(q2[r]), fm));
                _mm256_add_pd(t, _mm256_mul_pd(bc(q4[r]), fe))
            };
            let (ne, nv, na) = (row(0), row(1), row(2));
            // Gains::jerk: ((f - k0 e) - k1 v) - k2 a.
            let mut jk = _mm256_sub_pd(fe, _mm256_mul_pd(bc(g.k0), ne));
            jk = _mm256_sub_pd(jk, _mm256_mul_pd(bc(g.k1), nv));
            jk = _mm256_sub_pd(jk, _mm256_mul_pd(bc(g.k2), na));
            for (r, x) in [ne, nv, na, fe].into_iter().enumerate() {
                unsafe { _mm256_storeu_pd(st.add(r * jp + jb), x) };
            }
            // Straight into the grid: the joints of the block that exist (a masked store for
            // the last, partial block; no call to copy four values).
            let w = (nj - jb).min(4);
            let o = out.as_mut_ptr();
            for (r, x) in [ne, nv, na, jk, fe].into_iter().enumerate() {
                // SAFETY: `r nj + jb + w <= 5 nj`; the masked store writes only the first `w`.
                unsafe {
                    if w == 4 {
                        _mm256_storeu_pd(o.add(r * nj + jb), x);
                    } else {
                        _mm256_maskstore_pd(o.add(r * nj + jb), mask, x);
                    }
                }
            }
        }
    }
}

/// `kappa * dot(row, w)` for four joints: `w` points at the transposed weights of the row's first
/// basis function and the block's first joint (rows `jp` apart), with the accumulation order of
/// `crate::linalg::dot` in every lane.
///
/// # Safety
/// `w` must be valid for reads of 4 values at `w + i jp` for every `i < row.len()`, and the CPU
/// must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn forcing_avx2(
    row: &[f64],
    w: *const f64,
    jp: usize,
    kappa: std::arch::x86_64::__m256d,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let n = row.len();
    let chunks = n / 4;
    let r = row.as_ptr();
    // SAFETY: `i < n` for every read of `row`; the weights as the caller guarantees.
    unsafe {
        let term =
            |i: usize| _mm256_mul_pd(_mm256_set1_pd(*r.add(i)), _mm256_loadu_pd(w.add(i * jp)));
        let (mut a0, mut a1, mut a2, mut a3) = (
            _mm256_setzero_pd(),
            _mm256_setzero_pd(),
            _mm256_setzero_pd(),
            _mm256_setzero_pd(),
        );
        for q in 0..chunks {
            let i = 4 * q;
            a0 = _mm256_add_pd(a0, term(i));
            a1 = _mm256_add_pd(a1, term(i + 1));
            a2 = _mm256_add_pd(a2, term(i + 2));
            a3 = _mm256_add_pd(a3, term(i + 3));
        }
        let mut sum = _mm256_add_pd(_mm256_add_pd(a0, a1), _mm256_add_pd(a2, a3));
        for i in 4 * chunks..n {
            sum = _mm256_add_pd(sum, term(i));
        }
        _mm256_mul_pd(sum, kappa)
    }
}

/// Transposes the weights, pads the joints and loads the node-0 state into `buf`; returns
/// `(J, padded J)`.
fn prepare(
    prim: &Primitive,
    inp: &GridInputs<'_>,
    buf: &mut GridBuffers,
    m: usize,
) -> (usize, usize) {
    let nj = prim.dof();
    let jp = nj.div_ceil(LANES) * LANES;
    buf.wt.clear();
    buf.wt.resize(m * jp, 0.0);
    for j in 0..nj {
        for (i, &w) in prim.weights.joint(j).iter().enumerate() {
            buf.wt[i * jp + j] = w;
        }
    }
    buf.kappa.clear();
    buf.kappa.resize(jp, 0.0);
    buf.kappa[..nj].copy_from_slice(inp.kappa);
    buf.state.clear();
    buf.state.resize(4 * jp, 0.0);
    for d in 0..3 {
        buf.state[d * jp..d * jp + nj].copy_from_slice(&inp.left[d * nj..(d + 1) * nj]);
    }
    buf.state[3 * jp..3 * jp + nj].copy_from_slice(inp.f_left);
    (nj, jp)
}

/// `force[j] = kappa[j] * dot(row, w_j[lo..lo + row.len()])` for every padded joint, with the
/// accumulation order of `crate::linalg::dot`.
#[inline(always)]
fn forcing(row: &[f64], lo: usize, wt: &[f64], kappa: &[f64], acc: &mut [f64], force: &mut [f64]) {
    let jp = force.len();
    acc.fill(0.0);
    let chunks = row.len() / 4;
    let (a01, a23) = acc.split_at_mut(2 * jp);
    let (a0, a1) = a01.split_at_mut(jp);
    let (a2, a3) = a23.split_at_mut(jp);
    for q in 0..chunks {
        let i = 4 * q;
        for (c, a) in [&mut *a0, &mut *a1, &mut *a2, &mut *a3]
            .into_iter()
            .enumerate()
        {
            let x = row[i + c];
            let w = &wt[(lo + i + c) * jp..(lo + i + c + 1) * jp];
            for (a, w) in a.chunks_exact_mut(LANES).zip(w.chunks_exact(LANES)) {
                for l in 0..LANES {
                    a[l] += x * w[l];
                }
            }
        }
    }
    for j in 0..jp {
        force[j] = (a0[j] + a1[j]) + (a2[j] + a3[j]);
    }
    for (i, &x) in row.iter().enumerate().skip(4 * chunks) {
        let w = &wt[(lo + i) * jp..(lo + i + 1) * jp];
        for (f, w) in force.chunks_exact_mut(LANES).zip(w.chunks_exact(LANES)) {
            for l in 0..LANES {
                f[l] += x * w[l];
            }
        }
    }
    for (f, k) in force.iter_mut().zip(kappa) {
        *f *= k;
    }
}

#[inline(always)]
fn integrate_grid_body(
    dmp: &Dmp,
    prim: &Primitive,
    inp: &GridInputs<'_>,
    buf: &mut GridBuffers,
    grid: &mut Vec<f64>,
) {
    let (nj, jp) = prepare(prim, inp, buf, dmp.n_basis());
    let m = dmp.n_basis();
    let n = dmp.settings.rk4_steps;
    buf.acc.clear();
    buf.acc.resize(4 * jp, 0.0);
    buf.force.clear();
    buf.force.resize(2 * jp, 0.0);
    let (p, q1, q2, q4) = (&inp.tr.p, &inp.tr.q1, &inp.tr.q2, &inp.tr.q4);
    let g = inp.gains;
    grid.clear();
    grid.reserve(n * 5 * nj);
    for k in 0..n {
        let (mlo, mhi) = dmp.mid_range[k];
        let (nlo, nhi) = dmp.node_range[k + 1];
        let mid = &dmp.mids[k * m + mlo..k * m + mhi];
        let end = &dmp.nodes[(k + 1) * m + nlo..(k + 1) * m + nhi];
        let (fm, fe) = buf.force.split_at_mut(jp);
        forcing(mid, mlo, &buf.wt, &buf.kappa, &mut buf.acc, fm);
        forcing(end, nlo, &buf.wt, &buf.kappa, &mut buf.acc, fe);
        // The transition, all joints: the new state replaces the left one in place.
        let (y, f1) = buf.state.split_at_mut(3 * jp);
        let (e, va) = y.split_at_mut(jp);
        let (v, a) = va.split_at_mut(jp);
        for j in 0..jp {
            let (y0, y1, y2) = (e[j], v[j], a[j]);
            let t = |r: usize| {
                p[r][0] * y0
                    + p[r][1] * y1
                    + p[r][2] * y2
                    + q1[r] * f1[j]
                    + q2[r] * fm[j]
                    + q4[r] * fe[j]
            };
            let (n0, n1, n2) = (t(0), t(1), t(2));
            e[j] = n0;
            v[j] = n1;
            a[j] = n2;
            f1[j] = fe[j];
        }
        // Right node: [e, e', e'', e'''] then the forcing (the jerk as `Gains::jerk`).
        grid.extend_from_slice(&e[..nj]);
        grid.extend_from_slice(&v[..nj]);
        grid.extend_from_slice(&a[..nj]);
        for j in 0..nj {
            grid.push(g.jerk(e[j], v[j], a[j], fe[j]));
        }
        grid.extend_from_slice(&fe[..nj]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Settings, Weights};

    /// The portable body and the AVX2 kernel integrate the same grid bit for bit (on a CPU
    /// with AVX2; the stepwise decoder is compared with the kernel in `tests/grid_reuse.rs`).
    #[test]
    fn the_portable_and_the_avx2_integration_agree_bit_for_bit() {
        let dmp = Dmp::new(Settings::default()).unwrap();
        let m = dmp.n_basis();
        for nj in [1, 3, 4, 6, 7] {
            let mut weights = Weights::zeros(nj, m);
            for (i, w) in weights.data.iter_mut().enumerate() {
                *w = ((i * 7919 % 1000) as f64 - 500.0) * 0.37;
            }
            let prim = Primitive {
                duration: 0.43,
                y_init: (0..nj).map(|j| 0.1 * j as f64 - 0.2).collect(),
                goal: (0..nj).map(|j| 0.5 - 0.15 * j as f64).collect(),
                weights,
            };
            let gains = Gains::new(dmp.p_eff(prim.duration));
            let tr = Transition::new(&gains, 1.0 / dmp.settings.rk4_steps as f64);
            let kappa: Vec<f64> = (0..nj)
                .map(|j| dmp.kappa(prim.y_init[j], prim.goal[j], prim.duration))
                .collect();
            let mut left = vec![0.0; 4 * nj];
            for j in 0..nj {
                left[j] = prim.y_init[j] - prim.goal[j];
            }
            let f_left: Vec<f64> = (0..nj).map(|j| 0.01 * j as f64).collect();
            let inp = GridInputs {
                kappa: &kappa,
                gains: &gains,
                tr: &tr,
                left: &left,
                f_left: &f_left,
            };
            let (mut a, mut b) = (Vec::new(), Vec::new());
            integrate_grid_body(&dmp, &prim, &inp, &mut GridBuffers::default(), &mut a);
            integrate_grid(
                &dmp,
                &prim,
                &inp,
                &vec![true; nj],
                &mut GridBuffers::default(),
                &mut b,
            );
            assert_eq!(a.len(), dmp.settings.rk4_steps * 5 * nj);
            assert!(
                a.iter().any(|x| x.abs() > 1e-3),
                "a trivial grid proves nothing"
            );
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "{nj} joints");
        }
    }
}
