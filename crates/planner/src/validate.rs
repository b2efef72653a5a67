//! The request's checks ([`Planner::validate`]): lengths, numbers, joint limits and the payload,
//! each a typed error naming what is wrong. Every plan runs them first.

use crate::error::PlanError;
use crate::io::PlanInput;
use crate::planner::Planner;
use tomp_dynamics::Payload;

impl Planner {
    /// Checks a request as [`Planner::plan_into`] does before it plans (Ruckig's
    /// `validate_input`): start and goal of the model's length, finite and within the joint
    /// limits, a finite non-negative payload mass, and a physical payload ([`Planner::payload_of`]).
    /// A payload outside the trained range is not an error here: the training-range check of a
    /// plan warns or falls back.
    pub fn validate(&self, input: &PlanInput) -> Result<(), PlanError> {
        self.validated_payload(input).map(|_| ())
    }

    /// [`Planner::validate`], returning the payload it validated.
    pub(crate) fn validated_payload(&self, input: &PlanInput) -> Result<Payload, PlanError> {
        let d = self.model.dof;
        for (what, v) in [("q_start", &input.q_start), ("q_goal", &input.q_goal)] {
            if v.len() != d {
                return Err(PlanError::WrongLength {
                    what,
                    expected: d,
                    got: v.len(),
                });
            }
            for (j, &x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(PlanError::NonFinite {
                        what,
                        index: j,
                        value: x,
                    });
                }
                let (lo, hi) = (self.robot.lower[j], self.robot.upper[j]);
                if x < lo || x > hi {
                    return Err(PlanError::JointLimit {
                        what,
                        joint: j,
                        name: self.robot.joint_names[j].clone(),
                        value: x,
                        lower: lo,
                        upper: hi,
                    });
                }
            }
        }
        let mu = input.payload.mass;
        if !mu.is_finite() {
            return Err(PlanError::NonFinite {
                what: "payload",
                index: 0,
                value: mu,
            });
        }
        // A payload outside the trained range is the training-range check's (like a joint's: the
        // optimal fallback answers it); a negative mass is no payload at all.
        let (pmin, pmax) = self.model.payload_range;
        if mu < 0.0 {
            return Err(PlanError::PayloadRange {
                value: mu,
                min: pmin,
                max: pmax,
            });
        }
        self.payload_of(input)
    }

    /// The query's whole payload as every check sees it: its mass, its centre of mass (the
    /// model's unless given) and its inertia (a point mass unless given), validated.
    pub fn payload_of(&self, input: &PlanInput) -> Result<Payload, PlanError> {
        let p = input.payload.resolve(self.model.robot.payload_com);
        p.validate()?;
        Ok(p)
    }
}
