//! A plan as the goal of a ROS 2 `control_msgs/action/FollowJointTrajectory` action.
//!
//! The structs mirror the message types field for field (`builtin_interfaces/msg/Duration`,
//! `trajectory_msgs/msg/JointTrajectoryPoint`, `trajectory_msgs/msg/JointTrajectory`), with only
//! the fields a plan fills: the goal's tolerances and the trajectory's header are left to their
//! defaults (the controller's own tolerances; a zero stamp, which means "start now").
//! [`FollowJointTrajectoryGoal::to_yaml`] writes it as the YAML that `ros2 action send_goal`
//! takes. This crate links no ROS library.

use crate::{PlanError, Trajectory};
use serde::Serialize;

/// `builtin_interfaces/msg/Duration`: `sec` whole seconds plus `nanosec < 1e9` nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct RosDuration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, `0..1_000_000_000`.
    pub nanosec: u32,
}

impl RosDuration {
    /// The duration `t` seconds rounded to the nearest nanosecond. `None` when `t` is negative,
    /// not finite, or beyond `i32::MAX` seconds.
    pub fn from_secs_f64(t: f64) -> Option<RosDuration> {
        let ns = (t * 1e9).round();
        if !(ns >= 0.0 && ns < (i32::MAX as f64 + 1.0) * 1e9) {
            return None;
        }
        let ns = ns as u64;
        Some(RosDuration {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        })
    }

    /// In nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
}

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one sample, every vector of the joint count
/// (`effort` empty unless asked for).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct JointTrajectoryPoint {
    /// Positions (rad).
    pub positions: Vec<f64>,
    /// Velocities (rad/s).
    pub velocities: Vec<f64>,
    /// Accelerations (rad/s²).
    pub accelerations: Vec<f64>,
    /// Joint torques (N·m), or empty.
    pub effort: Vec<f64>,
    /// Time of the sample from the start of the motion.
    pub time_from_start: RosDuration,
}

/// `trajectory_msgs/msg/JointTrajectory` without its header.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct JointTrajectory {
    /// Joint names, base to tip (the URDF chain's).
    pub joint_names: Vec<String>,
    /// One point per sample, times strictly increasing.
    pub points: Vec<JointTrajectoryPoint>,
}

/// The goal of `control_msgs/action/FollowJointTrajectory` with only its `trajectory` set.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FollowJointTrajectoryGoal {
    /// The joint trajectory to follow.
    pub trajectory: JointTrajectory,
}

impl FollowJointTrajectoryGoal {
    /// The goal of following `trajectory` (for instance resampled at the controller's rate,
    /// [`Trajectory::resample`]): one point per sample with its positions, velocities and
    /// accelerations, `effort` the sample's torque when `with_effort` (else empty: a
    /// `joint_trajectory_controller` without an effort command interface refuses points that
    /// carry one), `time_from_start` the sample time rounded to the nanosecond.
    ///
    /// The last point is at rest: its velocities and accelerations are written as exactly 0
    /// (the planner ends every plan within 1e-3 rad/s of rest, typically 1e-15; controllers
    /// check the last velocity against zero or float epsilon). When two samples round to the
    /// same nanosecond (a last step shorter than half a nanosecond), the earlier is left out,
    /// so times are strictly increasing. Errors: `joint_names` of another length than the
    /// trajectory's joints, a time that does not fit a `Duration`.
    pub fn from_trajectory(
        trajectory: &Trajectory,
        joint_names: &[String],
        with_effort: bool,
    ) -> Result<FollowJointTrajectoryGoal, PlanError> {
        let d = trajectory.dof;
        if joint_names.len() != d {
            return Err(PlanError::WrongLength {
                what: "joint_names",
                expected: d,
                got: joint_names.len(),
            });
        }
        let mut points: Vec<JointTrajectoryPoint> = Vec::with_capacity(trajectory.len());
        for (k, &t) in trajectory.times.iter().enumerate() {
            let time_from_start = RosDuration::from_secs_f64(t).ok_or(PlanError::NonFinite {
                what: "trajectory time",
                index: k,
                value: t,
            })?;
            let row = |v: &[f64]| v[k * d..(k + 1) * d].to_vec();
            let point = JointTrajectoryPoint {
                positions: row(&trajectory.q),
                velocities: row(&trajectory.qd),
                accelerations: row(&trajectory.qdd),
                effort: if with_effort {
                    row(&trajectory.tau)
                } else {
                    Vec::new()
                },
                time_from_start,
            };
            match points.last_mut() {
                Some(last) if last.time_from_start >= time_from_start => *last = point,
                _ => points.push(point),
            }
        }
        if let Some(last) = points.last_mut() {
            last.velocities.fill(0.0);
            last.accelerations.fill(0.0);
        }
        Ok(FollowJointTrajectoryGoal {
            trajectory: JointTrajectory {
                joint_names: joint_names.to_vec(),
                points,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(times: &[f64]) -> Trajectory {
        let k = times.len();
        let f = |s: f64| (0..k * 2).map(|i| s * i as f64).collect::<Vec<_>>();
        Trajectory {
            dof: 2,
            dt: 0.004,
            times: times.to_vec(),
            q: f(0.1),
            qd: f(0.2),
            qdd: f(0.3),
            jerk: f(0.4),
            tau: f(0.5),
        }
    }

    #[test]
    fn durations_round_to_the_nanosecond() {
        let d = |t| RosDuration::from_secs_f64(t).unwrap();
        assert_eq!(d(0.0), RosDuration { sec: 0, nanosec: 0 });
        assert_eq!(
            d(0.004),
            RosDuration {
                sec: 0,
                nanosec: 4_000_000
            }
        );
        assert_eq!(d(1.9999999999), RosDuration { sec: 2, nanosec: 0 });
        assert_eq!(
            d(12.3456789012),
            RosDuration {
                sec: 12,
                nanosec: 345_678_901
            }
        );
        assert_eq!(d(3.5).as_nanos(), 3_500_000_000);
        for bad in [-1e-3, f64::NAN, f64::INFINITY, 3e9] {
            assert_eq!(RosDuration::from_secs_f64(bad), None, "{bad}");
        }
    }

    #[test]
    fn one_point_per_sample_the_last_at_rest() {
        let tr = ramp(&[0.0, 0.004, 0.008, 0.0101]);
        let names = vec!["a".to_string(), "b".to_string()];
        let goal = FollowJointTrajectoryGoal::from_trajectory(&tr, &names, false).unwrap();
        let p = &goal.trajectory.points;
        assert_eq!(goal.trajectory.joint_names, names);
        assert_eq!(p.len(), 4);
        assert_eq!(p[1].positions, vec![0.1 * 2.0, 0.1 * 3.0]);
        assert_eq!(p[2].velocities, vec![0.2 * 4.0, 0.2 * 5.0]);
        assert_eq!(p[2].accelerations, vec![0.3 * 4.0, 0.3 * 5.0]);
        assert!(p.iter().all(|x| x.effort.is_empty()));
        assert_eq!(p[3].time_from_start.nanosec, 10_100_000);
        assert_eq!(p[3].positions, vec![0.1 * 6.0, 0.1 * 7.0]);
        assert_eq!(p[3].velocities, vec![0.0, 0.0]);
        assert_eq!(p[3].accelerations, vec![0.0, 0.0]);
        let goal = FollowJointTrajectoryGoal::from_trajectory(&tr, &names, true).unwrap();
        assert_eq!(goal.trajectory.points[1].effort, vec![0.5 * 2.0, 0.5 * 3.0]);
    }

    #[test]
    fn samples_in_one_nanosecond_keep_the_later() {
        let tr = ramp(&[0.0, 0.004, 0.008, 0.008 + 1e-12]);
        let names = vec!["a".to_string(), "b".to_string()];
        let goal = FollowJointTrajectoryGoal::from_trajectory(&tr, &names, false).unwrap();
        let p = &goal.trajectory.points;
        assert_eq!(p.len(), 3);
        assert_eq!(p[2].positions, vec![0.1 * 6.0, 0.1 * 7.0]);
        for w in p.windows(2) {
            assert!(w[1].time_from_start > w[0].time_from_start);
        }
    }

    #[test]
    fn wrong_joint_names_are_an_error() {
        let tr = ramp(&[0.0, 0.004]);
        let e = FollowJointTrajectoryGoal::from_trajectory(&tr, &["a".to_string()], false);
        assert!(matches!(e, Err(PlanError::WrongLength { .. })));
    }
}
