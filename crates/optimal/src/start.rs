//! The state a motion starts in, and the checks that refuse a start no motion can follow.
//!
//! A start moving at `v0` with acceleration `a0` is refused (before any iteration) when no
//! motion within the kinematic limits exists at all: `|v0|` over the velocity limit; a joint
//! still accelerating outward (`a0` of `v0`'s sign, or any `a0` from `v0 = 0`) so that,
//! braking at the jerk bound `J` from the first instant, its velocity peaks at
//! `v0 + sign(a0) a0² / (2 J)` over the limit; and a joint that cannot
//! stop before its position limit braking at the jerk bound with unbounded acceleration (the
//! quickest stop: jerk `-J` from the start until the velocity reaches zero, see
//! [`excursion`]). The position limits of the start itself are checked with the goal's.

use crate::{OptimalError, RobotDynamics};

/// The state a motion starts in: positions, velocities and accelerations (length `nv` each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartState<'a> {
    /// Positions (rad or m).
    pub q: &'a [f64],
    /// Velocities (rad/s or m/s).
    pub qd: &'a [f64],
    /// Accelerations (rad/s² or m/s²).
    pub qdd: &'a [f64],
}

impl<'a> StartState<'a> {
    /// A start moving at `qd` with acceleration `qdd` at `q`.
    pub fn new(q: &'a [f64], qd: &'a [f64], qdd: &'a [f64]) -> Self {
        Self { q, qd, qdd }
    }

    /// Whether every velocity and acceleration is zero (a rest-to-rest query).
    pub fn is_at_rest(&self) -> bool {
        self.qd.iter().chain(self.qdd).all(|v| *v == 0.0)
    }
}

/// The farthest a joint at velocity `v` and acceleration `a` moves in the positive direction
/// when it brakes as quickly as the jerk bound `jmax` allows (acceleration unbounded): jerk
/// `-jmax` from the start gives the smallest acceleration, velocity and position at every
/// instant, so its position where the velocity falls through zero (or 0 if it never rises
/// above zero) bounds every motion's maximum from below.
pub(crate) fn excursion(v: f64, a: f64, jmax: f64) -> f64 {
    // v(t) = v + a t - J t²/2; the larger root is where the velocity falls through zero.
    let disc = a * a + 2.0 * jmax * v;
    if disc < 0.0 {
        return 0.0;
    }
    let t = (a + disc.sqrt()) / jmax;
    if t <= 0.0 {
        return 0.0;
    }
    (v * t + a * t * t / 2.0 - jmax * t * t * t / 6.0).max(0.0)
}

/// The duration of the quickest stop of [`excursion`] in the direction of motion (s): a
/// kinematic time scale of the start.
pub(crate) fn braking_time(v: f64, a: f64, jmax: f64) -> f64 {
    let (v, a) = if v < 0.0 || (v == 0.0 && a < 0.0) {
        (-v, -a)
    } else {
        (v, a)
    };
    let disc = (a * a + 2.0 * jmax * v).max(0.0);
    ((a + disc.sqrt()) / jmax).max(0.0)
}

/// Dimension, finiteness and the refusals of the module docs.
pub(crate) fn validate_start<D: RobotDynamics + ?Sized>(
    dynamics: &D,
    start: &StartState,
    jerk_limit: impl Fn(usize) -> f64,
) -> Result<(), OptimalError> {
    start.check_against(
        dynamics.lower(),
        dynamics.upper(),
        dynamics.velocity_limit(),
        jerk_limit,
    )
}

impl StartState<'_> {
    /// The checks [`crate::Workspace::solve_state`] runs on a start before any iteration, against
    /// explicit limits (length `n` each, `n` = `velocity_limit.len()`; `q` must have that length,
    /// it is not checked here): `qd` and `qdd` of length `n`
    /// ([`OptimalError::DimensionMismatch`]) and finite ([`OptimalError::NonFinite`]), then the
    /// refusals of the module docs ([`OptimalError::StartVelocityOverLimit`],
    /// [`OptimalError::StartVelocityPeak`], [`OptimalError::StartCannotStop`]), the first joint
    /// that fails named. `jerk_limit(j)` is joint `j`'s jerk bound (`Settings::jerk_limit_of`).
    pub fn check_against(
        &self,
        lower: &[f64],
        upper: &[f64],
        velocity_limit: &[f64],
        jerk_limit: impl Fn(usize) -> f64,
    ) -> Result<(), OptimalError> {
        let n = velocity_limit.len();
        for (what, v) in [("qd_start", self.qd), ("qdd_start", self.qdd)] {
            OptimalError::check_vector(what, v, n)?;
        }
        for joint in 0..n {
            let (q, v, a, jm) = (
                self.q[joint],
                self.qd[joint],
                self.qdd[joint],
                jerk_limit(joint),
            );
            let limit = velocity_limit[joint];
            if v.abs() > limit {
                return Err(OptimalError::StartVelocityOverLimit {
                    joint,
                    value: v,
                    limit,
                });
            }
            if a != 0.0 && a * v >= 0.0 {
                // Accelerating outward (or from rest): jerk -J from now peaks at v + a²/(2J).
                let peak = v + a.signum() * a * a / (2.0 * jm);
                if peak.abs() > limit {
                    return Err(OptimalError::StartVelocityPeak { joint, peak, limit });
                }
            }
            let (reach_up, reach_lo) = (q + excursion(v, a, jm), q - excursion(-v, -a, jm));
            if reach_up > upper[joint] {
                return Err(OptimalError::StartCannotStop {
                    joint,
                    reach: reach_up,
                    limit: upper[joint],
                });
            }
            if reach_lo < lower[joint] {
                return Err(OptimalError::StartCannotStop {
                    joint,
                    reach: reach_lo,
                    limit: lower[joint],
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quickest stop against a fine simulation of jerk -J.
    #[test]
    fn excursion_is_the_quickest_stop() {
        for (v, a, j) in [
            (1.0, 0.0, 10.0),
            (0.5, 3.0, 20.0),
            (1.0, -2.0, 5.0),
            (-0.5, 4.0, 8.0),
        ] {
            let (mut q, mut vv, mut aa, mut peak) = (0.0f64, v, a, 0.0f64);
            let dt = 1e-6;
            for _ in 0..10_000_000 {
                q += vv * dt + aa * dt * dt / 2.0 - j * dt * dt * dt / 6.0;
                vv += aa * dt - j * dt * dt / 2.0;
                aa -= j * dt;
                peak = peak.max(q);
                if vv < 0.0 && aa < 0.0 {
                    break;
                }
            }
            let e = excursion(v, a, j);
            assert!((e - peak).abs() < 1e-5, "{v} {a} {j}: {e} vs {peak}");
        }
        assert_eq!(excursion(-1.0, 0.0, 10.0), 0.0);
    }
}
