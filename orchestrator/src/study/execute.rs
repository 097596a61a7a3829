//! Running a study: the points of this shard in a bounded pool, each in `points/NNNN/` with its
//! `point.json` (what it is) and, once finished, `outcome.json` (how it ended). A restart keeps
//! every finished point whose description is unchanged and reruns what was cut off.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use controller::ControllerConfig;
use plant::metrics::RunMetrics;
use plant::scenario::Scenario;
use serde::{Deserialize, Serialize};

use super::outcome::{Outcome, Status};
use super::plan::{describe, Plan};
use super::progress::{Progress, Reporting};
use super::results::{StudyResults, Timing};
use super::shard::Shard;
use super::table::Table;
use super::StudyError;
use crate::cosim::{run_two_process, CosimOptions};
use crate::in_process::run_scenario;
use crate::parallel;
use crate::signals::Interrupted;
use plant::timestepping::Decompositions;
use protocol::ipc::WaitMode;

/// How a study runs. A signal the command watches ([`crate::signals::watch_stop`]) stops it:
/// no further point starts, a point in process stops after its period (a co-simulation's
/// supervisor stops its two processes), and a restart reruns what was cut off.
#[derive(Debug, Clone)]
pub struct Options {
    /// Runs at once.
    pub jobs: usize,
    /// The slice to run (none: all).
    pub shard: Option<Shard>,
    /// Replace an earlier, different study in the output directory.
    pub force: bool,
    /// Progress on standard error.
    pub reporting: Reporting,
    /// Each active point as two processes (plant and controller over iceoryx2), waiting in
    /// hybrid mode when every process has a core, else blocking; otherwise in this process.
    pub cosim: bool,
    /// What a finished point's directory keeps.
    pub keep: Keep,
    /// The controller binary of every active point (with `cosim`; none: `rubsim-controller`).
    pub controller: Option<PathBuf>,
}

/// What a finished point's directory keeps (`--keep`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Keep {
    /// Every file of the run: `timeseries.csv`, `sync.log`, `summary.json`, `scenario.toml`.
    #[default]
    All,
    /// `summary.json` and `scenario.toml`: the time series and the sync log (20–26 MB of an 8 s
    /// run) are removed once the point is recorded complete; a failed point keeps them.
    Summary,
}

/// One run of a point: scenario, its controller (none for a passive ring), the scenario file and
/// the run directory; the metrics or why it failed ([`Interrupted`] when a signal stopped it).
pub(super) type Runner<'a> =
    dyn Fn(&Scenario, Option<ControllerConfig>, &Path, &Path) -> anyhow::Result<RunMetrics> + Sync + 'a;

/// Runs every point of a study this process runs: in process with one set of rotor-block
/// decompositions for all, or (`cosim`) an active one as two processes.
pub(super) fn run_points<R>(options: &Options, with: impl FnOnce(&Runner) -> R) -> R {
    let cores = parallel::default_jobs();
    // Spinning waiters need a core each; with more processes than cores they block instead.
    let wait = if 2 * options.jobs <= cores { WaitMode::Hybrid } else { WaitMode::Block };
    let decompositions = Decompositions::default();
    let runner = |s: &Scenario, controller: Option<ControllerConfig>, file: &Path, dir: &Path| match controller {
        Some(config) if options.cosim => {
            let cosim = CosimOptions::lock_step(options.controller.clone(), wait, Duration::from_secs(5));
            run_two_process(s, config, file, dir, &cosim)
        }
        controller => run_scenario(s, controller, file, dir, &decompositions),
    };
    with(&runner)
}

/// `plan.json`: which study (and shard) a directory holds, written before the first run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Identity {
    name: String,
    fingerprint: String,
    shard: Option<Shard>,
    /// A controller binary of the user's (`--controller`) and the CRC-32 of its bytes: another
    /// controller is another study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    controller: Option<String>,
}

/// `points/NNNN/point.json`: what the point is, to know it again on a restart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PointFile {
    index: usize,
    base: String,
    scenario: PathBuf,
    overrides: Vec<String>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> StudyError + '_ {
    move |e| StudyError::Write { path: path.display().to_string(), message: e.to_string() }
}

/// Removes a path without following a link out of the study directory.
fn remove(path: &Path) -> Result<(), StudyError> {
    crate::rundir::remove(path).map_err(io(path))
}

/// Makes `out` this study's: new, the same study resumed, or (with `force`) emptied and begun
/// afresh.
pub(super) fn claim(out: &Path, identity: &Identity, force: bool) -> Result<(), StudyError> {
    let plan = out.join("plan.json");
    let earlier: Option<Identity> = plant::files::read_regular(&plan).ok().and_then(|t| serde_json::from_str(&t).ok());
    let entries = crate::rundir::entries(out).map_err(io(out))?;
    let same = earlier.as_ref() == Some(identity);
    if !same && !entries.is_empty() && !force {
        let what = match &earlier {
            Some(e) if e.fingerprint == identity.fingerprint && e.shard == identity.shard => {
                let name = |c: &Option<String>| c.clone().unwrap_or_else(|| "rubsim-controller".into());
                format!("was run with the controller {}, not {}", name(&e.controller), name(&identity.controller))
            }
            Some(e) if e.fingerprint == identity.fingerprint => {
                let slice = |s: Option<Shard>| s.map_or("the whole study".to_string(), |s| format!("shard {s}"));
                format!("holds {} of this study, not {}", slice(e.shard), slice(identity.shard))
            }
            Some(e) => format!("holds another study (`{}`, fingerprint {})", e.name, e.fingerprint),
            None => "holds something that is not a study".into(),
        };
        return Err(StudyError::OutDir {
            dir: out.display().to_string(),
            message: format!("{what}; give --force to replace it"),
        });
    }
    // `force` starts afresh, this study's own finished points included.
    if force {
        for entry in &entries {
            remove(entry)?;
        }
    }
    // Resume removes and refills points: never through a link to somewhere we did not create.
    let points = out.join("points");
    if points.symlink_metadata().is_ok_and(|m| !m.is_dir()) {
        return Err(StudyError::OutDir {
            dir: out.display().to_string(),
            message: format!(
                "{} is not a directory of this study (a link, or a file); a study keeps its points in its own \
                 directory: remove it, or give --force",
                points.display()
            ),
        });
    }
    plant::files::write_json(&plan, identity).map_err(io(&plan))
}

/// The record of a point finished earlier, if its description is this one's.
fn finished(dir: &Path, expected: &PointFile) -> Option<Outcome> {
    let read = |name: &str| plant::files::read_regular(&dir.join(name)).ok();
    let point: PointFile = serde_json::from_str(&read("point.json")?).ok()?;
    let record: Outcome = serde_json::from_str(&read("outcome.json")?).ok()?;
    (point == *expected && record.index == expected.index).then_some(record)
}

/// Runs one point into `dir` and records how it ended.
fn run_point(
    plan: &Plan,
    p: usize,
    dir: &Path,
    relative: PathBuf,
    runner: &Runner,
    stop: &AtomicBool,
    keep: Keep,
) -> Result<Outcome, StudyError> {
    let point = &plan.points[p];
    let file = &plan.scenarios[point.base];
    let started = Instant::now();
    let s = &plan.loaded[p];
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> anyhow::Result<RunMetrics> {
        let controller = crate::setup::controller_config(s)?;
        runner(s, controller, file, dir)
    }))
    .unwrap_or_else(|panic| {
        let message =
            panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned());
        Err(anyhow::anyhow!("the run panicked: {}", message.unwrap_or_default()))
    });
    let (status, error, metrics) = match outcome {
        Err(e) if e.downcast_ref::<Interrupted>().is_some() => {
            stop.store(true, Ordering::SeqCst);
            return Err(StudyError::Interrupted(format!("point {p}: {e}")));
        }
        Ok(m) => (Status::Complete, None, Some(m)),
        Err(e) => (Status::Failed, Some(format!("{e:#}")), None),
    };
    let record = Outcome {
        index: p,
        status,
        error,
        wall_s: started.elapsed().as_secs_f64(),
        travel: s.actuator.stroke,
        dir: relative,
        metrics,
    };
    // A failed run keeps everything it recorded, to be looked at.
    if keep == Keep::Summary && record.status == Status::Complete {
        for name in ["timeseries.csv", "sync.log"] {
            let path = dir.join(name);
            if path.exists() {
                remove(&path)?;
            }
        }
    }
    let path = dir.join("outcome.json");
    plant::files::write_json(&path, &record).map_err(io(&path))?;
    Ok(record)
}

/// Runs the study's points of `options.shard` into `out` (keeping those finished before), then
/// writes `study.csv` and `study.json`; returns the results and their table.
pub fn execute(plan: &Plan, out: &Path, options: &Options) -> Result<(StudyResults, Table), StudyError> {
    run_points(options, |runner| execute_with(plan, out, options, runner))
}

impl Identity {
    /// The identity of `plan` run as `options` say.
    pub(super) fn of(plan: &Plan, options: &Options) -> Self {
        let controller = options.controller.as_ref().map(|c| {
            let crc = std::fs::read(c).map_or(0, |bytes| crc32fast::hash(&bytes));
            format!("{} (crc {crc:08x})", c.display())
        });
        Identity {
            name: plan.spec.study.name.clone(),
            fingerprint: plan.fingerprint.clone(),
            shard: options.shard,
            controller,
        }
    }
}

/// [`execute`] with each point run by `runner`.
fn execute_with(
    plan: &Plan,
    out: &Path,
    options: &Options,
    runner: &Runner,
) -> Result<(StudyResults, Table), StudyError> {
    let _lock = crate::rundir::lock(out)?;
    claim(out, &Identity::of(plan, options), options.force)?;
    run_plan(plan, out, options, runner, 0, &plan.spec.study.name)
}

/// Runs the points of `plan` not finished before into `out` (claimed and locked by the caller)
/// and writes `study.csv` and `study.json`. Points before `earlier` belong to an earlier batch
/// of the same run (an optimiser's generations): their records are read, not reported as kept;
/// `name` labels the progress.
pub(super) fn run_plan(
    plan: &Plan,
    out: &Path,
    options: &Options,
    runner: &Runner,
    earlier: usize,
    name: &str,
) -> Result<(StudyResults, Table), StudyError> {
    let copy = out.join("study.toml");
    plant::files::write_file(&copy, plan.text.as_bytes()).map_err(io(&copy))?;
    let started = Instant::now();
    let owned: Vec<usize> = (0..plan.points.len()).filter(|&p| options.shard.is_none_or(|s| s.owns(p))).collect();
    let relative = |p: usize| PathBuf::from("points").join(format!("{p:04}"));
    let describe_point = |p: usize| {
        let point = &plan.points[p];
        PointFile {
            index: p,
            base: plan.spec.bases[point.base].label.clone(),
            scenario: plan.scenarios[point.base].clone(),
            overrides: point.overrides.clone(),
        }
    };
    // A point's directory is the study's own: a link there is not followed, to keep or to refill.
    if let Some(&p) = owned.iter().find(|&&p| out.join(relative(p)).symlink_metadata().is_ok_and(|m| !m.is_dir())) {
        return Err(StudyError::OutDir {
            dir: out.display().to_string(),
            message: format!(
                "{} is not a directory of this study (a link, or a file): remove it, or give --force",
                relative(p).display()
            ),
        });
    }
    let mut records: Vec<Option<Outcome>> =
        owned.iter().map(|&p| finished(&out.join(relative(p)), &describe_point(p))).collect();
    let todo: Vec<usize> = owned.iter().zip(&records).filter(|(_, r)| r.is_none()).map(|(&p, _)| p).collect();
    let kept = owned.iter().filter(|&&p| p >= earlier).count() - todo.len();
    let cut_off = todo.iter().filter(|&&p| out.join(relative(p)).exists()).count();
    let progress = Progress::new(options.reporting, name, todo.len(), kept, cut_off);
    // Set by the first point a signal interrupted; STOP by the signal itself.
    let stop = AtomicBool::new(false);
    let results = parallel::map(options.jobs, &todo, |&p| -> Result<Outcome, StudyError> {
        if stop.load(Ordering::SeqCst) || crate::signals::STOP.get().is_some() {
            return Err(StudyError::Interrupted(format!("point {p} not started")));
        }
        let dir = out.join(relative(p));
        remove(&dir)?;
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let path = dir.join("point.json");
        plant::files::write_json(&path, &describe_point(p)).map_err(io(&path))?;
        let record = run_point(plan, p, &dir, relative(p), runner, &stop, options.keep);
        progress.tick(record.as_ref().map_or(true, |r| r.status == Status::Failed), || {
            format!(
                "point {p} ({}{})",
                plan.spec.bases[plan.points[p].base].label,
                describe(&plan.spec, &plan.points[p])
            )
        });
        record
    });
    progress.finish();
    let mut runs_wall_s = 0.0;
    for (p, result) in todo.iter().zip(results) {
        let record = result?;
        runs_wall_s += record.wall_s;
        let slot = owned.iter().position(|q| q == p).expect("todo ⊂ owned");
        records[slot] = Some(record);
    }
    let records: Vec<Outcome> = records.into_iter().flatten().collect();
    let timing =
        Timing { jobs: options.jobs, points_run: todo.len(), wall_s: started.elapsed().as_secs_f64(), runs_wall_s };
    let results = StudyResults {
        name: plan.spec.study.name.clone(),
        fingerprint: plan.fingerprint.clone(),
        spec_text: plan.text.clone(),
        text_crc: Some(super::results::text_crc(&plan.text)),
        points: plan.points.len(),
        shard: options.shard,
        timing: Some(timing),
        records,
        drawn: plan.spec.drawn.clone(),
    };
    let table = write_results(out, &results)?;
    Ok((results, table))
}

/// Writes `study.json` and `study.csv` of `results` into `out`; returns the table.
pub fn write_results(out: &Path, results: &StudyResults) -> Result<Table, StudyError> {
    let table = Table::build(&results.spec()?, &results.records)?;
    let json = out.join("study.json");
    plant::files::write_json(&json, results).map_err(io(&json))?;
    let csv = out.join("study.csv");
    plant::files::write_file(&csv, table.csv().as_bytes()).map_err(io(&csv))?;
    Ok(table)
}
