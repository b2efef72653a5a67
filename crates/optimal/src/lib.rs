//! Time-optimal, torque-limited motion to rest for serial robot arms, from rest (the ground truth
//! of eq. (1) of the paper) or from any start state, by sequential quadratic programming on a
//! structured (banded) interior-point QP solver, with Clarabel as the selectable reference backend.
//!
//! # Problem
//!
//! Given the start state `(q_s, \dot q_s, \ddot q_s)` (at rest, `\dot q_s = \ddot q_s = 0`, for
//! [`Workspace::solve`]; any state within the limits for [`Workspace::solve_state`]), the goal
//! `q_g` and the robot (with its payload), find the shortest duration `T` and a trajectory with
//!
//! ```math
//! \min_{T,\,q(\cdot)} T \quad\text{s.t.}\quad
//! q(0)=q_s,\; \dot q(0)=\dot q_s,\; \ddot q(0)=\ddot q_s,\quad
//! q(T)=q_g,\; \dot q(T)=\ddot q(T)=0,\\
//! q_{\min}\le q(t)\le q_{\max},\quad |\dot q_j(t)|\le v_{\max,j},\quad |\dddot q_j(t)|\le J_{\max,j},\\
//! |\tau_j(t)| \le s\,\tau_{\max,j},\qquad
//! \tau = M(q)\ddot q + C(q,\dot q)\dot q + g(q) + \tau_{\text{fric}}(\dot q)
//! ```
//!
//! which is, from rest, eq. (1) of the paper with the torque written through inverse dynamics (RNEA), plus
//! a jerk bound `J_max` (a design parameter, see below) and the backoff factor `s` (`torque_scale`).
//!
//! # Transcription
//!
//! Time is normalised, `t = T s` with `s ∈ [0, 1]`, on `N` uniform intervals of `σ = 1/N`
//! (default `N = 32`). The decision variables are the time variable `u = (T_ref / T)²` and, at
//! each knot `k = 0..N`, the normalised position offset, velocity and acceleration
//! `δq'_k = q_k - q_s`, `v'_k = T \dot q_k`, `a'_k = T^2 \ddot q_k`; the jerk is constant on each
//! interval. Exact integration of piecewise-constant jerk is *linear* in these variables:
//!
//! ```math
//! v'_{k+1} = v'_k + \tfrac{\sigma}{2}(a'_k + a'_{k+1}),\qquad
//! \delta q'_{k+1} = \delta q'_k + \sigma v'_k + \sigma^2\left(\tfrac{a'_k}{3} + \tfrac{a'_{k+1}}{6}\right)
//! ```
//!
//! and so are the boundary conditions and the position limits. The velocity limit
//! `|v'_{k,j}| ≤ v_{max,j} T_ref u^{-1/2}` and the jerk limit
//! `|a'_{k+1,j} - a'_{k,j}| ≤ σ J_{max,j} T_ref^3 u^{-3/2}` have convex right-hand sides; each QP
//! replaces them by their tangents at the current `u_0`, which lie below them, so the linearised
//! constraints are conservative. With piecewise-constant jerk the velocity is quadratic on each
//! interval and peaks between the knots where the acceleration changes sign, by up to
//! `J h² / 8` above the knot values; so each interval also bounds the velocity at its midpoint,
//! `v'_k + σ (3 a'_k + a'_{k+1}) / 8`, which leaves a quarter of that: without it a motion that
//! rides its velocity limit failed the sampled check and cycled through its refinements. Torques are evaluated at the interior knots with
//! `\dot q = v' \sqrt{u} / T_ref` and `\ddot q = a' u / T_ref^2`: the dominant term `M(q) a' u` is
//! bilinear in `(a', u)` instead of `∝ 1/T²`, so the linear model of the torque is exact along
//! pure time scaling. They are linearised with the analytic RNEA derivatives:
//!
//! ```math
//! \frac{\partial\tau}{\partial u} = \frac{\partial\tau}{\partial\dot q}\,\frac{v'}{2\sqrt u\,T_{ref}}
//!   + \frac{\partial\tau}{\partial\ddot q}\,\frac{a'}{T_{ref}^2},\qquad
//! \frac{\partial\tau}{\partial v'} = \frac{\partial\tau}{\partial\dot q}\,\frac{\sqrt u}{T_{ref}},\qquad
//! \frac{\partial\tau}{\partial a'} = \frac{\partial\tau}{\partial\ddot q}\,\frac{u}{T_{ref}^2}.
//! ```
//!
//! Why this class: continuous acceleration with bounded jerk is what DMP³ can encode, and a
//! single global `T` with uniform steps keeps every kinematic constraint linear (the authors
//! used 20 intervals with per-interval steps and acceleration as the control, which makes all of
//! them nonlinear and the acceleration discontinuous).
//!
//! # Moving start
//!
//! A start in motion fixes `v'_0 = T \dot q_s = T_{ref} \dot q_s u^{-1/2}` and
//! `a'_0 = T^2 \ddot q_s = T_{ref}^2 \ddot q_s u^{-1}`: the start rows become nonlinear in `u`.
//! Each QP replaces them by their tangents at `u_0`, like the velocity and jerk rows, and the
//! merit's violation measures them exactly. In the structured QP the end conditions keep their
//! form with the start's terms added to the two moments of the interior accelerations,
//!
//! ```math
//! s_0' = \sum_m a'_m + \frac{v'_0}{\sigma} + \frac{a'_0}{2},\qquad
//! s_1' = \sum_m (N-m)\,a'_m + \frac{N v'_0}{\sigma} + a'_0\left(\tfrac13 + \tfrac{N-1}{2}\right),
//! ```
//!
//! (`s_0' = 0`, `σ² s_1' = Δq`), and the particular solution integrates from `(0, v'_0, a'_0)`.
//! Since `v'_0, a'_0` follow `u` along the tangents, the particular solution is affine in `u`:
//! `z = (z_p(u_0) - ζ u_0) + ζ u + Z θ`, with `ζ` the particular solution's response to the
//! tangents' slopes (dense over the knots of each joint): `u`'s column of the basis is no
//! longer a unit vector, and each row's `u` coefficient gathers `G ζ`. The basis `Z` of the
//! interior accelerations and the band structure are unchanged; the equality multipliers' knot
//! recursion is too (the start rows' `u` entries only enter the stationarity of `u`, which the
//! recursion does not use). The robust guess adds to the straight line the least-norm-jerk
//! responses to the start velocity and acceleration (no net displacement, ending at rest),
//! `Δq·p + T \dot q_s h_v + T^2 \ddot q_s h_a`, re-formed for each duration of the stretching
//! loop; the sampled check evaluates the start on its side in motion. The line search puts each
//! trial point back on the start rows by adding those responses to the tangents' error in
//! `v'_0` and `a'_0` (a second-order correction that keeps every other equality row): without
//! it the rows' curvature (`a'_0 ∝ 1/u`) cut the steps in `T` to a few per cent, and random
//! moving starts took 17 SQP iterations (median, Panda and UR5e) instead of the 9-10 of the same
//! queries from rest, which they take with it. The start state fixes the first interval's first
//! knot, so a torque excess on that interval tightens its other knot by the cube of the excess. Refused before any
//! iteration, each naming the joint ([`OptimalError`]): a start velocity over its limit; a joint
//! still accelerating outward whose velocity, braking at the jerk bound, peaks at
//! `\dot q_s + \mathrm{sign}(\ddot q_s)\,\ddot q_s^2 / (2J)` over the limit; a start outside the
//! position limits; and a joint that cannot stop before its position limit braking at the jerk
//! bound with unbounded acceleration. A start whose own torque exceeds the limits is
//! `Infeasible`. A start at rest takes the rest-to-rest path and QP pattern unchanged, bit for
//! bit (`tests/rest_digest.rs`).
//!
//! # Objective, SQP and globalisation
//!
//! ```math
//! f(z) = \frac{T}{T_{ref}} + \frac{w}{\sigma\,T_{ref}^6}\sum_{k,j}\frac{(a'_{k+1,j}-a'_{k,j})^2}{J_{max,j}^2},
//! \qquad \frac{T}{T_{ref}} = u^{-1/2}
//! ```
//!
//! `T_ref` is the initial duration. The jerk regulariser is `w Σ_j ∫ (jerk_j / J_max,j)² ds` at
//! the reference duration (`jerk_penalty`, default `w = 1e-6`): it makes the motion of the joints
//! that are not time-critical unique, and being in units of the jerk bound its share of the
//! objective is at most `w` per joint, so it cannot buy smoothness with duration. (Scaled by the
//! motion's size instead, as `w / q_s²`, it was worth about 0.6 of `T / T_ref` on a 1.5 rad
//! velocity-bound move and cost 3-4 % of its duration.) Each SQP
//! iteration solves the convex QP `min f̂(z) + ρ/2 ‖W(z - z_0)‖²` (`f̂`: `f` with `u^{-1/2}` replaced
//! by its second-order model) subject to the linear(ised) constraints and a trust region
//! `T ∈ [T_0 (1-δ), 2 T_0]` (the QP solvers are described in the next section). The QPs are
//! solved loosely
//! (interior-point tolerances 1e-4, no iterative refinement, no equilibration: the rows are
//! already scaled) until a step is rejected or the relative change of `u` drops below 1e-4, and
//! accurately (1e-7, iterative refinement) from then on; a step rejected after a loose QP is
//! first re-solved accurately. Steps are accepted by backtracking
//! on the exact ℓ1 merit `f + μ Σ_i viol_i(z)` (rows scaled to fractions of their limits, `μ`
//! above every QP multiplier) or, filter-style, when `f` decreases and the violation stays below
//! `max(V/2, 0.1)`; `ρ` and `δ` adapt to the accepted step length. Convergence: relative change of
//! `u` below `tol_step` and largest scaled knot violation below `tol_feasibility`. Reported:
//! iterations, the largest knot violation and the stationarity residual `‖ρ W² d‖_∞` of the
//! last QP (the only term by which the QP's KKT conditions differ from the NLP's).
//!
//! # QP solvers
//!
//! [`QpSolver::Structured`] (default) eliminates the equality constraints (exact integration
//! and the rest conditions) with a local null-space basis. Per joint, with `a'_0 = a'_N = 0` the
//! end conditions are two moments of the interior accelerations,
//! `Σ_m a'_m = 0` and `σ² Σ_m (N-m) a'_m = Δq`, so the second differences span their null space:
//! a coefficient `θ_p` (`p = 2..N-2`) moves only the knots `p-1, p, p+1`, by
//!
//! ```math
//! \delta q' = \sigma^2\left(\tfrac16, \tfrac23, \tfrac16\right)\theta_p,\qquad
//! v' = \sigma\left(\tfrac12, 0, -\tfrac12\right)\theta_p,\qquad
//! a' = (1, -2, 1)\,\theta_p
//! ```
//!
//! (a uniform cubic B-spline). Every feasible point is `z = z_p + Z θ` with a particular
//! solution `z_p` (the current accelerations with the two moments corrected, integrated
//! exactly), and the QP in `(θ, u)` has only inequality rows. With `θ` ordered knot-major, a
//! torque row (all joints at one knot) spans 3 knots and a jerk row 4 knots of one joint, so the
//! interior-point normal matrix `Zᵀ(P + Gᵀ Z_d S⁻¹ G)Z` is banded with half-bandwidth `3 n`
//! (`n (N-3) = 174` unknowns for 6 joints and `N = 32`, bandwidth 18) plus the global `u` as a
//! dense border, eliminated by a scalar Schur complement. A Mehrotra predictor-corrector method
//! factors it by a band Cholesky (about 30 k multiply-adds per factorisation), and both sides of
//! a two-sided row share one rank-one term. Every QP starts at the current iterate (`θ = 0`);
//! after the first of an attempt with the previous QP's multipliers (slacks and multipliers
//! raised to at least 1e-4), the first with slacks at least 1 and multipliers 0.1: 4.5 instead
//! of 11.9 interior-point iterations per QP (least-squares cold start), measured. The equality
//! multipliers, which the merit penalty `μ` uses, are recovered from the stationarity conditions
//! by a recursion over the knots. A unit test solves every QP of several SQP runs with both
//! solvers and compares solutions, objectives and multipliers.
//!
//! [`QpSolver::Clarabel`] solves the same QP (595 variables, 2306 rows) with Clarabel 0.11 and a
//! fixed sparsity pattern (the solver object and its symbolic factorisation are reused through
//! `update_data`; no presolve, no equilibration).
//!
//! # Initial guess, warm start and retry policy
//!
//! The robust guess is the discrete minimum-jerk straight line in joint space (least-norm jerk
//! sequence on the grid), time-scaled from the kinematic bound (velocity and jerk) by factors of
//! 1.15 until every knot torque is below 95 % of its limit. [`Workspace::solve_from`] starts from
//! any trajectory instead (resampled at this solver's knots). Retry policy: if an attempt ends
//! neither `Solved` nor `Infeasible`, up to `retries` (default 2) further attempts start from the
//! robust guess stretched by `1.5^i` with a `10^i` times larger proximal weight. `Infeasible` is
//! returned without iterating when the robot cannot hold itself (and the payload) at the start
//! or the goal, or when no duration up to 1e7 times the kinematic bound makes the straight line
//! feasible.
//!
//! # One physics for every verdict: exact friction
//!
//! The physics is [`RobotDynamics::inverse_dynamics`]: for [`ModelDynamics`] the rigid body with
//! the model's armature, the requested payload and viscous plus Coulomb friction with the exact
//! sign, `b q̇ + c sign(q̇)`, `sign(0) = 0` (a model in `Friction::Smooth` mode is switched to
//! `Exact`). Every verdict (`Solved`, the sampled check, [`Check::peak_torque_utilization`],
//! [`Trajectory::sample`]'s torques) uses it. The Coulomb term jumps by `2c` where a joint
//! reverses, so the SQP does not linearise it directly: each knot torque row bounds `sign(q̇)` by
//! C¹ smoothsteps `U(q̇) ≥ sign(q̇) ≥ L(q̇)` that equal it for `|q̇| ≥ ε`
//! ([`Settings::friction_window`], default 0.2 rad/s):
//!
//! ```math
//! \tau - c\,\mathrm{sign}(\dot q) + c\,U(\dot q) \le s\,\tau_{\max},\qquad
//! \tau - c\,\mathrm{sign}(\dot q) + c\,L(\dot q) \ge -s\,\tau_{\max},\qquad
//! U(\dot q) = \begin{cases} 1 & \dot q \ge 0\\ 2S(1 + \dot q/\varepsilon) - 1 & -\varepsilon < \dot q < 0 \\ -1 & \dot q \le -\varepsilon\end{cases},
//! \quad L(\dot q) = -U(-\dot q),
//! ```
//!
//! `S(x) = 3x² − 2x³`. Outside the window both rows see the exact torque; inside it they keep
//! room for either sign. The two rows of a joint share the exact gradient of the side the centre
//! torque leans to (the structured QP pairs them). Smaller windows let a few SQP runs cycle (the
//! bound's curvature grows as `1/ε²`); 0.2 rad/s costs nothing measurable in duration (40
//! queries: mean within 0.02 % of the former tanh-smoothed solver, which checked itself with
//! tanh friction and so returned motions up to 1.5 % over the exact limit, see
//! `tests/exact_friction.rs`).
//!
//! # Constraints along the whole motion
//!
//! After convergence the trajectory is checked at `check_dt` (1 kHz, [`Check::rate_hz`]) with
//! the exact friction, plus the knots, the interval midpoints, the velocity extrema and both
//! one-sided limits of every velocity reversal (where the Coulomb term jumps; at the start only
//! the side after it, in the start state's direction of motion, and at the goal the side before
//! it). If a torque or velocity utilisation exceeds
//! `check_tolerance` (1.001) or a position limit is crossed on an interval, the limits of that
//! interval's two knots are tightened by the measured excess (torque: below what the knot
//! carries now, so that an inactive knot row moves the interior peak too) and the SQP continues
//! (at most `max_refinements` times). The check also runs once before convergence, when the
//! relative change of `u` first drops below 1e-3, so that the first tightening overlaps with the
//! last iterations. Only a trajectory that passes the check after convergence is `Solved`; its
//! [`Check`] reports the friction model ([`FrictionModel`]) and the check rate.
//!
//! # Cycling safeguards
//!
//! An SQP without second-order constraint information can settle into 2-, 4- or 8-cycles of
//! accepted steps (filter and Armijo acceptances alternating). Three rules raise the proximal
//! weight `ρ` (by 4) instead of relaxing it: a settled full step (`|Δu|/u < 1e-3`) whose
//! violation does not halve although the QP promised a feasible point; two settled steps of `u`
//! that each reverse the previous one; and 15 accepted steps without a new best merit. Measured
//! on 1,000 random queries (BENCHMARKS.md): 100 % `Solved`, 99.8 % on the first attempt.
//!
//! # Quality and cost (measured; BENCHMARKS.md, "Optimal planner")
//!
//! - Kinematic cross-check: a prismatic mass without gravity matches Ruckig's duration within
//!   0.9 % (uniform grid, `N = 32`), several decoupled axes Ruckig's synchronised duration.
//! - Against IPOPT on the same problem with the same exact-physics rule and a 1 kHz check of its
//!   own result (`tools/ipopt_reference.py`, dynamics written independently in CasADi, `N = 96`,
//!   no regulariser): on 24 random Panda workspace motions the accurate preset
//!   ([`Settings::fine`], `N = 80`) is 0.12 % longer on average (0.36 % at most; UR5e 0.08 %,
//!   IRB 1100 0.05 %), the fast default
//!   (`N = 32`) 3.1 % (4.4 %): on long motions that ride the velocity limits the uniform grid
//!   cannot place the short jerk-limited ramps into the plateau. One joint alone at its velocity
//!   limit: within 0.1 % of the closed form on every fixture robot (`tests/closed_form.rs`).
//!   BENCHMARKS.md has every robot and the commands.
//! - Moving starts: on a start on the velocity plateau toward the goal within 0.02 % of the closed
//!   form `T = d / v_max + sqrt(v_max / J)` on every fixture robot, and within 0.5 % of Ruckig from
//!   moving starts of a prismatic axis (`tests/moving_start.rs`). Against IPOPT
//!   (`tools/ipopt_reference.py` with the start velocities and accelerations of the
//!   `moving_start` example's queries): 7 UR5e (3 with 5 kg) and 7 Panda (3 with 3 kg) random
//!   moving starts, the accurate preset 0.04 … 0.45 % longer, and on one UR5e query 0.4 % shorter
//!   (its trajectory passes the reference's own exact-friction 1 kHz check, peak 1.0006: IPOPT
//!   stopped in a longer local optimum). Cost as from rest: 90 random moving starts on the three
//!   fixture robots with the default settings, median 9, 10 and 18 SQP iterations (the same
//!   queries from rest: 9, 10, 18), all `Solved`.
//! - Cost: 1,000 random IRB 1100 queries (box to box and workspace-wide, 0-4 kg) with the
//!   default settings: median 16 ms thread CPU per solve, p99 44 ms, 14 SQP iterations median.
//! - Structured QP against Clarabel: 7.5x fewer instructions, durations within −0.006 … +0.012 %
//!   of each other (`examples/sweep.rs`).
//! - Jerk limit: on 20 IRB 1100 box-to-box queries the default 5000 rad/s³ costs 1.5 % of
//!   duration against an unbounded jerk (2500 rad/s³: 5.8 %; 10 000 rad/s³ and above: no
//!   measurable cost at `N = 32`, whose 9 ms steps already bound the jerk). The DMP³ measurements found that
//!   5000 rad/s³ brings the DMP³ acceleration miss from 24-65 % down to 7 %, so 5000 is the default.
//!
//! # Example
//!
//! A 1-DoF prismatic mass without gravity is a kinematic problem:
//!
//! ```
//! use tomp_optimal::{PrismaticAxes, Settings, Status, Workspace};
//! let mut axis = PrismaticAxes::uniform(1, 2.0, 1.0, 10.0); // 2 kg, 1 m/s, 10 N -> 5 m/s²
//! let settings = Settings { jerk_limit: 50.0, ..Settings::default() };
//! let mut ws = Workspace::new(1, &settings);
//! let sol = ws.solve(&mut axis, &[0.0], &[1.0], &settings).unwrap();
//! assert_eq!(sol.status, Status::Solved);
//! assert!(sol.trajectory.duration > 1.0 && sol.trajectory.duration < 1.6);
//! ```
//!
//! # Features
//!
//! None.
#![deny(missing_docs)]

mod bandqp;
mod batch;
mod dynamics;
mod error;
mod model;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
mod reduced;
mod settings;
mod solver;
mod sparse;
mod start;
mod trajectory;

pub use batch::{Query, solve_batch};
pub use dynamics::{FrictionModel, PlanarTwoLink, PrismaticAxes, RobotDynamics};
pub use error::OptimalError;
pub use model::ModelDynamics;

pub use settings::{DEFAULT_JERK_LIMIT, Preset, QpSolver, Settings};
pub use solver::{Check, Solution, Status, Workspace};
pub use start::StartState;
pub use tomp_traj::SampledTrajectory;
pub use trajectory::{Samples, Trajectory};

/// Solves one query with a fresh workspace (allocating convenience over [`Workspace::solve`]).
pub fn solve<D: RobotDynamics + ?Sized>(
    dynamics: &mut D,
    q_start: &[f64],
    q_goal: &[f64],
    settings: &Settings,
) -> Result<Solution, OptimalError> {
    Workspace::new(dynamics.nv(), settings).solve(dynamics, q_start, q_goal, settings)
}

/// Solves one query from a moving start with a fresh workspace (allocating convenience over
/// [`Workspace::solve_state`]).
pub fn solve_state<D: RobotDynamics + ?Sized>(
    dynamics: &mut D,
    start: &StartState,
    q_goal: &[f64],
    settings: &Settings,
) -> Result<Solution, OptimalError> {
    Workspace::new(dynamics.nv(), settings).solve_state(dynamics, start, q_goal, settings)
}
