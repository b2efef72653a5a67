//! `tomp plan`: one learned plan from the command line.

use crate::cmd_dynamics::{JointList, parse_list, parse_vec3};
use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::{Path, PathBuf};
use tomp_planner::{
    Fallback, FollowJointTrajectoryGoal, MAX_RESAMPLE_RATE_HZ, PlanInput, PlanPayload,
    PlanSettings, Source, Trajectory, check_rate,
};

/// The examples at the end of `--help` (parsed by the CLI's tests).
const PLAN_EXAMPLES: &str = "Examples:\n  tomp plan --model out/demo/model.tomp --q-start=-1.93,-0.31,0.57,0.0,1.31,-1.93 --q-goal=1.45,0.40,0.18,0.0,0.99,1.45 --payload-mass 2\n  tomp plan --model out/demo/model.tomp --q-start=-1.93,-0.31,0.57,0.0,1.31,-1.93 --q-goal=1.45,0.40,0.18,0.0,0.99,1.45 --payload-mass 2 --rate 250 --out traj.csv\n  tomp plan --model out/demo/model.tomp --q-start=-1.93,-0.31,0.57,0.0,1.31,-1.93 --q-goal=1.45,0.40,0.18,0.0,0.99,1.45 --payload-mass 2 --rate 250 --out traj.yaml\n  tomp plan --model out/demo/model.tomp --q-start=-1.93,-0.31,0.57,0.0,1.31,-1.93 --qd-start=0.8,0.2,-0.1,0.0,0.0,0.8 --qdd-start=-2.0,0.0,0.5,0.0,0.0,-2.0 --q-goal=1.45,0.40,0.18,0.0,0.99,1.45 --payload-mass 2 --rate 1000 --out traj.csv\n";

/// `tomp plan`.
#[derive(clap::Args, Debug)]
#[command(after_help = PLAN_EXAMPLES)]
pub struct PlanArgs {
    /// Trained model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Start configuration, comma-separated (rad).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub q_start: JointList,
    /// Start velocities, comma-separated (rad/s; default: at rest). A moving start (Ruckig's
    /// current state) is planned by the optimal planner: the model plans from rest.
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub qd_start: Option<JointList>,
    /// Start accelerations, comma-separated (rad/s^2; default: zero).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub qdd_start: Option<JointList>,
    /// Goal configuration, comma-separated (rad).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub q_goal: JointList,
    /// Payload mass (kg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub payload_mass: f64,
    /// Payload centre of mass in the tool frame, X,Y,Z (m; default: where the training data had it).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub payload_com: Option<[f64; 3]>,
    /// Payload inertia about its centre of mass, tool-frame axes: IXX,IYY,IZZ,IXY,IXZ,IYZ (kg m^2;
    /// default: a point mass).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub payload_inertia: Option<JointList>,
    /// Refuse a query the learned model cannot be trusted with instead of solving it with the
    /// optimal planner.
    #[arg(long)]
    pub no_fallback: bool,
    /// Resample the written trajectory at this rate (Hz) from the planned samples (quintic
    /// interpolation, torques recomputed with the exact model), e.g. a controller's 1000.
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Write the trajectory: `.csv` (t, q, qd, qdd, tau per joint), `.json` (the whole output)
    /// or `.yaml`/`.yml` (a ROS 2 `control_msgs/action/FollowJointTrajectory` goal, for `ros2
    /// action send_goal`). Written only when the whole command succeeded.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// What to print on stdout: `summary` (default), or `follow-joint-trajectory`: the YAML
    /// goal of `--out traj.yaml` (the summary then goes to stderr).
    #[arg(long, value_enum, default_value_t = Format::Summary)]
    pub format: Format,
    /// Fill each FollowJointTrajectory point's `effort` with the checked torque (N·m; default:
    /// empty, as a position/velocity-controlled joint_trajectory_controller requires).
    #[arg(long)]
    pub with_effort: bool,
}

/// What `tomp plan` prints on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// The plan's summary lines.
    Summary,
    /// The plan as the YAML of a ROS 2 FollowJointTrajectory goal.
    FollowJointTrajectory,
}

/// The file kinds `--out` writes, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OutKind {
    Csv,
    Json,
    Yaml,
}

impl OutKind {
    fn of(p: &Path) -> Result<OutKind> {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
        Ok(match ext {
            "csv" => OutKind::Csv,
            "json" => OutKind::Json,
            "yaml" | "yml" => OutKind::Yaml,
            other => bail!(
                "--out {}: extension {other:?}, expected .csv, .json or .yaml",
                p.display()
            ),
        })
    }
}

/// Every argument that can be checked without planning, checked before any work: the output
/// kind and folder, the rate, the payload, `--with-effort`'s output.
fn check_args(a: &PlanArgs) -> Result<Option<OutKind>> {
    let kind = match &a.out {
        None => None,
        Some(p) => {
            let kind = OutKind::of(p)?;
            let dir = folder_of(p);
            if !dir.is_dir() {
                bail!(
                    "--out {}: folder {} does not exist",
                    p.display(),
                    dir.display()
                );
            }
            Some(kind)
        }
    };
    if let Some(rate) = a.rate {
        check_rate(rate).map_err(|_| {
            anyhow::anyhow!("--rate {rate}: must be a rate in Hz in (0, {MAX_RESAMPLE_RATE_HZ}]")
        })?;
    }
    if !(a.payload_mass.is_finite() && a.payload_mass >= 0.0) {
        bail!(
            "--payload-mass {}: must be a finite mass >= 0 kg",
            a.payload_mass
        );
    }
    if let Some(v) = &a.payload_inertia
        && v.len() != 6
    {
        bail!(
            "--payload-inertia needs 6 values IXX,IYY,IZZ,IXY,IXZ,IYZ, got {}",
            v.len()
        );
    }
    if a.with_effort && kind != Some(OutKind::Yaml) && a.format != Format::FollowJointTrajectory {
        bail!(
            "--with-effort fills the FollowJointTrajectory goal: give --out *.yaml or --format follow-joint-trajectory"
        );
    }
    Ok(kind)
}

/// The folder a file is written in (`.` for a bare file name).
fn folder_of(p: &Path) -> &Path {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder renamed at the end, so
/// that `path` is either the whole new content or untouched.
fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .with_context(|| format!("--out {}: not a file name", path.display()))?;
    let tmp = folder_of(path).join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    Ok(())
}

/// The trajectory as CSV: a header `t,q1..,qd1..,qdd1..,tau1..` and one row per sample.
fn csv(tr: &Trajectory) -> String {
    let d = tr.dof;
    let mut head = vec!["t".to_string()];
    for k in ["q", "qd", "qdd", "tau"] {
        head.extend((1..=d).map(|j| format!("{k}{j}")));
    }
    let mut s = head.join(",");
    s.push('\n');
    for k in 0..tr.len() {
        let mut row = vec![format!("{:e}", tr.times[k])];
        for v in [&tr.q, &tr.qd, &tr.qdd, &tr.tau] {
            row.extend(v[k * d..(k + 1) * d].iter().map(|x| format!("{x:e}")));
        }
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Runs `tomp plan`.
pub fn run(a: &PlanArgs) -> Result<()> {
    let kind = check_args(a)?;
    let mut planner = crate::cmd_model::load_planner(&a.model)?;
    let dof = planner.model().dof;
    for (name, q) in [
        ("--q-start", Some(&a.q_start)),
        ("--q-goal", Some(&a.q_goal)),
        ("--qd-start", a.qd_start.as_ref()),
        ("--qdd-start", a.qdd_start.as_ref()),
    ] {
        if let Some(q) = q
            && q.len() != dof
        {
            bail!(
                "{name} has {} values, the model's robot has {dof} joints",
                q.len()
            );
        }
    }
    if a.no_fallback {
        planner = planner.with_settings(PlanSettings {
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })?;
    }
    let inertia = a
        .payload_inertia
        .as_ref()
        .map(|v| [v[0], v[1], v[2], v[3], v[4], v[5]]);
    let input = PlanInput {
        q_start: a.q_start.clone(),
        q_goal: a.q_goal.clone(),
        payload: PlanPayload {
            mass: a.payload_mass,
            com: a.payload_com,
            inertia,
        },
        qd_start: a.qd_start.clone().unwrap_or_default(),
        qdd_start: a.qdd_start.clone().unwrap_or_default(),
    };
    // With the goal on stdout, the summary goes to stderr.
    let yaml_stdout = a.format == Format::FollowJointTrajectory;
    let say = |line: String| {
        if yaml_stdout {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    };
    // The first plan warms caches; a learned plan is reported from the second, like a
    // controller's steady state.
    let mut out = planner.plan(&input)?;
    if out.source == Source::Learned {
        out = planner.plan(&input)?;
    }
    let source = match out.source {
        Source::Learned => "learned".to_string(),
        Source::AtRest => "at rest (start = goal)".to_string(),
        Source::Optimal => format!(
            "optimal, {} intervals (fallback: {})",
            planner.settings().fallback_settings.intervals,
            out.fallback_reason.as_deref().unwrap_or("?")
        ),
    };
    say(format!("source: {source}"));
    // Only what applies: a plan by the optimal planner has no prediction and no novelty.
    let predicted = if out.predicted_duration.is_finite() {
        format!("predicted {:.4} s, ", out.predicted_duration)
    } else {
        String::new()
    };
    let novelty = if out.novelty.is_finite() {
        format!(", novelty {:.3}", out.novelty)
    } else {
        String::new()
    };
    say(format!(
        "duration {:.4} s ({predicted}local slow-down x{:.4} in {} segments, time scaling {:.4}), peak torque utilisation {:.3} (joint {}), peak velocity utilisation {:.3}{novelty}, {:.0} us{}",
        out.duration,
        out.time_warp.total(),
        out.time_warp.segments.len(),
        out.time_scaling,
        out.peak_torque_utilization,
        out.peak_torque_joint + 1,
        out.peak_velocity_utilization,
        out.calculation_duration,
        if out.warnings.is_empty() {
            String::new()
        } else {
            format!("; warnings: {:?}", out.warnings)
        }
    ));
    if let Some(rate) = a.rate {
        let tr = planner.resample(&input, &out.trajectory, rate)?;
        let peak = tr.peak_torque_utilization(planner.torque_limits());
        say(format!(
            "resampled at {rate} Hz: {} samples, peak torque utilisation {peak:.4} (exact friction)",
            tr.len()
        ));
        out.trajectory = tr;
    }
    let goal = if kind == Some(OutKind::Yaml) || yaml_stdout {
        let names = &planner.robot().joint_names;
        let goal =
            FollowJointTrajectoryGoal::from_trajectory(&out.trajectory, names, a.with_effort)?;
        Some(goal.to_yaml())
    } else {
        None
    };
    if let (Some(p), Some(kind)) = (&a.out, kind) {
        let bytes = match kind {
            OutKind::Json => {
                let mut v = serde_json::to_value(&out)?;
                v["friction_model"] = "exact: viscous + Coulomb, sign(0) = 0".into();
                v["check_rate_hz"] = (1.0 / planner.model().dt).into();
                v["sample_rate_hz"] = (1.0 / out.trajectory.dt).into();
                serde_json::to_vec(&v)?
            }
            OutKind::Csv => csv(&out.trajectory).into_bytes(),
            OutKind::Yaml => goal.clone().unwrap_or_default().into_bytes(),
        };
        write_whole(p, &bytes)?;
    }
    if let (true, Some(yaml)) = (yaml_stdout, &goal) {
        let mut stdout = std::io::stdout().lock();
        stdout.write_all(yaml.as_bytes())?;
        stdout.flush()?;
    }
    Ok(())
}
