//! `tomp plan`: one learned plan from the command line.

use crate::cmd_dynamics::{JointList, parse_list, parse_vec3};
use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::PathBuf;
use tomp_dynamics::Data;
use tomp_planner::{Fallback, PlanInput, PlanSettings, Planner, Source, Trajectory};

/// `tomp plan`.
#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Trained model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Start configuration, comma-separated (rad).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub q_start: JointList,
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
    #[arg(long)]
    pub rate: Option<f64>,
    /// Write the trajectory: `.csv` (t, q, qd, qdd, tau per joint) or `.json` (the whole output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `tomp plan`.
pub fn run(a: &PlanArgs) -> Result<()> {
    let mut planner =
        Planner::load(&a.model).with_context(|| format!("loading {}", a.model.display()))?;
    if a.no_fallback {
        planner = planner.with_settings(PlanSettings {
            fallback: Fallback::Refuse,
            ..PlanSettings::default()
        })?;
    }
    let inertia = match &a.payload_inertia {
        None => None,
        Some(v) if v.len() == 6 => Some([v[0], v[1], v[2], v[3], v[4], v[5]]),
        Some(v) => bail!(
            "--payload-inertia needs 6 values IXX,IYY,IZZ,IXY,IXZ,IYZ, got {}",
            v.len()
        ),
    };
    let input = PlanInput {
        payload_com: a.payload_com,
        payload_inertia: inertia,
        ..PlanInput::new(a.q_start.clone(), a.q_goal.clone(), a.payload_mass)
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
            "optimal (fallback: {})",
            out.fallback_reason.as_deref().unwrap_or("?")
        ),
    };
    println!("source: {source}");
    println!(
        "duration {:.4} s (predicted {:.4} s, local slow-down x{:.4} in {} segments, time scaling {:.4}), peak torque utilisation {:.3} (joint {}), peak velocity utilisation {:.3}, novelty {:.3}, {:.0} us{}",
        out.duration,
        out.predicted_duration,
        out.time_warp.total(),
        out.time_warp.segments.len(),
        out.time_scaling,
        out.peak_torque_utilization,
        out.peak_torque_joint + 1,
        out.peak_velocity_utilization,
        out.novelty,
        out.calculation_duration,
        if out.warnings.is_empty() {
            String::new()
        } else {
            format!("; warnings: {:?}", out.warnings)
        }
    );
    if let Some(rate) = a.rate {
        if !(rate.is_finite() && rate > 0.0 && rate <= 1e5) {
            bail!("--rate {rate}: must be a rate in Hz in (0, 100000]");
        }
        let (tr, peak) = resample(&planner, &input, &out.trajectory, rate)?;
        println!(
            "resampled at {rate} Hz: {} samples, peak torque utilisation {peak:.4} (exact friction)",
            tr.len()
        );
        out.trajectory = tr;
    }
    if let Some(p) = &a.out {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
        let mut f = std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        );
        match ext {
            "json" => {
                let mut v = serde_json::to_value(&out)?;
                v["friction_model"] = "exact: viscous + Coulomb, sign(0) = 0".into();
                v["check_rate_hz"] = (1.0 / planner.model().dt).into();
                v["sample_rate_hz"] = (1.0 / out.trajectory.dt).into();
                serde_json::to_writer(&mut f, &v)?
            }
            "csv" => {
                let tr = &out.trajectory;
                let d = tr.dof;
                let mut head = vec!["t".to_string()];
                for k in ["q", "qd", "qdd", "tau"] {
                    head.extend((1..=d).map(|j| format!("{k}{j}")));
                }
                writeln!(f, "{}", head.join(","))?;
                for k in 0..tr.len() {
                    let mut row = vec![format!("{:e}", tr.times[k])];
                    for v in [&tr.q, &tr.qd, &tr.qdd, &tr.tau] {
                        row.extend(v[k * d..(k + 1) * d].iter().map(|x| format!("{x:e}")));
                    }
                    writeln!(f, "{}", row.join(","))?;
                }
            }
            other => bail!(
                "--out {}: extension {other:?}, expected .csv or .json",
                p.display()
            ),
        }
        f.flush()?;
    }
    Ok(())
}

/// The trajectory at `rate` Hz (quintic interpolation of the planned samples, as
/// [`Trajectory::at_time`]), torques recomputed with the exact model and the query's payload;
/// returns it with its peak torque utilisation.
fn resample(
    planner: &Planner,
    input: &PlanInput,
    tr: &Trajectory,
    rate: f64,
) -> Result<(Trajectory, f64)> {
    let d = tr.dof;
    let mut model = planner.robot().clone();
    model.set_payload(&planner.payload_of(input)?)?;
    let mut data = Data::new(&model);
    let dt = 1.0 / rate;
    let t_f = tr.duration();
    let n = (t_f / dt - 1e-9).ceil().max(0.0) as usize;
    let mut out = Trajectory {
        dof: d,
        dt,
        ..Trajectory::default()
    };
    let (mut q, mut qd, mut qdd) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let mut peak = 0.0f64;
    for k in 0..=n {
        let t = (k as f64 * dt).min(t_f);
        tr.at_time_into(t, &mut q, &mut qd, &mut qdd);
        let tau = tomp_dynamics::rnea(&model, &mut data, &q, &qd, &qdd);
        for (t, lim) in tau.iter().zip(planner.torque_limits()) {
            peak = peak.max(t.abs() / lim);
        }
        out.times.push(t);
        out.q.extend_from_slice(&q);
        out.qd.extend_from_slice(&qd);
        out.qdd.extend_from_slice(&qdd);
        out.tau.extend_from_slice(tau);
    }
    // Jerk of the interpolant by differences of the resampled accelerations.
    let k = out.times.len();
    out.jerk = vec![0.0; out.q.len()];
    for i in 0..k {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(k - 1));
        if b > a {
            let h = out.times[b] - out.times[a];
            for j in 0..d {
                out.jerk[i * d + j] = (out.qdd[b * d + j] - out.qdd[a * d + j]) / h;
            }
        }
    }
    Ok((out, peak))
}
