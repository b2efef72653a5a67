//! Keeping a primitive's path inside joint limits by the smallest change of its weights.
//!
//! A regression predicts weights with some error; where the true motion rides a joint limit
//! (time-optimal motions often do), the predicted path can cross it by a few milliradians. The
//! decoded position of joint \(j\) on the RK4 grid is affine in its weights,
//! \(y_j(s_k) = g_j + e_{0j} r^{free}(s_k) + \kappa_j \sum_a w_a r_a(s_k)\), so the smallest weight
//! change \(\Delta w\) (Euclidean norm) that puts the active grid nodes \(A\) on the guarded limit
//! and leaves the end state (position, velocity, acceleration at \(s = 1\)) unchanged solves
//! \[ \min \|\Delta w\|^2 \ \text{s.t.}\ E\,\Delta w = 0,\ \kappa_j R_A \Delta w = b_A, \]
//! i.e. \(\Delta w = C^T (C C^T)^{-1} [0; b_A]\) with \(C = [E; \kappa_j R_A]\). Nodes are added one
//! at a time (the worst violation first) until none is left. Because the correction is a smooth
//! combination of basis responses, the corrected path stays smooth and rests at the goal.

use crate::decode::dot;
use crate::{Dmp, Error, Primitive};
use nalgebra::{DMatrix, DVector};

/// What [`Dmp::keep_within_limits`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitCorrection {
    /// Joints whose weights were changed.
    pub joints: usize,
    /// Largest excursion beyond the guarded limits before the correction (rad), 0 if none.
    pub max_excursion: f64,
    /// Largest excursion left after the correction (rad), on the RK4 grid.
    pub residual: f64,
    /// Largest absolute change of a weight.
    pub max_weight_change: f64,
}

impl Dmp {
    /// Changes the weights of every joint whose decoded path (on the RK4 grid) leaves
    /// `[lower + guard, upper - guard]`, by the smallest change that brings it back with the end
    /// state unchanged (module docs), at most `max_nodes` active grid nodes per joint. The start
    /// and goal must lie inside the guarded range. Returns what was done; the caller checks the
    /// decoded result (samples between grid nodes can differ by interpolation).
    pub fn keep_within_limits(
        &self,
        prim: &mut Primitive,
        lower: &[f64],
        upper: &[f64],
        guard: f64,
        max_nodes: usize,
    ) -> Result<LimitCorrection, Error> {
        self.check_primitive(prim)?;
        let nj = prim.n_joints();
        for (what, v) in [("lower", lower), ("upper", upper)] {
            if v.len() != nj {
                return Err(Error::LengthMismatch {
                    what,
                    expected: nj,
                    got: v.len(),
                });
            }
        }
        let resp = self.response_for(prim.duration)?;
        let (m, n) = (resp.m, resp.n);
        let mut out = LimitCorrection::default();
        let mut rows: Vec<f64> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        let mut active: Vec<usize> = Vec::new();
        for j in 0..nj {
            let (lo, hi) = (lower[j] + guard, upper[j] - guard);
            let (y0, g) = (prim.y_init[j], prim.goal[j]);
            if !(lo <= hi && (lo..=hi).contains(&y0) && (lo..=hi).contains(&g)) {
                continue;
            }
            let e0 = y0 - g;
            let kj = self.kappa(y0, g, prim.duration);
            let pos = |w: &[f64], k: usize| {
                let mut acc = g + e0 * resp.at(k, 0, m);
                for (a, wa) in w.iter().enumerate() {
                    acc += kj * wa * resp.at(k, 0, a);
                }
                acc
            };
            let worst = |w: &[f64], skip: &[usize]| {
                let mut best: Option<(usize, f64, f64)> = None;
                for k in 0..=n {
                    let y = pos(w, k);
                    let (ex, target) = if y > hi { (y - hi, hi) } else { (lo - y, lo) };
                    if ex > 0.0 && !skip.contains(&k) && best.is_none_or(|b| ex > b.1) {
                        best = Some((k, ex, target));
                    }
                }
                best
            };
            let Some((_, first, _)) = worst(prim.weights.joint(j), &[]) else {
                continue;
            };
            out.joints += 1;
            out.max_excursion = out.max_excursion.max(first);
            active.clear();
            let w0: Vec<f64> = prim.weights.joint(j).to_vec();
            let mut targets: Vec<f64> = Vec::new();
            while active.len() < max_nodes {
                let w = prim.weights.joint(j).to_vec();
                let Some((k, _, target)) = worst(&w, &active) else {
                    break;
                };
                active.push(k);
                targets.push(target);
                // C = [E (3 end rows); kappa R_A], b = [0; targets - y_A(w0)], solved for the change
                // from the original weights so that earlier active nodes stay on their targets.
                let nr = 3 + active.len();
                rows.clear();
                rhs.clear();
                for d in 0..3 {
                    rows.extend_from_slice(&resp.end_row(d)[..m]);
                    rhs.push(0.0);
                }
                for (&k, &t) in active.iter().zip(&targets) {
                    rows.extend((0..m).map(|a| kj * resp.at(k, 0, a)));
                    rhs.push(t - pos(&w0, k));
                }
                // (C C^T) z = b, dw = C^T z.
                let mut cct = vec![0.0; nr * nr];
                for r in 0..nr {
                    for c in 0..=r {
                        let v = dot(&rows[r * m..(r + 1) * m], &rows[c * m..(c + 1) * m]);
                        cct[r * nr + c] = v;
                        cct[c * nr + r] = v;
                    }
                }
                let tr = (0..nr).map(|r| cct[r * nr + r]).sum::<f64>() / nr as f64;
                for r in 0..nr {
                    cct[r * nr + r] += 1e-12 * tr;
                }
                let Some(chol) = DMatrix::from_row_slice(nr, nr, &cct).cholesky() else {
                    break;
                };
                let z = chol.solve(&DVector::from_column_slice(&rhs));
                let wj = prim.weights.joint_mut(j);
                for a in 0..m {
                    let dw: f64 = (0..nr).map(|r| rows[r * m + a] * z[r]).sum();
                    wj[a] = w0[a] + dw;
                }
            }
            let w = prim.weights.joint(j);
            for (a, b) in w.iter().zip(&w0) {
                out.max_weight_change = out.max_weight_change.max((a - b).abs());
            }
            let left = worst(w, &[]).map_or(0.0, |b| b.1);
            out.residual = out.residual.max(left);
        }
        Ok(out)
    }
}
