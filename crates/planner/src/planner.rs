//! The planner ([`Planner`]): one per model, with its codec, limits and settings, and the
//! buffers of a plan ([`Planner::scratch`], [`Planner::output`]). The plan itself is
//! `plan.rs`, a sequence of the stages the other files hold.

use crate::error::PlanError;
use crate::file::ModelHeader;
use crate::io::{PlanOutput, PlanWork, Source, Warnings};
use crate::model::TrainedModel;
use crate::scratch::PlanScratch;
use crate::settings::{NoveltyMode, PlanSettings};
use crate::trajectory::Trajectory;
use crate::tuning::WARP_CAPACITY;
use std::path::Path;
use tomp_dmp3::{Dmp, Primitive, TimeWarp, Weights};
use tomp_dynamics::Model;

/// The learned planner: one per model, shared by any number of threads (it is `Sync`), each
/// with its own [`PlanScratch`].
#[derive(Clone, Debug)]
pub struct Planner {
    pub(crate) model: TrainedModel,
    pub(crate) robot: Model,
    pub(crate) dmp: Dmp,
    pub(crate) settings: PlanSettings,
    /// Torque limits (N·m); non-positive URDF limits are taken as unlimited.
    pub(crate) tau_max: Vec<f64>,
    /// Velocity limits (rad/s); non-positive URDF limits are taken as unlimited.
    pub(crate) qd_max: Vec<f64>,
    /// Samples to reserve for the longest expected trajectory.
    pub(crate) capacity: usize,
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
        dmp.prepare_corrections();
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
        PlanScratch::new(&self.model, &self.robot, self.capacity)
    }

    /// An output with buffers sized for the longest expected trajectory.
    pub fn output(&self) -> PlanOutput {
        let d = self.model.dof;
        let m = self.model.dmp.n_basis;
        let cap = self.capacity;
        let reserve = |n: usize| Vec::<f64>::with_capacity(n);
        PlanOutput {
            source: Source::Learned,
            fallback_reason: None,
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
            time_warp: TimeWarp::with_capacity(WARP_CAPACITY),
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
            work: PlanWork::default(),
        }
    }
}
