//! Active learning against full enumeration (the paper's Fig. 2).
//!
//! For every method (mutual information, entropy, random) and every sample count `s` per box,
//! the pool selection picks `A_1`, `A_2`; the model is trained on the records `A_1 x A_2 x
//! payloads` of the full-enumeration dataset (no new solves: the subset's queries are part of
//! it) and evaluated on the cached test set. Each finished model is written to the output at
//! once, so a rerun resumes.
//!
//! "Within 5 %": a model's performance is the duration sub-optimality of its shipped plans
//! (prolonged until within the torque margin, so torque is folded in), mean and max over the
//! test queries. A sample count is within 5 % of full enumeration when both are at most 1.05
//! times full enumeration's; the reported count is the smallest from which every larger count
//! of the sweep stays within.

use crate::dataset::Dataset;
use crate::error::{Context, PipelineError, Result, bail};
use crate::eval::{Row, perturb_starts, plan_references, references, row_of, test_queries};
use crate::progress::Progress;
use crate::scenario::Loaded;
use crate::{
    HyperparameterChoice, OutputCompression, TrainReport, TrainSettings, open_with_robot, train,
};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;
use tomp_active::Method;
use tomp_planner::Planner;
use tomp_sgpr::Hyperparameters;

/// What a sweep trains and evaluates.
#[derive(Clone, Debug)]
pub struct SweepConfig {
    /// Full-enumeration dataset folder (`tomp generate` with subset `all`).
    pub dataset: PathBuf,
    /// Reference cache of the test queries (as for the evaluation).
    pub reference: PathBuf,
    /// Number of test queries.
    pub test_queries: usize,
    /// Seed of the test queries.
    pub seed: u64,
    /// Measurement noise on the test queries' start joints (rad), as the evaluation's
    /// [`crate::eval::EvalOptions::start_noise`]: the same seed and noise give the evaluation's
    /// queries, so both share one reference cache.
    pub start_noise: f64,
    /// Output JSON, written after every model and resumed when it exists.
    pub out: PathBuf,
    /// Sample counts per box.
    pub counts: Vec<usize>,
    /// Methods: `mi`, `entropy`, `random`.
    pub methods: Vec<String>,
    /// Inducing points (capped at the number of training queries).
    pub inducing: usize,
    /// A model already trained on the full dataset with the same settings (skips that training).
    pub full_model: Option<PathBuf>,
    /// Use the hyperparameters of this training report for every model instead of fitting
    /// them per model.
    pub hyper_from: Option<PathBuf>,
    /// Random records of the per-model hyperparameter fit (without `hyper_from`).
    pub hyper_subset: usize,
    /// Inducing points of the per-model hyperparameter fit.
    pub hyper_inducing: usize,
    /// DMP³ basis functions per joint (None: tomp-dmp3's default); use the full model's.
    pub basis: Option<usize>,
    /// At most this many principal components of the weights (None: the tolerance decides);
    /// use the full model's.
    pub components: Option<usize>,
    /// Whether each model's targets are corrected before its GP fit; use the full model's.
    pub targets: crate::TargetLimits,
    /// What each model's weight compression is measured in; use the full model's.
    pub compression_metric: crate::CompressionMetric,
}

/// One trained and evaluated model of the sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Entry {
    /// `mi`, `entropy`, `random` or `full`.
    pub method: String,
    /// Samples per box.
    pub samples: usize,
    /// Training queries.
    pub n: usize,
    /// Raw prediction row.
    pub raw: Row,
    /// Shipped plan row.
    pub prolong: Row,
    /// Planner refusals.
    pub refused: usize,
    /// Training time (s).
    pub train_seconds: f64,
}

/// The sweep output (also the `active_learning` block of `tomp eval`).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Sweep {
    /// Scenario name.
    pub scenario: String,
    /// Test queries.
    pub test_queries: usize,
    /// Definition of "within 5 %".
    pub criterion: String,
    /// Smallest MI sample count within 5 % of full enumeration (None: none).
    pub mi_samples_within_5pct: Option<usize>,
    /// Same for entropy.
    pub entropy_samples_within_5pct: Option<usize>,
    /// Same for random selection.
    pub random_samples_within_5pct: Option<usize>,
    /// Every model.
    pub entries: Vec<Entry>,
}

fn method_of(s: &str) -> Result<Method> {
    Ok(match s {
        "mi" => Method::Mi,
        "entropy" => Method::Entropy,
        "random" => Method::Random,
        other => bail!("method {other:?}: expected mi, entropy or random"),
    })
}

fn settings_for(n: usize, a: &SweepConfig, fixed: Option<&Hyperparameters>) -> TrainSettings {
    let mut s = TrainSettings {
        num_inducing: a.inducing.min(n),
        targets: a.targets,
        compression_metric: a.compression_metric,
        ..TrainSettings::default()
    };
    if let Some(m) = a.basis {
        s.dmp.n_basis = m;
    }
    if let (Some(k), OutputCompression::Pca { max_components, .. }) =
        (a.components, &mut s.compression)
    {
        *max_components = Some(k);
    }
    if let Some(h) = fixed {
        s.hyper = HyperparameterChoice::Fixed(h.clone());
    } else if let HyperparameterChoice::Optimize {
        subset,
        num_inducing,
        ..
    } = &mut s.hyper
    {
        *subset = a.hyper_subset.min(n);
        *num_inducing = a.hyper_inducing.min(*subset);
    }
    s
}

/// The smallest count from which every larger count of `method` stays within 5 % of `full`.
pub fn within_5pct(entries: &[Entry], method: &str, full: &Entry) -> Option<usize> {
    let mut e: Vec<&Entry> = entries.iter().filter(|e| e.method == method).collect();
    e.sort_by_key(|e| e.samples);
    let ok = |e: &Entry| {
        e.prolong.subopt_pct.mean <= 1.05 * full.prolong.subopt_pct.mean
            && e.prolong.subopt_pct.max <= 1.05 * full.prolong.subopt_pct.max
    };
    let mut best = None;
    for x in e.iter().rev() {
        if ok(x) {
            best = Some(x.samples);
        } else {
            break;
        }
    }
    best
}

/// The hyperparameters of the training report at `path`, if one is given.
fn hyperparameters_from(path: Option<&std::path::Path>) -> Result<Option<Hyperparameters>> {
    let fixed: Option<Hyperparameters> = match path {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let r: TrainReport = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a training report", p.display()))?;
            Some(r.hyperparameters)
        }
        None => None,
    };
    Ok(fixed)
}

/// The records of the pool pairs that `method` selects (`count` points per region) from the
/// full enumeration `ds` of the two regions' pools (`sizes` points each), as a dataset.
fn subset_dataset(
    l: &Loaded,
    ds: &Dataset,
    method: &str,
    count: usize,
    sizes: &[usize],
) -> Result<Dataset> {
    let d = l.model.nv;
    let np = l.scenario.payloads.masses_kg.len();
    let chosen = tomp_active::select_pools(
        &l.pools,
        method_of(method)?,
        count,
        l.pipeline.generate.seed,
    )?;
    let (a1, a2) = (&chosen.regions[0].indices, &chosen.regions[1].indices);
    let mut records = Vec::with_capacity(a1.len() * a2.len() * np);
    for &i in a1 {
        for &j in a2 {
            for p in 0..np {
                let idx = (i * sizes[1] + j) * np + p;
                let r = ds
                    .records
                    .binary_search_by_key(&idx, |r| r.index)
                    .map(|k| &ds.records[k])
                    .map_err(|_| {
                        PipelineError::Invalid(format!("query {idx} missing from the dataset"))
                    })?;
                // The dataset's enumeration order must be the pools' order.
                if r.x[..d] != l.pools.regions[0].q[i] || r.x[d..2 * d] != l.pools.regions[1].q[j] {
                    bail!("query {idx} is not pool pair ({i}, {j}); regenerate the pools");
                }
                records.push(r.clone());
            }
        }
    }
    let sub = Dataset {
        meta: ds.meta.clone(),
        records,
    };
    Ok(sub)
}

/// Runs (or resumes) the sweep of `a` on the scenario `l`; every finished model is saved to
/// `a.out` at once.
pub fn sweep(l: &Loaded, a: &SweepConfig, progress: &dyn Progress) -> Result<Sweep> {
    let (ds, robot) = open_with_robot(&a.dataset)?;
    if ds.meta.generator.get("subset").and_then(|v| v.as_str()) != Some("all") {
        bail!(
            "{}: the sweep needs the full enumeration (subset all)",
            a.dataset.display()
        );
    }
    let d = l.model.nv;
    let sizes: Vec<usize> = l.pools.regions.iter().map(|r| r.q.len()).collect();
    let np = l.scenario.payloads.masses_kg.len();
    if sizes.len() != 2 || ds.meta.total_queries != sizes[0] * sizes[1] * np {
        bail!(
            "{}: {} queries, expected {} x {} x {np} for two regions",
            a.dataset.display(),
            ds.meta.total_queries,
            sizes.first().unwrap_or(&0),
            sizes.get(1).unwrap_or(&0)
        );
    }
    let fixed = hyperparameters_from(a.hyper_from.as_deref())?;
    let exact = test_queries(l, a.test_queries, a.seed)?;
    let (lower, upper) = (&l.model.lower[..d], &l.model.upper[..d]);
    let queries = perturb_starts(&exact, lower, upper, a.start_noise, a.seed);
    let refs = references(l, &queries, a.seed, Some(&a.reference), progress)?;

    let mut sweep: Sweep = if a.out.exists() {
        let text = std::fs::read_to_string(&a.out)
            .with_context(|| format!("reading {}", a.out.display()))?;
        serde_json::from_str(&text)
            .with_context(|| format!("{}: not a sweep written by tomp sweep", a.out.display()))?
    } else {
        Sweep::default()
    };
    sweep.scenario = l.scenario.name.clone();
    sweep.test_queries = a.test_queries;
    sweep.criterion = "shipped-plan duration sub-optimality: mean and max each <= 1.05 x full \
                       enumeration's, for this and every larger sample count"
        .into();
    let save = |s: &Sweep| -> Result<()> {
        let tmp = a.out.with_extension("tmp");
        let text = serde_json::to_string_pretty(s).context("sweep to JSON")?;
        std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &a.out).with_context(|| format!("writing {}", a.out.display()))?;
        Ok(())
    };

    let mut jobs: Vec<(String, usize)> = vec![("full".into(), sizes[0])];
    for m in &a.methods {
        method_of(m)?;
        for &c in &a.counts {
            if c < sizes[0].min(sizes[1]) {
                jobs.push((m.clone(), c));
            }
        }
    }
    progress.start("sweep models", jobs.len());
    let margin = tomp_planner::PlanSettings::default().torque_margin;
    for (method, count) in jobs {
        progress.advance(1);
        if sweep
            .entries
            .iter()
            .any(|e| e.method == method && e.samples == count)
        {
            continue;
        }
        let t = Instant::now();
        let (planner, n) = if method == "full" {
            match &a.full_model {
                Some(p) => (
                    Planner::load(p).with_context(|| format!("loading {}", p.display()))?,
                    ds.solved().count(),
                ),
                None => {
                    let (m, _) = train(
                        &ds,
                        robot.clone(),
                        &ds.meta.scenario,
                        &settings_for(ds.solved().count(), a, fixed.as_ref()),
                    )?;
                    (Planner::from_trained(m)?, ds.solved().count())
                }
            }
        } else {
            let sub = subset_dataset(l, &ds, &method, count, &sizes)?;
            let n = sub.solved().count();
            let (m, _) = train(
                &sub,
                robot.clone(),
                &ds.meta.scenario,
                &settings_for(n, a, fixed.as_ref()),
            )?;
            (Planner::from_trained(m)?, n)
        };
        let train_seconds = t.elapsed().as_secs_f64();
        let results = plan_references(&planner, &refs)?;
        let refused = results.iter().filter(|r| r.error.is_some()).count();
        sweep.entries.push(Entry {
            method: method.clone(),
            samples: count,
            n,
            raw: row_of("raw", &results, margin, &|r| r.raw_duration, &|r| {
                r.raw_peak_utilization
            }),
            prolong: row_of("prolong", &results, margin, &|r| r.plan_duration, &|r| {
                r.plan_peak_utilization
            }),
            refused,
            train_seconds,
        });
        save(&sweep)?;
    }
    progress.finish();
    let full = sweep
        .entries
        .iter()
        .find(|e| e.method == "full")
        .cloned()
        .ok_or_else(|| PipelineError::Invalid("no full-enumeration entry".into()))?;
    sweep.mi_samples_within_5pct = within_5pct(&sweep.entries, "mi", &full);
    sweep.entropy_samples_within_5pct = within_5pct(&sweep.entries, "entropy", &full);
    sweep.random_samples_within_5pct = within_5pct(&sweep.entries, "random", &full);
    save(&sweep)?;
    Ok(sweep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::MeanMax;

    fn entry(method: &str, samples: usize, mean: f64, max: f64) -> Entry {
        let row = Row {
            variant: "prolong".into(),
            time_subopt_ms: MeanMax::default(),
            subopt_pct: MeanMax { mean, max },
            torque_violation_pct: MeanMax::default(),
            within_margin_pct: 100.0,
            count: 10,
        };
        Entry {
            method: method.into(),
            samples,
            n: samples * samples,
            raw: row.clone(),
            prolong: row,
            refused: 0,
            train_seconds: 0.0,
        }
    }

    #[test]
    fn within_criterion_needs_every_larger_count() {
        let full = entry("full", 64, 1.0, 5.0);
        let e = vec![
            entry("mi", 8, 3.0, 9.0),
            entry("mi", 12, 1.04, 5.1), // within, but 16 is not: does not count
            entry("mi", 16, 1.2, 5.0),
            entry("mi", 20, 1.05, 5.2),
            entry("mi", 24, 0.9, 4.0),
            entry("entropy", 20, 1.0, 5.3), // max 6 % over
            entry("entropy", 24, 1.0, 5.0),
        ];
        assert_eq!(within_5pct(&e, "mi", &full), Some(20));
        assert_eq!(within_5pct(&e, "entropy", &full), Some(24));
        assert_eq!(within_5pct(&e, "random", &full), None);
    }
}
