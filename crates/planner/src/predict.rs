//! The prediction: the query against the training range, the GP mean (and variance) with its
//! novelty, and the primitive the GP outputs describe (the query's start and goal, the predicted
//! weights and duration, the terminal correction).

use crate::error::PlanError;
use crate::io::{PlanInput, PlanOutput};
use crate::model::input_name;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use crate::settings::{Fallback, NoveltyMode};

impl Planner {
    /// The GP outputs of `input` into `s.y` (query vector in `s.x`), with the novelty, the
    /// duration's standard deviation and the training-range and novelty warnings in `out`. An
    /// input outside the training range or a novel query is the error when the settings make it
    /// one or a fallback is to answer it.
    pub(crate) fn predict(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let d = self.model.dof;
        let din = 2 * d + 1;
        let st = &self.settings;
        s.x[..d].copy_from_slice(&input.q_start);
        s.x[d..2 * d].copy_from_slice(&input.q_goal);
        s.x[2 * d] = input.payload.mass;

        // Training range.
        for k in 0..din {
            let (lo, hi) = (self.model.input_min[k], self.model.input_max[k]);
            let slack = (st.range_tolerance * (hi - lo)).max(self.model.input_tolerance[k]);
            let v = s.x[k];
            if v < lo - slack || v > hi + slack {
                if st.out_of_range_is_error || st.fallback != Fallback::Warn {
                    return Err(PlanError::OutsideTrainingRange {
                        index: k,
                        what: input_name(k, d),
                        value: v,
                        min: lo,
                        max: hi,
                        slack,
                    });
                }
                out.warnings.outside_training_range |= 1u64 << k.min(63);
            }
        }

        // GP mean (and variance).
        if st.novelty == NoveltyMode::Variance {
            self.model
                .gp
                .predict_into(&s.x, &mut s.gp, &mut s.y, &mut s.var)?;
            out.duration_std = Some(s.var[s.var.len() - 1].max(0.0).sqrt());
        } else {
            self.model.gp.predict_mean_into(&s.x, &mut s.gp, &mut s.y)?;
        }
        out.novelty = if st.novelty == NoveltyMode::Off {
            f64::NAN
        } else {
            1.0 - s.gp.max_kernel_value()
        };
        if out.novelty > st.novelty_threshold {
            if st.novelty_is_error || st.fallback != Fallback::Warn {
                return Err(PlanError::Novel {
                    novelty: out.novelty,
                    threshold: st.novelty_threshold,
                });
            }
            out.warnings.high_novelty = true;
        }
        Ok(())
    }

    /// The primitive of the GP outputs in `s.y` into `out.primitive`: the query's start and
    /// goal, the predicted duration (raised to the shortest training duration when under half
    /// of it) and weights, no forcing on the joints held still (`s.still`), then the terminal
    /// correction (end at the goal at rest for every time scaling).
    pub(crate) fn primitive(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let d = self.model.dof;
        let nw = self.model.n_weights();
        let mut duration = s.y[s.y.len() - 1];
        out.predicted_duration = duration;
        if !duration.is_finite() {
            return Err(PlanError::BadPrediction { duration });
        }
        let floor = 0.5 * self.model.duration_range.0;
        if duration < floor {
            duration = self.model.duration_range.0;
            out.warnings.duration_clamped = true;
        }
        {
            let p = &mut out.primitive;
            p.duration = duration;
            p.y_init.clear();
            p.y_init.extend_from_slice(&input.q_start);
            p.goal.clear();
            p.goal.extend_from_slice(&input.q_goal);
            p.weights.dof = d;
            p.weights.n_basis = self.model.dmp.n_basis;
            p.weights.data.clear();
            match &self.model.output_basis {
                Some(b) => {
                    p.weights.data.resize(nw, 0.0);
                    b.expand_into(&s.y[..b.components], &mut p.weights.data);
                }
                None => p.weights.data.extend_from_slice(&s.y[..nw]),
            }
        }
        // Joints whose start is their goal are held: no forcing, so the joint stays still or
        // creeps to its goal (within the hold tolerance) along the unforced primitive.
        for j in 0..d {
            if s.still[j] {
                out.primitive.weights.joint_mut(j).fill(0.0);
            }
        }
        self.dmp.correct_end_state_in_place(&mut out.primitive)?;
        Ok(())
    }
}
