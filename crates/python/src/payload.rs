//! `tomp.Payload`: a payload rigidly attached to the tip link, checked when it is made.

use crate::arrays::{self, any_array, vec1};
use crate::errors::dyn_err;
use nalgebra::{Matrix3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A payload rigidly attached to the tip link: mass (kg), centre of mass in the tip-link frame
/// (m, 3-vector) and rotational inertia about the centre of mass (kg·m², 3x3, symmetric positive
/// semi-definite; zero for a point mass).
#[pyclass(module = "tomp", frozen)]
#[derive(Clone, Debug)]
pub struct Payload {
    /// Mass (kg, >= 0).
    #[pyo3(get)]
    pub mass: f64,
    pub(crate) com: [f64; 3],
    pub(crate) inertia: [f64; 9],
}

impl Payload {
    /// As the Rust type.
    pub fn to_rust(&self) -> tomp_dynamics::Payload {
        tomp_dynamics::Payload {
            mass: self.mass,
            com: Vector3::from_column_slice(&self.com),
            inertia: Matrix3::from_row_slice(&self.inertia),
        }
    }

    /// Builds and validates a payload from Python values.
    pub fn build(
        mass: f64,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Payload> {
        let com = match com.filter(|c| !c.is_none()) {
            None => [0.0; 3],
            Some(c) => {
                let v = arrays::vector(c, "com", Some(3))?;
                [v[0], v[1], v[2]]
            }
        };
        let inertia = match inertia.filter(|c| !c.is_none()) {
            None => [0.0; 9],
            Some(i) => {
                let (shape, v) = any_array(i, "inertia")?;
                if shape != [3, 3] {
                    return Err(PyValueError::new_err(format!(
                        "inertia must have shape (3, 3), got {shape:?}"
                    )));
                }
                let mut a = [0.0; 9];
                a.copy_from_slice(&v);
                a
            }
        };
        let p = Payload { mass, com, inertia };
        p.to_rust().validate().map_err(dyn_err)?;
        Ok(p)
    }

    /// A mass-only payload, or a `tomp.Payload` (None: no payload).
    pub fn from_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Payload>> {
        let Some(o) = obj.filter(|o| !o.is_none()) else {
            return Ok(None);
        };
        if let Ok(p) = o.cast::<Payload>() {
            return Ok(Some(p.get().clone()));
        }
        let mass: f64 = o.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(
                "payload must be a mass in kg (float) or a tomp.Payload",
            )
        })?;
        Payload::build(mass, None, None).map(Some)
    }

    /// True when the centre of mass and the inertia are zero (a point mass at the tip origin).
    pub fn is_point_at_origin(&self) -> bool {
        self.com.iter().chain(&self.inertia).all(|&x| x == 0.0)
    }
}

#[pymethods]
impl Payload {
    /// Payload(mass, com=None, inertia=None): `com` defaults to the tip-link origin, `inertia` to
    /// zero (a point mass). Raises ValueError for a negative or non-finite mass, a non-finite centre
    /// of mass or an inertia that is not symmetric positive semi-definite.
    #[new]
    #[pyo3(signature = (mass, com = None, inertia = None))]
    fn py_new(
        mass: f64,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Payload::build(mass, com, inertia)
    }

    /// Centre of mass in the tip-link frame (m), shape (3,).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec1(py, &self.com)
    }

    /// Rotational inertia about the centre of mass (kg·m²), shape (3, 3).
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        arrays::mat(py, &self.inertia, 3)
    }

    fn __repr__(&self) -> String {
        format!(
            "Payload(mass={}, com={:?}, inertia={:?})",
            self.mass, self.com, self.inertia
        )
    }
}
