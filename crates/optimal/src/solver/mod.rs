//! The SQP solver: its workspace, entry points and outcome types. See the crate docs for the
//! formulation. The work is split by responsibility:
//! - [`sqp`]: one attempt of the SQP loop (globalisation, convergence, refinement);
//! - [`transcription`]: the decision variables, objective, constraint violation, linearisation and
//!   QP assembly, the initial guesses and the physical trajectory;
//! - [`qp`]: the QP subproblem on either backend (structured band IPM or Clarabel);
//! - [`verify`]: the sampled check of a trajectory against the limits and the local tightening.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

#[cfg(feature = "clarabel")]
mod clarabel_qp;
mod friction;
mod moving;
mod qp;
mod sqp;
mod transcription;
mod verify;

use crate::reduced::Reduced;
use crate::start::validate_start;
use crate::{FrictionModel, OptimalError, RobotDynamics, Settings, StartState, Trajectory};
use qp::Assembled;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use transcription::{min_jerk_shape, start_responses};

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// Converged, and the 1 kHz check of torque, velocity, jerk and position passed.
    Solved,
    /// The iteration or refinement budget ran out; the trajectory is the last iterate.
    MaxIterations,
    /// No motion exists under the limits (for example the robot cannot hold the payload
    /// against gravity at the start or goal), or no feasible starting duration was found.
    Infeasible,
    /// The QP solver failed or produced non-finite values.
    NumericalError,
}

/// The sampled check of a trajectory against the limits (all utilisations are ratios).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// `max |τ_j| / τ_max,j` over the samples, against the unscaled limits.
    pub peak_torque_utilization: f64,
    /// `max |τ_j| / (s τ_max,j)`: against the limits the solver was asked to respect.
    pub peak_scaled_torque_utilization: f64,
    /// Joint with the largest torque utilisation.
    pub worst_torque_joint: usize,
    /// `max |qd_j| / v_max,j` over the samples.
    pub peak_velocity_utilization: f64,
    /// `max |jerk_j| / jerk_max,j` over the intervals.
    pub peak_jerk_utilization: f64,
    /// Smallest distance to a position limit over the samples (rad or m); negative if violated.
    pub min_position_margin: f64,
    /// Number of sampled points.
    pub samples: usize,
    /// Whether every utilisation is at most `check_tolerance` and every margin non-negative.
    pub passed: bool,
    /// The friction physics the torques were checked with ([`RobotDynamics::friction_model`]).
    #[serde(default)]
    pub friction: FrictionModel,
    /// Check rate `1 / check_dt` (Hz); interval midpoints, velocity extrema and both sides of
    /// every velocity reversal are checked on top of these samples.
    #[serde(default)]
    pub rate_hz: f64,
}

/// The result of one solve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// The trajectory (the last iterate unless `Solved`).
    pub trajectory: Trajectory,
    /// SQP iterations (QP solves) over all attempts.
    pub iterations: usize,
    /// Sampled-check refinements performed in the final attempt.
    pub refinements: usize,
    /// Attempts made (1 + retries used).
    pub attempts: usize,
    /// Largest scaled constraint violation at the knots (fraction of a limit or of the motion).
    pub constraint_violation: f64,
    /// Stationarity residual `‖ρ W² d‖_∞` of the last QP (the proximal term's gradient).
    pub optimality_residual: f64,
    /// The 1 kHz check of the returned trajectory.
    pub check: Check,
    /// Wall time of the whole solve (s).
    pub solve_time: f64,
    /// Wall time spent inside the QP solver (s).
    pub qp_time: f64,
    /// Human-readable reason when not `Solved` (empty otherwise).
    pub message: String,
}

/// Per-thread solver workspace: all buffers, the QP pattern and the Clarabel solver, reused
/// across solves with the same joint count and number of intervals.
pub struct Workspace {
    nv: usize,
    big_n: usize,
    nz: usize,
    m_eq: usize,
    m: usize,
    r_t: usize,
    r_pos: usize,
    r_vel: usize,
    /// First row of the velocity limits at the intervals' midpoints.
    r_vel_inner: usize,
    r_jerk: usize,
    r_tau: usize,
    // problem constants of the current query
    q_start: Vec<f64>,
    /// Start velocity and acceleration (zero for a rest-to-rest query), nv each.
    qd_start: Vec<f64>,
    qdd_start: Vec<f64>,
    /// Whether the query starts in motion: the start rows then depend on `u` (see the crate
    /// docs, "Moving start"); a query at rest takes the rest-to-rest path and QP pattern.
    moving: bool,
    /// Whether the assembled QP pattern (and the Clarabel solver) is the moving-start one.
    pattern_moving: bool,
    /// The start rows' linearisation at the current `u0`, per joint
    /// `(v'_0, dv'_0/du, a'_0, da'_0/du)`, 4 nv.
    start_lin: Vec<f64>,
    dq: Vec<f64>,
    qs: f64,
    tref: f64,
    vmax: Vec<f64>,
    tmax: Vec<f64>,
    jmax: Vec<f64>,
    /// Per-joint weight of the jerk regulariser on `Σ_k (Δa'_{k,j})²` (see the crate docs).
    wj: Vec<f64>,
    // refinement state, (N + 1) * nv
    tau_fac: Vec<f64>,
    /// Exact torque utilisation at each knot in the last sampled check, (N + 1) * nv.
    knot_util: Vec<f64>,
    vel_fac: Vec<f64>,
    pos_lo: Vec<f64>,
    pos_hi: Vec<f64>,
    // iterates
    z: Vec<f64>,
    z_try: Vec<f64>,
    d: Vec<f64>,
    w2: Vec<f64>,
    // linearisation, (N + 1) * nv and (N + 1) * nv * nv
    tau: Vec<f64>,
    /// Half-width `c w(q̇)` of the Coulomb bound at each interior knot, (N + 1) * nv (N·m).
    tau_w: Vec<f64>,
    /// Coulomb torques of the model, nv (zeros if none), and the bound's window (rad/s).
    coulomb: Vec<f64>,
    fric_eps: f64,
    jq: Vec<f64>,
    jqd: Vec<f64>,
    jqdd: Vec<f64>,
    // QP data
    a: Assembled,
    p: Assembled,
    qv: Vec<f64>,
    b: Vec<f64>,
    /// The Clarabel backend, created by its first QP.
    #[cfg(feature = "clarabel")]
    clarabel: Option<Box<clarabel_qp::Backend>>,
    reduced: Reduced,
    qp_iters: usize,
    /// Test hook: solve every QP with both backends at tight tolerances and record the largest
    /// differences per QP: primal (scaled units), multipliers (relative to the largest), QP
    /// objective (relative) and time variable `u` (relative).
    #[cfg(test)]
    cross_check: Option<Vec<[f64; 4]>>,
    qp_x: Vec<f64>,
    qp_z: Vec<f64>,
    // scratch of length nv
    s_q: Vec<f64>,
    s_qd: Vec<f64>,
    s_qdd: Vec<f64>,
    s_tau: Vec<f64>,
    // min-jerk shape on the grid, N + 1 (jerk: N)
    shape: [Vec<f64>; 4],
    /// Least-norm-jerk responses to a unit start velocity and a unit start acceleration (no
    /// net displacement, ending at rest), position, velocity, acceleration and jerk like `shape`.
    start_shapes: [[Vec<f64>; 4]; 2],
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("nv", &self.nv)
            .field("intervals", &self.big_n)
            .finish()
    }
}

const KINDS: usize = 3;

impl Workspace {
    /// A workspace for `nv` joints and `settings.intervals` intervals.
    pub fn new(nv: usize, settings: &Settings) -> Self {
        let n = nv;
        let big_n = settings.intervals.max(2);
        let nz = 1 + (big_n + 1) * KINDS * n;
        let m_eq = 6 * n + 2 * n * big_n;
        let r_t = m_eq;
        let r_pos = r_t + 2;
        let r_vel = r_pos + 2 * n * (big_n - 1);
        let r_vel_inner = r_vel + 2 * n * (big_n - 1);
        let r_jerk = r_vel_inner + 2 * n * big_n;
        let r_tau = r_jerk + 2 * n * big_n;
        let m = r_tau + 2 * n * (big_n - 1);
        let kn = (big_n + 1) * n;
        Self {
            nv,
            big_n,
            nz,
            m_eq,
            m,
            r_t,
            r_pos,
            r_vel,
            r_vel_inner,
            r_jerk,
            r_tau,
            q_start: vec![0.0; n],
            qd_start: vec![0.0; n],
            qdd_start: vec![0.0; n],
            moving: false,
            pattern_moving: false,
            start_lin: vec![0.0; 4 * n],
            dq: vec![0.0; n],
            qs: 1.0,
            tref: 1.0,
            vmax: vec![0.0; n],
            tmax: vec![0.0; n],
            jmax: vec![0.0; n],
            wj: vec![0.0; n],
            tau_fac: vec![1.0; kn],
            knot_util: vec![0.0; kn],
            vel_fac: vec![1.0; kn],
            pos_lo: vec![0.0; kn],
            pos_hi: vec![0.0; kn],
            z: vec![0.0; nz],
            z_try: vec![0.0; nz],
            d: vec![0.0; nz],
            w2: vec![0.0; nz],
            tau: vec![0.0; kn],
            tau_w: vec![0.0; kn],
            coulomb: vec![0.0; n],
            fric_eps: settings.friction_window,
            jq: vec![0.0; kn * n],
            jqd: vec![0.0; kn * n],
            jqdd: vec![0.0; kn * n],
            a: Assembled::new(m, nz),
            p: Assembled::new(nz, nz),
            qv: vec![0.0; nz],
            b: vec![0.0; m],
            #[cfg(feature = "clarabel")]
            clarabel: None,
            reduced: Reduced::default(),
            qp_iters: 0,
            #[cfg(test)]
            cross_check: None,
            qp_x: vec![0.0; nz],
            qp_z: vec![0.0; m],
            s_q: vec![0.0; n],
            s_qd: vec![0.0; n],
            s_qdd: vec![0.0; n],
            s_tau: vec![0.0; n],
            shape: min_jerk_shape(big_n),
            start_shapes: start_responses(big_n),
        }
    }

    /// Number of QP variables and constraint rows (for diagnostics and benchmarks).
    pub fn qp_size(&self) -> (usize, usize) {
        (self.nz, self.m)
    }

    #[inline]
    fn ix(&self, k: usize, kind: usize, j: usize) -> usize {
        1 + k * KINDS * self.nv + kind * self.nv + j
    }

    /// Solves from the robust initial guess (time-scaled minimum-jerk straight line), rest to
    /// rest.
    pub fn solve<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        self.solve_impl(dynamics, q_start, None, q_goal, None, settings)
    }

    /// Solves warm-started from `guess` (any trajectory from `q_start` to `q_goal`; it is
    /// resampled on this solver's knots). Falls back to the robust guess on retries.
    pub fn solve_from<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        q_goal: &[f64],
        guess: &Trajectory,
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        self.solve_impl(dynamics, q_start, None, q_goal, Some(guess), settings)
    }

    /// Solves from a start in motion (`start.qd`, `start.qdd` within the limits) to rest at
    /// `q_goal`, from the robust initial guess. A start at rest is exactly [`Workspace::solve`].
    /// Starts that no motion within the kinematic limits can follow are refused with an error
    /// naming the joint ([`OptimalError::StartVelocityOverLimit`],
    /// [`OptimalError::StartVelocityPeak`], [`OptimalError::StartCannotStop`],
    /// [`OptimalError::OutsideLimits`]); every other start is solved, and the status says
    /// what happened (`Infeasible` where the torque limits make it impossible).
    pub fn solve_state<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        start: &StartState,
        q_goal: &[f64],
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        self.solve_state_impl(dynamics, start, q_goal, None, settings)
    }

    /// [`Workspace::solve_state`] warm-started from `guess`, which must start in `start`'s state
    /// (position, velocity and acceleration at time 0, to 1e-6 relative; else
    /// [`OptimalError::GuessStartMismatch`]).
    pub fn solve_state_from<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        start: &StartState,
        q_goal: &[f64],
        guess: &Trajectory,
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        self.solve_state_impl(dynamics, start, q_goal, Some(guess), settings)
    }

    fn solve_state_impl<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        start: &StartState,
        q_goal: &[f64],
        guess: Option<&Trajectory>,
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        settings.validate(dynamics.nv())?;
        validate_problem(dynamics, start.q, q_goal)?;
        validate_start(dynamics, start, |j| settings.jerk_limit_of(j))?;
        if start.is_at_rest() {
            return self.solve_impl(dynamics, start.q, None, q_goal, guess, settings);
        }
        if let Some(g) = guess {
            guess_starts_in(g, start)?;
        }
        self.solve_impl(
            dynamics,
            start.q,
            Some((start.qd, start.qdd)),
            q_goal,
            guess,
            settings,
        )
    }

    fn solve_impl<D: RobotDynamics + ?Sized>(
        &mut self,
        dynamics: &mut D,
        q_start: &[f64],
        motion: Option<(&[f64], &[f64])>,
        q_goal: &[f64],
        guess: Option<&Trajectory>,
        settings: &Settings,
    ) -> Result<Solution, OptimalError> {
        let started = Instant::now();
        let n = dynamics.nv();
        settings.validate(n)?;
        validate_problem(dynamics, q_start, q_goal)?;
        if n != self.nv || settings.intervals != self.big_n {
            *self = Workspace::new(n, settings);
        }
        self.set_start_motion(motion);
        let mut total_iter = 0;
        let mut qp_time = 0.0;
        let mut last: Option<Solution> = None;
        for attempt in 0..=settings.retries {
            let g = if attempt == 0 { guess } else { None };
            let mut sol = self.attempt(
                dynamics,
                q_start,
                q_goal,
                g,
                settings,
                attempt,
                &mut qp_time,
            )?;
            total_iter += sol.iterations;
            sol.iterations = total_iter;
            sol.attempts = attempt + 1;
            sol.qp_time = qp_time;
            sol.solve_time = started.elapsed().as_secs_f64();
            let stop = matches!(sol.status, Status::Solved | Status::Infeasible);
            if settings.verbose {
                eprintln!(
                    "attempt {attempt}: {:?} after {} iterations, {} refinements: {}",
                    sol.status, sol.iterations, sol.refinements, sol.message
                );
            }
            last = Some(sol);
            if stop {
                break;
            }
        }
        Ok(last.expect("at least one attempt"))
    }
}

impl Workspace {
    /// Loads the start velocity and acceleration (zero without `motion`) and switches the QP
    /// pattern between the rest-to-rest and the moving-start one when it changes.
    fn set_start_motion(&mut self, motion: Option<(&[f64], &[f64])>) {
        match motion {
            Some((qd, qdd)) => {
                self.qd_start.copy_from_slice(qd);
                self.qdd_start.copy_from_slice(qdd);
            }
            None => {
                self.qd_start.fill(0.0);
                self.qdd_start.fill(0.0);
            }
        }
        self.moving = motion.is_some();
        if self.moving != self.pattern_moving {
            // The start rows gain (or lose) their u entries: a new pattern for both backends.
            self.a = Assembled::new(self.m, self.nz);
            #[cfg(feature = "clarabel")]
            {
                self.clarabel = None;
            }
            self.pattern_moving = self.moving;
        }
    }
}

/// A moving start's warm start must begin in the start state.
fn guess_starts_in(g: &Trajectory, start: &StartState) -> Result<(), OptimalError> {
    let n = start.q.len();
    if g.dof != n || g.q.len() < n || g.qd.len() < n || g.qdd.len() < n {
        return Err(OptimalError::DimensionMismatch {
            what: "guess",
            expected: n,
            got: g.dof,
        });
    }
    for (what, have, want) in [
        ("position", &g.q[..n], start.q),
        ("velocity", &g.qd[..n], start.qd),
        ("acceleration", &g.qdd[..n], start.qdd),
    ] {
        for joint in 0..n {
            let (value, expected) = (have[joint], want[joint]);
            if (value - expected).abs() > 1e-6 * expected.abs().max(1.0) {
                return Err(OptimalError::GuessStartMismatch {
                    what,
                    joint,
                    value,
                    expected,
                });
            }
        }
    }
    Ok(())
}

/// Input checks shared by every entry point.
pub(crate) fn validate_problem<D: RobotDynamics + ?Sized>(
    dynamics: &D,
    q_start: &[f64],
    q_goal: &[f64],
) -> Result<(), OptimalError> {
    let n = dynamics.nv();
    for (what, v) in [("q_start", q_start), ("q_goal", q_goal)] {
        OptimalError::check_vector(what, v, n)?;
    }
    let (lo, up, vl, el) = (
        dynamics.lower(),
        dynamics.upper(),
        dynamics.velocity_limit(),
        dynamics.effort_limit(),
    );
    for (what, v) in [
        ("lower limit", lo),
        ("upper limit", up),
        ("velocity limit", vl),
        ("effort limit", el),
    ] {
        if v.len() != n {
            return Err(OptimalError::DimensionMismatch {
                what: "model limits",
                expected: n,
                got: v.len(),
            });
        }
        for (joint, x) in v.iter().enumerate() {
            let bad = match what {
                "velocity limit" | "effort limit" => !(x.is_finite() && *x > 0.0),
                _ => x.is_nan(),
            };
            if bad {
                return Err(OptimalError::InvalidModel {
                    joint,
                    what,
                    value: *x,
                });
            }
        }
    }
    for j in 0..n {
        if lo[j] > up[j] {
            return Err(OptimalError::InvalidModel {
                joint: j,
                what: "position range",
                value: lo[j] - up[j],
            });
        }
        for (what, v) in [("q_start", q_start), ("q_goal", q_goal)] {
            if v[j] < lo[j] || v[j] > up[j] {
                return Err(OptimalError::OutsideLimits {
                    what,
                    joint: j,
                    value: v[j],
                    lower: lo[j],
                    upper: up[j],
                });
            }
        }
    }
    Ok(())
}
