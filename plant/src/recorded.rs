//! A run from start to end with its files: the one path of the in-process mode and of the
//! `rubsim-plant` process. Builds the rig, creates the run's records, connects the controller,
//! runs every period and records it, and writes `summary.json` whatever stopped the run.

use crate::closed_loop::{run_closed_loop_until, StopRequest};
use crate::files::write_file;
use crate::link::ControllerLink;
use crate::record::{Recorder, Summary, Writing};
use crate::rig::{Rig, RigParameters};
use crate::scenario::Scenario;
use crate::timestepping::Decompositions;

/// Why a recorded run stopped, and what it left.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// The rig cannot be built from the scenario; nothing was recorded.
    #[error("cannot build the rig: {0}")]
    Rig(#[from] crate::rig::RigError),
    /// The run's files cannot be created in the output directory, before the run starts.
    #[error("cannot create the run's files in {dir}: {source}")]
    Create {
        /// The output directory.
        dir: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The run's files cannot be completed after the run (the time series flushed, `summary.json` written).
    #[error("cannot write the run's files in {dir}: {source}")]
    Finish {
        /// The output directory.
        dir: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The run stopped early; its files hold every period recorded and the summary says why.
    #[error("{error}; records kept in {dir}")]
    Stopped {
        /// The output directory holding the records.
        dir: String,
        /// Why the run stopped: the controller could not connect, or the loop's
        /// [`crate::closed_loop::RunError`].
        error: String,
        /// The summary written for the partial run (status failed, with `error`).
        summary: Box<Summary>,
    },
}

/// Where a recorded run writes its files and what they say of it.
#[derive(Debug, Clone, Copy)]
pub struct RunFiles<'a> {
    /// The output directory.
    pub out: &'a std::path::Path,
    /// The fully resolved scenario text: `out/scenario.toml`, hashed into the log's header.
    pub resolved: &'a str,
    /// `out/scenario.toml` holds `resolved` already (the orchestrator wrote it for the plant
    /// process to read): it is not written again.
    pub scenario_written: bool,
    /// The scenario file, as `summary.json` names it.
    pub scenario_file: &'a std::path::Path,
    /// Where the controller ran: "in-process", or "two-process SERVICE_PREFIX".
    pub transport: &'a str,
    /// On which thread the records are written.
    pub writing: Writing,
    /// Where the rig's build takes a decomposition made before for the same rotor block (a
    /// study's runs), and leaves its own.
    pub decompositions: &'a Decompositions,
}

/// A run from start to end, the one path of the in-process mode and of the `rubsim-plant`
/// process: builds the rig, creates the run's `files`, connects the controller, runs every
/// period and records it, and writes `summary.json` whatever stopped the run. The run stops
/// after the period in which `stop` was set (a signal its caller caught).
pub fn run_recorded<C: ControllerLink>(
    s: &Scenario,
    files: &RunFiles,
    connect: impl FnOnce() -> Result<C, C::Error>,
    stop: &StopRequest,
) -> Result<Summary, RunFailure> {
    let drive = |rig: &mut Rig, link: &mut C, recorder: &mut Recorder| {
        let outcome = run_closed_loop_until(rig, s.periods(), link, &mut *recorder, stop);
        recorder.attach_transport(link.transport());
        outcome.err().map(|e| e.to_string())
    };
    record_run(s, files, connect, drive)
}

/// The frame of every recorded run: `drive` runs the periods into the recorder and returns why
/// it stopped early, if it did.
pub(crate) fn record_run<C: ControllerLink>(
    s: &Scenario,
    files: &RunFiles,
    connect: impl FnOnce() -> Result<C, C::Error>,
    drive: impl FnOnce(&mut Rig, &mut C, &mut Recorder) -> Option<String>,
) -> Result<Summary, RunFailure> {
    let out = files.out;
    let dir = || out.display().to_string();
    let mut rig = Rig::with_decompositions(&RigParameters::of(s), files.decompositions)?;
    let create = || -> std::io::Result<Recorder> {
        std::fs::create_dir_all(out)?;
        if !files.scenario_written {
            write_file(&out.join("scenario.toml"), files.resolved.as_bytes())?;
        }
        Recorder::create(out, s, files.resolved, files.writing, &rig)
    };
    let mut recorder = create().map_err(|source| RunFailure::Create { dir: dir(), source })?;
    let error = match connect() {
        Err(e) => Some(e.to_string()),
        Ok(mut link) => drive(&mut rig, &mut link, &mut recorder),
    };
    let summary = recorder
        .finish(out, s, files.scenario_file, files.transport, &rig, error)
        .map_err(|source| RunFailure::Finish { dir: dir(), source })?;
    match summary.error.clone() {
        None => Ok(summary),
        Some(error) => Err(RunFailure::Stopped { dir: dir(), error, summary: Box::new(summary) }),
    }
}
