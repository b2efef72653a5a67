//! `tomp.PlanOutput`: the result of a plan, its trajectory and how it was obtained.

use crate::dmp3::Primitive;
use crate::trajectory::{Origin, Trajectory};
use pyo3::prelude::*;
use std::sync::Arc;

fn warning_names(w: &tomp_planner::Warnings, dof: usize) -> Vec<String> {
    let mut v = Vec::new();
    for i in 0..(2 * dof + 1).min(64) {
        if w.outside_training_range >> i & 1 == 1 {
            let what = if i < dof {
                format!("q_start[{i}]")
            } else if i < 2 * dof {
                format!("q_goal[{}]", i - dof)
            } else {
                "payload".to_string()
            };
            v.push(format!("outside_training_range:{what}"));
        }
    }
    if w.high_novelty {
        v.push("high_novelty".into());
    }
    if w.duration_clamped {
        v.push("duration_clamped".into());
    }
    v
}

/// The result of `Planner.plan` (Ruckig's OutputParameter): the trajectory and how it was
/// obtained.
#[pyclass(module = "tomp", frozen)]
pub struct PlanOutput {
    out: tomp_planner::PlanOutput,
    trajectory: Py<Trajectory>,
    dof: usize,
}

impl PlanOutput {
    pub(crate) fn new(
        py: Python<'_>,
        mut out: tomp_planner::PlanOutput,
        origin: Arc<Origin>,
    ) -> PyResult<PlanOutput> {
        let dof = out.trajectory.dof;
        let traj = std::mem::take(&mut out.trajectory);
        Ok(PlanOutput {
            out,
            trajectory: Py::new(py, Trajectory::new(traj, origin))?,
            dof,
        })
    }
}

#[pymethods]
impl PlanOutput {
    /// The trajectory at the control rate, torques included.
    #[getter]
    fn trajectory(&self, py: Python<'_>) -> Py<Trajectory> {
        self.trajectory.clone_ref(py)
    }

    /// Final duration (s) = predicted duration x local slow-down x time scaling.
    #[getter]
    fn duration(&self) -> f64 {
        self.out.duration
    }

    /// Duration predicted by the GP (s).
    #[getter]
    fn predicted_duration(&self) -> f64 {
        self.out.predicted_duration
    }

    /// What produced the trajectory: "learned", "optimal" (the fallback to the optimal planner,
    /// see `fallback_reason`) or "at_rest" (start equals goal).
    #[getter]
    fn source(&self) -> &'static str {
        match self.out.source {
            tomp_planner::Source::Learned => "learned",
            tomp_planner::Source::Optimal => "optimal",
            tomp_planner::Source::AtRest => "at_rest",
        }
    }

    /// Why the learned plan was not used (None unless `source` is "optimal").
    #[getter]
    fn fallback_reason(&self) -> Option<String> {
        self.out.fallback_reason.clone()
    }

    /// Uniform time-scaling factor applied (1: as predicted; > 1: prolonged).
    #[getter]
    fn time_scaling(&self) -> f64 {
        self.out.time_scaling
    }

    /// Duration factor of the local slow-down (1: none): the time stretched only where the
    /// prediction was over a torque or speed limit.
    #[getter]
    fn local_slowdown(&self) -> f64 {
        self.out.time_warp.total()
    }

    /// The local slow-down's segments in normalised time, as (start, end, ramp, height)
    /// tuples: stretch 1 + height on [start, end] with smooth ramps of that width.
    #[getter]
    fn slowdown_segments(&self) -> Vec<(f64, f64, f64, f64)> {
        self.out
            .time_warp
            .segments
            .iter()
            .map(|g| (g.start, g.end, g.ramp, g.height))
            .collect()
    }

    /// max over samples and joints of |tau_j| / tau_max_j (1 = at the limit).
    #[getter]
    fn peak_torque_utilization(&self) -> f64 {
        self.out.peak_torque_utilization
    }

    /// Joint (0-based) of the peak torque utilisation.
    #[getter]
    fn peak_torque_joint(&self) -> usize {
        self.out.peak_torque_joint
    }

    /// max over samples and joints of |qd_j| / qd_max_j.
    #[getter]
    fn peak_velocity_utilization(&self) -> f64 {
        self.out.peak_velocity_utilization
    }

    /// max_j |q_j(T) - q_goal_j| (rad).
    #[getter]
    fn end_position_error(&self) -> f64 {
        self.out.end_position_error
    }

    /// max_j |qd_j(T)| (rad/s).
    #[getter]
    fn end_velocity(&self) -> f64 {
        self.out.end_velocity
    }

    /// Largest excursion beyond a joint limit corrected in the predicted path (rad; 0: none).
    #[getter]
    fn limit_correction(&self) -> f64 {
        self.out.limit_correction
    }

    /// Largest relative velocity-limit overshoot removed by the weight correction (0: none).
    #[getter]
    fn speed_correction(&self) -> f64 {
        self.out.speed_correction
    }

    /// Peak torque utilisation before the torque correction, when it ran (0: it did not).
    #[getter]
    fn torque_correction(&self) -> f64 {
        self.out.torque_correction
    }

    /// Novelty of the query in [0, 1] (distance from the training data; NaN when not measured).
    #[getter]
    fn novelty(&self) -> f64 {
        self.out.novelty
    }

    /// Predictive standard deviation of the duration (s), or None (novelty mode "Variance" only).
    #[getter]
    fn duration_std(&self) -> Option<f64> {
        self.out.duration_std
    }

    /// Non-fatal findings, as strings: "outside_training_range:q_goal[2]" (an input beyond the
    /// training range), "high_novelty", "duration_clamped". Empty when there are none.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        warning_names(&self.out.warnings, self.dof)
    }

    /// Wall time of the plan inside Rust (µs).
    #[getter]
    fn calculation_duration(&self) -> f64 {
        self.out.calculation_duration
    }

    /// What the plan took, as a dict of counts: "decodes", "integrations" (decodes that
    /// integrated the grid), "corrections", "full_checks", "splits", "between_checks" and
    /// "dynamics_states" (states whose inverse dynamics the checks evaluated).
    #[getter]
    fn work(&self) -> std::collections::BTreeMap<&'static str, u32> {
        let w = &self.out.work;
        [
            ("decodes", w.decodes),
            ("integrations", w.integrations),
            ("corrections", w.corrections),
            ("full_checks", w.full_checks),
            ("splits", w.splits),
            ("between_checks", w.between_checks),
            ("dynamics_states", w.dynamics_states),
        ]
        .into_iter()
        .collect()
    }

    /// The end-state-corrected DMP³ primitive the trajectory decodes (a tomp.dmp3.Primitive).
    #[getter]
    fn primitive(&self) -> Primitive {
        Primitive::from_rust(self.out.primitive.clone())
    }

    fn __repr__(&self) -> String {
        format!(
            "PlanOutput(duration={}, peak_torque_utilization={}, time_scaling={}, warnings={:?})",
            self.out.duration,
            self.out.peak_torque_utilization,
            self.out.time_scaling,
            self.warnings()
        )
    }
}
