//! `rubsim`: run the rub experiments, check scenarios, list the rotor's modes.
//!
//! Exit codes: 0 success, 1 a run or I/O failed, 2 bad input (scenario, `--set`, arguments).

mod compare;
pub mod cosim;
mod figures;
mod modes;
mod paper;
mod replay;
mod robustness;
mod run;

use rubsim_orchestrator::setup;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use plant::scenario::{Scenario, ScenarioError};

/// Co-simulation of a rotor rubbing in an active auxiliary bearing.
#[derive(Debug, Parser)]
#[command(name = "rubsim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by every command that reads a scenario.
#[derive(Debug, clap::Args)]
struct ScenarioArgs {
    /// Scenario file (TOML, SI units).
    scenario: PathBuf,
    /// Override a value: dotted key and TOML value, e.g. `--set ring.clearance=1e-3`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl ScenarioArgs {
    fn load(&self) -> Result<Scenario, ScenarioError> {
        Scenario::load(&self.scenario, &self.overrides)
    }
}

/// The passive and the active scenario of one comparison.
#[derive(Debug, clap::Args)]
struct PairArgs {
    /// Passive scenario.
    #[arg(long, default_value = "scenarios/passive-500rpm.toml")]
    passive: PathBuf,
    /// Active scenario.
    #[arg(long, default_value = "scenarios/active-500rpm.toml")]
    active: PathBuf,
    /// Override a value in both scenarios (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl PairArgs {
    /// Both scenarios, validated with their controller sections: bad input fails here, once,
    /// before any run starts.
    fn load(&self) -> Result<(Scenario, Scenario), Failure> {
        let passive = Scenario::load(&self.passive, &self.overrides)?;
        let active = Scenario::load(&self.active, &self.overrides)?;
        for s in [&passive, &active] {
            setup::controller_config(s)?;
        }
        Ok((passive, active))
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a scenario and write DIR/summary.json and DIR/timeseries.csv.
    Run {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Run the controller library inside the plant's process (same A/B timing) instead of
        /// the two processes.
        #[arg(long, conflicts_with = "controller")]
        in_process: bool,
        /// Controller binary to run instead of rubsim-controller (README: the controller contract).
        #[arg(long)]
        controller: Option<PathBuf>,
        /// How plant and controller wait for each other: spin, block or hybrid.
        #[arg(long, default_value = "hybrid")]
        wait: String,
        /// Seconds without an answer after which a process counts as hung.
        #[arg(long, default_value_t = 5.0)]
        peer_timeout: f64,
    },
    /// The paper's experiment: the passive and the active run of the reference rig (plant and
    /// controller as two processes), their comparison, and the figures, into DIR.
    Paper {
        #[command(flatten)]
        pair: PairArgs,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compare a passive and an active run: peak and RMS contact force, deflections, whirl.
    Compare {
        /// Output directory of the passive run.
        passive: PathBuf,
        /// Output directory of the active run.
        active: PathBuf,
        /// Where to write the comparison as JSON (default: ACTIVE/comparison.json).
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// The robustness map of RIG.md: F_u 10–40 N × μ 0.2–0.5, passive and active, judged by
    /// the paper's criteria.
    Robustness {
        #[command(flatten)]
        pair: PairArgs,
        /// Output directory: one run directory per point, and robustness.json.
        #[arg(long)]
        out: PathBuf,
        /// Runs at once.
        #[arg(long, default_value_t = 2)]
        jobs: usize,
    },
    /// Replay a sync log: feed one side of the loop with the other side's logged messages and
    /// compare bit for bit; reports the first divergence.
    Replay {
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
    },
    /// Export a sync log.
    Log {
        /// The sync.log.
        log: PathBuf,
        /// As CSV (the only format so far).
        #[arg(long, required = true)]
        csv: bool,
        /// Write to this file instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Validate a scenario without running it.
    Check {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Print the fully resolved scenario (defaults filled in) as TOML.
        #[arg(long)]
        print: bool,
    },
    /// Damped natural frequencies with whirl direction, aux node free and pinned.
    Modes {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Speeds [rpm], comma-separated (default: 0 and the scenario's speed).
        #[arg(long, value_delimiter = ',')]
        speeds: Vec<f64>,
        /// Highest frequency listed [Hz].
        #[arg(long, default_value_t = 1000.0)]
        max_hz: f64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// A failure with its exit code.
#[derive(Debug, thiserror::Error)]
enum Failure {
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Run(#[from] anyhow::Error),
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<controller::ParameterError> for Failure {
    fn from(e: controller::ParameterError) -> Self {
        Failure::Input(e.to_string())
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn dispatch(command: Command) -> Result<(), Failure> {
    match command {
        Command::Run { scenario, out, in_process, controller: binary, wait, peer_timeout } => {
            let s = scenario.load()?;
            let controller = setup::controller_config(&s)?;
            wait.parse::<protocol::ipc::WaitMode>().map_err(|e| Failure::Input(format!("--wait {e}")))?;
            if !(peer_timeout.is_finite() && peer_timeout > 0.0) {
                return Err(Failure::Input(format!(
                    "--peer-timeout = {peer_timeout}: must be a finite number of seconds > 0"
                )));
            }
            if let Some(b) = &binary {
                if !b.is_file() {
                    return Err(Failure::Input(format!("--controller {}: no such file", b.display())));
                }
            }
            let metrics = match controller {
                // A passive ring has no controller: the plant runs alone.
                Some(config) if !in_process => {
                    let options = cosim::CosimOptions { controller: binary, wait, peer_timeout };
                    cosim::run_two_process(&s, config, &scenario.scenario, &out, &options)?
                }
                controller => run::run(&s, controller, &scenario.scenario, &out)?,
            };
            run::report(&s, &metrics, &out);
        }
        Command::Paper { pair, out } => {
            let (p, a) = pair.load()?;
            paper::paper(&p, &a, &pair.passive, &pair.active, &out)?;
        }
        Command::Robustness { pair, out, jobs } => {
            pair.load()?;
            robustness::robustness(&pair.passive, &pair.active, &pair.overrides, &out, jobs)?;
        }
        Command::Replay { log, plant, in_process, controller: binary, overrides } => {
            if !log.is_file() {
                return Err(Failure::Input(format!("{}: no such sync log", log.display())));
            }
            let report = match (plant, in_process, &binary) {
                (true, _, _) => replay::replay_plant(&log)?,
                (false, true, _) => replay::replay_controller_library(&log, &overrides)?,
                (false, false, Some(b)) if b.is_file() => replay::replay_controller_binary(&log, b, &overrides)?,
                (false, false, Some(b)) => {
                    return Err(Failure::Input(format!("--controller {}: no such file", b.display())))
                }
                (false, false, None) => {
                    return Err(Failure::Input(
                        "say what to replay: --plant, --in-process (the controller library) or --controller PATH"
                            .into(),
                    ))
                }
            };
            replay::report(if plant { "plant" } else { "controller" }, &report)?;
        }
        Command::Log { log, csv: _, out } => match out {
            Some(path) => {
                let mut file = std::io::BufWriter::new(std::fs::File::create(&path).map_err(anyhow::Error::from)?);
                replay::export_csv(&log, &mut file)?;
            }
            None => replay::export_csv(&log, &mut std::io::stdout().lock())?,
        },
        Command::Compare { passive, active, json } => {
            let json = json.unwrap_or_else(|| active.join("comparison.json"));
            // Both directories are the user's input: a missing or foreign summary is bad input.
            compare::compare(&passive, &active, &json).map_err(|e| Failure::Input(format!("{e:#}")))?;
        }
        Command::Check { scenario, print } => {
            let s = scenario.load()?;
            setup::controller_config(&s)?;
            if print {
                print!("{}", setup::resolved(&s)?.to_toml());
            } else {
                println!(
                    "ok: `{}` ({:?}), {} controller periods of {} s, {} plant steps each",
                    s.name,
                    s.mode,
                    s.periods(),
                    s.timing.dt_controller,
                    s.steps_per_period()
                );
            }
        }
        Command::Modes { scenario, speeds, max_hz, json } => {
            let s = scenario.load()?;
            if !(max_hz.is_finite() && max_hz > 0.0) {
                return Err(Failure::Input(format!("--max-hz = {max_hz}: must be a finite number > 0")));
            }
            if let Some(bad) = speeds.iter().find(|v| !v.is_finite()) {
                return Err(Failure::Input(format!("--speeds contains {bad}: speeds must be finite rpm")));
            }
            let speeds = if speeds.is_empty() { vec![0.0, s.spin.speed_rpm] } else { speeds };
            modes::print(&s, &speeds, max_hz, json)?;
        }
    }
    Ok(())
}
