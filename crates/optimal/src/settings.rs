//! Solver settings: a plain struct with documented defaults and [`Settings::validate`].

use crate::OptimalError;
use serde::{Deserialize, Serialize};

/// Default jerk limit for every joint (rad/s³). See the crate docs for the measured trade-off.
pub const DEFAULT_JERK_LIMIT: f64 = 5000.0;

/// Solver of the SQP's QP subproblems.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum QpSolver {
    /// The banded interior-point method on the null space of the equality constraints
    /// (175 variables, half-bandwidth 18, plus the time variable for 6 joints and `N = 32`;
    /// see the crate docs), warm-started from the previous QP. About 8x less CPU time than
    /// Clarabel on the IRB 1100 sweep, durations within 0.013 % of it (measured, crate docs).
    #[default]
    Structured,
    /// Clarabel 0.11 on the full sparse QP (595 variables, 2306 rows for 6 joints, `N = 32`).
    Clarabel,
}

/// A named choice of the transcription's accuracy against its CPU time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// [`Settings::fine`]: 80 intervals, about 0.1 % from an independent optimum on average on the
    /// fixture robots, velocity-bound motions included.
    #[default]
    Accurate,
    /// [`Settings::default`]: 32 intervals, about a third of the CPU time; up to a few percent
    /// slower motions where the velocity limits bind.
    Fast,
}

impl Preset {
    /// The preset's name, as `tomp optimal --preset` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Accurate => "accurate",
            Self::Fast => "fast",
        }
    }

    /// The preset of a [`name`](Self::name), `None` for any other text.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Accurate, Self::Fast]
            .into_iter()
            .find(|p| p.name() == name)
    }
}

/// Settings of the time-optimal solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Number of transcription intervals `N` (uniform in normalised time). Default 32.
    pub intervals: usize,
    /// Torque limit scale `s` in (0, 1]: the solver keeps `|τ_j| ≤ s τ_max,j` (the paper's backoff;
    /// 0.97 means 3 % below the limits). Default 1.0.
    pub torque_scale: f64,
    /// Jerk limit used for every joint when `jerk_limits` is `None` (rad/s³). Default 5000.
    pub jerk_limit: f64,
    /// Optional per-joint jerk limits, length `nv` (rad/s³); overrides `jerk_limit`.
    pub jerk_limits: Option<Vec<f64>>,
    /// Weight `w` of the jerk regulariser `w Σ_j ∫_0^1 (jerk_j / J_j)² ds` (jerk at the reference
    /// duration, in units of each joint's jerk bound `J_j`; added to `T / T_ref`). It makes the
    /// motion of joints that are not time-critical unique. Its share of the objective is at most
    /// `w` per joint whatever the motion's size, so that it cannot trade duration for smoothness
    /// (a regulariser scaled by the motion's size cost 3-4 % on velocity-bound motions).
    /// Default 1e-6.
    pub jerk_penalty: f64,
    /// Maximum number of SQP iterations (QP solves) per attempt, refinements included. Default 80.
    pub max_iterations: usize,
    /// Maximum number of sampled-check refinements (local tightening and re-solve). Default 6.
    pub max_refinements: usize,
    /// Convergence: relative change of the time variable `u = (T_ref/T)²` in the last accepted
    /// step below this (about twice the relative change of `T`). Default 2e-5.
    pub tol_step: f64,
    /// Convergence: largest scaled constraint violation at the knots (fraction of a limit, or of
    /// the motion for the equalities) below this. Default 3e-4 (the sampled check at
    /// `check_tolerance` is the final arbiter).
    pub tol_feasibility: f64,
    /// Sampling period of the post-solve check (s). Default 1e-3 (1 kHz).
    pub check_dt: f64,
    /// A sampled utilisation (torque over `s τ_max`, velocity over `v_max`) above this fails the
    /// check. Default 1.001.
    pub check_tolerance: f64,
    /// Extra attempts from a slower, more damped start when an attempt ends neither `Solved` nor
    /// `Infeasible`. Default 2.
    pub retries: usize,
    /// Width `ε` of the velocity window (rad/s or m/s) in which the knot torque rows keep room for
    /// either sign of the exact Coulomb friction (see the crate docs). Default 0.2: on 40 IRB 1100
    /// box-to-box queries 0.05 and 0.1 let 2-3 SQP runs cycle (the bound's curvature grows as
    /// 1/ε²; max 179 and 98 iterations), 0.2 and 0.4 converge in at most 22, at the same mean
    /// duration within 0.02 %.
    #[serde(default = "default_friction_window")]
    pub friction_window: f64,
    /// Print one line per SQP iteration to stderr. Default false.
    pub verbose: bool,
    /// QP solver of the SQP iterations. Default [`QpSolver::Structured`].
    #[serde(default)]
    pub qp_solver: QpSolver,
}

fn default_friction_window() -> f64 {
    0.2
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            intervals: 32,
            torque_scale: 1.0,
            jerk_limit: DEFAULT_JERK_LIMIT,
            jerk_limits: None,
            jerk_penalty: 1e-6,
            max_iterations: 80,
            max_refinements: 6,
            tol_step: 2e-5,
            tol_feasibility: 3e-4,
            check_dt: 1e-3,
            check_tolerance: 1.001,
            retries: 2,
            friction_window: default_friction_window(),
            verbose: false,
            qp_solver: QpSolver::default(),
        }
    }
}

impl Settings {
    /// The accurate transcription, for ground truth and for `tomp optimal`: `N = 80` intervals and
    /// 150 SQP iterations per attempt, the rest as [`Settings::default`] (the fast preset of the
    /// runtime's fallback). On motions that ride the velocity limits the 32 uniform intervals of
    /// the default cannot place the jerk-limited ramps into and out of the plateau (they last
    /// `2 sqrt(v_max / J)`, less than an interval): on 24 random workspace motions per robot the
    /// default is 3.2 % (Panda), 2.4 % (UR5e) and 1.0 % (IRB 1100) above IPOPT on 96 intervals,
    /// this preset 0.12 %, 0.08 % and 0.05 % (BENCHMARKS.md), at about 3.5x the CPU time.
    pub fn fine() -> Self {
        Self {
            intervals: 80,
            max_iterations: 150,
            ..Self::default()
        }
    }

    /// The settings of a named preset.
    pub fn preset(preset: Preset) -> Self {
        match preset {
            Preset::Accurate => Self::fine(),
            Preset::Fast => Self::default(),
        }
    }

    /// Rejects out-of-range settings; `nv` is the robot's joint count (for `jerk_limits`).
    pub fn validate(&self, nv: usize) -> Result<(), OptimalError> {
        let bad = |field: &'static str, reason: String| {
            Err(OptimalError::InvalidSettings { field, reason })
        };
        if !(4..=400).contains(&self.intervals) {
            return bad("intervals", format!("{} not in 4..=400", self.intervals));
        }
        if self.qp_solver == QpSolver::Clarabel && !cfg!(feature = "clarabel") {
            return bad(
                "qp_solver",
                "Clarabel: tomp-optimal was built without its `clarabel` feature".into(),
            );
        }
        if let Err((field, reason)) = tomp_dynamics::check_torque_scale(self.torque_scale) {
            return bad(field, reason);
        }
        if let Err((field, reason)) =
            tomp_dynamics::check_jerk_limits(self.jerk_limit, self.jerk_limits.as_deref(), nv)
        {
            return bad(field, reason);
        }
        if !(self.jerk_penalty.is_finite() && self.jerk_penalty >= 0.0) {
            return bad(
                "jerk_penalty",
                format!("{} must be >= 0", self.jerk_penalty),
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        if !(self.tol_step > 0.0 && self.tol_step < 1.0) {
            return bad("tol_step", format!("{} not in (0, 1)", self.tol_step));
        }
        if !(self.tol_feasibility > 0.0 && self.tol_feasibility < 1.0) {
            return bad(
                "tol_feasibility",
                format!("{} not in (0, 1)", self.tol_feasibility),
            );
        }
        if !(self.check_dt > 0.0 && self.check_dt <= 0.1) {
            return bad("check_dt", format!("{} not in (0, 0.1] s", self.check_dt));
        }
        if !(self.check_tolerance >= 1.0 && self.check_tolerance < 1.5) {
            return bad(
                "check_tolerance",
                format!("{} not in [1, 1.5)", self.check_tolerance),
            );
        }
        if !(self.friction_window.is_finite()
            && self.friction_window > 0.0
            && self.friction_window <= 1.0)
        {
            return bad(
                "friction_window",
                format!("{} not in (0, 1]", self.friction_window),
            );
        }
        Ok(())
    }

    /// Jerk limit of joint `j` (rad/s³).
    pub fn jerk_limit_of(&self, j: usize) -> f64 {
        self.jerk_limits.as_ref().map_or(self.jerk_limit, |v| v[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_nonsense_is_rejected() {
        assert!(Settings::default().validate(6).is_ok());
        assert!(Settings::fine().validate(6).is_ok());
        for w in [0.0, -0.1, f64::NAN, 2.0] {
            let s = Settings {
                friction_window: w,
                ..Default::default()
            };
            assert!(matches!(
                s.validate(6),
                Err(OptimalError::InvalidSettings {
                    field: "friction_window",
                    ..
                })
            ));
        }
        let s = Settings {
            torque_scale: 1.2,
            ..Default::default()
        };
        assert!(matches!(
            s.validate(6),
            Err(OptimalError::InvalidSettings {
                field: "torque_scale",
                ..
            })
        ));
        let s = Settings {
            jerk_limits: Some(vec![1.0; 5]),
            ..Default::default()
        };
        assert!(matches!(
            s.validate(6),
            Err(OptimalError::InvalidSettings {
                field: "jerk_limits",
                ..
            })
        ));
        let s = Settings {
            intervals: 2,
            ..Default::default()
        };
        assert!(s.validate(6).is_err());
        let s = Settings {
            jerk_limit: f64::NAN,
            ..Default::default()
        };
        assert!(s.validate(6).is_err());
    }
}
