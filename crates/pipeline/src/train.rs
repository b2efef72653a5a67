//! Training: DMP³-encode every solved record, fit the sparse GP x -> (w, T_f), collect the
//! encoding and fit statistics.

use crate::dataset::{Dataset, Record};
use crate::error::PipelineError;
use crate::metric::CompressionMetric;
use crate::targets::{TargetLimits, TargetReport};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use tomp_dmp3::{DecodeOptions, Demo, Dmp};
use tomp_planner::{OutputBasis, RobotDescription, TrainedModel};
mod compression;

use compression::compress_in;
pub use compression::{CompressionReport, OutputCompression, fit_output_basis};

use tomp_sgpr::{
    Hyperparameters, InducingSelection, OptimizeSettings, Samples, SparseGp, SparseSettings,
    optimize_hyperparameters,
};

/// How the GP hyperparameters are chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum HyperparameterChoice {
    /// Use these (standardised space: length scales in units of each input's standard deviation,
    /// variances in units of each output's variance; `2 dof + 1` length scales).
    Fixed(Hyperparameters),
    /// Maximise Titsias' bound (sgpr's sparse objective) on a random subset, starting from
    /// `init`.
    Optimize {
        /// Starting point (standardised space).
        init: Hyperparameters,
        /// Size of the random training subset used for the optimisation (> 0).
        subset: usize,
        /// Random inducing points of the sparse objective (> 0, <= subset).
        num_inducing: usize,
        /// L-BFGS iterations (> 0).
        iterations: u64,
        /// Seed of the subset and inducing points.
        seed: u64,
    },
}

/// Settings of [`train`]. Plain data; check with [`TrainSettings::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainSettings {
    /// DMP³ codec settings (encoding and, later, decoding). Default: dmp3's default (M = 30,
    /// p = 11, linear phase, decoder fit with exact end state).
    pub dmp: tomp_dmp3::Settings,
    /// Inducing points m (the fit uses `min(m, n)`). Default 8500 (the paper's).
    pub num_inducing: usize,
    /// Seed of the random inducing-point selection. Default 0.
    pub seed: u64,
    /// Hyperparameters. Default: optimise on 2000 random records, 300 inducing points,
    /// 50 iterations, from length scale 1.5, s_f^2 = 1, s_n^2 = 1e-3 (standardised space).
    pub hyper: HyperparameterChoice,
    /// Keep the GP's variance factors (m (m + 1) doubles: 578 MB at m = 8500), needed for
    /// [`tomp_planner::NoveltyMode::Variance`]. Default `false`.
    pub keep_variance: bool,
    /// Control period of the planner output (s, > 0). Default 0.004.
    pub dt: f64,
    /// Jitter of K_mm relative to s_f^2. Default 1e-6.
    pub jitter: f64,
    /// Compression of the weight outputs. Default [`OutputCompression::default`] (principal
    /// components to an RMS reconstruction error of 3e-3 weight standard deviations).
    pub compression: OutputCompression,
    /// Whether the encoded targets are brought within the robot's limits before the final GP
    /// fit. Default [`TargetLimits::Off`].
    #[serde(default)]
    pub targets: TargetLimits,
    /// What the principal components of the weight compression are measured in. Default
    /// [`CompressionMetric::Weights`].
    #[serde(default)]
    pub compression_metric: CompressionMetric,
    /// Tolerance of the inputs' training ranges. Default [`InputTolerance::default`].
    #[serde(default)]
    pub input_tolerance: InputTolerance,
}

/// How far a query's input may lie outside its training range and still be planned by the
/// model, and below which spread an input counts as constant. An input whose training range is
/// at most its tolerance wide (a joint the cell's geometry holds still, a payload that is always
/// the same) is left out of the GP's input ([`tomp_sgpr::Samples::with_fixed_inputs`]): the
/// prediction cannot depend on its rounding noise, and a measured value within the tolerance of
/// the training value is planned like the training value. Stored in the model file
/// ([`TrainedModel::input_tolerance`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputTolerance {
    /// Joint positions (rad, > 0). Default 1e-3: ten times an encoder's noise and quantisation
    /// (1e-6 to 1e-4 rad), far below any motion a model learns.
    pub joint: f64,
    /// Payload mass (kg, > 0). Default 0.01.
    pub payload: f64,
}

impl Default for InputTolerance {
    fn default() -> Self {
        Self {
            joint: 1e-3,
            payload: 0.01,
        }
    }
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            dmp: tomp_dmp3::Settings::default(),
            num_inducing: 8500,
            seed: 0,
            hyper: HyperparameterChoice::Optimize {
                init: Hyperparameters::isotropic(1, 1.5, 1.0, 1e-3),
                subset: 2000,
                // As many as the subset: Titsias' bound is then exact on the subset. With 300 the
                // bound explained the residual as noise (0.036 against 0.0087 of the standardised
                // output variance on the 4.1 data) and the final model over-smoothed.
                num_inducing: 2000,
                iterations: 50,
                seed: 0,
            },
            keep_variance: false,
            dt: 0.004,
            jitter: 1e-6,
            compression: OutputCompression::default(),
            targets: TargetLimits::default(),
            compression_metric: CompressionMetric::default(),
            input_tolerance: InputTolerance::default(),
        }
    }
}

impl TrainSettings {
    /// Rejects nonsense before any work starts. An `init` with a single length scale is
    /// broadcast to every input.
    pub fn validate(&self) -> Result<(), PipelineError> {
        self.dmp.validate()?;
        let bad = |name, reason: &str| {
            Err(PipelineError::Setting {
                name,
                reason: reason.into(),
            })
        };
        if self.num_inducing == 0 {
            return bad("num_inducing", "must be > 0");
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", "must be finite and > 0");
        }
        if !(self.jitter.is_finite() && self.jitter > 0.0) {
            return bad("jitter", "must be finite and > 0");
        }
        if let OutputCompression::Pca {
            tolerance,
            max_components,
        } = self.compression
        {
            if !(tolerance.is_finite() && tolerance >= 0.0) {
                return bad("compression.tolerance", "must be finite and >= 0");
            }
            if max_components == Some(0) {
                return bad("compression.max_components", "must be > 0 when given");
            }
        }
        let tol = self.input_tolerance;
        if !(tol.joint.is_finite() && tol.joint > 0.0) {
            return bad("input_tolerance.joint", "must be finite and > 0 (rad)");
        }
        if !(tol.payload.is_finite() && tol.payload > 0.0) {
            return bad("input_tolerance.payload", "must be finite and > 0 (kg)");
        }
        if let TargetLimits::Correct { goal, passes } = self.targets
            && !(goal.is_finite() && goal > 0.0 && passes > 0)
        {
            return bad("targets", "goal must be finite and > 0, passes > 0");
        }
        match &self.hyper {
            HyperparameterChoice::Fixed(h) => h.validate()?,
            HyperparameterChoice::Optimize {
                init,
                subset,
                num_inducing,
                iterations,
                ..
            } => {
                init.validate()?;
                if *subset == 0 || *num_inducing == 0 || *iterations == 0 {
                    return bad("hyper", "subset, num_inducing and iterations must be > 0");
                }
                if num_inducing > subset {
                    return bad("hyper.num_inducing", "must be <= subset");
                }
            }
        }
        Ok(())
    }
}

/// Percentiles of a sample: (median, 95th percentile, max).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

impl Spread {
    /// Of the values (NaN-free); all zero if empty.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
        Self {
            median: at(0.5),
            p95: at(0.95),
            max: v[v.len() - 1],
        }
    }
}

/// What [`train`] measured. Errors are per record maxima over joints and samples, then spread
/// over records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Training samples n (solved records encoded).
    pub n: usize,
    /// Inducing points m.
    pub m: usize,
    /// Records skipped because the solver did not solve them.
    pub failed_records_skipped: usize,
    /// Max |q_decoded - q_truth| per record (rad).
    pub position_error: Spread,
    /// Max |qd_decoded - qd_truth| per record (rad/s).
    pub velocity_error: Spread,
    /// Max |qdd_decoded - qdd_truth| per record (rad/s²).
    pub acceleration_error: Spread,
    /// Max |qdd error| / max |qdd truth| per record (dimensionless).
    pub relative_acceleration_error: Spread,
    /// Max |q(T) - q_goal| of the encoded primitive per record (rad).
    pub end_position_error: Spread,
    /// Max |qd(T)| of the encoded primitive per record (rad/s).
    pub end_velocity: Spread,
    /// Max |w| per record (weight units, see dmp3).
    pub weight_magnitude: Spread,
    /// Largest |w| over all records.
    pub max_abs_weight: f64,
    /// Seconds spent encoding (wall).
    pub encode_seconds: f64,
    /// Seconds spent choosing hyperparameters (wall; 0 when fixed).
    pub hyper_seconds: f64,
    /// Seconds spent in the GP fit (wall; both fits with [`TargetLimits::Correct`]).
    pub fit_seconds: f64,
    /// Inputs left out of the GP as constants of the model (indices into (q_start, q_goal,
    /// payload); see [`InputTolerance`]).
    #[serde(default)]
    pub fixed_inputs: Vec<usize>,
    /// Hyperparameters used (standardised space).
    pub hyperparameters: Hyperparameters,
    /// Value of the hyperparameter objective at the end (Titsias bound), if optimised.
    pub hyper_objective: Option<f64>,
    /// How the hyperparameter optimisation ended (sgpr's status and iterations), if optimised.
    pub hyper_status: Option<String>,
    /// GP jitter actually used.
    pub jitter_used: f64,
    /// The weight compression and its reconstruction error on the training weights (`None`
    /// with [`OutputCompression::None`]).
    pub compression: Option<CompressionReport>,
    /// Seconds spent computing the compression (wall; 0 without; the last fit's with
    /// [`TargetLimits::Correct`]).
    pub compression_seconds: f64,
    /// What the target correction did (`None` with [`TargetLimits::Off`]).
    #[serde(default)]
    pub targets: Option<TargetReport>,
}

struct Encoded {
    x: Vec<f64>,
    y: Vec<f64>,
    duration: f64,
    pos: f64,
    vel: f64,
    acc: f64,
    rel_acc: f64,
    end_pos: f64,
    end_vel: f64,
    wmax: f64,
}

fn encode_record(dmp: &Dmp, r: &Record, d: usize, dt: f64) -> Result<Encoded, tomp_dmp3::Error> {
    let k = r.q.len() / d;
    let mut times = DecodeOptions {
        dt,
        tau: 1.0,
        tail: 0.0,
    }
    .sample_times(r.duration);
    if times.len() != k {
        // Fall back to k dt with the last sample at T_f.
        times = (0..k).map(|i| i as f64 * dt).collect();
        if let Some(l) = times.last_mut() {
            *l = r.duration;
        }
    }
    let demo = Demo {
        dof: d,
        times: times.clone(),
        q: r.q.clone(),
        qd: Some(r.qd.clone()),
        qdd: Some(r.qdd.clone()),
        jerk: None,
    };
    let mut prim = dmp.encode(&demo)?;
    // Start and goal are the query's exactly.
    prim.y_init.copy_from_slice(&r.x[..d]);
    prim.goal.copy_from_slice(&r.x[d..2 * d]);
    let end = dmp.end_state(&prim)?;
    let out = dmp.decode(
        &prim,
        &DecodeOptions {
            dt,
            tau: 1.0,
            tail: 0.0,
        },
    )?;
    let (mut pos, mut vel, mut acc, mut peak): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    // Compare at the demo's samples (decoded sample times equal `times` when the dataset uses
    // the same sampling; otherwise compare the common prefix).
    let n = out.len().min(k);
    for i in 0..n * d {
        pos = pos.max((out.q[i] - r.q[i]).abs());
        vel = vel.max((out.qd[i] - r.qd[i]).abs());
        acc = acc.max((out.qdd[i] - r.qdd[i]).abs());
        peak = peak.max(r.qdd[i].abs());
    }
    let y = prim.output_vector();
    Ok(Encoded {
        x: r.x.clone(),
        wmax: prim.weights.max_abs(),
        y,
        duration: r.duration,
        pos,
        vel,
        acc,
        rel_acc: if peak > 0.0 { acc / peak } else { 0.0 },
        end_pos: end.max_position_error(),
        end_vel: end.max_velocity(),
    })
}

fn check_record(r: &Record, d: usize) -> Result<(), PipelineError> {
    let k = r.q.len() / d.max(1);
    let ok = r.x.len() == 2 * d + 1
        && k >= 3
        && r.q.len() == k * d
        && r.qd.len() == k * d
        && r.qdd.len() == k * d
        && r.duration.is_finite()
        && r.duration > 0.0
        && r.x.iter().all(|v| v.is_finite());
    if ok {
        Ok(())
    } else {
        Err(PipelineError::Training(format!(
            "record {}: inconsistent lengths, fewer than 3 samples, or a bad duration/query",
            r.index
        )))
    }
}

fn broadcast(h: &Hyperparameters, d: usize) -> Result<Hyperparameters, PipelineError> {
    match h.kernel.length_scales.len() {
        n if n == d => Ok(h.clone()),
        1 => Ok(Hyperparameters::isotropic(
            d,
            h.kernel.length_scales[0],
            h.kernel.signal_variance,
            h.noise_variance,
        )),
        n => Err(PipelineError::Setting {
            name: "hyper",
            reason: format!("{n} length scales for {d} inputs (give 1 or {d})"),
        }),
    }
}

/// The GP of a model and its output compression, with the time they took.
struct Fit {
    gp: SparseGp,
    basis: Option<OutputBasis>,
    compression: Option<CompressionReport>,
    compression_seconds: f64,
    seconds: f64,
}

/// The GP's training inputs: `n x din` row-major, and the inputs left out as constants.
#[derive(Clone, Copy)]
struct GpInputs<'a> {
    xs: &'a [f64],
    din: usize,
    fixed: &'a [bool],
}

/// The weight compression (the GP learns (scores, T_f) instead of (weights, T_f)) and the GP
/// fit of the `n x dout` row-major targets `ys` (weights, then T_f) at the inputs `xs`.
fn fit_outputs(
    inputs: &GpInputs<'_>,
    ys: &[f64],
    dout: usize,
    hyper: &Hyperparameters,
    settings: &TrainSettings,
    progress: &dyn crate::Progress,
) -> Result<Fit, PipelineError> {
    let GpInputs { xs, din, fixed } = *inputs;
    let n = ys.len() / dout;
    let t_c = Instant::now();
    let (basis, compression, gp_ys) = match settings.compression {
        OutputCompression::None => (None, None, None),
        OutputCompression::Pca {
            tolerance,
            max_components,
        } => {
            let nw = dout - 1;
            let mut w = Vec::with_capacity(n * nw);
            for y in ys.chunks_exact(dout) {
                w.extend_from_slice(&y[..nw]);
            }
            let h = match settings.compression_metric {
                CompressionMetric::Weights => None,
                CompressionMetric::Acceleration => {
                    let mut t: Vec<f64> = ys.chunks_exact(dout).map(|y| y[nw]).collect();
                    t.sort_by(f64::total_cmp);
                    // A quarter of the control period: the response between the samples too.
                    let dt = settings.dt / 4.0;
                    Some(crate::metric::acceleration_gram(
                        settings.dmp,
                        t[t.len() / 2],
                        dt,
                    )?)
                }
            };
            let (basis, scores, rep) = compress_in(&w, nw, tolerance, max_components, h.as_ref())?;
            let k = basis.components;
            let mut out = Vec::with_capacity(n * (k + 1));
            for (i, y) in ys.chunks_exact(dout).enumerate() {
                out.extend_from_slice(&scores[i * k..(i + 1) * k]);
                out.push(y[nw]);
            }
            (Some(basis), Some(rep), Some((out, k + 1)))
        }
    };
    let compression_seconds = if compression.is_some() {
        t_c.elapsed().as_secs_f64()
    } else {
        0.0
    };
    let gp_samples = match &gp_ys {
        Some((y, p)) => Samples::new(xs, din, y, *p)?,
        None => Samples::new(xs, din, ys, dout)?,
    }
    .with_fixed_inputs(fixed)?;
    let m = settings.num_inducing.min(n);
    let t2 = Instant::now();
    progress.start("GP fit", 1);
    // sgpr raises the jitter of K_mm itself when that factorisation fails; B = I + L^-1 S L^-T /
    // s_n^2 can still lose definiteness in rounding when K_mm is nearly singular (near-duplicate
    // inducing inputs, as the tilted poses of scenario 4.2 give) and the noise is small, so the
    // whole fit is retried with a 100x larger jitter, up to 1e-2 (the report says which was used).
    let mut jitter = settings.jitter;
    let gp = loop {
        let fit = SparseGp::fit(
            &gp_samples,
            hyper,
            &SparseSettings {
                num_inducing: m,
                inducing: InducingSelection::Random {
                    seed: settings.seed,
                },
                jitter,
                max_jitter: jitter.max(1e-2),
                keep_variance: settings.keep_variance,
                ..SparseSettings::default()
            },
        );
        match fit {
            Err(tomp_sgpr::SgprError::NotPositiveDefinite { .. }) if jitter * 100.0 <= 1e-2 => {
                jitter *= 100.0;
            }
            other => break other?,
        }
    };
    progress.advance(1);
    progress.finish();
    Ok(Fit {
        gp,
        basis,
        compression,
        compression_seconds,
        seconds: t2.elapsed().as_secs_f64(),
    })
}

/// DMP³-encodes the solved records in parallel, telling `progress` one unit per record.
fn encode_all(
    dmp: &Dmp,
    solved: &[&Record],
    d: usize,
    dt: f64,
    progress: &dyn crate::Progress,
) -> Result<Vec<Encoded>, PipelineError> {
    progress.start("encode", solved.len());
    let encoded: Vec<Encoded> = solved
        .par_iter()
        .map(|r| {
            let e = encode_record(dmp, r, d, dt).map_err(|source| PipelineError::Encode {
                index: r.index,
                source,
            });
            progress.advance(1);
            e
        })
        .collect::<Result<_, _>>()?;
    progress.finish();
    Ok(encoded)
}

/// The training ranges of the inputs, their tolerances, and the inputs left out as constants.
struct InputRanges {
    input_min: Vec<f64>,
    input_max: Vec<f64>,
    input_tolerance: Vec<f64>,
    fixed: Vec<bool>,
}

/// [`InputRanges`] of the `din`-wide input rows `xs` of a `d`-joint robot.
fn input_ranges(xs: &[f64], din: usize, d: usize, tol: InputTolerance) -> InputRanges {
    let mut input_min = vec![f64::INFINITY; din];
    let mut input_max = vec![f64::NEG_INFINITY; din];
    for x in xs.chunks_exact(din) {
        for k in 0..din {
            input_min[k] = input_min[k].min(x[k]);
            input_max[k] = input_max[k].max(x[k]);
        }
    }
    let input_tolerance: Vec<f64> = (0..din)
        .map(|k| if k < 2 * d { tol.joint } else { tol.payload })
        .collect();
    let fixed = tomp_planner::fixed_inputs(&input_min, &input_max, &input_tolerance);
    InputRanges {
        input_min,
        input_max,
        input_tolerance,
        fixed,
    }
}

/// The GP hyperparameters `settings.hyper` asks for, with the optimiser's final objective and
/// status when they were optimised.
fn choose_hyperparameters(
    settings: &TrainSettings,
    samples: &Samples,
    din: usize,
    n: usize,
) -> Result<(Hyperparameters, Option<f64>, Option<String>), PipelineError> {
    let chosen = match &settings.hyper {
        HyperparameterChoice::Fixed(h) => (broadcast(h, din)?, None, None),
        HyperparameterChoice::Optimize {
            init,
            subset,
            num_inducing,
            iterations,
            seed,
        } => {
            let init = broadcast(init, din)?;
            let sub = (*subset).min(n);
            let os = OptimizeSettings {
                num_inducing: (*num_inducing).min(sub),
                subset: Some(sub),
                seed: *seed,
                max_iters: *iterations,
                jitter: settings.jitter,
                ..OptimizeSettings::default()
            };
            let rep = optimize_hyperparameters(samples, &init, &os)?;
            let status = format!(
                "{:?} after {} iterations ({} evaluations), objective {} -> {}",
                rep.status, rep.iterations, rep.evaluations, rep.initial_value, rep.value
            );
            (rep.hyperparameters, Some(rep.value), Some(status))
        }
    };
    Ok(chosen)
}

/// Trains a planner model on the solved records of `dataset` for `robot`.
///
/// Every solved record is DMP³-encoded in parallel (rayon) from its q, qd, qdd and duration,
/// with start and goal set to the query's; the sparse GP maps x = (q_start, q_goal, mass) to
/// y = (weights, T_f). Failed solves are skipped (counted in the report).
pub fn train(
    dataset: &Dataset,
    robot: RobotDescription,
    scenario: &str,
    settings: &TrainSettings,
) -> Result<(TrainedModel, TrainReport), PipelineError> {
    train_with_progress(dataset, robot, scenario, settings, &crate::Silent)
}

/// [`train`], telling `progress` its stages: `encode` (one unit per record), `hyperparameters`
/// and `GP fit` (one unit each).
pub fn train_with_progress(
    dataset: &Dataset,
    robot: RobotDescription,
    scenario: &str,
    settings: &TrainSettings,
    progress: &dyn crate::Progress,
) -> Result<(TrainedModel, TrainReport), PipelineError> {
    settings.validate()?;
    let model = robot.build()?;
    let d = model.nv;
    if dataset.meta.dof != d {
        return Err(PipelineError::Training(format!(
            "dataset has {} joints, robot {} has {d}",
            dataset.meta.dof, model.name
        )));
    }
    let solved: Vec<&Record> = dataset.solved().collect();
    let failed = dataset.records.len() - solved.len();
    if solved.is_empty() {
        return Err(PipelineError::Training("no solved records".into()));
    }
    for r in &solved {
        check_record(r, d)?;
    }
    let dmp = Dmp::new(settings.dmp)?;
    let dt = dataset.meta.dt;
    let t0 = Instant::now();
    let encoded = encode_all(&dmp, &solved, d, dt, progress)?;
    let encode_seconds = t0.elapsed().as_secs_f64();
    let n = encoded.len();
    let (din, dout) = (2 * d + 1, d * settings.dmp.n_basis + 1);
    let mut xs = Vec::with_capacity(n * din);
    let mut ys = Vec::with_capacity(n * dout);
    for e in &encoded {
        xs.extend_from_slice(&e.x);
        ys.extend_from_slice(&e.y);
    }
    let InputRanges {
        input_min,
        input_max,
        input_tolerance,
        fixed,
    } = input_ranges(&xs, din, d, settings.input_tolerance);
    if fixed.iter().all(|&f| f) {
        return Err(PipelineError::Training(
            "every input (start, goal, payload) is constant over the dataset: nothing to learn"
                .into(),
        ));
    }
    let samples = Samples::new(&xs, din, &ys, dout)?.with_fixed_inputs(&fixed)?;

    let t1 = Instant::now();
    progress.start("hyperparameters", 1);
    let (hyper, hyper_objective, hyper_status) =
        choose_hyperparameters(settings, &samples, din, n)?;
    let hyper_seconds = if hyper_objective.is_some() {
        t1.elapsed().as_secs_f64()
    } else {
        0.0
    };

    progress.advance(1);
    progress.finish();

    let durations: Vec<f64> = encoded.iter().map(|e| e.duration).collect();
    let dmin = durations.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let dmax = durations.iter().fold(0.0f64, |a, &b| a.max(b));
    let assemble = |gp: SparseGp, output_basis: Option<OutputBasis>| TrainedModel {
        robot_name: model.name.clone(),
        scenario: scenario.to_string(),
        dof: d,
        dmp: settings.dmp,
        payload_range: (input_min[2 * d], input_max[2 * d]),
        duration_range: (dmin, dmax),
        input_min: input_min.clone(),
        input_max: input_max.clone(),
        input_tolerance: input_tolerance.clone(),
        torque_scale: dataset.meta.torque_scale,
        dt: settings.dt,
        training_queries: n,
        gp,
        output_basis,
        robot: robot.clone(),
    };

    // The GP on the encoded targets; with `targets`, those targets are brought within the
    // limits by the planner this first model makes (its corrections need no prediction) and
    // the GP is fitted again on them, with the same hyperparameters.
    let gp_in = GpInputs {
        xs: &xs,
        din,
        fixed: &fixed,
    };
    let mut fit = fit_outputs(&gp_in, &ys, dout, &hyper, settings, progress)?;
    let mut fit_seconds = fit.seconds;
    let targets = match settings.targets {
        TargetLimits::Off => None,
        TargetLimits::Correct { goal, passes } => {
            let planner = tomp_planner::Planner::from_trained(assemble(fit.gp, fit.basis))?;
            let rep =
                crate::targets::correct_targets(&planner, &xs, &mut ys, goal, passes, progress)?;
            fit = fit_outputs(&gp_in, &ys, dout, &hyper, settings, progress)?;
            fit_seconds += fit.seconds;
            Some(rep)
        }
    };
    let col = |f: fn(&Encoded) -> f64| -> Vec<f64> { encoded.iter().map(f).collect() };
    let weights = col(|e| e.wmax);
    let report = TrainReport {
        n,
        m: fit.gp.num_inducing(),
        failed_records_skipped: failed,
        position_error: Spread::of(&col(|e| e.pos)),
        velocity_error: Spread::of(&col(|e| e.vel)),
        acceleration_error: Spread::of(&col(|e| e.acc)),
        relative_acceleration_error: Spread::of(&col(|e| e.rel_acc)),
        end_position_error: Spread::of(&col(|e| e.end_pos)),
        end_velocity: Spread::of(&col(|e| e.end_vel)),
        max_abs_weight: weights.iter().fold(0.0f64, |a, &b| a.max(b)),
        weight_magnitude: Spread::of(&weights),
        encode_seconds,
        hyper_seconds,
        fit_seconds,
        fixed_inputs: (0..din).filter(|&k| fixed[k]).collect(),
        hyperparameters: fit.gp.hyperparameters().clone(),
        hyper_objective,
        hyper_status,
        jitter_used: fit.gp.jitter_used(),
        compression: fit.compression,
        compression_seconds: fit.compression_seconds,
        targets,
    };
    Ok((assemble(fit.gp, fit.basis), report))
}
