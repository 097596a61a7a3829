//! `rubsim`: run the rub experiments, check scenarios, list the rotor's modes.
//!
//! Exit codes: 0 success, 1 a run or I/O failed, 2 bad input (scenario, `--set`, arguments).

pub mod cosim;
mod figures;
mod fmu;
mod modes;
mod paper;
mod realtime_cmd;
mod replay;
mod study_cmd;

use rubsim_orchestrator::compare::Column;
use rubsim_orchestrator::robustness::Configuration;
use rubsim_orchestrator::soft_mount::{self, MountGrid};
use rubsim_orchestrator::{parallel, robustness, run, rundir, setup};

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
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
    fn load(&self) -> Result<Scenario, setup::LoadError> {
        setup::load(&self.scenario, &self.overrides)
    }
}

/// The configurations of a comparison: the stiff ring, a soft mount searched on it, and the
/// controllers.
#[derive(Debug, clap::Args)]
struct ConfigArgs {
    /// The stiff passive ring: the baseline of every reduction and verdict.
    #[arg(long, default_value = "scenarios/passive-500rpm.toml")]
    baseline: PathBuf,
    /// Active scenarios, one configuration each (repeatable).
    #[arg(long, default_values = ["scenarios/active-500rpm.toml", "scenarios/active-extended-500rpm.toml"])]
    active: Vec<PathBuf>,
    /// Soft-mount stiffnesses to search [N/m], comma-separated (default 1e4–1e6 in 1-2-5 steps).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    mount_stiffness: Vec<f64>,
    /// Soft-mount dampings to search [N s/m], comma-separated (default 200–5000).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    mount_damping: Vec<f64>,
    /// Override a value in every scenario (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
}

impl ConfigArgs {
    /// Every scenario validated with its controller section, and the grid checked: bad input
    /// fails here, once, before any run starts.
    fn check(&self) -> Result<(), Failure> {
        let baseline = setup::load(&self.baseline, &self.overrides)?;
        if baseline.mode != plant::scenario::Mode::Passive {
            return Err(Failure::Input(format!("--baseline {}: must be a passive scenario", self.baseline.display())));
        }
        for file in &self.active {
            let s = setup::load(file, &self.overrides)?;
            if s.mode != plant::scenario::Mode::Active {
                return Err(Failure::Input(format!("--active {}: must be an active scenario", file.display())));
            }
        }
        let grid = self.grid();
        for (flag, values) in [("--mount-stiffness", &grid.stiffness), ("--mount-damping", &grid.damping)] {
            if let Some(bad) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(Failure::Input(format!("{flag} contains {bad}: values must be finite and ≥ 0")));
            }
        }
        if grid.stiffness.is_empty() || grid.damping.is_empty() {
            return Err(Failure::Input("the soft-mount grid needs a stiffness and a damping at least".into()));
        }
        let mut o = self.overrides.clone();
        o.extend(soft_mount::mount_overrides(grid.stiffness[0], grid.damping[0]));
        Scenario::load(&self.baseline, &o)?;
        Ok(())
    }

    fn grid(&self) -> MountGrid {
        let default = MountGrid::default();
        let pick = |given: &Vec<f64>, default: Vec<f64>| if given.is_empty() { default } else { given.clone() };
        MountGrid {
            stiffness: pick(&self.mount_stiffness, default.stiffness),
            damping: pick(&self.mount_damping, default.damping),
        }
    }

    fn jobs(&self) -> Result<usize, Failure> {
        match self.jobs {
            Some(0) => Err(Failure::Input("--jobs = 0: must be ≥ 1".into())),
            Some(n) => Ok(n),
            None => Ok(parallel::default_jobs()),
        }
    }

    fn active_configurations(&self) -> Result<Vec<Configuration>, Failure> {
        self.active
            .iter()
            .map(|file| {
                let s = Scenario::load(file, &self.overrides)?;
                Ok(Configuration { label: s.name, file: file.clone(), overrides: Vec::new() })
            })
            .collect()
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate a scenario and write DIR/summary.json and DIR/timeseries.csv.
    Run {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Output directory (created if missing; an earlier run in it is refused without --force).
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier run in the output directory.
        #[arg(long)]
        force: bool,
        /// Run the controller library inside the plant's process (same A/B timing) instead of
        /// the two processes.
        #[arg(long, conflicts_with = "controller")]
        in_process: bool,
        /// Controller binary to run instead of rubsim-controller (README: the controller contract).
        #[arg(long)]
        controller: Option<PathBuf>,
        /// How plant and controller wait for each other: spin, block or hybrid.
        #[arg(long, value_enum, default_value_t = protocol::ipc::WaitMode::Hybrid)]
        wait: protocol::ipc::WaitMode,
        /// Seconds without an answer after which a process counts as hung.
        #[arg(long, default_value = "5", value_parser = protocol::ipc::parse_peer_timeout)]
        peer_timeout: std::time::Duration,
        #[command(flatten)]
        realtime: realtime_cmd::RealtimeArgs,
    },
    /// The paper's experiment: the stiff ring, the best soft mount of a search, and every
    /// controller (plant and controller as two processes) on the reference rig; the table with
    /// every reduction against the stiff ring and the soft mount; the figures and the Campbell
    /// diagram, into DIR.
    Paper {
        #[command(flatten)]
        configs: ConfigArgs,
        /// Replace an earlier experiment in the output directory.
        #[arg(long)]
        force: bool,
        /// The run-up pair, passive and active scenario (the paper's outlook: a resonance passed).
        #[arg(long, num_args = 2, value_names = ["PASSIVE", "ACTIVE"],
              default_values = ["scenarios/run-up-passive.toml", "scenarios/run-up-active.toml"])]
        run_up: Vec<PathBuf>,
        /// The coast-down pair, passive and active scenario.
        #[arg(long, num_args = 2, value_names = ["PASSIVE", "ACTIVE"],
              default_values = ["scenarios/coast-down-passive.toml", "scenarios/coast-down-active.toml"])]
        coast_down: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compare runs of one operating point side by side: the passive baselines first (the first
    /// is the reference), then the others; every reduction against every baseline.
    Compare {
        /// Run directories, passive baselines first.
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Where to write the comparison as JSON (default: LAST_DIR/comparison.json).
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// The robustness map (F_u × μ of studies/robustness-map.toml) for every configuration: the stiff ring, the
    /// best soft mount and the controllers, each judged at every point by the paper's criteria.
    Robustness {
        #[command(flatten)]
        configs: ConfigArgs,
        /// The study file whose conditions (unbalance.force × contact.mu) are the map.
        #[arg(long, default_value = "studies/robustness-map.toml")]
        map: PathBuf,
        /// Use this soft mount, `K,C` [N/m, N s/m], instead of searching for the best.
        #[arg(long, value_delimiter = ',', value_name = "K,C", allow_negative_numbers = true)]
        mount: Option<Vec<f64>>,
        /// Output directory: one run directory per configuration and point, and robustness.json.
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier map in the output directory.
        #[arg(long)]
        force: bool,
    },
    /// A design study (docs/studies.md): run a study file's points (`rubsim study SPEC --out DIR`),
    /// list the best designs of a finished one (`rubsim study DIR --best`), or merge the shards of
    /// one (`rubsim study merge DIR… --out DIR`).
    Study(study_cmd::StudyArgs),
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
    /// Export the plant as an FMI 3.0 Co-Simulation FMU for another tool's master (docs/fmu.md).
    Fmu {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// The archive to write, e.g. plant.fmu.
        #[arg(long)]
        out: PathBuf,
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
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        speeds: Vec<f64>,
        /// Highest frequency listed [Hz].
        #[arg(long, default_value_t = 1000.0, allow_negative_numbers = true)]
        max_hz: f64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Also draw the Campbell diagram (0 to --max-rpm, frequencies up to 120 Hz) into this SVG file.
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Highest spin speed of the Campbell diagram [rpm].
        #[arg(long, default_value_t = 3500.0, requires = "plot", allow_negative_numbers = true)]
        max_rpm: f64,
    },
    /// Print the shared-memory payloads' layouts (sizes, field offsets, iceoryx2 type names) and
    /// the protocol version as JSON, for a peer in another language to check its own against.
    #[command(hide = true)]
    ProtocolLayouts,
}

/// A file that must be a program this user may run.
fn check_executable(flag: &str, path: &std::path::Path) -> Result<(), Failure> {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::metadata(path) {
        Err(e) => Err(Failure::Input(format!("{flag} {}: {e}", path.display()))),
        Ok(m) if !m.is_file() => Err(Failure::Input(format!("{flag} {}: not a file", path.display()))),
        Ok(m) if m.permissions().mode() & 0o111 == 0 => {
            Err(Failure::Input(format!("{flag} {}: not executable (chmod +x it)", path.display())))
        }
        Ok(_) => Ok(()),
    }
}

/// A file the user gave as a sync log: it must be one, of this protocol version (bad input, exit 2,
/// otherwise); damage further in is the replay's or the export's to report.
fn check_log(path: &std::path::Path) -> Result<(), Failure> {
    let file = std::fs::File::open(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Err(Failure::Input(format!("{}: not a file", path.display())));
    }
    protocol::sync_log::LogReader::new(std::io::BufReader::new(file))
        .map(|_| ())
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

/// Says on stderr when a run will write more than a gigabyte of time series.
fn warn_about_size(s: &Scenario) {
    // About 200 bytes per row of timeseries.csv and 130 per record of sync.log.
    let bytes = s.periods() as f64 * 330.0;
    if bytes > 1e9 {
        eprintln!(
            "warning: timing.t_end = {} s writes about {:.1} GB of timeseries.csv and sync.log",
            s.timing.t_end,
            bytes / 1e9
        );
    }
}

/// A failure with its exit code.
#[derive(Debug, thiserror::Error)]
pub(crate) enum Failure {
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

impl From<setup::LoadError> for Failure {
    fn from(e: setup::LoadError) -> Self {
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
        Command::Run { scenario, out, force, in_process, controller: binary, wait, peer_timeout, realtime } => {
            let s = scenario.load()?;
            let controller = setup::controller_config(&s)?;
            if realtime.realtime && controller.is_none() {
                return Err(Failure::Input(format!(
                    "--realtime: `{}` is a passive scenario; a real-time run paces a controller process, and a \
                     passive ring has none",
                    scenario.scenario.display()
                )));
            }
            if let Some(b) = &binary {
                if controller.is_none() {
                    return Err(Failure::Input(format!(
                        "--controller {}: `{}` is a passive scenario, it has no controller",
                        b.display(),
                        scenario.scenario.display()
                    )));
                }
                check_executable("--controller", b)?;
            }
            warn_about_size(&s);
            let _claim = rundir::claim(&out, force).map_err(|e| Failure::Input(e.to_string()))?;
            let metrics = match controller {
                // A passive ring has no controller: the plant runs alone.
                Some(config) if !in_process => {
                    let options = cosim::CosimOptions {
                        pin: !realtime.no_pin,
                        plant_args: realtime.plant_args(),
                        ..cosim::CosimOptions::lock_step(binary, wait, peer_timeout)
                    };
                    let outcome = cosim::run_two_process(&s, config, &scenario.scenario, &out, &options);
                    let summary = plant::record::Summary::read(&out).ok();
                    if let Some(r) = summary.as_ref().and_then(|x| x.realtime.as_ref()) {
                        // The report must not hide why a run failed.
                        if let Err(e) = realtime_cmd::report(r, &out) {
                            eprintln!("warning: {e:#}");
                        }
                    }
                    if let Some(summary) = &summary {
                        cosim::report_pace(summary);
                    }
                    outcome?
                }
                controller => {
                    rubsim_orchestrator::signals::watch_stop();
                    run::run(&s, controller, &scenario.scenario, &out, &Default::default())?
                }
            };
            run::report(&s, &metrics, &out);
        }
        Command::Paper { configs, force, run_up, coast_down, out } => {
            configs.check()?;
            let jobs = configs.jobs()?;
            let active = configs.active_configurations()?;
            let mut pairs = Vec::new();
            for (name, files) in [("run-up", run_up), ("coast-down", coast_down)] {
                let modes = [plant::scenario::Mode::Passive, plant::scenario::Mode::Active];
                for (file, mode) in files.iter().zip(modes) {
                    if setup::load(file, &configs.overrides)?.mode != mode {
                        return Err(Failure::Input(format!("--{name} {}: must be a {mode} scenario", file.display())));
                    }
                }
                pairs.push(paper::SpeedPair { name, passive: files[0].clone(), active: files[1].clone() });
            }
            let _claim = rundir::claim(&out, force).map_err(|e| Failure::Input(e.to_string()))?;
            rubsim_orchestrator::signals::watch_stop();
            paper::paper(&configs.baseline, &active, &configs.grid(), &pairs, &configs.overrides, jobs, &out)?;
        }
        Command::Robustness { configs, map, mount, out, force } => {
            configs.check()?;
            let map = robustness::Map::from_study(&map).map_err(|e| Failure::Input(e.to_string()))?;
            let jobs = configs.jobs()?;
            let stiff =
                Configuration { label: "stiff ring".into(), file: configs.baseline.clone(), overrides: Vec::new() };
            let mounts: Vec<(f64, f64)> = match mount.as_deref() {
                Some(&[k, c]) => {
                    let mut o = configs.overrides.clone();
                    o.extend(soft_mount::mount_overrides(k, c));
                    Scenario::load(&configs.baseline, &o)?;
                    vec![(k, c)]
                }
                Some(other) => {
                    return Err(Failure::Input(format!(
                        "--mount {other:?}: give the stiffness and the damping, `K,C` [N/m, N s/m]"
                    )))
                }
                None => {
                    let grid = configs.grid();
                    grid.stiffness.iter().flat_map(|&k| grid.damping.iter().map(move |&c| (k, c))).collect()
                }
            };
            let active = configs.active_configurations()?;
            let _claim = rundir::claim(&out, force).map_err(|e| Failure::Input(e.to_string()))?;
            println!("running {} configurations at {} points …", 1 + mounts.len() + active.len(), map.points());
            rubsim_orchestrator::signals::watch_stop();
            let study = robustness::study(&map, &stiff, &mounts, &active, &configs.overrides, &out, jobs);
            // The points the signal stopped or kept from starting are no outcome of the map.
            rubsim_orchestrator::signals::check("robustness.json was written").map_err(anyhow::Error::from)?;
            study.print();
            plant::files::write_json(&out.join("robustness.json"), &study).map_err(anyhow::Error::from)?;
            println!("-> {}", out.join("robustness.json").display());
        }
        Command::Study(args) => study_cmd::dispatch(args)?,
        Command::Replay { log, plant, in_process, controller: binary, overrides } => {
            check_log(&log)?;
            // The log's scenario and the overrides are input: refused before anything runs.
            let (scenario_path, _) = replay::recorded_scenario(&log).map_err(|e| Failure::Input(format!("{e:#}")))?;
            setup::load(&scenario_path, &overrides)?;
            let report = match (plant, in_process, &binary) {
                (true, _, _) => replay::replay_plant(&log, &overrides)?,
                (false, true, _) => replay::replay_controller_library(&log, &overrides)?,
                (false, false, Some(b)) => {
                    check_executable("--controller", b)?;
                    replay::replay_controller_binary(&log, b, &overrides)?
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
        Command::Log { log, csv: _, out } => {
            check_log(&log)?;
            match out {
                Some(path) => {
                    let file = std::fs::File::create(&path)
                        .map_err(|e| Failure::Input(format!("--out {}: {e}", path.display())))?;
                    replay::export_csv(&log, &mut std::io::BufWriter::new(file))?;
                }
                None => replay::export_csv(&log, &mut std::io::stdout().lock())?,
            }
        }
        Command::Compare { dirs, json } => {
            let json = json.unwrap_or_else(|| dirs[dirs.len() - 1].join("comparison.json"));
            // The directories are the user's input: a missing, failed or foreign run is bad input.
            let columns = Column::read_all(&dirs).map_err(|e| Failure::Input(e.to_string()))?;
            let comparison = rubsim_orchestrator::compare::compare(&columns);
            comparison.print();
            plant::files::write_json(&json, &comparison).map_err(anyhow::Error::from)?;
            println!("-> {}", json.display());
        }
        Command::Fmu { scenario, out } => {
            let s = scenario.load()?;
            fmu::write_fmu(&s, &setup::resolved(&s)?.to_toml(), &fmu::built_library()?, &out)?;
            println!("-> {}", out.display());
        }
        Command::Check { scenario, print } => {
            let s = scenario.load()?;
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
        Command::Modes { scenario, speeds, max_hz, json, plot, max_rpm } => {
            let s = scenario.load()?;
            if !(max_hz.is_finite() && max_hz > 0.0) {
                return Err(Failure::Input(format!("--max-hz = {max_hz}: must be a finite number > 0")));
            }
            if let Some(bad) = speeds.iter().find(|v| !v.is_finite()) {
                return Err(Failure::Input(format!("--speeds contains {bad}: speeds must be finite rpm")));
            }
            let speeds = if speeds.is_empty() { vec![0.0, s.spin.speed_rpm] } else { speeds };
            if !(max_rpm.is_finite() && max_rpm > 0.0) {
                return Err(Failure::Input(format!("--max-rpm = {max_rpm}: must be a finite number > 0")));
            }
            modes::print(&s, &speeds, max_hz, json)?;
            if let Some(path) = plot {
                let range = modes::CampbellRange { max_rpm, ..modes::CampbellRange::default() };
                modes::campbell(&s, &range)?
                    .write(&path)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                if !json {
                    println!("-> {}", path.display());
                }
            }
        }
        Command::ProtocolLayouts => {
            let json = serde_json::to_string_pretty(&protocol::layout::all()).context("the layouts serialise")?;
            println!("{json}");
        }
    }
    Ok(())
}
