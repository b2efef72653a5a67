//! Settings of the planner: plain data with documented defaults and a `validate()`.

use crate::error::PlanError;
use serde::{Deserialize, Serialize};

/// How novelty (distance from the training data) is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NoveltyMode {
    /// Not measured ([`crate::PlanOutput::novelty`] is NaN).
    Off,
    /// \(1 - \max_a k(x, z_a)/s_f^2\) over the inducing points \(z_a\), read from the kernel
    /// vector the GP mean computes anyway (one max over m values). Default.
    KernelProxy,
    /// The kernel proxy plus the GP's predictive variance of the duration
    /// ([`crate::PlanOutput::duration_std`]); needs a model trained with
    /// `tomp_pipeline::TrainSettings::keep_variance`; costs \(O(m^2)\) per plan (slow at m = 8500).
    Variance,
}

/// Settings of [`crate::Planner`]. Plain data; check with [`PlanSettings::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    /// Allowed torque violation: every |tau_j| <= (1 + margin) tau_max_j (dimensionless, >= 0).
    /// Default 0.05 (the paper's 5%).
    pub torque_margin: f64,
    /// Largest time scaling (prolongation factor, >= 1) before giving up with
    /// [`PlanError::Infeasible`]. Default 3.
    pub max_time_scaling: f64,
    /// Relative tolerance of the time-scaling search (> 0). Default 1e-3.
    pub scaling_tolerance: f64,
    /// Inputs outside the training range by more than `range_tolerance` times the range are
    /// errors ([`PlanError::OutsideTrainingRange`]) instead of warnings. Default `false`.
    pub out_of_range_is_error: bool,
    /// Slack on the training range, as a fraction of each input's range (>= 0). Default 0.01.
    /// The slack of an input is the larger of this fraction and the model's tolerance of that
    /// input ([`crate::TrainedModel::input_tolerance`]). The payload is checked like the joints.
    pub range_tolerance: f64,
    /// Novelty measurement. Default [`NoveltyMode::KernelProxy`].
    pub novelty: NoveltyMode,
    /// Novelty above this (in [0, 1]) is flagged. Default 0.5 (the nearest inducing point has a
    /// kernel correlation below 0.5).
    pub novelty_threshold: f64,
    /// High novelty is an error ([`PlanError::Novel`]) instead of a warning. Default `false`.
    pub novelty_is_error: bool,
    /// Largest |q(T) - q_goal| accepted (rad, > 0). Default 1e-4.
    pub end_position_tolerance: f64,
    /// Largest |qd(T)| accepted (rad/s, > 0). Default 1e-3.
    pub end_velocity_tolerance: f64,
    /// Largest excursion of the predicted path beyond a joint's position limits that the planner
    /// corrects (rad, >= 0; 0 disables): the weights of that joint are changed by the smallest
    /// change (acceleration norm) that pulls the path back inside (with a 1 mrad guard) and
    /// keeps the end state ([`tomp_dmp3::Dmp::keep_within_with`]); larger excursions are
    /// [`PlanError::JointLimit`]. Default 0.2 (with the acceleration-norm correction, 0.05 refused 14
    /// of the 2,025 4.1 test queries and 0.1 none, at the same mean and worst sub-optimality; 0.1
    /// still refused 2 of the 2,025 4.2 queries, 0.114 and 0.164 rad over, which 0.2 plans at 1.6
    /// and 2.2 % sub-optimality).
    #[serde(default = "max_correction")]
    pub max_limit_correction: f64,
    /// Largest relative overshoot of a velocity limit by the predicted path (at tau = 1) that the
    /// planner removes by changing the weights instead of slowing the whole motion (>= 0; 0
    /// disables): time-optimal motions cruise at a speed limit, and a prediction a few percent
    /// over it would otherwise be prolonged by that factor from start to end. The speed is
    /// capped at `(1 - 2e-3) qd_max` by the smallest weight change that keeps the end state
    /// ([`tomp_dmp3::Dmp::keep_within`]); the distance is covered in the same time, so the speed
    /// rises elsewhere and the torque check that follows decides. Larger overshoots are left to
    /// the time scaling. Default 0.5: predictions of the shipped models overshoot a speed limit
    /// by up to tens of percent, and prolonging a whole motion by such an overshoot costs more
    /// than the correction (BENCHMARKS.md, "Corrections", the speed correction's range); 0.4 and
    /// 1 give the same plans.
    #[serde(default = "max_speed_correction")]
    pub max_speed_correction: f64,
    /// Largest relative torque excess over the time-scaling goal (`1 + torque_margin`, or
    /// `target_utilization` with [`TimeScaling::ToLimit`]) that the planner first tries to
    /// remove by changing the weights (>= 0; 0 disables): at every sample over the goal the
    /// torque is linearised as `M_jj(q) Delta qdd_j`, giving an acceleration bound there, and the
    /// smallest acceleration-norm weight change meets those bounds with the end state, the
    /// duration, the joint limits and the speed limits kept (two passes, each re-decoded and
    /// checked with full RNEA; a change that does not lower the peak is undone). What is left is
    /// removed by the time scaling as before. A torque-limited time-optimal motion saturates one
    /// joint at a time, so a predicted spike on a joint with slack elsewhere costs a uniform
    /// slow-down of the whole motion otherwise. Default 1 (twice the goal). Measured on the
    /// 2,025 test queries of each shipped model: 0.5 left 6 of the 4.1 model's plans and 5 of
    /// the UR5e cell's to the slow-down (8-25 % sub-optimal, e.g. after a path correction that
    /// left the torque 1.58x over); from 0.8 up the same plans: 4.1 mean sub-optimality 0.886 ->
    /// 0.844 % (worst 25.3 -> 19.5 %), UR5e 1.747 -> 1.739 % (one of the five longer, 2.0 ->
    /// 11.3 %), demo unchanged; the 11 plans take 4.8-5.0 M instructions on average instead of
    /// 2.7-3.6 M, the slowest plans are not among them.
    #[serde(default = "max_torque_correction")]
    pub max_torque_correction: f64,
    /// The GP mean reads single-precision copies of its weights (f32 partial sums, f64
    /// accumulation): the m x k product is bound by memory bandwidth and f32 halves the bytes.
    /// Measured on the 4.1 model (m = 8,500, k = 92): plan CPU time 599 -> 498 µs median, planned
    /// durations changed by at most 2e-4 relative (below `scaling_tolerance`); every plan is
    /// checked with the f64 dynamics either way. Default `true`.
    #[serde(default = "yes")]
    pub single_precision_weights: bool,
    /// Ramp duration (s, >= 0; 0 disables) of the local slow-down: with [`TimeScaling::Prolong`],
    /// a plan still over the torque or speed limits after the corrections is first slowed
    /// down only where it is over (a stretch of the time that rises and falls over this many
    /// seconds on each side, see `tomp_dmp3::warp`), and uniformly only if that is not enough.
    /// Default 0.05.
    #[serde(default = "slowdown_ramp")]
    pub slowdown_ramp: f64,
    /// What the time scaling aims for. Default [`TimeScaling::Prolong`] (the paper's rule).
    #[serde(default)]
    pub time_scaling: TimeScaling,
    /// With [`TimeScaling::ToLimit`]: the peak torque utilisation aimed at (in (0, 1 + margin]).
    /// Default 1 (the nominal limits).
    #[serde(default = "one")]
    pub target_utilization: f64,
    /// With [`TimeScaling::ToLimit`]: the smallest time-scaling factor (speed-up bound, in
    /// (0, 1]). Default 0.8.
    #[serde(default = "min_scaling")]
    pub min_time_scaling: f64,
    /// What happens when the learned plan cannot be trusted (an input outside the training
    /// range, novelty above the threshold) or is refused (a path too far over a joint limit, no
    /// admissible time scaling, a bad prediction). Default [`Fallback::Optimal`].
    #[serde(default)]
    pub fallback: Fallback,
    /// Settings of the optimal planner the fallback runs (the robot's nominal limits: keep
    /// `torque_scale` 1). Default `tomp_optimal::Settings::default()`, the fast preset (32
    /// intervals): about a third of the accurate preset's CPU time (median 21-35 ms against
    /// 75-127 ms on random workspace motions of the fixture robots, BENCHMARKS.md), for motions up
    /// to a few percent slower where the velocity limits bind.
    #[serde(default)]
    pub fallback_settings: tomp_optimal::Settings,
    /// A joint whose start and goal differ by at most this (rad, >= 0) stays exactly still; when
    /// every joint does, the plan is a single sample at rest (duration 0). Default 1e-9.
    #[serde(default = "still_tolerance")]
    pub still_tolerance: f64,
    /// Hold a joint whose start is its goal in a moving plan (its DMP³ weights zeroed: the
    /// joint stays still, or creeps from its start to its goal when they differ by up to
    /// [`PlanSettings::hold_still_tolerance`]). A time-optimal motion may swing such a joint out
    /// and back to use the dynamic coupling: in the IRB 1100 demo the optimal planner moves
    /// axis 4 (start = goal = 0) by up to 0.3 rad at 4 rad/s, and holding it still cost 0.11
    /// points of mean sub-optimality (0.70 -> 0.81 %) there. `false` plans such joints as
    /// predicted. Default `true`.
    #[serde(default = "yes")]
    pub hold_still_joints: bool,
    /// A joint whose start and goal differ by at most this (rad, >= 0) is held by
    /// [`PlanSettings::hold_still_joints`]. A start read from encoders is never exactly the goal
    /// of a joint the cell does not move: with a tolerance of zero, an encoder's noise of 1e-5
    /// rad would switch such a joint from held to swung and change the plan by percent. Held,
    /// the plan changes continuously with the noise. Default 1e-3.
    #[serde(default = "hold_still_tolerance")]
    pub hold_still_tolerance: f64,
    /// Rate (Hz) at which every plan is checked besides its output samples: torque (full RNEA,
    /// exact friction, the whole payload), velocity and position at the states a controller
    /// interpolating the samples at this rate commands (quintic interpolation, as
    /// [`crate::Trajectory::at_time`]); a peak between samples raises the time scaling. Robot
    /// controllers take set-points at 1 kHz (Franka), 500 Hz (UR), 250 Hz (ABB EGM, KUKA RSI).
    /// 0 checks the output samples only. Default 1000.
    #[serde(default = "check_rate")]
    pub check_rate_hz: f64,
}

fn check_rate() -> f64 {
    1000.0
}

/// What the planner does with a query whose learned plan cannot be trusted or was refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// Solve it with the optimal planner (warm-started from the prediction when there is one),
    /// check that motion like any other, and return it with [`crate::Source::Optimal`] and the
    /// reason (tens to hundreds of ms instead of under one).
    #[default]
    Optimal,
    /// Return the error that names the reason; never a motion of unknown quality.
    Refuse,
    /// Return the learned plan with its warnings (refusals stay errors): what the planner did
    /// before the fallback existed, for measuring raw predictions.
    Warn,
}

fn still_tolerance() -> f64 {
    1e-9
}

fn hold_still_tolerance() -> f64 {
    1e-3
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

fn min_scaling() -> f64 {
    0.8
}

fn max_correction() -> f64 {
    0.2
}

fn max_speed_correction() -> f64 {
    0.5
}

fn max_torque_correction() -> f64 {
    1.0
}

fn slowdown_ramp() -> f64 {
    0.05
}

/// The time-scaling rule of [`crate::Planner::plan`]. Time scaling `t -> s t` keeps the path and scales
/// the inertial and Coriolis torques by `1/s^2`; gravity does not scale and friction follows the
/// velocity `qd/s`, so the planner evaluates the exact torque split at each candidate `s`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TimeScaling {
    /// Slow the prediction down only when it is over `1 + torque_margin` (or a velocity
    /// limit), to the smallest factor that brings it within (the paper's "prolong").
    #[default]
    Prolong,
    /// Scale the prediction both ways so that its peak utilisation is `target_utilization`:
    /// slower when over it, faster (down to `min_time_scaling`) when under it. A model trained
    /// on backed-off ground truth predicts motions a few percent slower than the limits allow;
    /// this gives the time back while never exceeding `1 + torque_margin`.
    ToLimit,
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self {
            torque_margin: 0.05,
            max_time_scaling: 3.0,
            scaling_tolerance: 1e-3,
            out_of_range_is_error: false,
            range_tolerance: 0.01,
            novelty: NoveltyMode::KernelProxy,
            novelty_threshold: 0.5,
            novelty_is_error: false,
            end_position_tolerance: 1e-4,
            end_velocity_tolerance: 1e-3,
            max_limit_correction: 0.2,
            max_speed_correction: max_speed_correction(),
            max_torque_correction: max_torque_correction(),
            slowdown_ramp: 0.05,
            single_precision_weights: true,
            time_scaling: TimeScaling::Prolong,
            target_utilization: 1.0,
            min_time_scaling: 0.8,
            fallback: Fallback::Optimal,
            fallback_settings: tomp_optimal::Settings::default(),
            still_tolerance: still_tolerance(),
            hold_still_joints: true,
            hold_still_tolerance: hold_still_tolerance(),
            check_rate_hz: check_rate(),
        }
    }
}

impl PlanSettings {
    /// Rejects nonsense.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |name, reason: &str| {
            Err(PlanError::Setting {
                name,
                reason: reason.into(),
            })
        };
        if !(self.torque_margin.is_finite() && self.torque_margin >= 0.0) {
            return bad("torque_margin", "must be finite and >= 0");
        }
        if !(self.max_time_scaling.is_finite() && self.max_time_scaling >= 1.0) {
            return bad("max_time_scaling", "must be finite and >= 1");
        }
        if !(self.scaling_tolerance > 0.0 && self.scaling_tolerance < 0.5) {
            return bad("scaling_tolerance", "must be in (0, 0.5)");
        }
        if !(self.range_tolerance.is_finite() && self.range_tolerance >= 0.0) {
            return bad("range_tolerance", "must be finite and >= 0");
        }
        if !(0.0..=1.0).contains(&self.novelty_threshold) {
            return bad("novelty_threshold", "must be in [0, 1]");
        }
        if !(self.end_position_tolerance > 0.0 && self.end_velocity_tolerance > 0.0) {
            return bad("end_*_tolerance", "must be > 0");
        }
        if !(self.target_utilization > 0.0 && self.target_utilization <= 1.0 + self.torque_margin) {
            return bad("target_utilization", "must be in (0, 1 + torque_margin]");
        }
        if !(self.max_limit_correction.is_finite() && self.max_limit_correction >= 0.0) {
            return bad("max_limit_correction", "must be finite and >= 0");
        }
        if !(self.max_speed_correction.is_finite() && self.max_speed_correction >= 0.0) {
            return bad("max_speed_correction", "must be finite and >= 0");
        }
        if !(self.max_torque_correction.is_finite() && self.max_torque_correction >= 0.0) {
            return bad("max_torque_correction", "must be finite and >= 0");
        }
        if !(self.slowdown_ramp.is_finite() && self.slowdown_ramp >= 0.0) {
            return bad("slowdown_ramp", "must be finite and >= 0");
        }
        if !(self.min_time_scaling > 0.0 && self.min_time_scaling <= 1.0) {
            return bad("min_time_scaling", "must be in (0, 1]");
        }
        if !(self.check_rate_hz.is_finite()
            && self.check_rate_hz >= 0.0
            && self.check_rate_hz <= 1e5)
        {
            return bad("check_rate_hz", "must be in [0, 100000] Hz");
        }
        if !(self.still_tolerance.is_finite() && self.still_tolerance >= 0.0) {
            return bad("still_tolerance", "must be finite and >= 0");
        }
        if !(self.hold_still_tolerance.is_finite() && self.hold_still_tolerance >= 0.0) {
            return bad("hold_still_tolerance", "must be finite and >= 0");
        }
        Ok(())
    }
}
