//! `tomp.Trajectory`: every trajectory the module returns, a plan at the control rate (resampled
//! on request with the planner and payload it was checked with) or a decoded DMP³ primitive
//! (`tomp.dmp3.decode`); the two share [`SampledTrajectory`], through which the common
//! attributes read either.

use crate::arrays::{Cached1, Cached2, StateArrays, shaped};
use crate::convert::from_json;
use crate::errors::{catch, panicked, plan_err};
use crate::optimal::times_arg;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;
use tomp_planner::{FollowJointTrajectoryGoal, PlanInput};
use tomp_traj::SampledTrajectory;

/// Where a trajectory comes from: the planner and the query (its payload), which resampling
/// needs for the torques, and the joint names of the planner's robot.
pub(crate) struct Origin {
    pub(crate) planner: Arc<tomp_planner::Planner>,
    pub(crate) input: PlanInput,
}

/// What a trajectory holds: a plan with its origin, or a decoded primitive with the period it
/// was decoded at.
enum Kind {
    Planned {
        inner: tomp_planner::Trajectory,
        origin: Arc<Origin>,
    },
    Decoded {
        inner: tomp_dmp3::Trajectory,
        dt: f64,
    },
}

/// A trajectory sampled in time: sample k at `times[k]` (k dt, the last exactly at the duration);
/// `q`, `qd`, `qdd`, `jerk` (and a plan's `tau`) are read-only (K, dof) float64 arrays, made on
/// first access and cached. A plan (`PlanOutput.trajectory`, `resample`) also has its torques,
/// joint names and ROS export; a decoded primitive (`tomp.dmp3.decode`) raises ValueError for
/// those.
#[pyclass(module = "tomp", frozen)]
pub struct Trajectory {
    kind: Kind,
    cache: [Cached2; 5],
    times: Cached1,
}

impl Trajectory {
    /// A plan's trajectory.
    pub(crate) fn new(inner: tomp_planner::Trajectory, origin: Arc<Origin>) -> Trajectory {
        Trajectory::of(Kind::Planned { inner, origin })
    }

    /// A primitive decoded every `dt` seconds.
    pub(crate) fn decoded(inner: tomp_dmp3::Trajectory, dt: f64) -> Trajectory {
        Trajectory::of(Kind::Decoded { inner, dt })
    }

    fn of(kind: Kind) -> Trajectory {
        Trajectory {
            kind,
            cache: Default::default(),
            times: Cached1::default(),
        }
    }

    /// The trajectory as the shared trait.
    fn sampled(&self) -> &dyn SampledTrajectory {
        match &self.kind {
            Kind::Planned { inner, .. } => inner,
            Kind::Decoded { inner, .. } => inner,
        }
    }

    /// The plan and its origin, or ValueError naming `what` for a decoded primitive.
    fn planned(&self, what: &str) -> PyResult<(&tomp_planner::Trajectory, &Arc<Origin>)> {
        match &self.kind {
            Kind::Planned { inner, origin } => Ok((inner, origin)),
            Kind::Decoded { .. } => Err(PyValueError::new_err(format!(
                "{what}: only a planned trajectory has it (this one is a decoded primitive)"
            ))),
        }
    }
}

#[pymethods]
impl Trajectory {
    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.sampled().dof()
    }

    /// Sample period (s): a plan's control period, or the period a primitive was decoded at.
    #[getter]
    fn dt(&self) -> f64 {
        match &self.kind {
            Kind::Planned { inner, .. } => inner.dt,
            Kind::Decoded { dt, .. } => *dt,
        }
    }

    /// Joint names of the robot's URDF chain, base to tip (dof,); a plan's only.
    #[getter]
    fn joint_names(&self) -> PyResult<Vec<String>> {
        let (_, o) = self.planned("joint_names")?;
        Ok(o.planner.robot().joint_names.clone())
    }

    /// resample(rate_hz) -> Trajectory: this trajectory at `rate_hz` (e.g. a controller's 250
    /// or 1000): sample k at min(k / rate_hz, duration), the last at the duration. Positions,
    /// velocities and accelerations by quintic Hermite interpolation of the samples, torques
    /// recomputed by full RNEA with the plan's payload, jerks by differences; exactly what
    /// `tomp plan --rate` writes. Raises ValueError unless 0 < rate_hz <= 1e5, and for a decoded
    /// primitive (decode it at the rate instead).
    fn resample(&self, py: Python<'_>, rate_hz: f64) -> PyResult<Trajectory> {
        let (tr, origin) = self.planned("resample")?;
        let o = &**origin;
        let re = py
            .detach(|| catch(|| o.planner.resample(&o.input, tr, rate_hz)))
            .map_err(panicked)?
            .map_err(plan_err)?;
        Ok(Trajectory::new(re, Arc::clone(origin)))
    }

    /// to_follow_joint_trajectory(with_effort=False) -> dict: the goal of a ROS 2
    /// `control_msgs/action/FollowJointTrajectory` action, structured as the YAML of
    /// `tomp plan --out traj.yaml`: {"trajectory": {"joint_names": [...], "points": [{
    /// "positions", "velocities", "accelerations", "effort": lists of floats,
    /// "time_from_start": {"sec": int, "nanosec": int}}, ...]}}, one point per sample (resample
    /// first for another rate). `effort` holds the checked torque with `with_effort`, else is
    /// empty. The last point is at rest (velocities and accelerations exactly 0). A plan's only.
    #[pyo3(signature = (with_effort = false))]
    fn to_follow_joint_trajectory<'py>(
        &self,
        py: Python<'py>,
        with_effort: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (tr, origin) = self.planned("to_follow_joint_trajectory")?;
        let names = &origin.planner.robot().joint_names;
        let goal =
            FollowJointTrajectoryGoal::from_trajectory(tr, names, with_effort).map_err(plan_err)?;
        let v = serde_json::to_value(&goal).map_err(|e| PyValueError::new_err(e.to_string()))?;
        from_json(py, &v)
    }

    /// Duration (s): the time of the last sample.
    #[getter]
    fn duration(&self) -> f64 {
        self.sampled().duration()
    }

    /// Sample times (s), shape (K,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.times.get(py, &self.sampled().times())
    }

    /// Positions (rad), shape (K, dof).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = self.sampled();
        self.cache[0].get(py, &tr.positions(), tr.dof())
    }

    /// Velocities (rad/s), shape (K, dof).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = self.sampled();
        self.cache[1].get(py, &tr.velocities(), tr.dof())
    }

    /// Accelerations (rad/s²), shape (K, dof).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tr = self.sampled();
        self.cache[2].get(py, &tr.accelerations(), tr.dof())
    }

    /// Jerks (rad/s³), shape (K, dof).
    #[getter]
    fn jerk<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (jerk, dof) = match &self.kind {
            Kind::Planned { inner, .. } => (&inner.jerk, inner.dof),
            Kind::Decoded { inner, .. } => (&inner.jerk, inner.dof),
        };
        self.cache[3].get(py, jerk, dof)
    }

    /// Joint torques by full RNEA for the requested payload, exact-sign friction (N·m), (K, dof);
    /// a plan's only.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (tr, _) = self.planned("tau")?;
        Ok(self.cache[4].get(py, &tr.tau, tr.dof))
    }

    /// at_time(t) -> (q, qd, qdd): the state at time t (s, clamped to [0, duration]) by quintic
    /// Hermite interpolation of the neighbouring samples; an array of times gives (len(t), dof)
    /// arrays.
    fn at_time<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<StateArrays<'py>> {
        let (ts, batched) = times_arg(t)?;
        let tr = self.sampled();
        let n = tr.dof();
        let m = ts.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; m * n], vec![0.0; m * n], vec![0.0; m * n]);
        for (i, &ti) in ts.iter().enumerate() {
            let r = i * n..(i + 1) * n;
            tr.state_into(ti, &mut q[r.clone()], &mut qd[r.clone()], &mut qdd[r]);
        }
        let shape: Vec<usize> = if batched { vec![m, n] } else { vec![n] };
        Ok((
            shaped(py, q, &shape),
            shaped(py, qd, &shape),
            shaped(py, qdd, &shape),
        ))
    }

    fn __len__(&self) -> usize {
        self.sampled().len()
    }

    fn __repr__(&self) -> String {
        let tr = self.sampled();
        format!(
            "Trajectory(samples={}, dof={}, duration={})",
            tr.len(),
            tr.dof(),
            tr.duration()
        )
    }
}
