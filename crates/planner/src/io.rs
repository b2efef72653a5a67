//! What goes in and out of a plan: the request, the result and its warnings.

#[allow(unused_imports)]
use crate::settings::{NoveltyMode, PlanSettings, TimeScaling};
use crate::trajectory::Trajectory;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use tomp_dmp3::Primitive;
use tomp_dynamics::Payload;

/// A planning request: from `q_start` (at rest, or moving at `qd_start` with acceleration
/// `qdd_start`: Ruckig's current state) to `q_goal` at rest, carrying `payload`. The GP
/// conditions on the payload's mass (what it was trained on); the torque check, the corrections,
/// the time scaling and the fallback use the whole payload (mass, centre of mass, inertia).
/// [`crate::Planner::validate`] checks a request as every plan does. A model plans from rest:
/// a moving start is answered by the optimal planner ([`crate::PlanSettings::fallback`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanInput {
    /// Start configuration, length dof (rad).
    pub q_start: Vec<f64>,
    /// Goal configuration, length dof (rad).
    pub q_goal: Vec<f64>,
    /// The payload.
    pub payload: PlanPayload,
    /// Start velocities, length dof (rad/s); empty: at rest.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub qd_start: Vec<f64>,
    /// Start accelerations, length dof (rad/s²); empty: zero.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub qdd_start: Vec<f64>,
}

impl PlanInput {
    /// A request with a point-mass payload of `mass` kg at the model's payload centre of mass.
    pub fn new(q_start: Vec<f64>, q_goal: Vec<f64>, mass: f64) -> Self {
        PlanInput {
            q_start,
            q_goal,
            payload: PlanPayload::point_mass(mass),
            qd_start: Vec::new(),
            qdd_start: Vec::new(),
        }
    }

    /// This request from a moving start: velocities `qd_start` and accelerations `qdd_start` at
    /// `q_start` (length dof each; all zero is the request at rest).
    pub fn with_start_motion(mut self, qd_start: Vec<f64>, qdd_start: Vec<f64>) -> Self {
        self.qd_start = qd_start;
        self.qdd_start = qdd_start;
        self
    }

    /// Whether the start is at rest: every start velocity and acceleration zero (or not given).
    pub fn starts_at_rest(&self) -> bool {
        self.qd_start
            .iter()
            .chain(&self.qdd_start)
            .all(|v| *v == 0.0)
    }

    /// The start velocities and accelerations at length `dof` (zeros where not given).
    pub(crate) fn start_motion(&self, dof: usize) -> (Cow<'_, [f64]>, Cow<'_, [f64]>) {
        fn full(v: &[f64], dof: usize) -> Cow<'_, [f64]> {
            if v.is_empty() {
                Cow::Owned(vec![0.0; dof])
            } else {
                Cow::Borrowed(v)
            }
        }
        (full(&self.qd_start, dof), full(&self.qdd_start, dof))
    }

    /// The GP's query vector `x = (q_start, q_goal, payload mass)`, length `2 dof + 1`.
    pub fn query(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.q_start.len() + self.q_goal.len() + 1);
        x.extend_from_slice(&self.q_start);
        x.extend_from_slice(&self.q_goal);
        x.push(self.payload.mass);
        x
    }
}

/// The payload of a request, as given: its centre of mass and inertia default to the model's
/// (where the training data had the payload: a point mass at
/// [`crate::RobotDescription::payload_com`]), which [`PlanPayload::resolve`] fills in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanPayload {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the tool (tip-link) frame (m); `None`: the model's.
    #[serde(default)]
    pub com: Option<[f64; 3]>,
    /// Rotational inertia about the centre of mass, tool-frame axes, as
    /// `[ixx, iyy, izz, ixy, ixz, iyz]` (kg·m², symmetric positive semi-definite); `None`: a point
    /// mass.
    #[serde(default)]
    pub inertia: Option<[f64; 6]>,
}

impl PlanPayload {
    /// A point mass of `mass` kg at the model's payload centre of mass.
    pub fn point_mass(mass: f64) -> Self {
        PlanPayload {
            mass,
            com: None,
            inertia: None,
        }
    }

    /// The whole payload, with `default_com` (the model's) where none is given; not validated
    /// ([`crate::Planner::payload_of`] is).
    pub fn resolve(&self, default_com: [f64; 3]) -> Payload {
        let c = self.com.unwrap_or(default_com);
        let inertia = match self.inertia {
            Some([xx, yy, zz, xy, xz, yz]) => Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
            None => Matrix3::zeros(),
        };
        Payload {
            mass: self.mass,
            com: Vector3::new(c[0], c[1], c[2]),
            inertia,
        }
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

/// What produced a plan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The learned model (prediction, corrections, time scaling).
    #[default]
    Learned,
    /// The optimal planner, because the learned plan could not be trusted or was refused
    /// ([`PlanOutput::fallback_reason`] says why).
    Optimal,
    /// Start equals goal: a zero-length motion at rest.
    AtRest,
}

/// How much work a plan took: what a slow plan spent its time on (counted by
/// [`crate::Planner::plan_into`] as it goes; the optimal fallback's own iterations are not
/// included).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlanWork {
    /// DMP³ decodes at the control rate.
    pub decodes: u32,
    /// Of those, the ones that integrated the primitive's grid (the others changed only the
    /// time scaling or the warp and re-sampled the grid already integrated).
    pub integrations: u32,
    /// Weight corrections solved (path, speed, torque: one least-squares solve each).
    pub corrections: u32,
    /// Passes of the check between the samples at the check rate (a probe around the last peak
    /// after a re-scaling counts as one).
    pub between_checks: u32,
    /// Full checks (inverse dynamics at every output sample).
    pub full_checks: u32,
    /// Exact time-scaling splits of the torque ([`crate::scaling::TorqueSplit`]: two rigid-body
    /// passes per sample, for the local slow-down and the uniform scaling).
    pub splits: u32,
    /// States whose inverse dynamics (full RNEA) was evaluated, in all checks.
    pub dynamics_states: u32,
}

/// Result of a plan (Ruckig's `OutputParameter`): the trajectory and how it was obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanOutput {
    /// What produced the trajectory.
    #[serde(default)]
    pub source: Source,
    /// Why the learned plan was not used (`None` unless [`Source::Optimal`]).
    #[serde(default)]
    pub fallback_reason: Option<String>,
    /// The trajectory at the control rate, torques included.
    pub trajectory: Trajectory,
    /// The end-state-corrected primitive the trajectory decodes (with `time_warp`, at
    /// `time_scaling`); with
    /// [`Source::Optimal`] the prediction that warm-started the optimal planner (its duration
    /// NaN when there was none; then absent from the serialised output).
    #[serde(skip_serializing_if = "no_prediction", default = "empty_primitive")]
    pub primitive: Primitive,
    /// Duration predicted by the GP (s; NaN, and absent from the serialised output, when the
    /// model made no prediction).
    #[serde(skip_serializing_if = "is_nan", default = "nan")]
    pub predicted_duration: f64,
    /// Final duration (s) = predicted duration x time scaling.
    pub duration: f64,
    /// Time-scaling factor tau applied (1: as predicted; > 1 prolonged; < 1 sped up, only with
    /// [`TimeScaling::ToLimit`]).
    pub time_scaling: f64,
    /// The local slow-down applied before the uniform `time_scaling` (empty: none): the
    /// trajectory is the primitive decoded with this warp at time scaling `time_scaling`
    /// (`tomp_dmp3::Dmp::decode_warped_into_with`), so its duration is
    /// `predicted_duration * time_scaling * time_warp.total()`.
    pub time_warp: tomp_dmp3::TimeWarp,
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
    /// Novelty in [0, 1] (NaN with [`NoveltyMode::Off`] or when the model was not asked; then
    /// absent from the serialised output).
    #[serde(skip_serializing_if = "is_nan", default = "nan")]
    pub novelty: f64,
    /// Predictive standard deviation of the duration (s), with [`NoveltyMode::Variance`].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub duration_std: Option<f64>,
    /// Non-fatal findings.
    pub warnings: Warnings,
    /// Wall time of the plan (µs).
    pub calculation_duration: f64,
    /// What the plan took (decodes, corrections, checks).
    #[serde(default)]
    pub work: PlanWork,
}

fn nan() -> f64 {
    f64::NAN
}

fn is_nan(v: &f64) -> bool {
    v.is_nan()
}

fn no_prediction(p: &Primitive) -> bool {
    p.duration.is_nan()
}

fn empty_primitive() -> Primitive {
    Primitive {
        duration: f64::NAN,
        y_init: Vec::new(),
        goal: Vec::new(),
        weights: tomp_dmp3::Weights::zeros(0, 0),
    }
}

impl PlanOutput {
    /// Duration of the trajectory (s).
    pub fn duration(&self) -> f64 {
        self.trajectory.duration()
    }
}
