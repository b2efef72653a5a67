//! The scan's first look at the grid: blocks of nodes with none outside the bounds are passed
//! over, four values per AVX2 comparison.

use tomp_simd::cpu_dispatch;

/// Nodes per block of [`NodeScreen::clean`].
const SCREEN_NODES: usize = 8;

/// The scan's first look at a block of grid nodes: whether every position `grid[2k] + g` is
/// within `[lo, hi]` and every speed `|grid[2k+1] inv_t|` at most `vd` (the comparisons of the
/// node-by-node scan, exactly: a block it calls clean has no node the scan would consider).
/// Positions not checked get infinite bounds, speeds not checked an infinite `vd`.
pub(crate) struct NodeScreen {
    /// Per lane of an interleaved `[y, v, y, v]` load: what is added (positions) ...
    add: [f64; 4],
    /// ... what is multiplied (speeds) ...
    mul: [f64; 4],
    /// ... and the bounds: `lo <= x + add <= hi` and `|x mul| <= vd`.
    lo: [f64; 4],
    hi: [f64; 4],
    vd: [f64; 4],
}

impl NodeScreen {
    pub(crate) fn new(
        g: f64,
        lo: f64,
        hi: f64,
        inv_t: f64,
        position: bool,
        vd: Option<f64>,
    ) -> Self {
        let inf = f64::INFINITY;
        let (lo, hi) = if position { (lo, hi) } else { (-inf, inf) };
        let vd = vd.unwrap_or(inf);
        NodeScreen {
            add: [g, 0.0, g, 0.0],
            mul: [1.0, inv_t, 1.0, inv_t],
            lo: [lo, -inf, lo, -inf],
            hi: [hi, inf, hi, inf],
            vd: [inf, vd, inf, vd],
        }
    }

    /// Calls `f` with each node range (a block of [`SCREEN_NODES`] of the nodes `0..=n` of `grid`)
    /// that has a node out, in order; the others need no node-by-node look.
    #[inline(always)]
    pub(crate) fn for_each_out(
        &self,
        grid: &[f64],
        n: usize,
        mut f: impl FnMut(std::ops::Range<usize>),
    ) {
        let range = |b: usize| b * SCREEN_NODES..((b + 1) * SCREEN_NODES).min(n + 1);
        match self.out_blocks(&grid[..2 * (n + 1)]) {
            Some(mut bits) => {
                while bits != 0 {
                    f(range(bits.trailing_zeros() as usize));
                    bits &= bits - 1;
                }
            }
            None => {
                for b in 0..=n / SCREEN_NODES {
                    let r = range(b);
                    if !self.clean(&grid[2 * r.start..2 * r.end]) {
                        f(r);
                    }
                }
            }
        }
    }

    /// For a grid of at most 64 blocks of [`SCREEN_NODES`] nodes: bit `b` set when block `b` has
    /// a node out ([`NodeScreen::clean`] of every block in one call); `None` for a longer grid.
    fn out_blocks(&self, grid: &[f64]) -> Option<u64> {
        let per = 2 * SCREEN_NODES;
        let blocks = grid.len().div_ceil(per);
        if blocks > 64 {
            return None;
        }
        let full = grid.len() / per;
        let mut bits = self.whole_blocks(&grid[..full * per]);
        if full < blocks {
            bits |= u64::from(!self.clean(&grid[full * per..])) << full;
        }
        Some(bits)
    }

    /// [`NodeScreen::out_blocks`] of whole blocks.
    fn whole_blocks(&self, grid: &[f64]) -> u64 {
        cpu_dispatch!(["avx2"] => self.out_blocks_avx2(grid), {
            let mut bits = 0u64;
            for (b, block) in grid.chunks_exact(2 * SCREEN_NODES).enumerate() {
                bits |= u64::from(!self.clean(block)) << b;
            }
            bits
        })
    }

    /// [`NodeScreen::whole_blocks`] with AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn out_blocks_avx2(&self, grid: &[f64]) -> u64 {
        let mut bits = 0u64;
        for (b, block) in grid.chunks_exact(2 * SCREEN_NODES).enumerate() {
            // SAFETY: the same CPU feature; a block is a multiple of four long.
            bits |= u64::from(!unsafe { self.clean_avx2(block) }) << b;
        }
        bits
    }

    /// Whether no node of `block` (interleaved position and velocity, an even length) is out.
    fn clean(&self, block: &[f64]) -> bool {
        cpu_dispatch!(
            ["avx2"] if block.len().is_multiple_of(4) => self.clean_avx2(block),
            block.chunks_exact(2).all(|node| {
                let (y, v) = (node[0] + self.add[0], node[1] * self.mul[1]);
                let out = y > self.hi[0] || y < self.lo[0] || v.abs() > self.vd[1];
                !out
            })
        )
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn clean_avx2(&self, block: &[f64]) -> bool {
        use std::arch::x86_64::*;
        // SAFETY: the arrays hold four values; `block` a multiple of four (checked by the caller).
        unsafe {
            let ld = |a: &[f64; 4]| _mm256_loadu_pd(a.as_ptr());
            let (add, mul, lo, hi, vd) = (
                ld(&self.add),
                ld(&self.mul),
                ld(&self.lo),
                ld(&self.hi),
                ld(&self.vd),
            );
            let sign = _mm256_set1_pd(-0.0);
            let mut bad = _mm256_setzero_pd();
            for c in block.chunks_exact(4) {
                let x = _mm256_loadu_pd(c.as_ptr());
                let y = _mm256_add_pd(x, add);
                let v = _mm256_andnot_pd(sign, _mm256_mul_pd(x, mul));
                let out = _mm256_or_pd(
                    _mm256_or_pd(
                        _mm256_cmp_pd::<_CMP_GT_OQ>(y, hi),
                        _mm256_cmp_pd::<_CMP_LT_OQ>(y, lo),
                    ),
                    _mm256_cmp_pd::<_CMP_GT_OQ>(v, vd),
                );
                bad = _mm256_or_pd(bad, out);
            }
            _mm256_movemask_pd(bad) == 0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block screen of the scan calls a block clean exactly when the node-by-node tests
    /// find nothing: random blocks around the bounds, values on them, NaN and infinities, with
    /// and without the position and the speed checks (AVX2 and portable paths).
    #[test]
    fn the_node_screen_agrees_with_the_node_by_node_test() {
        let (g, lo, hi, inv_t, vd) = (0.3, -1.0, 1.2, 1.0 / 0.7, 2.0);
        let mut seed = 12345u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let special = [
            hi - g,
            lo - g,
            vd / inv_t,
            -vd / inv_t,
            f64::NAN,
            f64::INFINITY,
        ];
        let mut seen = [0usize; 2];
        for trial in 0..20_000 {
            let nodes = 1 + trial % 29;
            let block: Vec<f64> = (0..2 * nodes)
                .map(|i| {
                    let r = next();
                    if r < 0.02 {
                        special[i % special.len()]
                    } else if i % 2 == 0 {
                        -1.3 + 0.98 * (r * 2.6)
                    } else {
                        (r - 0.5) * 2.9
                    }
                })
                .collect();
            for (position, speed) in [(true, true), (true, false), (false, true), (false, false)] {
                let sc = NodeScreen::new(g, lo, hi, inv_t, position, speed.then_some(vd));
                let expected = block.chunks_exact(2).all(|n| {
                    let y = n[0] + g;
                    let v = n[1] * inv_t;
                    !(position && (y > hi || y < lo)) && !(speed && v.abs() > vd)
                });
                assert_eq!(sc.clean(&block), expected, "{block:?} {position} {speed}");
                // The same verdicts from the whole-grid screen, block by block.
                let bits = block
                    .chunks(2 * SCREEN_NODES)
                    .enumerate()
                    .map(|(b, c)| {
                        let bad = c.chunks_exact(2).any(|n| {
                            let (y, v) = (n[0] + g, n[1] * inv_t);
                            (position && (y > hi || y < lo)) || (speed && v.abs() > vd)
                        });
                        u64::from(bad) << b
                    })
                    .sum::<u64>();
                assert_eq!(sc.out_blocks(&block), Some(bits), "{block:?}");
                seen[usize::from(expected)] += 1;
            }
        }
        assert!(seen[0] > 1000 && seen[1] > 1000, "{seen:?}");
    }
}
