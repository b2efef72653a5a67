//! `tomp.Trajectory`: a planned trajectory at the control rate, resampled on request with the
//! planner and payload it was checked with.

use crate::arrays::{Cached1, Cached2, StateArrays, shaped};
use crate::convert::from_json;
use crate::errors::{catch, panicked, plan_err};
use crate::optimal::times_arg;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;
use tomp_planner::{FollowJointTrajectoryGoal, PlanInput};

/// Where a trajectory comes from: the planner and the query (its payload), which resampling
/// needs for the torques, and the joint names of the planner's robot.
pub(crate) struct Origin {
    pub(crate) planner: Arc<tomp_planner::Planner>,
    pub(crate) input: PlanInput,
}

/// A planned trajectory sampled at the control rate: sample k at `times[k]` (k dt, the last
/// exactly at the duration); `q`, `qd`, `qdd`, `jerk`, `tau` are read-only (K, dof) float64
/// arrays, made on first access and cached.
#[pyclass(module = "tomp", frozen)]
pub struct Trajectory {
    inner: tomp_planner::Trajectory,
    cache: [Cached2; 5],
    times: Cached1,
    origin: Arc<Origin>,
}

impl Trajectory {
    pub(crate) fn new(inner: tomp_planner::Trajectory, origin: Arc<Origin>) -> Trajectory {
        Trajectory {
            inner,
            cache: Default::default(),
            times: Cached1::default(),
            origin,
        }
    }
}

#[pymethods]
impl Trajectory {
    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof
    }

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }

    /// Joint names of the robot's URDF chain, base to tip (dof,).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.origin.planner.robot().joint_names.clone()
    }

    /// resample(rate_hz) -> Trajectory: this trajectory at `rate_hz` (e.g. a controller's 250
    /// or 1000): sample k at min(k / rate_hz, duration), the last at the duration. Positions,
    /// velocities and accelerations by quintic Hermite interpolation of the samples, torques
    /// recomputed by full RNEA with the plan's payload, jerks by differences; exactly what
    /// `tomp plan --rate` writes. Raises ValueError unless 0 < rate_hz <= 1e5.
    fn resample(&self, py: Python<'_>, rate_hz: f64) -> PyResult<Trajectory> {
        let o = &*self.origin;
        let tr = &self.inner;
        let re = py
            .detach(|| catch(|| o.planner.resample(&o.input, tr, rate_hz)))
            .map_err(panicked)?
            .map_err(plan_err)?;
        Ok(Trajectory::new(re, Arc::clone(&self.origin)))
    }

    /// to_follow_joint_trajectory(with_effort=False) -> dict: the goal of a ROS 2
    /// `control_msgs/action/FollowJointTrajectory` action, structured as the YAML of
    /// `tomp plan --out traj.yaml`: {"trajectory": {"joint_names": [...], "points": [{
    /// "positions", "velocities", "accelerations", "effort": lists of floats,
    /// "time_from_start": {"sec": int, "nanosec": int}}, ...]}}, one point per sample (resample
    /// first for another rate). `effort` holds the checked torque with `with_effort`, else is
    /// empty. The last point is at rest (velocities and accelerations exactly 0).
    #[pyo3(signature = (with_effort = false))]
    fn to_follow_joint_trajectory<'py>(
        &self,
        py: Python<'py>,
        with_effort: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let names = &self.origin.planner.robot().joint_names;
        let goal = FollowJointTrajectoryGoal::from_trajectory(&self.inner, names, with_effort)
            .map_err(plan_err)?;
        let v = serde_json::to_value(&goal).map_err(|e| PyValueError::new_err(e.to_string()))?;
        from_json(py, &v)
    }

    /// Duration (s): the time of the last sample.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Sample times (s), shape (K,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.times.get(py, &self.inner.times)
    }

    /// Positions (rad), shape (K, dof).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[0].get(py, &self.inner.q, self.inner.dof)
    }

    /// Velocities (rad/s), shape (K, dof).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[1].get(py, &self.inner.qd, self.inner.dof)
    }

    /// Accelerations (rad/s²), shape (K, dof).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[2].get(py, &self.inner.qdd, self.inner.dof)
    }

    /// Jerks (rad/s³), shape (K, dof).
    #[getter]
    fn jerk<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[3].get(py, &self.inner.jerk, self.inner.dof)
    }

    /// Joint torques by full RNEA for the requested payload, exact-sign friction (N·m), (K, dof).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[4].get(py, &self.inner.tau, self.inner.dof)
    }

    /// at_time(t) -> (q, qd, qdd): the state at time t (s, clamped to [0, duration]) by quintic
    /// Hermite interpolation of the neighbouring samples; an array of times gives (len(t), dof)
    /// arrays.
    fn at_time<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<StateArrays<'py>> {
        let (ts, batched) = times_arg(t)?;
        let n = self.inner.dof;
        let m = ts.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; m * n], vec![0.0; m * n], vec![0.0; m * n]);
        for (i, &ti) in ts.iter().enumerate() {
            let r = i * n..(i + 1) * n;
            self.inner
                .at_time_into(ti, &mut q[r.clone()], &mut qd[r.clone()], &mut qdd[r]);
        }
        let shape: Vec<usize> = if batched { vec![m, n] } else { vec![n] };
        Ok((
            shaped(py, q, &shape),
            shaped(py, qd, &shape),
            shaped(py, qdd, &shape),
        ))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory(samples={}, dof={}, duration={})",
            self.inner.len(),
            self.inner.dof,
            self.inner.duration()
        )
    }
}
