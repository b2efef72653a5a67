//! # tomp-planner: the learned time-optimal planner (the runtime)
//!
//! This crate is what a robot cell's controller links: it reads a model file, plans, and checks
//! every plan with the full dynamics. It knows nothing of datasets, generation or training; those
//! live in `tomp-pipeline`, which writes the model files this crate reads.
//!
//! Offline, `tomp_pipeline::train` turns a ground-truth dataset (time-optimal, torque-limited rest-to-rest
//! motions of one robot, queries \(x = (q_i, q_f, \mu)\in\mathbb R^{2n+1}\)) into a
//! [`TrainedModel`]: every solved trajectory is DMP³-encoded (tomp-dmp3) into
//! \(y = (w, T_f) \in \mathbb R^{nM+1}\) (181 outputs for 6 joints and M = 30), and a sparse GP
//! (tomp-sgpr) learns \(x \mapsto y\). The model is saved in one file ([`file`](mod@file): magic, format
//! version, header with robot name, URDF SHA-256, scenario; SHA-256 over everything).
//!
//! Online, [`Planner::plan`] / [`Planner::plan_into`] answer a query in well under a millisecond:
//!
//! 1. **Predict** with the GP posterior mean (paper eq. 4, \(m\) inducing points):
//!    \(\bar y(x) = k_m(x)^\top (s_n^2 K_{mm} + K_{mn} K_{nm})^{-1} K_{mn} Y\), with the RBF kernel
//!    \(k(x, x') = s_f^2 \exp(-(x-x')^\top W (x-x'))\).
//!    **Output compression** (default, `tomp_pipeline::OutputCompression::Pca`): the weights of smooth
//!    rest-to-rest motions are strongly correlated, so the GP learns only the top-\(k\)
//!    principal-component scores \(s = V_k^\top z\) of the standardised weights
//!    \(z_j = (w_j - \bar w_j)/\sigma_j\) (plus \(T_f\), uncompressed), with the same kernel, and
//!    \(w = \bar w + \sigma \odot V_k \bar s(x)\) maps back ([`OutputBasis`]). Because the mean is
//!    linear in the training outputs, this is exactly the projection
//!    \(\bar w + \sigma\odot V_k V_k^\top \bar z(x)\) of the uncompressed prediction; \(k\) is the
//!    smallest whose RMS reconstruction error of the training weights is at most
//!    the tolerance (default \(3\cdot 10^{-3}\) weight standard deviations), and the GP's per-query cost
//!    falls from \(m(nM+1)\) to \(m(k+1)\) weight reads.
//! 2. **Primitive**: \(T = \bar y_{nM}\), weights \(w = \bar y_{0..nM}\), start and goal exactly the
//!    query's \(q_i, q_f\).
//! 3. **Terminal correction** (dmp3's `correct_end_state`): the decoded end state is affine in
//!    the weights, so the smallest weight change (in the fit's norm) makes
//!    \(e(1) = e'(1) = e''(1) = 0\): the motion ends at \(q_f\) at rest for every time scaling.
//! 4. **Decode** the DMP³ ODE
//!    \(\tau\dot y_1 = y_2,\ \tau\dot y_2 = y_3,\ \tau\dot y_3 = \alpha_1(\alpha_2(\alpha_3(g-y_1)-y_2)-y_3) + f(s)\)
//!    by RK4 at the control rate (default 250 Hz).
//!    **Path and speed correction** (dmp3's `keep_within_with`): time-optimal motions ride joint
//!    limits and cruise at speed limits, so a prediction with a small weight error crosses them.
//!    Decoded positions and velocities are affine in the weights, so the smallest change in
//!    the acceleration norm \(\frac1N\sum_k \|\Delta \ddot y(s_k)\|^2\) that puts the worst
//!    grid nodes back on the bound (1 mrad inside a joint limit, 0.2 % under a speed limit) with
//!    the end state kept is a small equality-constrained least-squares problem per joint. Paths
//!    more than [`PlanSettings::max_limit_correction`] outside a limit are refused; speed
//!    overshoots above [`PlanSettings::max_speed_correction`] are left to the time scaling. On
//!    the 4.1 test set this took the mean sub-optimality after prolong from 2.27 % (uniform
//!    slow-down for every speed overshoot, path correction in the weight norm) to 0.92 %.
//!    **Torque correction**: where the full-RNEA check (step 5) finds the torque over the
//!    time-scaling goal by at most [`PlanSettings::max_torque_correction`], the torque at each
//!    offending sample is linearised as \(\Delta\tau_j \approx M_{jj}(q)\,\Delta\ddot q_j\), which
//!    bounds \(\ddot q_j\) there, and the same least-squares correction meets those bounds too
//!    (two passes, each re-decoded and re-checked; undone if the peak does not drop). A speed
//!    overshoot of at most 3 % is then left to the first pass instead of a correction of its
//!    own (0.895 -> 0.903 % mean sub-optimality on the 4.1 test set, one correction, decode
//!    and check fewer). A
//!    time-optimal motion saturates one joint at a time, so a predicted spike elsewhere would
//!    otherwise slow the whole motion: on the 4.1 test set 0.92 -> 0.67 % mean sub-optimality
//!    after prolong, and 1.94 -> 0.68 % when scaling to the nominal limit.
//! 5. **Torque check**: full RNEA (tomp-dynamics, payload \(\mu\) as a point mass at the model's
//!    payload centre of mass, exact-sign Coulomb plus viscous friction) at every sample:
//!    utilisation \(u = \max_{k,j} |\tau_{kj}|/\tau_{j}^{max}\).
//! 6. **Local slow-down** ([`PlanSettings::slowdown_ramp`], `slowdown.rs`) if
//!    \(u > 1 + \text{margin}\) or a velocity limit is exceeded: the time is stretched only
//!    around the offending samples (dmp3's [`tomp_dmp3::TimeWarp`]: \(t(s) = \theta\int_0^s w\),
//!    a plateau \(w = \) the largest factor its samples need, from the exact split below, over
//!    each plateau of the partition of least total time, with \(C^2\) ramps), re-decoded and
//!    re-checked with full RNEA, at most three passes. Every factor is the exact root plus a
//!    margin that grows from zero with the excess, so the duration is continuous in the query. A
//!    time-optimal motion is torque-limited in its speed-up and slow-down and often
//!    speed-limited in between, so a peak in one phase no longer slows the others.
//!    **Uniform time scaling** if that is not enough (the warp is dropped): slowing by \(s\)
//!    gives exactly
//!    \(\tau_k(s) = a_k/s^2 + g_k + \tau_f(\dot q_k/s)\) with \(a_k = M\ddot q_k + C\dot q_k\)
//!    ([`scaling`]), so the smallest admissible \(s\) needs one RNEA per sample; the trajectory is
//!    then re-decoded at \(\tau = s\) and checked **again** with full RNEA at every new sample
//!    (raising \(s\) slightly if a between-sample peak shows up). Position limits and the end
//!    state (\(|q(T) - q_f| \le 10^{-4}\) rad, \(|\dot q(T)| \le 10^{-3}\) rad/s) are checked last.
//!    If no \(s \le\) [`PlanSettings::max_time_scaling`] works, the plan is an error, never a bad
//!    trajectory.
//!
//! **Input checks** ([`Planner::validate`], which every plan runs first). Wrong lengths, NaN,
//! configurations outside the joint limits and payloads outside the trained range are typed
//! errors ([`PlanError`]) naming the joint and value. Inputs outside the training box are
//! warnings (or errors with
//! [`PlanSettings::out_of_range_is_error`]). **Novelty** is
//! \(\nu(x) = 1 - \max_a k(x, z_a)/s_f^2 \in [0, 1]\) over the inducing points \(z_a\) (0 on an
//! inducing point, \(\to 1\) far from all; the SoR variance is bounded by \(s_f^2\) times a
//! function of it), read from the kernel vector the GP mean has just computed
//! (`tomp_sgpr::PredictScratch::max_kernel_value`, no second pass); above [`PlanSettings::novelty_threshold`] it is a warning (or an error). The
//! full predictive variance is available with [`NoveltyMode::Variance`] when the model kept it.
//!
//! **Moving start** (Ruckig's current state: [`PlanInput::with_start_motion`], `qd_start`,
//! `qdd_start`). [`Planner::validate`] refuses, naming the joint and value, a start velocity over
//! its limit, a joint near its speed limit still accelerating outward (\(|v_0| + a_0^2/(2J)\) over
//! it, \(J\) the fallback's jerk bound) and a joint that cannot stop before its position limit
//! (tomp-optimal's rules, `tomp_optimal::StartState::check_against`). A model plans from rest, so
//! every other moving start goes to the optimal planner from that state
//! (`tomp_optimal::Workspace::solve_state`, [`Source::Optimal`], reason "moving start: the model
//! plans from rest"; [`PlanError::MovingStart`] without the fallback), checked as any plan, and
//! its first sample must be the start state to 1e-9. A start at rest is planned as before, bit
//! for bit.
//!
//! **Threads and allocation.** A [`Planner`] is immutable and `Sync`; each thread owns a
//! [`PlanScratch`] ([`Planner::scratch`]) and a [`PlanOutput`] ([`Planner::output`]), both sized
//! for the longest expected trajectory, after which `plan_into` reuses their buffers.
//!
//! ## Source layout
//! [`Planner::plan_into`] (`plan.rs`) is a sequence of stages, one file each, every stage a
//! [`Planner`] method that reads and writes the per-thread [`PlanScratch`] (`scratch.rs`) and the
//! [`PlanOutput`]:
//!
//! | stage | file | inputs -> outputs |
//! |---|---|---|
//! | validate | `validate.rs` | [`PlanInput`] -> its payload ([`Planner::validate`]), or the error |
//! | predict | `predict.rs` | query -> GP outputs, novelty, warnings |
//! | primitive | `predict.rs` | GP outputs -> end-state-corrected primitive |
//! | decode | `decode.rs` | primitive, time scaling, warp -> samples |
//! | corrections | `corrections.rs` | decoded prediction -> corrected primitive, its samples and full check |
//! | checks | `check.rs` | samples -> joint-limit, full-RNEA and between-sample verdicts |
//! | time scaling | `time_scaling.rs`, `slowdown.rs` | checked samples -> warp, uniform factor, their samples and checks |
//! | acceptance | `accept.rs` | checked samples -> joint-limit and end-state verdict, the plan in the output |
//! | fallback | `fallback.rs` | refusal -> the optimal planner's motion, checked and accepted alike |
//!
//! Below them: the [`Planner`] and its buffers (`planner.rs`), the request and result types
//! (`io.rs`), the settings (`settings.rs`), the fixed tuning the stages share (`tuning.rs`), the
//! model and its file (`model.rs`, [`file`](mod@file)) and the exact torque split ([`scaling`]).
//! Beside the plan: the corrections applied to a training target ([`Planner::correct_target`],
//! `targets.rs`), the planned [`Trajectory`] (`trajectory.rs`) and its resampling at a controller's
//! rate (`resample.rs`), the ROS 2 FollowJointTrajectory goal and its YAML (`ros.rs`,
//! `ros_yaml.rs`), what a model file was trained for ([`ModelInfo`], `info.rs`), the error type
//! (`error.rs`) and thread CPU time ([`clock`]).
//!
//! ## Performance (IRB1100, m = 8500, 13 inputs, one thread; `cargo bench -p tomp-benches --bench plan`)
//! Thread CPU time per plan, median / p99: 334 / 650 µs with k = 82 weight components (what the
//! default tolerance keeps on real time-optimal data), against 670 µs / 1.43 ms uncompressed
//! (181 GP outputs) in the same run; 145 / 353 µs on the bench's stand-in data, whose weights
//! compress unusually well (k = 11). GP mean alone 265 µs (k = 82) vs 524 µs (uncompressed);
//! novelty 5 µs (max of the kernel vector); decode 56 µs, RNEA at all 96 samples 60 µs.
//! The workspace's `BENCHMARKS.md` lists the benchmarks and the commands that produce them.
//!
//! ## Example
//! ```
//! use tomp_planner::{PlanInput, Planner};
//!
//! // A one-joint pendulum model written by `tomp-pipeline` (see `tests/data/README.md`).
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/pendulum.tomp");
//! let planner = Planner::load(path)?;
//! let out = planner.plan(&PlanInput::new(vec![-0.8], vec![0.9], 0.5))?;
//! let end = out.trajectory.at_time(out.duration());
//! assert!((end.q[0] - 0.9).abs() < 1e-4 && end.qd[0].abs() < 1e-3);
//! assert!(out.peak_torque_utilization <= 1.05);
//! # Ok::<(), tomp_planner::PlanError>(())
//! ```
//!
//! ## Feature flags
//! None.
#![deny(missing_docs)]
#![allow(clippy::needless_range_loop)]

mod accept;
mod check;
pub mod clock;
mod corrections;
mod decode;
mod error;
mod fallback;
pub mod file;
mod info;
mod io;
mod model;
mod plan;
mod planner;
mod predict;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
mod resample;
mod ros;
mod ros_yaml;
pub mod scaling;
mod scratch;
mod settings;
mod slowdown;
mod targets;
mod time_scaling;
mod trajectory;
mod tuning;
mod validate;

pub use error::PlanError;
pub use file::ModelHeader;
pub use info::{InputInfo, ModelInfo};
pub use io::{PlanInput, PlanOutput, PlanPayload, PlanWork, Source, Warnings};
pub use model::{OutputBasis, RobotDescription, TrainedModel, fixed_inputs, input_name};
pub use planner::Planner;
pub use resample::{MAX_RESAMPLE_RATE_HZ, check_rate};
pub use ros::{FollowJointTrajectoryGoal, JointTrajectory, JointTrajectoryPoint, RosDuration};
pub use ros_yaml::yaml_float;
pub use scratch::PlanScratch;
pub use settings::{Fallback, NoveltyMode, PlanSettings, TimeScaling};
pub use targets::TargetCorrection;
pub use tomp_traj::SampledTrajectory;
pub use trajectory::{State, Trajectory};
