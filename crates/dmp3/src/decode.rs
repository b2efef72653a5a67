//! Decoding: classical RK4 on the fixed grid in normalised time, septic Hermite output at any
//! rate, batch and stepwise.

use serde::{Deserialize, Serialize};

use crate::hermite::{interp_all, locate};
use crate::linalg::dot;
use crate::model::{Gains, Transition};
use crate::types::check_len;
use crate::warp::TimeWarp;
use crate::{Dmp, Error, Primitive, Trajectory};
use tomp_simd::cpu_dispatch;

/// Options of a decode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DecodeOptions {
    /// Output sample period (s, > 0). Default 0.004 (250 Hz).
    pub dt: f64,
    /// Time scaling \(\tau\) (> 0): the decoded motion lasts \(\tau T\); \(\tau > 1\) slows it down
    /// (velocity / \(\tau\), acceleration / \(\tau^2\), jerk / \(\tau^3\)). Default 1.
    pub tau: f64,
    /// Extra time decoded after \(\tau T\), unforced settling (s, \(\ge 0\)). Default 0.
    pub tail: f64,
}

impl Default for DecodeOptions {
    fn default() -> Self {
        Self {
            dt: 0.004,
            tau: 1.0,
            tail: 0.0,
        }
    }
}

impl DecodeOptions {
    /// Rejects non-positive or non-finite values.
    pub fn validate(&self) -> Result<(), Error> {
        for (what, value) in [("dt", self.dt), ("tau", self.tau)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::NotPositive { what, value });
            }
        }
        if !(self.tail.is_finite() && self.tail >= 0.0) {
            return Err(Error::NotPositive {
                what: "tail",
                value: self.tail,
            });
        }
        Ok(())
    }

    /// Output sample times: `k dt` below \(\tau T\), then \(\tau T\) exactly, then tail samples
    /// at \(\tau T + k\,dt\).
    pub fn sample_times(&self, duration: f64) -> Vec<f64> {
        let mut t = Vec::new();
        self.sample_times_into(duration, &mut t);
        t
    }

    /// [`DecodeOptions::sample_times`] into a reused vector (cleared first).
    pub fn sample_times_into(&self, duration: f64, t: &mut Vec<f64>) {
        t.clear();
        let end = self.tau * duration;
        let mut k = 0usize;
        loop {
            let tk = k as f64 * self.dt;
            if tk >= end - 1e-6 * self.dt {
                break;
            }
            t.push(tk);
            k += 1;
        }
        t.push(end);
        let mut k = 1usize;
        while (k as f64) * self.dt <= self.tail + 1e-9 * self.dt {
            t.push(end + k as f64 * self.dt);
            k += 1;
        }
    }
}

/// One output sample of all joints, written in place by [`Decoder::sample_at`].
pub struct SampleMut<'b> {
    /// Positions, length J (rad).
    pub q: &'b mut [f64],
    /// Velocities, length J (rad/s).
    pub qd: &'b mut [f64],
    /// Accelerations, length J (rad/s²).
    pub qdd: &'b mut [f64],
    /// Jerks, length J (rad/s³).
    pub jerk: &'b mut [f64],
}

/// Owned per-motion decode state (no borrows), for callers that keep it next to the primitive
/// they decode, e.g. in a per-thread planner scratch: pass it to [`Dmp::decode_into_with`].
/// [`Decoder`] is this state plus the borrowed model and primitive, so both run the same code.
///
/// Buffers: 4 arrays of length J and 2 of length 4 J. A decode of a primitive with more joints
/// than the current capacity grows them once (allocating); otherwise nothing is allocated.
#[derive(Debug, Clone)]
pub struct DecodeScratch {
    gains: Gains,
    /// RK4 step as a transition matrix.
    tr: Transition,
    /// Forcing scale per joint, length J.
    kappa: Vec<f64>,
    /// tau * T (s).
    theta: f64,
    /// Control period of `step` (s).
    dt: f64,
    /// Index of the next control cycle for `step`.
    cycle: usize,
    /// Current interval [node, node + 1] of the grid.
    node: usize,
    /// Left node data per joint: [e, e', e'', e'''] in normalised time (4 x J, derivative-major).
    left: Vec<f64>,
    /// Right node data per joint.
    right: Vec<f64>,
    /// Forcing per joint at the left node (right limit).
    f_left: Vec<f64>,
    /// Forcing per joint at the right node (left limit).
    f_right: Vec<f64>,
    /// Last normalised time asked for.
    last_s: f64,
    /// The forced grid intervals already integrated for the primitive in `key`: interval `k`'s
    /// right node (`[e, e', e'', e''']`, derivative-major, then the forcing), `5 J` values each.
    /// The grid does not depend on the time scaling, the warp or the output rate, so a re-decode
    /// of the same primitive at another of them samples it again without integrating.
    grid: Vec<f64>,
    /// Valid intervals in `grid` (all forced ones, or none).
    grid_len: usize,
    /// Workspace of the grid integration.
    grid_buffers: crate::grid::GridBuffers,
    /// The current warp's segment bases and total ([`TimeWarp::prepare`]).
    warp_base: Vec<f64>,
    warp_total: f64,
    /// What `grid` was integrated for.
    key: GridKey,
    /// Whether the current decode started from a grid integrated before.
    reused: bool,
    /// Per joint: whether the current decode integrates its part of the grid.
    dirty: Vec<bool>,
    /// Whether to keep the integrated grid (off for one-off and stepwise decodes, which would
    /// only pay for the copy and its allocation).
    cache: bool,
}

/// What an integrated grid depends on: the codec and the primitive (bit for bit).
#[derive(Debug, Clone, Default)]
struct GridKey {
    dmp: u64,
    duration: u64,
    y_init: Vec<f64>,
    goal: Vec<f64>,
    weights: Vec<f64>,
}

impl GridKey {
    /// Same codec, duration and shape (joints, basis functions).
    fn same_shape(&self, dmp: &Dmp, prim: &Primitive) -> bool {
        self.dmp == dmp.id
            && self.duration == prim.duration.to_bits()
            && self.y_init.len() == prim.dof()
            && self.goal.len() == prim.dof()
            && self.weights.len() == prim.weights.data.len()
    }

    /// Joint `j`'s weights, start and goal bit for bit (with [`GridKey::same_shape`]).
    fn joint_matches(&self, prim: &Primitive, j: usize) -> bool {
        let m = prim.weights.n_basis;
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        self.y_init[j].to_bits() == prim.y_init[j].to_bits()
            && self.goal[j].to_bits() == prim.goal[j].to_bits()
            && same(&self.weights[j * m..(j + 1) * m], prim.weights.joint(j))
    }

    fn set(&mut self, dmp: &Dmp, prim: &Primitive) {
        self.dmp = dmp.id;
        self.duration = prim.duration.to_bits();
        for (k, v) in [
            (&mut self.y_init, &prim.y_init),
            (&mut self.goal, &prim.goal),
            (&mut self.weights, &prim.weights.data),
        ] {
            k.clear();
            k.extend_from_slice(v);
        }
    }
}

impl DecodeScratch {
    /// Room for a time warp of `n` segments, so that a warped decode with up to that many
    /// allocates nothing.
    pub fn reserve_warp_segments(&mut self, n: usize) {
        self.warp_base
            .reserve(n.saturating_sub(self.warp_base.len()));
    }

    /// Joint `j`'s position and velocity at the RK4 grid nodes, `[e_k, e'_k]` for k = 0..=N
    /// (normalised time, before adding the goal; the layout of the limit correction's scan grid),
    /// when this scratch holds the integrated grid of that joint of `prim` with codec `dmp`
    /// (its weights, start, goal and duration bit for bit); `false` (and `out` untouched)
    /// otherwise.
    pub(crate) fn joint_grid(
        &self,
        dmp: &Dmp,
        prim: &Primitive,
        j: usize,
        out: &mut Vec<f64>,
    ) -> bool {
        let nj = prim.dof();
        let n = dmp.settings.rk4_steps;
        let valid = self.cache
            && self.grid_len == n
            && j < nj
            && self.key.same_shape(dmp, prim)
            && self.key.joint_matches(prim, j);
        if !valid {
            return false;
        }
        // Every entry is written below: no zeroing first.
        out.resize(2 * (n + 1), 0.0);
        out[0] = prim.y_init[j] - prim.goal[j];
        out[1] = 0.0;
        let width = 5 * nj;
        for (o, node) in out[2..]
            .chunks_exact_mut(2)
            .zip(self.grid.chunks_exact(width))
        {
            o[0] = node[j];
            o[1] = node[nj + j];
        }
        true
    }

    /// Scratch with capacity for `dof` joints (the only allocation).
    pub fn new(dof: usize) -> Self {
        let gains = Gains::new(1.0);
        Self {
            gains,
            tr: Transition::new(&gains, 1.0),
            kappa: Vec::with_capacity(dof),
            theta: 1.0,
            dt: 1.0,
            cycle: 0,
            node: 0,
            left: Vec::with_capacity(4 * dof),
            right: Vec::with_capacity(4 * dof),
            f_left: Vec::with_capacity(dof),
            f_right: Vec::with_capacity(dof),
            last_s: 0.0,
            grid: Vec::new(),
            grid_len: 0,
            grid_buffers: Default::default(),
            warp_base: Vec::new(),
            warp_total: 1.0,
            key: GridKey::default(),
            reused: false,
            dirty: Vec::new(),
            cache: true,
        }
    }

    /// A scratch that integrates every decode afresh (no grid kept).
    fn uncached(dof: usize) -> Self {
        Self {
            cache: false,
            ..Self::new(dof)
        }
    }

    /// Whether the last decode re-sampled a grid integrated by an earlier decode of the same
    /// primitive (with this codec) instead of integrating it.
    pub fn reused_grid(&self) -> bool {
        self.reused
    }

    /// Starts a decode of `prim` (checked against `dmp`) at rest at `y_init`.
    fn init(&mut self, dmp: &Dmp, prim: &Primitive, dt: f64, tau: f64) -> Result<(), Error> {
        dmp.check_primitive(prim)?;
        DecodeOptions { dt, tau, tail: 0.0 }.validate()?;
        let nj = prim.dof();
        self.kappa.clear();
        self.kappa
            .extend((0..nj).map(|j| dmp.kappa(prim.y_init[j], prim.goal[j], prim.duration)));
        for v in [&mut self.left, &mut self.right] {
            v.clear();
            v.resize(4 * nj, 0.0);
        }
        for v in [&mut self.f_left, &mut self.f_right] {
            v.clear();
            v.resize(nj, 0.0);
        }
        self.gains = Gains::new(dmp.p_eff(prim.duration));
        self.tr = Transition::new(&self.gains, 1.0 / dmp.settings.rk4_steps as f64);
        self.theta = tau * prim.duration;
        self.dt = dt;
        // Joints whose part of the grid must be integrated: all of them, unless the grid holds
        // this codec's grid of a primitive of the same shape and duration, then only those whose
        // weights, start or goal changed (each joint's grid depends on its own only).
        // (An uncached scratch keeps no grid and allocates no flags.)
        if self.cache {
            self.dirty.clear();
            self.dirty.resize(nj, true);
            if self.grid_len > 0 && self.key.same_shape(dmp, prim) {
                for j in 0..nj {
                    self.dirty[j] = !self.key.joint_matches(prim, j);
                }
            }
        }
        self.reused = self.cache && !self.dirty.contains(&true);
        if !self.reused {
            if self.cache {
                self.key.set(dmp, prim);
            }
            // Integrated in `reset`.
            self.grid_len = 0;
        }
        self.reset(dmp, prim);
        Ok(())
    }

    /// Restarts from rest at `y_init` (no allocation).
    fn reset(&mut self, dmp: &Dmp, prim: &Primitive) {
        let nj = self.kappa.len();
        let (lo, hi) = dmp.node_range[0];
        for j in 0..nj {
            let e = prim.y_init[j] - prim.goal[j];
            let w = &prim.weights.joint(j)[lo..hi];
            let f = self.kappa[j] * dot(&dmp.nodes[lo..hi], w);
            self.f_left[j] = f;
            self.left[j] = e;
            self.left[nj + j] = 0.0;
            self.left[2 * nj + j] = 0.0;
            self.left[3 * nj + j] = self.gains.jerk(e, 0.0, 0.0, f);
        }
        self.node = 0;
        self.cycle = 0;
        self.last_s = 0.0;
        if self.cache && self.grid_len == 0 {
            crate::grid::integrate_grid(
                dmp,
                prim,
                &crate::grid::GridInputs {
                    kappa: &self.kappa,
                    gains: &self.gains,
                    tr: &self.tr,
                    left: &self.left,
                    f_left: &self.f_left,
                },
                &self.dirty,
                &mut self.grid_buffers,
                &mut self.grid,
            );
            self.grid_len = dmp.settings.rk4_steps;
        }
        self.integrate_right(dmp, prim);
    }

    /// Integrates from the left node to the right node of the current interval.
    fn integrate_right(&mut self, dmp: &Dmp, prim: &Primitive) {
        let nj = self.kappa.len();
        let m = dmp.n_basis();
        let n = dmp.settings.rk4_steps;
        let k = self.node;
        let width = 5 * nj;
        if k < self.grid_len {
            let g = &self.grid[k * width..(k + 1) * width];
            self.right.copy_from_slice(&g[..4 * nj]);
            self.f_right.copy_from_slice(&g[4 * nj..]);
            return;
        }
        if k < n {
            let (mlo, mhi) = dmp.mid_range[k];
            let (nlo, nhi) = dmp.node_range[k + 1];
            let mid = &dmp.mids[k * m + mlo..k * m + mhi];
            let end = &dmp.nodes[(k + 1) * m + nlo..(k + 1) * m + nhi];
            for j in 0..nj {
                let w = prim.weights.joint(j);
                let kj = self.kappa[j];
                let fm = kj * dot(mid, &w[mlo..mhi]);
                let fe = kj * dot(end, &w[nlo..nhi]);
                self.step_joint(j, fm, fe);
            }
        } else {
            for j in 0..nj {
                self.step_joint(j, 0.0, 0.0);
            }
        }
    }

    #[inline(always)]
    fn step_joint(&mut self, j: usize, fm: f64, fe: f64) {
        let nj = self.f_left.len();
        let y = [self.left[j], self.left[nj + j], self.left[2 * nj + j]];
        let ny = self.tr.apply(y, self.f_left[j], fm, fe);
        self.right[j] = ny[0];
        self.right[nj + j] = ny[1];
        self.right[2 * nj + j] = ny[2];
        self.right[3 * nj + j] = self.gains.jerk(ny[0], ny[1], ny[2], fe);
        self.f_right[j] = fe;
    }

    /// Moves to the next grid interval.
    fn advance_interval(&mut self, dmp: &Dmp, prim: &Primitive) {
        let nj = self.kappa.len();
        let n = dmp.settings.rk4_steps;
        self.left.copy_from_slice(&self.right);
        self.f_left.copy_from_slice(&self.f_right);
        self.node += 1;
        if self.node == n {
            // Forcing switches off at s = 1: right-limit jerk without forcing.
            self.f_left.fill(0.0);
            for j in 0..nj {
                self.left[3 * nj + j] =
                    self.gains
                        .jerk(self.left[j], self.left[nj + j], self.left[2 * nj + j], 0.0);
            }
        }
        self.integrate_right(dmp, prim);
    }

    /// See [`Decoder::sample_at`].
    #[inline(always)]
    fn sample_at(
        &mut self,
        dmp: &Dmp,
        prim: &Primitive,
        t: f64,
        out: SampleMut<'_>,
    ) -> Result<(), Error> {
        if !t.is_finite() {
            return Err(Error::NonFinite {
                what: "sample time",
                index: 0,
            });
        }
        let s = (t / self.theta).max(0.0);
        let it = 1.0 / self.theta;
        self.write_sample(dmp, prim, s, t, (it, 0.0, 0.0), out)
    }

    /// The warped sample at time `t` (see [`crate::warp`]): `s` from the warp's elapsed time
    /// `t / theta`, then the chain rule with the warp's `(s_dot, s_ddot, s_dddot)`.
    #[inline(always)]
    fn sample_warped(
        &mut self,
        dmp: &Dmp,
        prim: &Primitive,
        warp: &TimeWarp,
        t: f64,
        out: SampleMut<'_>,
    ) -> Result<(), Error> {
        if !t.is_finite() {
            return Err(Error::NonFinite {
                what: "sample time",
                index: 0,
            });
        }
        let s = warp.phase_at_with(
            (t / self.theta).max(0.0),
            self.last_s,
            self.warp_total,
            &self.warp_base,
        );
        let rates = warp.rates(s, self.theta);
        self.write_sample(dmp, prim, s, t, rates, out)
    }

    /// Writes the state at normalised time `s` (physical time `t`, for the error message) with
    /// `(s_dot, s_ddot, s_dddot)` = `rates`: `qd = e' s_dot`, `qdd = e'' s_dot^2 + e' s_ddot`,
    /// `jerk = e''' s_dot^3 + 3 e'' s_dot s_ddot + e' s_dddot`.
    #[inline(always)]
    fn write_sample(
        &mut self,
        dmp: &Dmp,
        prim: &Primitive,
        s: f64,
        t: f64,
        (sd, sdd, sddd): (f64, f64, f64),
        out: SampleMut<'_>,
    ) -> Result<(), Error> {
        let nj = self.kappa.len();
        check_len("q", out.q, nj)?;
        check_len("qd", out.qd, nj)?;
        check_len("qdd", out.qdd, nj)?;
        check_len("jerk", out.jerk, nj)?;
        if s < self.last_s {
            return Err(Error::TimeWentBack {
                t,
                last: self.last_s * self.theta,
            });
        }
        self.last_s = s;
        let n = dmp.settings.rk4_steps;
        let (idx, theta) = locate(s, n);
        // With the whole grid integrated, the interval's two nodes are read where they are (the
        // left one is the previous interval's right node, or the start); otherwise, and past
        // the forced grid, the stepwise interval state is advanced to them.
        let width = 5 * nj;
        let from_grid = self.cache && self.grid_len == n && idx < n;
        if !from_grid {
            while self.node < idx {
                self.advance_interval(dmp, prim);
            }
        }
        let (left, right) = if from_grid {
            let right = &self.grid[idx * width..idx * width + 4 * nj];
            let left = match idx {
                // `left` holds the start until the stepwise state moves on, which only happens
                // past the forced grid (times never go back).
                0 => &self.left[..4 * nj],
                _ => &self.grid[(idx - 1) * width..(idx - 1) * width + 4 * nj],
            };
            (left, right)
        } else {
            (&self.left[..4 * nj], &self.right[..4 * nj])
        };
        let hs = 1.0 / n as f64;
        let sc = [1.0, hs, hs * hs, hs * hs * hs];
        // d^k e / ds^k = (d^k / d theta^k of the local interpolant) / hs^k.
        let de = [1.0 / sc[1], 1.0 / sc[2], 1.0 / sc[3]];
        let warped = sdd != 0.0 || sddd != 0.0;
        let phys = [de[0] * sd, de[1] * sd * sd, de[2] * sd * sd * sd];
        let goal = &prim.goal[..nj];
        interp_all(
            theta,
            &sc,
            left,
            right,
            [
                &mut out.q[..nj],
                &mut out.qd[..nj],
                &mut out.qdd[..nj],
                &mut out.jerk[..nj],
            ],
        );
        let [q, qd, qdd, jerk] = [
            &mut out.q[..nj],
            &mut out.qd[..nj],
            &mut out.qdd[..nj],
            &mut out.jerk[..nj],
        ];
        for j in 0..nj {
            let (o1, o2) = (qd[j], qdd[j]);
            q[j] += goal[j];
            qd[j] = o1 * phys[0];
            qdd[j] = o2 * phys[1];
            jerk[j] *= phys[2];
            if warped {
                let (e1, e2) = (o1 * de[0], o2 * de[1]);
                qdd[j] += e1 * sdd;
                jerk[j] += 3.0 * e2 * sd * sdd + e1 * sddd;
            }
        }
        Ok(())
    }

    /// See [`Decoder::step`].
    fn step(&mut self, dmp: &Dmp, prim: &Primitive, out: SampleMut<'_>) -> Result<f64, Error> {
        let t = self.cycle as f64 * self.dt;
        self.sample_at(dmp, prim, t, out)?;
        self.cycle += 1;
        Ok(t)
    }
}

/// Stepwise decoder: the per-motion state (Model/Data split: the [`Dmp`] is the model). All
/// memory is allocated in [`Decoder::new`]; [`Decoder::step`] and [`Decoder::sample_at`]
/// allocate nothing.
#[derive(Debug, Clone)]
pub struct Decoder<'a> {
    dmp: &'a Dmp,
    prim: &'a Primitive,
    state: DecodeScratch,
}

impl<'a> Decoder<'a> {
    /// Starts a decode of `prim` at rest at `y_init` with time scaling `tau` and control period
    /// `dt` (used by [`Decoder::step`]).
    pub fn new(dmp: &'a Dmp, prim: &'a Primitive, dt: f64, tau: f64) -> Result<Self, Error> {
        let mut state = DecodeScratch::uncached(prim.dof());
        state.init(dmp, prim, dt, tau)?;
        Ok(Self { dmp, prim, state })
    }

    /// Restarts from rest at `y_init` (no allocation).
    pub fn reset(&mut self) {
        self.state.reset(self.dmp, self.prim);
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.prim.dof()
    }

    /// Duration of the forced motion \(\tau T\) (s).
    pub fn end_time(&self) -> f64 {
        self.state.theta
    }

    /// True once the last [`Decoder::step`] reached or passed \(\tau T\).
    pub fn finished(&self) -> bool {
        self.state.last_s >= 1.0
    }

    /// Writes the state at time `t` (s, measured from the start of the motion). Times must not
    /// decrease between calls ([`Error::TimeWentBack`]; call [`Decoder::reset`] to go back).
    pub fn sample_at(&mut self, t: f64, out: SampleMut<'_>) -> Result<(), Error> {
        self.state.sample_at(self.dmp, self.prim, t, out)
    }

    /// One control cycle: writes the sample at `k dt` for the k-th call (k = 0, 1, ...) and
    /// returns its time (s). Continues past \(\tau T\) with the unforced (settling) motion.
    pub fn step(&mut self, out: SampleMut<'_>) -> Result<f64, Error> {
        self.state.step(self.dmp, self.prim, out)
    }
}

impl Dmp {
    /// Decodes a primitive into a new trajectory (allocating convenience over
    /// [`Dmp::decode_into`]).
    pub fn decode(&self, prim: &Primitive, opts: &DecodeOptions) -> Result<Trajectory, Error> {
        let mut t = Trajectory::default();
        self.decode_into(prim, opts, &mut t)?;
        Ok(t)
    }

    /// Decodes into `out`, reusing its buffers. Samples at `k dt` below \(\tau T\), one at
    /// \(\tau T\) exactly, then `opts.tail` seconds of unforced settling. Allocates a small
    /// [`DecodeScratch`]; [`Dmp::decode_into_with`] reuses one.
    pub fn decode_into(
        &self,
        prim: &Primitive,
        opts: &DecodeOptions,
        out: &mut Trajectory,
    ) -> Result<(), Error> {
        let mut scratch = DecodeScratch::uncached(prim.dof());
        self.decode_into_with(prim, opts, out, &mut scratch)
    }

    /// [`Dmp::decode_into`] with caller-owned decode state: allocates nothing when `out`'s
    /// vectors have the capacity for the samples and `scratch` for the joints (buffers are
    /// reused with `clear` / `resize`). The result does not depend on what `scratch` decoded
    /// before.
    pub fn decode_into_with(
        &self,
        prim: &Primitive,
        opts: &DecodeOptions,
        out: &mut Trajectory,
        scratch: &mut DecodeScratch,
    ) -> Result<(), Error> {
        opts.validate()?;
        scratch.init(self, prim, opts.dt, opts.tau)?;
        self.sample_all(prim, opts, None, out, scratch)
    }

    cpu_dispatch! {
        /// Samples at `times.sample_times(T)` into `out` from a `scratch` that
        /// `DecodeScratch::init` set up, warped by `warp` if given; the sampling loop compiled for
        /// AVX2 + FMA where the CPU has them (the interpolation kernel then inlines into it; the
        /// same operations).
        fn sample_all / sample_all_avx2 ["avx2", "fma"] (
            &self,
            prim: &Primitive,
            times: &DecodeOptions,
            warp: Option<&TimeWarp>,
            out: &mut Trajectory,
            scratch: &mut DecodeScratch,
        ) -> Result<(), Error> => sample_all_body
    }

    #[inline(always)]
    fn sample_all_body(
        &self,
        prim: &Primitive,
        times: &DecodeOptions,
        warp: Option<&TimeWarp>,
        out: &mut Trajectory,
        scratch: &mut DecodeScratch,
    ) -> Result<(), Error> {
        let nj = prim.dof();
        out.dof = nj;
        times.sample_times_into(prim.duration, &mut out.times);
        let k = out.times.len();
        // Every entry is written below: no zeroing first (a failed decode leaves the
        // trajectory empty).
        for v in [&mut out.q, &mut out.qd, &mut out.qdd, &mut out.jerk] {
            v.resize(k * nj, 0.0);
        }
        if let Some(w) = warp {
            scratch.warp_total = w.prepare(&mut scratch.warp_base);
        }
        for i in 0..k {
            let r = i * nj..(i + 1) * nj;
            let sample = SampleMut {
                q: &mut out.q[r.clone()],
                qd: &mut out.qd[r.clone()],
                qdd: &mut out.qdd[r.clone()],
                jerk: &mut out.jerk[r],
            };
            let done = match warp {
                Some(w) => scratch.sample_warped(self, prim, w, out.times[i], sample),
                None => scratch.sample_at(self, prim, out.times[i], sample),
            };
            if let Err(e) = done {
                for v in [
                    &mut out.times,
                    &mut out.q,
                    &mut out.qd,
                    &mut out.qdd,
                    &mut out.jerk,
                ] {
                    v.clear();
                }
                return Err(e);
            }
        }
        Ok(())
    }
}

impl Dmp {
    /// [`Dmp::decode_into_with`] with a local time warp (see [`crate::warp`]): samples at
    /// `k dt` below the warped duration \(\tau T\,u(1)\), then one at it exactly (no tail). An
    /// empty warp gives the unwarped decode.
    pub fn decode_warped_into_with(
        &self,
        prim: &Primitive,
        opts: &DecodeOptions,
        warp: &TimeWarp,
        out: &mut Trajectory,
        scratch: &mut DecodeScratch,
    ) -> Result<(), Error> {
        if warp.is_empty() {
            return self.decode_into_with(
                prim,
                &DecodeOptions { tail: 0.0, ..*opts },
                out,
                scratch,
            );
        }
        opts.validate()?;
        warp.validate()?;
        scratch.init(self, prim, opts.dt, opts.tau)?;
        let stretched = DecodeOptions {
            tau: opts.tau * warp.total(),
            tail: 0.0,
            ..*opts
        };
        self.sample_all(prim, &stretched, Some(warp), out, scratch)
    }
}
