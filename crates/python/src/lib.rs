//! # tomp-python: the `tomp` Python module
//!
//! PyO3 bindings of the runtime API, built by maturin into the extension `tomp._tomp` (the pure
//! Python package `python/tomp` re-exports it, carries the `.pyi` stubs and the `tomp.dmp3`
//! submodule):
//!
//! - [`robot::Robot`] (`tomp.Robot`): a `tomp_dynamics::Model` and its `Data`: limits, payload,
//!   `rnea`, `crba`, `aba`, forward kinematics and inverse kinematics (analytic OPW and UR,
//!   numeric); vectors in and out as 1-D numpy arrays, batches as 2-D (`(K, nv)`).
//!   [`payload::Payload`] (`tomp.Payload`): mass, centre of mass and inertia, checked when made.
//! - [`optimal::optimal`] (`tomp.optimal`): one time-optimal, torque-limited motion (tomp-optimal),
//!   sampled like `tomp optimal --json`.
//! - [`planner::Planner`] (`tomp.Planner`): the learned planner; `plan` releases the GIL and reuses
//!   a pool of per-thread workspaces, `plan_batch` plans on every core (rayon) without the GIL;
//!   its queries are converted by [`queries`], its results are [`plan_output::PlanOutput`]
//!   (`tomp.PlanOutput`) and [`trajectory::Trajectory`] (`tomp.Trajectory`).
//! - [`dmp3`] (`tomp.dmp3`): the DMP³ codec, without any robot; it decodes into
//!   `tomp.Trajectory` too (`tomp.dmp3.DecodedTrajectory` is the same class).
//! - [`cli::main`] (`tomp._tomp.main`): the `tomp` command line (crate tomp-cli), the entry point
//!   of the wheel's `tomp` console script.
//!
//! **Errors.** Every Rust error becomes a Python exception carrying the Rust message
//! ([`errors`]): `ValueError` for bad input, `OSError` (its `FileNotFoundError` /
//! `PermissionError` subclasses where they apply) for files, `tomp.PlanningError`
//! (a `RuntimeError`) when a valid query has no admissible trajectory. Inputs are checked before
//! they reach code that asserts, and every entry point runs under `catch_unwind`
//! ([`errors::guard`]): a Rust panic surfaces as `RuntimeError`, never as PyO3's
//! `PanicException` (a `BaseException`) or an abort.
//!
//! **Settings** are plain dictionaries overlaid on the Rust defaults through serde
//! ([`convert::overlay`]): an unknown key or a value of the wrong type is a `ValueError`.
//!
//! ## Example (Python)
//! ```text
//! import tomp
//! planner = tomp.Planner.load("out/demo/model.tomp")
//! out = planner.plan(q_start, q_goal, payload=2.0)
//! out.duration, out.trajectory.q.shape    # (K, 6) float64
//! ```
//!
//! ## Feature flags
//! None. The crate is a `cdylib` only, without Rust tests (the tests are `tests/*.py`, run by
//! pytest), so the workspace's `cargo test` and `cargo clippy` never link libpython.
#![deny(missing_docs)]

pub mod arrays;
pub mod cli;
pub mod convert;
pub mod dmp3;
pub mod errors;
pub mod optimal;
pub mod payload;
pub mod plan_output;
pub mod planner;
pub mod queries;
pub mod robot;
pub mod trajectory;

use pyo3::prelude::*;

/// The compiled part of the `tomp` package (imported as `tomp._tomp`; use `tomp`).
#[pymodule]
fn _tomp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PlanningError", py.get_type::<errors::PlanningError>())?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<payload::Payload>()?;
    m.add_class::<optimal::OptimalResult>()?;
    m.add_function(wrap_pyfunction!(optimal::optimal, m)?)?;
    m.add_class::<planner::Planner>()?;
    m.add_class::<plan_output::PlanOutput>()?;
    m.add_class::<trajectory::Trajectory>()?;
    m.add_class::<dmp3::Dmp>()?;
    m.add_class::<dmp3::Primitive>()?;
    m.add_function(wrap_pyfunction!(dmp3::encode, m)?)?;
    m.add_function(wrap_pyfunction!(dmp3::decode, m)?)?;
    m.add_function(wrap_pyfunction!(cli::main, m)?)?;
    m.add_function(wrap_pyfunction!(_raise_rust_panic, m)?)?;
    Ok(())
}

/// Test hook: panics inside Rust under the same guard as every entry point, so the tests can
/// check that a panic arrives as `RuntimeError` (not PyO3's `PanicException`, a `BaseException`).
#[pyfunction]
fn _raise_rust_panic(message: &str) -> PyResult<()> {
    errors::guard(|| panic!("{message}"))
}
