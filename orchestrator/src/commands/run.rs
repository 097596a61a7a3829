//! `rubsim run SCENARIO --out DIR`: simulate; an active scenario as two processes (or with
//! `--in-process` as a library call with the same A/B timing), a passive one in this process;
//! `--realtime` paces the plant to the wall clock (docs/realtime.md).

use std::path::PathBuf;
use std::time::Duration;

use plant::pacing::MissPolicy;
use plant::record::Summary;
use plant::scenario::Scenario;
use protocol::ipc::WaitMode;

use super::{check_executable, ScenarioArgs};
use crate::cosim::{report_pace, run_two_process, CosimOptions};
use crate::failure::Failure;
use crate::in_process::run_scenario;
use crate::{realtime_report, report, rundir, setup, signals};

/// Arguments of `rubsim run`.
#[derive(Debug, clap::Args)]
pub struct Args {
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
    #[arg(long, value_enum, default_value_t = WaitMode::Hybrid)]
    wait: WaitMode,
    /// Seconds without an answer after which a process counts as hung.
    #[arg(long, default_value = "5", value_parser = protocol::ipc::parse_peer_timeout)]
    peer_timeout: Duration,
    #[command(flatten)]
    realtime: RealtimeArgs,
}

/// The real-time options of `rubsim run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RealtimeArgs {
    /// Pace the plant to the wall clock, one controller period ΔtC per period, as a
    /// hardware-in-the-loop stand-in (docs/realtime.md; needs the controller as a process).
    #[arg(long, conflicts_with = "in_process")]
    pub realtime: bool,
    /// Real-time: when a command misses its deadline, hold the last one and count the miss, or
    /// stop the run with an error naming the period.
    #[arg(long, value_enum, default_value_t = MissPolicy::Hold, requires = "realtime")]
    pub miss: MissPolicy,
    /// Real-time: run the plant under SCHED_FIFO at this priority (1–99) if the system permits.
    #[arg(long, requires = "realtime", value_parser = clap::value_parser!(i32).range(1..=99))]
    pub fifo_priority: Option<i32>,
    /// Real-time: lock the plant's memory (mlockall) if the system permits.
    #[arg(long, requires = "realtime")]
    pub mlock: bool,
    /// Do not pin the plant and the controller to cores 0 and 1.
    #[arg(long)]
    pub no_pin: bool,
}

impl RealtimeArgs {
    /// The plant process's arguments for these options.
    pub fn plant_args(&self) -> Vec<String> {
        if !self.realtime {
            return Vec::new();
        }
        let mut a = vec!["--realtime".to_string(), "--miss".into(), self.miss.name().into()];
        if let Some(p) = self.fifo_priority {
            a.extend(["--fifo-priority".into(), p.to_string()]);
        }
        if self.mlock {
            a.push("--mlock".into());
        }
        a
    }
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

/// Runs the scenario into `--out` and prints the run's line.
pub fn run(args: Args) -> Result<(), Failure> {
    let s = args.scenario.load()?;
    let file = &args.scenario.scenario;
    let controller = setup::controller_config(&s)?;
    if args.realtime.realtime && controller.is_none() {
        return Err(Failure::Input(format!(
            "--realtime: `{}` is a passive scenario; a real-time run paces a controller process, and a passive \
             ring has none",
            file.display()
        )));
    }
    if let Some(b) = &args.controller {
        if controller.is_none() {
            return Err(Failure::Input(format!(
                "--controller {}: `{}` is a passive scenario, it has no controller",
                b.display(),
                file.display()
            )));
        }
        check_executable("--controller", b)?;
    }
    warn_about_size(&s);
    let out = &args.out;
    let _claim = rundir::claim(out, args.force).map_err(Failure::input)?;
    let metrics = match controller {
        // A passive ring has no controller: the plant runs alone.
        Some(config) if !args.in_process => {
            let options = CosimOptions {
                pin: !args.realtime.no_pin,
                plant_args: args.realtime.plant_args(),
                ..CosimOptions::lock_step(args.controller.clone(), args.wait, args.peer_timeout)
            };
            let outcome = run_two_process(&s, config, file, out, &options);
            let summary = Summary::read(out).ok();
            if let Some(r) = summary.as_ref().and_then(|x| x.realtime.as_ref()) {
                // The report must not hide why a run failed.
                if let Err(e) = realtime_report::report(r, out) {
                    eprintln!("warning: {e:#}");
                }
            }
            if let Some(summary) = &summary {
                report_pace(summary);
            }
            outcome?
        }
        controller => {
            signals::watch_stop();
            run_scenario(&s, controller, file, out, &Default::default())?
        }
    };
    report::run_line(&s, &metrics, out);
    Ok(())
}
