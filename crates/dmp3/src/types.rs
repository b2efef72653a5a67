//! Data types: weights, primitives, demonstrations and decoded trajectories.

use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use tomp_traj::{SampledTrajectory, hermite_state_into};

use crate::Error;

pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), Error> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFinite { what, index }),
        None => Ok(()),
    }
}

pub(crate) fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), Error> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            got: v.len(),
        })
    }
}

/// Forcing weights of all joints, joint-major: `data[j * n_basis + i]` is \(w_{ij}\).
///
/// The unit depends on the settings: with [`crate::TimeScale::Duration`] and no spatial factor
/// the forcing (and so each weight) is in rad per (normalised time)³, i.e. \(T^3\) times rad/s³.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// Number of joints \(J\) (`n_joints` in serialised data).
    #[serde(rename = "n_joints")]
    pub dof: usize,
    /// Number of basis functions per joint \(M\).
    pub n_basis: usize,
    /// \(J \cdot M\) weights, joint-major.
    pub data: Vec<f64>,
}

impl Weights {
    /// All-zero weights (the unforced, critically damped motion).
    pub fn zeros(dof: usize, n_basis: usize) -> Self {
        Self {
            dof,
            n_basis,
            data: vec![0.0; dof * n_basis],
        }
    }

    /// Builds weights from a flat joint-major vector (the inverse of [`Weights::as_flat`]).
    pub fn from_flat(dof: usize, n_basis: usize, data: Vec<f64>) -> Result<Self, Error> {
        check_len("flat weights", &data, dof * n_basis)?;
        check_finite("flat weights", &data)?;
        Ok(Self { dof, n_basis, data })
    }

    /// Flat joint-major view (length \(J M\)), the layout a regression learns.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }

    /// Flat joint-major copy (length \(J M\)).
    pub fn to_flat(&self) -> Vec<f64> {
        self.data.clone()
    }

    /// The \(M\) weights of joint `j`. Panics if `j >= dof`.
    pub fn joint(&self, j: usize) -> &[f64] {
        &self.data[j * self.n_basis..(j + 1) * self.n_basis]
    }

    /// Mutable weights of joint `j`. Panics if `j >= dof`.
    pub fn joint_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.data[j * self.n_basis..(j + 1) * self.n_basis]
    }

    /// Largest absolute weight.
    pub fn max_abs(&self) -> f64 {
        self.data.iter().fold(0.0, |m, w| m.max(w.abs()))
    }
}

/// One encoded motion: duration, start, goal and weights. This is what a planner stores or
/// predicts; decode it with [`crate::Dmp::decode`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Primitive {
    /// Duration \(T\) of the encoded motion at \(\tau = 1\) (s).
    pub duration: f64,
    /// Start position per joint, length \(J\) (rad).
    pub y_init: Vec<f64>,
    /// Goal position per joint, length \(J\) (rad).
    pub goal: Vec<f64>,
    /// Forcing weights, \(J \times M\).
    pub weights: Weights,
}

impl Primitive {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.y_init.len()
    }

    /// Regression output vector \((w, T)\): the flat weights followed by the duration
    /// (length \(J M + 1\), e.g. 181 for 6 joints and 30 basis functions).
    pub fn output_vector(&self) -> Vec<f64> {
        let mut v = self.weights.to_flat();
        v.push(self.duration);
        v
    }

    /// Inverse of [`Primitive::output_vector`], given the start and goal of the query.
    pub fn from_output_vector(
        output: &[f64],
        n_basis: usize,
        y_init: &[f64],
        goal: &[f64],
    ) -> Result<Self, Error> {
        let nj = y_init.len();
        check_len("goal", goal, nj)?;
        check_len("output vector", output, nj * n_basis + 1)?;
        let duration = output[nj * n_basis];
        let weights = Weights::from_flat(nj, n_basis, output[..nj * n_basis].to_vec())?;
        let p = Self {
            duration,
            y_init: y_init.to_vec(),
            goal: goal.to_vec(),
            weights,
        };
        p.check()?;
        Ok(p)
    }

    /// Checks lengths, finiteness and the duration.
    pub fn check(&self) -> Result<(), Error> {
        let nj = self.y_init.len();
        check_len("goal", &self.goal, nj)?;
        if self.weights.dof != nj {
            return Err(Error::Shape {
                expected_joints: nj,
                expected_basis: self.weights.n_basis,
                got_joints: self.weights.dof,
                got_basis: self.weights.n_basis,
            });
        }
        check_len(
            "weights",
            &self.weights.data,
            self.weights.dof * self.weights.n_basis,
        )?;
        check_finite("y_init", &self.y_init)?;
        check_finite("goal", &self.goal)?;
        check_finite("weights", &self.weights.data)?;
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(Error::NotPositive {
                what: "duration",
                value: self.duration,
            });
        }
        Ok(())
    }
}

/// A decoded (or demonstrated) multi-joint trajectory; every per-sample array is sample-major:
/// entry `k * dof + j` is joint `j` at sample `k`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Number of joints \(J\) (`n_joints` in serialised data).
    #[serde(rename = "n_joints")]
    pub dof: usize,
    /// Sample times, length \(K\) (s).
    pub times: Vec<f64>,
    /// Positions, \(K \times J\) (rad).
    pub q: Vec<f64>,
    /// Velocities, \(K \times J\) (rad/s).
    pub qd: Vec<f64>,
    /// Accelerations, \(K \times J\) (rad/s²).
    pub qdd: Vec<f64>,
    /// Jerks, \(K \times J\) (rad/s³).
    pub jerk: Vec<f64>,
}

impl Trajectory {
    /// Number of samples \(K\).
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Position of joint `j` at sample `k` (rad).
    pub fn q_at(&self, k: usize, j: usize) -> f64 {
        self.q[k * self.dof + j]
    }

    /// Duration: time of the last sample (s), 0 if empty.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// The decoded samples, and between them the quintic Hermite interpolation of their positions,
/// velocities and accelerations (as a plan's samples; decode at a smaller `dt` for finer ones).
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
        let samples = (&self.times[..], &self.q[..], &self.qd[..], &self.qdd[..]);
        hermite_state_into(samples, self.dof, t, (q, qd, qdd));
    }
}

/// A demonstration to encode: sample times from 0 to \(T\) (any spacing, strictly increasing),
/// positions, and optionally velocities, accelerations and jerks (estimated by finite differences
/// when absent). All arrays sample-major like [`Trajectory`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demo {
    /// Number of joints \(J\) (`n_joints` in serialised data).
    #[serde(rename = "n_joints")]
    pub dof: usize,
    /// Sample times, length \(K \ge 3\), `times[0] == 0`, strictly increasing (s).
    pub times: Vec<f64>,
    /// Positions, \(K \times J\) (rad).
    pub q: Vec<f64>,
    /// Velocities, \(K \times J\) (rad/s), or `None` to estimate.
    pub qd: Option<Vec<f64>>,
    /// Accelerations, \(K \times J\) (rad/s²), or `None` to estimate.
    pub qdd: Option<Vec<f64>>,
    /// Jerks, \(K \times J\) (rad/s³), or `None` to estimate (only eq. 9 and LWR use them).
    pub jerk: Option<Vec<f64>>,
}

impl Demo {
    /// Demonstration with positions only, sampled at `k * dt` (the last sample at `(K-1) dt`).
    pub fn from_positions(dof: usize, dt: f64, q: Vec<f64>) -> Self {
        let k = q.len().checked_div(dof).unwrap_or(0);
        Self {
            dof,
            times: (0..k).map(|i| i as f64 * dt).collect(),
            q,
            qd: None,
            qdd: None,
            jerk: None,
        }
    }

    /// Demonstration carrying everything a trajectory has (positions to jerks).
    pub fn from_trajectory(t: &Trajectory) -> Self {
        let opt = |v: &Vec<f64>| (!v.is_empty()).then(|| v.clone());
        Self {
            dof: t.dof,
            times: t.times.clone(),
            q: t.q.clone(),
            qd: opt(&t.qd),
            qdd: opt(&t.qdd),
            jerk: opt(&t.jerk),
        }
    }

    /// Checks shapes, times and finiteness.
    pub fn check(&self) -> Result<(), Error> {
        let k = self.times.len();
        if k < 3 {
            return Err(Error::TooFewSamples { need: 3, got: k });
        }
        if self.dof == 0 {
            return Err(Error::LengthMismatch {
                what: "n_joints",
                expected: 1,
                got: 0,
            });
        }
        check_finite("times", &self.times)?;
        if self.times[0] != 0.0 {
            return Err(Error::BadTimes { index: 0 });
        }
        if let Some(i) = (1..k).find(|&i| self.times[i] <= self.times[i - 1]) {
            return Err(Error::BadTimes { index: i });
        }
        let n = k * self.dof;
        check_len("q", &self.q, n)?;
        check_finite("q", &self.q)?;
        for (what, v) in [("qd", &self.qd), ("qdd", &self.qdd), ("jerk", &self.jerk)] {
            if let Some(v) = v {
                check_len(what, v, n)?;
                check_finite(what, v)?;
            }
        }
        Ok(())
    }

    /// Duration \(T\) = last sample time (s).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// Derivative of sample-major data `v` (K x nj) on non-uniform `times` by three-point
/// Lagrange differences (second order; one-sided at the ends).
pub(crate) fn differentiate(times: &[f64], v: &[f64], nj: usize) -> Vec<f64> {
    let k = times.len();
    let mut out = vec![0.0; v.len()];
    for i in 0..k {
        // Stencil i0, i0+1, i0+2 containing i.
        let i0 = i.saturating_sub(1).min(k - 3);
        let (t0, t1, t2) = (times[i0], times[i0 + 1], times[i0 + 2]);
        let t = times[i];
        // Derivatives of the Lagrange basis polynomials at t.
        let l0 = ((t - t1) + (t - t2)) / ((t0 - t1) * (t0 - t2));
        let l1 = ((t - t0) + (t - t2)) / ((t1 - t0) * (t1 - t2));
        let l2 = ((t - t0) + (t - t1)) / ((t2 - t0) * (t2 - t1));
        for j in 0..nj {
            out[i * nj + j] =
                l0 * v[i0 * nj + j] + l1 * v[(i0 + 1) * nj + j] + l2 * v[(i0 + 2) * nj + j];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_round_trip_and_checks() {
        let w = Weights::from_flat(2, 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        assert_eq!(w.joint(1), &[4.0, 5.0, 6.0]);
        let back = Weights::from_flat(2, 3, w.to_flat()).unwrap();
        assert_eq!(w, back);
        assert!(matches!(
            Weights::from_flat(2, 3, vec![0.0; 5]),
            Err(Error::LengthMismatch { .. })
        ));
        assert!(matches!(
            Weights::from_flat(1, 2, vec![0.0, f64::NAN]),
            Err(Error::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn output_vector_round_trip() {
        let p = Primitive {
            duration: 0.4,
            y_init: vec![0.1, 0.2],
            goal: vec![0.3, -0.2],
            weights: Weights::from_flat(2, 2, vec![1.0, 2.0, 3.0, 4.0]).unwrap(),
        };
        let y = p.output_vector();
        assert_eq!(y.len(), 5);
        let q = Primitive::from_output_vector(&y, 2, &p.y_init, &p.goal).unwrap();
        assert_eq!(p, q);
        let json = serde_json::to_string(&p).unwrap();
        let r: Primitive = serde_json::from_str(&json).unwrap();
        assert_eq!(p, r);
    }

    #[test]
    fn a_decoded_trajectory_is_a_sampled_trajectory() {
        let times = vec![0.0, 0.1, 0.2];
        let tr = Trajectory {
            dof: 2,
            q: vec![0.0, 1.0, 0.5, 1.5, 1.0, 2.0],
            qd: vec![0.0, 0.0, 7.5, 7.5, 0.0, 0.0],
            qdd: vec![0.0; 6],
            jerk: vec![0.0; 6],
            times: times.clone(),
        };
        let s: &dyn SampledTrajectory = &tr;
        assert_eq!((s.dof(), s.len(), s.duration()), (2, 3, 0.2));
        assert_eq!(&s.times()[..], &times[..]);
        assert_eq!(&s.velocities()[..], &tr.qd[..]);
        assert_eq!(s.state(0.1).q, vec![0.5, 1.5]);
        assert_eq!(s.state(5.0).q, vec![1.0, 2.0]);
        let mid = s.state(0.05);
        assert!(mid.q[0] > 0.0 && mid.q[0] < 0.5 && (mid.q[1] - mid.q[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn differentiate_is_exact_for_quadratics_on_nonuniform_grid() {
        let times = [0.0, 0.1, 0.25, 0.3, 0.5];
        let v: Vec<f64> = times.iter().map(|t| 3.0 * t * t - t + 2.0).collect();
        let d = differentiate(&times, &v, 1);
        for (t, dv) in times.iter().zip(&d) {
            assert!((dv - (6.0 * t - 1.0)).abs() < 1e-12, "{t} {dv}");
        }
    }
}
