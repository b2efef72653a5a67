//! The QP subproblem of an SQP iteration: the sparse assembly that both backends read, the
//! structured backend's tolerances and the dispatch to a backend.

// Index loops over knots and joints address several parallel arrays at once; iterator
// chains would hide the (k, j) indexing that the maths is written in.
#![allow(clippy::needless_range_loop)]

use super::Workspace;
use crate::bandqp::{QpStatus, Tolerances};
use crate::sparse::Csc;
use crate::{OptimalError, QpSolver};

/// A sparse matrix assembled by a fixed sequence of `push` calls: the first assembly records the
/// pattern, later ones only write values (Clarabel keeps its symbolic factorisation).
#[derive(Clone, Debug, Default)]
pub(super) struct Assembled {
    nrows: usize,
    ncols: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    slot: Vec<usize>,
    cursor: usize,
    pub(super) csc: Option<Csc>,
}

impl Assembled {
    pub(super) fn new(nrows: usize, ncols: usize) -> Self {
        Self {
            nrows,
            ncols,
            ..Default::default()
        }
    }
    pub(super) fn begin(&mut self) {
        self.cursor = 0;
        match self.csc.as_mut() {
            Some(m) => m.nzval.fill(0.0),
            None => {
                self.rows.clear();
                self.cols.clear();
                self.vals.clear();
            }
        }
    }
    #[inline]
    pub(super) fn push(&mut self, r: usize, c: usize, v: f64) {
        match self.csc.as_mut() {
            Some(m) => m.nzval[self.slot[self.cursor]] += v,
            None => {
                debug_assert!(r < self.nrows && c < self.ncols);
                self.rows.push(r);
                self.cols.push(c);
                self.vals.push(v);
            }
        }
        self.cursor += 1;
    }
    pub(super) fn finish(&mut self) {
        if self.csc.is_some() {
            debug_assert_eq!(self.cursor, self.slot.len());
            return;
        }
        let ne = self.rows.len();
        let mut order: Vec<usize> = (0..ne).collect();
        order.sort_unstable_by_key(|&e| (self.cols[e], self.rows[e]));
        let mut colptr = vec![0usize; self.ncols + 1];
        let mut rowval = Vec::with_capacity(ne);
        let mut nzval = Vec::with_capacity(ne);
        self.slot = vec![0; ne];
        let mut last: Option<(usize, usize)> = None;
        for &e in &order {
            let key = (self.cols[e], self.rows[e]);
            if last != Some(key) {
                rowval.push(key.1);
                nzval.push(0.0);
                colptr[key.0 + 1] += 1;
                last = Some(key);
            }
            let s = nzval.len() - 1;
            nzval[s] += self.vals[e];
            self.slot[e] = s;
        }
        for c in 0..self.ncols {
            colptr[c + 1] += colptr[c];
        }
        self.csc = Some(Csc {
            m: self.nrows,
            n: self.ncols,
            colptr,
            rowval,
            nzval,
        });
    }
}

impl Workspace {
    /// Solves the assembled QP with `backend`; `tight` selects the accurate interior-point
    /// settings (see [`structured_tolerances`], and `clarabel_qp::qp_settings`). Only the values
    /// change between calls, so Clarabel keeps its symbolic factorisation and the structured
    /// solver its reduced pattern.
    pub(super) fn solve_qp(
        &mut self,
        tight: bool,
        backend: QpSolver,
    ) -> Result<QpOutcome, OptimalError> {
        let (Some(p), Some(a)) = (self.p.csc.as_ref(), self.a.csc.as_ref()) else {
            return Err(OptimalError::QpSetup("QP not assembled".into()));
        };
        #[cfg(all(test, feature = "clarabel"))]
        if self.cross_check.is_some() {
            return self.solve_qp_both();
        }
        if backend == QpSolver::Structured {
            let (st, it) = self.reduced.solve(
                self.nv,
                self.big_n,
                self.m_eq,
                p,
                &self.qv,
                a,
                &self.b,
                &self.z,
                &self.dq,
                self.moving.then_some(&self.start_lin[..]),
                self.qs,
                &structured_tolerances(tight),
                &mut self.qp_x,
                &mut self.qp_z,
            );
            self.qp_iters = it;
            return Ok(match st {
                QpStatus::Solved => QpOutcome::Solved,
                QpStatus::MaxIterations => QpOutcome::Failed("MaxIterations".into()),
                QpStatus::NumericalError => QpOutcome::Failed("NumericalError".into()),
            });
        }
        #[cfg(feature = "clarabel")]
        return self.solve_qp_clarabel(tight);
        #[cfg(not(feature = "clarabel"))]
        Err(OptimalError::InvalidSettings {
            field: "qp_solver",
            reason: "Clarabel: tomp-optimal was built without its `clarabel` feature".into(),
        })
    }
}

/// What a QP solve gave the SQP.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum QpOutcome {
    /// Solved to the requested tolerances.
    Solved,
    /// Solved to reduced accuracy (Clarabel's `AlmostSolved`); the SQP accepts it.
    #[cfg_attr(not(feature = "clarabel"), allow(dead_code))]
    AlmostSolved,
    /// No usable solution; the backend's status.
    Failed(String),
}

/// Tolerances of the structured backend, the same as `clarabel_qp::qp_settings` gives Clarabel (one step of
/// iterative refinement on the normal equations where Clarabel refines its KKT solves).
pub(super) fn structured_tolerances(tight: bool) -> Tolerances {
    let (gap, feas) = if tight { (1e-7, 1e-7) } else { (1e-4, 1e-5) };
    Tolerances {
        gap_abs: gap,
        gap_rel: gap,
        feas,
        max_iter: 100,
        refine: tight,
    }
}
