//! The request's checks ([`Planner::validate`]): lengths, numbers, joint limits, the start
//! state and the payload, each a typed error naming what is wrong. Every plan runs them first.

use crate::error::PlanError;
use crate::io::PlanInput;
use crate::planner::Planner;
use tomp_dynamics::Payload;
use tomp_optimal::{OptimalError, StartState};

impl Planner {
    /// Checks a request as [`Planner::plan_into`] does before it plans (Ruckig's
    /// `validate_input`): start and goal of the model's length, finite and within the joint
    /// limits, start velocities and accelerations empty or of the model's length and finite, a
    /// start state some motion within the limits can follow ([`Planner::validate_start_motion`]),
    /// a finite non-negative payload mass, and a physical payload ([`Planner::payload_of`]).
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
        self.validate_start_motion(input)?;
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

    /// The start velocities and accelerations of `input` (its positions already checked): each
    /// empty (zero) or of the model's length, finite, and refused (the optimal planner's rules,
    /// `tomp_optimal::StartState::check_against`, with the velocity limits and the fallback's
    /// jerk bound `J`) when a joint moves faster than its velocity limit
    /// ([`PlanError::StartVelocity`]), accelerates outward so that braking at `J` from the first
    /// instant its speed still peaks at `|v0| + a0² / (2 J)` over the limit
    /// ([`PlanError::StartVelocityPeak`]), or cannot stop before its position limit braking at
    /// `J` with unbounded acceleration ([`PlanError::StartCannotStop`]). A start at rest passes
    /// without work.
    pub fn validate_start_motion(&self, input: &PlanInput) -> Result<(), PlanError> {
        let d = self.model.dof;
        for (what, v) in [
            ("qd_start", &input.qd_start),
            ("qdd_start", &input.qdd_start),
        ] {
            if !v.is_empty() && v.len() != d {
                return Err(PlanError::WrongLength {
                    what,
                    expected: d,
                    got: v.len(),
                });
            }
            if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(PlanError::NonFinite { what, index, value });
            }
        }
        if input.starts_at_rest() {
            return Ok(());
        }
        let (qd, qdd) = input.start_motion(d);
        let opt = &self.settings.fallback_settings;
        let r = StartState::new(&input.q_start, &qd, &qdd).check_against(
            &self.robot.lower,
            &self.robot.upper,
            &self.qd_max,
            |j| opt.jerk_limit_of(j),
        );
        r.map_err(|e| {
            let name = |j: usize| self.robot.joint_names[j].clone();
            match e {
                OptimalError::StartVelocityOverLimit {
                    joint,
                    value,
                    limit,
                } => PlanError::StartVelocity {
                    joint,
                    name: name(joint),
                    value,
                    limit,
                },
                OptimalError::StartVelocityPeak { joint, peak, limit } => {
                    PlanError::StartVelocityPeak {
                        joint,
                        name: name(joint),
                        peak,
                        limit,
                    }
                }
                OptimalError::StartCannotStop {
                    joint,
                    reach,
                    limit,
                } => PlanError::StartCannotStop {
                    joint,
                    name: name(joint),
                    reach,
                    limit,
                },
                other => PlanError::Optimal(other),
            }
        })
    }

    /// The query's whole payload as every check sees it: its mass, its centre of mass (the
    /// model's unless given) and its inertia (a point mass unless given), validated.
    pub fn payload_of(&self, input: &PlanInput) -> Result<Payload, PlanError> {
        let p = input.payload.resolve(self.model.robot.payload_com);
        p.validate()?;
        Ok(p)
    }
}
