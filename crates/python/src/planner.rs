//! `tomp.Planner`, `tomp.PlanOutput`, `tomp.Trajectory`: the learned planner.

use crate::arrays::{Cached1, Cached2, StateArrays, any_array, shaped, vec1, vector_unchecked};
use crate::convert::{from_json, overlay, settings_dict};
use crate::dmp3::Primitive;
use crate::errors::{catch, panicked, plan_err};
use crate::optimal::times_arg;
use crate::robot::{Payload, Robot};
use numpy::{PyArray1, PyArray2, PyUntypedArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tomp_planner::{
    FollowJointTrajectoryGoal, PlanError, PlanInput, PlanPayload, PlanScratch, PlanSettings,
};

/// The payload argument of `plan`: a mass in kg (a point mass where the training data had the
/// payload), or a `tomp.Payload` whose centre of mass and inertia the planner's checks then use
/// (a `Payload` with a zero centre of mass and inertia counts as a mass only).
fn plan_payload(obj: Option<&Bound<'_, PyAny>>) -> PyResult<PlanPayload> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(PlanPayload::point_mass(0.0));
    };
    if let Ok(p) = o.cast::<Payload>() {
        let p = p.get();
        if p.is_point_at_origin() {
            return Ok(PlanPayload::point_mass(p.mass));
        }
        let r = p.to_rust();
        let i = r.inertia;
        return Ok(PlanPayload {
            mass: r.mass,
            com: Some([r.com.x, r.com.y, r.com.z]),
            inertia: Some([
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 2)],
            ]),
        });
    }
    // NaN and infinities pass: the planner rejects them with its own message.
    o.extract::<f64>()
        .map(PlanPayload::point_mass)
        .map_err(|_| PyTypeError::new_err("payload must be a mass in kg (float) or a tomp.Payload"))
}

/// Python arguments as a `PlanInput` (lengths, NaN and limits are checked by the planner).
fn plan_input(
    q_start: &Bound<'_, PyAny>,
    q_goal: &Bound<'_, PyAny>,
    payload: Option<&Bound<'_, PyAny>>,
) -> PyResult<PlanInput> {
    let payload = plan_payload(payload)?;
    Ok(PlanInput {
        q_start: vector_unchecked(q_start, "q_start")?,
        q_goal: vector_unchecked(q_goal, "q_goal")?,
        payload,
    })
}

/// Per-thread workspaces, reused across calls (a plan allocates no scratch after warm-up).
#[derive(Default)]
struct Pool(Mutex<Vec<PlanScratch>>);

impl Pool {
    fn take(&self, p: &tomp_planner::Planner) -> PlanScratch {
        let popped = self.0.lock().unwrap_or_else(|e| e.into_inner()).pop();
        popped.unwrap_or_else(|| p.scratch())
    }

    fn put(&self, s: PlanScratch) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(s);
    }
}

/// A workspace borrowed from the pool for one rayon job; returned on drop unless unwinding.
struct Borrowed<'a> {
    pool: &'a Pool,
    scratch: Option<PlanScratch>,
}

impl Drop for Borrowed<'_> {
    fn drop(&mut self) {
        if !std::thread::panicking()
            && let Some(s) = self.scratch.take()
        {
            self.pool.put(s);
        }
    }
}

/// Drops the spare capacity `Planner::output` reserved for the longest trajectory.
fn shrink(out: &mut tomp_planner::PlanOutput) {
    let t = &mut out.trajectory;
    for v in [
        &mut t.times,
        &mut t.q,
        &mut t.qd,
        &mut t.qdd,
        &mut t.jerk,
        &mut t.tau,
    ] {
        v.shrink_to_fit();
    }
}

/// One plan through the pool: exactly what `Planner.plan` runs without the GIL.
fn plan_pooled(
    p: &tomp_planner::Planner,
    pool: &Pool,
    input: &PlanInput,
) -> Result<tomp_planner::PlanOutput, PlanError> {
    let mut s = pool.take(p);
    let mut out = p.output();
    let r = p.plan_into(input, &mut s, &mut out);
    pool.put(s);
    r.map(|()| {
        shrink(&mut out);
        out
    })
}

/// The learned planner of one model file (Ruckig-like: `plan` returns a PlanOutput with the
/// trajectory). Immutable and thread-safe: `plan` and `plan_batch` release the GIL, so several
/// Python threads can plan with one Planner at the same time.
#[pyclass(module = "tomp", frozen)]
pub struct Planner {
    inner: Arc<tomp_planner::Planner>,
    pool: Arc<Pool>,
    /// The model file's header (writer, URDF hash), for `info`.
    header: tomp_planner::ModelHeader,
}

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

/// Parses `plan_batch`'s queries: a (N, 2 dof + 1) array of rows (q_start, q_goal, payload), or
/// a sequence of (q_start, q_goal, payload) tuples or of dicts with those keys.
fn batch_inputs(queries: &Bound<'_, PyAny>, dof: usize) -> PyResult<Vec<PlanInput>> {
    let width = 2 * dof + 1;
    if queries.cast::<PyUntypedArray>().is_ok() {
        let (shape, v) = any_array(queries, "queries")?;
        if shape.len() != 2 || shape[1] != width {
            return Err(PyValueError::new_err(format!(
                "queries as an array must have shape (N, {width}) = (N, 2 dof + 1) rows of (q_start, q_goal, payload), got {shape:?}"
            )));
        }
        return Ok(v
            .chunks_exact(width)
            .map(|r| PlanInput::new(r[..dof].to_vec(), r[dof..2 * dof].to_vec(), r[2 * dof]))
            .collect());
    }
    let mut out = Vec::new();
    for (i, item) in queries.try_iter()?.enumerate() {
        let item = item?;
        let input = if let Ok(d) = item.cast::<PyDict>() {
            let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
                d.get_item(k)?.ok_or_else(|| {
                    PyValueError::new_err(format!("queries[{i}]: missing key {k:?}"))
                })
            };
            let payload = d.get_item("payload")?;
            plan_input(&get("q_start")?, &get("q_goal")?, payload.as_ref())
        } else {
            let parts: Vec<Bound<'_, PyAny>> = item
                .try_iter()
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "queries[{i}]: expected a (q_start, q_goal, payload) tuple or a dict"
                    ))
                })?
                .collect::<PyResult<_>>()?;
            match parts.as_slice() {
                [a, b] => plan_input(a, b, None),
                [a, b, c] => plan_input(a, b, Some(c)),
                _ => Err(PyValueError::new_err(format!(
                    "queries[{i}]: expected (q_start, q_goal, payload), got {} items",
                    parts.len()
                ))),
            }
        };
        out.push(input.map_err(|e| {
            let py = queries.py();
            PyErr::from_type(e.get_type(py), format!("queries[{i}]: {}", e.value(py)))
        })?);
    }
    Ok(out)
}

impl Planner {
    /// What a trajectory planned for `input` keeps to resample itself.
    fn origin(&self, input: PlanInput) -> Arc<Origin> {
        Arc::new(Origin {
            planner: Arc::clone(&self.inner),
            input,
        })
    }
}

#[pymethods]
impl Planner {
    /// Planner.load(path, settings=None): loads a model file (`tomp train` or `tomp demo`).
    /// `settings`: a dict overlaid on the default plan settings (e.g. {"torque_margin": 0.05};
    /// see `Planner.settings` for all keys). Raises FileNotFoundError / OSError if the file cannot
    /// be read or is not a valid model file (bad magic, other version, truncated, corrupted),
    /// ValueError for invalid settings.
    #[staticmethod]
    #[pyo3(signature = (path, settings = None))]
    fn load(
        py: Python<'_>,
        path: std::path::PathBuf,
        settings: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Planner> {
        let settings: Option<PlanSettings> = match settings.filter(|s| !s.is_none()) {
            Some(s) => Some(overlay(&PlanSettings::default(), Some(s), "settings")?),
            None => None,
        };
        let (header, p) = py
            .detach(|| {
                catch(|| {
                    // `tomp_planner::Planner::load`, keeping the header.
                    let (header, model) = tomp_planner::TrainedModel::load(&path)?;
                    let p = tomp_planner::Planner::from_trained(model)?;
                    let p = match settings {
                        Some(s) => p.with_settings(s)?,
                        None => p,
                    };
                    Ok::<_, PlanError>((header, p))
                })
            })
            .map_err(panicked)?
            .map_err(plan_err)?;
        Ok(Planner {
            inner: Arc::new(p),
            pool: Arc::new(Pool::default()),
            header,
        })
    }

    /// plan(q_start, q_goal, payload=0.0) -> PlanOutput: the learned time-optimal motion from
    /// `q_start` to `q_goal` (rad, (dof,) each) carrying `payload`: a mass in kg, or a
    /// tomp.Payload whose centre of mass and inertia the torque check uses. Every sample's
    /// torque is checked with the full dynamics and the motion is slowed down if needed; a
    /// trajectory is never returned unchecked. A query outside the model's training range
    /// (joints or payload, beyond their tolerance) or too far from its data is solved by the
    /// optimal planner instead (`source` "optimal", `fallback_reason` says why). Runs without the
    /// GIL. Raises ValueError for bad input (length, NaN, outside the joint limits, a negative
    /// mass) and tomp.PlanningError when no admissible trajectory exists.
    #[pyo3(signature = (q_start, q_goal, payload = None))]
    fn plan(
        &self,
        py: Python<'_>,
        q_start: &Bound<'_, PyAny>,
        q_goal: &Bound<'_, PyAny>,
        payload: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PlanOutput> {
        let input = plan_input(q_start, q_goal, payload)?;
        let (p, pool) = (&*self.inner, &*self.pool);
        let out = py
            .detach(|| catch(|| plan_pooled(p, pool, &input)))
            .map_err(panicked)?
            .map_err(plan_err)?;
        PlanOutput::new(py, out, self.origin(input))
    }

    /// plan_batch(queries, return_exceptions=False, threads=None) -> list[PlanOutput]
    ///
    /// Plans many queries on all cores (rayon) without the GIL. `queries`: an (N, 2 dof + 1)
    /// array of rows (q_start, q_goal, payload), or a sequence of (q_start, q_goal, payload)
    /// tuples or dicts with those keys. Results are in query order. A failing query raises its
    /// exception (message prefixed with "query i: ") after the whole batch ran, unless
    /// `return_exceptions` is true: then its list entry is the exception object. `threads`:
    /// number of threads (default: rayon's global pool, one per core).
    #[pyo3(signature = (queries, return_exceptions = false, threads = None))]
    fn plan_batch<'py>(
        &self,
        py: Python<'py>,
        queries: &Bound<'py, PyAny>,
        return_exceptions: bool,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyList>> {
        let inputs = batch_inputs(queries, self.inner.model().dof)?;
        let (p, pool, batch) = (&*self.inner, &*self.pool, &inputs);
        let results = py
            .detach(|| {
                catch(|| {
                    let work = || {
                        batch
                            .par_iter()
                            .map_init(
                                || Borrowed {
                                    pool,
                                    scratch: None,
                                },
                                |b, input| {
                                    let s = b.scratch.get_or_insert_with(|| pool.take(p));
                                    let mut out = p.output();
                                    p.plan_into(input, s, &mut out).map(|()| {
                                        shrink(&mut out);
                                        out
                                    })
                                },
                            )
                            .collect::<Vec<_>>()
                    };
                    match threads {
                        None => Ok(work()),
                        Some(t) => rayon::ThreadPoolBuilder::new()
                            .num_threads(t)
                            .build()
                            .map(|tp| tp.install(work))
                            .map_err(|e| e.to_string()),
                    }
                })
            })
            .map_err(panicked)?
            .map_err(|e| PyValueError::new_err(format!("threads: {e}")))?;
        let list = PyList::empty(py);
        let mut first_err: Option<PyErr> = None;
        for (i, (r, input)) in results.into_iter().zip(inputs).enumerate() {
            match r {
                Ok(out) => {
                    let out = PlanOutput::new(py, out, self.origin(input))?;
                    list.append(Py::new(py, out)?)?
                }
                Err(e) => {
                    let e = plan_err(e);
                    let e = PyErr::from_type(e.get_type(py), format!("query {i}: {}", e.value(py)));
                    if return_exceptions {
                        list.append(e.into_value(py))?;
                    } else if first_err.is_none() {
                        first_err = Some(e);
                    }
                }
            }
        }
        match first_err {
            Some(e) => Err(e),
            None => Ok(list),
        }
    }

    /// _rust_timings(q_start, q_goal, payload=0.0, n=2000, mode="plan") -> int64 array (n,)
    ///
    /// Benchmark helper: wall time (ns) of `n` plans of one query timed inside Rust (no Python
    /// in the loop, GIL released). mode "plan": `tomp_planner::Planner::plan` (the allocating
    /// convenience a Rust caller uses); "plan_into": `plan_into` with one reused scratch and
    /// output (the allocation-free steady state); "pooled": exactly the Rust part of
    /// `Planner.plan` (pooled scratch, fresh output). A failing plan raises its exception.
    #[pyo3(signature = (q_start, q_goal, payload = None, n = 2000, mode = "plan"))]
    fn _rust_timings<'py>(
        &self,
        py: Python<'py>,
        q_start: &Bound<'py, PyAny>,
        q_goal: &Bound<'py, PyAny>,
        payload: Option<&Bound<'py, PyAny>>,
        n: usize,
        mode: &str,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let input = plan_input(q_start, q_goal, payload)?;
        let mode = match mode {
            "plan" => 0,
            "plan_into" => 1,
            "pooled" => 2,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "mode {mode:?}: expected \"plan\", \"plan_into\" or \"pooled\""
                )));
            }
        };
        let (p, pool) = (&*self.inner, &*self.pool);
        let ns = py
            .detach(|| {
                catch(|| {
                    let mut ns = Vec::with_capacity(n);
                    let mut s = p.scratch();
                    let mut out = p.output();
                    for _ in 0..n {
                        let t0 = Instant::now();
                        let r = match mode {
                            0 => p.plan(&input).map(|o| {
                                std::hint::black_box(&o);
                            }),
                            1 => p.plan_into(&input, &mut s, &mut out),
                            _ => plan_pooled(p, pool, &input).map(|o| {
                                std::hint::black_box(&o);
                            }),
                        };
                        ns.push(t0.elapsed().as_nanos() as i64);
                        r?;
                    }
                    Ok::<_, PlanError>(ns)
                })
            })
            .map_err(panicked)?
            .map_err(plan_err)?;
        Ok(PyArray1::from_vec(py, ns))
    }

    /// The robot the model was trained for (a new tomp.Robot, no payload).
    fn robot(&self) -> Robot {
        Robot::from_model(self.inner.robot().clone())
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.model().dof
    }

    /// Control period of the output trajectories (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.model().dt
    }

    /// Robot name from the model's URDF.
    #[getter]
    fn robot_name(&self) -> String {
        self.inner.model().robot_name.clone()
    }

    /// Scenario name of the training data.
    #[getter]
    fn scenario(&self) -> String {
        self.inner.model().scenario.clone()
    }

    /// Number of training queries.
    #[getter]
    fn training_queries(&self) -> usize {
        self.inner.model().training_queries
    }

    /// Trained payload masses (min, max) in kg; a plan outside (by more than the payload's
    /// `input_tolerance` or 1 % of the range) comes from the optimal fallback.
    #[getter]
    fn payload_range(&self) -> (f64, f64) {
        self.inner.model().payload_range
    }

    /// Ground-truth durations (min, max) in s.
    #[getter]
    fn duration_range(&self) -> (f64, f64) {
        self.inner.model().duration_range
    }

    /// Torque-limit scale of the ground truth (backoff; 1 = the robot's limits).
    #[getter]
    fn torque_scale(&self) -> f64 {
        self.inner.model().torque_scale
    }

    /// Smallest training input per entry of x = (q_start, q_goal, payload), shape (2 dof + 1,).
    #[getter]
    fn input_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.model().input_min)
    }

    /// Largest training input per entry of x = (q_start, q_goal, payload), shape (2 dof + 1,).
    #[getter]
    fn input_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.model().input_max)
    }

    /// How far outside its training range each input of x is still planned by the model (rad,
    /// rad, kg), shape (2 dof + 1,).
    #[getter]
    fn input_tolerance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.model().input_tolerance)
    }

    /// Inputs that do not vary in the training data (a joint the cell holds still): left out of
    /// the GP's input and checked against their training value with their tolerance.
    #[getter]
    fn fixed_inputs(&self) -> Vec<bool> {
        self.inner.model().fixed_inputs()
    }

    /// Torque limits the plans are checked against (N·m), shape (dof,).
    #[getter]
    fn torque_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.inner.torque_limits())
    }

    /// Velocity limits the plans are checked against (rad/s), shape (dof,).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, self.inner.velocity_limits())
    }

    /// What the model file was trained for, as a dict: the data of `tomp model info --json`
    /// (writer, format_version, robot_name, urdf_sha256, scenario, joint_names,
    /// training_queries, inputs (a list of dicts: name, min, max, tolerance, constant and, for
    /// an input that is not constant, length_scale), payload_range, duration_range,
    /// torque_scale, dt, dmp_basis, inducing_points and, for compressed weights, components).
    /// Pairs such as payload_range are lists, as in the JSON.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let info =
            tomp_planner::ModelInfo::new(&self.header, self.inner.model()).map_err(plan_err)?;
        let json = serde_json::to_value(&info)
            .map_err(|e| PyValueError::new_err(format!("model info: {e}")))?;
        from_json(py, &json)
    }

    /// The plan settings (a dict; the keys `Planner.load(settings=...)` accepts).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        settings_dict(py, self.inner.settings())
    }

    /// The DMP³ settings of the model (a dict for `tomp.dmp3.Dmp(settings)`): decoding
    /// `PlanOutput.primitive` with them at `dt` and `tau = time_scaling` gives the trajectory
    /// when `PlanOutput.local_slowdown` is 1 (no local slow-down).
    #[getter]
    fn dmp_settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        settings_dict(py, &self.inner.model().dmp)
    }

    fn __repr__(&self) -> String {
        let m = self.inner.model();
        format!(
            "Planner(robot={:?}, scenario={:?}, dof={}, training_queries={})",
            m.robot_name, m.scenario, m.dof, m.training_queries
        )
    }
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
    fn new(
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

/// Where a trajectory comes from: the planner and the query (its payload), which resampling
/// needs for the torques, and the joint names of the planner's robot.
struct Origin {
    planner: Arc<tomp_planner::Planner>,
    input: PlanInput,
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
    fn new(inner: tomp_planner::Trajectory, origin: Arc<Origin>) -> Trajectory {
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
