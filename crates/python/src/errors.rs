//! Rust errors and panics as Python exceptions.
//!
//! | Rust | Python |
//! | --- | --- |
//! | an input of the wrong length, NaN, outside the joint limits or the trained range; a refused start state; a bad setting; a bad URDF | `ValueError` |
//! | a file that cannot be read ([`tomp_planner::file::FileError::Io`], `DynamicsError::Io`) | `FileNotFoundError` / `PermissionError` / `OSError` |
//! | a model file that is not one, of another version, truncated or corrupted | `OSError` |
//! | a valid query without an admissible trajectory (infeasible, end or start state off, a decoded sample outside the limits, an unusable prediction) | `tomp.PlanningError` (`RuntimeError`) |
//! | a panic | `RuntimeError("internal error in tomp (Rust panic): ...")` |
//!
//! The message is always the Rust error's `Display` text.

use pyo3::PyErr;
use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyValueError,
};
use std::panic::{AssertUnwindSafe, catch_unwind};
use tomp_dynamics::DynamicsError;
use tomp_dynamics::ik::IkError;
use tomp_optimal::OptimalError;
use tomp_planner::PlanError;
use tomp_planner::file::FileError;

pyo3::create_exception!(
    tomp,
    PlanningError,
    PyRuntimeError,
    "A valid query for which the planner found no admissible trajectory (infeasible within the \
     allowed time scaling, end state off, a decoded sample outside the joint limits, an unusable \
     prediction). The message is the Rust planner's."
);

/// `OSError` of the right subclass for an I/O error, with `message`.
fn io_err(kind: std::io::ErrorKind, message: String) -> PyErr {
    match kind {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A planner error as a Python exception (see the module table).
pub fn plan_err(e: PlanError) -> PyErr {
    let msg = e.to_string();
    match &e {
        PlanError::File(FileError::Io { cause, .. }) => io_err(cause.kind(), msg),
        PlanError::File(_) => PyOSError::new_err(msg),
        PlanError::Dynamics(d) => dyn_err_ref(d, msg),
        PlanError::JointLimit { what, .. } if *what == "trajectory" => PlanningError::new_err(msg),
        PlanError::Infeasible { .. }
        | PlanError::EndState { .. }
        | PlanError::StartMismatch { .. }
        | PlanError::BadPrediction { .. } => PlanningError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

fn dyn_err_ref(e: &DynamicsError, msg: String) -> PyErr {
    match e {
        DynamicsError::Io { source, .. } => io_err(source.kind(), msg),
        _ => PyValueError::new_err(msg),
    }
}

/// A dynamics error (URDF, chain, payload) as a Python exception.
pub fn dyn_err(e: DynamicsError) -> PyErr {
    let msg = e.to_string();
    dyn_err_ref(&e, msg)
}

/// An optimal-planner set-up error (lengths, NaN, limits, settings) as `ValueError`.
pub fn opt_err(e: OptimalError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A DMP³ error (settings, shapes, non-finite values) as `ValueError`.
pub fn dmp_err(e: tomp_dmp3::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An inverse-kinematics error (an arm without the solver's geometry, bad pose or settings) as
/// `ValueError`.
pub fn ik_err(e: IkError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The message of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

/// The `RuntimeError` a panic becomes.
pub fn panic_err(payload: &(dyn std::any::Any + Send)) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error in tomp (Rust panic): {}",
        panic_message(payload)
    ))
}

/// Runs `f`, turning a panic into `RuntimeError`: no panic crosses into Python.
pub fn guard<T>(f: impl FnOnce() -> pyo3::PyResult<T>) -> pyo3::PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| Err(panic_err(p.as_ref())))
}

/// Runs `f` (typically without the GIL), returning a panic's message as `Err`.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| panic_message(p.as_ref()))
}

/// `RuntimeError` for a panic message caught by [`catch`].
pub fn panicked(message: String) -> PyErr {
    PyRuntimeError::new_err(format!("internal error in tomp (Rust panic): {message}"))
}
