//! The `tomp` command line as a library: the clap definitions of every subcommand and their
//! dispatch. The `tomp` binary is [`run_from`] of its arguments; the Python package's `tomp`
//! console script runs [`run_from_status`] (the same, with the exit status as a number).
//!
//! Run `tomp --help` for the commands; `tomp demo` runs the whole pipeline on the embedded fixtures.

mod cmd_active;
mod cmd_demo;
mod cmd_dynamics;
mod cmd_eval;
mod cmd_generate;
mod cmd_init;
mod cmd_model;
mod cmd_optimal;
mod cmd_plan;
mod cmd_sweep;
mod cmd_train;
mod plots;
mod progress;

use clap::{CommandFactory, Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "tomp",
    version,
    about = "Time-optimal, torque-limited motion for robot arms, learned"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// The whole pipeline on the embedded fixtures: generate, train, evaluate, plot.
    Demo(cmd_demo::DemoArgs),
    /// A demo scenario for your own robot from its URDF: IK kind, seed, two checked boxes, payloads.
    Init(cmd_init::InitArgs),
    /// Robot model commands.
    #[command(after_help = "Examples:\n  tomp robot info --urdf fixtures/robots/ur5e.urdf\n")]
    Robot {
        #[command(subcommand)]
        cmd: RobotCmd,
    },
    /// Model file commands.
    #[command(after_help = "Examples:\n  tomp model info out/demo/model.tomp\n")]
    Model {
        #[command(subcommand)]
        cmd: ModelCmd,
    },
    /// Inverse dynamics of CSV rows `q..., qd..., qdd...` from stdin, one torque row per input row.
    InverseDynamics(cmd_dynamics::InverseDynamicsArgs),
    /// Time-optimal, torque-limited motion from q_start to q_goal (the ground-truth planner).
    Optimal(cmd_optimal::OptimalArgs),
    /// Task-space pools: IK of every grid pose of a scenario's regions.
    Sample(cmd_active::SampleArgs),
    /// Choose the most informative pool points (mutual information, entropy or random).
    Select(cmd_active::SelectArgs),
    /// Ground truth: every query of a scenario solved by the optimal planner, chunked and resumable.
    Generate(cmd_generate::GenerateArgs),
    /// Join the shard folders of a sharded generation into one dataset.
    Merge(cmd_generate::MergeArgs),
    /// DMP3-encode a dataset and fit the sparse GP; writes one model file.
    Train(cmd_train::TrainArgs),
    /// Plan one motion with a trained model.
    Plan(cmd_plan::PlanArgs),
    /// Evaluate a model against the optimal planner on fresh test queries.
    Eval(cmd_eval::EvalArgs),
    /// Active learning against full enumeration: train on pool subsets, evaluate each (Fig. 2).
    Sweep(cmd_sweep::SweepArgs),
    /// Figures (SVG and PNG) from an evaluation JSON.
    Plots(cmd_demo::PlotsArgs),
}

#[derive(Subcommand, Debug)]
enum RobotCmd {
    /// Joints, limits, masses, armature, total mass and payload frame of a URDF chain.
    Info(cmd_dynamics::InfoArgs),
}

#[derive(Subcommand, Debug)]
enum ModelCmd {
    /// What a model file was trained for: robot, joints, every input's training range,
    /// tolerance and length scale, the inputs left out as constants, DMP3 and GP sizes.
    Info(cmd_model::ModelInfoArgs),
}

/// The clap command of `tomp`: its arguments, subcommands, help and examples (for tests that
/// parse the documented command lines, and for generating completions or man pages).
pub fn command() -> clap::Command {
    Cli::command()
}

/// Parses `args` (the first being the program name, as in [`std::env::args_os`]) and runs the
/// command, as the `tomp` binary does: `--help` and `--version` print and return success, an
/// argument error prints clap's message and returns its exit code (2), a failed command prints
/// `error: ...` to stderr and returns failure. Never exits the process itself.
pub fn run_from<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    ExitCode::from(run_from_status(args))
}

/// [`run_from`] returning the exit status as a number (0 success, 1 a failed command, 2 an
/// argument error), for callers that exit the process themselves: the Python package's `tomp`
/// console script raises `SystemExit` with it.
pub fn run_from_status<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // What `Cli::parse` prints (help and version to stdout, errors to stderr), without
            // its `std::process::exit`.
            let _ = e.print();
            return u8::try_from(e.exit_code()).unwrap_or(1);
        }
    };
    let r = match &cli.cmd {
        Cmd::Robot {
            cmd: RobotCmd::Info(a),
        } => cmd_dynamics::run_info(a),
        Cmd::Model {
            cmd: ModelCmd::Info(a),
        } => cmd_model::run_info(a),
        Cmd::InverseDynamics(a) => cmd_dynamics::run_inverse_dynamics(a),
        Cmd::Optimal(a) => cmd_optimal::run(a),
        Cmd::Sample(a) => cmd_active::run_sample(a),
        Cmd::Select(a) => cmd_active::run_select(a),
        Cmd::Generate(a) => cmd_generate::run(a),
        Cmd::Merge(a) => cmd_generate::run_merge(a),
        Cmd::Train(a) => cmd_train::run(a),
        Cmd::Plan(a) => cmd_plan::run(a),
        Cmd::Eval(a) => cmd_eval::run(a),
        Cmd::Sweep(a) => cmd_sweep::run(a),
        Cmd::Demo(a) => cmd_demo::run(a),
        Cmd::Init(a) => cmd_init::run(a),
        Cmd::Plots(a) => cmd_demo::run_plots(a),
    };
    match r {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", one_message(&e));
            1
        }
    }
}

/// The error and its causes in one line, each cause added only when the message so far does not
/// already say it (library errors often name their cause in their own message too).
fn one_message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_is_consistent() {
        let cmd = command();
        cmd.clone().debug_assert();
        assert_eq!(cmd.get_name(), "tomp");
        assert_eq!(cmd.get_version(), Some(env!("CARGO_PKG_VERSION")));
    }

    #[test]
    fn run_from_returns_clap_exit_codes() {
        assert_eq!(run_from(["tomp", "--version"]), ExitCode::SUCCESS);
        assert_eq!(run_from(["tomp", "no-such-command"]), ExitCode::from(2));
        let missing = std::env::temp_dir().join("tomp-cli-lib-missing.tomp");
        let missing = missing.to_str().unwrap();
        assert_eq!(
            run_from(["tomp", "model", "info", missing]),
            ExitCode::FAILURE
        );
    }
}
