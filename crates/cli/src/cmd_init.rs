//! `tomp init`: a working demo scenario for the user's own robot, from its URDF alone
//! (the logic is `tomp_pipeline::init`).

use anyhow::{Context, Result, bail};
use std::path::{Component, Path, PathBuf};
use tomp_active::IkSolver;
use tomp_pipeline::init::{InitOptions, init_scenario};

/// The examples at the end of `--help` (parsed by the CLI's tests).
const INIT_EXAMPLES: &str = "Examples:\n  tomp init --urdf my_arm.urdf --out cell.toml\n  tomp init --urdf my_arm.urdf --tip tool0 --payload-max 5 --out cell.toml\n";

/// `tomp init`.
#[derive(clap::Args, Debug)]
#[command(after_help = INIT_EXAMPLES)]
pub struct InitArgs {
    /// The robot's URDF file.
    #[arg(long)]
    pub urdf: PathBuf,
    /// Tip link of the chain: the frame the boxes give poses of, where the payload sits (default:
    /// the URDF's unique leaf, `tool0` among leaves after the last joint).
    #[arg(long)]
    pub tip: Option<String>,
    /// Base link of the chain: the frame of the boxes (default: the URDF's root link).
    #[arg(long)]
    pub base: Option<String>,
    /// Heaviest payload, kg (default: a third of what the arm holds against gravity at the boxes).
    #[arg(long)]
    pub payload_max: Option<f64>,
    /// Grid points per box axis (2: the corners, 8 poses per box).
    #[arg(long, default_value_t = 2)]
    pub grid: usize,
    /// Payload masses, 2 (0 and the heaviest) or 3 (also half of it).
    #[arg(long, default_value_t = 3)]
    pub masses: usize,
    /// Scenario name (default: the robot's name and `_cell`).
    #[arg(long)]
    pub name: Option<String>,
    /// The scenario file to write.
    #[arg(long, default_value = "cell.toml")]
    pub out: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// `to` as seen from the folder `from` (both made absolute): a relative path where they share a
/// root, else `to` absolute.
fn relative(from: &Path, to: &Path) -> PathBuf {
    let (Ok(from), Ok(to)) = (std::path::absolute(from), std::path::absolute(to)) else {
        return to.to_path_buf();
    };
    fn clean(p: &Path) -> Vec<Component<'_>> {
        let mut v: Vec<Component> = Vec::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir if matches!(v.last(), Some(Component::Normal(_))) => {
                    v.pop();
                }
                c => v.push(c),
            }
        }
        v
    }
    let (f, t) = (clean(&from), clean(&to));
    if f.first() != t.first() {
        return to;
    }
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c.as_os_str());
    }
    out
}

/// Runs `tomp init`.
pub fn run(a: &InitArgs) -> Result<()> {
    if a.out.exists() && !a.force {
        bail!("{} exists; pass --force to overwrite it", a.out.display());
    }
    let urdf = std::fs::read_to_string(&a.urdf)
        .with_context(|| format!("reading {}", a.urdf.display()))?;
    let out_dir = a
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let label = relative(out_dir, &a.urdf);
    let opts = InitOptions {
        urdf_label: label.to_string_lossy().into_owned(),
        base: a.base.clone(),
        tip: a.tip.clone(),
        payload_max: a.payload_max,
        grid: a.grid,
        masses: a.masses,
        name: a.name.clone(),
    };
    let r =
        init_scenario(&urdf, &opts).with_context(|| format!("tomp init {}", a.urdf.display()))?;
    let m = &r.model;
    println!(
        "robot `{}`: {} joints, chain `{}` -> `{}`, {:.2} kg moving",
        m.name,
        m.nv,
        m.base_link,
        m.tip_link,
        m.total_mass()
    );
    match r.detection.solver {
        IkSolver::Opw => {
            println!("inverse kinematics: opw (ortho-parallel with a spherical wrist)")
        }
        IkSolver::Ur => println!(
            "inverse kinematics: ur (UR-shaped; not OPW: {})",
            r.detection.not_opw.as_deref().unwrap_or("-")
        ),
        IkSolver::Numeric => {
            println!(
                "inverse kinematics: numeric (not OPW: {}; not UR: {})",
                r.detection.not_opw.as_deref().unwrap_or("-"),
                r.detection.not_ur.as_deref().unwrap_or("-")
            );
            if let Some(seed) = r
                .scenario
                .robot
                .numeric
                .as_ref()
                .and_then(|n| n.seed.as_ref())
            {
                println!(
                    "    seed at the pick box's centre (deg): [{}]{}",
                    seed.iter()
                        .map(|x| format!("{:.1}", x.to_degrees()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    if r.hold.is_empty() {
                        String::new()
                    } else {
                        format!("; held: {}", r.hold.join(", "))
                    }
                );
            }
        }
    }
    let c = &r.cell;
    println!(
        "boxes: {:.0} cm cubes at {:?} and {:?} m, tool rpy {:?} deg (candidate cells checked: {})",
        c.size * 100.0,
        c.centres[0],
        c.centres[1],
        c.rpy_deg,
        r.tally.tried
    );
    println!("check: {}", r.check);
    println!("payloads: {:?} kg ({})", r.payload.masses, r.payload.reason);
    for n in &r.notes {
        println!("note: {n}");
    }
    std::fs::write(&a.out, &r.toml).with_context(|| format!("writing {}", a.out.display()))?;
    println!(
        "wrote {}; next: tomp demo --scenario {} --out out/{}",
        a.out.display(),
        a.out.display(),
        r.scenario.name
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::relative;
    use std::path::{Path, PathBuf};

    #[test]
    fn paths_relative_to_the_scenario_folder() {
        assert_eq!(
            relative(Path::new("/a/b"), Path::new("/a/c/r.urdf")),
            PathBuf::from("../c/r.urdf")
        );
        assert_eq!(
            relative(Path::new("/a/b"), Path::new("/a/b/r.urdf")),
            PathBuf::from("r.urdf")
        );
        assert_eq!(
            relative(Path::new("/a/b/./c/.."), Path::new("/x.urdf")),
            PathBuf::from("../../x.urdf")
        );
    }
}
