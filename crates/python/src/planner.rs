//! `tomp.Planner`: the learned planner of one model file, with a pool of per-thread workspaces.

use crate::arrays::vec1;
use crate::convert::{from_json, overlay, settings_dict};
use crate::errors::{catch, panicked, plan_err};
use crate::plan_output::PlanOutput;
use crate::queries::{batch_inputs, plan_input, plan_input_moving};
use crate::robot::Robot;
use crate::trajectory::Origin;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;
use rayon::prelude::*;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tomp_planner::{PlanError, PlanInput, PlanScratch, PlanSettings};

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

    /// plan(q_start, q_goal, payload=0.0, qd_start=None, qdd_start=None) -> PlanOutput: the learned time-optimal motion from
    /// `q_start` to `q_goal` (rad, (dof,) each) carrying `payload`: a mass in kg, or a
    /// tomp.Payload whose centre of mass and inertia the torque check uses. Every sample's
    /// torque is checked with the full dynamics and the motion is slowed down if needed; a
    /// trajectory is never returned unchecked. A query outside the model's training range
    /// (joints or payload, beyond their tolerance) or too far from its data is solved by the
    /// optimal planner instead (`source` "optimal", `fallback_reason` says why). Runs without the
    /// GIL. Raises ValueError for bad input (length, NaN, outside the joint limits, a negative
    /// mass, a start state no motion within the limits can follow) and tomp.PlanningError when
    /// no admissible trajectory exists. `qd_start`, `qdd_start` (rad/s, rad/s², (dof,) each;
    /// None: zero): a moving start (Ruckig's current state), which the optimal planner answers
    /// (the model plans from rest; `fallback_reason` "moving start: ..."); the trajectory's first
    /// sample is that state. Refused with ValueError: a velocity over its limit, a joint near its
    /// limit still accelerating outward, a joint that cannot stop before its position limit.
    #[pyo3(signature = (q_start, q_goal, payload = None, qd_start = None, qdd_start = None))]
    fn plan(
        &self,
        py: Python<'_>,
        q_start: &Bound<'_, PyAny>,
        q_goal: &Bound<'_, PyAny>,
        payload: Option<&Bound<'_, PyAny>>,
        qd_start: Option<&Bound<'_, PyAny>>,
        qdd_start: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PlanOutput> {
        let input = plan_input_moving(q_start, q_goal, payload, qd_start, qdd_start)?;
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
