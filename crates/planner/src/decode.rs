//! Decoding a primitive at the control rate: the DMP³ ODE by RK4 at time scaling `tau`, warped by
//! the local slow-down in `s.warp`, into `s.dec` (every decode starts a new decode epoch).

use crate::error::PlanError;
use crate::planner::Planner;
use crate::scratch::PlanScratch;
use tomp_dmp3::{DecodeOptions, Primitive};

impl Planner {
    /// Decodes `prim` at time scaling `tau` (warped by `s.warp`) into `s.dec`.
    pub(crate) fn decode(
        &self,
        prim: &Primitive,
        tau: f64,
        s: &mut PlanScratch,
    ) -> Result<(), PlanError> {
        let opts = DecodeOptions {
            dt: self.model.dt,
            tau,
            tail: 0.0,
        };
        s.work.decodes += 1;
        s.epoch += 1;
        self.dmp
            .decode_warped_into_with(prim, &opts, &s.warp, &mut s.dec, &mut s.dec_scratch)?;
        s.work.integrations += u32::from(!s.dec_scratch.reused_grid());
        Ok(())
    }
}
