//! The trained model (the model file's body) and its robot description.

use crate::error::PlanError;
use crate::file::{self, ModelHeader};
use serde::{Deserialize, Serialize};
use std::path::Path;
use tomp_dynamics::{ChainSpec, Model, Payload};
use tomp_simd::cpu_dispatch;

/// The robot a model is trained for: the URDF text itself (so a model file is self-contained),
/// the chain and where the payload sits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotDescription {
    /// URDF XML text.
    pub urdf: String,
    /// Base link of the chain (`None`: the URDF's root link).
    pub base: Option<String>,
    /// Tip (tool) link of the chain (`None`: the dynamics crate's default rule).
    pub tip: Option<String>,
    /// Payload centre of mass in the tip-link frame (m, 3-vector); the payload is a point mass of
    /// the query's mass there.
    pub payload_com: [f64; 3],
}

impl RobotDescription {
    /// A robot from URDF text with the default chain and the payload at the tip-link origin.
    pub fn from_urdf(urdf: impl Into<String>) -> Self {
        Self {
            urdf: urdf.into(),
            base: None,
            tip: None,
            payload_com: [0.0; 3],
        }
    }

    /// Parses the URDF into a dynamics model (no payload set).
    pub fn build(&self) -> Result<Model, PlanError> {
        let spec = ChainSpec {
            base: self.base.clone(),
            tip: self.tip.clone(),
        };
        Ok(Model::from_urdf_str_with(&self.urdf, &spec)?)
    }

    /// The point-mass payload of `mass` kg at [`RobotDescription::payload_com`].
    pub fn payload(&self, mass: f64) -> Payload {
        let c = self.payload_com;
        Payload::point_mass(mass, nalgebra::Vector3::new(c[0], c[1], c[2]))
    }

    /// Lower-case hex SHA-256 of the URDF text.
    pub fn urdf_sha256(&self) -> String {
        file::sha256_hex(&self.urdf)
    }
}

/// Linear compression of the DMP³ weight outputs by principal components (see
/// `tomp_pipeline::OutputCompression`): with the per-column standardisation
/// \(z_j = (w_j - \bar w_j)/\sigma_j\) of the training weights and the top-\(k\) eigenvectors
/// \(V_k\) of their covariance, the GP learns the scores \(s = V_k^\top z\) and
/// \(w_j = \bar w_j + \sigma_j (V_k s)_j\) maps back. The GP mean is linear in its training
/// outputs, so this equals the projection \(\bar w + \sigma \odot V_k V_k^\top z\) of the
/// uncompressed prediction (exactly, up to rounding, with one shared kernel). With the
/// acceleration metric (`tomp_pipeline::CompressionMetric::Acceleration`) the components are those
/// of \(L z\) for a block-diagonal \(L\) and the rows hold \(\sigma \odot L^{-1} V_k\): the same
/// linear map from scores to weights, an oblique projection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputBasis {
    /// Number of weight outputs p (dof M).
    pub outputs: usize,
    /// Number of components k (1 <= k <= p).
    pub components: usize,
    /// Training-set means of the weights \(\bar w\), length p (weight units, see dmp3).
    pub mean: Vec<f64>,
    /// Component rows already multiplied by the weights' standard deviations,
    /// `rows[c * p + j]` = \(\sigma_j V_{jc}\), k x p (weight units per unit score).
    pub rows: Vec<f64>,
    /// Variance of each kept score (eigenvalues of the standardised covariance, or of the
    /// metric's, descending), length k (dimensionless).
    pub variances: Vec<f64>,
}

impl OutputBasis {
    cpu_dispatch! {
        /// Weights from scores: `w = mean + rows^T s` (`s` length k, `w` length p). No
        /// allocation. Compiled for AVX2 too (the same operations, four outputs per instruction:
        /// no fused multiply-add, so the same numbers).
        pub fn expand_into / expand_avx2 ["avx2"] (&self, s: &[f64], w: &mut [f64]) => expand_body
    }

    #[inline(always)]
    fn expand_body(&self, s: &[f64], w: &mut [f64]) {
        let p = self.outputs;
        w.copy_from_slice(&self.mean);
        for (row, &sc) in self.rows.chunks_exact(p).zip(s) {
            for (o, r) in w.iter_mut().zip(row) {
                *o += sc * r;
            }
        }
    }

    fn consistent(&self) -> bool {
        let (p, k) = (self.outputs, self.components);
        k >= 1
            && k <= p
            && self.mean.len() == p
            && self.rows.len() == k * p
            && self.variances.len() == k
    }
}

/// A trained planner model: everything [`crate::Planner`] needs, serialised as the model file's
/// body (bincode 2, see [`crate::file`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainedModel {
    /// The robot (URDF text, chain, payload convention).
    pub robot: RobotDescription,
    /// Robot name from the URDF.
    pub robot_name: String,
    /// Scenario name of the training data.
    pub scenario: String,
    /// Number of joints.
    pub dof: usize,
    /// DMP³ settings the weights were encoded with.
    pub dmp: tomp_dmp3::Settings,
    /// The sparse GP x = (q_start, q_goal, mass) (2 dof + 1) -> (weights, T_f) (dof M + 1
    /// outputs), or -> (k principal-component scores of the weights, T_f) (k + 1 outputs) when
    /// [`TrainedModel::output_basis`] is set. Use [`TrainedModel::predict_mean_into`] for the
    /// weights and duration in either case.
    pub gp: tomp_sgpr::SparseGp,
    /// The weight compression (`None`: the GP predicts the dof M weights directly).
    pub output_basis: Option<OutputBasis>,
    /// Smallest value of each input over the training set (length 2 dof + 1; rad, rad, kg).
    pub input_min: Vec<f64>,
    /// Largest value of each input over the training set.
    pub input_max: Vec<f64>,
    /// Tolerance of each input's training range (length 2 dof + 1; rad, rad, kg): a query's
    /// input may lie this far outside `[input_min, input_max]` (or the planner's relative
    /// [`crate::PlanSettings::range_tolerance`] of the range, whichever is larger) and still be
    /// planned by the model. An input whose range is at most this wide is a constant of the
    /// model, left out of the GP's input ([`TrainedModel::fixed_inputs`]).
    pub input_tolerance: Vec<f64>,
    /// Payload masses trained on, (min, max), kg.
    pub payload_range: (f64, f64),
    /// Ground-truth durations, (min, max), s.
    pub duration_range: (f64, f64),
    /// Torque-limit scale the ground truth was generated with (backoff; 1 = the robot's limits).
    pub torque_scale: f64,
    /// Control period of the planner's output (s); default 0.004 (250 Hz).
    pub dt: f64,
    /// Number of training queries (solved records).
    pub training_queries: usize,
}

impl TrainedModel {
    /// Keeps the first `k` principal-component scores of the weight compression and drops the
    /// rest (their scores are then predicted as their training mean, 0). Exact: the GP's
    /// outputs share the kernel and the inducing points, so the result is the model trained
    /// with `k` components and the same hyperparameters. Returns the RMS reconstruction error
    /// the dropped components add, in weight standard deviations (`sqrt(sum of their
    /// eigenvalues / p)`, the measure of the training's PCA tolerance). The weight product of
    /// a prediction, about a third of a plan's time, shrinks in proportion to `k + 1`.
    pub fn keep_components(&mut self, k: usize) -> Result<f64, PlanError> {
        let Some(b) = self.output_basis.as_mut() else {
            return Err(PlanError::Setting {
                name: "components",
                reason: "this model has no weight compression (trained without PCA)".into(),
            });
        };
        if k == 0 || k > b.components {
            return Err(PlanError::Setting {
                name: "components",
                reason: format!("must be in 1..={} (the model's), got {k}", b.components),
            });
        }
        let keep: Vec<usize> = (0..k).chain([b.components]).collect();
        self.gp
            .select_outputs(&keep)
            .map_err(|e| PlanError::Training(e.to_string()))?;
        let dropped: f64 = b.variances[k..].iter().sum();
        b.rows.truncate(k * b.outputs);
        b.variances.truncate(k);
        b.components = k;
        Ok((dropped / b.outputs as f64).sqrt())
    }

    /// Which inputs are constants of the model, left out of the GP's input
    /// ([`fixed_inputs`] of the training ranges and tolerances).
    pub fn fixed_inputs(&self) -> Vec<bool> {
        fixed_inputs(&self.input_min, &self.input_max, &self.input_tolerance)
    }

    /// Number of weight outputs dof M (the primitive's weights).
    pub fn n_weights(&self) -> usize {
        self.dof * self.dmp.n_basis
    }

    /// GP mean at `x` = (q_start, q_goal, mass) (length 2 dof + 1) expanded to
    /// `y` = (weights, T_f) (length dof M + 1), whatever the compression. `gp_out` is the GP's
    /// own output buffer (length `gp.n_outputs()`; equal to `y` in content when uncompressed).
    /// No allocation.
    pub fn predict_mean_into(
        &self,
        x: &[f64],
        scratch: &mut tomp_sgpr::PredictScratch,
        gp_out: &mut [f64],
        y: &mut [f64],
    ) -> Result<(), PlanError> {
        let nw = self.n_weights();
        if y.len() != nw + 1 {
            return Err(PlanError::WrongLength {
                what: "prediction output",
                expected: nw + 1,
                got: y.len(),
            });
        }
        self.gp.predict_mean_into(x, scratch, gp_out)?;
        self.expand_into(gp_out, y);
        Ok(())
    }

    /// Allocating convenience over [`TrainedModel::predict_mean_into`].
    pub fn predict_mean(&self, x: &[f64]) -> Result<Vec<f64>, PlanError> {
        let mut s = self.gp.scratch();
        let mut z = vec![0.0; self.gp.n_outputs()];
        let mut y = vec![0.0; self.n_weights() + 1];
        self.predict_mean_into(x, &mut s, &mut z, &mut y)?;
        Ok(y)
    }

    /// GP outputs -> (weights, T_f): the duration is the GP's last output in both layouts.
    pub(crate) fn expand_into(&self, gp_out: &[f64], y: &mut [f64]) {
        let nw = self.n_weights();
        let last = gp_out[gp_out.len() - 1];
        match &self.output_basis {
            Some(b) => b.expand_into(&gp_out[..b.components], &mut y[..nw]),
            None => y[..nw].copy_from_slice(&gp_out[..nw]),
        }
        y[nw] = last;
    }

    /// The file header describing this model.
    pub fn header(&self) -> ModelHeader {
        ModelHeader {
            writer: format!("tomp-planner {}", env!("CARGO_PKG_VERSION")),
            robot_name: self.robot_name.clone(),
            urdf_sha256: self.robot.urdf_sha256(),
            scenario: self.scenario.clone(),
            dof: self.dof,
            training_queries: self.training_queries,
        }
    }

    /// The model file bytes (deterministic: the same model always gives the same bytes).
    pub fn to_bytes(&self) -> Result<Vec<u8>, PlanError> {
        Ok(file::to_bytes(Path::new("<memory>"), &self.header(), self)?)
    }

    /// Parses model file bytes and checks that the body belongs to the header.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<(ModelHeader, TrainedModel), PlanError> {
        let (h, m): (ModelHeader, TrainedModel) = file::from_bytes(path, bytes)?;
        m.check_against(&h)?;
        Ok((h, m))
    }

    /// Writes the model file (atomically).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PlanError> {
        Ok(file::write(path.as_ref(), &self.header(), self)?)
    }

    /// Reads a model file: container checks (magic, version, length, SHA-256), then the body
    /// against the header (URDF hash, dof, robot name).
    pub fn load(path: impl AsRef<Path>) -> Result<(ModelHeader, TrainedModel), PlanError> {
        let (h, m): (ModelHeader, TrainedModel) = file::read(path.as_ref())?;
        m.check_against(&h)?;
        Ok((h, m))
    }

    fn check_against(&self, h: &ModelHeader) -> Result<(), PlanError> {
        let found = self.robot.urdf_sha256();
        if found != h.urdf_sha256 {
            return Err(PlanError::RobotMismatch {
                what: "model body URDF vs file header",
                expected: h.urdf_sha256.clone(),
                found,
            });
        }
        let d = self.dof;
        let consistent = h.dof == d
            && h.robot_name == self.robot_name
            && self.gp.n_inputs() == 2 * d + 1
            && match &self.output_basis {
                None => self.gp.n_outputs() == d * self.dmp.n_basis + 1,
                Some(b) => {
                    b.consistent()
                        && b.outputs == d * self.dmp.n_basis
                        && self.gp.n_outputs() == b.components + 1
                }
            }
            && self.input_min.len() == 2 * d + 1
            && self.input_max.len() == 2 * d + 1
            && self.input_tolerance.len() == 2 * d + 1
            && self
                .input_tolerance
                .iter()
                .all(|t| t.is_finite() && *t > 0.0);
        if !consistent {
            return Err(PlanError::Training(format!(
                "model body inconsistent with its header or itself (dof {} vs {}, GP {} -> {})",
                h.dof,
                d,
                self.gp.n_inputs(),
                self.gp.n_outputs()
            )));
        }
        Ok(())
    }
}

/// The inputs that do not vary over a training set beyond their tolerance: `max - min <= tol`.
/// Training leaves them out of the GP's input and the planner checks them against their
/// training value with the tolerance; one rule for both, here.
pub fn fixed_inputs(min: &[f64], max: &[f64], tolerance: &[f64]) -> Vec<bool> {
    min.iter()
        .zip(max)
        .zip(tolerance)
        .map(|((lo, hi), tol)| hi - lo <= *tol)
        .collect()
}

/// The name of input `k` of x = (q_start, q_goal, payload) for a `dof`-joint model:
/// `q_start[j]`, `q_goal[j]` or `payload`.
pub fn input_name(k: usize, dof: usize) -> String {
    match k {
        k if k < dof => format!("q_start[{k}]"),
        k if k < 2 * dof => format!("q_goal[{}]", k - dof),
        _ => "payload".to_string(),
    }
}
