//! Fixed tuning that more than one stage needs: the local slow-down's passes and clusters (they
//! size the scratch's warp buffers too) and the nodes a weight correction may pin (they size its
//! workspace). Tuning that only one stage uses lives with that stage.

/// Passes of the local slow-down before the uniform scaling takes over.
pub(crate) const SLOWDOWN_PASSES: usize = 3;

/// Clusters one pass may add (more: the violation is spread out; the uniform scaling is the
/// better tool).
pub(crate) const MAX_CLUSTERS: usize = 8;

/// Segments a plan's local slow-down may hold (passes times clusters per pass, plus one per pass).
pub(crate) const WARP_CAPACITY: usize = SLOWDOWN_PASSES * (MAX_CLUSTERS + 1);

/// Share of its own excess a slow-down adds as a margin ([`with_margin`]).
pub(crate) const MARGIN_SHARE: f64 = 1.0;

/// A slow-down factor `need > 1` that puts a peak exactly on its limit, raised by a margin for
/// what the re-decode moves (the samples shift, the warp's ramps add an acceleration): the
/// excess `need - 1` times [`MARGIN_SHARE`], at most `guard` (relative). A fixed margin would be
/// a cliff: a plan a hair over its limit would be slowed by the whole margin, one a hair under
/// not at all; this one grows from zero with the excess, so the factor, and the duration, are
/// continuous in the plan. Factors `<= 1` are returned as they are.
pub(crate) fn with_margin(need: f64, guard: f64) -> f64 {
    if need <= 1.0 {
        return need;
    }
    need + (MARGIN_SHARE * (need - 1.0)).min(guard * need)
}

/// Active grid nodes per joint the path and speed correction may pin (a speed plateau needs a
/// few dozen; a position excursion a handful).
pub(crate) const CORRECTION_NODES: usize = 24;
