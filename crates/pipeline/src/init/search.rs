//! The search for the two boxes: candidate cells in order of preference, each checked through the
//! scenario's own code path for every IK branch (see the module documentation of [`super`]).

use super::*;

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

/// The search for a cell (see the module documentation): its inputs and failure counts.
pub(super) struct Search<'a> {
    pub(super) model: &'a Model,
    pub(super) opts: &'a InitOptions,
    pub(super) ik: IkSolver,
    pub(super) hold: Vec<usize>,
    pub(super) free: Vec<usize>,
    pub(super) reach: f64,
    pub(super) data: Data,
    pub(super) tally: Tally,
    /// Static capacity the cell must have (1.5 x `--payload-max`, or 0).
    pub(super) needed_capacity: f64,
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
            robot: RobotFile {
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
    pub(super) fn run(&mut self) -> Result<Option<Cell>> {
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
