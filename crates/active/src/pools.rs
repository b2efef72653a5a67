//! Joint-space pools: every grid pose of a region through the scenario's inverse kinematics (analytic
//! OPW or UR with one fixed configuration, or damped least squares continued from a seed), and the
//! records written to `pools.json` / `chosen.json`.
//!
//! The pool types are generic over the joint vector `Q` ([`JointVector`]): `[f64; 6]` (the default, what
//! the 6-axis pipeline uses) or `Vec<f64>` for any joint count. Both are written as JSON arrays, so a
//! `pools.json` reads back as either.

use crate::detect::find_seed;
use crate::error::ActiveError;
use crate::ik_choice::{ConfigSpec, IkSolver};
use crate::region::RegionSpec;
use crate::select::{Method, SelectionSettings, VarianceKind, select};
use crate::task::{PoolTask, SelectionConfig};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use tomp_dynamics::ik::{
    self, DlsSettings, DlsStatus, DlsWorkspace, OpwParameters, UrParameters, ik_dls_in_place,
};
use tomp_dynamics::{Data, Model, tool_pose};

/// A joint vector as stored in pools: `[f64; N]` (fixed joint count) or `Vec<f64>` (any).
pub trait JointVector:
    Clone + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned + AsRef<[f64]>
{
    /// The vector of `q`, or `None` when this type cannot hold `q.len()` joints.
    fn from_slice(q: &[f64]) -> Option<Self>;
}

impl<const N: usize> JointVector for [f64; N]
where
    [f64; N]: Serialize + DeserializeOwned,
{
    fn from_slice(q: &[f64]) -> Option<Self> {
        q.try_into().ok()
    }
}

impl JointVector for Vec<f64> {
    fn from_slice(q: &[f64]) -> Option<Self> {
        Some(q.to_vec())
    }
}

/// A pose as stored in files: grid index, orientation index, position and unit quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseRecord {
    /// Grid index per axis of the region's box.
    pub grid: [usize; 3],
    /// Index into the region's orientation list (0 = base orientation).
    pub orientation: usize,
    /// Tool position in the base frame, m.
    pub position: [f64; 3],
    /// Tool orientation in the base frame as a unit quaternion `[w, x, y, z]`.
    pub quaternion: [f64; 4],
}

impl PoseRecord {
    /// The pose as an isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.quaternion;
        Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }
}

/// Why a pose was left out of a pool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RejectReason {
    /// The chosen configuration branch does not reach the pose (outside the workspace).
    Unreachable,
    /// The solution of the chosen branch violates joint limits.
    OutOfLimits {
        /// 0-based indices of the joints outside their range.
        joints: Vec<usize>,
        /// The solution, rad (one entry per joint).
        q: Vec<f64>,
    },
}

/// A pose that did not make it into the pool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rejection {
    /// The pose.
    pub pose: PoseRecord,
    /// Why.
    pub reason: RejectReason,
}

/// The pool of one region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionPool<Q = [f64; 6]> {
    /// Region name.
    pub name: String,
    /// Grid poses tried (grid points times orientations).
    pub tried: usize,
    /// Joint vectors of the accepted poses, rad (one entry per joint); index = pool index.
    pub q: Vec<Q>,
    /// Accepted poses, parallel to `q`.
    pub poses: Vec<PoseRecord>,
    /// Poses left out, with the reason.
    pub rejected: Vec<Rejection>,
    /// Largest forward-kinematics position error `|p(q) - p*|` over the pool, m (IK check).
    pub max_position_error: f64,
    /// Span `max - min` of each joint over the pool, rad (one entry per joint).
    pub joint_span: Q,
}

/// Robot information recorded with the pools.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotRecord {
    /// Model name from the URDF.
    pub name: String,
    /// URDF path as given in the scenario.
    pub urdf: String,
    /// Joint names of the chain.
    pub joint_names: Vec<String>,
    /// The inverse-kinematics solver (absent in files written before the choice existed: OPW).
    #[serde(default)]
    pub ik: IkSolver,
    /// The IK configuration used for every pose (analytic solvers).
    pub configuration: ConfigSpec,
}

/// Contents of `pools.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoolFile<Q = [f64; 6]> {
    /// Scenario name.
    pub scenario: String,
    /// Robot and configuration.
    pub robot: RobotRecord,
    /// Selection kernel of the scenario (used by `tomp select`).
    pub selection: SelectionConfig,
    /// One pool per region, in scenario order.
    pub regions: Vec<RegionPool<Q>>,
}

fn record(grid: [usize; 3], orientation: usize, pose: &Isometry3<f64>) -> PoseRecord {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    PoseRecord {
        grid,
        orientation,
        position: [t.x, t.y, t.z],
        quaternion: [q.w, q.i, q.j, q.k],
    }
}

/// What the solver made of one pose.
#[derive(Clone, Debug, PartialEq)]
pub enum PoseOutcome {
    /// A joint vector within limits, rad (one entry per joint).
    Solved(Vec<f64>),
    /// The solver's branch does not reach the pose (numeric: did not converge).
    Unreachable,
    /// The branch's solution violates joint limits.
    OutOfLimits {
        /// 0-based indices of the joints outside their range.
        joints: Vec<usize>,
        /// The solution, rad.
        q: Vec<f64>,
    },
}

/// `closest_equivalent(q, reference)` of an analytic solver.
type Nearest<'a> = dyn Fn(&[f64; 6], &[f64; 6]) -> Option<[f64; 6]> + 'a;

/// The scenario's inverse kinematics, set up once for a model: the same answers for `tomp sample`, the
/// test queries of an evaluation and anything else that turns task-space poses into joint vectors.
#[derive(Clone, Debug)]
pub enum PoseSolver {
    /// Analytic OPW with one configuration.
    Opw(OpwParameters, ik::Configuration),
    /// Analytic UR with one configuration.
    Ur(UrParameters, ik::Configuration),
    /// Damped least squares with held joints; the seed of the first solve.
    Numeric {
        /// The robot model.
        model: Box<Model>,
        /// Kinematics workspace.
        data: Box<Data>,
        /// DLS scratch.
        work: DlsWorkspace,
        /// DLS settings (held joints included).
        settings: DlsSettings,
        /// Scenario seed (or the one found at the first region's centre), rad.
        seed: Vec<f64>,
        /// Largest accepted position error, m.
        tolerance: f64,
    },
}

impl PoseSolver {
    /// The solver the task names (a scenario's `[robot]`), for `model` (the URDF the scenario
    /// names).
    pub fn new(task: impl Into<PoolTask>, model: &Model) -> Result<Self, ActiveError> {
        let task = task.into();
        let robot = &task;
        let config = robot.configuration.to_ik();
        let bad = |reason: String| ActiveError::InvalidScenario {
            context: "robot".into(),
            reason,
        };
        match robot.ik {
            IkSolver::Opw => OpwParameters::from_model(model)
                .map(|p| PoseSolver::Opw(p, config))
                .map_err(|e| {
                    ActiveError::Robot(format!("OPW parameters of `{}`: {e}", model.name))
                }),
            IkSolver::Ur => UrParameters::from_model(model)
                .map(|p| PoseSolver::Ur(p, config))
                .map_err(|e| ActiveError::Robot(format!("UR parameters of `{}`: {e}", model.name))),
            IkSolver::Numeric => {
                let n = robot
                    .numeric
                    .as_ref()
                    .ok_or_else(|| bad("ik = \"numeric\" needs [robot.numeric]".into()))?;
                if let Some(seed) = &n.seed {
                    if seed.len() != model.nv {
                        return Err(bad(format!(
                            "numeric.seed has {} entries, `{}` has {} joints",
                            seed.len(),
                            model.name,
                            model.nv
                        )));
                    }
                    for (j, v) in seed.iter().enumerate() {
                        if !(v.is_finite() && *v >= model.lower[j] && *v <= model.upper[j]) {
                            return Err(bad(format!(
                                "numeric.seed[{j}] = {v} rad is outside joint `{}`'s range [{}, {}]",
                                model.joint_names[j], model.lower[j], model.upper[j]
                            )));
                        }
                    }
                }
                if !(n.position_tolerance.is_finite() && n.position_tolerance > 0.0) {
                    return Err(bad(format!(
                        "numeric.position_tolerance = {} must be finite and > 0",
                        n.position_tolerance
                    )));
                }
                let mut locked = Vec::with_capacity(n.hold.len());
                for name in &n.hold {
                    let j = model
                        .joint_names
                        .iter()
                        .position(|x| x == name)
                        .ok_or_else(|| {
                            bad(format!(
                                "numeric.hold names `{name}`, not a joint of the chain ({})",
                                model.joint_names.join(", ")
                            ))
                        })?;
                    locked.push(j);
                }
                let free = model.nv - locked.len();
                if free < 6 {
                    return Err(bad(format!(
                        "numeric.hold leaves {free} free joints; a tool pose needs 6"
                    )));
                }
                // no seed in the file: the one `tomp init` would write, found at the first region's
                // centre pose (held joints at the middle of their range)
                let seed = match &n.seed {
                    Some(s) => s.clone(),
                    None => {
                        let first = task.regions.first().ok_or_else(|| {
                            bad("numeric.seed: no seed and no [[regions]] to find one at".into())
                        })?;
                        find_seed(model, &first.centre_pose(), &locked, n.position_tolerance)
                            .map_err(|e| {
                                bad(format!(
                                    "no numeric.seed given, and none found at region `{}`'s \
                                     centre: {e}; give [robot.numeric] seed",
                                    first.name
                                ))
                            })?
                            .q
                    }
                };
                let settings = DlsSettings {
                    locked_joints: locked,
                    position_tolerance: n.position_tolerance.min(1e-10),
                    ..DlsSettings::default()
                };
                Ok(PoseSolver::Numeric {
                    model: Box::new(model.clone()),
                    data: Box::new(Data::new(model)),
                    work: DlsWorkspace::new(model),
                    settings,
                    seed,
                    tolerance: n.position_tolerance,
                })
            }
        }
    }

    /// IK of `pose`. Analytic solvers return the 2π-equivalent within limits nearest to `reference`
    /// (when given); the numeric solver starts from `reference` (or the scenario seed) and holds the
    /// scenario's held joints at the start's values.
    pub fn solve(
        &mut self,
        pose: &Isometry3<f64>,
        reference: Option<&[f64]>,
    ) -> Result<PoseOutcome, ActiveError> {
        let ik_err = |e: ik::IkError| ActiveError::Robot(format!("IK: {e}"));
        let analytic = |sol: Option<ik::AnalyticSolution>,
                        lower: &[f64; 6],
                        upper: &[f64; 6],
                        nearest: &Nearest| {
            let Some(sol) = sol else {
                return PoseOutcome::Unreachable;
            };
            if !sol.within_limits {
                return PoseOutcome::OutOfLimits {
                    joints: (0..6)
                        .filter(|&i| sol.q[i] < lower[i] || sol.q[i] > upper[i])
                        .collect(),
                    q: sol.q.to_vec(),
                };
            }
            let q = match reference.and_then(|r| <[f64; 6]>::try_from(r).ok()) {
                Some(r) => nearest(&sol.q, &r).unwrap_or(sol.q),
                None => sol.q,
            };
            PoseOutcome::Solved(q.to_vec())
        };
        match self {
            PoseSolver::Opw(p, config) => {
                let sol = ik::opw_inverse_with(p, pose, *config).map_err(ik_err)?;
                Ok(analytic(sol, &p.lower, &p.upper, &|q, r| {
                    p.closest_equivalent(q, r)
                }))
            }
            PoseSolver::Ur(p, config) => {
                let sol = ik::ur_inverse(p, pose)
                    .map_err(ik_err)?
                    .get(*config)
                    .copied();
                Ok(analytic(sol, &p.lower, &p.upper, &|q, r| {
                    p.closest_equivalent(q, r)
                }))
            }
            PoseSolver::Numeric {
                model,
                data,
                work,
                settings,
                seed,
                tolerance,
            } => {
                let mut q = reference.unwrap_or(seed).to_vec();
                if q.len() != model.nv {
                    return Err(ActiveError::Robot(format!(
                        "IK reference has {} entries, the robot has {} joints",
                        q.len(),
                        model.nv
                    )));
                }
                // held joints keep the scenario's value, whatever the reference says
                for &j in &settings.locked_joints {
                    q[j] = seed[j];
                }
                let report =
                    ik_dls_in_place(model, data, work, pose, &mut q, settings).map_err(ik_err)?;
                let ok = report.status == DlsStatus::Converged
                    || (report.position_error <= *tolerance
                        && report.orientation_error <= *tolerance);
                Ok(if ok {
                    PoseOutcome::Solved(q)
                } else {
                    PoseOutcome::Unreachable
                })
            }
        }
    }

    /// Tool pose of `q` (for the pool's IK check).
    fn forward(&mut self, q: &[f64]) -> Isometry3<f64> {
        match self {
            PoseSolver::Opw(p, _) => p.forward(&q.try_into().unwrap_or([0.0; 6])),
            PoseSolver::Ur(p, _) => p.forward(&q.try_into().unwrap_or([0.0; 6])),
            PoseSolver::Numeric { model, data, .. } => tool_pose(model, data, q),
        }
    }

    /// Joints of the robot.
    pub fn dof(&self) -> usize {
        match self {
            PoseSolver::Opw(..) | PoseSolver::Ur(..) => 6,
            PoseSolver::Numeric { model, .. } => model.nv,
        }
    }

    fn is_numeric(&self) -> bool {
        matches!(self, PoseSolver::Numeric { .. })
    }
}

/// Build the pool of one region with the scenario's solver; unreachable and out-of-limit poses are
/// recorded in `rejected`. Joint angles are made continuous over the pool: analytic solutions are
/// replaced by their `2 pi`-equivalent within limits nearest to the solution at the box centre with the
/// base orientation (so axis 6 of the IRB 1100, range +-400 deg, does not jump by a turn); the numeric
/// solver solves the centre from `reference` (or the scenario seed), then the grid poses in order of
/// distance from the centre, each from the solution of the nearest pose already solved (position
/// distance plus 0.1 m per rad of orientation difference), so the pool stays on one branch.
pub fn build_region_pool<Q: JointVector>(
    region: &RegionSpec,
    solver: &mut PoseSolver,
    reference: Option<&[f64]>,
) -> Result<RegionPool<Q>, ActiveError> {
    region.validate(&region.name)?;
    let poses = region.poses();
    let c = region.centre_point();
    let r0 = region.orientation.rotations()[0];
    let centre_pose = Isometry3::from_parts(
        Translation3::new(c[0], c[1], c[2]),
        UnitQuaternion::from_rotation_matrix(&r0),
    );
    let ctx = |e: ActiveError| match e {
        ActiveError::Robot(m) => ActiveError::Robot(format!("region `{}`: {m}", region.name)),
        other => other,
    };
    // with a reference, the analytic solvers return the centre's 2π-equivalent nearest to it, and the
    // numeric solver starts there
    let centre = match solver.solve(&centre_pose, reference).map_err(ctx)? {
        PoseOutcome::Solved(q) => Some(q),
        _ => None,
    };
    let mut outcomes: Vec<Option<PoseOutcome>> = vec![None; poses.len()];
    if solver.is_numeric() {
        let Some(centre) = centre else {
            return Err(ActiveError::Robot(format!(
                "region `{}`: the numeric solver does not reach the box centre from the seed; give a \
                 seed nearer its solution",
                region.name
            )));
        };
        let distance = |a: &Isometry3<f64>, b: &Isometry3<f64>| {
            (a.translation.vector - b.translation.vector).norm()
                + 0.1 * a.rotation.angle_to(&b.rotation)
        };
        let mut order: Vec<usize> = (0..poses.len()).collect();
        order.sort_by(|&a, &b| {
            distance(&poses[a].pose, &centre_pose)
                .total_cmp(&distance(&poses[b].pose, &centre_pose))
        });
        let mut solved: Vec<(usize, Vec<f64>)> = Vec::with_capacity(poses.len());
        for &i in &order {
            let start = solved
                .iter()
                .min_by(|a, b| {
                    distance(&poses[a.0].pose, &poses[i].pose)
                        .total_cmp(&distance(&poses[b.0].pose, &poses[i].pose))
                })
                .map_or(centre.as_slice(), |s| s.1.as_slice())
                .to_vec();
            let out = solver.solve(&poses[i].pose, Some(&start)).map_err(ctx)?;
            if let PoseOutcome::Solved(q) = &out {
                solved.push((i, q.clone()));
            }
            outcomes[i] = Some(out);
        }
    } else {
        let mut reference = centre;
        for (i, gp) in poses.iter().enumerate() {
            let out = solver.solve(&gp.pose, reference.as_deref()).map_err(ctx)?;
            if let (None, PoseOutcome::Solved(q)) = (&reference, &out) {
                reference = Some(q.clone());
            }
            outcomes[i] = Some(out);
        }
    }
    let mut pool = RegionPool {
        name: region.name.clone(),
        tried: poses.len(),
        q: Vec::with_capacity(poses.len()),
        poses: Vec::with_capacity(poses.len()),
        rejected: Vec::new(),
        max_position_error: 0.0,
        joint_span: Q::from_slice(&vec![0.0; solver.dof()])
            .ok_or_else(|| too_many(solver.dof()))?,
    };
    for (gp, out) in poses.iter().zip(outcomes) {
        let rec = record(gp.grid, gp.orientation, &gp.pose);
        match out.unwrap_or(PoseOutcome::Unreachable) {
            PoseOutcome::Unreachable => pool.rejected.push(Rejection {
                pose: rec,
                reason: RejectReason::Unreachable,
            }),
            PoseOutcome::OutOfLimits { joints, q } => pool.rejected.push(Rejection {
                pose: rec,
                reason: RejectReason::OutOfLimits { joints, q },
            }),
            PoseOutcome::Solved(q) => {
                let err =
                    (solver.forward(&q).translation.vector - gp.pose.translation.vector).norm();
                pool.max_position_error = pool.max_position_error.max(err);
                pool.q
                    .push(Q::from_slice(&q).ok_or_else(|| too_many(q.len()))?);
                pool.poses.push(rec);
            }
        }
    }
    let nv = solver.dof();
    let span: Vec<f64> = (0..nv)
        .map(|j| {
            let (lo, hi) = pool
                .q
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                    (lo.min(q.as_ref()[j]), hi.max(q.as_ref()[j]))
                });
            if pool.q.is_empty() { 0.0 } else { hi - lo }
        })
        .collect();
    pool.joint_span = Q::from_slice(&span).ok_or_else(|| too_many(nv))?;
    Ok(pool)
}

/// The solution at a region's centre with its base orientation (the pool's continuity reference).
fn centre_solution(
    region: &RegionSpec,
    solver: &mut PoseSolver,
) -> Result<Option<Vec<f64>>, ActiveError> {
    let c = region.centre_point();
    let pose = Isometry3::from_parts(
        Translation3::new(c[0], c[1], c[2]),
        UnitQuaternion::from_rotation_matrix(&region.orientation.rotations()[0]),
    );
    Ok(match solver.solve(&pose, None)? {
        PoseOutcome::Solved(q) => Some(q),
        _ => None,
    })
}

fn too_many(nv: usize) -> ActiveError {
    ActiveError::Robot(format!(
        "the robot has {nv} joints, more or fewer than this pool's joint vector type holds \
         (use build_pools_as::<Vec<f64>> for any joint count)"
    ))
}

/// Build the pools of every region of a scenario for a robot model (the URDF the scenario names,
/// loaded by the caller; `urdf_label` is recorded as given), with `[f64; 6]` joint vectors (an error for
/// a robot without exactly six joints; see [`build_pools_as`]).
pub fn build_pools(
    task: impl Into<PoolTask>,
    model: &Model,
    urdf_label: &str,
) -> Result<PoolFile, ActiveError> {
    build_pools_as::<[f64; 6]>(task, model, urdf_label)
}

/// [`build_pools`] with any joint vector type (`Vec<f64>`: any joint count). The numeric solver starts
/// each region after the first from the first region's centre solution.
pub fn build_pools_as<Q: JointVector>(
    task: impl Into<PoolTask>,
    model: &Model,
    urdf_label: &str,
) -> Result<PoolFile<Q>, ActiveError> {
    let task = task.into();
    task.validate()?;
    if Q::from_slice(&vec![0.0; model.nv]).is_none() {
        return Err(too_many(model.nv));
    }
    let mut solver = PoseSolver::new(&task, model)?;
    if task.selection.length_scales.len() != model.nv {
        return Err(ActiveError::InvalidScenario {
            context: "selection.length_scales".into(),
            reason: format!(
                "{} entries, the robot has {} joints",
                task.selection.length_scales.len(),
                model.nv
            ),
        });
    }
    // With `continuous_regions`, every region after the first is made continuous with the first one's
    // centre solution, so that a joint with a range over one turn (UR: ±2π on every joint) does not
    // take the long way round between the boxes.
    let mut regions: Vec<RegionPool<Q>> = Vec::with_capacity(task.regions.len());
    let mut first_centre: Option<Vec<f64>> = None;
    for r in &task.regions {
        let pool = build_region_pool(r, &mut solver, first_centre.as_deref())?;
        if first_centre.is_none() && task.continuous_regions {
            first_centre = centre_solution(r, &mut solver)?;
        }
        regions.push(pool);
    }
    Ok(PoolFile {
        scenario: task.name.clone(),
        robot: RobotRecord {
            name: model.name.clone(),
            urdf: urdf_label.to_string(),
            joint_names: model.joint_names.clone(),
            ik: task.ik,
            configuration: task.configuration,
        },
        selection: task.selection,
        regions,
    })
}

/// Kernel and noise as recorded in `chosen.json` (everything needed to recompute the selection).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KernelRecord {
    /// Kernel name (`ard_rbf_no_half`: `k = s_f^2 exp(-sum (dx_i / l_i)^2)`).
    pub kind: String,
    /// Length scales, rad (one per joint).
    pub length_scales: Vec<f64>,
    /// Signal variance `s_f^2`.
    pub signal_variance: f64,
    /// Noise variance `sigma_n^2`.
    pub noise_variance: f64,
    /// `latent` (eq. 12) or `observed`.
    pub variance: VarianceKind,
    /// Relative tie tolerance (lowest index among ties).
    pub tie_tolerance: f64,
}

impl KernelRecord {
    /// Record of a settings value.
    pub fn from_settings(s: &SelectionSettings) -> Self {
        Self {
            kind: "ard_rbf_no_half".into(),
            length_scales: s.kernel.length_scales.clone(),
            signal_variance: s.kernel.signal_variance,
            noise_variance: s.noise_variance,
            variance: s.variance,
            tie_tolerance: s.tie_tolerance,
        }
    }

    /// Settings that reproduce the selection.
    pub fn to_settings(&self) -> SelectionSettings {
        SelectionSettings {
            kernel: tomp_sgpr::ArdRbf::new(self.length_scales.clone(), self.signal_variance),
            noise_variance: self.noise_variance,
            variance: self.variance,
            tie_tolerance: self.tie_tolerance,
        }
    }
}

/// The chosen points of one region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChosenRegion<Q = [f64; 6]> {
    /// Region name.
    pub name: String,
    /// Pool size the indices refer to.
    pub pool_size: usize,
    /// Seed used for this region (random method only).
    pub seed: Option<u64>,
    /// Chosen pool indices in pick order.
    pub indices: Vec<usize>,
    /// Score of each pick (see [`crate::Selection::scores`]).
    pub scores: Vec<f64>,
    /// Posterior variance of each pick given the earlier ones.
    pub variances: Vec<f64>,
    /// Joint vectors of the chosen points, rad (copied from the pool for convenience).
    pub q: Vec<Q>,
}

/// Contents of `chosen.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChosenFile<Q = [f64; 6]> {
    /// Scenario name.
    pub scenario: String,
    /// Selection rule.
    pub method: Method,
    /// Points requested per region.
    pub count: usize,
    /// Kernel and noise used.
    pub kernel: KernelRecord,
    /// One entry per region, in pool order.
    pub regions: Vec<ChosenRegion<Q>>,
}

/// Select `count` points from every region's pool with the pool file's kernel. For
/// [`Method::Random`], region `r` uses seed `seed + r` (wrapping), so regions differ.
pub fn select_pools<Q: JointVector>(
    pools: &PoolFile<Q>,
    method: Method,
    count: usize,
    seed: u64,
) -> Result<ChosenFile<Q>, ActiveError> {
    let settings = pools.selection.to_settings();
    settings.validate()?;
    let mut regions = Vec::with_capacity(pools.regions.len());
    for (r, pool) in pools.regions.iter().enumerate() {
        let region_seed = seed.wrapping_add(r as u64);
        let sel = select(&pool.q, &settings, method, count, region_seed).map_err(|e| match e {
            ActiveError::CountTooLarge {
                requested,
                available,
            } => ActiveError::InvalidSettings {
                field: "count",
                reason: format!(
                    "region `{}` has {available} candidates, {requested} requested",
                    pool.name
                ),
            },
            other => other,
        })?;
        regions.push(ChosenRegion {
            name: pool.name.clone(),
            pool_size: pool.q.len(),
            seed: (method == Method::Random).then_some(region_seed),
            q: sel.indices.iter().map(|&i| pool.q[i].clone()).collect(),
            indices: sel.indices,
            scores: sel.scores,
            variances: sel.variances,
        });
    }
    Ok(ChosenFile {
        scenario: pools.scenario.clone(),
        method,
        count,
        kernel: KernelRecord::from_settings(&settings),
        regions,
    })
}

impl<Q: JointVector> PoolFile<Q> {
    /// Pretty JSON text (`pools.json`); floats round-trip exactly.
    pub fn to_json(&self) -> Result<String, ActiveError> {
        serde_json::to_string_pretty(self).map_err(|e| ActiveError::Json(e.to_string()))
    }

    /// Parse `pools.json` text.
    pub fn from_json(text: &str) -> Result<Self, ActiveError> {
        serde_json::from_str(text).map_err(|e| ActiveError::Json(e.to_string()))
    }
}

impl<Q: JointVector> ChosenFile<Q> {
    /// Pretty JSON text (`chosen.json`); floats round-trip exactly.
    pub fn to_json(&self) -> Result<String, ActiveError> {
        serde_json::to_string_pretty(self).map_err(|e| ActiveError::Json(e.to_string()))
    }

    /// Parse `chosen.json` text.
    pub fn from_json(text: &str) -> Result<Self, ActiveError> {
        serde_json::from_str(text).map_err(|e| ActiveError::Json(e.to_string()))
    }
}
