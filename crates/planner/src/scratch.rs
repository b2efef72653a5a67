//! The per-thread workspace of a plan ([`PlanScratch`]): every buffer the stages write, sized
//! once for the longest expected trajectory so that a plan allocates nothing.

use crate::io::PlanWork;
use crate::model::TrainedModel;
use crate::scaling::TorqueSplit;
use crate::tuning::{CORRECTION_NODES, MAX_CLUSTERS, WARP_CAPACITY};
use tomp_dmp3::{LimitScratch, NodeBound, TimeWarp};
use tomp_dynamics::{Data, Friction, Model};
use tomp_optimal::{ModelDynamics, Workspace};
use tomp_sgpr::PredictScratch;

/// Per-thread workspace of [`crate::Planner::plan_into`]; made by [`crate::Planner::scratch`].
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
    pub(crate) fallback: FallbackScratch,
    /// The local slow-down of the current decode (empty: none).
    pub(crate) warp: TimeWarp,
    /// The samples one pass of the local slow-down slows: (phase, extra stretch).
    pub(crate) needs: Vec<(f64, f64)>,
    /// The local slow-down's plateau partition: the cost of the best partition of the first
    /// `i` needing samples and the start of its last plateau.
    pub(crate) plateau_cost: Vec<(f64, usize)>,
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

    /// A workspace for plans of `model` on `robot` (no payload yet) of up to `cap` samples.
    pub(crate) fn new(model: &TrainedModel, robot: &Model, cap: usize) -> PlanScratch {
        let d = model.dof;
        let din = 2 * d + 1;
        let dout = model.gp.n_outputs();
        let mut rigid = robot.clone();
        rigid
            .set_friction(Friction::Off)
            .expect("Off is a valid friction model");
        let reserve = |n: usize| Vec::with_capacity(n);
        let decoded = || tomp_dmp3::Trajectory {
            dof: d,
            times: reserve(cap),
            q: reserve(cap * d),
            qd: reserve(cap * d),
            qdd: reserve(cap * d),
            jerk: reserve(cap * d),
        };
        let mut limits = LimitScratch::with_capacity(&model.dmp, CORRECTION_NODES);
        limits.reserve_node_bounds(cap);
        // The planner re-decodes and checks every corrected path: the scan's residuals will do.
        limits.set_scan_residuals(true);
        let mut dec_scratch = tomp_dmp3::DecodeScratch::new(d);
        dec_scratch.reserve_warp_segments(WARP_CAPACITY);
        PlanScratch {
            gp: model.gp.scratch(),
            x: vec![0.0; din],
            y: vec![0.0; dout],
            var: vec![0.0; dout],
            data: Data::new(robot),
            full: robot.clone(),
            rigid,
            split: TorqueSplit::new(d, cap),
            dec_scratch,
            limits,
            bounds: Vec::with_capacity(cap * d),
            mass_diagonal: vec![0.0; d],
            backup: Vec::with_capacity(d * model.dmp.n_basis),
            still: vec![false; d],
            fine_q: vec![0.0; tomp_dynamics::LANES * d],
            fine_qd: vec![0.0; tomp_dynamics::LANES * d],
            fine_qdd: vec![0.0; tomp_dynamics::LANES * d],
            fine_tau: vec![0.0; tomp_dynamics::LANES * d],
            fallback: FallbackScratch::default(),
            warp: TimeWarp::with_capacity(WARP_CAPACITY),
            pending: Vec::with_capacity(MAX_CLUSTERS + 1),
            needs: Vec::with_capacity(cap),
            plateau_cost: Vec::with_capacity(cap + 1),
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
}

/// The fallback's per-thread optimal-planner workspace, made on first use (the slow path may
/// allocate; the learned path never touches it). A clone starts empty.
#[derive(Default)]
pub(crate) struct FallbackScratch(pub(crate) Option<Box<(ModelDynamics, Workspace)>>);

impl Clone for FallbackScratch {
    fn clone(&self) -> Self {
        FallbackScratch(None)
    }
}

impl std::fmt::Debug for FallbackScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "FallbackScratch(ready)"
        } else {
            "FallbackScratch(empty)"
        })
    }
}
