//! The planned trajectory at the control rate and its exact resampling.

use serde::{Deserialize, Serialize};
use std::borrow::Cow;
pub use tomp_traj::State;
pub(crate) use tomp_traj::hermite5;
use tomp_traj::{SampledTrajectory, hermite_state_into};

/// The planned trajectory, sampled at the control rate: sample k at `times[k]` (k dt, and the
/// last exactly at the duration); per-sample arrays are sample-major (`k * dof + j`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Joints.
    pub dof: usize,
    /// Control period (s).
    pub dt: f64,
    /// Sample times, length K (s).
    pub times: Vec<f64>,
    /// Positions, K x dof (rad).
    pub q: Vec<f64>,
    /// Velocities, K x dof (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations, K x dof (rad/s²).
    pub qdd: Vec<f64>,
    /// Jerks, K x dof (rad/s³).
    pub jerk: Vec<f64>,
    /// Joint torques by full RNEA for the requested payload, exact-sign friction, K x dof (N·m).
    pub tau: Vec<f64>,
}

impl Trajectory {
    /// Duration (s): time of the last sample.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// State at time `t` (s; clamped to [0, duration]); allocating convenience over
    /// [`Trajectory::at_time_into`].
    pub fn at_time(&self, t: f64) -> State {
        let n = self.dof;
        let mut s = State {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        self.at_time_into(t, &mut s.q, &mut s.qd, &mut s.qdd);
        s
    }

    /// State at time `t` by quintic Hermite interpolation of the neighbouring samples (matches
    /// position, velocity and acceleration at every sample; between samples the error against
    /// the decoder is O(dt^6) in position). Times outside [0, duration] are clamped (the motion
    /// is at rest there). Slices have length dof. No allocation.
    pub fn at_time_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let samples = (&self.times[..], &self.q[..], &self.qd[..], &self.qdd[..]);
        hermite_state_into(samples, self.dof, t, (q, qd, qdd));
    }
}

/// The samples at the control rate and their quintic Hermite interpolation
/// ([`Trajectory::at_time_into`]).
impl SampledTrajectory for Trajectory {
    fn dof(&self) -> usize {
        self.dof
    }

    fn duration(&self) -> f64 {
        Trajectory::duration(self)
    }

    fn len(&self) -> usize {
        Trajectory::len(self)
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
        self.at_time_into(t, q, qd, qdd);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trait reads the same samples and the same interpolation as the inherent methods.
    #[test]
    fn the_trait_is_the_inherent_api() {
        let (dof, dt) = (2, 0.004);
        let times: Vec<f64> = (0..6).map(|k| k as f64 * dt).collect();
        let f = |k: usize, j: usize, d: f64| ((k * 31 + j * 7) % 13) as f64 * d;
        let arr = |d: f64| {
            (0..6 * dof)
                .map(|i| f(i / dof, i % dof, d))
                .collect::<Vec<_>>()
        };
        let tr = Trajectory {
            dof,
            dt,
            times,
            q: arr(1e-3),
            qd: arr(1e-2),
            qdd: arr(1e-1),
            ..Trajectory::default()
        };
        let s: &dyn SampledTrajectory = &tr;
        assert_eq!((s.dof(), s.len(), s.duration()), (dof, 6, tr.duration()));
        assert_eq!(&s.times()[..], &tr.times[..]);
        assert_eq!(&s.positions()[..], &tr.q[..]);
        for t in [-1.0, 0.0, 0.0013, 0.004, 0.0171, 0.02, 1.0] {
            assert_eq!(s.state(t), tr.at_time(t), "{t}");
        }
    }
}
