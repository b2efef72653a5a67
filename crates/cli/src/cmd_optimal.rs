//! `tomp optimal`: one time-optimal, torque-limited rest-to-rest motion (the ground-truth planner).

use crate::cmd_dynamics::{RobotArgs, parse_list, parse_vec3, payload};
use anyhow::{Context, Result, bail};
use serde::Serialize;

use tomp_optimal::{ModelDynamics, Preset, Settings, Status, Workspace};

fn parse_preset(s: &str) -> Result<Preset, String> {
    Preset::from_name(s).ok_or_else(|| format!("`{s}`: the presets are `accurate` and `fast`"))
}

use crate::cmd_dynamics::JointList;

/// The examples at the end of `--help` (parsed by the CLI's tests).
const OPTIMAL_EXAMPLES: &str = "Examples:\n  tomp optimal --urdf fixtures/robots/ur5e.urdf --q-start=0,-1.57,1.57,-1.57,-1.57,0 --q-goal=1.2,-1.2,1.2,-1.57,-1.57,1.2 --payload-mass 3\n  tomp optimal --urdf fixtures/robots/ur5e.urdf --q-start=0,-1.57,1.57,-1.57,-1.57,0 --q-goal=1.2,-1.2,1.2,-1.57,-1.57,1.2 --preset fast --json\n";

/// `tomp optimal`.
#[derive(clap::Args, Debug)]
#[command(after_help = OPTIMAL_EXAMPLES)]
pub struct OptimalArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Start configuration, rad: a,b,c,...
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    q_start: JointList,
    /// Goal configuration, rad: a,b,c,...
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    q_goal: JointList,
    /// Payload mass in kg.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    payload_mass: f64,
    /// Payload centre of mass in the tip link's frame, metres: X,Y,Z (default: its origin).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    payload_com: Option<[f64; 3]>,
    /// Torque limit scale in (0, 1] (0.97 = 3 % backoff).
    #[arg(long, default_value_t = 1.0)]
    torque_scale: f64,
    /// Jerk limit for every joint, rad/s³.
    #[arg(long, default_value_t = tomp_optimal::DEFAULT_JERK_LIMIT)]
    jerk_limit: f64,
    /// Transcription preset: `accurate` (80 intervals, about 0.1 % from an independent optimum on
    /// average on the fixture robots) or `fast` (32 intervals, the runtime fallback's, about a third of the
    /// CPU time and up to a few percent slower where the velocity limits bind).
    #[arg(long, default_value = "accurate", value_parser = parse_preset)]
    preset: Preset,
    /// Number of transcription intervals (default: the preset's).
    #[arg(long)]
    intervals: Option<usize>,
    /// Sampling period of the printed trajectory, s.
    #[arg(long, default_value_t = 0.004)]
    dt: f64,
    /// Print one JSON object (otherwise a short summary).
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct SettingsOut {
    preset: &'static str,
    torque_scale: f64,
    jerk_limits: Vec<f64>,
    intervals: usize,
    tol_step: f64,
    tol_feasibility: f64,
    check_dt: f64,
    check_tolerance: f64,
    jerk_penalty: f64,
    friction: tomp_optimal::FrictionModel,
    check_rate_hz: f64,
    friction_window: f64,
}

#[derive(Serialize)]
struct SamplesOut {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

#[derive(Serialize)]
struct Out<'a> {
    status: Status,
    message: &'a str,
    duration: f64,
    solve_time_ms: f64,
    iterations: usize,
    attempts: usize,
    peak_torque_utilization: f64,
    peak_velocity_utilization: f64,
    min_position_margin: f64,
    constraint_violation: f64,
    optimality_residual: f64,
    settings: SettingsOut,
    samples: SamplesOut,
}

/// Runs `tomp optimal`.
pub fn run(args: &OptimalArgs) -> Result<()> {
    let mut model = args.robot.load()?;
    model
        .set_payload(&payload(args.payload_mass, args.payload_com)?)
        .context("setting the payload")?;
    let n = model.nv;
    for (what, v) in [("--q-start", &args.q_start), ("--q-goal", &args.q_goal)] {
        if v.len() != n {
            bail!(
                "{what}: {} values given, the robot has {n} joints ({})",
                v.len(),
                model.joint_names.join(", ")
            );
        }
    }
    if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 1.0) {
        bail!("--dt {}: must be in (0, 1] s", args.dt);
    }
    let base = Settings::preset(args.preset);
    let settings = Settings {
        torque_scale: args.torque_scale,
        jerk_limit: args.jerk_limit,
        intervals: args.intervals.unwrap_or(base.intervals),
        ..base
    };
    settings.validate(n).context("invalid settings")?;
    let mut robot = ModelDynamics::new(model);
    let mut ws = Workspace::new(n, &settings);
    let sol = ws
        .solve(&mut robot, &args.q_start, &args.q_goal, &settings)
        .context("tomp optimal")?;
    if sol.status == Status::Infeasible {
        bail!("no feasible motion: {}", sol.message);
    }
    let smp = sol.trajectory.sample(&mut robot, args.dt);
    let out = Out {
        status: sol.status,
        message: &sol.message,
        duration: sol.trajectory.duration,
        solve_time_ms: sol.solve_time * 1e3,
        iterations: sol.iterations,
        attempts: sol.attempts,
        peak_torque_utilization: sol.check.peak_torque_utilization,
        peak_velocity_utilization: sol.check.peak_velocity_utilization,
        min_position_margin: sol.check.min_position_margin,
        constraint_violation: sol.constraint_violation,
        optimality_residual: sol.optimality_residual,
        settings: SettingsOut {
            preset: args.preset.name(),
            torque_scale: settings.torque_scale,
            jerk_limits: (0..n).map(|j| settings.jerk_limit_of(j)).collect(),
            intervals: settings.intervals,
            tol_step: settings.tol_step,
            tol_feasibility: settings.tol_feasibility,
            check_dt: settings.check_dt,
            check_tolerance: settings.check_tolerance,
            jerk_penalty: settings.jerk_penalty,
            friction: sol.check.friction,
            check_rate_hz: sol.check.rate_hz,
            friction_window: settings.friction_window,
        },
        samples: SamplesOut {
            t: smp.t,
            q: smp.q,
            qd: smp.qd,
            qdd: smp.qdd,
            tau: smp.tau,
        },
    };
    if args.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        println!(
            "{:?}: duration {:.4} s ({} preset, {} intervals), {} iterations, {:.1} ms, peak torque {:.3}, peak velocity {:.3} ({} samples at {} s)",
            out.status,
            out.duration,
            args.preset.name(),
            settings.intervals,
            out.iterations,
            out.solve_time_ms,
            out.peak_torque_utilization,
            out.peak_velocity_utilization,
            out.samples.t.len(),
            args.dt
        );
    }
    if sol.status != Status::Solved {
        bail!("solver ended with {:?}: {}", sol.status, sol.message);
    }
    Ok(())
}
