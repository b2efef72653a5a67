//! The online planner: predict, correct, decode, torque-check, prolong.

use crate::error::PlanError;
use crate::file::ModelHeader;
use crate::model::TrainedModel;
use crate::scaling::TorqueSplit;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;
use tomp_dmp3::{
    CorrectionMetric, DecodeOptions, Dmp, LimitScratch, NodeBound, PathLimits, Primitive, Weights,
};
use tomp_dynamics::{Data, Friction, Model};
use tomp_sgpr::PredictScratch;

/// How novelty (distance from the training data) is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NoveltyMode {
    /// Not measured ([`PlanOutput::novelty`] is NaN).
    Off,
    /// \(1 - \max_a k(x, z_a)/s_f^2\) over the inducing points \(z_a\), read from the kernel
    /// vector the GP mean computes anyway (one max over m values). Default.
    KernelProxy,
    /// The kernel proxy plus the GP's predictive variance of the duration
    /// ([`PlanOutput::duration_std`]); needs a model trained with
    /// [`crate::TrainSettings::keep_variance`]; costs \(O(m^2)\) per plan (slow at m = 8500).
    Variance,
}

/// Settings of [`Planner`]. Plain data; check with [`PlanSettings::validate`].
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
    /// The payload range is always a hard limit (with this slack).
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
    /// the time scaling. Default 0.15.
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
    /// slow-down of the whole motion otherwise. Default 0.5.
    #[serde(default = "max_torque_correction")]
    pub max_torque_correction: f64,
    /// The GP mean reads single-precision copies of its weights (f32 partial sums, f64
    /// accumulation): the m x k product is bound by memory bandwidth and f32 halves the bytes.
    /// Measured on the 4.1 model (m = 8,500, k = 92): plan CPU time 599 -> 498 µs median, planned
    /// durations changed by at most 2e-4 relative (below `scaling_tolerance`); every plan is
    /// checked with the f64 dynamics either way. Default `true`.
    #[serde(default = "yes")]
    pub single_precision_weights: bool,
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
    0.15
}

fn max_torque_correction() -> f64 {
    0.5
}

/// The torque correction aims this far (utilisation) under the time-scaling goal.
const TORQUE_GUARD: f64 = 0.01;

/// Passes of the torque correction.
const TORQUE_PASSES: usize = 2;

/// Relative guard under the velocity limits used by the speed correction.
const SPEED_GUARD: f64 = 2e-3;

/// Active grid nodes per joint the path and speed correction may pin (a speed plateau needs a
/// few dozen; a position excursion a handful).
const CORRECTION_NODES: usize = 24;

/// Guard inside the joint limits used by the path correction (rad).
const LIMIT_GUARD: f64 = 1e-3;

/// The time-scaling rule of [`Planner::plan`]. Time scaling `t -> s t` keeps the path and scales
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
            max_speed_correction: 0.15,
            max_torque_correction: 0.5,
            single_precision_weights: true,
            time_scaling: TimeScaling::Prolong,
            target_utilization: 1.0,
            min_time_scaling: 0.8,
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
        if !(self.min_time_scaling > 0.0 && self.min_time_scaling <= 1.0) {
            return bad("min_time_scaling", "must be in (0, 1]");
        }
        Ok(())
    }
}

/// A planning request: rest-to-rest from `q_start` to `q_goal` carrying `payload` kg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanInput {
    /// Start configuration, length dof (rad).
    pub q_start: Vec<f64>,
    /// Goal configuration, length dof (rad).
    pub q_goal: Vec<f64>,
    /// Payload mass (kg), a point mass at the model's payload centre of mass.
    pub payload: f64,
}

impl PlanInput {
    /// The GP's query vector `x = (q_start, q_goal, payload)`, length `2 dof + 1`.
    pub fn query(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.q_start.len() + self.q_goal.len() + 1);
        x.extend_from_slice(&self.q_start);
        x.extend_from_slice(&self.q_goal);
        x.push(self.payload);
        x
    }
}

/// Non-fatal findings of a plan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Warnings {
    /// Bit k set: input k of x = (q_start, q_goal, payload) was outside the training range
    /// (beyond [`PlanSettings::range_tolerance`]).
    pub outside_training_range: u64,
    /// Novelty above [`PlanSettings::novelty_threshold`].
    pub high_novelty: bool,
    /// The predicted duration was below half the shortest training duration and was raised
    /// to it.
    pub duration_clamped: bool,
}

impl Warnings {
    /// No warning raised.
    pub fn is_empty(&self) -> bool {
        self.outside_training_range == 0 && !self.high_novelty && !self.duration_clamped
    }
}

/// The planned trajectory, sampled at the control rate: sample k at `times[k]` (k dt, and the
/// last exactly at the duration); per-sample arrays are sample-major (`k * dof + j`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Joints.
    pub dof: usize,
    /// Control period (s).
    pub dt: f64,
    /// Sample times, length K (s).
    pub times: Vec<f64>,
    /// Positions, K x dof (rad).
    pub q: Vec<f64>,
    /// Velocities, K x dof (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations, K x dof (rad/s²).
    pub qdd: Vec<f64>,
    /// Jerks, K x dof (rad/s³).
    pub jerk: Vec<f64>,
    /// Joint torques by full RNEA for the requested payload, exact-sign friction, K x dof (N·m).
    pub tau: Vec<f64>,
}

/// One state of a trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Positions (rad).
    pub q: Vec<f64>,
    /// Velocities (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations (rad/s²).
    pub qdd: Vec<f64>,
}

impl Trajectory {
    /// Duration (s): time of the last sample.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// State at time `t` (s; clamped to [0, duration]); allocating convenience over
    /// [`Trajectory::at_time_into`].
    pub fn at_time(&self, t: f64) -> State {
        let n = self.dof;
        let mut s = State {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        self.at_time_into(t, &mut s.q, &mut s.qd, &mut s.qdd);
        s
    }

    /// State at time `t` by quintic Hermite interpolation of the neighbouring samples (matches
    /// position, velocity and acceleration at every sample; between samples the error against
    /// the decoder is O(dt^6) in position). Times outside [0, duration] are clamped (the motion
    /// is at rest there). Slices have length dof. No allocation.
    pub fn at_time_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.dof;
        let k = self.times.len();
        if k == 0 {
            return;
        }
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration())
        };
        // Interval [i, i + 1] containing t.
        let i = match self.times.binary_search_by(|x| x.total_cmp(&t)) {
            Ok(i) => i.min(k.saturating_sub(2)),
            Err(i) => i.saturating_sub(1).min(k.saturating_sub(2)),
        };
        if k == 1 {
            q.copy_from_slice(&self.q[..n]);
            qd.copy_from_slice(&self.qd[..n]);
            qdd.copy_from_slice(&self.qdd[..n]);
            return;
        }
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let h = t1 - t0;
        let s = ((t - t0) / h).clamp(0.0, 1.0);
        let (s2, s3, s4, s5) = (s * s, s * s * s, s * s * s * s, s * s * s * s * s);
        let b = [
            1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
            s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
            0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5,
            10.0 * s3 - 15.0 * s4 + 6.0 * s5,
            -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
            0.5 * s3 - s4 + 0.5 * s5,
        ];
        let d1 = [
            -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
            1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
            s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4,
            30.0 * s2 - 60.0 * s3 + 30.0 * s4,
            -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
            1.5 * s2 - 4.0 * s3 + 2.5 * s4,
        ];
        let d2 = [
            -60.0 * s + 180.0 * s2 - 120.0 * s3,
            -36.0 * s + 96.0 * s2 - 60.0 * s3,
            1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3,
            60.0 * s - 180.0 * s2 + 120.0 * s3,
            -24.0 * s + 84.0 * s2 - 60.0 * s3,
            3.0 * s - 12.0 * s2 + 10.0 * s3,
        ];
        let (a, c) = (i * n, (i + 1) * n);
        for j in 0..n {
            let v = [
                self.q[a + j],
                h * self.qd[a + j],
                h * h * self.qdd[a + j],
                self.q[c + j],
                h * self.qd[c + j],
                h * h * self.qdd[c + j],
            ];
            let dot = |w: &[f64; 6]| w.iter().zip(&v).map(|(x, y)| x * y).sum::<f64>();
            q[j] = dot(&b);
            qd[j] = dot(&d1) / h;
            qdd[j] = dot(&d2) / (h * h);
        }
    }
}

/// Result of a plan (Ruckig's `OutputParameter`): the trajectory and how it was obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanOutput {
    /// The trajectory at the control rate, torques included.
    pub trajectory: Trajectory,
    /// The end-state-corrected primitive the trajectory decodes (at `time_scaling`).
    pub primitive: Primitive,
    /// Duration predicted by the GP (s).
    pub predicted_duration: f64,
    /// Final duration (s) = predicted duration x time scaling.
    pub duration: f64,
    /// Time-scaling factor tau applied (1: as predicted; > 1 prolonged; < 1 sped up, only with
    /// [`TimeScaling::ToLimit`]).
    pub time_scaling: f64,
    /// max over samples and joints of |tau_j| / tau_max_j (1 = at the limit).
    pub peak_torque_utilization: f64,
    /// Joint of the peak torque utilisation.
    pub peak_torque_joint: usize,
    /// max over samples and joints of |qd_j| / qd_max_j.
    pub peak_velocity_utilization: f64,
    /// max_j |q_j(T) - q_goal_j| (rad).
    pub end_position_error: f64,
    /// max_j |qd_j(T)| (rad/s).
    pub end_velocity: f64,
    /// Largest excursion beyond a joint limit that was corrected in the predicted path (rad; 0:
    /// none, see [`PlanSettings::max_limit_correction`]).
    pub limit_correction: f64,
    /// Largest relative overshoot of a velocity limit that was removed from the predicted path
    /// by the weight correction (0.04: the prediction was 4 % over; 0: none, see
    /// [`PlanSettings::max_speed_correction`]).
    #[serde(default)]
    pub speed_correction: f64,
    /// Peak torque utilisation of the predicted path before the torque correction, when the
    /// correction ran (0: it did not, see [`PlanSettings::max_torque_correction`]).
    #[serde(default)]
    pub torque_correction: f64,
    /// Novelty in [0, 1] (NaN with [`NoveltyMode::Off`]).
    pub novelty: f64,
    /// Predictive standard deviation of the duration (s), with [`NoveltyMode::Variance`].
    pub duration_std: Option<f64>,
    /// Non-fatal findings.
    pub warnings: Warnings,
    /// Wall time of the plan (µs).
    pub calculation_duration: f64,
}

impl PlanOutput {
    /// Duration of the trajectory (s).
    pub fn duration(&self) -> f64 {
        self.trajectory.duration()
    }
}

/// Per-thread workspace of [`Planner::plan_into`]; made by [`Planner::scratch`].
#[derive(Clone, Debug)]
pub struct PlanScratch {
    gp: PredictScratch,
    x: Vec<f64>,
    /// GP outputs (weights or scores, then T_f).
    y: Vec<f64>,
    var: Vec<f64>,
    /// Robot with its friction model, payload set per plan.
    full: Model,
    /// Same without friction (for the time-scaling split).
    rigid: Model,
    data: Data,
    split: TorqueSplit,
    dec: tomp_dmp3::Trajectory,
    dec_scratch: tomp_dmp3::DecodeScratch,
    limits: LimitScratch,
    /// Acceleration bounds of the torque correction.
    bounds: Vec<NodeBound>,
    /// Weights before the torque correction (restored if it does not help).
    backup: Vec<f64>,
}

/// The learned planner: one per model, shared by any number of threads (it is `Sync`), each
/// with its own [`PlanScratch`].
#[derive(Clone, Debug)]
pub struct Planner {
    model: TrainedModel,
    robot: Model,
    dmp: Dmp,
    settings: PlanSettings,
    /// Torque limits (N·m); non-positive URDF limits are taken as unlimited.
    tau_max: Vec<f64>,
    /// Velocity limits (rad/s); non-positive URDF limits are taken as unlimited.
    qd_max: Vec<f64>,
    /// Samples to reserve for the longest expected trajectory.
    capacity: usize,
}

fn positive_or_inf(v: &[f64]) -> Vec<f64> {
    v.iter()
        .map(|&x| {
            if x > 0.0 && x.is_finite() {
                x
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

impl Planner {
    /// Loads a model file (see [`TrainedModel::load`]) with default settings.
    pub fn load(path: impl AsRef<Path>) -> Result<Planner, PlanError> {
        let (_, m) = TrainedModel::load(path)?;
        Self::from_trained(m)
    }

    /// Loads a model file and checks that it was trained for the robot whose URDF text is
    /// `urdf` ([`PlanError::RobotMismatch`] otherwise).
    pub fn load_for_robot(path: impl AsRef<Path>, urdf: &str) -> Result<Planner, PlanError> {
        let (h, m): (ModelHeader, TrainedModel) = TrainedModel::load(path)?;
        let expected = crate::file::sha256_hex(urdf);
        if h.urdf_sha256 != expected {
            return Err(PlanError::RobotMismatch {
                what: "model file trained for another robot",
                expected,
                found: h.urdf_sha256,
            });
        }
        Self::from_trained(m)
    }

    /// A planner over a trained model, default settings.
    pub fn from_trained(model: TrainedModel) -> Result<Planner, PlanError> {
        let robot = model.robot.build()?;
        if robot.nv != model.dof {
            return Err(PlanError::Training(format!(
                "model has {} joints, its URDF chain {}",
                model.dof, robot.nv
            )));
        }
        let dmp = Dmp::new(model.dmp)?;
        let settings = PlanSettings::default();
        let capacity = Self::capacity_for(&model, &settings);
        let mut model = model;
        model
            .gp
            .set_single_precision_weights(settings.single_precision_weights);
        Ok(Planner {
            tau_max: positive_or_inf(&robot.effort_limit),
            qd_max: positive_or_inf(&robot.velocity_limit),
            robot,
            dmp,
            settings,
            model,
            capacity,
        })
    }

    fn capacity_for(model: &TrainedModel, s: &PlanSettings) -> usize {
        let longest = 1.5 * model.duration_range.1 * s.max_time_scaling;
        ((longest / model.dt).ceil() as usize + 2).min(1 << 20)
    }

    /// Replaces the settings (validated).
    pub fn with_settings(mut self, settings: PlanSettings) -> Result<Planner, PlanError> {
        settings.validate()?;
        if settings.novelty == NoveltyMode::Variance && !self.model.gp.has_variance() {
            return Err(PlanError::Setting {
                name: "novelty",
                reason: "Variance needs a model trained with keep_variance".into(),
            });
        }
        self.capacity = Self::capacity_for(&self.model, &settings);
        self.model
            .gp
            .set_single_precision_weights(settings.single_precision_weights);
        self.settings = settings;
        Ok(self)
    }

    /// The settings.
    pub fn settings(&self) -> &PlanSettings {
        &self.settings
    }

    /// The trained model.
    pub fn model(&self) -> &TrainedModel {
        &self.model
    }

    /// The robot (no payload).
    pub fn robot(&self) -> &Model {
        &self.robot
    }

    /// The DMP³ codec.
    pub fn dmp(&self) -> &Dmp {
        &self.dmp
    }

    /// Torque limits used (N·m).
    pub fn torque_limits(&self) -> &[f64] {
        &self.tau_max
    }

    /// Velocity limits used (rad/s).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.qd_max
    }

    /// A workspace for one thread, sized for the longest expected trajectory so that
    /// [`Planner::plan_into`] allocates nothing.
    pub fn scratch(&self) -> PlanScratch {
        let d = self.model.dof;
        let din = 2 * d + 1;
        let dout = self.model.gp.n_outputs();
        let cap = self.capacity;
        let mut rigid = self.robot.clone();
        rigid
            .set_friction(Friction::Off)
            .expect("Off is a valid friction model");
        let reserve = |n: usize| Vec::with_capacity(n);
        PlanScratch {
            gp: self.model.gp.scratch(),
            x: vec![0.0; din],
            y: vec![0.0; dout],
            var: vec![0.0; dout],
            data: Data::new(&self.robot),
            full: self.robot.clone(),
            rigid,
            split: TorqueSplit::new(d, cap),
            dec_scratch: tomp_dmp3::DecodeScratch::new(d),
            limits: LimitScratch::with_capacity(self.model.dmp.n_basis, CORRECTION_NODES),
            bounds: Vec::with_capacity(cap * d),
            backup: Vec::with_capacity(d * self.model.dmp.n_basis),
            dec: tomp_dmp3::Trajectory {
                n_joints: d,
                times: reserve(cap),
                q: reserve(cap * d),
                qd: reserve(cap * d),
                qdd: reserve(cap * d),
                jerk: reserve(cap * d),
            },
        }
    }

    /// An output with buffers sized for the longest expected trajectory.
    pub fn output(&self) -> PlanOutput {
        let d = self.model.dof;
        let m = self.model.dmp.n_basis;
        let cap = self.capacity;
        let reserve = |n: usize| Vec::<f64>::with_capacity(n);
        PlanOutput {
            trajectory: Trajectory {
                dof: d,
                dt: self.model.dt,
                times: reserve(cap),
                q: reserve(cap * d),
                qd: reserve(cap * d),
                qdd: reserve(cap * d),
                jerk: reserve(cap * d),
                tau: reserve(cap * d),
            },
            primitive: Primitive {
                duration: 1.0,
                y_init: vec![0.0; d],
                goal: vec![0.0; d],
                weights: Weights::zeros(d, m),
            },
            predicted_duration: f64::NAN,
            duration: f64::NAN,
            time_scaling: 1.0,
            peak_torque_utilization: f64::NAN,
            peak_torque_joint: 0,
            peak_velocity_utilization: f64::NAN,
            end_position_error: f64::NAN,
            end_velocity: f64::NAN,
            limit_correction: 0.0,
            speed_correction: 0.0,
            torque_correction: 0.0,
            novelty: f64::NAN,
            duration_std: None,
            warnings: Warnings::default(),
            calculation_duration: 0.0,
        }
    }

    /// Plans one trajectory (allocating convenience over [`Planner::plan_into`]).
    pub fn plan(&self, input: &PlanInput) -> Result<PlanOutput, PlanError> {
        let mut s = self.scratch();
        let mut out = self.output();
        self.plan_into(input, &mut s, &mut out)?;
        Ok(out)
    }

    fn check_input(&self, input: &PlanInput) -> Result<(), PlanError> {
        let d = self.model.dof;
        for (what, v) in [("q_start", &input.q_start), ("q_goal", &input.q_goal)] {
            if v.len() != d {
                return Err(PlanError::WrongLength {
                    what,
                    expected: d,
                    got: v.len(),
                });
            }
            for (j, &x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(PlanError::NonFinite {
                        what,
                        index: j,
                        value: x,
                    });
                }
                let (lo, hi) = (self.robot.lower[j], self.robot.upper[j]);
                if x < lo || x > hi {
                    return Err(PlanError::JointLimit {
                        what,
                        joint: j,
                        name: self.robot.joint_names[j].clone(),
                        value: x,
                        lower: lo,
                        upper: hi,
                    });
                }
            }
        }
        let mu = input.payload;
        if !mu.is_finite() {
            return Err(PlanError::NonFinite {
                what: "payload",
                index: 0,
                value: mu,
            });
        }
        let (pmin, pmax) = self.model.payload_range;
        let slack = self.settings.range_tolerance * (pmax - pmin) + 1e-9;
        if mu < pmin - slack || mu > pmax + slack || mu < 0.0 {
            return Err(PlanError::PayloadRange {
                value: mu,
                min: pmin,
                max: pmax,
            });
        }
        Ok(())
    }

    /// The worst decoded sample outside the joint limits, as the error to return.
    fn position_violation(&self, s: &PlanScratch) -> Option<PlanError> {
        let d = self.model.dof;
        let k = s.dec.times.len();
        let mut worst: Option<(f64, usize, f64)> = None;
        for i in 0..k {
            for j in 0..d {
                let v = s.dec.q[i * d + j];
                let (lo, hi) = (self.robot.lower[j], self.robot.upper[j]);
                let ex = (lo - v).max(v - hi);
                if ex > 1e-9 && worst.is_none_or(|w| ex > w.0) {
                    worst = Some((ex, j, v));
                }
            }
        }
        worst.map(|(_, j, v)| PlanError::JointLimit {
            what: "trajectory",
            joint: j,
            name: self.robot.joint_names[j].clone(),
            value: v,
            lower: self.robot.lower[j],
            upper: self.robot.upper[j],
        })
    }

    /// Acceleration bounds into `s.bounds`: at every sample where |tau_j| > `target` tau_max_j,
    /// the acceleration of joint j that brings it to the target with the torque linearised as
    /// `M_jj(q) Delta qdd_j` (the other joints' accelerations and the velocity terms held).
    fn torque_bounds(&self, s: &mut PlanScratch, tau: &[f64], target: f64) {
        let d = self.model.dof;
        let k = s.dec.times.len();
        s.bounds.clear();
        let Some(&t_f) = s.dec.times.last() else {
            return;
        };
        if t_f <= 0.0 {
            return;
        }
        for i in 0..k {
            let row = &tau[i * d..(i + 1) * d];
            if !row
                .iter()
                .zip(&self.tau_max)
                .any(|(t, m)| t.abs() > target * m)
            {
                continue;
            }
            let mm = tomp_dynamics::crba(&s.full, &mut s.data, &s.dec.q[i * d..(i + 1) * d]);
            for j in 0..d {
                let (t, lim) = (row[j], target * self.tau_max[j]);
                if t.abs() <= lim || mm[(j, j)] <= 0.0 {
                    continue;
                }
                let a = s.dec.qdd[i * d + j] + (t.signum() * lim - t) / mm[(j, j)];
                let (lower, upper) = if t > 0.0 {
                    (f64::NEG_INFINITY, a)
                } else {
                    (a, f64::INFINITY)
                };
                s.bounds.push(NodeBound {
                    joint: j,
                    s: (s.dec.times[i] / t_f).clamp(0.0, 1.0),
                    derivative: 2,
                    lower,
                    upper,
                });
            }
        }
    }

    /// Peak of |qd_j| / qd_max_j over the decoded samples.
    fn velocity_peak(&self, s: &PlanScratch) -> f64 {
        let d = self.model.dof;
        s.dec
            .qd
            .chunks_exact(d)
            .flat_map(|v| v.iter().zip(&self.qd_max).map(|(v, m)| v.abs() / m))
            .fold(0.0, f64::max)
    }

    /// Full RNEA (friction included) at every sample of `s.dec` into `tau`; returns
    /// (peak torque utilisation, its joint, peak velocity utilisation).
    fn full_check(&self, s: &mut PlanScratch, tau: &mut Vec<f64>) -> (f64, usize, f64) {
        let d = self.model.dof;
        let k = s.dec.times.len();
        tau.clear();
        let (mut peak, mut joint, mut vpeak) = (0.0f64, 0usize, 0.0f64);
        for i in 0..k {
            let r = i * d..(i + 1) * d;
            let t = tomp_dynamics::rnea(
                &s.full,
                &mut s.data,
                &s.dec.q[r.clone()],
                &s.dec.qd[r.clone()],
                &s.dec.qdd[r.clone()],
            );
            for j in 0..d {
                let u = t[j].abs() / self.tau_max[j];
                if u > peak {
                    peak = u;
                    joint = j;
                }
                vpeak = vpeak.max(s.dec.qd[i * d + j].abs() / self.qd_max[j]);
            }
            tau.extend_from_slice(t);
        }
        (peak, joint, vpeak)
    }

    fn decode(&self, prim: &Primitive, tau: f64, s: &mut PlanScratch) -> Result<(), PlanError> {
        let opts = DecodeOptions {
            dt: self.model.dt,
            tau,
            tail: 0.0,
        };
        self.dmp
            .decode_into_with(prim, &opts, &mut s.dec, &mut s.dec_scratch)?;
        Ok(())
    }

    /// Plans into caller-owned buffers. With a scratch from [`Planner::scratch`] and an output
    /// from [`Planner::output`] (sized for the longest expected trajectory) it allocates nothing
    /// (tested with a counting allocator); other buffers grow once on first use, among them the
    /// path and speed correction's (its size depends on how many nodes a correction pins). The
    /// error path formats its message and allocates.
    ///
    /// Pipeline: input checks -> GP mean (eq. 4) -> primitive with the query's start and goal ->
    /// terminal correction -> decode at the control rate -> a path slightly over a joint limit
    /// or a speed slightly over a velocity limit: smallest weight change that removes it (end
    /// state kept), re-decode -> full RNEA at every sample -> torque slightly over the goal:
    /// linearised acceleration bounds met by the same correction, re-decode and full RNEA
    /// (twice at most) -> if the
    /// torque (beyond the margin) or a velocity limit is violated: smallest time scaling from
    /// the exact torque split, re-decode at that scaling and full RNEA again -> position-limit
    /// and end-state checks.
    pub fn plan_into(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let start = Instant::now();
        self.check_input(input)?;
        let d = self.model.dof;
        let din = 2 * d + 1;
        let st = &self.settings;
        out.warnings = Warnings::default();
        out.duration_std = None;
        s.x[..d].copy_from_slice(&input.q_start);
        s.x[d..2 * d].copy_from_slice(&input.q_goal);
        s.x[2 * d] = input.payload;

        // Training range.
        for k in 0..din {
            let (lo, hi) = (self.model.input_min[k], self.model.input_max[k]);
            let slack = st.range_tolerance * (hi - lo) + 1e-12;
            let v = s.x[k];
            if v < lo - slack || v > hi + slack {
                if st.out_of_range_is_error {
                    let what = match k {
                        k if k < d => format!("q_start[{k}]"),
                        k if k < 2 * d => format!("q_goal[{}]", k - d),
                        _ => "payload".to_string(),
                    };
                    return Err(PlanError::OutsideTrainingRange {
                        index: k,
                        what,
                        value: v,
                        min: lo,
                        max: hi,
                    });
                }
                out.warnings.outside_training_range |= 1u64 << k.min(63);
            }
        }

        // GP mean (and variance).
        if st.novelty == NoveltyMode::Variance {
            self.model
                .gp
                .predict_into(&s.x, &mut s.gp, &mut s.y, &mut s.var)?;
            out.duration_std = Some(s.var[s.var.len() - 1].max(0.0).sqrt());
        } else {
            self.model.gp.predict_mean_into(&s.x, &mut s.gp, &mut s.y)?;
        }
        out.novelty = if st.novelty == NoveltyMode::Off {
            f64::NAN
        } else {
            1.0 - s.gp.max_kernel_value()
        };
        if out.novelty > st.novelty_threshold {
            if st.novelty_is_error {
                return Err(PlanError::Novel {
                    novelty: out.novelty,
                    threshold: st.novelty_threshold,
                });
            }
            out.warnings.high_novelty = true;
        }

        // Primitive with the query's start and goal.
        let nw = self.model.n_weights();
        let mut duration = s.y[s.y.len() - 1];
        out.predicted_duration = duration;
        if !duration.is_finite() {
            return Err(PlanError::BadPrediction { duration });
        }
        let floor = 0.5 * self.model.duration_range.0;
        if duration < floor {
            duration = self.model.duration_range.0;
            out.warnings.duration_clamped = true;
        }
        {
            let p = &mut out.primitive;
            p.duration = duration;
            p.y_init.clear();
            p.y_init.extend_from_slice(&input.q_start);
            p.goal.clear();
            p.goal.extend_from_slice(&input.q_goal);
            p.weights.n_joints = d;
            p.weights.n_basis = self.model.dmp.n_basis;
            p.weights.data.clear();
            match &self.model.output_basis {
                Some(b) => {
                    p.weights.data.resize(nw, 0.0);
                    b.expand_into(&s.y[..b.components], &mut p.weights.data);
                }
                None => p.weights.data.extend_from_slice(&s.y[..nw]),
            }
        }
        self.dmp.correct_end_state_in_place(&mut out.primitive)?;

        // Payload.
        let payload = self.model.robot.payload(input.payload);
        s.full.set_payload(&payload)?;
        s.rigid.set_payload(&payload)?;

        // Decode at tau = 1; a path slightly over a joint limit, or a speed slightly over a
        // velocity limit, is pulled back by the smallest weight change (end state kept); a larger
        // excursion is refused, a larger speed overshoot left to the time scaling.
        self.decode(&out.primitive, 1.0, s)?;
        out.limit_correction = 0.0;
        out.speed_correction = 0.0;
        let outside = self.position_violation(s);
        let vpeak0 = self.velocity_peak(s);
        let fix_speed = vpeak0 > 1.0 && vpeak0 <= 1.0 + st.max_speed_correction;
        if outside.is_some() || fix_speed {
            let mut excursion = 0.0;
            if let Some(e) = outside {
                excursion = match &e {
                    PlanError::JointLimit {
                        value,
                        lower,
                        upper,
                        ..
                    } => (lower - value).max(value - upper),
                    _ => f64::INFINITY,
                };
                if excursion > st.max_limit_correction {
                    return Err(e);
                }
            }
            let r = self.dmp.keep_within_with(
                &mut out.primitive,
                &PathLimits {
                    lower: &self.robot.lower,
                    upper: &self.robot.upper,
                    guard: LIMIT_GUARD,
                    max_velocity: fix_speed.then_some(&self.qd_max[..]),
                    velocity_guard: SPEED_GUARD,
                    max_nodes: CORRECTION_NODES,
                    metric: CorrectionMetric::Acceleration,
                    node_bounds: &[],
                },
                &mut s.limits,
            )?;
            if excursion > 0.0 {
                out.limit_correction = r.max_excursion.max(excursion);
            }
            if fix_speed {
                out.speed_correction = vpeak0 - 1.0;
            }
            self.decode(&out.primitive, 1.0, s)?;
            if let Some(e) = self.position_violation(s) {
                return Err(e);
            }
        }
        let allowed = 1.0 + st.torque_margin;
        let (mut peak, mut joint, mut vpeak) = self.full_check(s, &mut out.trajectory.tau);
        let mut scale = 1.0;
        let (goal, s_min) = match st.time_scaling {
            TimeScaling::Prolong => (allowed, 1.0),
            TimeScaling::ToLimit => (st.target_utilization, st.min_time_scaling),
        };
        out.torque_correction = 0.0;
        if peak > goal && peak <= goal * (1.0 + st.max_torque_correction) {
            out.torque_correction = peak;
            for _ in 0..TORQUE_PASSES {
                self.torque_bounds(s, &out.trajectory.tau, goal - TORQUE_GUARD);
                if s.bounds.is_empty() {
                    break;
                }
                s.backup.clear();
                s.backup.extend_from_slice(&out.primitive.weights.data);
                let speed = (vpeak <= 1.0 + st.max_speed_correction).then_some(&self.qd_max[..]);
                self.dmp.keep_within_with(
                    &mut out.primitive,
                    &PathLimits {
                        lower: &self.robot.lower,
                        upper: &self.robot.upper,
                        guard: LIMIT_GUARD,
                        max_velocity: speed,
                        velocity_guard: SPEED_GUARD,
                        max_nodes: CORRECTION_NODES,
                        metric: CorrectionMetric::Acceleration,
                        node_bounds: &s.bounds,
                    },
                    &mut s.limits,
                )?;
                self.decode(&out.primitive, 1.0, s)?;
                let (p, jt, vp) = self.full_check(s, &mut out.trajectory.tau);
                if p >= peak || self.position_violation(s).is_some() {
                    // No better (the linearisation failed): back to the weights before.
                    out.primitive.weights.data.copy_from_slice(&s.backup);
                    self.decode(&out.primitive, 1.0, s)?;
                    (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
                    break;
                }
                (peak, joint, vpeak) = (p, jt, vp);
                if peak <= goal {
                    break;
                }
            }
        }
        let off_target = st.time_scaling == TimeScaling::ToLimit
            && (peak > goal || peak < goal * (1.0 - 2.0 * st.scaling_tolerance));
        if peak > allowed || vpeak > 1.0 || off_target {
            // Exact split of the torque by time-scaling class, then the smallest factor.
            {
                let PlanScratch {
                    split,
                    rigid,
                    data,
                    dec,
                    ..
                } = s;
                split.compute(rigid, data, &dec.q, &dec.qd, &dec.qdd);
            }
            let found = s.split.min_scale_in(
                &s.full,
                &self.tau_max,
                &self.qd_max,
                goal,
                s_min,
                st.max_time_scaling,
                st.scaling_tolerance,
            );
            let Some(mut f) = found else {
                let u = s
                    .split
                    .peak_utilization(&s.full, &self.tau_max, st.max_time_scaling);
                return Err(PlanError::Infeasible {
                    utilization: u,
                    joint,
                    scale: st.max_time_scaling,
                    allowed,
                    max_scale: st.max_time_scaling,
                });
            };
            // Re-decode at the chosen factor and check again with full RNEA at every sample
            // (the new samples fall between the old ones); raise the factor slightly if needed.
            let mut ok = false;
            for _ in 0..20 {
                self.decode(&out.primitive, f, s)?;
                (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
                if peak <= allowed && vpeak <= 1.0 {
                    ok = true;
                    break;
                }
                if f >= st.max_time_scaling {
                    break;
                }
                f = (f * (1.0 + 2.0 * st.scaling_tolerance).max(1.002)).min(st.max_time_scaling);
            }
            if !ok {
                return Err(PlanError::Infeasible {
                    utilization: peak,
                    joint,
                    scale: f,
                    allowed,
                    max_scale: st.max_time_scaling,
                });
            }
            scale = f;
        }

        // Position limits along the path (checked again: time scaling does not change the path,
        // but the samples move).
        if let Some(e) = self.position_violation(s) {
            return Err(e);
        }
        let k = s.dec.times.len();
        // End state.
        let last = (k - 1) * d;
        let (mut pe, mut ve, mut wj) = (0.0f64, 0.0f64, 0usize);
        for j in 0..d {
            let e = (s.dec.q[last + j] - input.q_goal[j]).abs();
            let v = s.dec.qd[last + j].abs();
            if e > pe || v > ve {
                wj = j;
            }
            pe = pe.max(e);
            ve = ve.max(v);
        }
        if pe > st.end_position_tolerance || ve > st.end_velocity_tolerance {
            return Err(PlanError::EndState {
                position_error: pe,
                velocity: ve,
                joint: wj,
            });
        }

        // Hand the samples over (swap: no copy, no allocation).
        let tr = &mut out.trajectory;
        tr.dof = d;
        tr.dt = self.model.dt;
        std::mem::swap(&mut tr.times, &mut s.dec.times);
        std::mem::swap(&mut tr.q, &mut s.dec.q);
        std::mem::swap(&mut tr.qd, &mut s.dec.qd);
        std::mem::swap(&mut tr.qdd, &mut s.dec.qdd);
        std::mem::swap(&mut tr.jerk, &mut s.dec.jerk);
        out.time_scaling = scale;
        out.duration = tr.duration();
        out.peak_torque_utilization = peak;
        out.peak_torque_joint = joint;
        out.peak_velocity_utilization = vpeak;
        out.end_position_error = pe;
        out.end_velocity = ve;
        out.calculation_duration = start.elapsed().as_secs_f64() * 1e6;
        Ok(())
    }
}
