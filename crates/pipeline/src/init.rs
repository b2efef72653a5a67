//! `tomp init`: a working demo scenario for any serial arm, from its URDF alone.
//!
//! [`init_scenario`] checks that the URDF has what tomp needs (position, velocity and torque limits on
//! every joint, no continuous joint, an inertia on every moving body, no `<mimic>` on the chain), picks
//! the inverse kinematics that fits the geometry ([`tomp_active::detect_ik`]: OPW, else UR, else
//! numeric with a seed from [`tomp_active::find_seed`], and for a chain with more than six joints the
//! held redundancy joints), places two boxes either side of the base, chooses the payloads and writes
//! the scenario as commented TOML.
//!
//! ## Box placement
//! With `R` the chain's reach ([`tomp_active::detect::reach`]) and `h` the shoulder height, candidate
//! cells are two equal cubes mirrored about the base's x-z plane: centres at a horizontal distance
//! `r ∈ {0.45, 0.55, 0.35, 0.65, 0.25} R` from the base axis, at `±φ` with
//! `φ ∈ {45, 30, 60, 90, 20}` deg from x, at heights `h + {0, -0.15, 0.15, -0.3, 0.3} R`, edges from
//! `0.15 R` down to `0.06 R` ([`SIZES`]), above the base plane, clear of the base axis, the centres
//! at least [`MIN_SEPARATION`] edges apart; tool z along -z of the base (`rpy = [180, 0, yaw]`, yaw in 0, 90, 180, 270 deg), tool z along
//! +x only when no cell works with the tool down. Each candidate is checked through the scenario's own
//! code path, [`tomp_active::build_pools_as`] (what `tomp sample` runs), on a 3 x 3 x 3 check grid
//! per box (the corners of the demo grid included) for every IK branch (the eight configurations of
//! an analytic solver; the seed found at the first box's centre for the numeric one): every pose must
//! be reached within the joint limits, at least [`MIN_LIMIT_MARGIN`] from them, with the Jacobian's
//! conditioning at least [`MIN_CONDITIONING`] (away from singularities), and the arm must hold the
//! payload against gravity there. Candidates go in order of preference (the middle of each list
//! first); the first with full marks ([`GOOD_LIMIT_MARGIN`] and
//! [`tomp_active::detect::GOOD_CONDITIONING`]) wins, else the best-scoring one that passed at the
//! largest size that has one. Last, the demo grid itself is solved again through the written file.
//!
//! ## Payload
//! Without `--payload-max`, the heaviest payload is a third of the smallest static capacity over the
//! check grid poses (the largest point mass at the tip frame's origin whose weight every joint holds
//! within `torque_scale` of its torque limit, from the model's gravity torques), rounded down to one
//! significant digit; 1 kg where the payload's weight loads no joint (the capacity is unbounded).
//! With `--payload-max` the cell must hold 1.5 times that payload statically.

use crate::error::{Context, PipelineError, Result, bail};
use crate::scenario::{PayloadSpec, PipelineFile, RobotFile, Scenario};
use tomp_active::detect::{
    self, GOOD_CONDITIONING, IkDetection, SeedChoice, conditioning, free_joints, limit_margin,
};
use tomp_active::select::VarianceKind;
use tomp_active::{
    Combine, ConfigSpec, ElbowSpec, NumericSpec, OrientationSpec, RegionSpec, ShoulderSpec,
    WristSpec,
};
use tomp_active::{IkSolver, RejectReason, SelectionConfig, build_pools_as};
use tomp_dynamics::ik::{Configuration, Elbow, Shoulder, Wrist};
use tomp_dynamics::{ChainSpec, Data, DynamicsError, JointKind, Model, Payload, gravity};

mod scenario_text;
mod search;

use scenario_text::{degrees, write_toml};
use search::Search;
pub use search::choose_hold;

/// Box edges tried, as shares of the reach `R`, largest first.
pub const SIZES: [f64; 4] = [0.15, 0.12, 0.09, 0.06];
/// Horizontal distances of the box centres from the base axis tried, shares of `R`, preferred first.
pub const RADII: [f64; 5] = [0.45, 0.55, 0.35, 0.65, 0.25];
/// Azimuths of the box centres from the base x axis tried (one box at `-φ`, one at `+φ`), deg.
pub const AZIMUTHS_DEG: [f64; 5] = [45.0, 30.0, 60.0, 90.0, 20.0];
/// Heights of the box centres tried, shares of `R` above (below) the shoulder.
pub const HEIGHTS: [f64; 5] = [0.0, -0.15, 0.15, -0.3, 0.3];
/// Smallest distance between the box centres, in box edges: the motion between the boxes is long
/// against a box, so that the 2 x 2 x 2 grid's corners describe every motion between the boxes well
/// (measured with `tomp demo` on the iiwa 14, 60 test queries: 14 cm boxes 2.9 edges apart, 4.5 %
/// mean sub-optimality and 56 learned plans; 4.2 edges apart, 46 learned; 5.6 edges apart, 0.0 % and
/// 60 learned; 10 cm boxes 5.9 edges apart, 0.0 % and 60 learned; the UR5e demo fixture's boxes, 2
/// edges apart, 5.7 %).
pub const MIN_SEPARATION: f64 = 5.5;
/// Smallest accepted distance of any grid pose's joint from its limits, rad.
pub const MIN_LIMIT_MARGIN: f64 = 0.15;
/// Distance from the limits with full marks, rad.
pub const GOOD_LIMIT_MARGIN: f64 = 0.5;
/// Smallest accepted conditioning of any grid pose ([`tomp_active::detect::conditioning`]).
pub const MIN_CONDITIONING: f64 = 0.03;
/// Grid points per axis of the check grid.
pub const CHECK_GRID: usize = 3;
/// Torque scale of the ground truth written in `[generate]` (3 % below the limits).
pub const TORQUE_SCALE: f64 = 0.97;
/// Share of the static payload capacity taken as the default heaviest payload.
pub const PAYLOAD_SHARE: f64 = 1.0 / 3.0;

/// What `tomp init` is asked for.
#[derive(Clone, Debug)]
pub struct InitOptions {
    /// The URDF path as the scenario names it (relative to the scenario file's folder, or absolute).
    pub urdf_label: String,
    /// Chain base link (default: the URDF's root).
    pub base: Option<String>,
    /// Chain tip link (default: the URDF's unique leaf, `tool0` among leaves after the last joint).
    pub tip: Option<String>,
    /// Heaviest payload, kg (default: chosen from the dynamics, see the module documentation).
    pub payload_max: Option<f64>,
    /// Grid points per box axis of the demo grid (default 2: the corners).
    pub grid: usize,
    /// Payload masses, 2 or 3 (default 3: 0, half and the heaviest).
    pub masses: usize,
    /// Scenario name (default: the robot's name and `_cell`).
    pub name: Option<String>,
}

impl Default for InitOptions {
    fn default() -> Self {
        Self {
            urdf_label: String::new(),
            base: None,
            tip: None,
            payload_max: None,
            grid: 2,
            masses: 3,
            name: None,
        }
    }
}

/// The inverse-kinematics branch of a cell.
#[derive(Clone, Debug, PartialEq)]
pub enum Branch {
    /// An analytic solver's configuration.
    Analytic(ConfigSpec),
    /// The numeric solver's seed (found at the first box's centre).
    Numeric(SeedChoice),
}

impl Branch {
    /// `front/up/noflip`, or `the seed's branch`.
    pub fn describe(&self) -> String {
        match self {
            Branch::Analytic(c) => config_name(c),
            Branch::Numeric(_) => "of the seed".into(),
        }
    }
}

/// Why candidate cells failed, counted over the whole search.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Candidate cells (positions, sizes, orientations and branches) checked.
    pub tried: usize,
    /// A grid pose out of reach of the branch (or no seed reaches the first box's centre).
    pub unreachable: usize,
    /// A grid pose whose solution crosses a joint limit.
    pub out_of_limits: usize,
    /// Every pose within the limits, one closer than [`MIN_LIMIT_MARGIN`].
    pub near_limit: usize,
    /// Every pose away from the limits, one near a singularity (conditioning under
    /// [`MIN_CONDITIONING`]).
    pub near_singular: usize,
    /// The arm does not hold the payload (or itself) against gravity at a pose.
    pub too_heavy: usize,
}

impl Tally {
    fn explain(&self) -> String {
        format!(
            "{} candidate cells checked: {} with a pose out of reach, {} with a pose outside the joint \
             limits, {} closer than {MIN_LIMIT_MARGIN} rad to a limit, {} near a singularity \
             (conditioning < {MIN_CONDITIONING}), {} where the arm cannot hold the payload against \
             gravity",
            self.tried,
            self.unreachable,
            self.out_of_limits,
            self.near_limit,
            self.near_singular,
            self.too_heavy
        )
    }
}

/// The chosen cell and its measures.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Box edge, m.
    pub size: f64,
    /// Box centres (pick, place), m, base frame.
    pub centres: [[f64; 3]; 2],
    /// Tool orientation, URDF roll-pitch-yaw, deg.
    pub rpy_deg: [f64; 3],
    /// Horizontal distance of the centres from the base axis, share of the reach.
    pub radius_share: f64,
    /// Azimuth of the centres, deg (pick at `-`, place at `+`).
    pub azimuth_deg: f64,
    /// Height of the centres above the shoulder, share of the reach.
    pub height_share: f64,
    /// The IK branch.
    pub branch: Branch,
    /// Smallest distance of a joint from its limits over the check grid, rad.
    pub limit_margin: f64,
    /// Smallest conditioning over the check grid.
    pub conditioning: f64,
    /// Static payload capacity over the check grid, kg (infinite: the payload loads no joint).
    pub capacity: f64,
    /// Score in `[0, 1]` (1: full marks).
    pub score: f64,
}

/// How the heaviest payload was chosen.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadChoice {
    /// The masses written, kg.
    pub masses: Vec<f64>,
    /// The static capacity at the boxes, kg.
    pub capacity: f64,
    /// One sentence: how.
    pub reason: String,
}

/// What `tomp init` wrote and found.
#[derive(Clone, Debug)]
pub struct InitReport {
    /// The scenario file's text (commented TOML).
    pub toml: String,
    /// The scenario, parsed back from the text.
    pub scenario: Scenario,
    /// The robot.
    pub model: Model,
    /// Which IK solver and why.
    pub detection: IkDetection,
    /// Joints held (numeric solver on a chain of more than six joints).
    pub hold: Vec<String>,
    /// The chosen cell.
    pub cell: Cell,
    /// The payloads.
    pub payload: PayloadChoice,
    /// The check of the written file: every demo grid pose, as `tomp sample` solves it.
    pub check: String,
    /// The search's failure counts.
    pub tally: Tally,
    /// Things worth knowing (ignored `<mimic>` tags off the chain, ...).
    pub notes: Vec<String>,
}

/// Checks that `model` (loaded from `urdf`) has what tomp needs; returns notes on what it ignores.
pub fn check_robot(model: &Model, urdf: &str) -> Result<Vec<String>> {
    let mut notes = Vec::new();
    if model.nv < 6 {
        bail!(
            "the chain `{}` -> `{}` has {} joints: tomp plans between full tool poses (position and \
             orientation), which needs at least 6; name another --tip or --base",
            model.base_link,
            model.tip_link,
            model.nv
        );
    }
    for j in 0..model.nv {
        let name = &model.joint_names[j];
        if model.joint_kinds[j] == JointKind::Continuous {
            bail!(
                "joint `{name}` is continuous: tomp needs a position range for every joint (the optimal \
                 planner keeps each joint inside it); give it one in the URDF: type=\"revolute\" with \
                 <limit lower=\"-6.283\" upper=\"6.283\" effort=\"..\" velocity=\"..\"/> for a turn \
                 either way, or your controller's range"
            );
        }
        let (lo, hi) = (model.lower[j], model.upper[j]);
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            bail!(
                "joint `{name}` has no position range (lower = {lo}, upper = {hi}): its <limit lower upper> \
                 is missing or empty; tomp needs every joint's range"
            );
        }
        let v = model.velocity_limit[j];
        if !(v.is_finite() && v > 0.0) {
            bail!(
                "joint `{name}` has no velocity limit (<limit velocity=\"{v}\">): tomp needs every \
                 joint's speed limit, rad/s"
            );
        }
        let e = model.effort_limit[j];
        if !(e.is_finite() && e > 0.0) {
            bail!(
                "joint `{name}` has no torque limit (<limit effort=\"{e}\">): tomp plans against the \
                 motors' torque limits; write each joint's peak torque, N m"
            );
        }
    }
    // every joint must move some inertia (a body of zero mass and inertia makes M(q) singular)
    let mut data = Data::new(model);
    let q: Vec<f64> = (0..model.nv).map(|j| detect::mid_range(model, j)).collect();
    let mut diag = vec![0.0; model.nv];
    tomp_dynamics::mass_matrix_diagonal(model, &mut data, &q, &mut diag);
    for (j, d) in diag.iter().enumerate() {
        if !(d.is_finite() && *d > 1e-9) {
            bail!(
                "joint `{}` moves no inertia (M_jj = {d:e} kg m^2 with every joint in the middle of its \
                 range): the links after it have zero mass and inertia in the URDF; tomp needs each \
                 moving link's <inertial> (mass, centre of mass, inertia tensor)",
                model.joint_names[j]
            );
        }
    }
    let mimic = mimic_joints(urdf);
    if let Some(m) = mimic.iter().find(|m| model.joint_names.contains(m)) {
        bail!(
            "joint `{m}` on the chain has a <mimic> tag, which tomp ignores: it would be planned as an \
             independent joint; choose a chain without it (--tip, --base)"
        );
    }
    if !mimic.is_empty() {
        notes.push(format!(
            "<mimic> on {} (off the chain): ignored; those joints are held at 0 and their links added to \
             the body they hang from",
            mimic.join(", ")
        ));
    }
    if model
        .coulomb
        .iter()
        .chain(&model.viscous)
        .all(|&f| f == 0.0)
    {
        notes.push(
            "no <dynamics damping friction> on any joint: the plans assume no friction".to_string(),
        );
    }
    Ok(notes)
}

/// Names of the `<joint>` elements with a `<mimic>` child (a plain text scan).
fn mimic_joints(urdf: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = urdf;
    while let Some(i) = rest.find("<joint") {
        rest = &rest[i + 6..];
        let end = rest.find("</joint>").unwrap_or(rest.len());
        let tag_end = rest.find('>').unwrap_or(rest.len());
        let body = &rest[..end];
        if body.contains("<mimic")
            && let Some(n) = rest[..tag_end].find("name=")
        {
            let s = &rest[n + 5..tag_end];
            let quote = s.chars().next().unwrap_or('"');
            if let Some(v) = s[1..].split(quote).next() {
                out.push(v.to_string());
            }
        }
        rest = &rest[end.min(rest.len())..];
    }
    out
}

fn config_name(c: &ConfigSpec) -> String {
    let s = match c.shoulder {
        ShoulderSpec::Front => "front",
        ShoulderSpec::Back => "back",
    };
    let e = match c.elbow {
        ElbowSpec::Up => "up",
        ElbowSpec::Down => "down",
    };
    let w = match c.wrist {
        WristSpec::NoFlip => "noflip",
        WristSpec::Flip => "flip",
    };
    format!("{s}/{e}/{w}")
}

fn round_to(x: f64, step: f64) -> f64 {
    let r = (x / step).round() * step;
    // print as the short decimal it is
    format!("{r:.6}").parse().unwrap_or(r)
}

/// Static payload capacity at `qs`, kg (see the module documentation); negative where the arm does
/// not hold itself.
fn capacity(model: &Model, qs: &[&[f64]], com: [f64; 3]) -> Result<f64> {
    let mut loaded = model.clone();
    loaded.set_payload(&Payload::point_mass(
        1.0,
        nalgebra::Vector3::new(com[0], com[1], com[2]),
    ))?;
    let mut d0 = Data::new(model);
    let mut d1 = Data::new(model);
    let mut cap = f64::INFINITY;
    for q in qs {
        let g0 = gravity(model, &mut d0, q).to_vec();
        let g1 = gravity(&loaded, &mut d1, q);
        for j in 0..model.nv {
            let per_kg = (g1[j] - g0[j]).abs();
            let room = TORQUE_SCALE * model.effort_limit[j] - g0[j].abs();
            if room < 0.0 {
                return Ok(-1.0);
            }
            if per_kg > 1e-9 {
                cap = cap.min(room / per_kg);
            }
        }
    }
    Ok(cap)
}

/// Rounds down to one significant digit (3.7 -> 3, 13 -> 10, 0.47 -> 0.4).
fn floor_one_digit(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 0.0;
    }
    let k = 10f64.powf(x.log10().floor());
    round_to((x / k).floor() * k, k / 100.0)
}

/// Writes a demo scenario for the robot of `urdf` (see the module documentation).
pub fn init_scenario(urdf: &str, opts: &InitOptions) -> Result<InitReport> {
    if !(2..=3).contains(&opts.masses) {
        bail!("masses = {}: tomp init writes 2 or 3 payloads", opts.masses);
    }
    if !(1..=10).contains(&opts.grid) {
        bail!("grid = {}: 1 to 10 points per box axis", opts.grid);
    }
    if let Some(m) = opts.payload_max
        && !(m.is_finite() && m > 0.0)
    {
        bail!("--payload-max {m} kg: must be finite and > 0");
    }
    let spec = ChainSpec {
        base: opts.base.clone(),
        tip: opts.tip.clone(),
    };
    let model = Model::from_urdf_str_with(urdf, &spec).map_err(|e| match e {
        DynamicsError::MissingInertia { joint, link } => PipelineError::Invalid(format!(
            "link `{link}` (moved by joint `{joint}`) has no <inertial>: tomp computes every motor's \
             torque from the links' masses, centres of mass and inertia tensors, so each moving link \
             needs one (a CAD export or the vendor's data sheet has them)"
        )),
        DynamicsError::AmbiguousTip { base, candidates } => PipelineError::Invalid(format!(
            "the URDF has several leaves below `{base}` behind different joints ({}): name the \
             chain's tip with --tip (the tool flange, or the tool centre point's link)",
            candidates.join(", ")
        )),
        DynamicsError::MultipleRoots { roots } => PipelineError::Invalid(format!(
            "the URDF has several root links ({}): name the chain's base with --base",
            roots.join(", ")
        )),
        other => PipelineError::Invalid(format!("robot model: {other}")),
    })?;
    let mut notes = check_robot(&model, urdf)?;
    let detection = detect::detect_ik(&model);
    let hold = if detection.solver == IkSolver::Numeric {
        choose_hold(&model)
    } else {
        vec![]
    };
    let reach = detect::reach(&model);
    let mut search = Search {
        model: &model,
        opts,
        ik: detection.solver,
        free: free_joints(model.nv, &hold),
        hold: hold.clone(),
        reach,
        data: Data::new(&model),
        tally: Tally::default(),
        needed_capacity: opts.payload_max.map_or(0.0, |m| 1.5 * m),
    };
    let Some(cell) = search.run()? else {
        bail!(
            "no reachable pair of boxes for `{}` (reach {reach:.3} m from joint 2, {} IK{}): {}",
            model.name,
            detection.solver.as_str(),
            if hold.is_empty() {
                String::new()
            } else {
                format!(
                    ", {} held",
                    hold.iter()
                        .map(|&j| model.joint_names[j].as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
            search.tally.explain()
        );
    };
    let tally = search.tally.clone();

    // payloads
    let payload = choose_payload(&cell, opts);
    let hold_names: Vec<String> = hold.iter().map(|&j| model.joint_names[j].clone()).collect();
    let toml = write_toml(
        &model,
        opts,
        &detection,
        &hold_names,
        &cell,
        &payload,
        reach,
        &tally,
    );
    // read back and check exactly as `tomp sample` / `tomp demo` will
    let scenario = Scenario::from_toml_str(&toml).context("the written scenario")?;
    let _: PipelineFile =
        toml::from_str(&toml).context("the written scenario's pipeline sections")?;
    let pools = build_pools_as::<Vec<f64>>(&scenario, &model, &opts.urdf_label)
        .context("the written scenario's pools")?;
    let poses: usize = pools.regions.iter().map(|r| r.tried).sum();
    for r in &pools.regions {
        if !r.rejected.is_empty() {
            bail!(
                "internal: region `{}` of the written scenario leaves out {} of {} poses",
                r.name,
                r.rejected.len(),
                r.tried
            );
        }
    }
    let spans: Vec<String> = pools
        .regions
        .iter()
        .map(|r| format!("{} [{}]", r.name, degrees(&r.joint_span)))
        .collect();
    let check = format!(
        "every one of the {poses} grid poses reachable in configuration {} within the joint limits \
         (at least {:.2} rad inside them on the {CHECK_GRID}x{CHECK_GRID}x{CHECK_GRID} check grid, \
         conditioning >= {:.3}); joint spans (deg) {}",
        match &cell.branch {
            Branch::Analytic(c) => format!("{} ({})", config_name(c), detection.solver.as_str()),
            Branch::Numeric(_) => format!(
                "of the seed (numeric{})",
                if hold_names.is_empty() {
                    String::new()
                } else {
                    format!(", {} held", hold_names.join(", "))
                }
            ),
        },
        cell.limit_margin,
        cell.conditioning,
        spans.join(", ")
    );
    if detection.solver == IkSolver::Numeric && model.nv == 6 {
        notes.push(
            "a 6-joint arm that is neither OPW nor UR-shaped: the numeric IK follows the seed's branch"
                .into(),
        );
    }
    Ok(InitReport {
        toml,
        scenario,
        model: model.clone(),
        detection,
        hold: hold_names,
        cell,
        payload,
        check,
        tally,
        notes,
    })
}

fn choose_payload(cell: &Cell, opts: &InitOptions) -> PayloadChoice {
    let (max, reason) = match opts.payload_max {
        Some(m) => (
            m,
            format!(
                "--payload-max {m} kg (the arm holds {:.3} kg against gravity at every box pose, within \
                 {TORQUE_SCALE} of its torque limits)",
                cell.capacity
            ),
        ),
        None if cell.capacity.is_finite() => {
            let m = floor_one_digit(PAYLOAD_SHARE * cell.capacity);
            if m > 0.0 {
                (
                    m,
                    format!(
                        "a third of what the arm holds against gravity at the boxes ({:.3} kg at the \
                         weakest pose, every joint within {TORQUE_SCALE} of its torque limit), rounded \
                         down",
                        cell.capacity
                    ),
                )
            } else {
                (
                    1.0,
                    format!(
                        "1 kg: a third of the arm's static capacity at the boxes ({:.3} kg) rounds to 0",
                        cell.capacity
                    ),
                )
            }
        }
        None => (
            1.0,
            "1 kg: the payload's weight loads no joint at the boxes (all axes vertical), so the \
             dynamics give no static bound"
                .to_string(),
        ),
    };
    let masses = if opts.masses == 3 {
        vec![0.0, round_to(0.5 * max, 1e-6), max]
    } else {
        vec![0.0, max]
    };
    PayloadChoice {
        masses,
        capacity: cell.capacity,
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    fn fixture(name: &str) -> String {
        std::fs::read_to_string(root().join("fixtures/robots").join(name)).unwrap()
    }

    fn iiwa() -> Option<String> {
        let p = root().join("../shared/refs/urdf/iiwa14_no_collision.urdf");
        if !p.exists() {
            eprintln!("skipping the iiwa: {} not found", p.display());
            return None;
        }
        Some(std::fs::read_to_string(p).unwrap())
    }

    fn opts(label: &str) -> InitOptions {
        InitOptions {
            urdf_label: label.into(),
            ..InitOptions::default()
        }
    }

    #[test]
    fn every_fixture_gets_a_cell_with_the_ik_its_geometry_has() {
        for (file, ik) in [
            ("irb1100_4_058.urdf", IkSolver::Opw),
            ("ur5e.urdf", IkSolver::Ur),
            ("franka_panda_dh.urdf", IkSolver::Numeric),
        ] {
            let r = init_scenario(&fixture(file), &opts(file)).unwrap();
            eprintln!("{file}: {}\n{}", r.check, r.toml);
            assert_eq!(r.detection.solver, ik, "{file}");
            assert_eq!(r.scenario.robot.ik, ik);
            assert!(
                r.check.starts_with("every one of the 16 grid poses"),
                "{}",
                r.check
            );
            assert_eq!(r.payload.masses.len(), 3);
            assert_eq!(r.payload.masses[0], 0.0);
            assert!(r.payload.masses[2] > 0.0);
            // every key commented: each non-blank, non-section line follows a comment line
            let lines: Vec<&str> = r.toml.lines().collect();
            for (i, l) in lines.iter().enumerate() {
                if l.contains(" = ") && !l.starts_with('#') {
                    assert!(
                        lines[i - 1].starts_with('#'),
                        "{file}: `{l}` has no comment"
                    );
                }
            }
        }
    }

    #[test]
    fn the_iiwa_holds_joint_3_and_gets_a_seed() {
        let Some(urdf) = iiwa() else { return };
        let r = init_scenario(&urdf, &opts("iiwa.urdf")).unwrap();
        eprintln!("{}\n{}", r.check, r.toml);
        assert_eq!(r.detection.solver, IkSolver::Numeric);
        assert_eq!(r.hold, vec!["iiwa_joint_3".to_string()]);
        let n = r.scenario.robot.numeric.as_ref().unwrap();
        assert_eq!(n.seed.as_ref().unwrap().len(), 7);
        // without the seed, the scenario finds the same one
        let text = r
            .toml
            .lines()
            .filter(|l| !l.starts_with("seed = "))
            .collect::<Vec<_>>()
            .join("\n");
        let sc = Scenario::from_toml_str(&text).unwrap();
        let mut a = tomp_active::PoseSolver::new(&sc, &r.model).unwrap();
        let mut b = tomp_active::PoseSolver::new(&r.scenario, &r.model).unwrap();
        let pose = r.scenario.regions[1].centre_pose();
        let (qa, qb) = (a.solve(&pose, None).unwrap(), b.solve(&pose, None).unwrap());
        match (qa, qb) {
            (tomp_active::PoseOutcome::Solved(x), tomp_active::PoseOutcome::Solved(y)) => {
                for (u, v) in x.iter().zip(&y) {
                    assert!((u - v).abs() < 1e-6, "{x:?} vs {y:?}");
                }
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn what_tomp_needs_is_named_when_missing() {
        let ur = fixture("ur5e.urdf");
        // no limits on a joint
        let no_limit = ur.replacen(
            "<limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" effort=\"150\" velocity=\"3.141592653589793\"/>",
            "",
            1,
        );
        assert_ne!(
            no_limit, ur,
            "the fixture's first <limit> changed; update the test"
        );
        let e = init_scenario(&no_limit, &opts("x"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no position range"), "{e}");
        // a continuous joint
        let cont = ur.replacen("type=\"revolute\"", "type=\"continuous\"", 1);
        let e = init_scenario(&cont, &opts("x")).unwrap_err().to_string();
        assert!(e.contains("continuous") && e.contains("range"), "{e}");
        // no inertia on a moving link
        let start = ur.find("<link name=\"wrist_3_link\"").unwrap();
        let a = start + ur[start..].find("<inertial>").unwrap();
        let b = a + ur[a..].find("</inertial>").unwrap() + "</inertial>".len();
        let no_inertia = format!("{}{}", &ur[..a], &ur[b..]);
        let e = init_scenario(&no_inertia, &opts("x"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("<inertial>") && e.contains("wrist_3_link"),
            "{e}"
        );
        // a payload the arm cannot hold anywhere: no box, every failed check counted
        let o = InitOptions {
            payload_max: Some(1e4),
            ..opts("x")
        };
        let e = init_scenario(&ur, &o).unwrap_err().to_string();
        assert!(
            e.contains("no reachable pair of boxes") && e.contains("cannot hold the payload"),
            "{e}"
        );
    }

    #[test]
    fn small_helpers() {
        assert_eq!(floor_one_digit(3.7), 3.0);
        assert_eq!(floor_one_digit(13.0), 10.0);
        assert_eq!(floor_one_digit(0.47), 0.4);
        let urdf = r#"<robot><joint name="a" type="revolute"><mimic joint="b"/></joint>
            <joint name='c' type="fixed"></joint><joint name="d" type="prismatic">
            <mimic joint="b" multiplier="-1"/></joint></robot>"#;
        assert_eq!(mimic_joints(urdf), vec!["a".to_string(), "d".to_string()]);
    }
}
