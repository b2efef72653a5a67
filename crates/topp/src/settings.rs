//! Settings: a plain struct with documented defaults and [`Settings::validate`].

use crate::ToppError;
use serde::{Deserialize, Serialize};

/// Default jerk limit for every joint (rad/s³), the ground truth's (`tomp_optimal`'s) default.
pub const DEFAULT_JERK_LIMIT: f64 = 5000.0;

/// Where the torque constraints of grid interval `[s_i, s_{i+1}]` are imposed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Discretization {
    /// At `s_i` only, with the interval's `(u_i, x_i)` (toppra's `Collocation`, its default for
    /// the torque constraint). Used for the cross-check against toppra.
    Collocation,
    /// At both ends of the interval: `(u_i, x_i)` at `s_i` and `(u_i, x_i + 2 Δ_i u_i)` at
    /// `s_{i+1}` (toppra's `Interpolation`). Every grid point is then within the limits from both
    /// sides, which halves the violations between grid points at a 1 kHz check (the default).
    #[default]
    Interpolation,
}

/// Settings of the parameterization.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Number of uniform grid intervals `N` in the path parameter (grid of `N + 1` points) of the
    /// time-optimal (unlimited) pass. Default 200 (toppra's examples use 100-200).
    pub grid_intervals: usize,
    /// Where torque constraints are imposed. Default [`Discretization::Interpolation`].
    pub discretization: Discretization,
    /// Torque limit scale `σ` in (0, 1]: the passes keep `|τ_j| ≤ σ τ_max,j`. Default 1.0.
    pub torque_scale: f64,
    /// Velocity limit scale in (0, 1]: `|q̇_j| ≤ scale · q̇_max,j`. Default 1.0.
    pub velocity_scale: f64,
    /// Include Coulomb friction `c_j sign(q'_j)` in the torque (the model's coefficients). Default true.
    pub coulomb: bool,
    /// At the two rest ends of the path also bound the torque with the exact Coulomb friction at
    /// rest, `c_j sign(0) = 0`, besides the moving value `c_j sign(q'_j)` (without it the
    /// deceleration into the goal relies on friction that vanishes at the last instant: 3 % over
    /// the IRB 1100's limits at a 1 kHz check). `false` reproduces toppra's constraint. Default true.
    pub rest_friction: bool,
    /// Include viscous friction `b_j q'_j ṡ` (conservatively linearised, see the crate docs). Default true.
    pub viscous: bool,
    /// Re-linearisations of the viscous term after the first, friction-free pass (each one is
    /// conservative; the fastest is kept). Default 4.
    pub viscous_iterations: usize,
    /// Jerk limit of every joint when `jerk_limits` is `None` (rad/s³). Default 5000.
    pub jerk_limit: f64,
    /// Optional per-joint jerk limits, length `nv` (rad/s³); overrides `jerk_limit`.
    pub jerk_limits: Option<Vec<f64>>,
    /// Grid intervals of the jerk-limited re-parameterization (its sequential QPs grow with it).
    /// Default 100.
    pub jerk_grid_intervals: usize,
    /// Maximum number of convex subproblems (QPs) of the jerk-limited variant. Default 30.
    pub jerk_max_iterations: usize,
    /// The jerk-limited iterations stop when the duration improves by less than this (relative)
    /// once the trust region has reached `jerk_trust_min`. Default 1e-4.
    pub jerk_tolerance: f64,
    /// Smallest trust-region ratio `ρ` (`x ≤ (1 + ρ) x̄`); the jerk bound is conservative by a
    /// factor `sqrt(1 + ρ)` at convergence. Default 0.004.
    pub jerk_trust_min: f64,
    /// Sampling period of [`crate::Topp::check`] (s). Default 1e-3 (1 kHz).
    pub check_dt: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            grid_intervals: 200,
            discretization: Discretization::default(),
            torque_scale: 1.0,
            velocity_scale: 1.0,
            coulomb: true,
            rest_friction: true,
            viscous: true,
            viscous_iterations: 4,
            jerk_limit: DEFAULT_JERK_LIMIT,
            jerk_limits: None,
            jerk_grid_intervals: 100,
            jerk_max_iterations: 30,
            jerk_tolerance: 1e-4,
            jerk_trust_min: 0.004,
            check_dt: 1e-3,
        }
    }
}

impl Settings {
    /// Rejects out-of-range settings; `nv` is the robot's joint count (for `jerk_limits`).
    pub fn validate(&self, nv: usize) -> Result<(), ToppError> {
        let bad =
            |field: &'static str, reason: String| Err(ToppError::InvalidSettings { field, reason });
        if !(2..=100_000).contains(&self.grid_intervals) {
            return bad(
                "grid_intervals",
                format!("{} not in 2..=100000", self.grid_intervals),
            );
        }
        if !(8..=2000).contains(&self.jerk_grid_intervals) {
            return bad(
                "jerk_grid_intervals",
                format!("{} not in 8..=2000", self.jerk_grid_intervals),
            );
        }
        if let Err((field, reason)) = tomp_dynamics::check_torque_scale(self.torque_scale) {
            return bad(field, reason);
        }
        if !(self.velocity_scale > 0.0 && self.velocity_scale <= 1.0) {
            return bad(
                "velocity_scale",
                format!("{} not in (0, 1]", self.velocity_scale),
            );
        }
        if let Err((field, reason)) =
            tomp_dynamics::check_jerk_limits(self.jerk_limit, self.jerk_limits.as_deref(), nv)
        {
            return bad(field, reason);
        }
        if self.jerk_max_iterations == 0 {
            return bad("jerk_max_iterations", "must be at least 1".into());
        }
        if !(self.jerk_tolerance > 0.0 && self.jerk_tolerance < 1.0) {
            return bad(
                "jerk_tolerance",
                format!("{} not in (0, 1)", self.jerk_tolerance),
            );
        }
        if !(self.jerk_trust_min > 0.0 && self.jerk_trust_min <= 1.0) {
            return bad(
                "jerk_trust_min",
                format!("{} not in (0, 1]", self.jerk_trust_min),
            );
        }
        if !(self.check_dt > 0.0 && self.check_dt <= 0.1) {
            return bad("check_dt", format!("{} not in (0, 0.1] s", self.check_dt));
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
        for (s, field) in [
            (
                Settings {
                    torque_scale: 1.2,
                    ..Default::default()
                },
                "torque_scale",
            ),
            (
                Settings {
                    jerk_limits: Some(vec![1.0; 5]),
                    ..Default::default()
                },
                "jerk_limits",
            ),
            (
                Settings {
                    grid_intervals: 1,
                    ..Default::default()
                },
                "grid_intervals",
            ),
            (
                Settings {
                    jerk_limit: f64::NAN,
                    ..Default::default()
                },
                "jerk_limit",
            ),
            (
                Settings {
                    check_dt: 0.0,
                    ..Default::default()
                },
                "check_dt",
            ),
        ] {
            match s.validate(6) {
                Err(ToppError::InvalidSettings { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: expected InvalidSettings, got {other:?}"),
            }
        }
    }
}
