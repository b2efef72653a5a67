//! A scenario's ground-truth generation: the query list `A_1 x A_2 x payloads`, the dataset
//! metadata, and the run with the optimal planner (chunked, resumable, shardable; see
//! [`crate::chunked`]).

use crate::chunked::{GenerateReport, generate, pending_queries};
use crate::dataset::{self, DATASET_VERSION, DatasetMeta};
use crate::error::{Context, Result, bail};
use crate::progress::Progress;
use crate::scenario::Loaded;
use std::cell::RefCell;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use tomp_optimal::RobotDynamics as _;
use tomp_optimal::{ModelDynamics, Workspace};

/// Everything a generation needs: the scenario, the dataset metadata, the query list and the
/// ground-truth settings.
pub struct GenerationPlan {
    /// The scenario.
    pub loaded: Loaded,
    /// Dataset metadata.
    pub meta: DatasetMeta,
    /// Global query list.
    pub queries: Vec<Vec<f64>>,
    /// Ground-truth settings.
    pub settings: tomp_optimal::Settings,
}

/// Builds the query list and metadata of a generation.
pub fn plan_generation(
    loaded: Loaded,
    torque_scale: Option<f64>,
    subset: Option<&str>,
    count: Option<usize>,
    shard: (usize, usize),
) -> Result<GenerationPlan> {
    let g = loaded.pipeline.generate.clone();
    let torque_scale = torque_scale.unwrap_or(g.torque_scale);
    if !(torque_scale > 0.0 && torque_scale <= 1.0) {
        bail!("torque scale {torque_scale} must be in (0, 1]");
    }
    let subset = subset.unwrap_or(&g.subset).to_string();
    let sets = loaded.chosen(&subset, count)?;
    let queries = loaded.queries(&sets, g.both_directions);
    let settings = loaded.optimal_settings(torque_scale)?;
    let meta = DatasetMeta {
        format: "tomp-dataset".into(),
        version: DATASET_VERSION,
        robot_name: loaded.model.name.clone(),
        urdf_sha256: tomp_planner::file::sha256_hex(&loaded.urdf_text),
        scenario: loaded.scenario.name.clone(),
        dof: loaded.model.nv,
        dt: g.dt,
        torque_scale,
        total_queries: queries.len(),
        chunk_size: g.chunk_size,
        shard,
        generator: serde_json::json!({
            "subset": subset,
            "points_per_region": sets.iter().map(|s| s.len()).collect::<Vec<_>>(),
            "both_directions": g.both_directions,
            "payloads_kg": loaded.scenario.payloads.masses_kg,
            "payload_com_m": loaded.payload_com(),
            "intervals": settings.intervals,
            "jerk_limit": settings.jerk_limit,
            "jerk_limits": settings.jerk_limits,
            "jerk_penalty": settings.jerk_penalty,
            "max_iterations": settings.max_iterations,
            "tol_step": settings.tol_step,
            "tol_feasibility": settings.tol_feasibility,
            "friction_window": settings.friction_window,
            "position_margin": g.position_margin,
            "base": loaded.scenario.robot.base,
            "tip": loaded.scenario.robot.tip,
        }),
    };
    Ok(GenerationPlan {
        loaded,
        meta,
        queries,
        settings,
    })
}

/// Runs (or resumes) a planned generation into `out`; `stop` ends it after the chunk in flight.
pub fn run_generation(
    p: &GenerationPlan,
    out: &Path,
    progress: &dyn Progress,
    stop: &AtomicBool,
) -> Result<GenerateReport> {
    let pending = pending_queries(out, &p.meta)?;
    // The dataset carries its robot, so training needs nothing else.
    dataset::create_or_resume(out, &p.meta)?;
    let urdf = out.join("robot.urdf");
    std::fs::write(&urdf, &p.loaded.urdf_text)
        .with_context(|| format!("writing {}", urdf.display()))?;
    progress.start(&format!("generate {}", p.meta.scenario), pending);
    let dynamics = p.loaded.optimal_dynamics()?;
    let (lower, upper) = (p.loaded.model.lower.clone(), p.loaded.model.upper.clone());
    let margin = p.loaded.pipeline.generate.position_margin;
    let com = p.loaded.payload_com();
    thread_local! {
        static WS: RefCell<Option<(ModelDynamics, Workspace)>> = const { RefCell::new(None) };
    }
    let report = generate(
        out,
        &p.meta,
        &p.queries,
        |_, x| {
            WS.with(|cell| {
                let mut slot = cell.borrow_mut();
                let (d, ws) = slot.get_or_insert_with(|| {
                    (dynamics.clone(), Workspace::new(dynamics.nv(), &p.settings))
                });
                crate::scenario::solve_record(
                    d,
                    ws,
                    &p.settings,
                    x,
                    com,
                    p.meta.dt,
                    (&lower, &upper),
                    margin,
                )
                .0
            })
        },
        || progress.advance(1),
        stop,
    )?;
    progress.finish();
    Ok(report)
}
