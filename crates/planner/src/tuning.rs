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

/// Active grid nodes per joint the path and speed correction may pin (a speed plateau needs a
/// few dozen; a position excursion a handful).
pub(crate) const CORRECTION_NODES: usize = 24;
