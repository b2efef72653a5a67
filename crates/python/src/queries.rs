//! The query arguments of `Planner.plan` and `Planner.plan_batch` as `PlanInput`s: start and goal
//! vectors and the payload (a mass or a `tomp.Payload`); lengths, NaN and limits are the planner's
//! to check ([`tomp_planner::Planner::validate`]).

use crate::arrays::{any_array, vector_unchecked};
use crate::payload::Payload;
use numpy::PyUntypedArray;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tomp_planner::{PlanInput, PlanPayload};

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
pub(crate) fn plan_input(
    q_start: &Bound<'_, PyAny>,
    q_goal: &Bound<'_, PyAny>,
    payload: Option<&Bound<'_, PyAny>>,
) -> PyResult<PlanInput> {
    plan_input_moving(q_start, q_goal, payload, None, None)
}

/// [`plan_input`] from a moving start: `qd_start` and `qdd_start` (`None`: zero).
pub(crate) fn plan_input_moving(
    q_start: &Bound<'_, PyAny>,
    q_goal: &Bound<'_, PyAny>,
    payload: Option<&Bound<'_, PyAny>>,
    qd_start: Option<&Bound<'_, PyAny>>,
    qdd_start: Option<&Bound<'_, PyAny>>,
) -> PyResult<PlanInput> {
    let payload = plan_payload(payload)?;
    fn given(v: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Vec<f64>> {
        match v.filter(|v| !v.is_none()) {
            Some(v) => vector_unchecked(v, what),
            None => Ok(Vec::new()),
        }
    }
    Ok(PlanInput {
        q_start: vector_unchecked(q_start, "q_start")?,
        q_goal: vector_unchecked(q_goal, "q_goal")?,
        payload,
        qd_start: given(qd_start, "qd_start")?,
        qdd_start: given(qdd_start, "qdd_start")?,
    })
}

/// Parses `plan_batch`'s queries: a (N, 2 dof + 1) array of rows (q_start, q_goal, payload), or
/// a sequence of (q_start, q_goal, payload) tuples or of dicts with those keys.
pub(crate) fn batch_inputs(queries: &Bound<'_, PyAny>, dof: usize) -> PyResult<Vec<PlanInput>> {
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
