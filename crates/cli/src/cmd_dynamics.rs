//! `tomp robot info` and `tomp inverse-dynamics`.

use anyhow::{Context, Result, bail};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use tomp_dynamics::{ChainSpec, Data, Friction, Model, Payload};

/// Which chain of which URDF.
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// URDF file.
    #[arg(long)]
    pub urdf: PathBuf,
    /// Base link of the chain (default: the URDF's root).
    #[arg(long)]
    pub base: Option<String>,
    /// Tip link of the chain (default: the unique leaf).
    #[arg(long)]
    pub tip: Option<String>,
}

impl RobotArgs {
    /// Loads the model.
    pub fn load(&self) -> Result<Model> {
        let xml = std::fs::read_to_string(&self.urdf)
            .with_context(|| format!("reading {}", self.urdf.display()))?;
        let spec = ChainSpec {
            base: self.base.clone(),
            tip: self.tip.clone(),
        };
        Model::from_urdf_str_with(&xml, &spec)
            .with_context(|| format!("loading {}", self.urdf.display()))
    }
}

/// The examples at the end of `--help` (parsed by the CLI's tests).
const INVERSE_DYNAMICS_EXAMPLES: &str = "Examples:\n  echo 0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0 | tomp inverse-dynamics --urdf fixtures/robots/ur5e.urdf --payload-mass 2\n";

/// `tomp inverse-dynamics`.
#[derive(clap::Args, Debug)]
#[command(after_help = INVERSE_DYNAMICS_EXAMPLES)]
pub struct InverseDynamicsArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Payload mass in kg.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    payload_mass: f64,
    /// Payload centre of mass in the tip link's frame, metres: X,Y,Z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    payload_com: Option<[f64; 3]>,
    /// Leave friction out.
    #[arg(long)]
    no_friction: bool,
}

/// A comma-separated joint vector parsed as one value (clap would treat a bare `Vec` as a list
/// of separate arguments).
pub type JointList = Vec<f64>;

/// Parses `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v = parse_list(s)?;
    v.try_into()
        .map_err(|v: Vec<f64>| format!("{s:?}: 3 numbers expected, got {}", v.len()))
}

/// Parses a comma-separated list of finite numbers.
pub fn parse_list(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|t| {
            let x: f64 = t
                .trim()
                .parse()
                .map_err(|_| format!("{t:?} is not a number"))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("{t:?} is not finite"))
            }
        })
        .collect()
}

/// Builds the payload from CLI values.
pub fn payload(mass: f64, com: Option<[f64; 3]>) -> Result<Payload> {
    if !(mass.is_finite() && mass >= 0.0) {
        bail!("payload mass {mass} kg: must be finite and >= 0");
    }
    let c = com.unwrap_or([0.0; 3]);
    Ok(Payload::point_mass(
        mass,
        nalgebra::Vector3::new(c[0], c[1], c[2]),
    ))
}

/// Runs `tomp inverse-dynamics`: CSV rows `q..., qd..., qdd...` on stdin, torques on stdout.
pub fn run_inverse_dynamics(a: &InverseDynamicsArgs) -> Result<()> {
    let mut model = a.robot.load()?;
    model.set_payload(&payload(a.payload_mass, a.payload_com)?)?;
    if a.no_friction {
        model.set_friction(Friction::Off)?;
    }
    let n = model.nv;
    let mut data = Data::new(&model);
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut row = Vec::with_capacity(3 * n);
    for (lineno, line) in stdin.lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        row.clear();
        for (k, f) in t.split(',').enumerate() {
            let x: f64 = f.trim().parse().map_err(|_| {
                anyhow::anyhow!(
                    "stdin line {}: field {} ({f:?}) is not a number",
                    lineno + 1,
                    k + 1
                )
            })?;
            if !x.is_finite() {
                bail!("stdin line {}: field {} is not finite", lineno + 1, k + 1);
            }
            row.push(x);
        }
        if row.len() != 3 * n {
            bail!(
                "stdin line {}: {} values, expected {} (q, qd, qdd for {} joints)",
                lineno + 1,
                row.len(),
                3 * n,
                n
            );
        }
        let tau = tomp_dynamics::rnea(&model, &mut data, &row[..n], &row[n..2 * n], &row[2 * n..]);
        let txt: Vec<String> = tau.iter().map(|x| format!("{x:e}")).collect();
        writeln!(out, "{}", txt.join(","))?;
    }
    out.flush()?;
    Ok(())
}

/// The examples at the end of `--help` (parsed by the CLI's tests).
const INFO_EXAMPLES: &str = "Examples:\n  tomp robot info --urdf fixtures/robots/ur5e.urdf\n  tomp robot info --urdf fixtures/robots/franka_panda_dh.urdf --tip panda_link8\n";

/// `tomp robot info`.
#[derive(clap::Args, Debug)]
#[command(after_help = INFO_EXAMPLES)]
pub struct InfoArgs {
    #[command(flatten)]
    robot: RobotArgs,
}

/// Runs `tomp robot info`.
pub fn run_info(a: &InfoArgs) -> Result<()> {
    let model = a.robot.load()?;
    let deg = |x: f64| x.to_degrees();
    println!(
        "robot {}: {} joints, chain {} -> {}",
        model.name, model.nv, model.base_link, model.tip_link
    );
    println!(
        "{:<3} {:<18} {:<10} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>9}",
        "#",
        "joint",
        "kind",
        "lower",
        "upper",
        "vel/s",
        "effort",
        "viscous",
        "coulomb",
        "armature",
        "mass kg"
    );
    for j in 0..model.nv {
        let (lo, hi, v) = match model.joint_kinds[j] {
            tomp_dynamics::JointKind::Prismatic => {
                (model.lower[j], model.upper[j], model.velocity_limit[j])
            }
            _ => (
                deg(model.lower[j]),
                deg(model.upper[j]),
                deg(model.velocity_limit[j]),
            ),
        };
        println!(
            "{:<3} {:<18} {:<10} {:>9.2} {:>9.2} {:>9.2} {:>9.3} {:>8.4} {:>8.4} {:>8.4} {:>9.4}",
            j + 1,
            model.joint_names[j],
            format!("{:?}", model.joint_kinds[j]).to_lowercase(),
            lo,
            hi,
            v,
            model.effort_limit[j],
            model.viscous[j],
            model.coulomb[j],
            model.armature[j],
            model.body_mass(j)
        );
    }
    println!("(revolute limits in deg and deg/s, prismatic in m and m/s; effort in N m or N)");
    println!(
        "moving mass {:.4} kg (bodies moved by the joints, payload included)",
        model.total_mass()
    );
    let t = model.tool_placement();
    println!(
        "payload frame: tip link {} (payload centre of mass given in this frame); tool placement in the last joint frame: xyz {:.4?} rpy {:.4?}",
        model.tip_link,
        t.translation.vector.as_slice(),
        t.rotation.euler_angles()
    );
    Ok(())
}
