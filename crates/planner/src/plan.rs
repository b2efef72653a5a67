//! The plan: [`Planner::plan_into`] as a sequence of stage calls, each stage in the file of its
//! idea (the crate documentation's "Source layout" lists them with their inputs and outputs).

use crate::error::PlanError;
use crate::io::{PlanInput, PlanOutput, PlanWork, Source, Warnings};
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use std::time::Instant;

impl Planner {
    /// Plans many queries on all cores (rayon), one scratch per worker thread; result `i` is
    /// the plan of `inputs[i]`, exactly as [`Planner::plan`] would return it.
    pub fn plan_batch(&self, inputs: &[PlanInput]) -> Vec<Result<PlanOutput, PlanError>> {
        use rayon::prelude::*;
        inputs
            .par_iter()
            .map_init(
                || self.scratch(),
                |s, input| {
                    let mut out = self.output();
                    self.plan_into(input, s, &mut out).map(|()| out)
                },
            )
            .collect()
    }

    /// Plans one trajectory (allocating convenience over [`Planner::plan_into`]).
    pub fn plan(&self, input: &PlanInput) -> Result<PlanOutput, PlanError> {
        let mut s = self.scratch();
        let mut out = self.output();
        self.plan_into(input, &mut s, &mut out)?;
        Ok(out)
    }

    /// Plans into caller-owned buffers. With a scratch from [`Planner::scratch`] and an output
    /// from [`Planner::output`] (sized for the longest expected trajectory) it allocates nothing
    /// (tested with a counting allocator); other buffers grow once on first use, among them the
    /// path and speed correction's (its size depends on how many nodes a correction pins). The
    /// error path formats its message and allocates.
    ///
    /// Pipeline (the module table): [`Planner::validate`] -> GP mean (eq. 4) and novelty ->
    /// primitive with the query's start and goal, terminal correction -> decode at the control
    /// rate -> a path slightly over a joint limit or a speed slightly over a velocity limit:
    /// smallest weight change that removes it (end state kept), re-decode (a speed overshoot of
    /// at most 3 % alone waits for the torque correction, which removes it with the torque
    /// peaks) -> full RNEA at every sample -> torque slightly over the goal: linearised
    /// acceleration bounds met by the same correction, re-decode and full RNEA (twice at most;
    /// a pass that does not help is undone) -> if the torque (beyond the margin) or a velocity
    /// limit is violated: the local slow-down (a time warp around the offending samples,
    /// re-decoded and checked with full RNEA, three passes at most;
    /// [`crate::PlanSettings::slowdown_ramp`]), then if still needed the smallest uniform time
    /// scaling from the exact torque split, re-decode at that scaling and full RNEA again -> the
    /// check between the samples at [`crate::PlanSettings::check_rate_hz`] (probed around the
    /// sample torque peak first; raising the scaling if a peak shows up there; each raised
    /// factor is probed around the last peak first and checked whole once the probe passes) ->
    /// position-limit and end-state checks, acceptance. [`PlanOutput::work`] records what the
    /// plan took. Before all that, a moving start goes to the optimal planner (the model plans
    /// from rest), a request whose start is its goal is one sample at rest, and
    /// joints whose start is their goal are held still
    /// ([`crate::PlanSettings::hold_still_joints`]); after it, a refused or untrusted learned
    /// plan is replaced by the optimal planner's ([`crate::PlanSettings::fallback`]).
    pub fn plan_into(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let start = Instant::now();
        s.work = PlanWork::default();
        let r = self.plan_checked(input, s, out);
        out.work = s.work;
        r?;
        out.calculation_duration = start.elapsed().as_secs_f64() * 1e6;
        Ok(())
    }

    /// [`Planner::plan_into`] without its clock and work record.
    fn plan_checked(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let d = self.model.dof;
        let st = &self.settings;
        let payload = self.validated_payload(input)?;
        out.source = Source::Learned;
        out.fallback_reason = None;
        out.primitive.duration = f64::NAN; // no prediction yet (the fallback's warm start)
        out.warnings = Warnings::default();
        out.duration_std = None;
        out.time_warp.segments.clear();
        s.full.set_payload(&payload)?;
        s.rigid.set_payload(&payload)?;
        if !input.starts_at_rest() {
            return self.plan_moving(input, &payload, s, out);
        }
        let mut moving = 0;
        for j in 0..d {
            let delta = (input.q_goal[j] - input.q_start[j]).abs();
            s.still[j] = delta <= st.hold_still_tolerance && st.hold_still_joints;
            moving += usize::from(delta > st.still_tolerance);
        }
        if moving == 0 {
            self.plan_at_rest(input, s, out)?;
        } else if let Err(e) = self.plan_learned(input, s, out) {
            if !self.falls_back(&e) {
                return Err(e);
            }
            self.plan_optimal(input, &payload, e.to_string(), s, out)?;
        }
        Ok(())
    }

    /// A moving start: a model trained on rest-to-rest motions does not plan it, so the optimal
    /// planner does (with [`crate::Fallback::Optimal`]; otherwise [`PlanError::MovingStart`]),
    /// its reason [`PlanError::MovingStart`]'s text. Nothing learned is reported.
    fn plan_moving(
        &self,
        input: &PlanInput,
        payload: &tomp_dynamics::Payload,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let e = PlanError::MovingStart;
        if !self.falls_back(&e) {
            return Err(e);
        }
        out.predicted_duration = f64::NAN;
        out.novelty = f64::NAN;
        out.limit_correction = 0.0;
        out.speed_correction = 0.0;
        out.torque_correction = 0.0;
        self.plan_optimal(input, payload, e.to_string(), s, out)
    }

    /// The learned stages of [`Planner::plan_into`] (the payload is already set on the scratch
    /// models).
    fn plan_learned(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        s.warp.clear();
        self.predict(input, s, out)?;
        self.primitive(input, s, out)?;
        self.decode(&out.primitive, 1.0, s)?;
        let goal = self.scaling_goal();
        let check = self.corrections(s, out, goal.goal)?;
        let (scale, check, between) = self.time_scaling(s, out, goal, check)?;
        self.accept(input, s, out, scale, check, &between)
    }
}
