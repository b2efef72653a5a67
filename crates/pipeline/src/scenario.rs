//! The offline pipeline shared by `generate`, `train`, `eval` and `demo`: scenario sections the
//! pipeline adds to the scenario TOML, query lists and ground-truth solving.

use crate::dataset::{Record, status};
use crate::error::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::Path;
use tomp_active::{Method, PoolFile, Scenario, build_pools_as, select_pools};
use tomp_dynamics::Model;
use tomp_optimal::{ModelDynamics, RobotDynamics, Settings as OptSettings, Status, Workspace};

/// `[generate]` of a scenario file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GenerateConfig {
    /// Torque limit scale of the ground truth (backoff: 0.97 = 3 % below the limits).
    pub torque_scale: f64,
    /// Sample period of the stored trajectories, s.
    pub dt: f64,
    /// Queries per chunk (what a kill can lose).
    pub chunk_size: usize,
    /// Which pool points enter the query list: "all", "mi", "entropy" or "random".
    pub subset: String,
    /// Points per region when `subset` is not "all" (default: `[selection] count`).
    pub count: Option<usize>,
    /// Seed of the random subset.
    pub seed: u64,
    /// Also generate region 2 -> region 1 queries.
    pub both_directions: bool,
    /// Base settings of the optimal planner: `"default"` ([`OptSettings::default`], 32
    /// intervals) or `"fine"` ([`OptSettings::fine`], 80 intervals and a weaker jerk regulariser:
    /// within 0.05 % of a 96-interval IPOPT transcription on average against 1.5 %, at about 5x
    /// the CPU time; BENCHMARKS.md). `intervals`, `jerk_penalty` and `jerk_limit` override it.
    pub optimal: OptimalPreset,
    /// Transcription intervals of the optimal planner (default: the preset's).
    pub intervals: Option<usize>,
    /// Weight of the optimal planner's jerk regulariser (default: the preset's).
    pub jerk_penalty: Option<f64>,
    /// Jerk limit of every joint, rad/s^3 (default: the optimal planner's).
    pub jerk_limit: Option<f64>,
    /// Position backoff, rad: the ground truth keeps this far inside every joint's range, so that
    /// a learned trajectory that overshoots the optimum a little still respects the real limits
    /// (the position analogue of the torque backoff).
    pub position_margin: f64,
}

impl Default for GenerateConfig {
    fn default() -> Self {
        Self {
            torque_scale: 1.0,
            dt: 0.004,
            chunk_size: 64,
            subset: "all".into(),
            count: None,
            seed: 0,
            both_directions: false,
            optimal: OptimalPreset::Default,
            intervals: None,
            jerk_penalty: None,
            jerk_limit: None,
            position_margin: 0.025,
        }
    }
}

impl GenerateConfig {
    /// The optimal planner's settings this section asks for (preset, then the overrides), at
    /// `torque_scale`; not validated (see [`Loaded::optimal_settings`]).
    pub fn optimal_settings(&self, torque_scale: f64) -> OptSettings {
        let base = match self.optimal {
            OptimalPreset::Default => OptSettings::default(),
            OptimalPreset::Fine => OptSettings::fine(),
        };
        let mut s = OptSettings {
            torque_scale,
            ..base
        };
        if let Some(n) = self.intervals {
            s.intervals = n;
        }
        if let Some(w) = self.jerk_penalty {
            s.jerk_penalty = w;
        }
        if let Some(j) = self.jerk_limit {
            s.jerk_limit = j;
        }
        s
    }
}

/// Base settings of the optimal planner named in `[generate] optimal`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimalPreset {
    /// [`OptSettings::default`].
    #[default]
    Default,
    /// [`OptSettings::fine`].
    Fine,
}

/// The pipeline's sections of a scenario file (the `active` crate reads the others).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PipelineFile {
    /// `[generate]`.
    #[serde(default)]
    pub generate: GenerateConfig,
    /// `[train]` (interpreted by `tomp train`).
    #[serde(default)]
    pub train: toml::Table,
    /// `[eval]` (interpreted by `tomp eval`).
    #[serde(default)]
    pub eval: toml::Table,
}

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
    /// [`solve_record`]).
    pub fn optimal_dynamics(&self) -> Result<ModelDynamics> {
        Ok(ModelDynamics::new(self.model.clone()))
    }
}

/// Joint ranges of one ground-truth query with a position backoff `margin` (rad): each range is
/// shrunk by `margin` on both sides, but never past the query's own start and goal, so a query
/// that starts or ends near a limit is still solved (only the motion between is kept inside).
pub fn backed_off_limits(
    lower: &[f64],
    upper: &[f64],
    q_start: &[f64],
    q_goal: &[f64],
    margin: f64,
) -> (Vec<f64>, Vec<f64>) {
    let lo = (0..lower.len())
        .map(|j| {
            (lower[j] + margin)
                .min(q_start[j])
                .min(q_goal[j])
                .max(lower[j])
        })
        .collect();
    let hi = (0..upper.len())
        .map(|j| {
            (upper[j] - margin)
                .max(q_start[j])
                .max(q_goal[j])
                .min(upper[j])
        })
        .collect();
    (lo, hi)
}

/// One ground-truth solve, as a dataset record (failed solves keep their status, no samples).
/// `limits` are the real joint ranges `(lower, upper)` and `margin` the position backoff (0 for
/// an evaluation reference).
#[allow(clippy::too_many_arguments)]
pub fn solve_record(
    dynamics: &mut ModelDynamics,
    ws: &mut Workspace,
    settings: &OptSettings,
    x: &[f64],
    com: [f64; 3],
    dt: f64,
    limits: (&[f64], &[f64]),
    margin: f64,
) -> (Record, Option<tomp_optimal::Solution>) {
    let n = (x.len() - 1) / 2;
    let (lo, hi) = backed_off_limits(limits.0, limits.1, &x[..n], &x[n..2 * n], margin);
    dynamics.model.lower.copy_from_slice(&lo);
    dynamics.model.upper.copy_from_slice(&hi);
    let failed = |st: u8| Record {
        index: 0,
        x: x.to_vec(),
        status: st,
        duration: f64::NAN,
        q: vec![],
        qd: vec![],
        qdd: vec![],
    };
    if dynamics.set_payload(x[2 * n], com).is_err() {
        return (failed(status::INFEASIBLE), None);
    }
    let sol = match ws.solve(dynamics, &x[..n], &x[n..2 * n], settings) {
        Ok(s) => s,
        Err(_) => return (failed(status::NUMERICAL_ERROR), None),
    };
    let st = match sol.status {
        Status::Solved => status::SOLVED,
        Status::MaxIterations => status::MAX_ITERATIONS,
        Status::Infeasible => status::INFEASIBLE,
        _ => status::NUMERICAL_ERROR,
    };
    if st != status::SOLVED {
        return (failed(st), Some(sol));
    }
    let s = sol.trajectory.sample(dynamics, dt);
    let flat = |v: &Vec<Vec<f64>>| v.iter().flatten().copied().collect::<Vec<f64>>();
    let r = Record {
        index: 0,
        x: x.to_vec(),
        status: st,
        duration: sol.trajectory.duration,
        q: flat(&s.q),
        qd: flat(&s.qd),
        qdd: flat(&s.qdd),
    };
    (r, Some(sol))
}

#[cfg(test)]
mod tests {
    use super::{OptSettings, PipelineFile, backed_off_limits};

    #[test]
    fn the_generate_section_picks_a_preset_and_overrides_it() {
        let parse = |t: &str| toml::from_str::<PipelineFile>(t);
        let default = parse("[generate]\n")
            .unwrap()
            .generate
            .optimal_settings(0.97);
        assert_eq!(default.intervals, OptSettings::default().intervals);
        assert_eq!(default.torque_scale, 0.97);
        let fine = parse("[generate]\noptimal = \"fine\"\n").unwrap();
        let s = fine.generate.optimal_settings(1.0);
        let f = OptSettings::fine();
        assert_eq!((s.intervals, s.jerk_penalty), (f.intervals, f.jerk_penalty));
        assert_ne!(s.intervals, default.intervals);
        let over = parse("[generate]\noptimal = \"fine\"\nintervals = 64\njerk_penalty = 1e-6\n")
            .unwrap()
            .generate
            .optimal_settings(1.0);
        assert_eq!((over.intervals, over.jerk_penalty), (64, 1e-6));
        assert_eq!(over.max_iterations, f.max_iterations);
        // An unknown preset is an error that names it.
        let err = parse("[generate]\noptimal = \"coarse\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("coarse"), "{err}");
    }

    #[test]
    fn position_backoff_never_excludes_the_query_itself() {
        let (lo, hi) = (vec![-1.0, -1.0], vec![1.0, 1.0]);
        // Joint 0 far from its limits: shrunk by the margin; joint 1 starts near its upper limit
        // and ends near its lower one: the range keeps both ends.
        let (l, h) = backed_off_limits(&lo, &hi, &[0.0, 0.98], &[0.2, -0.99], 0.05);
        assert_eq!(l, vec![-0.95, -0.99]);
        assert_eq!(h, vec![0.95, 0.98]);
        // Zero margin: the real limits.
        let (l, h) = backed_off_limits(&lo, &hi, &[0.0, 0.98], &[0.2, -0.99], 0.0);
        assert_eq!((l, h), (lo, hi));
    }
}
