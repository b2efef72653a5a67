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
use crate::scenario::PipelineFile;
use tomp_active::detect::{
    self, GOOD_CONDITIONING, IkDetection, SeedChoice, conditioning, free_joints, limit_margin,
};
use tomp_active::scenario::{
    Combine, ConfigSpec, ElbowSpec, NumericSpec, OrientationSpec, PayloadSpec, RegionSpec,
    RobotSpec, ShoulderSpec, WristSpec,
};
use tomp_active::select::VarianceKind;
use tomp_active::{IkSolver, RejectReason, Scenario, SelectionConfig, build_pools_as};
use tomp_dynamics::ik::{Configuration, Elbow, Shoulder, Wrist};
use tomp_dynamics::{ChainSpec, Data, DynamicsError, JointKind, Model, Payload, gravity};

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

fn config_spec(c: &Configuration) -> ConfigSpec {
    ConfigSpec {
        shoulder: match c.shoulder {
            Shoulder::Front => ShoulderSpec::Front,
            Shoulder::Back => ShoulderSpec::Back,
        },
        elbow: match c.elbow {
            Elbow::Up => ElbowSpec::Up,
            Elbow::Down => ElbowSpec::Down,
        },
        wrist: match c.wrist {
            Wrist::NoFlip => WristSpec::NoFlip,
            Wrist::Flip => WristSpec::Flip,
        },
    }
}

const DEFAULT_CONFIG: ConfigSpec = ConfigSpec {
    shoulder: ShoulderSpec::Front,
    elbow: ElbowSpec::Up,
    wrist: WristSpec::NoFlip,
};

/// A candidate cell before its branch.
#[derive(Clone, Copy, Debug)]
struct Place {
    size: f64,
    centres: [[f64; 3]; 2],
    rpy_deg: [f64; 3],
    radius_share: f64,
    azimuth_deg: f64,
    height_share: f64,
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

struct Search<'a> {
    model: &'a Model,
    opts: &'a InitOptions,
    ik: IkSolver,
    hold: Vec<usize>,
    free: Vec<usize>,
    reach: f64,
    data: Data,
    tally: Tally,
    /// Static capacity the cell must have (1.5 x `--payload-max`, or 0).
    needed_capacity: f64,
}

impl Search<'_> {
    fn scenario(&self, p: &Place, branch: &Branch, grid: usize) -> Scenario {
        let region = |name: &str, c: [f64; 3]| RegionSpec {
            name: name.into(),
            centre: Some(c),
            corner: None,
            size: [p.size; 3],
            grid: [grid; 3],
            orientation: OrientationSpec {
                rpy_deg: p.rpy_deg,
                tilt_x_deg: vec![],
                tilt_y_deg: vec![],
                combine: Combine::Separate,
            },
        };
        let (configuration, numeric) = match branch {
            Branch::Analytic(c) => (*c, None),
            Branch::Numeric(s) => (
                DEFAULT_CONFIG,
                Some(NumericSpec {
                    seed: Some(s.q.clone()),
                    hold: self
                        .hold
                        .iter()
                        .map(|&j| self.model.joint_names[j].clone())
                        .collect(),
                    ..NumericSpec::default()
                }),
            ),
        };
        Scenario {
            name: "init".into(),
            description: String::new(),
            robot: RobotSpec {
                urdf: self.opts.urdf_label.clone(),
                base: self.opts.base.clone(),
                tip: self.opts.tip.clone(),
                ik: self.ik,
                configuration,
                numeric,
                continuous_regions: true,
            },
            regions: vec![region("pick", p.centres[0]), region("place", p.centres[1])],
            selection: SelectionConfig {
                length_scales: vec![0.5; self.model.nv],
                signal_variance: 1.0,
                noise_variance: 1e-4,
                variance: VarianceKind::Latent,
                count: 1,
            },
            payloads: PayloadSpec {
                masses_kg: vec![0.0],
                com_m: [0.0; 3],
            },
        }
    }

    /// The branches to try at `p`.
    fn branches(&mut self, p: &Place) -> Result<Vec<Branch>> {
        Ok(match self.ik {
            IkSolver::Opw | IkSolver::Ur => Configuration::ALL
                .iter()
                .map(|c| Branch::Analytic(config_spec(c)))
                .collect(),
            IkSolver::Numeric => {
                let sc = self.scenario(p, &Branch::Analytic(DEFAULT_CONFIG), 1);
                match detect::find_seed(self.model, &sc.regions[0].centre_pose(), &self.hold, 1e-9)
                {
                    Ok(s) => vec![Branch::Numeric(s)],
                    Err(_) => {
                        self.tally.tried += 1;
                        self.tally.unreachable += 1;
                        vec![]
                    }
                }
            }
        })
    }

    /// Checks one cell on a `grid`-point grid; `None` (and a tally entry) when it fails.
    fn check(&mut self, p: &Place, branch: &Branch, grid: usize) -> Result<Option<Cell>> {
        self.tally.tried += 1;
        let sc = self.scenario(p, branch, grid);
        let Ok(pools) = build_pools_as::<Vec<f64>>(&sc, self.model, &self.opts.urdf_label) else {
            // the numeric solver does not reach a box centre from the seed
            self.tally.unreachable += 1;
            return Ok(None);
        };
        let rejected = pools.regions.iter().flat_map(|r| &r.rejected);
        let (mut unreachable, mut outside) = (0, 0);
        for x in rejected {
            match x.reason {
                RejectReason::Unreachable => unreachable += 1,
                RejectReason::OutOfLimits { .. } => outside += 1,
            }
        }
        if unreachable > 0 {
            self.tally.unreachable += 1;
            return Ok(None);
        }
        if outside > 0 {
            self.tally.out_of_limits += 1;
            return Ok(None);
        }
        let qs: Vec<&[f64]> = pools
            .regions
            .iter()
            .flat_map(|r| r.q.iter().map(|q| q.as_slice()))
            .collect();
        let margin = qs
            .iter()
            .map(|q| limit_margin(self.model, q, &self.free))
            .fold(f64::INFINITY, f64::min);
        if margin < MIN_LIMIT_MARGIN {
            self.tally.near_limit += 1;
            return Ok(None);
        }
        let mut cond = f64::INFINITY;
        for q in &qs {
            cond = cond.min(conditioning(
                self.model,
                &mut self.data,
                q,
                &self.free,
                self.reach,
            ));
        }
        if cond < MIN_CONDITIONING {
            self.tally.near_singular += 1;
            return Ok(None);
        }
        let cap = capacity(self.model, &qs, [0.0; 3])?;
        if !(cap > 0.0 && cap >= self.needed_capacity) {
            self.tally.too_heavy += 1;
            return Ok(None);
        }
        let score = (margin / GOOD_LIMIT_MARGIN).min(1.0) * (cond / GOOD_CONDITIONING).min(1.0);
        Ok(Some(Cell {
            size: p.size,
            centres: p.centres,
            rpy_deg: p.rpy_deg,
            radius_share: p.radius_share,
            azimuth_deg: p.azimuth_deg,
            height_share: p.height_share,
            branch: branch.clone(),
            limit_margin: margin,
            conditioning: cond,
            capacity: cap,
            score,
        }))
    }

    /// Candidate places of edge `size`, preferred first, for each orientation in `rpys`.
    fn places(&self, size_share: f64, rpys: &[[f64; 3]]) -> Vec<Place> {
        let r0 = self.reach;
        let hs = detect::shoulder_height(self.model);
        let size = round_to(size_share * r0, 0.01).max(0.01);
        let mut ranked = Vec::new();
        for (ir, &rs) in RADII.iter().enumerate() {
            for (ia, &az) in AZIMUTHS_DEG.iter().enumerate() {
                for (ih, &hsh) in HEIGHTS.iter().enumerate() {
                    let r = rs * r0;
                    let (s, c) = az.to_radians().sin_cos();
                    let x = round_to(r * c, 0.001);
                    let y = round_to(r * s, 0.001);
                    let z = round_to(hs + hsh * r0, 0.001);
                    // above the base plane, clear of the base axis, and far apart against their
                    // size (the demo grid's corners then describe each box well)
                    if z - 0.5 * size < 0.0
                        || (x * x + y * y).sqrt() - 0.5 * size * 2f64.sqrt() < 0.2 * r0
                        || 2.0 * y < MIN_SEPARATION * size
                    {
                        continue;
                    }
                    ranked.push((ir + ia + ih, [[x, -y, z], [x, y, z]], rs, az, hsh));
                }
            }
        }
        ranked.sort_by_key(|r| r.0);
        let mut out = Vec::new();
        for (_, centres, rs, az, hsh) in ranked {
            for &rpy in rpys {
                out.push(Place {
                    size,
                    centres,
                    rpy_deg: rpy,
                    radius_share: rs,
                    azimuth_deg: az,
                    height_share: hsh,
                });
            }
        }
        out
    }

    /// The best cell (see the module documentation).
    fn run(&mut self) -> Result<Option<Cell>> {
        let down: Vec<[f64; 3]> = [0.0, 90.0, 180.0, 270.0]
            .iter()
            .map(|&y| [180.0, 0.0, y])
            .collect();
        let forward: Vec<[f64; 3]> = [0.0, 90.0, 180.0, -90.0]
            .iter()
            .map(|&s| [s, 90.0, s])
            .collect();
        for rpys in [down, forward] {
            for &size in &SIZES {
                let mut best: Option<Cell> = None;
                for p in self.places(size, &rpys) {
                    for b in self.branches(&p)? {
                        let Some(c) = self.check(&p, &b, CHECK_GRID)? else {
                            continue;
                        };
                        let full = c.score >= 1.0 - 1e-12;
                        if best.as_ref().is_none_or(|x| c.score > x.score + 1e-12) {
                            best = Some(c);
                        }
                        if full {
                            return Ok(best);
                        }
                    }
                }
                if best.is_some() {
                    return Ok(best);
                }
            }
        }
        Ok(None)
    }
}

/// The redundancy joints to hold for a chain of more than six joints: greedily, the joint whose
/// holding (at the middle of its range) leaves the best-conditioned arm at the seeds of the two
/// nominal box centres (tool down, `0.45 R` out at `±45` deg, shoulder height; the smaller of the
/// two [`conditioning`]s), among the joints with a seed at both (joint 3 of the Panda and of the iiwa:
/// the classic elbow-swivel parameter).
pub fn choose_hold(model: &Model) -> Vec<usize> {
    let r = detect::reach(model);
    let hs = detect::shoulder_height(model);
    let (s, c) = 45f64.to_radians().sin_cos();
    let rot = nalgebra::UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
    let poses: Vec<nalgebra::Isometry3<f64>> = [-1.0, 1.0]
        .iter()
        .map(|sgn| {
            nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::new(0.45 * r * c, sgn * 0.45 * r * s, hs),
                rot,
            )
        })
        .collect();
    let mut hold: Vec<usize> = Vec::new();
    while model.nv - hold.len() > 6 {
        let mut best: Option<(usize, f64, f64)> = None;
        for j in 0..model.nv {
            if hold.contains(&j) {
                continue;
            }
            let mut h = hold.clone();
            h.push(j);
            let (mut score, mut cond) = (f64::INFINITY, f64::INFINITY);
            for p in &poses {
                match detect::find_seed(model, p, &h, 1e-9) {
                    Ok(s) => {
                        score = score.min(s.score);
                        cond = cond.min(s.conditioning);
                    }
                    Err(_) => {
                        score = 0.0;
                        cond = 0.0;
                    }
                }
            }
            // a seed at both poses, then the best-conditioned remaining arm (the limits are the box
            // search's business: it moves the boxes, the hold stays)
            let better = score > 0.0 && best.is_none_or(|(_, _, bc)| cond > bc + 1e-9);
            if better {
                best = Some((j, score, cond));
            }
        }
        match best {
            Some((j, _, _)) => hold.push(j),
            None => break,
        }
    }
    hold.sort_unstable();
    hold
}

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn degrees(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{:.1}", x.to_degrees()))
        .collect::<Vec<_>>()
        .join(", ")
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

/// TOML text with wrapped comments.
struct Toml(String);

impl Toml {
    /// A comment, wrapped at 100 columns.
    fn c(&mut self, text: &str) {
        for para in text.split('\n') {
            let mut line = String::from("#");
            for word in para.split(' ') {
                if line.len() + 1 + word.len() > 100 && line.len() > 1 {
                    self.0.push_str(&line);
                    self.0.push('\n');
                    line = String::from("#");
                }
                line.push(' ');
                line.push_str(word);
            }
            self.0.push_str(&line);
            self.0.push('\n');
        }
    }

    /// A line as it is.
    fn l(&mut self, line: &str) {
        self.0.push_str(line);
        self.0.push('\n');
    }
}

/// The commented TOML text.
#[allow(clippy::too_many_arguments)]
fn write_toml(
    model: &Model,
    opts: &InitOptions,
    det: &IkDetection,
    hold: &[String],
    cell: &Cell,
    payload: &PayloadChoice,
    reach: f64,
    tally: &Tally,
) -> String {
    let mut t = Toml(String::new());
    let name = opts
        .name
        .clone()
        .unwrap_or_else(|| format!("{}_cell", sanitize(&model.name)));
    let g = opts.grid;
    let points = g * g * g;
    let cm = (cell.size * 100.0).round();
    let down = cell.rpy_deg[1] == 0.0;
    let masses_txt = payload
        .masses
        .iter()
        .map(|m| format!("{m}"))
        .collect::<Vec<_>>()
        .join(", ");
    t.c(&format!(
        "Scenario written by `tomp init` for the robot `{}`: {} joints, chain `{}` -> `{}`.",
        model.name, model.nv, model.base_link, model.tip_link
    ));
    t.c(
        "A small demo cell: `tomp demo --scenario THIS_FILE` generates its ground truth, trains a \
         model and evaluates it. Then move the boxes to your cell, grow the grids and follow \
         docs/own-robot.md. Units: m, rad, kg, s (keys ending in _deg: degrees). Each value says \
         how tomp init chose it; edit freely, and `tomp sample --scenario THIS_FILE` shows which \
         poses an edit reaches.",
    );
    t.l("");
    t.c("Short name, used in output file names and recorded in the dataset and the model.");
    t.l(&format!("name = {name:?}"));
    t.c("Free text.");
    t.l(&format!(
        "description = {:?}",
        format!(
            "tomp init: two {cm} cm boxes either side of the base, {g}x{g}x{g} grid, tool z {}, \
             payloads {masses_txt} kg",
            if down { "down" } else { "along +x" }
        )
    ));
    t.l("");

    t.l("[robot]");
    t.c("The robot's URDF, relative to this file's folder (or absolute).");
    t.l(&format!("urdf = {:?}", opts.urdf_label));
    t.c(&format!(
        "Base link: the boxes and tool poses below are in its frame. {}",
        if opts.base.is_some() {
            "Given by --base."
        } else {
            "The URDF's root link."
        }
    ));
    t.l(&format!("base = {:?}", model.base_link));
    t.c(&format!(
        "Tip link: the frame whose pose the boxes give, where the payload sits. {}",
        if opts.tip.is_some() {
            "Given by --tip."
        } else {
            "The URDF's leaf (tool0 where there is one, else the last link all leaves share)."
        }
    ));
    t.l(&format!("tip = {:?}", model.tip_link));
    t.c(&match det.solver {
        IkSolver::Opw => "Inverse kinematics: \"opw\", the closed form of ortho-parallel arms with a \
                          spherical wrist; tomp init found the chain to be one (the OPW parameters it \
                          extracts reproduce the URDF's kinematics)."
            .to_string(),
        IkSolver::Ur => format!(
            "Inverse kinematics: \"ur\", the closed form of UR-shaped arms (axes 2-4 parallel, offset \
             wrist); tomp init found the chain to be one. Not OPW: {}.",
            det.not_opw.as_deref().unwrap_or("-")
        ),
        IkSolver::Numeric => format!(
            "Inverse kinematics: \"numeric\", damped least squares continued from a seed (any chain). \
             tomp init found no closed form: not OPW ({}); not UR ({}).",
            det.not_opw.as_deref().unwrap_or("-"),
            det.not_ur.as_deref().unwrap_or("-")
        ),
    });
    t.l(&format!("ik = {:?}", det.solver.as_str()));
    if let Branch::Analytic(c) = &cell.branch {
        t.c(
            "The one IK configuration of every pose (shoulder front/back, elbow up/down, wrist \
             noflip/flip): of the 8, the one whose check-grid poses lie farthest from the joint \
             limits and singularities.",
        );
        let name = config_name(c);
        let f: Vec<&str> = name.split('/').collect();
        t.l(&format!(
            "configuration = {{ shoulder = {:?}, elbow = {:?}, wrist = {:?} }}",
            f[0], f[1], f[2]
        ));
    }
    t.c(
        "The place box's joint values take the 2 pi representation nearest the pick box's (a \
         joint with more than a turn of range never goes the long way round between the boxes).",
    );
    t.l("continuous_regions = true");
    if let Branch::Numeric(s) = &cell.branch {
        t.l("");
        t.l("[robot.numeric]");
        t.c(&format!(
            "Joint vector whose tool pose is the pick box's centre, rad: damped least squares from \
             {} starting points ({} reached it), the solution farthest from the joint limits ({:.2} \
             rad) and singularities (conditioning {:.3}). Every pose starts from its nearest solved \
             neighbour, so the cell stays on this branch. Optional: without it tomp finds this same \
             seed.",
            s.starts, s.converged, s.limit_margin, s.conditioning
        ));
        t.l(&format!("seed = [{}]", fmt_list(&s.q)));
        if hold.is_empty() {
            t.c("Joints held at their seed value: none (6 joints, no redundancy).");
        } else {
            t.c(&format!(
                "Joints held at their seed value, the middle of their range: the redundancy \
                 parameter of a {}-joint arm; of all joints, the one whose holding leaves the \
                 best-conditioned arm at the boxes.",
                model.nv
            ));
        }
        t.l(&format!(
            "hold = [{}]",
            hold.iter()
                .map(|h| format!("{h:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        t.c("Largest accepted tool position (m) and orientation (rad) error of the IK.");
        t.l("position_tolerance = 1e-9");
    }
    t.l("");

    t.c(&format!(
        "Two boxes either side of the base, placed by tomp init: centres {:.2} R from the base \
         axis (R = {reach:.3} m, the chain's length from joint 2 to the tip), at -/+{} deg from x, \
         {} the shoulder; {cm} cm edges, {:.1} edges apart. Every pose of a {CHECK_GRID}x{CHECK_GRID}x\
         {CHECK_GRID} check grid per box is reached in one configuration, at least {:.2} rad from \
         every joint limit, conditioning >= {:.3} (0 at a singularity); candidate cells \
         checked: {}. Tool z points {}.",
        cell.radius_share,
        cell.azimuth_deg,
        if cell.height_share == 0.0 {
            "at the height of".to_string()
        } else if cell.height_share > 0.0 {
            format!("{:.2} R above", cell.height_share)
        } else {
            format!("{:.2} R below", -cell.height_share)
        },
        (cell.centres[1][1] - cell.centres[0][1]) / cell.size,
        cell.limit_margin,
        cell.conditioning,
        tally.tried,
        if down {
            "down (along -z of the base)"
        } else {
            "along +x of the base (no cell works with the tool pointing down)"
        }
    ));
    for (k, name) in ["pick", "place"].iter().enumerate() {
        t.l("[[regions]]");
        t.c(if k == 0 {
            "Region name: the start box of every query."
        } else {
            "Region name: the goal box of every query."
        });
        t.l(&format!("name = {name:?}"));
        t.c("Box centre in the base frame, m.");
        t.l(&format!("centre = [{}]", fmt_list(&cell.centres[k])));
        t.c("Edge lengths along the base x, y, z axes, m.");
        t.l(&format!("size = [{}]", fmt_list(&[cell.size; 3])));
        t.c(&format!(
            "Grid points per axis, faces included ({}): the poses the ground truth starts or ends \
             at. More points (3, 4, ...) give more data and a better model, at a longer generation.",
            if g == 2 {
                "2: the 8 corners".to_string()
            } else {
                format!("{points} poses")
            }
        ));
        t.l(&format!("grid = [{g}, {g}, {g}]"));
        t.c(&format!(
            "Tool orientation at every grid point: URDF roll-pitch-yaw of the tip frame in the base \
             frame, deg ({}; of the 4 yaws tried, the one that scored best).",
            if down {
                "[180, 0, yaw]: tool z pointing down"
            } else {
                "[s, 90, s]: tool z along +x"
            }
        ));
        t.l(&format!(
            "orientation = {{ rpy_deg = [{}] }}",
            fmt_list(&cell.rpy_deg)
        ));
        t.l("");
    }

    t.l("[selection]");
    t.c(
        "Kernel of the active-learning selection (`tomp select`, [generate] subset = \"mi\"): \
         length scale per joint, rad, in k = s^2 exp(-sum (dq / l)^2); 0.5 rad as in the paper.",
    );
    t.l(&format!(
        "length_scales = [{}]",
        fmt_list(&vec![0.5; model.nv])
    ));
    t.c("Kernel signal variance s^2.");
    t.l("signal_variance = 1.0");
    t.c("Noise variance of the selection's GP.");
    t.l("noise_variance = 1e-4");
    t.c("\"latent\": the paper's eq. 12.");
    t.l("variance = \"latent\"");
    t.c(
        "Points chosen per box by `tomp select` and by [generate] subset = \"mi\" (not used with \
         subset = \"all\").",
    );
    t.l(&format!("count = {}", (points * 3 / 4).max(1)));
    t.l("");

    t.l("[payloads]");
    t.c(&format!(
        "Payload masses of the ground truth, kg: from 0 to the heaviest, {}.",
        payload.reason
    ));
    t.l(&format!("masses_kg = [{}]", fmt_list(&payload.masses)));
    t.c(
        "Payload centre of mass in the tip frame, m: the tip frame's origin. Set your gripper and \
         part's.",
    );
    t.l("com_m = [0.0, 0.0, 0.0]");
    t.l("");

    t.l("[generate]");
    t.c(
        "Torque limit scale of the ground truth: 3 % below the limits, so that a learned motion \
         a little over the optimum still meets the real limits (the demo fixtures' value).",
    );
    t.l(&format!("torque_scale = {TORQUE_SCALE}"));
    t.c("Sample period of the stored trajectories, s.");
    t.l("dt = 0.004");
    t.c("Queries per chunk of the dataset (a killed run loses at most the chunks in flight).");
    t.l("chunk_size = 32");
    t.c(&format!(
        "Which grid poses enter the queries: \"all\" (every pick pose to every place pose at \
         every payload: {points} x {points} x {} = {} queries), or \"mi\" / \"entropy\" / \
         \"random\" with [selection] count.",
        payload.masses.len(),
        points * points * payload.masses.len()
    ));
    t.l("subset = \"all\"");
    t.c(
        "Position backoff, rad: the ground truth keeps this far inside every joint's range, so \
         that a learned motion that overshoots the optimum a little still respects the real limits.",
    );
    t.l("position_margin = 0.05");
    t.c("Also generate place -> pick queries (twice the data; the model then plans both ways).");
    t.l("both_directions = false");
    t.c(
        "Optimal planner settings: \"default\" (32 intervals), or \"fine\" (80 intervals: closer \
         to the optimum at about 5x the time; what the full-size experiments use).",
    );
    t.l("optimal = \"default\"");
    t.0
}

fn sanitize(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "robot".into() } else { s }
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
