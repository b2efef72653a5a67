//! The online planner: predict, correct, decode, torque-check, prolong.

use crate::error::PlanError;
use crate::file::ModelHeader;
use crate::io::{PlanInput, PlanOutput, PlanWork, Source, Warnings};
use crate::model::TrainedModel;
use crate::scaling::TorqueSplit;
use crate::settings::*;
use crate::trajectory::Trajectory;
use std::path::Path;
use std::time::Instant;
use tomp_dmp3::{
    CorrectionMetric, DecodeOptions, Dmp, LimitScratch, NodeBound, PathLimits, Primitive, TimeWarp,
    Weights,
};
use tomp_dynamics::{Data, Friction, Model};
use tomp_sgpr::PredictScratch;

/// A full check's (peak torque utilisation, its joint, peak velocity utilisation).
type Check = (f64, usize, f64);

/// Per-thread workspace of [`Planner::plan_into`]; made by [`Planner::scratch`].
#[derive(Clone, Debug)]
pub struct PlanScratch {
    pub(crate) gp: PredictScratch,
    pub(crate) x: Vec<f64>,
    /// GP outputs (weights or scores, then T_f).
    pub(crate) y: Vec<f64>,
    pub(crate) var: Vec<f64>,
    /// Robot with its friction model, payload set per plan.
    pub(crate) full: Model,
    /// Same without friction (for the time-scaling split).
    pub(crate) rigid: Model,
    pub(crate) data: Data,
    pub(crate) split: TorqueSplit,
    pub(crate) dec: tomp_dmp3::Trajectory,
    pub(crate) dec_scratch: tomp_dmp3::DecodeScratch,
    pub(crate) limits: LimitScratch,
    /// Acceleration bounds of the torque correction.
    pub(crate) bounds: Vec<NodeBound>,
    /// The mass matrix diagonal of one sample (the torque correction's linearisation).
    pub(crate) mass_diagonal: Vec<f64>,
    /// Weights before the torque correction (restored if it does not help).
    pub(crate) backup: Vec<f64>,
    /// Joints whose start is their goal (they stay exactly still).
    pub(crate) still: Vec<bool>,
    /// Interpolated states of the check between samples (`LANES` states of dof values each).
    pub(crate) fine_q: Vec<f64>,
    /// Its velocity.
    pub(crate) fine_qd: Vec<f64>,
    /// Its acceleration.
    pub(crate) fine_qdd: Vec<f64>,
    /// Their torques.
    pub(crate) fine_tau: Vec<f64>,
    /// The fallback's optimal-planner workspace (made on first use).
    pub(crate) fallback: crate::fallback::FallbackScratch,
    /// The local slow-down of the current decode (empty: none).
    pub(crate) warp: TimeWarp,
    /// Segments one pass of the local slow-down is adding.
    pub(crate) pending: Vec<tomp_dmp3::WarpSegment>,
    /// What the current plan has done so far.
    pub(crate) work: PlanWork,
    /// The time-scaling split of one state (the peak the check between the samples found).
    pub(crate) peak_split: TorqueSplit,
    /// Decodes made with this scratch (never reset): names the decode in `dec`.
    pub(crate) epoch: u64,
    /// Rigid torques (friction off) of the samples of decode `rigid_of`, from its full check
    /// ([`tomp_dynamics::rnea4_rigid`]; the batched samples only).
    pub(crate) rigid_tau: Vec<f64>,
    pub(crate) rigid_of: Option<u64>,
    /// A decode kept aside with its torques and rigid torques ([`PlanScratch::keep_decode`]).
    pub(crate) kept_dec: tomp_dmp3::Trajectory,
    pub(crate) kept_tau: Vec<f64>,
    pub(crate) kept_rigid: Vec<f64>,
}

/// What [`PlanScratch::keep_decode`] needs to bring a decode back.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kept {
    /// Whether the kept rigid torques were those of the kept decode.
    rigid: bool,
}

impl PlanScratch {
    /// Sets the current decode, its full check's torques `tau` and its rigid torques aside
    /// (buffer swaps, no copy) before a decode that may be undone; the buffers left in their
    /// place hold stale values until the next decode and full check write them whole.
    pub(crate) fn keep_decode(&mut self, tau: &mut Vec<f64>) -> Kept {
        let kept = Kept {
            rigid: self.rigid_of == Some(self.epoch),
        };
        self.swap_kept(tau);
        kept
    }

    /// Brings the decode of [`PlanScratch::keep_decode`] back, with its torques, as a new decode
    /// epoch (the decode scratch keeps the grid of the decode since, which the next decode of
    /// the kept primitive integrates again).
    pub(crate) fn restore_decode(&mut self, tau: &mut Vec<f64>, kept: Kept) {
        self.swap_kept(tau);
        self.epoch += 1;
        self.rigid_of = kept.rigid.then_some(self.epoch);
    }

    /// Exchanges the decode, its torques and rigid torques with the kept ones.
    fn swap_kept(&mut self, tau: &mut Vec<f64>) {
        std::mem::swap(&mut self.dec, &mut self.kept_dec);
        std::mem::swap(tau, &mut self.kept_tau);
        std::mem::swap(&mut self.rigid_tau, &mut self.kept_rigid);
    }

    /// The exact time-scaling split ([`TorqueSplit::compute`]) of the decode in `dec`, from the
    /// rigid torques of its full check when it had one.
    pub(crate) fn compute_split(&mut self) {
        self.work.splits += 1;
        let known: &[f64] = if self.rigid_of == Some(self.epoch) {
            &self.rigid_tau
        } else {
            &[]
        };
        let PlanScratch {
            split,
            rigid,
            data,
            dec,
            ..
        } = self;
        split.compute_with(rigid, data, [&dec.q, &dec.qd, &dec.qdd], known);
    }
}

/// The learned planner: one per model, shared by any number of threads (it is `Sync`), each
/// with its own [`PlanScratch`].
#[derive(Clone, Debug)]
pub struct Planner {
    pub(crate) model: TrainedModel,
    pub(crate) robot: Model,
    pub(crate) dmp: Dmp,
    pub(crate) settings: PlanSettings,
    /// Torque limits (N·m); non-positive URDF limits are taken as unlimited.
    pub(crate) tau_max: Vec<f64>,
    /// Velocity limits (rad/s); non-positive URDF limits are taken as unlimited.
    pub(crate) qd_max: Vec<f64>,
    /// Samples to reserve for the longest expected trajectory.
    pub(crate) capacity: usize,
}

fn positive_or_inf(v: &[f64]) -> Vec<f64> {
    v.iter()
        .map(|&x| {
            if x > 0.0 && x.is_finite() {
                x
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

impl Planner {
    /// Loads a model file (see [`TrainedModel::load`]) with default settings.
    pub fn load(path: impl AsRef<Path>) -> Result<Planner, PlanError> {
        let (_, m) = TrainedModel::load(path)?;
        Self::from_trained(m)
    }

    /// Loads a model file and checks that it was trained for the robot whose URDF text is
    /// `urdf` ([`PlanError::RobotMismatch`] otherwise).
    pub fn load_for_robot(path: impl AsRef<Path>, urdf: &str) -> Result<Planner, PlanError> {
        let (h, m): (ModelHeader, TrainedModel) = TrainedModel::load(path)?;
        let expected = crate::file::sha256_hex(urdf);
        if h.urdf_sha256 != expected {
            return Err(PlanError::RobotMismatch {
                what: "model file trained for another robot",
                expected,
                found: h.urdf_sha256,
            });
        }
        Self::from_trained(m)
    }

    /// A planner over a trained model, default settings.
    pub fn from_trained(model: TrainedModel) -> Result<Planner, PlanError> {
        let robot = model.robot.build()?;
        if robot.nv != model.dof {
            return Err(PlanError::Training(format!(
                "model has {} joints, its URDF chain {}",
                model.dof, robot.nv
            )));
        }
        let dmp = Dmp::new(model.dmp)?;
        dmp.prepare_corrections();
        let settings = PlanSettings::default();
        let capacity = Self::capacity_for(&model, &settings);
        let mut model = model;
        model
            .gp
            .set_single_precision_weights(settings.single_precision_weights);
        Ok(Planner {
            tau_max: positive_or_inf(&robot.effort_limit),
            qd_max: positive_or_inf(&robot.velocity_limit),
            robot,
            dmp,
            settings,
            model,
            capacity,
        })
    }

    fn capacity_for(model: &TrainedModel, s: &PlanSettings) -> usize {
        let longest = 1.5 * model.duration_range.1 * s.max_time_scaling;
        ((longest / model.dt).ceil() as usize + 2).min(1 << 20)
    }

    /// Replaces the settings (validated).
    pub fn with_settings(mut self, settings: PlanSettings) -> Result<Planner, PlanError> {
        settings.validate()?;
        if settings.novelty == NoveltyMode::Variance && !self.model.gp.has_variance() {
            return Err(PlanError::Setting {
                name: "novelty",
                reason: "Variance needs a model trained with keep_variance".into(),
            });
        }
        self.capacity = Self::capacity_for(&self.model, &settings);
        self.model
            .gp
            .set_single_precision_weights(settings.single_precision_weights);
        self.settings = settings;
        Ok(self)
    }

    /// The settings.
    pub fn settings(&self) -> &PlanSettings {
        &self.settings
    }

    /// The trained model.
    pub fn model(&self) -> &TrainedModel {
        &self.model
    }

    /// The robot (no payload).
    pub fn robot(&self) -> &Model {
        &self.robot
    }

    /// The DMP³ codec.
    pub fn dmp(&self) -> &Dmp {
        &self.dmp
    }

    /// Torque limits used (N·m).
    pub fn torque_limits(&self) -> &[f64] {
        &self.tau_max
    }

    /// Velocity limits used (rad/s).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.qd_max
    }

    /// A workspace for one thread, sized for the longest expected trajectory so that
    /// [`Planner::plan_into`] allocates nothing.
    pub fn scratch(&self) -> PlanScratch {
        let d = self.model.dof;
        let din = 2 * d + 1;
        let dout = self.model.gp.n_outputs();
        let cap = self.capacity;
        let mut rigid = self.robot.clone();
        rigid
            .set_friction(Friction::Off)
            .expect("Off is a valid friction model");
        let reserve = |n: usize| Vec::with_capacity(n);
        let decoded = || tomp_dmp3::Trajectory {
            n_joints: d,
            times: reserve(cap),
            q: reserve(cap * d),
            qd: reserve(cap * d),
            qdd: reserve(cap * d),
            jerk: reserve(cap * d),
        };
        let mut limits = LimitScratch::with_capacity(&self.model.dmp, CORRECTION_NODES);
        limits.reserve_node_bounds(cap);
        // The planner re-decodes and checks every corrected path: the scan's residuals will do.
        limits.set_scan_residuals(true);
        let mut dec_scratch = tomp_dmp3::DecodeScratch::new(d);
        dec_scratch.reserve_warp_segments(WARP_CAPACITY);
        PlanScratch {
            gp: self.model.gp.scratch(),
            x: vec![0.0; din],
            y: vec![0.0; dout],
            var: vec![0.0; dout],
            data: Data::new(&self.robot),
            full: self.robot.clone(),
            rigid,
            split: TorqueSplit::new(d, cap),
            dec_scratch,
            limits,
            bounds: Vec::with_capacity(cap * d),
            mass_diagonal: vec![0.0; d],
            backup: Vec::with_capacity(d * self.model.dmp.n_basis),
            still: vec![false; d],
            fine_q: vec![0.0; tomp_dynamics::LANES * d],
            fine_qd: vec![0.0; tomp_dynamics::LANES * d],
            fine_qdd: vec![0.0; tomp_dynamics::LANES * d],
            fine_tau: vec![0.0; tomp_dynamics::LANES * d],
            fallback: crate::fallback::FallbackScratch::default(),
            warp: TimeWarp::with_capacity(WARP_CAPACITY),
            pending: Vec::with_capacity(crate::slowdown::MAX_CLUSTERS + 1),
            work: PlanWork::default(),
            peak_split: TorqueSplit::new(d, 1),
            epoch: 0,
            rigid_tau: Vec::with_capacity(cap * d),
            rigid_of: None,
            kept_dec: decoded(),
            kept_tau: reserve(cap * d),
            kept_rigid: reserve(cap * d),
            dec: decoded(),
        }
    }

    /// An output with buffers sized for the longest expected trajectory.
    pub fn output(&self) -> PlanOutput {
        let d = self.model.dof;
        let m = self.model.dmp.n_basis;
        let cap = self.capacity;
        let reserve = |n: usize| Vec::<f64>::with_capacity(n);
        PlanOutput {
            source: Source::Learned,
            fallback_reason: None,
            trajectory: Trajectory {
                dof: d,
                dt: self.model.dt,
                times: reserve(cap),
                q: reserve(cap * d),
                qd: reserve(cap * d),
                qdd: reserve(cap * d),
                jerk: reserve(cap * d),
                tau: reserve(cap * d),
            },
            primitive: Primitive {
                duration: 1.0,
                y_init: vec![0.0; d],
                goal: vec![0.0; d],
                weights: Weights::zeros(d, m),
            },
            predicted_duration: f64::NAN,
            duration: f64::NAN,
            time_scaling: 1.0,
            time_warp: TimeWarp::with_capacity(WARP_CAPACITY),
            peak_torque_utilization: f64::NAN,
            peak_torque_joint: 0,
            peak_velocity_utilization: f64::NAN,
            end_position_error: f64::NAN,
            end_velocity: f64::NAN,
            limit_correction: 0.0,
            speed_correction: 0.0,
            torque_correction: 0.0,
            novelty: f64::NAN,
            duration_std: None,
            warnings: Warnings::default(),
            calculation_duration: 0.0,
            work: PlanWork::default(),
        }
    }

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

    /// The path (and with `speed`, the speed) correction of the primitive in `out` whose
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
    /// peak without leaving the joint limits (its decode and check in `s`), `None` when no
    /// sample was over or it did not help (the linearisation failed: the weights before and
    /// their checked decode are back).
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
        if check.0 >= peak || self.position_violation(s).is_some() {
            out.primitive.weights.data.copy_from_slice(&s.backup);
            s.restore_decode(&mut out.trajectory.tau, kept);
            return Ok(None);
        }
        Ok(Some(check))
    }

    /// The smallest uniform factor in `[s_min, s_max]` that brings the decode in `s.dec` (at
    /// factor 1, warped by `s.warp`) within `goal` torque and the speed limits, decoded and
    /// checked with full RNEA: `Ok(Ok((factor, check)))`, `Ok(Err(Infeasible))` when none does.
    #[allow(clippy::too_many_arguments)]
    fn uniform_scaling(
        &self,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
        goal: f64,
        allowed: f64,
        (s_min, s_max): (f64, f64),
        joint: usize,
    ) -> Result<Result<(f64, Check), PlanError>, PlanError> {
        let st = &self.settings;
        let mut check = (f64::INFINITY, joint, f64::INFINITY);
        // Exact split of the torque by time-scaling class, then the smallest factor.
        s.compute_split();
        let found = s.split.min_scale_in(
            &s.full,
            &self.tau_max,
            &self.qd_max,
            goal,
            s_min,
            s_max,
            st.scaling_tolerance,
        );
        let Some(mut f) = found else {
            let u = s.split.peak_utilization(&s.full, &self.tau_max, s_max);
            return Ok(Err(PlanError::Infeasible {
                utilization: u,
                joint,
                scale: s_max,
                allowed,
                max_scale: st.max_time_scaling,
            }));
        };
        // Re-decode at the chosen factor and check again with full RNEA at every sample
        // (the new samples fall between the old ones); raise the factor slightly if needed.
        let mut ok = false;
        for _ in 0..20 {
            self.decode(&out.primitive, f, s)?;
            check = self.full_check(s, &mut out.trajectory.tau);
            let (peak, _, vpeak) = check;
            if peak <= allowed && vpeak <= 1.0 {
                ok = true;
                break;
            }
            if f >= s_max {
                break;
            }
            f = (f * (1.0 + 2.0 * st.scaling_tolerance).max(1.002)).min(s_max);
        }
        if !ok {
            return Ok(Err(PlanError::Infeasible {
                utilization: check.0,
                joint: check.1,
                scale: f,
                allowed,
                max_scale: st.max_time_scaling,
            }));
        }
        Ok(Ok((f, check)))
    }

    /// Plans into caller-owned buffers. With a scratch from [`Planner::scratch`] and an output
    /// from [`Planner::output`] (sized for the longest expected trajectory) it allocates nothing
    /// (tested with a counting allocator); other buffers grow once on first use, among them the
    /// path and speed correction's (its size depends on how many nodes a correction pins). The
    /// error path formats its message and allocates.
    ///
    /// Pipeline: input checks -> GP mean (eq. 4) -> primitive with the query's start and goal ->
    /// terminal correction -> decode at the control rate -> a path slightly over a joint limit
    /// or a speed slightly over a velocity limit: smallest weight change that removes it (end
    /// state kept), re-decode (a speed overshoot of at most 3 % alone waits for the torque
    /// correction, which removes it with the torque peaks) -> full RNEA at every sample -> torque
    /// slightly over the goal: linearised acceleration bounds met by the same correction,
    /// re-decode and full RNEA (twice at most; a pass that does not help is undone) -> if the
    /// torque (beyond the margin) or a velocity limit is violated: the local slow-down (a time
    /// warp around the offending samples, re-decoded and checked with full RNEA, three passes at
    /// most; [`PlanSettings::slowdown_ramp`]), then if still needed the smallest uniform time
    /// scaling from the exact torque split, re-decode at that scaling and full RNEA again -> the check between
    /// the samples at [`PlanSettings::check_rate_hz`] (probed around the sample torque peak
    /// first; raising the scaling if a peak shows up there; each raised factor is probed around
    /// the last peak first and checked whole once the probe passes) -> position-limit and
    /// end-state checks. [`PlanOutput::work`] records what
    /// the plan took. Before all that, a request whose start is
    /// its goal is one sample at rest, and joints whose start is their goal are held still
    /// ([`PlanSettings::hold_still_joints`]); after it, a refused or untrusted learned plan is
    /// replaced by the optimal planner's ([`PlanSettings::fallback`]).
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
        self.check_input(input)?;
        let d = self.model.dof;
        let st = &self.settings;
        out.source = Source::Learned;
        out.fallback_reason = None;
        out.primitive.duration = f64::NAN; // no prediction yet (the fallback's warm start)
        out.warnings = Warnings::default();
        out.duration_std = None;
        out.time_warp.segments.clear();
        let payload = self.payload_of(input)?;
        s.full.set_payload(&payload)?;
        s.rigid.set_payload(&payload)?;
        let mut moving = 0;
        for j in 0..d {
            let delta = (input.q_goal[j] - input.q_start[j]).abs();
            s.still[j] = delta <= st.hold_still_tolerance && st.hold_still_joints;
            moving += usize::from(delta > st.still_tolerance);
        }
        if moving == 0 {
            self.plan_at_rest(input, s, out)?;
        } else if let Err(e) = self.plan_learned(input, s, out) {
            let forced = matches!(e, PlanError::OutsideTrainingRange { .. })
                && st.out_of_range_is_error
                || matches!(e, PlanError::Novel { .. }) && st.novelty_is_error;
            if st.fallback != Fallback::Optimal || forced || !e.is_refusal() {
                return Err(e);
            }
            self.plan_optimal(input, &payload, e.to_string(), s, out)?;
        }
        Ok(())
    }

    /// The learned stages of [`Planner::plan_into`]: prediction, corrections, checks, time
    /// scaling (the payload is already set on the scratch models).
    fn plan_learned(
        &self,
        input: &PlanInput,
        s: &mut PlanScratch,
        out: &mut PlanOutput,
    ) -> Result<(), PlanError> {
        let d = self.model.dof;
        let din = 2 * d + 1;
        let st = &self.settings;
        s.warp.clear();
        s.x[..d].copy_from_slice(&input.q_start);
        s.x[d..2 * d].copy_from_slice(&input.q_goal);
        s.x[2 * d] = input.payload;

        // Training range.
        for k in 0..din {
            let (lo, hi) = (self.model.input_min[k], self.model.input_max[k]);
            let slack = (st.range_tolerance * (hi - lo)).max(self.model.input_tolerance[k]);
            let v = s.x[k];
            if v < lo - slack || v > hi + slack {
                if st.out_of_range_is_error || st.fallback != Fallback::Warn {
                    return Err(PlanError::OutsideTrainingRange {
                        index: k,
                        what: crate::model::input_name(k, d),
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

        // Primitive with the query's start and goal.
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
            p.weights.n_joints = d;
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

        // Decode at tau = 1; a path slightly over a joint limit, or a speed slightly over a
        // velocity limit, is pulled back by the smallest weight change (end state kept); a larger
        // excursion is refused, a larger speed overshoot left to the time scaling. A path over a
        // limit is corrected first (its speed with it); a speed overshoot alone of at most
        // `SPEED_MERGE` waits for the torque correction, which keeps the speed limits too (one
        // correction, decode and check fewer), and is corrected alone when there is none or it
        // is undone; a larger one is corrected before the torque check.
        self.decode(&out.primitive, 1.0, s)?;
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
        let allowed = 1.0 + st.torque_margin;
        let (mut peak, mut joint, mut vpeak) = self.full_check(s, &mut out.trajectory.tau);
        let mut scale = 1.0;
        let (goal, s_min) = match st.time_scaling {
            TimeScaling::Prolong => (allowed, 1.0),
            TimeScaling::ToLimit => (st.target_utilization, st.min_time_scaling),
        };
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
        let off_target = st.time_scaling == TimeScaling::ToLimit
            && (peak > goal || peak < goal * (1.0 - 2.0 * st.scaling_tolerance));
        if (peak > allowed || vpeak > 1.0)
            && st.time_scaling == TimeScaling::Prolong
            && st.slowdown_ramp > 0.0
        {
            // What is still over is left to the uniform scaling of the warped decode (measured
            // on the UR5e cell: 2.02 % mean sub-optimality against 2.13 % when the warp is
            // dropped first, and fewer decodes).
            (peak, joint, vpeak) = self.local_slowdown(
                s,
                &out.primitive,
                allowed,
                &mut out.trajectory.tau,
                (peak, joint, vpeak),
            )?;
        }
        if peak > allowed || vpeak > 1.0 || off_target {
            loop {
                // The warp and the uniform factor together stay within `max_time_scaling` (the
                // warp alone does, see `local_slowdown`).
                let s_max = st.max_time_scaling / s.warp.total();
                match self.uniform_scaling(s, out, goal, allowed, (s_min, s_max), joint)? {
                    Ok((f, check)) => {
                        scale = f;
                        (peak, joint, vpeak) = check;
                        break;
                    }
                    Err(_) if !s.warp.segments.is_empty() => {
                        // No admissible factor on top of the warp: the uniform rule alone.
                        s.warp.clear();
                        self.decode(&out.primitive, 1.0, s)?;
                        joint = self.full_check(s, &mut out.trajectory.tau).1;
                    }
                    Err(e) => return Err(e),
                }
            }
        }
        let s_max = st.max_time_scaling / s.warp.total();

        // The check between the samples at the check rate; a peak there raises the scaling.
        // Slowing down lowers the inertial torque as 1/f^2 (not the gravity part, and a sample
        // may move closer to a peak): the step is the square root of the excess (the whole
        // excess being inertial), or what the peak's own split asks for, at least
        // `BETWEEN_FIRST_STEP` doubling with every raise, and both checks must pass at the new
        // factor.
        // With `ToLimit` the states between the samples are held to its target as the samples
        // are (a torque peak between two samples can be a few percent over them); `Prolong`'s
        // goal is the allowed peak itself.
        let cap = goal.min(allowed);
        let mut fine = self.between_samples_first(s, &out.trajectory.tau, cap);
        let mut floor = BETWEEN_FIRST_STEP;
        for _ in 0..BETWEEN_RAISES {
            let over = peak.max(fine.peak) / cap;
            let fast = vpeak.max(fine.vpeak);
            if over <= 1.0 && fast <= 1.0 {
                break;
            }
            if scale >= s_max {
                break;
            }
            // A torque peak between the samples: the factor its own exact split asks for.
            let need = (fine.peak > cap && fine.peak >= peak)
                .then(|| self.between_peak_need(s, &fine, cap - BETWEEN_GUARD, s_max / scale))
                .flatten();
            let step = need.unwrap_or(over.sqrt()).max(fast).max(1.0 + floor);
            floor *= 2.0;
            scale = (scale * step).min(s_max);
            self.decode(&out.primitive, scale, s)?;
            // A state still over near the last peak: no need to look further at this factor.
            if let Some(b) = self.between_samples_probe(s, fine.interval, cap) {
                fine = b;
                continue;
            }
            (peak, joint, vpeak) = self.full_check(s, &mut out.trajectory.tau);
            fine = self.between_samples_check(s);
        }
        if peak > allowed || vpeak > 1.0 || fine.peak > allowed || fine.vpeak > 1.0 {
            return Err(PlanError::Infeasible {
                utilization: peak.max(fine.peak),
                joint: if fine.peak > peak { fine.joint } else { joint },
                scale,
                allowed,
                max_scale: st.max_time_scaling,
            });
        }
        if fine.peak > peak {
            (peak, joint) = (fine.peak, fine.joint);
        }
        vpeak = vpeak.max(fine.vpeak);
        if let Some(e) = self.between_samples_limit(&fine) {
            return Err(e);
        }

        // Position limits along the path (checked again: time scaling does not change the path,
        // but the samples move).
        if let Some(e) = self.position_violation(s) {
            return Err(e);
        }
        let (pe, ve) = self.end_state_error(s, input);
        if pe > st.end_position_tolerance || ve > st.end_velocity_tolerance {
            return Err(PlanError::EndState {
                position_error: pe,
                velocity: ve,
                joint: self.end_state_joint(s, input),
            });
        }
        self.accept(s, out, scale, (peak, joint, vpeak), (pe, ve));
        Ok(())
    }
}
