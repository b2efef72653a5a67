//! # tomp-dmp3: third-order dynamic movement primitives (DMP³)
//!
//! A codec for multi-joint rest-to-rest trajectories with continuous acceleration: a motion of
//! duration \(T\) becomes \(M\) weights per joint (plus \(T\), start and goal), and decodes back
//! into positions, velocities, accelerations and jerks at any output rate. It implements section
//! 3.2 of the paper (DMP³, derived from FlexDMPs; eqs. 5-9) and stands alone: of the tomp
//! workspace it uses only the two dependency-free leaves `tomp-simd` (its CPU dispatch) and
//! `tomp-traj` (the [`SampledTrajectory`] trait its [`Trajectory`] implements).
//!
//! ## The model
//! Per joint, with \(e = y_1 - g\) (\(g\) the goal), a third-order linear system driven by a
//! forcing term, all joints sharing one canonical system (eq. 5):
//! \[
//! \tau \dot y_1 = y_2,\quad \tau \dot y_2 = y_3,\quad
//! \tau \dot y_3 = \alpha_1\bigl(\alpha_2(\alpha_3 (g - y_1) - y_2) - y_3\bigr) + f(s),
//! \]
//! with \(\alpha_1 = 3p,\ \alpha_2 = p,\ \alpha_3 = p/3\) (eq. 8): the characteristic polynomial is
//! \((\sigma + p/\tau)^3\), a triple real pole, so without forcing the joint converges to \(g\)
//! monotonically (critically damped): \(e(s) = e_0\, e^{-ps}(1 + ps + p^2 s^2/2)\).
//!
//! **Time.** Everything runs on the normalised time \(s = t/(\tau T) \in [0, 1]\). With
//! [`TimeScale::Duration`] (default) the gains act on \(s\), so the pole sits at \(-p/(\tau T)\) and
//! the weights describe the *shape* of a motion whatever its duration; the decoded motion lasts
//! \(\tau T\), and \(\tau > 1\) slows it down exactly (velocity \(/\tau\), acceleration \(/\tau^2\),
//! jerk \(/\tau^3\)), which is what a planner needs for prolonging. [`TimeScale::Seconds`] reads
//! eq. 5 literally (pole at \(-p/\tau\) in 1/s, weights in rad/s³).
//!
//! **Phase.** [`Phase::Linear`] (default, the authors' code): \(x = 1 - s\), centres
//! \(c_i = 1 - s_i\). [`Phase::Exponential`] (the paper's eq. 5d): \(x = e^{-a s}\), centres
//! \(c_i = e^{-a s_i}\); the centre times \(s_i\) are set by [`Settings::centres`]. Either way the forcing is switched off at \(s = 1\),
//! after which the joint settles freely.
//!
//! **Forcing** (eq. 5e-5f), normalised radial basis functions:
//! \[
//! f(s) = \kappa\, \gamma(x)\, \frac{\sum_i \psi_i(x)\, w_i}{\sum_i \psi_i(x)},\qquad
//! \psi_i(x) = \exp\Bigl(-\frac{(x - c_i)^2}{2\sigma_i^2}\Bigr),\qquad
//! \sigma_i = \frac{|x'(s_i)|\,\Delta s_i}{\sqrt{2h}},
//! \]
//! so every basis function is \(\approx e^{-h (s - s_i)^2/\Delta s_i^2}\) in time (\(h\) = width
//! factor; the paper's \(\sigma_i^2 = \alpha_x c_i/(2hM^2)\) heuristic is not used). The centres
//! \(s_i\) in time ([`Centres`], the same for every motion) are
//! \(s_i = u_i - \beta \sin(2\pi u_i)/(2\pi)\), \(u_i = i/(M-1)\), with local spacing
//! \(\Delta s_i = (1 - \beta \cos 2\pi u_i)/(M-1)\): default \(\beta = 0.3\), i.e. centres 0.7x the
//! uniform spacing at both ends and 1.3x in the middle, where a time-optimal motion coasts
//! ([`Centres::Uniform`] is \(\beta = 0\); the choice is measured below). \(\gamma(x) = x\)
//! with [`Settings::phase_factor`], else 1. \(\kappa = g - y_{init}\) with
//! [`Settings::spatial_factor`] (with a floor: \(|\kappa| \ge\) [`Settings::spatial_floor`], so a
//! joint whose start and goal coincide keeps finite weights; the price is a sign jump of the
//! weights when \(g - y_{init}\) crosses zero), else 1. Defaults: both factors off. The forcing
//! target the weights reproduce is (eq. 9, in normalised time)
//! \(f = e''' + 3p\, e'' + 3p^2 e' + p^3 e\).
//!
//! ## Decoding
//! Classical RK4 on \((e, e', e'')\), from rest at \(y_{init}\), on a fixed grid of
//! [`Settings::rk4_steps`] \(N\) steps over \(0 \le s \le 1\) (continuing past 1 for a settling
//! tail). Because the grid lives in normalised time, the basis values at every RK4 stage are a
//! table computed once per [`Dmp`] (normalisation included), and the RK4 step of this linear
//! system is evaluated as its exact \(3\times3\) transition matrix plus three forcing vectors.
//! Output samples at any rate and any \(\tau\) come from septic Hermite interpolation of the grid
//! nodes (value, first, second and third derivative at both ends; error \(O(h^8)\)), so decoding
//! is deterministic, independent of the output rate, and each grid step costs two short dot
//! products per joint. [`Dmp::decode`] / [`Dmp::decode_into`] decode a whole motion;
//! [`Decoder`] is the stepwise, allocation-free API (one control cycle per [`Decoder::step`]);
//! [`Dmp::decode_into_with`] is the batch decode with a caller-owned [`DecodeScratch`] (no
//! allocation once the buffers have grown).
//!
//! Integration accuracy against \(N = 8192\) (uniform centres; weights fitted to 30 of the test motions below,
//! decoded at 1 kHz; median, max in brackets; `roundtrip --rk4-study --n 30`):
//!
//! | RK4 steps N | max pos err (rad) | max vel err (rad/s) | max acc err / peak (%) |
//! | --- | --- | --- | --- |
//! | 32 | 2.0e-4 (9.8e-4) | 3.4e-2 (1.0e-1) | 8.7 (17) |
//! | 64 | 1.0e-5 (4.2e-5) | 2.1e-3 (6.3e-3) | 1.0 (1.9) |
//! | 128 | 5.9e-7 (2.3e-6) | 1.2e-4 (3.9e-4) | 0.13 (0.23) |
//! | **256 (default)** | 3.4e-8 (1.3e-7) | 7.3e-6 (1.9e-5) | 0.015 (0.028) |
//! | 512 | 2.1e-9 (7.8e-9) | 3.8e-7 (1.3e-6) | 0.0019 (0.0034) |
//! | 1024 | 1.3e-10 (4.8e-10) | 2.9e-8 (8.2e-8) | 0.00024 (0.00041) |
//!
//! Fourth order, as expected. Since the decoder fit (below) fits the discrete decoder itself, the
//! grid only has to resolve the basis functions; 256 keeps the integration error two orders below
//! every fit error at about 0.27 µs per output sample (see Performance).
//!
//! ## Encoding: three fits ([`FitMethod`])
//! * [`FitMethod::Pointwise`]: the paper's eq. 9, forcing target per sample, ridge least squares.
//! * [`FitMethod::Lwr`]: locally weighted regression, one weighted scalar fit per basis function.
//! * [`FitMethod::Decoder`] (default): the decoded states are affine in the weights,
//!   \(e(s) = e_0 z(s) + \kappa \sum_i w_i r_i(s)\), where \(z\) is the free response and \(r_i\)
//!   the response to basis \(i\); all joints share the canonical system, so one set of responses
//!   (one RK4 pass over \(M+1\) columns, interpolated exactly like the decoder) serves every
//!   joint. In the default time scale the responses do not depend on the duration, so they are
//!   computed once per [`Dmp`] and reused for every trajectory. The fit minimises
//!   \(\sum_k w_p^2 \|e - \hat e\|^2 + w_v^2 \|T\dot q - \hat e'\|^2
//!   \,+\, w_a^2\|T^2\ddot q - \hat e''\|^2 + \lambda \|w\|^2\) over the demo samples (normal equations, one Cholesky for all joints).
//!   With [`RowScale::Peak`] the three kinds of rows are also divided by their peaks over the
//!   motion (\(\max|e|\), \(\max|T\dot q|\), \(\max|T^2\ddot q|\)), so the row weights compare
//!   relative errors; measured no better than the default absolute rows (below).
//!
//! With [`FitSettings::exact_end_state`] (default) every fit also meets the end state exactly,
//! \(e(1) = e'(1) = e''(1) = 0\), as an equality constraint (the constrained least-squares
//! solution; for the pointwise and LWR fits through [`Dmp::correct_end_state`]). Velocities,
//! accelerations and jerks missing from a [`Demo`] are estimated by three-point differences.
//!
//! ## The end state at \(t = \tau T\) and how the planner closes the gap
//! Without the constraint the decoded end state misses the targets (decoder fit: median 1.2e-4 rad,
//! 6.8e-3 rad/s; eq. 9: 5e-3 rad, 7e-2 rad/s; table below), and weights predicted by a regression
//! will miss it too. [`Dmp::correct_end_state`] is the terminal correction: since the end state is
//! affine in the weights, it moves the weights by the smallest change of the decoded trajectory
//! (in the fit's norm on the RK4 grid) that puts the end exactly at rest at the goal; it is
//! \(\tau\)-invariant, costs \(3M\) multiply-adds per joint (the \(M \times 3\) correction matrix is
//! precomputed) and keeps a plain DMP³ (continuous acceleration). After \(\tau T\) the forcing is
//! off, so the decoded motion then stays at rest; [`DecodeOptions::tail`] decodes such a settling
//! tail (and is the fallback for uncorrected weights: the critically damped free response).
//! [`Dmp::end_state`] reports the end error without decoding;
//! [`Dmp::correct_end_state_in_place`] is the correction without the report (no allocation).
//!
//! ## Joint and speed limits
//! Positions and velocities on the RK4 grid are affine in the weights too, so
//! [`Dmp::keep_within`] / [`Dmp::keep_within_with`] (no allocation with a reused
//! [`LimitScratch`]) pull a path that leaves its joint range, or a speed over a velocity limit,
//! back onto the bound by the smallest weight change with the end state kept (active grid nodes
//! added worst-first; [`CorrectionMetric::Acceleration`] measures the change by the decoded
//! acceleration, so it spreads over the motion). Details in the `limits` module source (its
//! steps in `keep_within`).
//!
//! ## Round trip
//! **Real time-optimal trajectories** (the primary test set: what the planner encodes): 1020
//! torque-limited time-optimal trajectories of the IRB1100 from the tomp ground-truth dataset
//! ("fixed" scenario, payloads 0-4 kg, 0.49-0.65 s, 4 ms samples, jerk limit 5000 rad/s³,
//! measured jerks up to ~4300 rad/s³, peak accelerations ~80 rad/s²; every 5th trajectory of the
//! first 20 chunks). Errors are maxima over joints and samples per trajectory, then median (max)
//! over trajectories; the acceleration error is relative to the trajectory's peak acceleration.
//! Command: `cargo run --release -p tomp-dmp3 --example study -- --real <file> --nreal 1020
//! --nsyn 0 --m M [--uniform]` (the file format is in the example):
//!
//! | M | pos err (rad) | acc err / peak (%) | uniform centres: pos err (rad) | acc err / peak (%) |
//! | --- | --- | --- | --- | --- |
//! | 10 | 1.3e-2 (1.8e-2) | 31 (40) | 1.9e-2 (3.0e-2) | 35 (47) |
//! | 20 | 6.6e-4 (1.0e-3) | 13.2 (18.6) | 8.2e-4 (1.2e-3) | 12.2 (18.4) |
//! | **30** | **1.1e-4 (1.7e-4)** | **6.2 (8.9)** | 2.5e-4 (3.7e-4) | 7.5 (12.1) |
//! | 50 | 2.7e-5 (4.0e-5) | 3.5 (5.6) | 2.7e-5 (4.0e-5) | 3.4 (5.1) |
//!
//! End state at every M: position within 1e-15 rad of the goal, velocity below 1e-14 rad/s (to
//! rounding). Weights at M = 30: max \(|w|\) 5.3e3, 99th percentile 4.4e3 (uniform: 5.3e3, 4.2e3);
//! the relative change \(\|w_a - w_b\|/\overline{\|w\|}\) between neighbouring trajectories of the
//! dataset is 0.21 (uniform 0.22): as smooth across motions as before.
//!
//! **Synthetic motions**: 100 seeded motions from [`profiles::time_optimal_like`]: 6 joints,
//! 250 Hz, jerk bound 5000 rad/s³, shaped like torque-limited time-optimal motions of the IRB1100
//! (critical joint at 60-160 rad/s² peak acceleration, speed limit 5-10 rad/s with a coast once
//! reached, the other joints at random fractions, each joint its own acceleration/deceleration
//! split), durations uniform in [0.2, 0.8] s; "1 kHz" decodes between the samples the fit saw and
//! compares with the exact motion. Default settings. Command:
//! `cargo run --release -p tomp-dmp3 --example roundtrip`
//!
//! | M | pos err (rad) | vel err (rad/s) | acc err / peak (%) | same at 1 kHz (%) | end pos (rad) | end vel (rad/s) | max \|w\| |
//! | --- | --- | --- | --- | --- | --- | --- | --- |
//! | 10 | 1.3e-2 (7.3e-2) | 0.39 (1.9) | 35 (73) | 37 (74) | 4e-16 (2e-15) | 4e-15 (2e-14) | 6.8e3 |
//! | 20 | 8.0e-4 (3.7e-3) | 0.10 (0.20) | 17 (32) | 18 (33) | 4e-16 (9e-16) | 4e-15 (1e-14) | 6.9e3 |
//! | 30 | 2.5e-4 (7.6e-4) | 0.049 (0.10) | 11.6 (23) | 12.7 (23) | 4e-16 (2e-15) | 4e-15 (1e-14) | 8.6e3 |
//! | 50 | 6.4e-5 (2.2e-4) | 0.019 (0.049) | 6.9 (14) | 7.8 (15) | 4e-16 (2e-15) | 4e-15 (1e-14) | 8.8e3 |
//!
//! (Uniform centres, `--uniform`, M = 30: 3.9e-4 (1.7e-3) rad, 11.4 (24) %, 12.0 (25) % at 1 kHz;
//! M = 50: 6.6e-5 (3.9e-4) rad, 5.8 (13) %.) By duration (`--tmin 0.2 --tmax 0.3` etc.), median
//! (max):
//!
//! | T (s) | M | pos err (rad) | acc err / peak (%) | same at 1 kHz (%) | uniform centres: acc (%) |
//! | --- | --- | --- | --- | --- | --- |
//! | 0.2-0.3 | 20 | 1.6e-4 (3.1e-4) | 10.3 (18) | 11.4 (18) | 8.3 (13) |
//! | 0.2-0.3 | 30 | 4.5e-5 (9.6e-5) | 6.2 (12.6) | 7.3 (13) | 4.8 (10) |
//! | 0.2-0.3 | 50 | 9.1e-6 (1.9e-5) | 2.8 (6.6) | 3.7 (7.1) | 2.1 (4.9) |
//! | 0.3-0.5 | 30 | 1.7e-4 (3.5e-4) | 10.7 (19) | 11.7 (20) | 9.2 (15) |
//! | 0.3-0.5 | 50 | 4.0e-5 (9.5e-5) | 5.8 (12) | 6.9 (12) | 4.6 (9.7) |
//! | 0.5-0.8 | 30 | 4.7e-4 (9.3e-4) | 14.2 (25) | 15.9 (25) | 15 (24) |
//! | 0.5-0.8 | 50 | 1.2e-4 (2.5e-4) | 8.5 (18) | 10.0 (18) | 8.8 (16) |
//!
//! **Against the targets at M = 30.** End state (within 1e-4 rad, below 1e-3 rad/s): met exactly
//! (to rounding) on every trajectory. Position error (< 1e-3 rad): met on every real trajectory
//! (worst 1.7e-4) and on every synthetic one (worst 7.6e-4; uniform centres reached 1.8e-3).
//! Acceleration error (< 5 % of the peak): **not met** by least squares: real trajectories 6.2 %
//! median, 8.9 % worst (uniform centres: 7.5 %, 12.1 %); synthetic 11.6 %, 23 %.
//!
//! **Is 5 % reachable at M = 30?** The best any weights can do at the samples is a linear
//! program: minimise the largest acceleration error subject to the position error bound and the
//! exact end state, on the exact affine map from the weights to the decoded samples
//! (`examples/minimax_lp.rs`, clarabel; cross-checked by decoding the LP weights with the codec,
//! which reproduces the LP optimum). On the 1020 real trajectories:
//!
//! | centres | position bound (rad) | acc err / peak (%), least squares | same, LP minimax (the bound) |
//! | --- | --- | --- | --- |
//! | uniform | 5e-4 | 7.5 (12.1) | 5.6 (9.6) |
//! | **clustered 0.3 (default)** | 5e-4 | 6.2 (8.9) | **4.0 (5.4)** |
//! | clustered 0.3 | 9e-4 | 6.2 (8.9) | 4.0 (5.4) |
//! | clustered 0.3, the other 468 trajectories (study set) | 9e-4 | 6.0 (8.7) | 3.9 (4.95) |
//! | clustered 0.3 | 2e-4 | 6.2 (8.9) | 4.1 (5.5) |
//! | clustered 0.2 / 0.4 (300 trajectories) | 9e-4 | 7.0 (10.2) / 7.9 (12.3) | 4.4 (6.4) / 4.8 (6.8) |
//! | clustered 0.3, M = 40 (300 trajectories) | 9e-4 | 4.5 (7.0) | 2.9 (3.9) |
//!
//! So at M = 30 the median target is reachable (4.0 % with an L∞ fit); the worst case sits right
//! at the limit of the basis: even the best weights leave 5.4 % on the worst of 1020 real
//! trajectories (4.95 % on the worst of the other 468), so 5 % on every trajectory is out of
//! reach by about 0.4 points even in principle, and by 3.9 points for least squares; the
//! position bound is not what limits it. The synthetic set: LP 7.4 % (15 %) at the samples,
//! 10.5 % (20 %) at 1 kHz, against 11.6 % (23 %) and 12.7 % (23 %) for least squares. The LP
//! costs ~90 ms CPU per trajectory (one hour for the ~37k training trajectories), its weights
//! vary 20 % more between neighbouring motions (0.255 vs 0.211) and are not linear in the
//! demonstration, so the default stays least squares; [`FitSettings::minimax_iterations`]
//! (Lawson) gets most of the way (below) at a fraction of the cost.
//!
//! **Why: resolution.** The acceleration of a jerk-limited motion has corners (jumps of the jerk
//! by \(J\)); a fixed smooth basis of resolution \(\delta\) misses a corner between centres by
//! about \(J\delta/8\) (the best fit of a corner by linear pieces of length \(\delta\)). Real
//! trajectories: \(\delta = 0.7\cdot T/29 \approx 14\) ms at the ends, where their corners are,
//! \(J \approx 4000\) rad/s³: 7 rad/s², 9 % of an 80 rad/s² peak, the measured least-squares worst
//! case; 5 % needs \(\delta \approx 8\) ms, i.e. about 50 basis functions (measured at M = 50:
//! 3.5 %, 5.6 % least squares; M = 40 with the LP: 2.9 %, 3.9 %). The centres cannot follow the
//! corners (they must be the same for every motion), and the width, the row weights and the
//! phase variant move the error by tenths of a point (below).
//!
//! ## Choosing the defaults (M = 30; median (max))
//! Real trajectories (`study`, 468 trajectories, a disjoint sample of the same dataset; the
//! column "at the ends" is the share of trajectories whose worst acceleration error lies in
//! the first / last 10 % of the motion); the synthetic columns are the 100 motions above:
//!
//! | options | real pos err (rad) | real acc (%) | at the ends (%) | synthetic pos err (rad) | synthetic acc (%) | 1 kHz (%) | encode (ms CPU) |
//! | --- | --- | --- | --- | --- | --- | --- | --- |
//! | uniform centres (old default) | 2.4e-4 (3.5e-4) | 7.2 (12.7) | 38 / 41 | 3.9e-4 (1.7e-3) | 11.4 (24) | 12.0 (25) | 0.25 |
//! | `--centres 0.1` | 1.9e-4 (3.8e-4) | 7.0 (11.6) | 19 / 41 | 2.9e-4 (1.2e-3) | 10.8 (24) | 11.4 (24) | 0.24 |
//! | `--centres 0.2` | 1.6e-4 (2.6e-4) | 7.1 (10.4) | 2 / 34 | 2.5e-4 (9.4e-4) | 11.5 (23) | 12.3 (23) | 0.24 |
//! | `--centres 0.25` | 1.3e-4 (1.7e-4) | 6.2 (9.2) | 2 / 46 | 2.5e-4 (8.7e-4) | 11.4 (23) | 12.4 (24) | 0.26 |
//! | **`--centres 0.3` (default)** | 1.1e-4 (1.4e-4) | 6.0 (8.7) | 1 / 26 | 2.5e-4 (7.6e-4) | 11.6 (23) | 12.7 (23) | 0.24 |
//! | `--centres 0.35` | 1.5e-4 (1.8e-4) | 7.1 (10.3) | 0 / 2 | 2.6e-4 (7.0e-4) | 12.0 (22) | 12.7 (24) | 0.28 |
//! | `--centres 0.5` | 1.6e-4 (2.6e-4) | 7.1 (13.4) | 0 / 0 | 3.1e-4 (8.1e-4) | 13.0 (24) | 13.6 (25) | 0.24 |
//! | default, `--width 0.7` | 1.1e-4 (1.4e-4) | 6.0 (8.7) | 2 / 33 | 2.5e-4 (7.7e-4) | 11.1 (22) | 12.1 (22) | 0.26 |
//! | default, `--wa 0.1` | 2.6e-4 (5.4e-4) | 6.0 (8.7) | 1 / 22 | 6.3e-4 (2.2e-3) | 11.6 (23) | 12.8 (23) | 0.24 |
//! | default, `--wa 1` (acceleration rows only, in effect) | 4.4e-4 (1.0e-3) | 6.0 (8.7) | 1 / 20 | 1.3e-3 (5.4e-3) | 11.6 (23) | 12.9 (23) | 0.24 |
//! | uniform, `--rowscale peak --wa 1` | 8.9e-4 (1.7e-3) | 6.7 (11.7) | 36 / 33 | 1.2e-3 (4.1e-3) | 11.1 (24) | 12.0 (25) | 0.26 |
//! | uniform, `--minimax 20` | 1.4e-3 (2.7e-3) | 4.8 (7.7) | 34 / 42 | 1.0e-3 (9.1e-3) | 7.4 (18) | 10.0 (21) | 17 |
//! | default, `--minimax 20` | 5.5e-4 (1.3e-3) | 4.1 (5.1) | 0 / 14 | 7.3e-4 (5.9e-3) | 7.9 (16) | 10.8 (20) | 17 |
//! | default, `--minimax 20 --wa 0.003` | 1.6e-4 (3.0e-4) | 4.6 (6.1) | 0 / 14 | 3.6e-4 (1.5e-3) | 9.7 (19) | 12.0 (22) | 15 |
//! | default, `--minimax 10 --wa 0.002` (real: the 1020 trajectories) | 1.3e-4 (2.5e-4) | 5.2 (7.0) | 0 / 15 | 2.7e-4 (9.2e-4) | 10.6 (21) | 12.2 (22) | 7.9 |
//!
//! With uniform centres four in five real trajectories have their worst acceleration error in
//! the first or last 10 % of the motion (their sharpest corners: the ramps out of and into rest),
//! while the middle of a time-optimal motion coasts at nearly zero acceleration; moving centres
//! from the middle to the ends (\(\beta = 0.3\)) cuts the real worst case from 12.7 % to 8.7 % and
//! halves the position error; beyond \(\beta \approx 0.3\) the middle becomes too coarse. The cost
//! is on short synthetic motions, whose corners fall anywhere (0.2-0.3 s: 4.8 % to 6.2 %); the
//! real trajectories decided. A refinement confined to the ends
//! (density \(1 + a(e^{-s/\ell} + e^{-(1-s)/\ell})\), tried with \(a = 0.5\)-4,
//! \(\ell = 0.03\)-0.2) was worse on real trajectories (6.4-9.1 %, 10-13 %) and is not offered.
//! The width factor and the row weights move the acceleration error by less than 0.5 points;
//! the acceleration row weight 0.01 keeps the position error 4x below pure acceleration fitting
//! at the same acceleration error. Peak-normalised rows ([`RowScale::Peak`]) behave like the
//! absolute rows with a larger acceleration weight. Lawson's minimax reweighting
//! ([`FitSettings::minimax_iterations`]) converges in 10-20 iterations and gives the lowest
//! peak errors measured (real 4.1 % median, 5.1 % worst), but with the default row weights the
//! position error then exceeds 1e-3 rad; with the acceleration rows at 0.002 it stays below
//! (5.2 %, 7.0 % on 1020 real trajectories), at 8-15 ms CPU per trajectory (30-60x least squares;
//! 5-10 min CPU for the ~37k training trajectories), with a weight map that is no longer linear
//! in the demonstration, and with little gain between the samples (synthetic 1 kHz: 12.2 % vs
//! 12.7 %). It stays off by default; it is a switch for a planner that needs the last 1-2 points.
//!
//! Measured earlier with uniform centres (`roundtrip --m 30 <options>`, synthetic, median (max)):
//!
//! | options | pos err (rad) | acc err / peak (%) | end pos (rad) | end vel (rad/s) | max \|w\| |
//! | --- | --- | --- | --- | --- | --- |
//! | then-defaults (decoder fit, linear phase, exact end, uniform centres) | 3.9e-4 (1.7e-3) | 11.4 (24) | 4e-16 | 4e-15 | 7.5e3 |
//! | `--method pointwise` (eq. 9) | 6.8e-3 (1.9e-2) | 14.5 (35) | 4e-16 | 4e-15 | 7.8e3 |
//! | `--method lwr` | 1.2e-2 (2.9e-2) | 32 (62) | 3e-16 | 3e-15 | 9.8e3 |
//! | `--free-end` | 3.2e-4 (1.8e-3) | 11.4 (24) | 1.2e-4 (7.2e-4) | 6.5e-3 (1.9e-2) | 7.5e3 |
//! | `--method pointwise --free-end` | 7.3e-3 (2.2e-2) | 15.1 (34) | 5.2e-3 (2.1e-2) | 7.7e-2 (0.28) | 7.8e3 |
//! | `--gate` (forcing times x) | 1.5e-3 (5.7e-3) | 15.7 (34) | 4e-16 | 3e-15 | 4.5e5 |
//! | `--spatial` (forcing times g - y_init) | 3.9e-4 (1.7e-3) | 11.4 (24) | 4e-16 | 4e-15 | 2.5e3 |
//! | `--seconds` (gains in 1/s) | 3.6e-4 (1.7e-3) | 11.2 (24) | 1e-15 | 7e-15 | 1.8e4 |
//! | `--phase exp:3` | 4.2e-4 (1.7e-3) | 11.2 (25) | 4e-16 | 4e-15 | 7.4e3 |
//! | `--phase exp:3 --gate` | 4.6e-4 (1.8e-3) | 11.6 (26) | 4e-16 | 4e-15 | 1.0e5 |
//! | `--width 0.5` | 3.5e-4 (1.6e-3) | 10.8 (24) | 4e-16 | 6e-15 | 3.1e4 |
//! | `--width 2` | 3.9e-4 (1.8e-3) | 12.2 (26) | 4e-16 | 4e-15 | 6.1e3 |
//! | `--wa 1` (acceleration rows weighted like positions) | 2.0e-3 (9.0e-3) | 11.1 (24) | 4e-16 | 4e-15 | 7.5e3 |
//! | `--ridge 1e-6` | 3.9e-4 (1.7e-3) | 11.4 (24) | 4e-16 | 4e-15 | 7.5e3 |
//! | `--ridge 1e-3` | 9.7e-4 (2.9e-3) | 12.9 (26) | 4e-16 | 4e-15 | 6.9e3 |
//! | `--minimax 2` (Lawson reweighting of the acceleration rows) | 6.1e-4 (2.8e-3) | 8.3 (20); 10.3 (21.5) at 1 kHz | 4e-16 | 4e-15 | 7.9e3 |
//! | paper literal: eq. 9, exp. phase, x (g - y_init), gains in 1/s, no ridge, free end | 3.2e-2 (5.8e-2) | 17.8 (35) | 2.9e-2 | 0.22 | 7.7e5 |
//!
//! The decoder fit gives 18x smaller position errors and 20% smaller acceleration errors than
//! eq. 9 (an independent measurement found 5-10x); LWR is far behind. Without the end
//! constraint even the decoder fit misses the end-state targets. The phase factor makes the
//! weights 60x larger (the forcing is divided by a vanishing \(x\) near the end) and the fit
//! worse; the paper-literal combination reproduces the 1e6-scale weights reported in the paper.
//! The spatial factor only rescales each joint's weights (the decoded motion is identical) but
//! divides by \(g - y_{init}\), which blows up or jumps sign for joints that barely move, so it is
//! off. Linear and exponential phase fit equally well; linear is the default (the authors' choice,
//! no decay constant to tune). [`TimeScale::Duration`] keeps the weights and the responses
//! duration-independent (2.5x faster encoding than `Seconds`, which integrates the responses
//! per duration) at equal accuracy. Width 1 costs 0.6 points of acceleration error against
//! width 0.5 but has 4x smaller weights (what the GP learns). The acceleration row weight 0.01
//! (instead of 1) cuts the median position error 5x for 0.3 points of acceleration error. The
//! relative ridge 1e-9 changes nothing measurable (1e-6 neither, 1e-3 costs accuracy); it only
//! guards against singular systems. [`FitSettings::minimax_iterations`] (off by default) trades
//! least squares for a smaller *peak* acceleration error at the samples: 2 iterations cut the
//! median from 11.4% to 8.3% (short motions, 0.2-0.3 s: 4.8% to 3.4%, worst 10% to 7.3%), but
//! between the samples the gain is smaller (12.0% to 10.3% at 1 kHz), the position error grows
//! 1.6x and encoding costs 10-15x more (per-joint normal matrices).
//!
//! ## Performance (this 2-core machine, shared; thread CPU time, median)
//! With the clustered default (`cargo bench -p tomp-dmp3 --bench decode --
//! "decode_cpu/(batch|stepwise)/N256|decode_cpu/encode|decode_cpu/baseline"`): batch 31.6 µs,
//! stepwise 28.9 µs (0.23-0.25 µs per output sample), the exp-per-stage baseline 859 µs in the
//! same run (27x), encoding 190 µs. Before the centre change:
//! `cargo bench -p tomp-dmp3 --bench decode`: 6 joints, 30 basis functions, 0.5 s at 250 Hz
//! (126 samples): batch 36 µs, stepwise 33 µs, i.e. **0.26-0.29 µs per output sample**
//! (N = 256; N = 128: 0.17 µs, N = 512: 0.42-0.45 µs). A direct RK4 decoder that evaluates the
//! Gaussians with `exp` at every stage (2 sub-steps per sample) takes 863 µs in the same run, 24x
//! slower. Wall time on the loaded machine (load average 12 on 2 cores) was 3-4x the CPU time
//! (N = 256: 114-132 µs; the baseline ratio is the same 25x). Encoding one such trajectory
//! (decoder fit, M = 30): 0.18 ms CPU, so the ~37k training trajectories take about 7 s on one
//! core; the terminal correction: 0.8 µs (all numbers with their commands: BENCHMARKS.md).
//!
//! ## Example
//! ```
//! use tomp_dmp3::profiles::{Profile, sample};
//! use tomp_dmp3::{DecodeOptions, Demo, Dmp, Settings};
//!
//! // A 0.3 s jerk-limited rest-to-rest motion of two joints, sampled at 250 Hz.
//! let joints = [
//!     Profile::bang_bang(0.0, 0.3, 5000.0, 80.0, 0.45, 0.0)?,
//!     Profile::bang_bang(1.0, 0.3, 5000.0, -50.0, 0.55, 0.0)?,
//! ];
//! let demo = sample(&joints, 0.004);
//!
//! let dmp = Dmp::new(Settings::default())?; // M = 30, p = 11, linear phase, decoder fit
//! let prim = dmp.encode(&Demo::from_trajectory(&demo))?;
//! assert_eq!(prim.output_vector().len(), 2 * 30 + 1); // (w, T) for a regression
//!
//! let out = dmp.decode(&prim, &DecodeOptions::default())?;
//! let err = out.q.iter().zip(&demo.q).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
//! assert!(err < 1e-3);
//! let end = out.len() - 1;
//! assert!((out.q_at(end, 0) - joints[0].goal()).abs() < 1e-9); // exact end state
//!
//! // Prolong by 20%: same path, 1/1.2 of the speed.
//! let slow = dmp.decode(&prim, &DecodeOptions { tau: 1.2, ..DecodeOptions::default() })?;
//! assert!((slow.duration() - 0.36).abs() < 1e-12);
//! # Ok::<(), tomp_dmp3::Error>(())
//! ```
//!
//! ## Feature flags
//! None.
#![deny(missing_docs)]
// Numerical kernels here index several parallel arrays with one loop variable; iterator chains
// over zipped slices would hide the maths.
#![allow(clippy::needless_range_loop)]

mod decode;
mod encode;
mod error;
mod grid;
mod hermite;
mod keep_within;
mod limits;
mod linalg;
mod model;
pub mod profiles;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
mod response;
mod screen;
mod settings;
mod types;
pub mod warp;

pub use decode::{DecodeOptions, DecodeScratch, Decoder, SampleMut};
pub use encode::{EndCorrection, EndState};
pub use error::Error;
pub use limits::{CorrectionMetric, LimitCorrection, LimitScratch, NodeBound, PathLimits};
pub use model::Dmp;
pub use settings::{Centres, FitMethod, FitSettings, Phase, RowScale, Settings, TimeScale};
pub use tomp_traj::SampledTrajectory;
pub use types::{Demo, Primitive, Trajectory, Weights};
pub use warp::{TimeWarp, WarpSegment};
