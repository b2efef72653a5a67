//! `tomp sweep`: active learning against full enumeration (the paper's Fig. 2).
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

use crate::cmd_eval::{self, Row, row_of};
use crate::cmd_train;
use crate::pipeline;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;
use tomp_active::Method;
use tomp_planner::dataset::Dataset;
use tomp_planner::{HyperparameterChoice, Planner, TrainReport, TrainSettings, train};
use tomp_sgpr::Hyperparameters;

/// `tomp sweep`.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Scenario TOML (the full-enumeration scenario).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Full-enumeration dataset (`tomp generate` with subset `all`).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Reference cache of the test queries (as for `tomp eval`).
    #[arg(long)]
    pub reference: PathBuf,
    /// Number of test queries.
    #[arg(long, default_value_t = 2025)]
    pub test_queries: usize,
    /// Seed of the test queries.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Output JSON (resumed when it exists).
    #[arg(long)]
    pub out: PathBuf,
    /// Sample counts per box.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "8,12,16,20,24,28,32,36,40,44,48,52,56,60"
    )]
    pub counts: Vec<usize>,
    /// Methods: mi, entropy, random.
    #[arg(long, value_delimiter = ',', default_value = "mi,entropy,random")]
    pub methods: Vec<String>,
    /// Inducing points (capped at the number of training queries).
    #[arg(long, default_value_t = 8500)]
    pub inducing: usize,
    /// A model already trained on the full dataset with the same settings (skips that training).
    #[arg(long)]
    pub full_model: Option<PathBuf>,
    /// Use the hyperparameters of this training report (`tomp train` writes MODEL.report.json)
    /// for every model of the sweep instead of fitting them per model: the models then differ
    /// only in their training data (and the sweep runs several times faster).
    #[arg(long)]
    pub hyper_from: Option<PathBuf>,
    /// Random records of the per-model hyperparameter fit (without `--hyper-from`).
    #[arg(long, default_value_t = 2000)]
    pub hyper_subset: usize,
    /// Inducing points of the per-model hyperparameter fit.
    #[arg(long, default_value_t = 2000)]
    pub hyper_inducing: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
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

fn settings_for(n: usize, a: &SweepArgs, fixed: Option<&Hyperparameters>) -> TrainSettings {
    let mut s = TrainSettings {
        num_inducing: a.inducing.min(n),
        ..TrainSettings::default()
    };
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

/// Runs `tomp sweep`.
pub fn run(a: &SweepArgs) -> Result<()> {
    let l = pipeline::load(&a.scenario)?;
    let (ds, robot) = cmd_train::open_with_robot(&a.dataset)?;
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
    let fixed: Option<Hyperparameters> = match &a.hyper_from {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let r: TrainReport = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a training report", p.display()))?;
            Some(r.hyperparameters)
        }
        None => None,
    };
    let queries = cmd_eval::test_queries(&l, a.test_queries, a.seed)?;
    let refs = cmd_eval::references(&l, &queries, a.seed, Some(&a.reference), a.quiet)?;

    let mut sweep: Sweep = if a.out.exists() {
        let text = std::fs::read_to_string(&a.out)?;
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
        std::fs::write(&tmp, serde_json::to_string_pretty(s)?)?;
        std::fs::rename(&tmp, &a.out)?;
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
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(jobs.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} models, ETA {eta} {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let margin = tomp_planner::PlanSettings::default().torque_margin;
    for (method, count) in jobs {
        bar.inc(1);
        if sweep
            .entries
            .iter()
            .any(|e| e.method == method && e.samples == count)
        {
            continue;
        }
        bar.set_message(format!("{method} s = {count}"));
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
            let chosen = tomp_active::select_pools(
                &l.pools,
                method_of(&method)?,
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
                            .map_err(|_| anyhow::anyhow!("query {idx} missing from the dataset"))?;
                        // The dataset's enumeration order must be the pools' order.
                        if r.x[..d] != l.pools.regions[0].q[i]
                            || r.x[d..2 * d] != l.pools.regions[1].q[j]
                        {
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
        let results = cmd_eval::plan_references(&planner, &refs)?;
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
    bar.finish_and_clear();
    let full = sweep
        .entries
        .iter()
        .find(|e| e.method == "full")
        .cloned()
        .context("no full-enumeration entry")?;
    sweep.mi_samples_within_5pct = within_5pct(&sweep.entries, "mi", &full);
    sweep.entropy_samples_within_5pct = within_5pct(&sweep.entries, "entropy", &full);
    sweep.random_samples_within_5pct = within_5pct(&sweep.entries, "random", &full);
    save(&sweep)?;
    println!(
        "| method | s | n | shipped sub-opt % mean (max) | raw violation % mean (max) | refused |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    let mut e = sweep.entries.clone();
    e.sort_by(|a, b| a.method.cmp(&b.method).then(a.samples.cmp(&b.samples)));
    for x in &e {
        println!(
            "| {} | {} | {} | {:.2} ({:.2}) | {:.2} ({:.2}) | {} |",
            x.method,
            x.samples,
            x.n,
            x.prolong.subopt_pct.mean,
            x.prolong.subopt_pct.max,
            x.raw.torque_violation_pct.mean,
            x.raw.torque_violation_pct.max,
            x.refused
        );
    }
    println!(
        "within 5 % of full enumeration from: MI {:?}, entropy {:?}, random {:?} samples per box",
        sweep.mi_samples_within_5pct,
        sweep.entropy_samples_within_5pct,
        sweep.random_samples_within_5pct
    );
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd_eval::MeanMax;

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
