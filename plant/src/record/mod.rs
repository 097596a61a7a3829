//! A run's files: `timeseries.csv` row by row, `sync.log` record by record, the resolved
//! `scenario.toml` beside them, and `summary.json` at the end. Both records are flushed together
//! every [`FLUSH_BYTES`] or [`FLUSH_INTERVAL`], and whenever the run stops: an error, a signal
//! the run handles, the end. Only a kill the process cannot see (SIGKILL) loses the last
//! interval (docs/protocol.md "Run directories"). They are written on the run's thread or, where
//! the machine has a core to spare, on a writer thread of their own ([`Writing`]).

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::metrics::{Accumulator, MetricWindows, RunMetrics};
use crate::pacing::RealtimeReport;
use crate::rig::Rig;
use crate::run::Sample;
use crate::scenario::{Mode, Scenario};
use crate::timestepping::FreeFlightForm;

mod files;
mod timeseries;
mod writer;

use files::Records;
pub use timeseries::{read_timeseries, timeseries_rows, TimeseriesWriter, CSV_HEADER};
use writer::Writer;
pub use writer::Writing;

/// The time series buffered before both records are flushed [bytes]: about 250 periods. Each
/// flush is two writes of the kernel's (1.5–2 µs each on this project's machine), which per
/// period would be a quarter of the plant's step time.
pub const FLUSH_BYTES: usize = 64 * 1024;

/// The longest wall time between two flushes while a run goes on: what a `tail -f` lags and
/// what a SIGKILL loses at most [s].
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(50);

/// Periods between two looks at the clock for [`FLUSH_INTERVAL`] (a look costs about 40 ns).
const CLOCK_PERIODS: u64 = 16;

/// Creates (or truncates) a file of a run for writing, refusing to follow a symbolic link: a link
/// planted in a run directory cannot redirect the run's output out of it.
pub fn create_file(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(path)
        .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

/// Writes `bytes` to a new or truncated file, never through a symbolic link.
pub fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    create_file(path)?.write_all(bytes)
}

/// Solver effort and speed of a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Performance {
    /// Wall time of the loop [s].
    pub wall_s: f64,
    /// Simulated time reached [s].
    pub simulated_s: f64,
    /// simulated_s / wall_s.
    pub real_time_factor: f64,
    /// Plant steps taken.
    pub plant_steps: u64,
    /// Plant DOFs (reduced rotor and ring).
    pub plant_dofs: usize,
    /// FE DOFs of the rotor.
    pub rotor_fe_dofs: usize,
    /// Steps with an active law.
    pub steps_with_contact: u64,
    /// Most prox iterations in one step.
    pub max_contact_iterations: usize,
    /// Mean prox iterations per step with an active law.
    pub mean_contact_iterations: f64,
    /// Steps after which positions were projected.
    pub projections: u64,
    /// A controller in another process: what the exchange with it cost the plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transport: Option<Transport>,
    /// How the plant evaluated the free flight (modal, banded and dense DOFs); `None` in a
    /// summary the orchestrator wrote for a plant that died.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_flight: Option<FreeFlightForm>,
}

/// What the exchange with a controller in another process cost the plant (docs/protocol.md,
/// "Who sets the pace"): the periods in which u_k had not come when the plant, its period
/// integrated, looked for it (the controller set their pace), and the plant's own share of
/// every period, the publish of y_k and the take of u_k.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transport {
    /// Periods in which the plant waited for u_k [-].
    pub waited_periods: u64,
    /// Wall time it waited in them, from the first empty look to the command [s].
    pub wait_s: f64,
    /// Mean wall time of publishing y_k [s], over every [`TIMED_EVERY`]th period.
    pub publish_s: f64,
    /// Mean wall time of taking u_k when it was there at the first look [s], over every
    /// [`TIMED_EVERY`]th period.
    pub take_s: f64,
    /// Publishes of y_k that woke the controller through its event [-]; the others came while
    /// it was still polling, by its own account (docs/protocol.md, "Waking the controller").
    #[serde(default)]
    pub woken_periods: u64,
}

/// The periods whose publish and take a two-process plant times: one in this many, so that the
/// clock's reads (about 30 ns each) cost the run nothing it could measure.
pub const TIMED_EVERY: u64 = 64;

/// Whether a run reached its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Every period ran.
    Ok,
    /// The run stopped early; `error` says why.
    Failed,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// The scenario file given.
    pub scenario_file: String,
    /// Passive or active.
    pub mode: Mode,
    /// Where the controller ran: "in-process", or "two-process SERVICE_PREFIX".
    pub transport: String,
    /// Whether every period ran.
    pub status: RunStatus,
    /// Why the run failed.
    pub error: Option<String>,
    /// Unbalance onset [s].
    pub t_on: f64,
    /// End time [s].
    pub t_end: f64,
    /// ΔtS [s].
    pub dt_plant: f64,
    /// ΔtC [s].
    pub dt_controller: f64,
    /// Spin frequency at t_end [Hz].
    pub spin_hz: f64,
    /// The metrics of docs/metrics.md.
    #[serde(flatten)]
    pub metrics: RunMetrics,
    /// Speed and solver effort.
    pub performance: Performance,
    /// Who wrote the summary: `plant`, or `orchestrator` from `timeseries.csv` when the plant
    /// process died without writing one (then the solver statistics are unknown and 0).
    pub recorded_by: String,
    /// A real-time run's timing: lateness, wake-up error, misses, scheduling (docs/realtime.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime: Option<RealtimeReport>,
}

/// Writes the files of one run as it goes.
pub struct Recorder {
    writer: Writer,
    started: Instant,
    realtime: Option<RealtimeReport>,
    transport: Option<Transport>,
}

impl Recorder {
    /// Creates `dir` and its files; `resolved` is the fully resolved scenario text, written to
    /// `dir/scenario.toml` and hashed into the log's header. `writing` says on which thread the
    /// records are written; a writer of its own evaluates the largest deflection of `rig`'s
    /// samples too.
    pub fn create(dir: &Path, s: &Scenario, resolved: &str, writing: Writing, rig: &Rig) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        write_file(&dir.join("scenario.toml"), resolved.as_bytes())?;
        Ok(Self {
            writer: Writer::new(Records::create(dir, s, resolved)?, writing, rig)?,
            started: Instant::now(),
            realtime: None,
            transport: None,
        })
    }

    /// A real-time run's timing report, for `summary.json`.
    pub fn attach_realtime(&mut self, report: RealtimeReport) {
        self.realtime = Some(report);
    }

    /// What the exchange with a controller in another process cost the plant, for `summary.json`.
    pub fn attach_transport(&mut self, transport: Option<Transport>) {
        self.transport = transport;
    }

    /// Records one period in both files, which are flushed together once [`FLUSH_BYTES`] of rows
    /// wait or about [`FLUSH_INTERVAL`] has passed (half of it on each side of a background
    /// writer): the log is never behind the time series.
    pub fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        self.writer.record(sample)
    }

    /// Flushes the files and writes `dir/summary.json`; `error` says why the run stopped early.
    /// The wall time counts until every record is written.
    pub fn finish(
        self,
        dir: &Path,
        s: &Scenario,
        scenario_file: &Path,
        transport: &str,
        rig: &Rig,
        error: Option<String>,
    ) -> std::io::Result<Summary> {
        let (records, written) = self.writer.finish();
        let wall_s = self.started.elapsed().as_secs_f64();
        // A background writer's failure in the periods after the loop's last look at it.
        let error = match written {
            Err(e) if error.is_none() => Some(format!("recording failed: {e}")),
            _ => error,
        };
        let Records { csv, mut log, metrics, records, .. } = records;
        log.flush()?;
        csv.finish()?;
        log.end(records, error.is_none())?;
        let stats = rig.integrator().statistics();
        let simulated_s = records as f64 * s.timing.dt_controller;
        let performance = Performance {
            wall_s,
            simulated_s,
            real_time_factor: simulated_s / wall_s,
            plant_steps: stats.steps,
            plant_dofs: rig.integrator().q().len(),
            rotor_fe_dofs: rig.rotor().dofs(),
            steps_with_contact: stats.steps_with_laws,
            max_contact_iterations: stats.max_iterations,
            mean_contact_iterations: stats.iterations as f64 / stats.steps_with_laws.max(1) as f64,
            projections: stats.projections,
            transport: self.transport,
            free_flight: Some(rig.integrator().free_flight_form()),
        };
        let mut summary = Summary::new(s, scenario_file, transport, error, metrics.finish(), performance, "plant");
        summary.realtime = self.realtime;
        write_json(&dir.join("summary.json"), &summary)?;
        Ok(summary)
    }
}

impl crate::run::Record for &mut Recorder {
    fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        Recorder::record(self, sample)
    }

    fn deflection_state(&mut self) -> Option<&mut Vec<f64>> {
        self.writer.deflection_state()
    }
}

impl Summary {
    /// A run's summary: the scenario's figures, `error` (none: the run is ok), its metrics and
    /// effort, and who wrote it.
    fn new(
        s: &Scenario,
        scenario_file: &Path,
        transport: &str,
        error: Option<String>,
        metrics: RunMetrics,
        performance: Performance,
        recorded_by: &str,
    ) -> Self {
        Summary {
            scenario: s.name.clone(),
            scenario_file: scenario_file.display().to_string(),
            mode: s.mode,
            transport: transport.into(),
            status: if error.is_none() { RunStatus::Ok } else { RunStatus::Failed },
            error,
            t_on: s.unbalance.t_on,
            t_end: s.timing.t_end,
            dt_plant: s.timing.dt_plant,
            dt_controller: s.timing.dt_controller,
            spin_hz: crate::rig::spin_schedule(s).omega(s.timing.t_end) / std::f64::consts::TAU,
            metrics,
            performance,
            recorded_by: recorded_by.into(),
            realtime: None,
        }
    }

    /// The summary of a run whose plant process died before writing its own: the metrics of the
    /// `samples` it recorded (streamed, as the run's own accumulator takes them), status failed
    /// with `error`, solver statistics unknown (0).
    pub fn of_recorded(
        s: &Scenario,
        scenario_file: &Path,
        transport: &str,
        samples: impl IntoIterator<Item = Sample>,
        error: String,
        wall_s: f64,
    ) -> Self {
        let mut metrics = Accumulator::new(MetricWindows::of(s));
        let (mut periods, mut max_contact_iterations) = (0u64, 0);
        for sample in samples {
            metrics.push(&sample);
            periods += 1;
            max_contact_iterations = max_contact_iterations.max(sample.contact_iterations);
        }
        let simulated_s = periods as f64 * s.timing.dt_controller;
        let performance = Performance {
            wall_s,
            simulated_s,
            real_time_factor: simulated_s / wall_s,
            plant_steps: periods * s.steps_per_period(),
            plant_dofs: 0,
            rotor_fe_dofs: 0,
            steps_with_contact: 0,
            max_contact_iterations,
            mean_contact_iterations: 0.0,
            projections: 0,
            transport: None,
            free_flight: None,
        };
        let error = format!("{error} (summary written by the orchestrator from {periods} recorded periods)");
        Self::new(s, scenario_file, transport, Some(error), metrics.finish(), performance, "orchestrator")
    }

    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> std::io::Result<Self> {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)?;
        serde_json::from_str(&text).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
    }
}

/// Writes pretty JSON.
pub fn write_json(path: &Path, value: &impl Serialize) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    write_file(path, (text + "\n").as_bytes())
}
