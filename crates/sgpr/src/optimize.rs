//! Hyperparameter fitting: maximise the exact log marginal likelihood or the Titsias / DTC
//! objective with L-BFGS (argmin, More-Thuente line search) over log hyperparameters.

use crate::data::{Hyperparameters, Samples};
use crate::error::{Result, SgprError};
use crate::exact::{Prepared, check_hyper, validate_jitter};
use crate::inducing::random_subset;
use crate::objective::{Bound, exact_objective, sparse_objective};
use argmin::core::{CostFunction, Executor, Gradient, State, TerminationReason, TerminationStatus};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// The quantity maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Objective {
    /// Exact log marginal likelihood (`O(n^3)` per evaluation).
    Exact,
    /// A sparse objective with `num_inducing` random inducing points (`O(n m^2)`).
    #[default]
    Sparse,
}

/// Settings of [`optimize_hyperparameters`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimizeSettings {
    /// Exact or sparse objective; default sparse.
    pub objective: Objective,
    /// Bound used by the sparse objective; default [`Bound::Titsias`].
    pub bound: Bound,
    /// Inducing points for the sparse objective (random, fixed during the run); default 300.
    pub num_inducing: usize,
    /// Optimise on a random subset of this many samples (`None`: all); default `None`.
    pub subset: Option<usize>,
    /// Seed for the subset and the inducing points; default 0.
    pub seed: u64,
    /// L-BFGS iterations; default 100.
    pub max_iters: u64,
    /// L-BFGS memory; default 7.
    pub memory: usize,
    /// Stop when the gradient norm of the objective divided by `n p` is below this; default 1e-6.
    pub tol_grad: f64,
    /// Relative jitter on `K_mm` (sparse) or `K_nn` (exact), fixed during the run; default 1e-6.
    pub jitter: f64,
    /// Smallest length scale searched (standardised units: input standard deviations, > 0);
    /// default 0.05. A length scale far below the spacing of the training inputs fits noise,
    /// and makes the prediction jump with the last digits of an input; the search is kept above
    /// this floor by the same quadratic wall as the box on every log hyperparameter.
    #[serde(default = "min_length_scale")]
    pub min_length_scale: f64,
}

fn min_length_scale() -> f64 {
    0.05
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        Self {
            objective: Objective::Sparse,
            bound: Bound::Titsias,
            num_inducing: 300,
            subset: None,
            seed: 0,
            max_iters: 100,
            memory: 7,
            tol_grad: 1e-6,
            jitter: 1e-6,
            min_length_scale: min_length_scale(),
        }
    }
}

impl OptimizeSettings {
    /// Rejects zero sizes, a non-positive tolerance and bad jitter.
    pub fn validate(&self) -> Result<()> {
        validate_jitter(self.jitter, self.jitter)?;
        let bad = |name, reason: &str| {
            Err(SgprError::Setting {
                name,
                reason: reason.into(),
            })
        };
        if self.num_inducing == 0 && self.objective == Objective::Sparse {
            return bad("num_inducing", "must be > 0");
        }
        if self.subset == Some(0) {
            return bad("subset", "must be > 0");
        }
        if self.memory == 0 {
            return bad("memory", "must be > 0");
        }
        if !(self.tol_grad.is_finite() && self.tol_grad > 0.0) {
            return bad("tol_grad", "must be finite and > 0");
        }
        if !(self.min_length_scale.is_finite() && self.min_length_scale > 0.0) {
            return bad("min_length_scale", "must be finite and > 0");
        }
        Ok(())
    }
}

/// How the optimisation ended (an outcome, not an error).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum OptimizeStatus {
    /// Gradient or cost tolerance met.
    Converged,
    /// `max_iters` reached.
    MaxIterations,
    /// The line search or an evaluation stopped the run (message); the best point is returned.
    Stopped(String),
}

/// Result of [`optimize_hyperparameters`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimizeReport {
    /// Best hyperparameters found (standardised space).
    pub hyperparameters: Hyperparameters,
    /// Objective at the best point (log likelihood or bound, summed over outputs).
    pub value: f64,
    /// Objective at the initial point.
    pub initial_value: f64,
    /// L-BFGS iterations.
    pub iterations: u64,
    /// Objective + gradient evaluations.
    pub evaluations: usize,
    /// How the run ended.
    pub status: OptimizeStatus,
    /// Inducing indices (into the optimisation subset) used by the sparse objective.
    pub inducing: Vec<usize>,
}

/// Box on the log hyperparameters searched, `[-LOG_BOX, LOG_BOX]`.
const LOG_BOX: f64 = 20.0;
/// Curvature of the quadratic wall outside the box (objective units per log unit squared).
const BOX_WALL: f64 = 1e3;

struct Problem<'a> {
    prep: &'a Prepared,
    idx: Vec<usize>,
    settings: &'a OptimizeSettings,
    scale: f64,
    /// Last evaluation (theta, -F / scale, -grad / scale), and the best one seen.
    cache: Mutex<Cache>,
}

#[derive(Default)]
struct Cache {
    last: Option<(Vec<f64>, f64, Vec<f64>)>,
    best: Option<(Vec<f64>, f64)>,
    evaluations: usize,
}

impl Problem<'_> {
    fn eval(&self, theta: &[f64]) -> std::result::Result<(f64, Vec<f64>), argmin::core::Error> {
        let mut c = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((t, f, g)) = &c.last
            && t.as_slice() == theta
        {
            return Ok((*f, g.clone()));
        }
        if let Some(i) = theta.iter().position(|v| !v.is_finite()) {
            return Err(argmin::core::Error::msg(format!(
                "log hyperparameter {i} is not finite"
            )));
        }
        // Outside the box |log θ| <= 20 (log l >= log min_length_scale) the objective is continued by a quadratic wall: the value
        // at the clamped point plus BOX_WALL * excess^2. A long first L-BFGS step (the initial
        // inverse Hessian is the identity) then sees a large but finite cost and backtracks,
        // instead of ending the whole run at its first trial point.
        // The first d parameters are the log length scales, floored at min_length_scale.
        let floor = self.settings.min_length_scale.ln().clamp(-LOG_BOX, LOG_BOX);
        let clamped: Vec<f64> = theta
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let lo = if i < self.prep.d { floor } else { -LOG_BOX };
                v.clamp(lo, LOG_BOX)
            })
            .collect();
        let excess: Vec<f64> = theta.iter().zip(&clamped).map(|(t, c)| t - c).collect();
        let h = Hyperparameters::from_log_params(&clamped);
        let r = match self.settings.objective {
            Objective::Exact => exact_objective(self.prep, &h, self.settings.jitter),
            Objective::Sparse => sparse_objective(
                self.prep,
                &h,
                &self.idx,
                self.settings.bound,
                self.settings.jitter,
            ),
        };
        c.evaluations += 1;
        let (v, g) = r.map_err(|e| argmin::core::Error::msg(e.to_string()))?;
        if !v.is_finite() || g.iter().any(|x| !x.is_finite()) {
            return Err(argmin::core::Error::msg("non-finite objective"));
        }
        let wall: f64 = excess.iter().map(|e| e * e).sum::<f64>() * BOX_WALL;
        let f = -v / self.scale + wall;
        let g: Vec<f64> = g
            .iter()
            .zip(&excess)
            .map(|(x, e)| {
                if *e != 0.0 {
                    2.0 * BOX_WALL * e
                } else {
                    -x / self.scale
                }
            })
            .collect();
        if c.best.as_ref().is_none_or(|(_, bf)| f < *bf) {
            c.best = Some((clamped.clone(), f));
        }
        c.last = Some((theta.to_vec(), f, g.clone()));
        Ok((f, g))
    }
}

/// argmin takes its problem by value; this borrows ours so the cache survives a failed run.
struct ProblemRef<'p, 'a>(&'p Problem<'a>);

impl CostFunction for ProblemRef<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.0.eval(p)?.0)
    }
}

impl Gradient for ProblemRef<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, p: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        Ok(self.0.eval(p)?.1)
    }
}

/// Maximise the chosen objective over `[log l, log s_f, log s_n]` from `init` with L-BFGS.
///
/// The objective is divided by `n p` internally so that `tol_grad` does not depend on the data
/// size. Errors only if the initial point cannot be evaluated; a later failed evaluation (for
/// example a factorisation failing at an extreme step) ends the run with
/// [`OptimizeStatus::Stopped`] and the best point so far.
pub fn optimize_hyperparameters(
    data: &Samples<'_>,
    init: &Hyperparameters,
    settings: &OptimizeSettings,
) -> Result<OptimizeReport> {
    settings.validate()?;
    check_hyper(init, data.n_inputs())?;
    let prep = match settings.subset {
        Some(s) if s < data.len() => {
            let rows = random_subset(data.len(), s, settings.seed ^ 0x5eed);
            let (x, y) = data.gather(&rows);
            let sub = Samples::new(&x, data.n_inputs(), &y, data.n_outputs())?;
            match data.fixed_inputs() {
                Some(f) => Prepared::new(&sub.with_fixed_inputs(f)?),
                None => Prepared::new(&sub),
            }
        }
        _ => Prepared::new(data),
    };
    let idx = match settings.objective {
        Objective::Exact => Vec::new(),
        Objective::Sparse => {
            if settings.num_inducing > prep.n {
                return Err(SgprError::Setting {
                    name: "num_inducing",
                    reason: format!("{} > {} samples", settings.num_inducing, prep.n),
                });
            }
            random_subset(prep.n, settings.num_inducing, settings.seed)
        }
    };
    let scale = (prep.n * prep.p) as f64;
    let problem = Problem {
        prep: &prep,
        idx: idx.clone(),
        settings,
        scale,
        cache: Mutex::new(Cache::default()),
    };
    let theta0 = init.to_log_params();
    let f0 = problem
        .eval(&theta0)
        .map_err(|e| SgprError::Optimizer(format!("initial point: {e}")))?
        .0;
    let solver = LBFGS::new(MoreThuenteLineSearch::new(), settings.memory)
        .with_tolerance_grad(settings.tol_grad)
        .and_then(|s| s.with_tolerance_cost(1e-12))
        .map_err(|e| SgprError::Optimizer(e.to_string()))?;
    let run = Executor::new(ProblemRef(&problem), solver)
        .configure(|s| s.param(theta0.clone()).max_iters(settings.max_iters))
        .run();
    let (iterations, status) = match &run {
        Ok(r) => {
            let st = r.state();
            let status = match st.get_termination_status() {
                TerminationStatus::Terminated(TerminationReason::MaxItersReached) => {
                    OptimizeStatus::MaxIterations
                }
                TerminationStatus::Terminated(TerminationReason::SolverConverged)
                | TerminationStatus::Terminated(TerminationReason::TargetCostReached) => {
                    OptimizeStatus::Converged
                }
                other => OptimizeStatus::Stopped(format!("{other:?}")),
            };
            (st.get_iter(), status)
        }
        Err(e) => (0, OptimizeStatus::Stopped(e.to_string())),
    };
    let cache = problem
        .cache
        .into_inner()
        .unwrap_or_else(|e| e.into_inner());
    let (theta, fbest) = cache.best.unwrap_or((theta0, f0));
    Ok(OptimizeReport {
        hyperparameters: Hyperparameters::from_log_params(&theta),
        value: -fbest * scale,
        initial_value: -f0 * scale,
        iterations,
        evaluations: cache.evaluations,
        status,
        inducing: idx,
    })
}
