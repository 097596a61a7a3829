//! `rubsim replay DIR/sync.log --plant | --in-process | --controller PATH`: feed one side of the
//! loop with the other side's logged messages and compare bit for bit.

use std::path::PathBuf;

use super::{check_executable, check_log};
use crate::failure::Failure;
use crate::replay::{recorded_scenario, replay_controller_binary, replay_controller_library, replay_plant};
use crate::setup;

/// Arguments of `rubsim replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run's sync.log (its scenario.toml must be beside it).
    log: PathBuf,
    /// Drive the plant open loop with the logged commands and compare its sensor frames.
    #[arg(long, conflicts_with_all = ["in_process", "controller"])]
    plant: bool,
    /// Feed the logged frames to the controller library and compare its commands.
    #[arg(long, conflicts_with = "controller")]
    in_process: bool,
    /// Feed the logged frames to this controller binary over iceoryx2 and compare its commands.
    #[arg(long)]
    controller: Option<PathBuf>,
    /// Change the replayed controller's parameters, e.g. `--set controller.f_perm=12`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

/// Replays and reports the first divergence.
pub fn run(args: Args) -> Result<(), Failure> {
    check_log(&args.log)?;
    // The log's scenario and the overrides are input: refused before anything runs.
    let (scenario_path, _) = recorded_scenario(&args.log).map_err(|e| Failure::Input(format!("{e:#}")))?;
    let s = setup::load(&scenario_path, &args.overrides)?;
    match (args.plant, args.in_process, &args.controller) {
        (false, false, None) => {
            return Err(Failure::Input(
                "say what to replay: --plant, --in-process (the controller library) or --controller PATH".into(),
            ))
        }
        (false, false, Some(b)) => check_executable("--controller", b)?,
        _ => {}
    }
    if !args.plant && setup::controller_config(&s)?.is_none() {
        return Err(Failure::Input(format!(
            "{}: the log's scenario has no controller (a passive run); replay it with --plant",
            args.log.display()
        )));
    }
    let report = match (args.plant, &args.controller) {
        (true, _) => replay_plant(&args.log, &args.overrides)?,
        (false, Some(b)) => replay_controller_binary(&args.log, b, &args.overrides)?,
        (false, None) => replay_controller_library(&args.log, &args.overrides)?,
    };
    crate::replay::report(if args.plant { "plant" } else { "controller" }, &report)?;
    Ok(())
}
