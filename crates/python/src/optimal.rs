//! `tomp.optimal`: one time-optimal, torque-limited rest-to-rest motion (tomp-optimal).

use crate::arrays::{Cached1, Cached2, StateArrays, shaped, vector_unchecked};
use crate::convert::{overlay, settings_dict};
use crate::errors::{catch, dyn_err, opt_err, panicked};
use crate::payload::Payload;
use crate::robot::Robot;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use tomp_optimal::{ModelDynamics, Preset, Settings, Status, Workspace};

/// The status as a string: "solved", "max_iterations", "infeasible" or "numerical_error".
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Solved => "solved",
        Status::MaxIterations => "max_iterations",
        Status::Infeasible => "infeasible",
        Status::NumericalError => "numerical_error",
    }
}

/// The result of `tomp.optimal`: how the solve ended and the trajectory, sampled at `dt`
/// (the last sample exactly at `duration`) with its inverse-dynamics torques.
///
/// An unsuccessful solve is a status, not an exception: check `status == "solved"` (or
/// `solved`); otherwise the trajectory is the solver's last iterate.
#[pyclass(module = "tomp", frozen)]
pub struct OptimalResult {
    sol: tomp_optimal::Solution,
    settings: Settings,
    nv: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    jerk: Vec<f64>,
    tau: Vec<f64>,
    cache: [Cached2; 5],
    times: Cached1,
}

#[pymethods]
impl OptimalResult {
    /// How the solve ended: "solved", "max_iterations", "infeasible" or "numerical_error".
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.sol.status)
    }

    /// True when status == "solved" (converged and the 1 kHz check passed).
    #[getter]
    fn solved(&self) -> bool {
        self.sol.status == Status::Solved
    }

    /// Duration T of the motion (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.sol.trajectory.duration
    }

    /// Why the solve did not end "solved" (empty otherwise).
    #[getter]
    fn message(&self) -> String {
        self.sol.message.clone()
    }

    /// SQP iterations over all attempts.
    #[getter]
    fn iterations(&self) -> usize {
        self.sol.iterations
    }

    /// Attempts made (1 + retries used).
    #[getter]
    fn attempts(&self) -> usize {
        self.sol.attempts
    }

    /// Wall time of the solve (s).
    #[getter]
    fn solve_time(&self) -> f64 {
        self.sol.solve_time
    }

    /// Largest scaled constraint violation at the knots.
    #[getter]
    fn constraint_violation(&self) -> f64 {
        self.sol.constraint_violation
    }

    /// max |tau_j| / tau_max_j over the 1 kHz check (unscaled limits).
    #[getter]
    fn peak_torque_utilization(&self) -> f64 {
        self.sol.check.peak_torque_utilization
    }

    /// max |qd_j| / qd_max_j over the 1 kHz check.
    #[getter]
    fn peak_velocity_utilization(&self) -> f64 {
        self.sol.check.peak_velocity_utilization
    }

    /// Smallest distance to a position limit over the check (rad; negative if violated).
    #[getter]
    fn min_position_margin(&self) -> f64 {
        self.sol.check.min_position_margin
    }

    /// Whether the 1 kHz check of torque, velocity, jerk and position passed.
    #[getter]
    fn check_passed(&self) -> bool {
        self.sol.check.passed
    }

    /// The solver settings used (a dict, the same keys `settings=` accepts).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        settings_dict(py, &self.settings)
    }

    /// Sample times (s), shape (K,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.times.get(py, &self.t)
    }

    /// Positions (rad), shape (K, nv).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[0].get(py, &self.q, self.nv)
    }

    /// Velocities (rad/s), shape (K, nv).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[1].get(py, &self.qd, self.nv)
    }

    /// Accelerations (rad/s²), shape (K, nv).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[2].get(py, &self.qdd, self.nv)
    }

    /// Jerks (rad/s³), shape (K, nv).
    #[getter]
    fn jerk<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[3].get(py, &self.jerk, self.nv)
    }

    /// Inverse-dynamics torques with the payload and the solver's friction model (N·m), (K, nv).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.cache[4].get(py, &self.tau, self.nv)
    }

    /// at_time(t) -> (q, qd, qdd): the exact state of the piecewise-constant-jerk solution at
    /// time t (s, clamped to [0, duration]); an array of times gives (len(t), nv) arrays.
    fn at_time<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<StateArrays<'py>> {
        let (ts, batched) = times_arg(t)?;
        let n = self.nv;
        let (mut q, mut qd, mut qdd) = (
            Vec::with_capacity(ts.len() * n),
            Vec::with_capacity(ts.len() * n),
            Vec::with_capacity(ts.len() * n),
        );
        let (mut a, mut b, mut c, mut j) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for &ti in &ts {
            self.sol
                .trajectory
                .at_time(ti, &mut a, &mut b, &mut c, &mut j);
            q.extend_from_slice(&a);
            qd.extend_from_slice(&b);
            qdd.extend_from_slice(&c);
        }
        let shape: Vec<usize> = if batched { vec![ts.len(), n] } else { vec![n] };
        Ok((
            shaped(py, q, &shape),
            shaped(py, qd, &shape),
            shaped(py, qdd, &shape),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "OptimalResult(status={:?}, duration={}, iterations={}, samples={})",
            self.status(),
            self.duration(),
            self.sol.iterations,
            self.t.len()
        )
    }
}

/// A time (float) or a 1-D array of times: `(times, batched)`.
pub fn times_arg(t: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, bool)> {
    if let Ok(x) = t.extract::<f64>() {
        return Ok((vec![x], false));
    }
    Ok((vector_unchecked(t, "t")?, true))
}

/// optimal(robot, q_start, q_goal, payload=None, settings=None, dt=0.004, preset="accurate") -> OptimalResult
///
/// The fastest rest-to-rest motion from `q_start` to `q_goal` (rad, (nv,) each) that keeps every
/// torque within `settings["torque_scale"]` times the robot's limits, with the velocity, position
/// and jerk limits (tomp-optimal's SQP; the ground truth the planner learns; the same problem as
/// `tomp optimal`). `payload`: a mass in kg (point mass at the tip-link origin), a tomp.Payload,
/// or None for the robot's current payload. `preset`: "accurate" (80 intervals, as `tomp optimal`)
/// or "fast" (32, the runtime fallback's). `settings`: a dict overlaid on the preset's settings
/// (e.g. {"torque_scale": 0.97, "intervals": 32}; see OptimalResult.settings for all keys). Every
/// verdict uses exact Coulomb friction (sign(0) = 0); the optimiser bounds the jump itself
/// (`settings["friction_window"]`). The result is sampled every `dt` seconds. Runs without
/// the GIL. Raises ValueError for bad input (lengths, NaN, outside the joint limits, settings).
#[pyfunction]
#[pyo3(signature = (robot, q_start, q_goal, payload = None, settings = None, dt = 0.004, preset = "accurate"))]
#[allow(clippy::too_many_arguments)]
pub fn optimal(
    py: Python<'_>,
    robot: PyRef<'_, Robot>,
    q_start: &Bound<'_, PyAny>,
    q_goal: &Bound<'_, PyAny>,
    payload: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyAny>>,
    dt: f64,
    preset: &str,
) -> PyResult<OptimalResult> {
    let preset = Preset::from_name(preset).ok_or_else(|| {
        PyValueError::new_err(format!(
            "preset `{preset}`: the presets are \"accurate\" and \"fast\""
        ))
    })?;
    let mut model = robot.model().clone();
    drop(robot);
    let q_start = vector_unchecked(q_start, "q_start")?;
    let q_goal = vector_unchecked(q_goal, "q_goal")?;
    if let Some(p) = Payload::from_arg(payload)? {
        model.set_payload(&p.to_rust()).map_err(dyn_err)?;
    }
    let settings: Settings = overlay(&Settings::preset(preset), settings, "settings")?;
    let n = model.nv;
    settings.validate(n).map_err(opt_err)?;
    if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
        return Err(PyValueError::new_err(format!(
            "dt = {dt}: must be in (0, 1] s"
        )));
    }
    let run = py.detach(|| {
        catch(|| {
            let mut robot = ModelDynamics::new(model);
            let mut ws = Workspace::new(n, &settings);
            let sol = ws.solve(&mut robot, &q_start, &q_goal, &settings)?;
            let smp = sol.trajectory.sample(&mut robot, dt);
            Ok::<_, tomp_optimal::OptimalError>((sol, smp))
        })
    });
    let (sol, smp) = run.map_err(panicked)?.map_err(opt_err)?;
    let flat = |v: Vec<Vec<f64>>| v.into_iter().flatten().collect::<Vec<f64>>();
    Ok(OptimalResult {
        sol,
        settings,
        nv: n,
        t: smp.t,
        q: flat(smp.q),
        qd: flat(smp.qd),
        qdd: flat(smp.qdd),
        jerk: flat(smp.jerk),
        tau: flat(smp.tau),
        cache: Default::default(),
        times: Cached1::default(),
    })
}
