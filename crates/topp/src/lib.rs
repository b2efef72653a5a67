//! # tomp-topp
//!
//! Time-optimal path parameterization (TOPP) of a geometric path `q(s)`, `s ∈ [0, 1]`, under the
//! robot's torque limits (full rigid-body dynamics from [`tomp_dynamics`]: RNEA with armature,
//! payload, Coulomb and viscous friction) and velocity limits, by reachability analysis (TOPP-RA,
//! Pham & Pham, IEEE T-RO 2018), and a jerk-limited variant with the ground truth's jerk bound.
//! It is the practitioner's baseline against which the learned planner is measured: keep the
//! straight joint-space line and time it optimally.
//!
//! ## The torque along a path
//!
//! With `q̇ = q' ṡ`, `q̈ = q' s̈ + q'' ṡ²` and `x = ṡ²`, `u = s̈`, the inverse dynamics is
//! $$ \tau(s) = a(s)\,u + b(s)\,x + c(s) + c_C \operatorname{sign}(q'(s)) + b_v\, q'(s) \sqrt{x}, $$
//! $$ a = \mathrm{rnea}(q, 0, q') - g(q), \quad b = \mathrm{rnea}(q, q', q'') - g(q), \quad c = g(q), $$
//! (RNEA with friction off, armature and payload on; `c_C`, `b_v` the Coulomb and viscous
//! coefficients; `sign(q'_j ṡ) = sign(q'_j)` for `ṡ > 0`). The velocity limit is
//! `x ≤ min_j (q̇_max,j / |q'_j|)²`.
//!
//! ## TOPP-RA
//!
//! On the grid `s_i = i/N` with `x_{i+1} = x_i + 2 Δ u_i`, the constraints of step `i` are linear
//! in `(u_i, x_i)`: at `s_i` (collocation), and also at `s_{i+1}` with `x_{i+1}` (interpolation,
//! the default). The backward pass computes the controllable sets `K_i = [x_lo, x_hi]` from
//! `K_N = {0}` (rest at the end): `K_i` = the `x` for which some `u` satisfies step `i`'s rows and
//! `x + 2 Δ u ∈ K_{i+1}`. The forward pass starts at `x_0 = 0` and takes the largest admissible `u`
//! at each step. Each step is a 2-variable LP (about `4 nv + 2` rows); it is solved exactly and
//! without allocation by eliminating `u` (Fourier–Motzkin: every pair of a lower and an upper bound
//! on `u` gives one bound on `x`, about `(2 nv + 1)²` pairs), hand-written because a general LP
//! solver's setup per step would cost more than the whole pass. The duration is
//! `Σ 2Δ / (sqrt x_i + sqrt x_{i+1})`; the motion between grid points has constant `s̈`.
//!
//! **Friction.** Coulomb friction is exact (`c_C sign(q')`), and at the two rest ends the rows are
//! also imposed with `sign(0) = 0` ([`Settings::rest_friction`]). Viscous friction `k sqrt(x)`,
//! `k = b_v q'`, is not linear in `x`; it is bounded conservatively: above by the tangent at `x̂`
//! (`sqrt x ≤ sqrt x̂ / 2 + x / (2 sqrt x̂)`, valid for all `x`), below by the chord on `[0, X]`
//! (`sqrt x ≥ x / sqrt X`, with `x ≤ X` imposed), whichever side each torque bound needs. A first
//! pass without viscous friction gives `x̂`; then [`Settings::viscous_iterations`] conservative
//! passes re-linearise at the previous profile with `X = 1.25 x̂`, keeping the fastest. So every
//! grid point's torque is within the limit with the true `sqrt` term.
//!
//! ## Jerk-limited variant
//!
//! The joint jerk along the path is
//! $$ \dddot q = q' \dddot s + 3 q'' \dot s \ddot s + q''' \dot s^3
//!   = \sqrt{x}\,\big(q'\, u'(s) + 3 q''\, u + q'''\, x\big), \qquad \dddot s = \sqrt{x}\, u'(s). $$
//! [`Topp::solve_jerk_limited`] represents `u(s)` as continuous and piecewise linear on a grid of
//! [`Settings::jerk_grid_intervals`] intervals (so `x` is piecewise quadratic, `x_{i+1} - x_i =
//! Δ (u_i + u_{i+1})`) with the two end intervals `x = x_1 (s/Δ)^{4/3}` (constant path jerk from
//! rest, `u_1 = 2 x_1 / (3Δ)`, acceleration zero at both ends). Starting from the unlimited TOPP-RA
//! profile `x̄` it solves a sequence of convex QPs (Clarabel): minimise a second-order model of
//! `T ≈ Σ ω_i / sqrt(x_i)` subject to the torque rows (viscous bounds as above) at every grid
//! point, the velocity limits, a trust region `x_i ≤ X_i = (1 + ρ) x̄_i`, and the jerk bound at both
//! ends of every interval in the conservative form `|q' u' + 3 q'' u + q''' x| ≤ J / sqrt(X_i)`:
//! since `x ≤ X`, the true jerk `sqrt(x) |…|` is within `J` for every QP solution, so every iterate
//! is feasible and the fastest is kept. `ρ` halves from 0.5 while the duration improves by less than
//! 2 % per QP, down to [`Settings::jerk_trust_min`] (the bound is then conservative by a factor
//! `sqrt(1 + ρ)` at most). This was chosen over TOPP3-style passes because it is robust (feasible
//! from the first QP, no switching-point search) at the price of compute time (a few hundred
//! milliseconds per query, see BENCHMARKS.md).
//!
//! ## Checking
//!
//! [`Topp::check`] samples a trajectory at [`Settings::check_dt`] (1 kHz) and evaluates full RNEA
//! with exact friction at every sample: peak torque and velocity utilisation, and the peak
//! finite-difference jerk (the motion taken to rest before and after).
//!
//! ## Example
//!
//! ```
//! use tomp_dynamics::Model;
//! use tomp_topp::{Settings, Status, StraightLine, Topp};
//!
//! // One joint about the vertical axis: inertia 0.5 kg m², 20 N·m, no gravity or friction.
//! let urdf = r#"<robot name="turntable">
//!   <link name="base"/>
//!   <link name="plate"><inertial><origin xyz="0 0 0"/><mass value="3"/>
//!     <inertia ixx="0.3" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.5"/></inertial></link>
//!   <joint name="j" type="revolute"><parent link="base"/><child link="plate"/>
//!     <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="20" velocity="100"/></joint>
//! </robot>"#;
//! let model = Model::from_urdf_str(urdf)?;
//! let mut topp = Topp::new(&model, Settings::default())?;
//! let mut sol = topp.solve(&StraightLine::new(&[0.0], &[1.2])?)?;
//! assert_eq!(sol.status, Status::Solved);
//! // Bang-bang: T = 2 sqrt(d I / τ_max).
//! assert!((sol.duration - 2.0 * (1.2f64 * 0.5 / 20.0).sqrt()).abs() < 1e-9);
//! let traj = sol.trajectory.as_mut().unwrap();
//! let (mut q, mut qd, mut qdd, mut jerk) = ([0.0], [0.0], [0.0], [0.0]);
//! traj.at_time(0.5 * traj.duration(), &mut q, &mut qd, &mut qdd, &mut jerk);
//! assert!((q[0] - 0.6).abs() < 1e-9);
//! let check = topp.check(traj);
//! assert!(check.peak_torque_utilization <= 1.0 + 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Feature flags
//!
//! None.
#![deny(missing_docs)]

mod error;
mod grid;
mod jerk;
mod path;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
mod settings;
mod solver;
mod trajectory;

pub use error::ToppError;
pub use path::{Path, SampledPath, StraightLine};
pub use settings::{DEFAULT_JERK_LIMIT, Discretization, Settings};
pub use solver::{Check, Solution, Status, Topp};
pub use tomp_traj::SampledTrajectory;
pub use trajectory::{Samples, Segment, Trajectory};
