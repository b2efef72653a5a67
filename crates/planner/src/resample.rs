//! A planned trajectory resampled at another rate (a controller's), torques recomputed.
//!
//! The samples at the new rate come from the quintic Hermite interpolant of
//! [`Trajectory::at_time_into`] (positions, velocities and accelerations match at every planned
//! sample), the torques from full RNEA with the robot and payload the plan was checked with, and
//! the jerks from central differences of the resampled accelerations (one-sided at both ends).
//! The last sample is the plan's last sample: at the duration, at rest at the goal.

use crate::{PlanError, PlanInput, Planner, Trajectory};
use tomp_dynamics::{Data, Model};

/// Highest resampling rate accepted (Hz).
pub const MAX_RESAMPLE_RATE_HZ: f64 = 1e5;

/// Checks a resampling rate: finite, positive and at most [`MAX_RESAMPLE_RATE_HZ`]
/// ([`PlanError::Setting`] `rate_hz` otherwise).
pub fn check_rate(rate_hz: f64) -> Result<(), PlanError> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RESAMPLE_RATE_HZ {
        Ok(())
    } else {
        Err(PlanError::Setting {
            name: "rate_hz",
            reason: format!("{rate_hz}: must be a rate in Hz in (0, {MAX_RESAMPLE_RATE_HZ}]"),
        })
    }
}

impl Trajectory {
    /// This trajectory at `rate_hz` (allocating convenience over [`Trajectory::resample_into`]).
    /// `robot` must carry the payload the plan was checked with ([`Planner::robot_for`]).
    pub fn resample(&self, robot: &Model, rate_hz: f64) -> Result<Trajectory, PlanError> {
        let mut out = Trajectory::default();
        let mut data = Data::new(robot);
        self.resample_into(robot, &mut data, rate_hz, &mut out)?;
        Ok(out)
    }

    /// This trajectory at `rate_hz` into `out` (its buffers reused): sample `k` at
    /// `min(k / rate_hz, duration)` for `k = 0..=ceil(duration * rate_hz - 1e-9)`, so the last
    /// sample is at the duration exactly; `out.dt = 1 / rate_hz`. Positions, velocities and
    /// accelerations by quintic Hermite interpolation, torques by RNEA of `robot` (its payload
    /// and friction model as set), jerks by differences of the resampled accelerations. An empty
    /// trajectory resamples to an empty one. Errors: a bad rate ([`check_rate`]) or a robot
    /// with another number of joints.
    pub fn resample_into(
        &self,
        robot: &Model,
        data: &mut Data,
        rate_hz: f64,
        out: &mut Trajectory,
    ) -> Result<(), PlanError> {
        check_rate(rate_hz)?;
        let d = self.dof;
        if robot.nv != d {
            return Err(PlanError::WrongLength {
                what: "trajectory joints",
                expected: robot.nv,
                got: d,
            });
        }
        let dt = 1.0 / rate_hz;
        out.dof = d;
        out.dt = dt;
        for v in [
            &mut out.times,
            &mut out.q,
            &mut out.qd,
            &mut out.qdd,
            &mut out.jerk,
            &mut out.tau,
        ] {
            v.clear();
        }
        if self.is_empty() {
            return Ok(());
        }
        let t_f = self.duration();
        let n = (t_f / dt - 1e-9).ceil().max(0.0) as usize;
        let (mut q, mut qd, mut qdd) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        for k in 0..=n {
            let t = (k as f64 * dt).min(t_f);
            self.at_time_into(t, &mut q, &mut qd, &mut qdd);
            let tau = tomp_dynamics::rnea(robot, data, &q, &qd, &qdd);
            out.times.push(t);
            out.q.extend_from_slice(&q);
            out.qd.extend_from_slice(&qd);
            out.qdd.extend_from_slice(&qdd);
            out.tau.extend_from_slice(tau);
        }
        // Jerk of the interpolant by differences of the resampled accelerations.
        let k = out.times.len();
        out.jerk.resize(out.q.len(), 0.0);
        for i in 0..k {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(k - 1));
            if b > a {
                let h = out.times[b] - out.times[a];
                for j in 0..d {
                    out.jerk[i * d + j] = (out.qdd[b * d + j] - out.qdd[a * d + j]) / h;
                }
            }
        }
        Ok(())
    }

    /// Peak torque utilisation `max_{k,j} |tau_kj| / limits_j` (0 for an empty trajectory).
    pub fn peak_torque_utilization(&self, limits: &[f64]) -> f64 {
        let mut peak = 0.0f64;
        for tau in self.tau.chunks_exact(self.dof.max(1)) {
            for (t, lim) in tau.iter().zip(limits) {
                peak = peak.max(t.abs() / lim);
            }
        }
        peak
    }
}

impl Planner {
    /// The robot with the payload of `input` (centre of mass and inertia as the query gives
    /// them, else the training data's point mass): the model every plan of `input` is checked
    /// with, and what [`Trajectory::resample`] needs.
    pub fn robot_for(&self, input: &PlanInput) -> Result<Model, PlanError> {
        let mut robot = self.robot().clone();
        robot.set_payload(&self.payload_of(input)?)?;
        Ok(robot)
    }

    /// A plan of `input` resampled at `rate_hz` ([`Trajectory::resample`] with
    /// [`Planner::robot_for`]).
    pub fn resample(
        &self,
        input: &PlanInput,
        trajectory: &Trajectory,
        rate_hz: f64,
    ) -> Result<Trajectory, PlanError> {
        check_rate(rate_hz)?;
        trajectory.resample(&self.robot_for(input)?, rate_hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pendulum() -> (Planner, PlanInput) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/pendulum.tomp");
        let planner = Planner::load(path).expect("tests/data/pendulum.tomp");
        (planner, PlanInput::new(vec![-0.8], vec![0.9], 0.5))
    }

    /// At the plan's own rate the resampled trajectory is the plan: the same times, and the
    /// interpolant reproduces every sample (it matches position, velocity and acceleration
    /// there; the tolerance is rounding of the Hermite weights, a few ulps of the values).
    #[test]
    fn the_plans_own_rate_reproduces_its_samples() {
        let (planner, input) = pendulum();
        let out = planner.plan(&input).unwrap();
        let tr = &out.trajectory;
        let re = planner.resample(&input, tr, 1.0 / tr.dt).unwrap();
        assert_eq!(re.len(), tr.len());
        assert_eq!(re.dof, tr.dof);
        for k in 0..tr.len() {
            assert!((re.times[k] - tr.times[k]).abs() <= 1e-12, "time {k}");
        }
        let close = |a: &[f64], b: &[f64], tol: f64, what: &str| {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(
                    (x - y).abs() <= tol * (1.0 + y.abs()),
                    "{what}[{i}]: {x} vs {y}"
                );
            }
        };
        close(&re.q, &tr.q, 1e-12, "q");
        close(&re.qd, &tr.qd, 1e-10, "qd");
        close(&re.qdd, &tr.qdd, 1e-8, "qdd");
        // The same physics as the plan's check: the torques agree too.
        close(&re.tau, &tr.tau, 1e-8, "tau");
        // The plan's peak also covers its checks between samples: at least the samples' peak.
        let peak = re.peak_torque_utilization(planner.torque_limits());
        assert!((peak - tr.peak_torque_utilization(planner.torque_limits())).abs() < 1e-9);
        assert!(peak <= out.peak_torque_utilization + 1e-9);
    }

    /// At a controller's rates: times strictly increasing from 0, spaced by dt except the last
    /// step (which ends exactly at the duration), and the last sample at rest at the goal.
    #[test]
    fn times_increase_and_the_last_sample_is_at_rest_at_the_goal() {
        let (planner, input) = pendulum();
        let out = planner.plan(&input).unwrap();
        for rate in [100.0, 250.0, 333.0, 500.0, 1000.0] {
            let re = planner.resample(&input, &out.trajectory, rate).unwrap();
            assert_eq!(re.times[0], 0.0);
            assert_eq!(re.duration(), out.duration());
            for w in re.times.windows(2) {
                assert!(w[1] > w[0], "{rate} Hz: {} then {}", w[0], w[1]);
                assert!(w[1] - w[0] <= 1.0 / rate * (1.0 + 1e-12));
            }
            let k = re.len() - 1;
            assert!((re.q[k] - 0.9).abs() < 1e-4, "{rate} Hz: end {}", re.q[k]);
            assert!(re.qd[k].abs() < 1e-3 && re.qdd[k].abs() < 1e-2);
            assert_eq!(re.jerk.len(), re.q.len());
            assert_eq!(re.tau.len(), re.q.len());
        }
    }

    #[test]
    fn bad_rates_and_robots_are_errors() {
        let (planner, input) = pendulum();
        let out = planner.plan(&input).unwrap();
        for rate in [0.0, -250.0, f64::NAN, f64::INFINITY, 2e5] {
            let e = planner.resample(&input, &out.trajectory, rate).unwrap_err();
            assert!(
                matches!(
                    e,
                    PlanError::Setting {
                        name: "rate_hz",
                        ..
                    }
                ),
                "{e}"
            );
        }
        let mut two = out.trajectory.clone();
        two.dof = 2;
        let e = two.resample(&planner.robot_for(&input).unwrap(), 250.0);
        assert!(matches!(e, Err(PlanError::WrongLength { .. })));
        let empty = Trajectory {
            dof: 1,
            ..Trajectory::default()
        };
        let re = empty
            .resample(&planner.robot_for(&input).unwrap(), 250.0)
            .unwrap();
        assert!(re.is_empty() && re.dt == 1.0 / 250.0);
    }
}
