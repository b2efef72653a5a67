//! `tomp.dmp3`: the DMP³ codec (encode a sampled trajectory, decode weights), no robot needed.

use crate::arrays::{any_array, mat, vec1, vector};
use crate::convert::{overlay, settings_dict};
use crate::errors::{dmp_err, guard};
use crate::trajectory::Trajectory;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use tomp_dmp3::{DecodeOptions, Demo, Settings, Weights};

/// A (K, J) array-like of positions (or derivatives) with K rows: `(data, J)`.
fn samples(obj: &Bound<'_, PyAny>, what: &str, k: usize) -> PyResult<(Vec<f64>, usize)> {
    let (shape, v) = any_array(obj, what)?;
    match shape.as_slice() {
        [rows, j] if *rows == k => Ok((v, *j)),
        [rows] if *rows == k => Ok((v, 1)),
        _ => Err(PyValueError::new_err(format!(
            "{what} must have shape (K, J) with K = {k} = len(times), got {shape:?}"
        ))),
    }
}

/// A DMP³ codec with fixed settings (basis functions, gains, fit): encodes sampled rest-to-rest
/// motions into weights and decodes weights back into trajectories at any rate and time scaling.
///
/// `settings`: a dict overlaid on the defaults (M = 30 basis functions, p = 11, linear phase,
/// decoder fit); see `Dmp().settings` for all keys. Decode with the settings you encoded with.
#[pyclass(module = "tomp.dmp3", frozen)]
pub struct Dmp {
    inner: tomp_dmp3::Dmp,
}

fn make_dmp(settings: Option<&Bound<'_, PyAny>>) -> PyResult<tomp_dmp3::Dmp> {
    let s: Settings = overlay(&Settings::default(), settings, "settings")?;
    guard(|| tomp_dmp3::Dmp::new(s).map_err(dmp_err))
}

impl Dmp {
    fn encode_impl(
        &self,
        times: &Bound<'_, PyAny>,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        qdd: Option<&Bound<'_, PyAny>>,
        jerk: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Primitive> {
        let times = vector(times, "times", None)?;
        let k = times.len();
        let (q, j) = samples(q, "q", k)?;
        let opt = |o: Option<&Bound<'_, PyAny>>, what: &str| -> PyResult<Option<Vec<f64>>> {
            match o.filter(|x| !x.is_none()) {
                None => Ok(None),
                Some(x) => {
                    let (v, jj) = samples(x, what, k)?;
                    if jj != j {
                        return Err(PyValueError::new_err(format!(
                            "{what} has {jj} joints, q has {j}"
                        )));
                    }
                    Ok(Some(v))
                }
            }
        };
        let demo = Demo {
            dof: j,
            times,
            q,
            qd: opt(qd, "qd")?,
            qdd: opt(qdd, "qdd")?,
            jerk: opt(jerk, "jerk")?,
        };
        guard(|| {
            demo.check().map_err(dmp_err)?;
            self.inner
                .encode(&demo)
                .map(Primitive::from_rust)
                .map_err(dmp_err)
        })
    }

    fn decode_impl(
        &self,
        primitive: &Primitive,
        dt: f64,
        tau: f64,
        tail: f64,
    ) -> PyResult<Trajectory> {
        let opts = DecodeOptions { dt, tau, tail };
        let n_basis = self.inner.n_basis();
        if primitive.inner.weights.n_basis != n_basis {
            return Err(PyValueError::new_err(format!(
                "the primitive has {} basis functions per joint, this codec {n_basis}",
                primitive.inner.weights.n_basis
            )));
        }
        guard(|| {
            primitive.inner.check().map_err(dmp_err)?;
            self.inner
                .decode(&primitive.inner, &opts)
                .map(|t| Trajectory::decoded(t, dt))
                .map_err(dmp_err)
        })
    }
}

#[pymethods]
impl Dmp {
    /// Dmp(settings=None): a codec; raises ValueError for unknown keys or invalid settings.
    #[new]
    #[pyo3(signature = (settings = None))]
    fn py_new(settings: Option<&Bound<'_, PyAny>>) -> PyResult<Dmp> {
        Ok(Dmp {
            inner: make_dmp(settings)?,
        })
    }

    /// The settings (a dict; the keys the constructor accepts).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        settings_dict(py, self.inner.settings())
    }

    /// Basis functions per joint, M.
    #[getter]
    fn n_basis(&self) -> usize {
        self.inner.n_basis()
    }

    /// encode(times, q, qd=None, qdd=None, jerk=None) -> Primitive: fits the weights of a
    /// sampled rest-to-rest motion. `times` (K,) from 0, strictly increasing (s); `q` (K, J)
    /// positions (rad); derivatives (K, J) are estimated by finite differences when not given.
    /// The primitive starts at q[0], ends at q[-1] and lasts times[-1].
    #[pyo3(signature = (times, q, qd = None, qdd = None, jerk = None))]
    fn encode(
        &self,
        times: &Bound<'_, PyAny>,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        qdd: Option<&Bound<'_, PyAny>>,
        jerk: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Primitive> {
        self.encode_impl(times, q, qd, qdd, jerk)
    }

    /// decode(primitive, dt=0.004, tau=1.0, tail=0.0) -> Trajectory: samples every `dt`
    /// seconds of the motion slowed down by `tau` (lasting tau x duration; tau > 1 is slower),
    /// then `tail` seconds of unforced settling.
    #[pyo3(signature = (primitive, dt = 0.004, tau = 1.0, tail = 0.0))]
    fn decode(
        &self,
        primitive: PyRef<'_, Primitive>,
        dt: f64,
        tau: f64,
        tail: f64,
    ) -> PyResult<Trajectory> {
        self.decode_impl(&primitive, dt, tau, tail)
    }

    fn __repr__(&self) -> String {
        format!("Dmp(n_basis={})", self.inner.n_basis())
    }
}

/// A DMP³ primitive: duration T (s), start y_init and goal (rad, (J,) each) and the weights,
/// (J, M) (one row of M basis weights per joint).
#[pyclass(module = "tomp.dmp3", frozen)]
pub struct Primitive {
    inner: tomp_dmp3::Primitive,
}

impl Primitive {
    /// Wraps a Rust primitive.
    pub fn from_rust(inner: tomp_dmp3::Primitive) -> Primitive {
        Primitive { inner }
    }
}

#[pymethods]
impl Primitive {
    /// Primitive(duration, y_init, goal, weights): from its parts; `weights` has shape (J, M).
    /// Raises ValueError for inconsistent shapes, non-finite values or duration <= 0.
    #[new]
    fn py_new(
        duration: f64,
        y_init: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        weights: &Bound<'_, PyAny>,
    ) -> PyResult<Primitive> {
        let y_init = vector(y_init, "y_init", None)?;
        let goal = vector(goal, "goal", Some(y_init.len()))?;
        let (shape, w) = any_array(weights, "weights")?;
        let [j, m] = shape.as_slice() else {
            return Err(PyValueError::new_err(format!(
                "weights must have shape (J, M), got {shape:?}"
            )));
        };
        if *j != y_init.len() {
            return Err(PyValueError::new_err(format!(
                "weights has {j} rows, y_init {} joints",
                y_init.len()
            )));
        }
        let weights = Weights::from_flat(*j, *m, w).map_err(dmp_err)?;
        let p = tomp_dmp3::Primitive {
            duration,
            y_init,
            goal,
            weights,
        };
        p.check().map_err(dmp_err)?;
        Ok(Primitive { inner: p })
    }

    /// Primitive.from_output_vector(y, y_init, goal, n_basis): the inverse of output_vector().
    #[staticmethod]
    fn from_output_vector(
        y: &Bound<'_, PyAny>,
        y_init: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        n_basis: usize,
    ) -> PyResult<Primitive> {
        let y = vector(y, "y", None)?;
        let y_init = vector(y_init, "y_init", None)?;
        let goal = vector(goal, "goal", None)?;
        guard(|| {
            tomp_dmp3::Primitive::from_output_vector(&y, n_basis, &y_init, &goal)
                .map(Primitive::from_rust)
                .map_err(dmp_err)
        })
    }

    /// Duration T of the motion at tau = 1 (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Start configuration, (J,).
    #[getter]
    fn y_init<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.y_init)
    }

    /// Goal configuration, (J,).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.goal)
    }

    /// Weights, (J, M).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat(py, &self.inner.weights.data, self.inner.weights.n_basis)
    }

    /// Number of joints J.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Number of joints J: `dof` under its former name.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.dof()
    }

    /// Basis functions per joint M.
    #[getter]
    fn n_basis(&self) -> usize {
        self.inner.weights.n_basis
    }

    /// The regression output (w, T): the flat weights (J M) followed by the duration.
    fn output_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.inner.output_vector())
    }

    fn __repr__(&self) -> String {
        format!(
            "Primitive(duration={}, n_joints={}, n_basis={})",
            self.inner.duration,
            self.inner.dof(),
            self.inner.weights.n_basis
        )
    }
}

/// encode(times, q, qd=None, qdd=None, jerk=None, settings=None) -> Primitive: Dmp(settings).encode(...).
#[pyfunction]
#[pyo3(signature = (times, q, qd = None, qdd = None, jerk = None, settings = None))]
pub fn encode(
    times: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    qd: Option<&Bound<'_, PyAny>>,
    qdd: Option<&Bound<'_, PyAny>>,
    jerk: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyAny>>,
) -> PyResult<Primitive> {
    Dmp {
        inner: make_dmp(settings)?,
    }
    .encode_impl(times, q, qd, qdd, jerk)
}

/// decode(primitive, dt=0.004, tau=1.0, tail=0.0, settings=None) -> Trajectory:
/// Dmp(settings).decode(...); pass the settings the primitive was encoded with.
#[pyfunction]
#[pyo3(signature = (primitive, dt = 0.004, tau = 1.0, tail = 0.0, settings = None))]
pub fn decode(
    primitive: PyRef<'_, Primitive>,
    dt: f64,
    tau: f64,
    tail: f64,
    settings: Option<&Bound<'_, PyAny>>,
) -> PyResult<Trajectory> {
    Dmp {
        inner: make_dmp(settings)?,
    }
    .decode_impl(&primitive, dt, tau, tail)
}
