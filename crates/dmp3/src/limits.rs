//! Keeping a primitive's path inside joint limits and its speed under velocity limits by the
//! smallest change of its weights.
//!
//! A regression predicts weights with some error; where the true motion rides a joint limit or
//! cruises at a velocity limit (time-optimal motions do both), the predicted path can cross the
//! limit by a few milliradians, or overshoot the speed by a few percent, which uniform time
//! scaling would pay for over the whole motion. The decoded position of joint \(j\) on the RK4
//! grid is affine in its weights,
//! \(y_j(s_k) = g_j + e_{0j} r^{free}(s_k) + \kappa_j \sum_a w_a r_a(s_k)\), and so is its velocity
//! \(\dot y_j(s_k) = T^{-1} (e_{0j} r'^{free}(s_k) + \kappa_j \sum_a w_a r'_a(s_k))\) (\(s = t / T\),
//! \(\tau = 1\)). The smallest weight change \(\Delta w\) (Euclidean norm) that puts the active
//! grid nodes \(A\) on their bound (guarded position limit or speed limit) and leaves the end
//! state (position, velocity, acceleration at \(s = 1\)) unchanged solves
//! \[ \min \|\Delta w\|^2 \ \text{s.t.}\ E\,\Delta w = 0,\ R_A \Delta w = b_A, \]
//! i.e. \(\Delta w = C^T (C C^T)^{-1} [0; b_A]\) with \(C = [E; R_A]\), the rows of \(R_A\) being
//! \(\kappa_j r_a(s_k)\) or \(\kappa_j r'_a(s_k) / T\). Nodes are added one at a time (the worst
//! violation first, position excursions relative to the joint's range and speed excess relative
//! to its limit) until none is left. Because the correction is a smooth combination of basis
//! responses, the corrected path stays smooth and rests at the goal; since the end position is
//! kept, the distance is covered in the same time, so capping a speed peak raises the speed
//! elsewhere (the caller re-checks torque). [`NodeBound`]s add bounds on the position, velocity
//! or acceleration (rows \(\kappa_j r''_a(s_k) / T^2\)) of one joint at single instants, e.g. the
//! acceleration a torque limit allows there.
//!
//! The correction itself is in `keep_within.rs`; this file holds what its callers see.

#[cfg(doc)]
use crate::Dmp;
use crate::Error;

/// What [`Dmp::keep_within_limits`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitCorrection {
    /// Joints whose weights were changed.
    pub joints: usize,
    /// Largest excursion beyond the guarded limits before the correction (rad), 0 if none.
    pub max_excursion: f64,
    /// Largest excursion left after the correction (rad), on the RK4 grid.
    pub residual: f64,
    /// Largest absolute change of a weight.
    pub max_weight_change: f64,
    /// Largest speed excess over the half-guarded speed bound before the correction, relative
    /// to the speed limit (0.05: 5 % over), 0 if none or speeds unbounded.
    pub max_velocity_excess: f64,
    /// Largest relative speed excess left after the correction, on the RK4 grid.
    pub velocity_residual: f64,
    /// Largest violation of a [`NodeBound`] before the correction (its units), 0 if none.
    pub max_node_excess: f64,
    /// Largest violation of a [`NodeBound`] left after the correction.
    pub node_residual: f64,
}

/// What "smallest change" means in [`Dmp::keep_within`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CorrectionMetric {
    /// Euclidean norm of the weight change.
    Weights,
    /// Mean square change of the decoded acceleration over the RK4 grid (plus a relative ridge
    /// of 1e-9 on the weights): the change a robot feels as torque, so a correction spreads
    /// over the motion instead of bending it sharply near the active nodes. Default.
    #[default]
    Acceleration,
}

/// Buffers of [`Dmp::keep_within_with`] (grown on first use, reused after).
#[derive(Debug, Clone, Default)]
pub struct LimitScratch {
    /// The active-set system and the scan grid of the joint being corrected.
    pub(crate) set: ActiveSet,
    /// See [`LimitScratch::set_scan_residuals`].
    pub(crate) scan_residuals: bool,
    /// The current joint's node bounds: (node, derivative, lower, upper).
    pub(crate) joint_bounds: Vec<(usize, usize, f64, f64)>,
}

/// The state one joint's correction builds up (its steps: `keep_within.rs`).
#[derive(Debug, Clone, Default)]
pub(crate) struct ActiveSet {
    /// The rows of C in metric space, row-major, `m` each.
    pub(crate) rows: Vec<f64>,
    /// `b = [0; targets - value_A(w0)]`, one entry per row.
    pub(crate) rhs: Vec<f64>,
    /// `L^-1 rhs` for the Cholesky factor `L` of the rows so far: one entry more per row.
    pub(crate) fwd: Vec<f64>,
    /// The active nodes: (node, derivative).
    pub(crate) active: Vec<(usize, usize)>,
    /// Packed lower Cholesky factor of `C C^T` (see `linalg::push_row`).
    pub(crate) chol: Vec<f64>,
    /// The joint's weights before the correction.
    pub(crate) w0: Vec<f64>,
    /// The row being added.
    pub(crate) r: Vec<f64>,
    /// The weight change (with the kernel: its metric-space image `u` until the last solve).
    pub(crate) dw: Vec<f64>,
    /// `(C C^T)^-1 rhs`.
    pub(crate) z: Vec<f64>,
    /// Work row of `linalg::push_row`.
    pub(crate) tmp: Vec<f64>,
    /// Position and velocity at every grid node (see `response::grid_values`).
    pub(crate) grid: Vec<f64>,
    /// The same before the correction of the current joint.
    pub(crate) grid0: Vec<f64>,
    /// Per row of C: (node, derivative, scale) of its basis response (see `GridKernel`).
    pub(crate) row_nodes: Vec<(usize, usize, f64)>,
    /// Each node bound's value at the weights before the correction (kernel path).
    pub(crate) base: Vec<f64>,
    /// `taken[d (n + 1) + k]`: derivative `d` at node `k` is within the separation of an
    /// active node of the same derivative (not a candidate).
    pub(crate) taken: Vec<bool>,
}

impl LimitScratch {
    /// With `on`, the residuals of a correction ([`LimitCorrection`]'s `residual`,
    /// `velocity_residual`) come from the scan's grid, which the grid kernel updates in single
    /// precision (about 1e-6 of the motion), instead of an exact evaluation of the corrected
    /// joint's grid (one product of the basis responses with the weights per corrected joint).
    /// The corrected weights are the same either way. Off by default.
    pub fn set_scan_residuals(&mut self, on: bool) {
        self.scan_residuals = on;
    }

    /// Room for `n` node bounds on one joint (a torque correction has up to one per output
    /// sample), so that a correction with that many allocates nothing.
    pub fn reserve_node_bounds(&mut self, n: usize) {
        self.set.base.reserve(n.saturating_sub(self.set.base.len()));
        self.joint_bounds
            .reserve(n.saturating_sub(self.joint_bounds.len()));
    }

    /// Buffers sized for `settings` (its basis functions and RK4 grid) and up to `max_nodes`
    /// active nodes, so that not even the first call grows them.
    pub fn with_capacity(settings: &crate::Settings, max_nodes: usize) -> Self {
        let n_basis = settings.n_basis;
        let r = 3 + max_nodes;
        Self {
            set: ActiveSet {
                rows: Vec::with_capacity(r * n_basis),
                rhs: Vec::with_capacity(r),
                fwd: Vec::with_capacity(r),
                active: Vec::with_capacity(max_nodes),
                chol: Vec::with_capacity(r * (r + 1) / 2),
                w0: Vec::with_capacity(n_basis),
                r: Vec::with_capacity(n_basis),
                dw: Vec::with_capacity(n_basis),
                z: Vec::with_capacity(r),
                tmp: Vec::with_capacity(r),
                grid: Vec::with_capacity(2 * (settings.rk4_steps + 1)),
                grid0: Vec::with_capacity(2 * (settings.rk4_steps + 1)),
                row_nodes: Vec::with_capacity(r),
                base: Vec::new(),
                taken: Vec::with_capacity(3 * (settings.rk4_steps + 1)),
            },
            scan_residuals: false,
            joint_bounds: Vec::new(),
        }
    }
}

/// Bounds for [`Dmp::keep_within`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLimits<'a> {
    /// Lower joint limits (rad), one per joint.
    pub lower: &'a [f64],
    /// Upper joint limits (rad), one per joint.
    pub upper: &'a [f64],
    /// Distance kept from the joint limits (rad, >= 0).
    pub guard: f64,
    /// Speed limits at \(\tau = 1\) (rad/s, > 0), one per joint; `None`: speed is not bounded.
    pub max_velocity: Option<&'a [f64]>,
    /// Relative distance kept below the speed limits (in [0, 1)): speeds over
    /// `(1 - velocity_guard / 2) * max_velocity` are pulled down to
    /// `(1 - velocity_guard) * max_velocity`.
    pub velocity_guard: f64,
    /// Largest number of active grid nodes per joint (> 0).
    pub max_nodes: usize,
    /// The norm of the change that is minimised.
    pub metric: CorrectionMetric,
    /// Extra bounds at single instants (empty: none), e.g. the acceleration window a torque
    /// limit allows there, linearised by the caller.
    pub node_bounds: &'a [NodeBound],
}

/// A bound on one joint's decoded position, velocity or acceleration at one instant, for
/// [`PathLimits::node_bounds`]. Values in physical units at \(\tau = 1\); an infinite side is no
/// bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeBound {
    /// Joint index.
    pub joint: usize,
    /// Normalised time \(s = t / T\) in [0, 1] (taken at the nearest RK4 grid node).
    pub s: f64,
    /// 0: position (rad), 1: velocity (rad/s), 2: acceleration (rad/s^2).
    pub derivative: usize,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound (>= lower).
    pub upper: f64,
}

impl PathLimits<'_> {
    /// Rejects limits that do not fit a primitive of `nj` joints or are out of range.
    pub(crate) fn check(&self, nj: usize) -> Result<(), Error> {
        let lists = [
            ("lower", Some(self.lower)),
            ("upper", Some(self.upper)),
            ("max_velocity", self.max_velocity),
        ];
        for (what, v) in lists {
            if let Some(v) = v
                && v.len() != nj
            {
                return Err(Error::LengthMismatch {
                    what,
                    expected: nj,
                    got: v.len(),
                });
            }
        }
        let bad = |name: &'static str, value: f64, reason: &'static str| Error::InvalidSetting {
            name,
            value,
            reason,
        };
        if !(self.guard >= 0.0 && self.guard.is_finite()) {
            return Err(bad("guard", self.guard, "must be finite and >= 0"));
        }
        if !(0.0..1.0).contains(&self.velocity_guard) {
            return Err(bad(
                "velocity_guard",
                self.velocity_guard,
                "must be in [0, 1)",
            ));
        }
        if self.max_nodes == 0 {
            return Err(bad("max_nodes", 0.0, "must be > 0"));
        }
        for b in self.node_bounds {
            let ok = b.joint < nj
                && b.derivative <= 2
                && (0.0..=1.0).contains(&b.s)
                && !b.lower.is_nan()
                && !b.upper.is_nan()
                && b.lower <= b.upper;
            if !ok {
                return Err(bad(
                    "node_bounds",
                    b.joint as f64,
                    "each bound needs joint < joints, derivative <= 2, s in [0, 1], lower <= upper",
                ));
            }
        }
        if let Some(v) = self.max_velocity
            && let Some(&bad_v) = v.iter().find(|v| !(**v > 0.0 && v.is_finite()))
        {
            return Err(bad(
                "max_velocity",
                bad_v,
                "every speed limit must be finite and > 0",
            ));
        }
        Ok(())
    }
}
