//! `rubsim study`: run a study file (docs/studies.md), show the best designs of a finished
//! one, or merge the shards of one; its figures (the Pareto plot and the heat maps).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rubsim_orchestrator::study::{self, Goal, Plan, Reporting, Shard, StudyResults, Table};
use rubsim_orchestrator::{parallel, run};

use crate::figures::{Chart, Heatmap, Series, Style};
use crate::{cosim, Failure};

/// Arguments of `rubsim study`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    command: Option<StudyCommand>,
    /// The study file to run (TOML), or with --best a study's output directory.
    #[arg(required = true)]
    target: Option<PathBuf>,
    /// Output directory: one run directory per point, study.csv, study.json and the figures. A
    /// directory holding this study already is resumed.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs at once (default: the machine's cores; with --cosim half of them).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run each active point as two processes (plant and controller over iceoryx2) instead of in
    /// this process; they wait in hybrid mode when every process has a core, else blocking.
    #[arg(long)]
    cosim: bool,
    /// No progress on standard error.
    #[arg(long)]
    quiet: bool,
    /// Replace another study (or shard) in the output directory.
    #[arg(long)]
    force: bool,
    /// Run only the I-th of N slices, `I/N` with 0 ≤ I < N (also read from a Slurm job array, or
    /// from Kubernetes' JOB_COMPLETION_INDEX with --shards).
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// The number of slices of an indexed Kubernetes Job (its `completions`).
    #[arg(long, conflicts_with = "shard")]
    shards: Option<usize>,
    /// Print the best designs and the Pareto front of a finished study (TARGET is its directory).
    #[arg(long)]
    best: bool,
    /// The two metrics of the Pareto front (default: the first two objectives).
    #[arg(long, value_delimiter = ',', num_args = 1, value_name = "A,B")]
    pareto: Option<Vec<String>>,
    /// Designs listed by --best.
    #[arg(long, default_value_t = 5)]
    top: usize,
}

/// The subcommand of `rubsim study`.
#[derive(Debug, clap::Subcommand)]
enum StudyCommand {
    /// Join the output directories of a study's shards into the table one run gives.
    Merge {
        /// The shards' output directories.
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Output directory of the merged table and figures.
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier merge in it.
        #[arg(long)]
        force: bool,
    },
}

/// A study error with its exit code: 1 if an output could not be written, else 2 (bad input).
fn input(e: study::StudyError) -> Failure {
    match e {
        study::StudyError::Write { .. } | study::StudyError::Interrupted(_) => Failure::Run(e.into()),
        e => Failure::Input(e.to_string()),
    }
}

/// Runs `rubsim study`.
pub fn dispatch(args: StudyArgs) -> Result<(), Failure> {
    if let Some(StudyCommand::Merge { dirs, out, force }) = args.command {
        let merged = study::merge(&dirs).map_err(input)?;
        let _claim = rubsim_orchestrator::rundir::claim(&out, force).map_err(|e| Failure::Input(e.to_string()))?;
        let table = study::execute::write_results(&out, &merged).map_err(input)?;
        figures(&table, &out)?;
        println!(
            "merged {} shards: {} of {} points -> {}",
            dirs.len(),
            merged.records.len(),
            merged.points,
            out.join("study.csv").display()
        );
        return Ok(());
    }
    let target = args.target.clone().expect("clap requires TARGET without a subcommand");
    let pareto = pareto_metrics(&args)?;
    if args.best {
        if args.out.is_some() {
            return Err(Failure::Input("--best reads a finished study: give its directory, without --out".into()));
        }
        if !target.is_dir() {
            return Err(Failure::Input(format!(
                "--best {}: give a study's output directory (the --out of `rubsim study`), not a file",
                target.display()
            )));
        }
        let results = StudyResults::read(&target).map_err(input)?;
        let table = Table::build(&results.spec().map_err(input)?, &results.records).map_err(input)?;
        return print_best(&table, args.top, pareto.as_ref());
    }
    let Some(out) = args.out.clone() else {
        return Err(Failure::Input(
            "give --out DIR for the study's runs and tables (or --best DIR to read one)".into(),
        ));
    };
    if target.is_dir() {
        return Err(Failure::Input(format!(
            "{}: is a directory; a study file runs, a study directory takes --best",
            target.display()
        )));
    }
    let cores = parallel::default_jobs();
    let jobs = match args.jobs {
        Some(0) => return Err(Failure::Input("--jobs = 0: must be ≥ 1".into())),
        Some(n) => n,
        // A co-simulation takes two cores, plant and controller.
        None if args.cosim => (cores / 2).max(1),
        None => cores,
    };
    // Spinning waiters need a core each; with more processes than cores they block instead.
    let wait = if 2 * jobs <= cores { protocol::ipc::WaitMode::Hybrid } else { protocol::ipc::WaitMode::Block };
    let shard = match args.shard {
        Some(s) => Some(s),
        None => Shard::from_env(|k| std::env::var(k).ok(), args.shards).map_err(Failure::Input)?,
    };
    let plan = Plan::load(&target).map_err(input)?;
    let reporting = Reporting::detect(args.quiet);
    if reporting != Reporting::Quiet {
        let owned = shard.map_or(plan.points.len(), |s| (0..plan.points.len()).filter(|&p| s.owns(p)).count());
        let slice = shard.map_or(String::new(), |s| format!(", shard {s}: {owned} points"));
        eprintln!(
            "study {}: {} points{slice} on {jobs} jobs, {}",
            plan.spec.study.name,
            plan.points.len(),
            if args.cosim { "two processes each" } else { "in process" }
        );
    }
    let cosim_runs = args.cosim;
    let decompositions = plant::timestepping::Decompositions::default();
    let runner = |s: &plant::scenario::Scenario,
                  controller: Option<controller::ControllerConfig>,
                  file: &Path,
                  dir: &Path|
     -> anyhow::Result<plant::metrics::RunMetrics> {
        match controller {
            Some(config) if cosim_runs => {
                let options = cosim::CosimOptions::lock_step(None, wait, std::time::Duration::from_secs(5));
                cosim::run_two_process(s, config, file, dir, &options)
            }
            controller => run::run(s, controller, file, dir, &decompositions),
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        // The study starts no further point; each running one stops after its period (in
        // process: signals::STOP) or is stopped by its supervisor (a co-simulation).
        let stop = stop.clone();
        rubsim_orchestrator::signals::watch(move |name| {
            let _ = rubsim_orchestrator::signals::STOP.set(name);
            stop.store(true, Ordering::SeqCst);
        });
    }
    let options = study::Options { jobs, shard, force: args.force, reporting, stop };
    let (results, table) = study::execute(&plan, &out, &options, &runner).map_err(input)?;
    figures(&table, &out)?;
    let failed = results.records.iter().filter(|r| r.status == study::Status::Failed).count();
    if let Some(t) = results.timing {
        println!(
            "study {}: {} points recorded ({failed} failed), {} run now on {} jobs: wall {:.1} s, sum of the runs {:.1} s (wall/sum {:.2})",
            results.name,
            results.records.len(),
            t.points_run,
            t.jobs,
            t.wall_s,
            t.runs_wall_s,
            if t.runs_wall_s > 0.0 { t.wall_s / t.runs_wall_s } else { 0.0 }
        );
    }
    if shard.is_none() {
        print_best(&table, args.top.min(3), pareto.as_ref())?;
    }
    println!("-> {}", out.join("study.csv").display());
    Ok(())
}

fn pareto_metrics(args: &StudyArgs) -> Result<Option<(String, String)>, Failure> {
    match args.pareto.as_deref() {
        None => Ok(None),
        Some([a, b]) => Ok(Some((a.clone(), b.clone()))),
        Some(other) => Err(Failure::Input(format!("--pareto {other:?}: give two metrics, `A,B`"))),
    }
}

/// A number for tables: four significant digits.
fn show(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.4e}"))
}

/// The best designs, the best of each base with the margins of the best over it, and the Pareto
/// front of two metrics.
fn print_best(table: &Table, top: usize, pareto: Option<&(String, String)>) -> Result<(), Failure> {
    let spec = &table.spec;
    let (a, b) = match pareto {
        Some((a, b)) => (a.clone(), b.clone()),
        None if spec.objectives.len() >= 2 => (spec.objectives[0].metric.clone(), spec.objectives[1].metric.clone()),
        None => (String::new(), String::new()),
    };
    for m in [&a, &b].into_iter().filter(|m| !m.is_empty()) {
        if !table.designs.iter().enumerate().any(|(d, _)| {
            let (goal, over) = table.sense(m);
            table.aggregate(d, m, over, goal).is_some()
        }) {
            return Err(Failure::Input(format!("--pareto: `{m}` is no number of this study's table")));
        }
    }
    let front = (!a.is_empty()).then_some((a, b));
    let objectives: Vec<String> = spec
        .objectives
        .iter()
        .map(|o| {
            format!(
                "{} ({}, {:?} over the conditions)",
                o.metric,
                if o.goal == Goal::Min { "min" } else { "max" },
                o.over_conditions
            )
            .to_lowercase()
        })
        .collect();
    let order = table.ranking();
    println!(
        "study {}: {} designs; ranked by points passing every criterion{}{}",
        spec.study.name,
        table.designs.len(),
        if objectives.is_empty() { "" } else { ", then " },
        objectives.join(", then ")
    );
    let line = |d: usize| {
        let design = &table.designs[d];
        let values: Vec<String> =
            spec.objectives.iter().zip(&design.objectives).map(|(o, v)| format!("{} {}", o.metric, show(*v))).collect();
        let failed = if design.failed > 0 { format!(" ({} failed)", design.failed) } else { String::new() };
        format!(
            "{} | passed {}/{}{failed} | {}",
            design.label(),
            design.passed,
            design.points.len(),
            values.join(" | ")
        )
    };
    for (rank, &d) in order.iter().take(top).enumerate() {
        println!("  {:>2}. {}", rank + 1, line(d));
    }
    if let Some(&best) = order.first() {
        println!("best of each base, and the best design's margin over it:");
        for base in &spec.bases {
            let Some(&d) = order.iter().find(|&&d| table.designs[d].base == base.label) else { continue };
            let margins: Vec<String> = spec
                .objectives
                .iter()
                .enumerate()
                .filter_map(|(o, objective)| {
                    let (x, y) = (table.designs[best].objectives[o]?, table.designs[d].objectives[o]?);
                    (d != best && y != 0.0).then(|| format!("{} {:+.1} %", objective.metric, 100.0 * (x - y) / y.abs()))
                })
                .collect();
            let passed = table.designs[best].passed as i64 - table.designs[d].passed as i64;
            let margin = if d == best {
                "(the best)".to_string()
            } else {
                format!("best: {passed:+} points passed, {}", margins.join(", "))
            };
            println!("  {} | {margin}", line(d));
        }
    }
    let Some((a, b)) = front else { return Ok(()) };
    println!("Pareto front of {a} and {b}:");
    for d in table.pareto(&a, &b) {
        let (ga, oa) = table.sense(&a);
        let (gb, ob) = table.sense(&b);
        println!(
            "  {} | {a} {} | {b} {} | passed {}/{}",
            table.designs[d].label(),
            show(table.aggregate(d, &a, oa, ga)),
            show(table.aggregate(d, &b, ob, gb)),
            table.designs[d].passed,
            table.designs[d].points.len()
        );
    }
    Ok(())
}

const PALETTE: [&str; 8] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
const PEAK_FORCE: &str = "contact.peak_force_n";
const DEFLECTION: &str = "deflection.shaft_steady_max_m.value";

/// pareto.svg (peak contact force against steady deflection, each design over its conditions,
/// each base in its colour, the front dashed) and one SVG per `[[figures.heatmap]]`.
fn figures(table: &Table, out: &Path) -> Result<(), Failure> {
    let spec = &table.spec;
    let value = |d: usize, m: &str| {
        let (goal, over) = table.sense(m);
        table.aggregate(d, m, over, goal)
    };
    let point = |d: usize| Some((value(d, PEAK_FORCE)?, 1e3 * value(d, DEFLECTION)?));
    let front: Vec<(f64, f64)> = table.pareto(PEAK_FORCE, DEFLECTION).into_iter().filter_map(point).collect();
    // The frame: three times the front's extent, so that a baseline far off (the stiff ring, an
    // order of magnitude out) does not squash the designs; what lies beyond is named in the legend.
    let limit = |pick: fn(&(f64, f64)) -> f64| front.iter().map(pick).fold(0.0, f64::max) * 3.0;
    let (x_max, y_max) =
        if front.is_empty() { (f64::INFINITY, f64::INFINITY) } else { (limit(|p| p.0), limit(|p| p.1)) };
    let mut series: Vec<Series> = spec
        .bases
        .iter()
        .enumerate()
        .map(|(b, base)| {
            let all: Vec<(f64, f64)> =
                (0..table.designs.len()).filter(|&d| table.designs[d].base == base.label).filter_map(point).collect();
            let (inside, outside): (Vec<_>, Vec<_>) = all.into_iter().partition(|&(x, y)| x <= x_max && y <= y_max);
            let mut label = base.label.clone();
            if !outside.is_empty() {
                let shown: Vec<String> = outside.iter().take(2).map(|(x, y)| format!("{x:.0} N, {y:.2} mm")).collect();
                let more = if outside.len() > 2 { format!(" and {} more", outside.len() - 2) } else { String::new() };
                label = format!("{label} (off the frame: {}{more})", shown.join("; "));
            }
            Series::line(label, PALETTE[b % PALETTE.len()], inside).styled(Style::Dots)
        })
        .collect();
    series.push(Series::line("Pareto front", "black", front).styled(Style::Dashed));
    let chart = Chart {
        title: format!(
            "{}: peak contact force against steady deflection (each design over its conditions)",
            spec.study.name
        ),
        x_label: "peak F_k [N]",
        y_label: "steady largest shaft deflection [mm]",
        series,
        equal_axes: false,
    };
    let path = out.join("pareto.svg");
    chart.write(&path).map_err(|e| Failure::Run(anyhow::anyhow!("cannot write {}: {e}", path.display())))?;
    for (i, h) in spec.figures.heatmap.iter().enumerate() {
        let map = heatmap(table, h);
        let slug: String = h.metric.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect();
        let path = out.join(format!("heatmap-{i}-{slug}.svg"));
        map.write(&path).map_err(|e| Failure::Run(anyhow::anyhow!("cannot write {}: {e}", path.display())))?;
    }
    Ok(())
}

/// The distinct values of vary entry `v` over the points, numbers in increasing order.
fn axis(table: &Table, v: usize) -> Vec<toml::Value> {
    let mut values: Vec<toml::Value> = Vec::new();
    for p in &table.points {
        if let Some((_, x)) = p.values.iter().find(|(e, _)| *e == v) {
            if !values.contains(x) {
                values.push(x.clone());
            }
        }
    }
    let number = |x: &toml::Value| x.as_float().or(x.as_integer().map(|i| i as f64));
    if values.iter().all(|x| number(x).is_some()) {
        values.sort_by(|a, b| number(a).unwrap_or(0.0).total_cmp(&number(b).unwrap_or(0.0)));
    }
    values
}

/// The heat map of one `[[figures.heatmap]]`: per cell the mean of the metric (or the fraction
/// passing every criterion) over the other dimensions' points.
fn heatmap<'a>(table: &Table, h: &'a study::Heatmap) -> Heatmap<'a> {
    let spec = &table.spec;
    let vx = spec.vary.iter().position(|v| v.key == h.x).expect("checked on load");
    let vy = spec.vary.iter().position(|v| v.key == h.y).expect("checked on load");
    let (xs, ys) = (axis(table, vx), axis(table, vy));
    let base = h.base.as_deref().and_then(|b| spec.base_index(b));
    let values = ys
        .iter()
        .map(|y| {
            xs.iter()
                .map(|x| {
                    let cell: Vec<usize> = table
                        .points
                        .iter()
                        .filter(|p| base.is_none_or(|b| p.base == b))
                        .filter(|p| p.values.contains(&(vx, x.clone())) && p.values.contains(&(vy, y.clone())))
                        .map(|p| p.index)
                        .filter(|&p| table.cell(p, "status").is_some())
                        .collect();
                    let numbers: Vec<f64> = if h.metric == "passed" {
                        cell.iter().map(|&p| f64::from(u8::from(table.point_passed(p)))).collect()
                    } else {
                        cell.iter().filter_map(|&p| table.value(p, &h.metric)).collect()
                    };
                    (!numbers.is_empty()).then(|| numbers.iter().sum::<f64>() / numbers.len() as f64)
                })
                .collect()
        })
        .collect();
    let label = |x: &toml::Value| study::literal(x);
    Heatmap {
        title: format!(
            "{}: {} (mean over the other dimensions{})",
            spec.study.name,
            if h.metric == "passed" { "fraction of points passing every criterion" } else { &h.metric },
            h.base.as_ref().map_or(String::new(), |b| format!(", base {b}"))
        ),
        x_label: &h.x,
        y_label: &h.y,
        columns: xs.iter().map(label).collect(),
        rows: ys.iter().map(label).collect(),
        values,
    }
}
