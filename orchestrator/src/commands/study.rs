//! `rubsim study`: run a study file (docs/studies.md), show the best designs of a finished
//! one, or merge the shards of one.

use std::path::{Path, PathBuf};

use crate::failure::Failure;
use crate::study::{self, print_best, write_figures, write_results, Plan, Reporting, Shard, StudyResults, Table};
use crate::{parallel, rundir, signals};

/// Arguments of `rubsim study`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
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
    /// Run every active point with this controller binary (yours: Python or any language,
    /// `rubsim run --controller` alike) as two processes; implies --cosim. Its own parameters
    /// are `controller.custom.KEY`, variable like any key. Overrides the study file's
    /// `controller`.
    #[arg(long, value_name = "PATH")]
    controller: Option<PathBuf>,
    /// No progress on standard error.
    #[arg(long)]
    quiet: bool,
    /// What a finished point keeps: `all` its files, `summary` only summary.json and
    /// scenario.toml (an 8 s point's time series and sync log take 20–26 MB).
    #[arg(long, value_enum, default_value_t = study::Keep::All)]
    keep: study::Keep,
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

impl Args {
    /// Whether the command only prints a finished study's best designs.
    pub fn best_only(&self) -> bool {
        self.command.is_none() && self.best
    }
}

/// Runs `rubsim study`.
pub fn run(args: Args) -> Result<(), Failure> {
    if let Some(StudyCommand::Merge { dirs, out, force }) = args.command {
        return merge(&dirs, &out, force);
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
        let results = StudyResults::read(&target)?;
        // A shard's designs lack the other shards' points: a ranking of them would be noise.
        if let Some(s) = results.shard.filter(|s| s.count > 1) {
            return Err(Failure::Input(format!(
                "--best {}: is shard {s} of study {}, {} of its {} points; merge the shards first \
                 (`rubsim study merge SHARD… --out DIR`) and give --best DIR",
                target.display(),
                results.name,
                results.records.len(),
                results.points
            )));
        }
        let table = Table::build(&results.spec()?, &results.records)?;
        return Ok(print_best(&table, args.top, pareto.as_ref())?);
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
    let plan = Plan::load(&target)?;
    // --controller, else the study file's `controller`, relative to the file.
    let controller = match (&args.controller, &plan.spec.study.controller) {
        (Some(c), _) => {
            super::check_executable("--controller", c)?;
            Some(c.clone())
        }
        (None, Some(c)) => {
            let path = target.parent().unwrap_or(Path::new(".")).join(c);
            super::check_executable(&format!("{}: study.controller", target.display()), &path)?;
            Some(path)
        }
        (None, None) => None,
    };
    let cosim = args.cosim || controller.is_some();
    let jobs = match args.jobs {
        // A co-simulation takes two cores, plant and controller.
        None if cosim => (parallel::default_jobs() / 2).max(1),
        given => super::jobs(given)?,
    };
    let shard = match args.shard {
        Some(s) => Some(s),
        None => Shard::from_env(|k| std::env::var(k).ok(), args.shards).map_err(Failure::Input)?,
    };
    if let (Some(_), Some(s)) = (plan.spec.optimise, shard) {
        return Err(Failure::Input(format!(
            "--shard {s}: an [optimise] study runs its generations one after the other in one job; give it the \
             cores with --jobs"
        )));
    }
    let reporting = Reporting::detect(args.quiet);
    if let (Some(o), true) = (plan.spec.optimise, reporting != Reporting::Quiet) {
        eprintln!(
            "study {}: CMA-ES over {} parameters, {} generations, {} baseline points on {jobs} jobs, {}",
            plan.spec.study.name,
            plan.spec.optimised().len(),
            o.generations,
            plan.points.len(),
            if cosim { "two processes each" } else { "in process" }
        );
    } else if reporting != Reporting::Quiet {
        let owned = shard.map_or(plan.points.len(), |s| (0..plan.points.len()).filter(|&p| s.owns(p)).count());
        let slice = shard.map_or(String::new(), |s| format!(", shard {s}: {owned} points"));
        eprintln!(
            "study {}: {} points{slice} on {jobs} jobs, {}",
            plan.spec.study.name,
            plan.points.len(),
            if cosim { "two processes each" } else { "in process" }
        );
    }
    signals::watch_stop();
    let options = study::Options { jobs, shard, force: args.force, reporting, cosim, keep: args.keep, controller };
    let (results, table) = if plan.spec.optimise.is_some() {
        let (results, table, history) = study::optimise(&plan, &out, &options)?;
        if let Some(last) = history.last() {
            println!(
                "study {}: generation {}: best design {} passes {}, first objective {}; -> {}",
                results.name,
                last.generation + 1,
                last.best_design,
                last.best_passed,
                last.best_objective.map_or("-".into(), |x| format!("{x:.5e}")),
                out.join("convergence.csv").display()
            );
        }
        (results, table)
    } else {
        study::execute(&plan, &out, &options)?
    };
    write_figures(&table, &out)?;
    let failed = results.records.iter().filter(|r| r.status == study::Status::Failed).count();
    if let Some(t) = results.timing {
        println!(
            "study {}: {} points recorded ({failed} failed), {} run now on {} jobs: wall {:.1} s, sum of the runs {:.1} s \
             (wall/sum {:.2})",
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

/// `rubsim study merge DIR… --out DIR`: the shards' results joined, checked as a loaded study is.
fn merge(dirs: &[PathBuf], out: &std::path::Path, force: bool) -> Result<(), Failure> {
    let inputs: Vec<&std::path::Path> = dirs.iter().map(PathBuf::as_path).collect();
    plant::files::check_output_dir("--out", out, &inputs).map_err(Failure::input)?;
    let merged = study::merge(dirs)?;
    let _claim = rundir::claim(out, force).map_err(Failure::input)?;
    let table = write_results(out, &merged)?;
    write_figures(&table, out)?;
    println!(
        "merged {} shards: {} of {} points -> {}",
        dirs.len(),
        merged.records.len(),
        merged.points,
        out.join("study.csv").display()
    );
    Ok(())
}

fn pareto_metrics(args: &Args) -> Result<Option<(String, String)>, Failure> {
    match args.pareto.as_deref() {
        None => Ok(None),
        Some([a, b]) => Ok(Some((a.clone(), b.clone()))),
        Some(other) => Err(Failure::Input(format!("--pareto {other:?}: give two metrics, `A,B`"))),
    }
}
