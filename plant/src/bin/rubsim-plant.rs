//! `rubsim-plant`: the plant as a process. Publishes y_k over iceoryx2, integrates the period
//! while the controller process computes u_k, checks each u_k, and records the run exactly as
//! the in-process mode does.

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use protocol::ipc::{Hello, IpcError, PlantEndpoint, Timeouts, WaitMode};
use protocol::{ActuatorCommand, Phase, SensorFrame};
use rubsim_plant::closed_loop::StopRequest;
use rubsim_plant::link::{ControllerLink, Transport, TIMED_EVERY};
use rubsim_plant::pacing::{Grant, MissPolicy, Scheduling};
use rubsim_plant::realtime::{run_recorded_realtime, Answer, DeadlineLink, RealtimeOptions};
use rubsim_plant::record::Writing;
use rubsim_plant::recorded::{run_recorded, RunFiles};
use rubsim_plant::scenario::{Mode, Scenario};

/// The plant process of a two-process co-simulation.
#[derive(Debug, Parser)]
struct Args {
    /// The resolved scenario (written by the orchestrator).
    #[arg(long)]
    scenario: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Service prefix of the run.
    #[arg(long)]
    service: String,
    /// How to wait for the controller.
    #[arg(long, value_enum, default_value_t = WaitMode::Spin)]
    wait: WaitMode,
    /// Seconds without an answer after which the controller counts as hung.
    #[arg(long, default_value = "5", value_parser = protocol::ipc::parse_peer_timeout)]
    peer_timeout: Duration,
    /// Pin this process to a CPU core.
    #[arg(long)]
    cpu: Option<usize>,
    /// The scenario file the user gave, for the summary.
    #[arg(long)]
    label: Option<PathBuf>,
    /// Pace every controller period to the wall clock (docs/realtime.md).
    #[arg(long)]
    realtime: bool,
    /// Real-time: what to do when a command misses its deadline.
    #[arg(long, value_enum, default_value_t = MissPolicy::Hold, requires = "realtime")]
    miss: MissPolicy,
    /// Real-time: run under SCHED_FIFO at this priority (1–99) if the system permits.
    #[arg(long, requires = "realtime", value_parser = clap::value_parser!(i32).range(1..=99))]
    fifo_priority: Option<i32>,
    /// Real-time: lock the process's memory (mlockall) if the system permits.
    #[arg(long, requires = "realtime")]
    mlock: bool,
    /// Cores this plant, its controller and the caller's other runs keep busy: the records go
    /// to a writer thread of their own only on a machine with more.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    cores_taken: u32,
}

/// A command the plant refuses.
#[derive(Debug, thiserror::Error)]
enum LinkError {
    #[error(transparent)]
    Ipc(#[from] IpcError),
    #[error("the controller process sent a bad command at k = {k}: {field} = {value} ({rule})")]
    BadCommand { k: u64, field: &'static str, value: f64, rule: String },
}

/// The controller process behind the transport.
struct Remote {
    endpoint: PlantEndpoint,
    /// |i| ≤ this for an active ring [A].
    current_limit: f64,
    /// The publishes and the takes timed so far ([`TIMED_EVERY`]): how many, how long in all.
    published: (u64, Duration),
    taken: (u64, Duration),
    /// The periods whose u_k the plant has looked for so far.
    collected: u64,
}

impl Remote {
    /// Refuses a command that is not finite, exceeds the current limit or has an unknown phase.
    fn check(&self, k: u64, c: &ActuatorCommand) -> Result<(), LinkError> {
        for (field, value) in [("current_x", c.current_x), ("current_y", c.current_y)] {
            if !value.is_finite() || value.abs() > self.current_limit {
                let rule = format!("must be finite with |i| ≤ {} A", self.current_limit);
                return Err(LinkError::BadCommand { k, field, value, rule });
            }
        }
        if Phase::from_code(c.phase).is_none() {
            return Err(LinkError::BadCommand {
                k,
                field: "phase",
                value: c.phase as f64,
                rule: "must be 0, 1 or 2".into(),
            });
        }
        Ok(())
    }
}

impl ControllerLink for Remote {
    type Error = LinkError;

    fn publish(&mut self, frame: &SensorFrame) -> Result<(), LinkError> {
        if !frame.k.is_multiple_of(TIMED_EVERY) {
            return Ok(self.endpoint.send(*frame)?);
        }
        let started = Instant::now();
        self.endpoint.send(*frame)?;
        self.published = (self.published.0 + 1, self.published.1 + started.elapsed());
        Ok(())
    }

    fn collect(&mut self, k: u64) -> Result<ActuatorCommand, LinkError> {
        self.collected += 1;
        let c = if k.is_multiple_of(TIMED_EVERY) {
            let (waited, started) = (self.endpoint.waits().count, Instant::now());
            let c = self.endpoint.receive(k, |c| c.k)?;
            if self.endpoint.waits().count == waited {
                self.taken = (self.taken.0 + 1, self.taken.1 + started.elapsed());
            }
            c
        } else {
            self.endpoint.receive(k, |c| c.k)?
        };
        self.check(k, &c)?;
        Ok(c)
    }

    fn transport(&self) -> Option<Transport> {
        let w = self.endpoint.waits();
        let mean = |(n, total): (u64, Duration)| total.as_secs_f64() / n.max(1) as f64;
        Some(Transport {
            collected_periods: self.collected,
            waited_periods: w.count,
            wait_s: w.seconds,
            publish_s: mean(self.published),
            take_s: mean(self.taken),
            woken_periods: self.endpoint.woken(),
        })
    }
}

impl DeadlineLink for Remote {
    /// Every command that comes is checked; one for an earlier period is a late answer, one for
    /// a later period a protocol violation.
    fn collect_until(&mut self, k: u64, deadline_ns: u64, late: &mut dyn FnMut(u64, u64)) -> Result<Answer, LinkError> {
        let mut got = None;
        let mut late_now = None;
        let mut refused = None;
        self.collected += 1;
        let taken = self.endpoint.receive_until(k, deadline_ns, |c, arrived, in_time| {
            if let Err(e) = self.check(c.k, &c) {
                refused = Some(e);
                return Ok(true);
            }
            match c.k {
                j if j == k && in_time => {
                    got = Some((c, arrived));
                    Ok(true)
                }
                j if j == k => {
                    late_now = Some(arrived);
                    Ok(true)
                }
                j if j < k => {
                    late(j, arrived);
                    Ok(false)
                }
                j => Err(IpcError::OutOfOrder { got: j, expected: k }),
            }
        })?;
        if let Some(e) = refused {
            return Err(e);
        }
        Ok(match (got, late_now) {
            (Some((c, arrived)), _) if taken => Answer::OnTime(c, arrived),
            (_, Some(arrived)) => Answer::Late(arrived),
            _ => Answer::Missing,
        })
    }
}

/// Asks the system for what a real-time run wants, says once what it did not grant, and
/// reports all of it.
fn schedule(args: &Args) -> Scheduling {
    let ask = |requested: bool, what: String, result: Option<std::io::Result<()>>| match result {
        None => Grant { requested, granted: false, detail: what },
        Some(Ok(())) => Grant { requested, granted: true, detail: what },
        Some(Err(e)) => {
            eprintln!("rubsim-plant: {what} not granted ({e}); running best effort without it");
            Grant { requested, granted: false, detail: format!("{what}: {e}") }
        }
    };
    if let Err(e) = protocol::realtime::tighten_timer_slack() {
        eprintln!("rubsim-plant: timer slack stays at its default ({e}): sleeps may end up to 50 µs late");
    }
    let memory_locked = match args.mlock {
        true => ask(true, "mlockall".into(), Some(protocol::realtime::lock_memory())),
        false => ask(false, "no --mlock".into(), None),
    };
    let fifo = match args.fifo_priority {
        Some(p) => ask(true, format!("SCHED_FIFO priority {p}"), Some(protocol::realtime::set_fifo_priority(p))),
        None => ask(false, "no --fifo-priority: SCHED_OTHER".into(), None),
    };
    let pinned = match args.cpu {
        Some(c) => ask(true, format!("core {c}"), Some(protocol::realtime::pin_to_cpu(c))),
        None => ask(false, "no core given".into(), None),
    };
    Scheduling { pinned, fifo, memory_locked }
}

fn main() -> ExitCode {
    let args = Args::parse();
    let fail = |code: u8, message: String| {
        eprintln!("rubsim-plant: {message}");
        ExitCode::from(code)
    };
    let mode = args.wait;
    // The resolved scenario, read once: parsed, and hashed into the log's header as it is.
    let resolved = match rubsim_plant::files::read_text(&args.scenario) {
        Ok(t) => t,
        Err(e) => return fail(2, format!("{}: {e}", args.scenario.display())),
    };
    let s = match Scenario::from_file_text(&resolved, &args.scenario.display().to_string(), &[]) {
        Ok(s) => s,
        Err(e) => return fail(2, e.to_string()),
    };
    let scheduling = if args.realtime {
        schedule(&args)
    } else {
        if let Some(cpu) = args.cpu {
            protocol::ipc::pin_to_cpu(cpu);
        }
        Scheduling::default()
    };
    let timeouts = Timeouts::for_peer(args.peer_timeout);
    let expected = Hello::new(s.timing.dt_controller, s.periods());
    let current_limit = match s.mode {
        Mode::Active => s.actuator.bias_current,
        Mode::Passive => 0.0,
    };
    let label = args.label.clone().unwrap_or_else(|| args.scenario.clone());
    let transport = format!("two-process {}", args.service);
    let connect = || {
        let endpoint = PlantEndpoint::connect(&args.service, mode, timeouts, &expected)?;
        Ok(Remote { endpoint, current_limit, published: (0, Duration::ZERO), taken: (0, Duration::ZERO), collected: 0 })
    };
    let writing = Writing::beside(args.cores_taken as usize);
    // The orchestrator writes the resolved scenario into the run directory for this process.
    let scenario_written = args.scenario == args.out.join("scenario.toml");
    let files = RunFiles {
        out: &args.out,
        resolved: &resolved,
        scenario_written,
        scenario_file: label.as_ref(),
        transport: &transport,
        writing,
        decompositions: &Default::default(),
    };
    let outcome = if args.realtime {
        let options = RealtimeOptions { miss_policy: args.miss, wait: mode, scheduling };
        run_recorded_realtime(&s, &files, &options, connect)
    } else {
        // iceoryx2 catches SIGINT and SIGTERM here: the transport reports them.
        run_recorded(&s, &files, connect, &StopRequest::new())
    };
    match outcome {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => fail(1, e.to_string()),
    }
}
