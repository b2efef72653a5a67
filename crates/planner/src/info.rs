//! What a model file was trained for, in one plain value: the robot, every input's training
//! range and tolerance, the inputs left out as constants, and the sizes of the codec and the GP.

use crate::error::PlanError;
use crate::file::{FORMAT_VERSION, ModelHeader};
use crate::model::{TrainedModel, input_name};
use serde::{Deserialize, Serialize};

/// One input of x = (q_start, q_goal, payload) as the model sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputInfo {
    /// `q_start[j]`, `q_goal[j]` or `payload`.
    pub name: String,
    /// Smallest training value (rad or kg).
    pub min: f64,
    /// Largest training value (rad or kg).
    pub max: f64,
    /// How far outside `[min, max]` a query's value is still planned by the model (rad or kg;
    /// the planner's relative range tolerance may widen it).
    pub tolerance: f64,
    /// A constant of the model (training range at most `tolerance` wide): left out of the GP's
    /// input and checked against the training value with the tolerance.
    pub constant: bool,
    /// The GP's length scale of this input in its units (rad or kg); absent for a constant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length_scale: Option<f64>,
}

/// A model file's description ([`ModelInfo::new`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// The tomp version that wrote the file.
    pub writer: String,
    /// The file's format version.
    pub format_version: u32,
    /// Robot name from the URDF.
    pub robot_name: String,
    /// SHA-256 of the URDF text (lower-case hex).
    pub urdf_sha256: String,
    /// Scenario name of the training data.
    pub scenario: String,
    /// Joint names of the chain, base to tip.
    pub joint_names: Vec<String>,
    /// Solved training queries.
    pub training_queries: usize,
    /// Every input: start joints, goal joints, payload.
    pub inputs: Vec<InputInfo>,
    /// Payload masses trained on (kg).
    pub payload_range: (f64, f64),
    /// Ground-truth durations (s).
    pub duration_range: (f64, f64),
    /// Torque-limit scale of the ground truth (1: the URDF's limits).
    pub torque_scale: f64,
    /// Control period of the plans (s).
    pub dt: f64,
    /// DMP³ basis functions per joint.
    pub dmp_basis: usize,
    /// GP inducing points.
    pub inducing_points: usize,
    /// Principal components of the weight compression (absent: uncompressed weights).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub components: Option<usize>,
}

impl ModelInfo {
    /// The description of a loaded model file (its header and body; see
    /// [`TrainedModel::load`]). Parses the embedded URDF for the joint names.
    pub fn new(header: &ModelHeader, model: &TrainedModel) -> Result<Self, PlanError> {
        let robot = model.robot.build()?;
        let d = model.dof;
        let fixed = model.fixed_inputs();
        let scaler = model.gp.input_scaler();
        let ls = &model.gp.hyperparameters().kernel.length_scales;
        let inputs = (0..2 * d + 1)
            .map(|k| InputInfo {
                name: input_name(k, d),
                min: model.input_min[k],
                max: model.input_max[k],
                tolerance: model.input_tolerance[k],
                constant: fixed[k],
                length_scale: (!fixed[k]).then(|| ls[k] * scaler.scale[k]),
            })
            .collect();
        Ok(Self {
            writer: header.writer.clone(),
            format_version: FORMAT_VERSION,
            robot_name: model.robot_name.clone(),
            urdf_sha256: header.urdf_sha256.clone(),
            scenario: model.scenario.clone(),
            joint_names: robot.joint_names[..d].to_vec(),
            training_queries: model.training_queries,
            inputs,
            payload_range: model.payload_range,
            duration_range: model.duration_range,
            torque_scale: model.torque_scale,
            dt: model.dt,
            dmp_basis: model.dmp.n_basis,
            inducing_points: model.gp.num_inducing(),
            components: model.output_basis.as_ref().map(|b| b.components),
        })
    }
}
