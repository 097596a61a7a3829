//! `rubsim`: run the rub experiments, check scenarios, list the rotor's modes. Each command is a
//! module of `rubsim_orchestrator::commands`; this parses the command line and calls it.
//!
//! Exit codes: 0 success, 1 a run or I/O failed, 2 bad input (scenario, `--set`, arguments).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rubsim_orchestrator::commands;

/// Co-simulation of a rotor rubbing in an active auxiliary bearing.
#[derive(Debug, Parser)]
#[command(name = "rubsim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a scenario and write DIR/summary.json and DIR/timeseries.csv.
    Run(commands::run::Args),
    /// The paper's experiment: the stiff ring, the strongest soft mount of the map study's grid,
    /// and every controller (plant and controller as two processes) on the reference rig; the
    /// table with every reduction against the stiff ring and the soft mount; the figures and the
    /// Campbell diagram, into DIR.
    Paper(commands::paper::Args),
    /// Compare runs of one operating point side by side: the passive baselines first (the first
    /// is the reference), then the others; every reduction against every baseline.
    Compare(commands::compare::Args),
    /// The robustness map (studies/robustness-map.toml) for every configuration: the stiff ring,
    /// the strongest soft mount and the controllers, each judged at every point by the paper's
    /// criteria.
    Robustness(commands::robustness::Args),
    /// A design study (docs/studies.md): run a study file's points (`rubsim study SPEC --out DIR`),
    /// list the best designs of a finished one (`rubsim study DIR --best`), or merge the shards of
    /// one (`rubsim study merge DIR… --out DIR`).
    Study(commands::study::Args),
    /// Replay a sync log: feed one side of the loop with the other side's logged messages and
    /// compare bit for bit; reports the first divergence.
    Replay(commands::replay::Args),
    /// Export a sync log.
    Log(commands::log::Args),
    /// Export the plant as an FMI 3.0 Co-Simulation FMU for another tool's master (docs/fmu.md).
    Fmu(commands::fmu::Args),
    /// Fit scenario keys to a measured run (docs/calibration.md), with their uncertainties and
    /// a calibrated scenario; or, with --synthesize, make a measured file from a recorded run.
    Calibrate(commands::calibrate::Args),
    /// Validate a scenario without running it.
    Check(commands::check::Args),
    /// Damped natural frequencies with whirl direction, aux node free and pinned.
    Modes(commands::modes::Args),
    /// Print the shared-memory payloads' layouts (sizes, field offsets, iceoryx2 type names) and
    /// the protocol version as JSON, for a peer in another language to check its own against.
    #[command(hide = true)]
    ProtocolLayouts,
}

/// The default action of SIGPIPE, ending the process quietly as other Unix tools do when their
/// reader goes (`rubsim study DIR --best | head`): Rust ignores it, and the next print then
/// panics. Only for the commands that just print; a run keeps writing its records.
fn quiet_on_a_closed_pipe() {
    // SAFETY: signal(2) restores a default disposition; no handler of ours is involved.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    let command = Cli::parse().command;
    let prints_only = match &command {
        Command::Compare(_) | Command::Log(_) | Command::Check(_) | Command::Modes(_) => true,
        Command::ProtocolLayouts => true,
        Command::Study(args) => args.best_only(),
        _ => false,
    };
    if prints_only {
        quiet_on_a_closed_pipe();
    }
    let outcome = match command {
        Command::Run(args) => commands::run::run(args),
        Command::Paper(args) => commands::paper::run(args),
        Command::Compare(args) => commands::compare::run(args),
        Command::Robustness(args) => commands::robustness::run(args),
        Command::Study(args) => commands::study::run(args),
        Command::Replay(args) => commands::replay::run(args),
        Command::Log(args) => commands::log::run(args),
        Command::Fmu(args) => commands::fmu::run(args),
        Command::Calibrate(args) => commands::calibrate::run(args),
        Command::Check(args) => commands::check::run(args),
        Command::Modes(args) => commands::modes::run(args),
        Command::ProtocolLayouts => commands::protocol_layouts::run(),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {}", failure.message());
            failure.exit_code()
        }
    }
}
