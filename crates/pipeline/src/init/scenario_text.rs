//! The scenario file's text: commented TOML, each value with how `tomp init` chose it.

use super::*;

pub(super) fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn degrees(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{:.1}", x.to_degrees()))
        .collect::<Vec<_>>()
        .join(", ")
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
pub(super) fn write_toml(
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
    let layout = Layout {
        name,
        g,
        points,
        cm,
        down,
        masses_txt,
    };
    write_header(&mut t, model, &layout);
    write_robot(&mut t, model, opts, det, cell);
    if let Branch::Numeric(s) = &cell.branch {
        write_numeric(&mut t, model, s, hold);
    }
    t.l("");

    write_regions(&mut t, cell, reach, tally, &layout);
    write_selection_and_payloads(&mut t, model, payload, &layout);
    write_generate(&mut t, payload, &layout);
    t.0
}

/// Values several parts of the text use.
struct Layout {
    /// The scenario's name.
    name: String,
    /// Grid points per box axis.
    g: usize,
    /// Grid points per box.
    points: usize,
    /// Box edge, cm.
    cm: f64,
    /// Tool z pointing down.
    down: bool,
    /// The payload masses, as written.
    masses_txt: String,
}

/// The header comment, `name` and `description`.
fn write_header(t: &mut Toml, model: &Model, layout: &Layout) {
    let (name, masses_txt) = (&layout.name, &layout.masses_txt);
    let (g, cm, down) = (layout.g, layout.cm, layout.down);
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
}

/// `[robot]`: the URDF, the chain, the IK solver and configuration.
fn write_robot(t: &mut Toml, model: &Model, opts: &InitOptions, det: &IkDetection, cell: &Cell) {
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
}

/// `[robot.numeric]`: the seed and the held joints of the numeric IK.
fn write_numeric(t: &mut Toml, model: &Model, s: &SeedChoice, hold: &[String]) {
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

/// The two `[[regions]]`: the boxes and how they were placed.
fn write_regions(t: &mut Toml, cell: &Cell, reach: f64, tally: &Tally, layout: &Layout) {
    let (g, points, cm, down) = (layout.g, layout.points, layout.cm, layout.down);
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
}

/// `[selection]` and `[payloads]`.
fn write_selection_and_payloads(
    t: &mut Toml,
    model: &Model,
    payload: &PayloadChoice,
    layout: &Layout,
) {
    let points = layout.points;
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
}

/// `[generate]`: the ground truth's settings.
fn write_generate(t: &mut Toml, payload: &PayloadChoice, layout: &Layout) {
    let points = layout.points;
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
