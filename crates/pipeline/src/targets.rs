//! Training targets within the limits: every encoded record corrected by the planner's own
//! corrections at its own duration before the final GP fit
//! ([`tomp_planner::Planner::correct_target`]).
//!
//! An optimal motion rides its torque and speed limits, and its DMP³ encoding by a few bases per
//! joint overshoots them where the optimal acceleration jumps: on the IRB 1100's fine ground
//! truth (M = 40) the encoded motions' torque peaks are 1.030 of the limits (median of 36,864;
//! p95 1.066; 0.971 before encoding, the solver's 3 % backoff). A GP trained on them predicts motions over the limits,
//! and every plan pays for correcting them. The corrected targets keep the optimal durations, the
//! start and goal, and the end state; only the path between changes, by the smallest weight
//! change the linearised torque bounds allow (the planner's acceleration metric).

use crate::error::PipelineError;
use crate::train::Spread;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use tomp_dmp3::Primitive;
use tomp_planner::{Planner, TargetCorrection};

/// Whether [`crate::train`] corrects the encoded targets before the final GP fit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum TargetLimits {
    /// The GP learns the encodings as they are.
    #[default]
    Off,
    /// Each encoding is brought within the joint and speed limits and toward `goal` peak torque
    /// utilisation (of the URDF's effort limits, the record's payload on the tool) by at most
    /// `passes` torque corrections; the GP is then fitted again on the corrected targets with
    /// the hyperparameters chosen on the encodings.
    Correct {
        /// Peak torque utilisation aimed at (> 0; 1: the limits themselves).
        goal: f64,
        /// Torque corrections per record at most (> 0).
        passes: usize,
    },
}

/// What the target correction found and did, over the training records.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TargetReport {
    /// Peak torque utilisation aimed at.
    pub goal: f64,
    /// Records whose weights the corrections changed.
    pub corrected: usize,
    /// Records the corrections failed on (their encoding kept as it was).
    pub failed: usize,
    /// Records over `goal` torque or over a speed limit before the correction.
    pub over_before: usize,
    /// Records still over `goal` (by more than 0.5 %) or over a speed limit after it.
    pub over_after: usize,
    /// Peak torque utilisation per record before (median / p95 / max).
    pub torque_before: Spread,
    /// Peak torque utilisation per record after.
    pub torque_after: Spread,
    /// Peak speed utilisation per record before.
    pub speed_before: Spread,
    /// Peak speed utilisation per record after.
    pub speed_after: Spread,
    /// Seconds spent correcting (wall, all threads).
    pub seconds: f64,
}

/// Corrects the `n x dout` row-major targets `ys` (weights, then duration) of the inputs `xs`
/// (start, goal, payload mass) in place with `planner`'s corrections (rayon, one scratch per
/// thread), telling `progress` one unit per record.
pub(crate) fn correct_targets(
    planner: &Planner,
    xs: &[f64],
    ys: &mut [f64],
    goal: f64,
    passes: usize,
    progress: &dyn crate::Progress,
) -> Result<TargetReport, PipelineError> {
    let model = planner.model();
    let d = model.dof;
    let (din, nb) = (2 * d + 1, model.dmp.n_basis);
    let (nw, dout) = (d * nb, d * nb + 1);
    if !ys.len().is_multiple_of(dout) || xs.len() / din != ys.len() / dout {
        return Err(PipelineError::WrongLength {
            what: "training targets",
            expected: xs.len() / din * dout,
            got: ys.len(),
        });
    }
    let t0 = Instant::now();
    progress.start("targets", ys.len() / dout);
    let results: Vec<Option<TargetCorrection>> = ys
        .par_chunks_mut(dout)
        .zip(xs.par_chunks(din))
        .map_init(
            || (planner.scratch(), planner.output()),
            |(s, out), (y, x)| {
                let r = Primitive::from_output_vector(y, nb, &x[..d], &x[d..2 * d])
                    .ok()
                    .and_then(|mut prim| {
                        let payload = model.robot.payload(x[2 * d]);
                        let c = planner
                            .correct_target(&mut prim, &payload, goal, passes, s, out)
                            .ok()?;
                        y[..nw].copy_from_slice(&prim.weights.data);
                        Some(c)
                    });
                progress.advance(1);
                r
            },
        )
        .collect();
    progress.finish();
    let ok: Vec<&TargetCorrection> = results.iter().flatten().collect();
    let over = |t: f64, v: f64, slack: f64| t > goal * (1.0 + slack) || v > 1.0 + 1e-9;
    let col = |f: fn(&TargetCorrection) -> f64| -> Vec<f64> { ok.iter().map(|c| f(c)).collect() };
    Ok(TargetReport {
        goal,
        corrected: ok.iter().filter(|c| c.corrections > 0).count(),
        failed: results.len() - ok.len(),
        over_before: ok
            .iter()
            .filter(|c| over(c.torque_before, c.speed_before, 0.0))
            .count(),
        over_after: ok
            .iter()
            .filter(|c| over(c.torque_after, c.speed_after, 0.005))
            .count(),
        torque_before: Spread::of(&col(|c| c.torque_before)),
        torque_after: Spread::of(&col(|c| c.torque_after)),
        speed_before: Spread::of(&col(|c| c.speed_before)),
        speed_after: Spread::of(&col(|c| c.speed_after)),
        seconds: t0.elapsed().as_secs_f64(),
    })
}
