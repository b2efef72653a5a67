//! What a scenario may leave out, found from the robot itself: which inverse-kinematics solver fits
//! the chain's geometry ([`detect_ik`]), and the numeric solver's seed ([`find_seed`]).
//!
//! The seed is the joint vector whose tool pose is a given pose (the first box's centre with its base
//! orientation): damped least squares from [`SEED_STARTS`] starting points (the middle of every joint's
//! range, then seeded random points in the middle 60 % of each range), and of the solutions the one
//! with the best [`seed_score`], i.e. far from the joint limits and from singularities. Held joints
//! stay at the middle of their range. The search is deterministic: the same model and pose give the
//! same seed.
//!
//! The measures, also used by `tomp init` to place its boxes:
//! - **reach** `R` ([`reach`]): the chain's length from joint 2 to the tip frame (the sum of the
//!   joint-to-joint distances at `q = 0`), m;
//! - **limit margin** ([`limit_margin`]): the smallest distance of a free joint from one of its limits,
//!   rad, each capped at π (a joint with more than half a turn either side is never near a limit);
//! - **conditioning** ([`conditioning`]): the smallest singular value of the geometric Jacobian's free
//!   columns with the linear rows divided by `R` (dimensionless; 0 at a singularity, about 0.1-0.5 in
//!   an arm's comfortable postures).

use crate::error::ActiveError;
use crate::ik_choice::IkSolver;
use nalgebra::{DMatrix, Isometry3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tomp_dynamics::ik::{
    DlsSettings, DlsStatus, DlsWorkspace, OpwParameters, UrParameters, ik_dls_in_place,
};
use tomp_dynamics::{Data, Model, forward_kinematics, jacobian};

/// Starting points of [`find_seed`].
pub const SEED_STARTS: usize = 24;

/// Limit margin (share of the half range) at which a seed's [`seed_score`] saturates.
pub const GOOD_LIMIT_SHARE: f64 = 0.5;

/// Conditioning at which a seed's [`seed_score`] saturates.
pub const GOOD_CONDITIONING: f64 = 0.1;

/// Which inverse-kinematics solver fits a chain, and why the others do not.
#[derive(Clone, Debug, PartialEq)]
pub struct IkDetection {
    /// The solver: OPW when the chain is ortho-parallel with a spherical wrist, else UR when it is
    /// UR-shaped, else numeric.
    pub solver: IkSolver,
    /// Why the chain is not OPW (`None` when it is): the OPW parameter extraction's error.
    pub not_opw: Option<String>,
    /// Why the chain is not UR-shaped (`None` when it is, or when it was not asked because it is OPW).
    pub not_ur: Option<String>,
}

/// The solver a scenario should name for `model`: the checks of [`OpwParameters::from_model`] and
/// [`UrParameters::from_model`] (the ones `ik = "opw"` and `ik = "ur"` run), in that order, and the
/// numeric solver when neither fits.
pub fn detect_ik(model: &Model) -> IkDetection {
    if model.nv != 6 {
        let why = format!(
            "the chain has {} joints, the closed forms are for 6-joint arms",
            model.nv
        );
        return IkDetection {
            solver: IkSolver::Numeric,
            not_opw: Some(why.clone()),
            not_ur: Some(why),
        };
    }
    match OpwParameters::from_model(model) {
        Ok(_) => IkDetection {
            solver: IkSolver::Opw,
            not_opw: None,
            not_ur: None,
        },
        Err(opw) => match UrParameters::from_model(model) {
            Ok(_) => IkDetection {
                solver: IkSolver::Ur,
                not_opw: Some(opw.to_string()),
                not_ur: None,
            },
            Err(ur) => IkDetection {
                solver: IkSolver::Numeric,
                not_opw: Some(opw.to_string()),
                not_ur: Some(ur.to_string()),
            },
        },
    }
}

/// The chain's reach from joint 2 to the tip frame, m (see the module documentation); for a chain of
/// one or two joints, from its last joint.
pub fn reach(model: &Model) -> f64 {
    let joints: f64 = (2..model.nv)
        .map(|j| model.joint_placement(j).translation.vector.norm())
        .sum();
    joints + model.tool_placement().translation.vector.norm()
}

/// Height of joint 2's origin above the base at `q = 0` (the shoulder), m; joint 1's for a one-joint
/// chain.
pub fn shoulder_height(model: &Model) -> f64 {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &vec![0.0; model.nv]);
    data.joint_poses[1.min(model.nv - 1)].translation.vector.z
}

/// The middle of joint `j`'s range (0 when the range is unbounded).
pub fn mid_range(model: &Model, j: usize) -> f64 {
    let (lo, hi) = (model.lower[j], model.upper[j]);
    if lo.is_finite() && hi.is_finite() {
        0.5 * (lo + hi)
    } else {
        0.0_f64.clamp(lo, hi)
    }
}

/// The joints not in `hold`.
pub fn free_joints(nv: usize, hold: &[usize]) -> Vec<usize> {
    (0..nv).filter(|j| !hold.contains(j)).collect()
}

/// Smallest distance of a free joint of `q` from its limits, rad, each capped at π.
pub fn limit_margin(model: &Model, q: &[f64], free: &[usize]) -> f64 {
    free.iter()
        .map(|&j| {
            (q[j] - model.lower[j])
                .min(model.upper[j] - q[j])
                .min(std::f64::consts::PI)
        })
        .fold(f64::INFINITY, f64::min)
}

/// [`limit_margin`] as a share of each joint's half range (capped at π): 1 in the middle of every
/// range, 0 at a limit.
pub fn limit_share(model: &Model, q: &[f64], free: &[usize]) -> f64 {
    let pi = std::f64::consts::PI;
    free.iter()
        .map(|&j| {
            let half = (0.5 * (model.upper[j] - model.lower[j])).min(pi);
            let d = (q[j] - model.lower[j]).min(model.upper[j] - q[j]).min(pi);
            if half > 0.0 { d / half } else { 0.0 }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Smallest singular value of the Jacobian's `free` columns at `q`, linear rows divided by `reach`.
pub fn conditioning(model: &Model, data: &mut Data, q: &[f64], free: &[usize], reach: f64) -> f64 {
    let jac = jacobian(model, data, q);
    let mut m = DMatrix::<f64>::zeros(6, free.len());
    for (c, &j) in free.iter().enumerate() {
        for r in 0..6 {
            let scale = if r < 3 { 1.0 / reach } else { 1.0 };
            m[(r, c)] = jac[(r, j)] * scale;
        }
    }
    if free.len() < 6 {
        return 0.0;
    }
    m.singular_values()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// How good a seed is: `min(1, share / GOOD_LIMIT_SHARE) · min(1, conditioning / GOOD_CONDITIONING)`
/// with `share` its [`limit_share`] (1: in the middle of every joint's range and well conditioned).
pub fn seed_score(share: f64, conditioning: f64) -> f64 {
    (share / GOOD_LIMIT_SHARE).clamp(0.0, 1.0) * (conditioning / GOOD_CONDITIONING).clamp(0.0, 1.0)
}

/// The seed [`find_seed`] chose, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedChoice {
    /// The joint vector, rad (one entry per joint; held joints at the middle of their range).
    pub q: Vec<f64>,
    /// Starting points tried.
    pub starts: usize,
    /// Starting points from which the solver reached the pose.
    pub converged: usize,
    /// The seed's [`limit_margin`], rad.
    pub limit_margin: f64,
    /// The seed's [`conditioning`].
    pub conditioning: f64,
    /// The seed's [`seed_score`].
    pub score: f64,
}

/// The numeric solver's seed for `pose` (tool pose in the base frame) with the joints `hold` held at
/// the middle of their range: see the module documentation. An error when no starting point reaches
/// the pose within `tolerance` (m and rad).
pub fn find_seed(
    model: &Model,
    pose: &Isometry3<f64>,
    hold: &[usize],
    tolerance: f64,
) -> Result<SeedChoice, ActiveError> {
    let nv = model.nv;
    if let Some(&j) = hold.iter().find(|&&j| j >= nv) {
        return Err(ActiveError::Robot(format!(
            "held joint index {j}: the chain has {nv} joints"
        )));
    }
    let free = free_joints(nv, hold);
    if free.len() < 6 {
        return Err(ActiveError::Robot(format!(
            "{} free joints: a tool pose needs 6 (the chain has {nv}, {} held)",
            free.len(),
            hold.len()
        )));
    }
    let settings = DlsSettings {
        locked_joints: hold.to_vec(),
        position_tolerance: tolerance.min(1e-10),
        ..DlsSettings::default()
    };
    let r = reach(model).max(1e-3);
    let mut data = Data::new(model);
    let mut work = DlsWorkspace::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(0x005e_ed0f_7061);
    let pi = std::f64::consts::PI;
    let mut best: Option<SeedChoice> = None;
    let mut converged = 0;
    for s in 0..SEED_STARTS {
        let mut q: Vec<f64> = (0..nv).map(|j| mid_range(model, j)).collect();
        if s > 0 {
            for &j in &free {
                let lo = model.lower[j].max(-pi);
                let hi = model.upper[j].min(pi);
                let w = hi - lo;
                q[j] = if w > 0.0 {
                    lo + w * (0.2 + 0.6 * rng.random::<f64>())
                } else {
                    q[j]
                };
            }
        }
        let report = ik_dls_in_place(model, &mut data, &mut work, pose, &mut q, &settings)
            .map_err(|e| ActiveError::Robot(format!("IK: {e}")))?;
        let ok = report.status == DlsStatus::Converged
            || (report.position_error <= tolerance && report.orientation_error <= tolerance);
        if !ok {
            continue;
        }
        converged += 1;
        let share = limit_share(model, &q, &free);
        let cond = conditioning(model, &mut data, &q, &free, r);
        let score = seed_score(share, cond);
        // ties (both measures saturated) keep the earlier start: the middle of the ranges first
        let better = best.as_ref().is_none_or(|b| score > b.score + 1e-12);
        if better {
            best = Some(SeedChoice {
                limit_margin: limit_margin(model, &q, &free),
                q,
                starts: 0,
                converged: 0,
                conditioning: cond,
                score,
            });
        }
    }
    match best {
        Some(mut b) => {
            b.starts = SEED_STARTS;
            b.converged = converged;
            Ok(b)
        }
        None => Err(ActiveError::Robot(format!(
            "the numeric solver reaches the pose at {:?} m from none of {SEED_STARTS} starting \
             points (is it within the arm's reach of {r:.3} m from joint 2?)",
            pose.translation.vector.as_slice()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use tomp_dynamics::{ChainSpec, tool_pose};

    fn fixture(name: &str) -> Model {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures/robots")
            .join(name);
        Model::from_urdf_file(&p).unwrap()
    }

    /// The KUKA iiwa 14 from ../shared (None, with a notice, where it is absent).
    fn iiwa() -> Option<Model> {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/refs/urdf/iiwa14_no_collision.urdf");
        if !p.exists() {
            eprintln!("skipping the iiwa: {} not found", p.display());
            return None;
        }
        Some(Model::from_urdf_file_with(&p, &ChainSpec::default()).unwrap())
    }

    #[test]
    fn the_detected_solver_follows_the_geometry() {
        let irb = detect_ik(&fixture("irb1100_4_058.urdf"));
        assert_eq!(irb.solver, IkSolver::Opw, "{irb:?}");
        let ur = detect_ik(&fixture("ur5e.urdf"));
        assert_eq!(ur.solver, IkSolver::Ur, "{ur:?}");
        assert!(ur.not_opw.as_deref().unwrap().contains("ortho-parallel"));
        let panda = detect_ik(&fixture("franka_panda_dh.urdf"));
        assert_eq!(panda.solver, IkSolver::Numeric, "{panda:?}");
        assert!(
            panda.not_ur.as_deref().unwrap().contains("7 joints"),
            "{panda:?}"
        );
        if let Some(m) = iiwa() {
            let d = detect_ik(&m);
            assert_eq!(d.solver, IkSolver::Numeric, "{d:?}");
        }
    }

    #[test]
    fn the_seed_reaches_the_pose_on_a_good_branch() {
        let Some(m) = iiwa() else { return };
        // the iiwa's flange 0.5 m in front of the base, 0.4 m up, pointing down; joint 3 held
        let target = tool_pose(
            &m,
            &mut Data::new(&m),
            &[0.0, 0.6, 0.0, -1.2, 0.0, 1.3, 0.0],
        );
        let s = find_seed(&m, &target, &[2], 1e-9).unwrap();
        let got = tool_pose(&m, &mut Data::new(&m), &s.q);
        assert!((got.translation.vector - target.translation.vector).norm() < 1e-9);
        assert!(got.rotation.angle_to(&target.rotation) < 1e-9);
        assert_eq!(s.q[2], 0.0, "held at the middle of its range");
        assert!(s.converged >= 1 && s.starts == SEED_STARTS);
        assert!(s.limit_margin > 0.3 && s.conditioning > 0.05, "{s:?}");
        // deterministic
        assert_eq!(find_seed(&m, &target, &[2], 1e-9).unwrap(), s);
        // out of reach: an error that says so
        let far = Isometry3::translation(3.0, 0.0, 0.4);
        let e = find_seed(&m, &far, &[2], 1e-9).unwrap_err().to_string();
        assert!(e.contains("none of") && e.contains("reach"), "{e}");
    }
}
