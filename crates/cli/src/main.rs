//! `tomp`: time-optimal, torque-limited motion for robot arms, learned offline and planned online.
//!
//! Run `tomp --help` for the commands; `tomp demo` runs the whole pipeline on the embedded fixtures.
//! Everything is in the library (`tomp_cli`, src/lib.rs); this is its entry point.

use std::process::ExitCode;

fn main() -> ExitCode {
    tomp_cli::run_from(std::env::args_os())
}
