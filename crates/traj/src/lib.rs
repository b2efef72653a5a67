//! # tomp-traj: one vocabulary for sampled trajectories
//!
//! Four crates of the workspace hold a multi-joint trajectory, each in the form its algorithm
//! needs: `tomp_dmp3::Trajectory` (a decoded motion, sampled), `tomp_optimal::Trajectory`
//! (knots with constant jerk between them), `tomp_topp::Trajectory` (a path and its time
//! parameterisation) and `tomp_planner::Trajectory` (a plan at the control rate, with torques).
//! Their data differ, so they stay four types; [`SampledTrajectory`] is what they share: the
//! joint count, the duration, the times and states of the samples they are known at, and the
//! state at any time by the interpolation each type defines (each type's own numbers: the trait
//! only gives them one name).
//!
//! The sampled types interpolate between their samples with [`hermite_state_into`] (quintic
//! Hermite, matching position, velocity and acceleration at every sample).
//!
//! Joint counts are `dof` here and in every public API of the workspace; `nv` (the dimension of
//! the velocity space) is kept only in the rigid-body algorithms (`tomp_dynamics::Model::nv`,
//! the optimal solver's `RobotDynamics::nv`), where it is the standard symbol.
#![deny(missing_docs)]

mod hermite;

pub use hermite::{hermite_state_into, hermite5};
use std::borrow::Cow;

/// One state of a trajectory, each vector of length dof.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Positions (rad).
    pub q: Vec<f64>,
    /// Velocities (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations (rad/s²).
    pub qdd: Vec<f64>,
}

/// A rest-to-rest multi-joint trajectory known at `len()` samples (or knots) at increasing
/// times from 0 to the duration, with an interpolation between them.
///
/// Per-sample arrays are sample-major: entry `k * dof + j` is joint `j` at sample `k`. The
/// arrays are borrowed where the type stores them and computed where it does not.
pub trait SampledTrajectory {
    /// Number of joints.
    fn dof(&self) -> usize;

    /// Duration (s): the time of the last sample, 0 when there is none.
    fn duration(&self) -> f64;

    /// Number of samples K.
    fn len(&self) -> usize;

    /// True when there is no sample.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample times, length K (s).
    fn times(&self) -> Cow<'_, [f64]>;

    /// Positions at the samples, K x dof (rad).
    fn positions(&self) -> Cow<'_, [f64]>;

    /// Velocities at the samples, K x dof (rad/s).
    fn velocities(&self) -> Cow<'_, [f64]>;

    /// Accelerations at the samples, K x dof (rad/s²).
    fn accelerations(&self) -> Cow<'_, [f64]>;

    /// The state at time `t` (s; clamped to `[0, duration]`) by the type's interpolation, into
    /// slices of length dof.
    fn state_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);

    /// The state at time `t`; allocating convenience over [`SampledTrajectory::state_into`].
    fn state(&self, t: f64) -> State {
        let n = self.dof();
        let mut s = State {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        self.state_into(t, &mut s.q, &mut s.qd, &mut s.qdd);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples of a cubic in time, the smallest type that implements the trait.
    struct Cubic {
        times: Vec<f64>,
        q: Vec<f64>,
        qd: Vec<f64>,
        qdd: Vec<f64>,
    }

    impl Cubic {
        fn new(k: usize) -> Self {
            let times: Vec<f64> = (0..k).map(|i| i as f64 * 0.01).collect();
            let f = |t: f64| [t * t * t - t, 2.0 * t * t];
            let d = |t: f64| [3.0 * t * t - 1.0, 4.0 * t];
            let dd = |t: f64| [6.0 * t, 4.0];
            Cubic {
                q: times.iter().flat_map(|&t| f(t)).collect(),
                qd: times.iter().flat_map(|&t| d(t)).collect(),
                qdd: times.iter().flat_map(|&t| dd(t)).collect(),
                times,
            }
        }
    }

    impl SampledTrajectory for Cubic {
        fn dof(&self) -> usize {
            2
        }
        fn duration(&self) -> f64 {
            self.times.last().copied().unwrap_or(0.0)
        }
        fn len(&self) -> usize {
            self.times.len()
        }
        fn times(&self) -> Cow<'_, [f64]> {
            Cow::Borrowed(&self.times)
        }
        fn positions(&self) -> Cow<'_, [f64]> {
            Cow::Borrowed(&self.q)
        }
        fn velocities(&self) -> Cow<'_, [f64]> {
            Cow::Borrowed(&self.qd)
        }
        fn accelerations(&self) -> Cow<'_, [f64]> {
            Cow::Borrowed(&self.qdd)
        }
        fn state_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
            hermite_state_into(
                (&self.times, &self.q, &self.qd, &self.qdd),
                2,
                t,
                (q, qd, qdd),
            );
        }
    }

    #[test]
    fn hermite_reproduces_a_cubic_and_clamps() {
        let c = Cubic::new(11);
        let tr: &dyn SampledTrajectory = &c;
        assert_eq!(tr.len(), 11);
        assert!(!tr.is_empty());
        for k in 0..11 {
            let s = tr.state(tr.times()[k]);
            assert_eq!(s.q, tr.positions()[2 * k..2 * k + 2]);
        }
        for t in [0.0123, 0.05, 0.0999] {
            let s = tr.state(t);
            assert!((s.q[0] - (t * t * t - t)).abs() < 1e-12, "{t}");
            assert!((s.qd[1] - 4.0 * t).abs() < 1e-10, "{t}");
            assert!((s.qdd[0] - 6.0 * t).abs() < 1e-8, "{t}");
        }
        assert_eq!(tr.state(-1.0), tr.state(0.0));
        assert_eq!(tr.state(1.0), tr.state(tr.duration()));
        assert_eq!(tr.state(f64::NAN), tr.state(0.0));
        let one = Cubic::new(1);
        assert_eq!(one.state(0.5).q, one.q);
    }
}
