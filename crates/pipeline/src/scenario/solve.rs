//! One ground-truth solve of a query with the optimal planner, as a dataset record, inside the
//! joint ranges backed off by the scenario's position margin.

use crate::dataset::{Record, status};
use tomp_optimal::{ModelDynamics, RobotDynamics, Settings as OptSettings, Status, Workspace};

/// Joint ranges of one ground-truth query with a position backoff `margin` (rad): each range is
/// shrunk by `margin` on both sides, but never past the query's own start and goal, so a query
/// that starts or ends near a limit is still solved (only the motion between is kept inside).
pub fn backed_off_limits(
    lower: &[f64],
    upper: &[f64],
    q_start: &[f64],
    q_goal: &[f64],
    margin: f64,
) -> (Vec<f64>, Vec<f64>) {
    let lo = (0..lower.len())
        .map(|j| {
            (lower[j] + margin)
                .min(q_start[j])
                .min(q_goal[j])
                .max(lower[j])
        })
        .collect();
    let hi = (0..upper.len())
        .map(|j| {
            (upper[j] - margin)
                .max(q_start[j])
                .max(q_goal[j])
                .min(upper[j])
        })
        .collect();
    (lo, hi)
}

/// One ground-truth solve, as a dataset record (failed solves keep their status, no samples).
/// `limits` are the real joint ranges `(lower, upper)` and `margin` the position backoff (0 for
/// an evaluation reference).
#[allow(clippy::too_many_arguments)]
pub fn solve_record(
    dynamics: &mut ModelDynamics,
    ws: &mut Workspace,
    settings: &OptSettings,
    x: &[f64],
    com: [f64; 3],
    dt: f64,
    limits: (&[f64], &[f64]),
    margin: f64,
) -> (Record, Option<tomp_optimal::Solution>) {
    let n = (x.len() - 1) / 2;
    let (lo, hi) = backed_off_limits(limits.0, limits.1, &x[..n], &x[n..2 * n], margin);
    dynamics.model.lower.copy_from_slice(&lo);
    dynamics.model.upper.copy_from_slice(&hi);
    let failed = |st: u8| Record {
        index: 0,
        x: x.to_vec(),
        status: st,
        duration: f64::NAN,
        q: vec![],
        qd: vec![],
        qdd: vec![],
    };
    if dynamics.set_payload(x[2 * n], com).is_err() {
        return (failed(status::INFEASIBLE), None);
    }
    let sol = match ws.solve(dynamics, &x[..n], &x[n..2 * n], settings) {
        Ok(s) => s,
        Err(_) => return (failed(status::NUMERICAL_ERROR), None),
    };
    let st = match sol.status {
        Status::Solved => status::SOLVED,
        Status::MaxIterations => status::MAX_ITERATIONS,
        Status::Infeasible => status::INFEASIBLE,
        _ => status::NUMERICAL_ERROR,
    };
    if st != status::SOLVED {
        return (failed(st), Some(sol));
    }
    let s = sol.trajectory.sample(dynamics, dt);
    let flat = |v: &Vec<Vec<f64>>| v.iter().flatten().copied().collect::<Vec<f64>>();
    let r = Record {
        index: 0,
        x: x.to_vec(),
        status: st,
        duration: sol.trajectory.duration,
        q: flat(&s.q),
        qd: flat(&s.qd),
        qdd: flat(&s.qdd),
    };
    (r, Some(sol))
}

#[cfg(test)]
mod tests {
    use super::backed_off_limits;

    #[test]
    fn position_backoff_never_excludes_the_query_itself() {
        let (lo, hi) = (vec![-1.0, -1.0], vec![1.0, 1.0]);
        // Joint 0 far from its limits: shrunk by the margin; joint 1 starts near its upper limit
        // and ends near its lower one: the range keeps both ends.
        let (l, h) = backed_off_limits(&lo, &hi, &[0.0, 0.98], &[0.2, -0.99], 0.05);
        assert_eq!(l, vec![-0.95, -0.99]);
        assert_eq!(h, vec![0.95, 0.98]);
        // Zero margin: the real limits.
        let (l, h) = backed_off_limits(&lo, &hi, &[0.0, 0.98], &[0.2, -0.99], 0.0);
        assert_eq!((l, h), (lo, hi));
    }
}
