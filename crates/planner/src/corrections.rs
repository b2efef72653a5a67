//! Corrections of a predicted path before any slow-down: joint-limit and speed overshoots, and
//! torque spikes, each removed by the smallest weight change that keeps the end state.

use crate::planner::{PlanScratch, Planner};
use tomp_dmp3::NodeBound;

impl Planner {
    /// Acceleration bounds into `s.bounds`: at every sample where |tau_j| > `target` tau_max_j,
    /// the acceleration of joint j that brings it to the target with the torque linearised as
    /// `M_jj(q) Delta qdd_j` (the other joints' accelerations and the velocity terms held).
    pub(crate) fn torque_bounds(&self, s: &mut PlanScratch, tau: &[f64], target: f64) {
        let d = self.model.dof;
        let k = s.dec.times.len();
        s.bounds.clear();
        let Some(&t_f) = s.dec.times.last() else {
            return;
        };
        if t_f <= 0.0 {
            return;
        }
        for i in 0..k {
            let row = &tau[i * d..(i + 1) * d];
            if !row
                .iter()
                .zip(&self.tau_max)
                .any(|(t, m)| t.abs() > target * m)
            {
                continue;
            }
            let mjj = &mut s.mass_diagonal;
            tomp_dynamics::mass_matrix_diagonal(
                &s.full,
                &mut s.data,
                &s.dec.q[i * d..(i + 1) * d],
                mjj,
            );
            for j in 0..d {
                let (t, lim) = (row[j], target * self.tau_max[j]);
                if t.abs() <= lim || mjj[j] <= 0.0 || s.still[j] {
                    continue;
                }
                let a = s.dec.qdd[i * d + j] + (t.signum() * lim - t) / mjj[j];
                let (lower, upper) = if t > 0.0 {
                    (f64::NEG_INFINITY, a)
                } else {
                    (a, f64::INFINITY)
                };
                s.bounds.push(NodeBound {
                    joint: j,
                    s: (s.dec.times[i] / t_f).clamp(0.0, 1.0),
                    derivative: 2,
                    lower,
                    upper,
                });
            }
        }
    }
}
