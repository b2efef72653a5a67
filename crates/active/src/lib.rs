//! # tomp-active
//!
//! Task-space pools and active sampling (section 3.3 of the paper): turn Cartesian boxes into pools
//! `U` of joint vectors through inverse kinematics with one fixed configuration, then choose the
//! most informative `s` of them before any optimizer time is spent on them.
//!
//! ## Selection (module [`select`](mod@select))
//!
//! With a Gaussian process prior `f ~ GP(0, k)` on joint space, the ARD RBF kernel of `tomp-sgpr`
//! (`k(q, q') = s_f^2 exp(-(q - q')^T W (q - q'))`, `W = diag(1/l_i^2)`, no factor 1/2) and noisy
//! observations `y = f + e`, `e ~ N(0, sigma_n^2)`, the paper maximises the mutual information between
//! the chosen and the remaining candidates,
//!
//! $$ A^* = \arg\max_{A \subseteq U,\ |A| = s} H(Q_A) - H(Q_{U \setminus A} \mid Q_A), \tag{10} $$
//!
//! greedily, one point at a time (Krause et al. 2008, Algorithm 1):
//!
//! $$ a^* = \arg\max_{a \in U \setminus A} H(q_a \mid Q_A) - H(q_a \mid Q_{\bar A}),
//!    \qquad \bar A = U \setminus (A \cup a), \tag{11b} $$
//!
//! which with Gaussian entropies `H = ½ ln(2 π e σ²)` becomes the variance ratio
//!
//! $$ a^* = \arg\max_a \frac{k(q_a, q_a) - k_A^T (K_A + \sigma_n^2 I)^{-1} k_A}
//!                          {k(q_a, q_a) - k_{\bar A}^T (K_{\bar A} + \sigma_n^2 I)^{-1} k_{\bar A}}. \tag{12} $$
//!
//! [`select_mi`] evaluates (12) for every candidate at once, without a factorisation per candidate:
//!
//! - **Numerator** (variance given the chosen set): an incremental Cholesky factor `G` (`|U| x t`) with
//!   `cov(f_i, f_j | Y_A) = k(q_i, q_j) - G_i · G_j`. Adding `a` appends the column
//!   `c = (k(·, q_a) - G G_a^T) / sqrt(σ²(a|A) + σ_n²)` and updates every variance by
//!   `σ²(i | A ∪ a) = σ²(i | A) - c_i²` (a rank-one update).
//! - **Denominator** (variance given all other unchosen candidates): with `R = U \ A` and the precision
//!   matrix `P = (K_RR + σ_n² I)^{-1}`, the variance of a noisy observation at `i` given `R \ i` is
//!   `1 / P_ii` — all denominators from one matrix. Choosing `a` removes it from `R`; the inverse of the
//!   remaining sub-matrix is the rank-one downdate `P - P_{:a} P_{a:} / P_aa`, kept as `P = P_0 - W W^T`
//!   with `W` (`|U| x t`) so that a pick costs one column `P_0 e_a - W W_a^T` and a diagonal update.
//!   The latent denominator of (12) is `1/P_ii - σ_n²`.
//!
//! Cost: one Cholesky inverse of `K + σ_n² I` (faer, `O(|U|^3)`), then `O(|U| t)` per pick, below the
//! `O(|U|^2)` asked for. [`select_mi_naive`] evaluates (12) literally (two nalgebra Cholesky
//! factorisations per candidate per pick) and is the reference the tests compare against.
//!
//! **Variance kind.** [`VarianceKind::Latent`] (default) is (12) as printed: noise only inside the
//! conditioning matrices. [`VarianceKind::Observed`] adds `σ_n²` to both terms (the entropies of noisy
//! observations, as in Krause et al.); then `F(A) = I(Y_A; Y_{U \ A})` and the greedy gains telescope:
//! `Σ_t ½ ln(score_t) = F(A)` (tested).
//!
//! **Lazy evaluation is not used**, on purpose. It is exact only when the gains are diminishing
//! (submodular objective): that holds for the observed variant (`F` is a sum of Gaussian log-determinants,
//! Krause et al. 2008), not for the latent ratio of (12), where a lazy bound could skip the true argmax.
//! And it would not pay: the fast form already updates every numerator and denominator in `O(|U| t)` per
//! pick, so scoring all candidates costs `O(|U|)` on top — laziness could only save that term, while the
//! one-off precision matrix dominates (criterion medians at |U| = 1225, s = 70 on the 4.2 pool: greedy
//! entropy, which shares the numerator updates but needs no precision matrix, 5.5 ms; MI 288 ms).
//!
//! **Ties and repeats.** Candidates whose score is within `tie_tolerance · best` of the best count as tied
//! and the lowest pool index wins, so symmetric grids give the same sequence in the fast and the naive form.
//! `σ_n² > 0` is required: it is the jitter that keeps `K + σ_n² I` invertible and all scores finite when
//! candidates repeat (tested with every point three times). Variances are floored at
//! `1e-3 σ_n² / |U|`, below any exact posterior variance, only to absorb rounding.
//!
//! **Baselines.** [`select_entropy`]: largest posterior variance given the chosen set (the numerator
//! alone). [`select_random`]: uniform without replacement, ChaCha8 seeded. Every method reports the
//! posterior variance of each pick given the earlier ones.
//!
//! **Boundary shares** (tests/select.rs, 15 x 15 grid on the unit square, 24.9% of its points on the
//! boundary, `l = 0.25`, `σ_n² = 1e-4`): share of chosen points on the boundary
//!
//! | variance | s | MI | entropy | random |
//! | --- | --- | --- | --- | --- |
//! | latent (eq. 12) | 25 | 28.0% | 60.0% | 40.0% |
//! | latent (eq. 12) | 40 | 30.0% | 50.0% | 22.5% |
//! | observed | 25 | 48.0% | 60.0% | 40.0% |
//! | observed | 40 | 40.0% | 50.0% | 22.5% |
//!
//! On the paper pools (tomp-pipeline tests/pools.rs, `l = 0.5` rad on every joint): share of chosen poses on the faces
//! of the box grid, 4.1 pool (64, 87.5% on faces), s = 31: MI 87.1%, entropy 90.3%, random 90.3%;
//! 4.2 pool (1225, 69.4% on faces), s = 70: MI 62.9%, entropy 92.9%, random 74.3%.
//!
//! ## Pools (modules [`region`], [`ik_choice`], [`task`], [`pools`])
//!
//! A [`PoolTask`] (what a scenario file of `tomp-pipeline` converts into) lists regions
//! ([`RegionSpec`]): axis-aligned boxes (centre or corner, edge lengths, grid points per axis, faces
//! included) with a set of tool orientations (a base orientation, optionally tilted about the base X
//! and Y axes, `R = R_y(b) R_x(a) R_0`). Every pose goes through the inverse kinematics the task names
//! ([`IkSolver`]: analytic OPW or UR of `tomp-dynamics` with one fixed
//! [`ik::Configuration`](tomp_dynamics::ik::Configuration), assumption 3 of the paper, or damped least
//! squares continued from a seed for any chain, with held joints as the redundancy parameter;
//! [`PoseSolver`]). Unreachable poses and poses whose solution violates a joint limit are left
//! out and recorded ([`Rejection`], naming the joints). Solutions are made continuous over a pool (the
//! `2π`-equivalent within limits nearest to the solution at the box centre), so a wide axis 6 never
//! jumps by a turn. [`PoolFile`] / [`ChosenFile`] are the `pools.json` / `chosen.json` records;
//! `chosen.json` carries the kernel, noise, variance kind and tie tolerance, so the selection can be
//! recomputed from it.
//!
//! ## Found from the robot (module [`detect`])
//!
//! [`detect_ik`] names the solver that fits a chain (OPW, else UR, else numeric, with the reason each
//! analytic one does not fit); [`find_seed`] finds the numeric solver's seed when a scenario leaves it
//! out: damped least squares to the first box's centre from 24 starting points, keeping the solution
//! with the largest share of each joint's half range to its limits and the best-conditioned Jacobian.
//!
//! ## Example
//!
//! ```
//! use tomp_active::{SelectionSettings, select_entropy, select_mi, select_mi_naive};
//! use tomp_sgpr::ArdRbf;
//!
//! // A 6 x 6 grid on the unit square.
//! let pts: Vec<[f64; 2]> = (0..36).map(|i| [(i / 6) as f64 / 5.0, (i % 6) as f64 / 5.0]).collect();
//! let mut settings = SelectionSettings::new(ArdRbf::new(vec![0.3, 0.3], 1.0));
//! settings.noise_variance = 1e-4;
//! let mi = select_mi(&pts, &settings, 8)?;
//! // The fast form picks exactly what a literal evaluation of eq. (12) picks.
//! assert_eq!(mi.indices, select_mi_naive(&pts, &settings, 8)?.indices);
//! // Entropy starts in a corner (all prior variances tie, lowest index wins); MI starts inside.
//! let et = select_entropy(&pts, &settings, 8)?;
//! assert_eq!(et.indices[0], 0);
//! let interior = |i: usize| (1..5).contains(&(i / 6)) && (1..5).contains(&(i % 6));
//! assert!(interior(mi.indices[0]));
//! # Ok::<(), tomp_active::ActiveError>(())
//! ```
//!
//! No cargo features.
#![deny(missing_docs)]

pub mod detect;
pub mod error;
pub mod ik_choice;
pub mod pools;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
pub mod region;
pub mod select;
pub mod task;

pub use detect::{IkDetection, SeedChoice, detect_ik, find_seed};
pub use error::ActiveError;
pub use ik_choice::{ConfigSpec, ElbowSpec, IkSolver, NumericSpec, ShoulderSpec, WristSpec};
pub use pools::{
    ChosenFile, ChosenRegion, JointVector, KernelRecord, PoolFile, PoseOutcome, PoseRecord,
    PoseSolver, RegionPool, RejectReason, Rejection, RobotRecord, build_pools, build_pools_as,
    build_region_pool, select_pools,
};
pub use region::{Combine, GridPose, OrientationSpec, RegionSpec};
pub use select::{
    Method, Selection, SelectionSettings, VarianceKind, select, select_entropy, select_mi,
    select_mi_naive, select_random,
};
pub use task::{PoolTask, SelectionConfig};
