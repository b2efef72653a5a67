//! # tomp-pipeline: the offline side of tomp
//!
//! Everything between a scenario file and a model file, and the evaluation of a model, as library
//! functions that return typed, serialisable results and print nothing (the `tomp` binary adds
//! the progress bars, tables and plots):
//!
//! - [`scenario`]: the scenario file (TOML: robot, regions, selection, payloads and the pipeline's
//!   sections), read and checked, and loaded with its robot and pools;
//! - [`dataset`], [`npy`]: the ground-truth dataset on disk (chunks of `.npy` arrays);
//! - [`chunked`]: chunked, resumable, shardable generation of records by any solver (which chunks a
//!   shard still lacks, solved in parallel, each written atomically);
//! - [`ground_truth`]: a scenario's ground truth: the query list, the dataset metadata and the run
//!   with the optimal planner (through [`chunked`]);
//! - [`init`]: a working demo scenario for any serial arm from its URDF (`tomp init`);
//! - [`train()`]: DMP³ encoding of every solved record, PCA compression of the weights and the
//!   sparse-GP fit, giving a [`tomp_planner::TrainedModel`] (written with `tomp_planner::file`);
//!   [`train_dataset`] trains from a dataset folder, and [`TargetLimits`] chooses whether the
//!   training targets are brought within the robot's limits by the planner's corrections before
//!   the final fit;
//! - [`scenario`]: the sections the pipeline adds to the scenario file, query lists and the solve of
//!   one record;
//! - [`eval`]: a model against the optimal planner on fresh test queries, with the Ruckig
//!   ([`ruckig`]) and TOPP-RA baselines; [`sweep`]: active learning against full enumeration;
//! - [`progress`]: how the long stages report what they are doing to their caller.
//!
//! ## Training
//! Every solved record \((x_i, q_i(t), \dot q_i(t), \ddot q_i(t), T_i)\) with
//! \(x = (q_{start}, q_{goal}, \mu)\) is encoded as DMP³ weights \(w_i\) (tomp-dmp3), so that
//! \(y_i = (w_i, T_i) \in \mathbb R^{nM+1}\). The weights are standardised,
//! \(z = (w - \bar w)/\sigma\), and projected on their top-\(k\) principal components,
//! \(s = V_k^\top z\), \(k\) the smallest with an RMS reconstruction error under the tolerance
//! ([`fit_output_basis`]). The sparse GP (tomp-sgpr, ARD RBF kernel, inducing points shared by
//! all outputs) then learns \(x \mapsto (s, T)\); the planner maps its mean back with
//! \(w = \bar w + \sigma \odot V_k \bar s(x)\).
//!
//! ## Example
//! ```
//! use tomp_pipeline::dataset::{Dataset, DatasetMeta, Record, status, DATASET_VERSION};
//! use tomp_pipeline::{train, HyperparameterChoice, TrainSettings};
//! use tomp_planner::{PlanInput, Planner, RobotDescription};
//!
//! // A one-joint pendulum and a toy ground truth: quintic rest-to-rest motions whose
//! // duration grows with the distance.
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm"><inertial><mass value="1"/><origin xyz="0.2 0 0"/>
//!     <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
//!   <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
//!     <limit lower="-3" upper="3" velocity="10" effort="50"/></joint>
//! </robot>"#;
//! let dt = 0.004;
//! let mut records = Vec::new();
//! for (i, (a, b)) in [(-1.0, 1.0), (0.0, 1.5), (0.5, -0.5), (1.0, -1.0), (-0.5, 0.0), (0.2, 1.2)]
//!     .into_iter().enumerate() {
//!     let tf: f64 = 0.3 + 0.2 * f64::abs(b - a);
//!     let k = (tf / dt).ceil() as usize;
//!     let times: Vec<f64> = (0..k).map(|i| i as f64 * dt).chain([tf]).collect();
//!     let (mut q, mut qd, mut qdd) = (vec![], vec![], vec![]);
//!     for t in &times {
//!         let s = t / tf;
//!         q.push(a + (b - a) * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5)));
//!         qd.push((b - a) * (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / tf);
//!         qdd.push((b - a) * (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (tf * tf));
//!     }
//!     records.push(Record { index: i, x: vec![a, b, 0.5], status: status::SOLVED,
//!                           duration: tf, q, qd, qdd });
//! }
//! let meta = DatasetMeta { format: "tomp-dataset".into(), version: DATASET_VERSION,
//!     robot_name: "pendulum".into(), urdf_sha256: String::new(), scenario: "doc".into(), dof: 1,
//!     dt, torque_scale: 1.0, total_queries: records.len(), chunk_size: 8, shard: (0, 1),
//!     generator: serde_json::Value::Null };
//! let settings = TrainSettings {
//!     hyper: HyperparameterChoice::Fixed(tomp_sgpr::Hyperparameters::isotropic(3, 2.0, 1.0, 1e-4)),
//!     ..TrainSettings::default()
//! };
//! let (model, report) = train(&Dataset { meta, records }, RobotDescription::from_urdf(urdf), "doc", &settings)?;
//! assert_eq!(report.n, 6);
//! let planner = Planner::from_trained(model)?;
//! let out = planner.plan(&PlanInput::new(vec![-0.8], vec![0.9], 0.5))?;
//! let end = out.trajectory.at_time(out.duration());
//! assert!((end.q[0] - 0.9).abs() < 1e-4 && end.qd[0].abs() < 1e-3);
//! # Ok::<(), tomp_pipeline::PipelineError>(())
//! ```
//!
//! ## Feature flags
//! None.
#![deny(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod chunked;
pub mod dataset;
mod error;
pub mod eval;
/// The former name of [`chunked`].
pub use chunked as generate;
pub mod ground_truth;
/// The former name of [`ground_truth`].
pub use ground_truth as generation;
pub mod init;
mod metric;
pub mod npy;
pub mod progress;
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
mod readme {}
pub mod ruckig;
pub mod scenario;
pub mod sweep;
mod targets;
mod train;
mod train_dir;

pub use error::{PipelineError, Result};
pub use metric::CompressionMetric;
pub use progress::{Progress, Silent};
pub use targets::{TargetLimits, TargetReport};
pub use train::{
    CompressionReport, HyperparameterChoice, InputTolerance, OutputCompression, Spread,
    TrainReport, TrainSettings, fit_output_basis, train, train_with_progress,
};
pub use train_dir::{open_with_robot, train_dataset};
