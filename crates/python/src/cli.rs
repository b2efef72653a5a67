//! `tomp._tomp.main`: the `tomp` command line inside the Python package.
//!
//! The wheel's console script `tomp` (pyproject.toml `[project.scripts]`) calls [`main`], which
//! runs [`tomp_cli::run_from_status`] on `sys.argv`, the same code as the `tomp` binary, and
//! raises `SystemExit` with its exit status (0 success, 1 a failed command, 2 an argument error,
//! 101 a panic), so Python exits the way the binary does, after its own clean-up.

use crate::errors::catch;
use pyo3::exceptions::PySystemExit;
use pyo3::prelude::*;
use std::ffi::OsString;
use std::io::Write;

/// Sets SIGINT to the default action for as long as it lives (only in the main thread; elsewhere
/// Python refuses and nothing changes), then puts Python's handler back. Without the GIL, Python's
/// own handler would only note a Ctrl-C, which no Rust code looks at: a long `tomp generate`
/// could not be interrupted.
struct DefaultSigint<'py> {
    py: Python<'py>,
    previous: Option<Bound<'py, PyAny>>,
}

impl<'py> DefaultSigint<'py> {
    fn new(py: Python<'py>) -> Self {
        let previous = (|| -> PyResult<Bound<'py, PyAny>> {
            let signal = py.import("signal")?;
            signal.call_method1(
                "signal",
                (signal.getattr("SIGINT")?, signal.getattr("SIG_DFL")?),
            )
        })()
        .ok();
        DefaultSigint { py, previous }
    }
}

impl Drop for DefaultSigint<'_> {
    fn drop(&mut self) {
        if let Some(previous) = self.previous.take() {
            let _ = self.py.import("signal").and_then(|signal| {
                signal.call_method1("signal", (signal.getattr("SIGINT")?, previous))
            });
        }
    }
}

/// main(): runs the `tomp` command line on `sys.argv` (the entry point of the package's `tomp`
/// console script; `tomp --help` lists the commands) and raises `SystemExit` with its exit status:
/// 0 on success, 1 when the command failed (its `error: ...` message is on stderr), 2 for an
/// argument error, 101 after a Rust panic. Runs without the GIL, with Ctrl-C ending the process
/// as it ends the binary.
#[pyfunction]
pub fn main(py: Python<'_>) -> PyResult<()> {
    let sys = py.import("sys")?;
    let argv: Vec<OsString> = sys.getattr("argv")?.extract()?;
    // Python's buffered output first, so that it comes before the command's.
    for stream in ["stdout", "stderr"] {
        let _ = sys.getattr(stream)?.call_method0("flush");
    }
    let status = {
        let _sigint = DefaultSigint::new(py);
        py.detach(|| {
            // A panic has already printed its message through the panic hook, as in the binary.
            let status = catch(|| tomp_cli::run_from_status(argv)).unwrap_or(101);
            let _ = std::io::stdout().flush();
            let _ = std::io::stderr().flush();
            status
        })
    };
    Err(PySystemExit::new_err(i32::from(status)))
}
