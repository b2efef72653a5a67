//! `tomp demo`: the whole pipeline on the embedded fixtures, end to end.
//!
//! The robot and the demo scenario are compiled into the binary and written to the output folder,
//! so the demo runs from any directory. A rerun resumes the ground-truth generation.

use crate::cmd_eval;
use crate::cmd_train;
use crate::plots::{BoxPanel, Curve, Panel, write_boxes, write_panels};
use crate::progress::Reporter;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use tomp_pipeline::eval::{self as peval, Eval, EvalOptions, evaluate};
use tomp_pipeline::ground_truth::{plan_generation, run_generation};
use tomp_pipeline::scenario;
use tomp_pipeline::sweep::{Entry, Sweep};
use tomp_pipeline::{HyperparameterChoice, TargetLimits, TrainSettings, train_dataset};
use tomp_planner::Planner;

const ROBOT: &str = include_str!("../../../fixtures/robots/irb1100_4_058.urdf");
const SCENARIO: &str = include_str!("../../../fixtures/scenarios/demo.toml");

/// The examples at the end of `--help` (parsed by the CLI's tests).
const DEMO_EXAMPLES: &str = "Examples:\n  tomp demo\n  tomp demo --out out/ur5e --scenario fixtures/scenarios/ur5e_demo.toml\n  tomp demo --scenario cell.toml --test-queries 200\n";

/// `tomp demo`.
#[derive(clap::Args, Debug)]
#[command(after_help = DEMO_EXAMPLES)]
pub struct DemoArgs {
    /// Output folder (dataset, model, evaluation, plots).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Fresh test queries for the evaluation.
    #[arg(long, default_value_t = 60)]
    pub test_queries: usize,
    /// Scenario TOML to run the demo on (default: the embedded IRB 1100 demo scenario, written
    /// with its robot into `OUT/fixtures`).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Writes the evaluation figures into `dir`.
pub fn plot_eval(e: &Eval, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    if let Some(ex) = &e.example {
        let d = ex.optimal.q.first().map_or(0, |r| r.len());
        let series = |name: &str, unit: &str, pick: &dyn Fn(&peval::Traj) -> &Vec<Vec<f64>>| {
            let mut curves = Vec::new();
            for j in 0..d {
                for (tr, dashed) in [(&ex.optimal, false), (&ex.learned, true)] {
                    let rows = pick(tr);
                    curves.push(Curve {
                        label: if dashed {
                            String::new()
                        } else {
                            format!("joint {}", j + 1)
                        },
                        x: tr.t.clone(),
                        y: rows.iter().map(|r| r[j]).collect(),
                        color: j,
                        dashed,
                        points: false,
                    });
                }
            }
            Panel {
                title: name.into(),
                x_label: "t (s)".into(),
                y_label: unit.into(),
                curves,
                hlines: vec![],
            }
        };
        let mut util = series("torque utilisation |tau| / tau_max", "-", &|t| &t.util);
        for c in &mut util.curves {
            c.y.iter_mut().for_each(|v| *v = v.abs());
        }
        util.hlines = vec![(1.0, "limit".into()), (1.05, "limit + 5 %".into())];
        let panels = [
            series("position q", "rad", &|t| &t.q),
            series("velocity qd", "rad/s", &|t| &t.qd),
            series("acceleration qdd", "rad/s^2", &|t| &t.qdd),
            util,
        ];
        let stem = dir.join("trajectory");
        let title = format!(
            "optimal (solid) vs learned (dashed), payload {} kg",
            ex.x[ex.x.len() - 1]
        );
        write_panels(&stem, &title, &panels, 2, (1400, 900))?;
        written.push(stem.with_extension("png"));
    }
    // Duration and torque: learned against optimal, query by query.
    let ok: Vec<_> = e
        .queries
        .iter()
        .filter(|q| q.plan_duration.is_finite())
        .collect();
    if !ok.is_empty() {
        let lo = ok
            .iter()
            .map(|q| q.optimal_duration)
            .fold(f64::INFINITY, f64::min);
        let hi = ok.iter().map(|q| q.optimal_duration).fold(0.0, f64::max);
        let dots = |y: &dyn Fn(&peval::QueryResult) -> f64, label: &str, color: usize| {
            let mut idx: Vec<usize> = (0..ok.len()).collect();
            idx.sort_by(|&a, &b| ok[a].optimal_duration.total_cmp(&ok[b].optimal_duration));
            Curve {
                label: label.into(),
                x: idx.iter().map(|&i| ok[i].optimal_duration).collect(),
                y: idx.iter().map(|&i| y(ok[i])).collect(),
                color,
                dashed: false,
                points: true,
            }
        };
        let dur = Panel {
            title: "duration: learned against optimal (sorted by optimal)".into(),
            x_label: "optimal duration (s)".into(),
            y_label: "duration (s)".into(),
            curves: vec![
                Curve {
                    label: "optimal".into(),
                    x: vec![lo, hi],
                    y: vec![lo, hi],
                    color: 7,
                    dashed: true,
                    points: false,
                },
                dots(&|q| q.raw_duration, "learned, as predicted", 0),
                dots(&|q| q.plan_duration, "learned, prolonged", 1),
                dots(&|q| q.limit_duration, "learned, scaled to the limit", 2),
            ],
            hlines: vec![],
        };
        let tq = Panel {
            title: "peak torque utilisation per test query".into(),
            x_label: "optimal duration (s)".into(),
            y_label: "max |tau| / tau_max".into(),
            curves: vec![
                dots(&|q| q.raw_peak_utilization, "learned, as predicted", 0),
                dots(&|q| q.plan_peak_utilization, "learned, prolonged", 1),
                dots(
                    &|q| q.limit_peak_utilization,
                    "learned, scaled to the limit",
                    2,
                ),
            ],
            hlines: vec![(1.0, "limit".into()), (1.05, "limit + 5 %".into())],
        };
        let stem = dir.join("test_queries");
        write_panels(
            &stem,
            "learned planner on fresh test queries",
            &[dur, tq],
            2,
            (1400, 520),
        )?;
        written.push(stem.with_extension("png"));
    }
    written.extend(plot_baselines(e, dir)?);
    if let Some(v) = &e.active_learning {
        let sweep: Sweep =
            serde_json::from_value(v.clone()).context("active_learning: not a tomp sweep")?;
        written.push(plot_sweep(&sweep, dir)?);
    }
    Ok(written)
}

/// Fig. 4 (durations and torque violations per payload for the optimal, Ruckig and learned
/// planners) and Fig. 5 (motion time against compute time at the heaviest payload).
fn plot_baselines(e: &Eval, dir: &Path) -> Result<Vec<PathBuf>> {
    if e.ruckig.is_none() && e.topp.is_none() {
        return Ok(vec![]);
    }
    let qs: Vec<&peval::QueryResult> = e
        .queries
        .iter()
        .filter(|q| q.plan_duration.is_finite())
        .collect();
    let mut masses: Vec<f64> = qs.iter().map(|q| q.x[q.x.len() - 1]).collect();
    masses.sort_by(f64::total_cmp);
    masses.dedup();
    let of = |m: f64, f: &dyn Fn(&peval::QueryResult) -> f64| -> Vec<f64> {
        qs.iter()
            .filter(|q| q.x[q.x.len() - 1] == m)
            .map(|q| f(q))
            .filter(|v| v.is_finite())
            .collect()
    };
    // NaN (a planner not run) stays NaN: f64::max would turn it into a 0 % violation.
    let vio = |u: f64| {
        if u.is_finite() {
            ((u - 1.0) * 100.0).max(0.0)
        } else {
            f64::NAN
        }
    };
    let series = vec![
        "optimal".to_string(),
        "Ruckig".into(),
        "learned (prolong)".into(),
        "learned (scaled to limit)".into(),
        "TOPP-RA line, jerk-limited".into(),
    ];
    let dur = BoxPanel {
        title: "motion duration per payload".into(),
        x_label: "payload (kg)".into(),
        y_label: "duration (s)".into(),
        groups: masses.iter().map(|m| format!("{m}")).collect(),
        series: series.clone(),
        values: masses
            .iter()
            .map(|&m| {
                vec![
                    of(m, &|q| q.optimal_duration),
                    of(m, &|q| q.ruckig_duration),
                    of(m, &|q| q.plan_duration),
                    of(m, &|q| q.limit_duration),
                    of(m, &|q| q.topp_jerk_duration),
                ]
            })
            .collect(),
        hlines: vec![],
    };
    let tq = BoxPanel {
        title: "peak torque violation per trajectory".into(),
        x_label: "payload (kg)".into(),
        y_label: "violation (%)".into(),
        groups: dur.groups.clone(),
        series,
        values: masses
            .iter()
            .map(|&m| {
                vec![
                    of(m, &|q| vio(q.optimal_peak_utilization)),
                    of(m, &|q| vio(q.ruckig_peak_utilization)),
                    of(m, &|q| vio(q.plan_peak_utilization)),
                    of(m, &|q| vio(q.limit_peak_utilization)),
                    of(m, &|q| vio(q.topp_jerk_peak_utilization)),
                ]
            })
            .collect(),
        hlines: vec![(5.0, "allowed 5 %".into())],
    };
    let mut out = Vec::new();
    let stem = dir.join("fig4_payloads");
    write_boxes(
        &stem,
        "optimal, Ruckig (tuned), learned and TOPP-RA (straight line) on the test queries",
        &[dur, tq],
        2,
        (1500, 560),
    )?;
    out.push(stem.with_extension("png"));

    let heaviest = masses.last().copied().unwrap_or(0.0);
    let pts = |t: &dyn Fn(&peval::QueryResult) -> f64,
               c: &dyn Fn(&peval::QueryResult) -> f64,
               label: &str,
               color: usize| {
        let sel: Vec<&&peval::QueryResult> = qs
            .iter()
            .filter(|q| q.x[q.x.len() - 1] == heaviest)
            .filter(|q| t(q).is_finite() && c(q).is_finite() && c(q) > 0.0)
            .collect();
        Curve {
            label: label.into(),
            x: sel.iter().map(|q| c(q).log10()).collect(),
            y: sel.iter().map(|q| t(q)).collect(),
            color,
            dashed: false,
            points: true,
        }
    };
    let p = Panel {
        title: format!("motion time against compute time, payload {heaviest} kg"),
        x_label: "log10 compute time (ms)".into(),
        y_label: "motion duration (s)".into(),
        curves: vec![
            pts(
                &|q| q.optimal_duration,
                &|q| q.optimal_ms,
                "optimal (SQP)",
                0,
            ),
            pts(&|q| q.ruckig_duration, &|q| q.ruckig_us * 1e-3, "Ruckig", 1),
            pts(&|q| q.plan_duration, &|q| q.plan_us * 1e-3, "learned", 2),
            pts(
                &|q| q.topp_jerk_duration,
                &|q| q.topp_jerk_us * 1e-3,
                "TOPP-RA (line, jerk-limited)",
                4,
            ),
        ],
        hlines: vec![],
    };
    let stem = dir.join("fig5_compute");
    write_panels(
        &stem,
        "planners at the heaviest payload",
        &[p],
        1,
        (900, 560),
    )?;
    out.push(stem.with_extension("png"));
    Ok(out)
}

fn show(v: Option<usize>) -> String {
    v.map_or("never".into(), |v| v.to_string())
}

/// Fig. 2: shipped-plan sub-optimality and raw torque violation against samples per box.
fn plot_sweep(s: &Sweep, dir: &Path) -> Result<PathBuf> {
    let full = s.entries.iter().find(|e| e.method == "full");
    let curve = |method: &str, color: usize, f: &dyn Fn(&Entry) -> f64, max: bool| {
        let mut e: Vec<&Entry> = s.entries.iter().filter(|e| e.method == method).collect();
        e.sort_by_key(|e| e.samples);
        Curve {
            label: format!("{method} {}", if max { "max" } else { "mean" }),
            x: e.iter().map(|e| e.samples as f64).collect(),
            y: e.iter().map(|e| f(e)).collect(),
            color,
            dashed: !max,
            points: false,
        }
    };
    let (mut sub_mean, mut sub_max, mut vio_mean, mut vio_max) = (vec![], vec![], vec![], vec![]);
    for (k, m) in ["mi", "entropy", "random"].iter().enumerate() {
        sub_mean.push(curve(m, k, &|e| e.prolong.subopt_pct.mean, false));
        sub_max.push(curve(m, k, &|e| e.prolong.subopt_pct.max, true));
        vio_mean.push(curve(m, k, &|e| e.raw.torque_violation_pct.mean, false));
        vio_max.push(curve(m, k, &|e| e.raw.torque_violation_pct.max, true));
    }
    let line = |v: f64, l: &str| vec![(v, l.to_string())];
    let (h1, h2, h3, h4) = match full {
        Some(f) => (
            line(1.05 * f.prolong.subopt_pct.mean, "full enumeration x 1.05"),
            line(1.05 * f.prolong.subopt_pct.max, "full enumeration x 1.05"),
            line(f.raw.torque_violation_pct.mean, "full enumeration"),
            line(f.raw.torque_violation_pct.max, "full enumeration"),
        ),
        None => (vec![], vec![], vec![], vec![]),
    };
    let panel = |title: &str, y: &str, curves: Vec<Curve>, hlines| Panel {
        title: title.into(),
        x_label: "samples per box".into(),
        y_label: y.into(),
        curves,
        hlines,
    };
    let panels = [
        panel(
            "shipped plan: mean duration sub-optimality",
            "sub-optimality (%)",
            sub_mean,
            h1,
        ),
        panel(
            "shipped plan: max duration sub-optimality",
            "sub-optimality (%)",
            sub_max,
            h2,
        ),
        panel(
            "raw prediction: mean peak torque violation",
            "violation (%)",
            vio_mean,
            h3,
        ),
        panel(
            "raw prediction: max peak torque violation",
            "violation (%)",
            vio_max,
            h4,
        ),
    ];
    let stem = dir.join("fig2_active_learning");
    write_panels(
        &stem,
        &format!(
            "active learning against full enumeration ({} test queries; within 5 % from: MI {}, entropy {}, random {})",
            s.test_queries,
            show(s.mi_samples_within_5pct),
            show(s.entropy_samples_within_5pct),
            show(s.random_samples_within_5pct)
        ),
        &panels,
        2,
        (1500, 1000),
    )?;
    Ok(stem.with_extension("png"))
}

/// Runs `tomp demo`.
pub fn run(a: &DemoArgs) -> Result<()> {
    let t_all = Instant::now();
    let scenario = match &a.scenario {
        Some(s) => s.clone(),
        None => {
            let fx = a.out.join("fixtures");
            std::fs::create_dir_all(fx.join("robots"))?;
            std::fs::create_dir_all(fx.join("scenarios"))?;
            std::fs::write(fx.join("robots/irb1100_4_058.urdf"), ROBOT)?;
            let scenario = fx.join("scenarios/demo.toml");
            std::fs::write(&scenario, SCENARIO)?;
            scenario
        }
    };
    println!("tomp demo: scenario {}", scenario.display());
    let t = Instant::now();
    let loaded = scenario::load(&scenario)?;
    let plan = plan_generation(loaded, None, None, None, (0, 1))?;
    println!(
        "1/4 generate: {} queries (pool points per box {}, payloads {:?} kg, torque scale {})",
        plan.meta.total_queries,
        plan.meta.generator["points_per_region"],
        plan.loaded.scenario.payloads.masses_kg,
        plan.meta.torque_scale
    );
    let data_dir = a.out.join("dataset");
    let progress = Reporter::new(a.quiet);
    let r = run_generation(&plan, &data_dir, &progress, &AtomicBool::new(false))?;
    println!(
        "    {} solved now ({} failed, kept with their status), {} chunks resumed, {:.1} s",
        r.solved_queries,
        r.failed_queries,
        r.skipped_chunks,
        t.elapsed().as_secs_f64()
    );

    let t = Instant::now();
    let n = tomp_pipeline::dataset::Dataset::open(&data_dir, true)?
        .solved()
        .count();
    let mut settings = TrainSettings {
        num_inducing: n.min(8500),
        targets: TargetLimits::Correct {
            goal: 1.0,
            passes: 4,
        },
        ..TrainSettings::default()
    };
    if let HyperparameterChoice::Optimize {
        subset,
        num_inducing,
        iterations,
        ..
    } = &mut settings.hyper
    {
        *subset = n.min(1000);
        *num_inducing = (*num_inducing).min(*subset);
        *iterations = 40;
    }
    let (model, report) = train_dataset(&data_dir, &settings, &progress)?;
    let model_path = a.out.join("model.tomp");
    model.save(&model_path)?;
    println!(
        "2/4 train: {:.1} s, model {}",
        t.elapsed().as_secs_f64(),
        model_path.display()
    );
    cmd_train::print_report(&report);

    let t = Instant::now();
    let planner = Planner::load(&model_path).context("reloading the saved model")?;
    let o = EvalOptions {
        count: a.test_queries,
        seed: 2024,
        ..EvalOptions::default()
    };
    let e = evaluate(&plan.loaded, &planner, None, &o, &progress)?;
    let eval_path = a.out.join("eval.json");
    std::fs::write(&eval_path, serde_json::to_string_pretty(&e)?)?;
    println!(
        "3/4 evaluate: {:.1} s, {}",
        t.elapsed().as_secs_f64(),
        eval_path.display()
    );
    cmd_eval::print_table(&e);

    let figs = plot_eval(&e, &a.out.join("plots"))?;
    println!(
        "4/4 plots: {}",
        figs.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "demo finished in {:.1} s; outputs in {}",
        t_all.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}

/// The examples at the end of `--help` (parsed by the CLI's tests).
const PLOTS_EXAMPLES: &str =
    "Examples:\n  tomp plots --eval out/demo/eval.json --out out/demo/plots\n";

/// `tomp plots`.
#[derive(clap::Args, Debug)]
#[command(after_help = PLOTS_EXAMPLES)]
pub struct PlotsArgs {
    /// Evaluation JSON written by `tomp eval` (or `tomp demo`).
    #[arg(long)]
    pub eval: PathBuf,
    /// Output folder for the figures (SVG and PNG).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `tomp plots`.
pub fn run_plots(a: &PlotsArgs) -> Result<()> {
    let text = std::fs::read_to_string(&a.eval)
        .with_context(|| format!("reading {}", a.eval.display()))?;
    let e: Eval = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not an evaluation written by tomp eval",
            a.eval.display()
        )
    })?;
    for p in plot_eval(&e, &a.out)? {
        println!("wrote {} (and .svg)", p.display());
    }
    Ok(())
}
