//! A run in this process: the plant with the controller library called at every period (or no
//! controller for a passive ring), recorded and summarised; the same files as two processes.

use std::path::Path;

use crate::setup;
use crate::signals::{self, Interrupted, STOP};
use controller::{ControllerConfig, ControllerState};
use plant::link::{passive, Computed};
use plant::metrics::RunMetrics;
use plant::record::Writing;
use plant::recorded::{run_recorded, RunFailure, RunFiles};
use plant::scenario::Scenario;
use plant::timestepping::Decompositions;

/// Runs a scenario into `out`, with the controller library called in this process if there is
/// one; the files hold everything recorded even if the run fails. Once a signal set
/// [`signals::STOP`] (a command that called [`signals::watch_stop`]), the run stops after its
/// period with its files flushed and its summary written, or does not start: [`Interrupted`].
///
/// The rig's build takes the rotor block's decomposition from `decompositions` if it was made
/// there for the same map: the runs of one study share one.
pub fn run_scenario(
    s: &Scenario,
    controller: Option<ControllerConfig>,
    scenario_file: &Path,
    out: &Path,
    decompositions: &Decompositions,
) -> anyhow::Result<RunMetrics> {
    // The runs of a parallel map take a core each; a run alone leaves the writer one to spare.
    let writing = Writing::beside(crate::parallel::running());
    run_scenario_writing(s, controller, scenario_file, out, writing, decompositions)
}

/// [`run_scenario`] with its records written as `writing` says (the benchmark compares the two).
pub fn run_scenario_writing(
    s: &Scenario,
    controller: Option<ControllerConfig>,
    scenario_file: &Path,
    out: &Path,
    writing: Writing,
    decompositions: &Decompositions,
) -> anyhow::Result<RunMetrics> {
    signals::check("the run started")?;
    let resolved = setup::resolved(s)?.to_toml();
    let files = RunFiles {
        out,
        resolved: &resolved,
        scenario_written: false,
        scenario_file,
        transport: "in-process",
        writing,
        decompositions,
    };
    let summary = match controller {
        Some(config) => {
            let mut state = ControllerState::default();
            let link = Computed::new(move |frame: &protocol::SensorFrame| {
                let (next, command, _) = config.step(&state, frame);
                state = next;
                command
            });
            run_recorded(s, &files, || Ok(link), &STOP)
        }
        None => run_recorded(s, &files, || Ok(passive()), &STOP),
    };
    match summary {
        Ok(summary) => Ok(summary.metrics),
        Err(e @ RunFailure::Stopped { .. }) if STOP.get().is_some() => Err(Interrupted(e.to_string()).into()),
        Err(e) => Err(e.into()),
    }
}
