//! Loading a scenario for the pipeline: the file, its robot, its pools, and the query list built
//! from them.

use super::{PipelineFile, Scenario};
use crate::error::{Context, Result, bail};
use std::path::Path;
use tomp_active::{Method, PoolFile, build_pools_as, select_pools};
use tomp_dynamics::Model;
use tomp_optimal::{ModelDynamics, Settings as OptSettings};

/// A loaded scenario: the file, the robot, pools.
pub struct Loaded {
    /// Parsed scenario (active's sections).
    pub scenario: Scenario,
    /// Pipeline sections.
    pub pipeline: PipelineFile,
    /// URDF text.
    pub urdf_text: String,
    /// Robot model (default friction, no payload).
    pub model: Model,
    /// IK pools per region.
    pub pools: PoolFile<Vec<f64>>,
}

/// Reads a scenario, its robot and its pools.
pub fn load(path: &Path) -> Result<Loaded> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let scenario =
        Scenario::from_toml_str(&text).with_context(|| format!("scenario {}", path.display()))?;
    let pipeline: PipelineFile = toml::from_str(&text)
        .with_context(|| format!("scenario {}: [generate]/[train]/[eval]", path.display()))?;
    let g = &pipeline.generate;
    if !(g.torque_scale > 0.0 && g.torque_scale <= 1.0) {
        bail!(
            "{}: [generate] torque_scale {} must be in (0, 1]",
            path.display(),
            g.torque_scale
        );
    }
    if !(g.position_margin >= 0.0 && g.position_margin < 0.2) {
        bail!(
            "{}: [generate] position_margin {} rad must be in [0, 0.2)",
            path.display(),
            g.position_margin
        );
    }
    if !(g.dt > 0.0 && g.dt <= 0.1) || g.chunk_size == 0 {
        bail!(
            "{}: [generate] dt must be in (0, 0.1] s and chunk_size > 0",
            path.display()
        );
    }
    if scenario.regions.len() != 2 {
        bail!(
            "{}: the pipeline needs exactly two [[regions]] (start box, goal box), found {}",
            path.display(),
            scenario.regions.len()
        );
    }
    if scenario.payloads.masses_kg.is_empty() {
        bail!("{}: [payloads] masses_kg is empty", path.display());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let urdf_path = dir.join(&scenario.robot.urdf);
    let urdf_text = std::fs::read_to_string(&urdf_path)
        .with_context(|| format!("reading robot {}", urdf_path.display()))?;
    let spec = tomp_dynamics::ChainSpec {
        base: scenario.robot.base.clone(),
        tip: scenario.robot.tip.clone(),
    };
    let model = Model::from_urdf_str_with(&urdf_text, &spec)
        .with_context(|| format!("loading robot {}", urdf_path.display()))?;
    let pools = build_pools_as::<Vec<f64>>(&scenario, &model, &scenario.robot.urdf)
        .context("building pools")?;
    for r in &pools.regions {
        if r.q.is_empty() {
            bail!(
                "region `{}`: no pose reachable with the scenario's configuration",
                r.name
            );
        }
    }
    Ok(Loaded {
        scenario,
        pipeline,
        urdf_text,
        model,
        pools,
    })
}

impl Loaded {
    /// Joint vectors of each region that enter the query list (`subset`, `count` override the file).
    pub fn chosen(&self, subset: &str, count: Option<usize>) -> Result<Vec<Vec<Vec<f64>>>> {
        let method = match subset {
            "all" => return Ok(self.pools.regions.iter().map(|r| r.q.clone()).collect()),
            "mi" => Method::Mi,
            "entropy" => Method::Entropy,
            "random" => Method::Random,
            other => bail!("subset {other:?}: expected all, mi, entropy or random"),
        };
        let count = count
            .or(self.pipeline.generate.count)
            .unwrap_or(self.scenario.selection.count);
        let chosen = select_pools(&self.pools, method, count, self.pipeline.generate.seed)
            .context("selection")?;
        Ok(chosen.regions.into_iter().map(|r| r.q).collect())
    }

    /// The deterministic query list `A_1 x A_2 x payloads` (and `A_2 x A_1 x payloads` with
    /// `both_directions`): `x = (q_start, q_goal, mass)`.
    pub fn queries(&self, sets: &[Vec<Vec<f64>>], both_directions: bool) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        let mut pair = |a: &[Vec<f64>], b: &[Vec<f64>]| {
            for qi in a {
                for qf in b {
                    for &m in &self.scenario.payloads.masses_kg {
                        let mut x = Vec::with_capacity(qi.len() + qf.len() + 1);
                        x.extend_from_slice(qi);
                        x.extend_from_slice(qf);
                        x.push(m);
                        out.push(x);
                    }
                }
            }
        };
        pair(&sets[0], &sets[1]);
        if both_directions {
            pair(&sets[1], &sets[0]);
        }
        out
    }

    /// The largest payload mass of the scenario (kg).
    pub fn heaviest_payload(&self) -> f64 {
        self.scenario
            .payloads
            .masses_kg
            .iter()
            .copied()
            .fold(0.0, f64::max)
    }

    /// Payload centre of mass in the tip frame, m.
    pub fn payload_com(&self) -> [f64; 3] {
        self.scenario.payloads.com_m
    }

    /// The point-mass payload of `mass` kg at the scenario's centre of mass.
    pub fn payload(&self, mass: f64) -> tomp_dynamics::Payload {
        let c = self.scenario.payloads.com_m;
        tomp_dynamics::Payload::point_mass(mass, nalgebra::Vector3::new(c[0], c[1], c[2]))
    }

    /// Optimal-planner settings for this scenario (torque scale from `[generate]` unless given).
    pub fn optimal_settings(&self, torque_scale: f64) -> Result<OptSettings> {
        let s = self.pipeline.generate.optimal_settings(torque_scale);
        s.validate(self.model.nv)
            .context("optimal planner settings")?;
        Ok(s)
    }

    /// The model as the optimiser sees it (exact friction, which the optimiser bounds itself;
    /// the robot's real joint ranges; the position backoff is applied per query by
    /// [`super::solve_record`]).
    pub fn optimal_dynamics(&self) -> Result<ModelDynamics> {
        Ok(ModelDynamics::new(self.model.clone()))
    }
}
