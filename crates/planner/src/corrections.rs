//! Corrections of a predicted path before any slow-down: joint-limit and speed overshoots, and
//! torque spikes, each removed by the smallest weight change that keeps the end state.
//!
//! Time-optimal motions ride joint limits and cruise at speed limits, so a prediction with a
//! small weight error crosses them; decoded positions and velocities are affine in the weights,
//! so the smallest change (acceleration norm) that puts the worst grid nodes back on the bound is
//! a small least-squares problem per joint. A torque spike is met the same way, through
//! acceleration bounds from the torque linearised at each offending sample.

use crate::check::Check;
use crate::error::PlanError;
use crate::io::PlanOutput;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use crate::tuning::CORRECTION_NODES;
use tomp_dmp3::{CorrectionMetric, NodeBound, PathLimits};

/// Guard inside the joint limits used by the path correction (rad).
const LIMIT_GUARD: f64 = 1e-3;

/// Relative guard under the velocity limits used by the speed correction.
const SPEED_GUARD: f64 = 2e-3;

/// Largest relative speed overshoot of the prediction that the first torque correction removes
/// together with the torque peaks (one correction and decode fewer) instead of a correction of
/// its own before the torque check. Measured on the 2,025 4.1 test queries: 0.01, 0.03 and all
/// (0.15) give 0.895 %, 0.903 % and 0.929 % mean sub-optimality (0.895 % corrected apart) and
/// 0 %, -6 % and -9 % instructions in the slowest plans; the torque bounds of a merged pass
/// are linearised on the decode before the speed correction.
const SPEED_MERGE: f64 = 0.03;

/// The torque correction aims this far (utilisation) under the time-scaling goal.
const TORQUE_GUARD: f64 = 0.01;

/// Passes of the torque correction.
const TORQUE_PASSES: usize = 2;

/// A torque pass is kept unless its peak is over the one before by more than this (relative).
/// A pass often leaves the peak where it was (its sample is one the bounds cannot move) while it
/// lowers the others; kept or undone by a strict comparison, a change of the peak by a rounding
/// error decided whether the second pass ran, and with it how much the slow-down had to do (a
/// start moved by 1e-4 rad changed UR5e durations by up to 1.7 %).
const TORQUE_KEEP_TOLERANCE: f64 = 1e-3;

impl Planner {
    /// The corrections of the prediction in `out.primitive`, whose decode at time scaling 1 is in
    /// `s.dec`, toward `goal` peak torque utilisation: the path and speed correction
    /// ([`Planner::correct_limits`]), then the torque correction ([`Planner::correct_torque`]).
    /// Returns the full check of the decode it leaves in `s.dec` (torques in
    /// `out.trajectory.tau`); records the corrections in `out`.
    pub(crate) fn corrections(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        goal: f64,
    ) -> Result<Check, PlanError> {
        let speed_pending = self.correct_limits(s, out)?;
        self.correct_torque(s, out, goal, speed_pending)
    }

    /// A path slightly over a joint limit, or a speed slightly over a velocity limit, pulled back
    /// by the smallest weight change (end state kept); a larger excursion is refused, a larger
    /// speed overshoot left to the time scaling. A path over a limit is corrected first (its
    /// speed with it); a speed overshoot alone of at most [`SPEED_MERGE`] waits for the torque
    /// correction, which keeps the speed limits too (one correction, decode and check fewer):
    /// returns whether it is waiting. A larger one is corrected here.
    fn correct_limits(&self, s: &mut PlanScratch, out: &mut PlanOutput) -> Result<bool, PlanError> {
        let st = &self.settings;
        out.limit_correction = 0.0;
        out.speed_correction = 0.0;
        let outside = self.position_violation(s);
        let vpeak0 = self.velocity_peak(s);
        let fix_speed = vpeak0 > 1.0 && vpeak0 <= 1.0 + st.max_speed_correction;
        if fix_speed {
            out.speed_correction = vpeak0 - 1.0;
        }
        let mut speed_pending = fix_speed;
        if let Some(e) = outside {
            let excursion = match &e {
                PlanError::JointLimit {
                    value,
                    lower,
                    upper,
                    ..
                } => (lower - value).max(value - upper),
                _ => f64::INFINITY,
            };
            if excursion > st.max_limit_correction {
                return Err(e);
            }
            let moved = self.path_correction(s, out, fix_speed)?;
            out.limit_correction = moved.max(excursion);
            speed_pending = false;
        } else if fix_speed && vpeak0 - 1.0 > SPEED_MERGE {
            self.path_correction(s, out, true)?;
            speed_pending = false;
        }
        Ok(speed_pending)
    }

    /// The torque correction of the decode in `s.dec` toward `goal` (at most [`TORQUE_PASSES`]
    /// passes when its peak is over `goal` by at most `max_torque_correction`), with the speed
    /// overshoot that waits for it (`speed_pending`), corrected alone when there is no torque
    /// correction or none is kept. Returns the full check of the decode it leaves.
    fn correct_torque(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        goal: f64,
        mut speed_pending: bool,
    ) -> Result<Check, PlanError> {
        let st = &self.settings;
        let (mut peak, mut joint, mut vpeak) = self.full_check(s, &mut out.trajectory.tau);
        let correctable =
            |peak: f64| peak > goal && peak <= goal * (1.0 + st.max_torque_correction);
        if speed_pending && !correctable(peak) {
            self.path_correction(s, out, true)?;
            speed_pending = false;
            (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
        }
        out.torque_correction = 0.0;
        if correctable(peak) {
            out.torque_correction = peak;
            for _ in 0..TORQUE_PASSES {
                // No bounds, or no better: the speed overshoot that was to go with it is
                // corrected alone below.
                let Some(check) = self.torque_pass(s, out, goal, (peak, vpeak))? else {
                    break;
                };
                speed_pending = false;
                (peak, joint, vpeak) = check;
                if peak <= goal {
                    break;
                }
            }
        }
        if speed_pending {
            // No torque correction ran or kept: the speed alone.
            self.path_correction(s, out, true)?;
            (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
        }
        Ok((peak, joint, vpeak))
    }

    /// decode is in `s.dec`: the smallest weight change that keeps it within the joint limits
    /// (and speed limits), re-decoded and position-checked. Returns the largest excursion
    /// beyond a limit it found.
    pub(crate) fn path_correction(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        speed: bool,
    ) -> Result<f64, PlanError> {
        s.work.corrections += 1;
        let r = self.dmp.keep_within_decoded(
            &mut out.primitive,
            &PathLimits {
                lower: &self.robot.lower,
                upper: &self.robot.upper,
                guard: LIMIT_GUARD,
                max_velocity: speed.then_some(&self.qd_max[..]),
                velocity_guard: SPEED_GUARD,
                max_nodes: CORRECTION_NODES,
                metric: CorrectionMetric::Acceleration,
                node_bounds: &[],
            },
            &mut s.limits,
            &s.dec_scratch,
        )?;
        self.decode(&out.primitive, 1.0, s)?;
        if let Some(e) = self.position_violation(s) {
            return Err(e);
        }
        Ok(r.max_excursion)
    }

    /// One torque correction of the primitive in `out` whose decode and full check (torques in
    /// `out.trajectory.tau`, peaks `(peak, vpeak)`) are in `s`: linearised acceleration bounds
    /// toward `goal` utilisation at every sample over it, met by the smallest weight change
    /// that keeps the end state, the joint limits and (unless the speed is far over) the speed
    /// limits; re-decoded and checked with full RNEA. `Some(check)` when it lowered the torque
    /// peak, or left it within [`TORQUE_KEEP_TOLERANCE`], without leaving the joint limits (its
    /// decode and check in `s`), `None` when no sample was over or it raised the peak (the
    /// linearisation failed: the weights before and their checked decode are back).
    pub(crate) fn torque_pass(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        goal: f64,
        (peak, vpeak): (f64, f64),
    ) -> Result<Option<Check>, PlanError> {
        self.torque_bounds(s, &out.trajectory.tau, goal - TORQUE_GUARD);
        if s.bounds.is_empty() {
            return Ok(None);
        }
        s.backup.clear();
        s.backup.extend_from_slice(&out.primitive.weights.data);
        let speed = (vpeak <= 1.0 + self.settings.max_speed_correction).then_some(&self.qd_max[..]);
        s.work.corrections += 1;
        self.dmp.keep_within_decoded(
            &mut out.primitive,
            &PathLimits {
                lower: &self.robot.lower,
                upper: &self.robot.upper,
                guard: LIMIT_GUARD,
                max_velocity: speed,
                velocity_guard: SPEED_GUARD,
                max_nodes: CORRECTION_NODES,
                metric: CorrectionMetric::Acceleration,
                node_bounds: &s.bounds,
            },
            &mut s.limits,
            &s.dec_scratch,
        )?;
        let kept = s.keep_decode(&mut out.trajectory.tau);
        self.decode(&out.primitive, 1.0, s)?;
        let check = self.full_check(s, &mut out.trajectory.tau);
        if check.0 > peak * (1.0 + TORQUE_KEEP_TOLERANCE) || self.position_violation(s).is_some() {
            out.primitive.weights.data.copy_from_slice(&s.backup);
            s.restore_decode(&mut out.trajectory.tau, kept);
            return Ok(None);
        }
        Ok(Some(check))
    }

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
