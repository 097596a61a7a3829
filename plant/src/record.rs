//! A run's files: `timeseries.csv` row by row, `sync.log` record by record, the resolved
//! `scenario.toml` beside them, and `summary.json` at the end. Both records are flushed together
//! every [`FLUSH_BYTES`] or [`FLUSH_INTERVAL`], and whenever the run stops: an error, a signal
//! the run handles, the end. Only a kill the process cannot see (SIGKILL) loses the last
//! interval (docs/protocol.md "Run directories").

use std::fs::File;
use std::io::{BufRead, BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use protocol::sync_log::{scenario_hash, LogHeader, LogRecord, LogWriter};
use protocol::PROTOCOL_VERSION;
use serde::{Deserialize, Serialize};

use crate::metrics::{Accumulator, MetricWindows, RunMetrics};
use crate::pacing::RealtimeReport;
use crate::rig::Rig;
use crate::run::Sample;
use crate::scenario::{Mode, Scenario};
use crate::timestepping::FreeFlightForm;

/// Column header of `timeseries.csv`, units in the names. Row k: state at t_k, force over
/// [t_k, t_k + ΔtC].
/// The actuator columns are zero for a passive ring; `phase` is the controller's (0 inactive,
/// 1 approach, 2 contact) and `command_*` is u_k, applied from t_{k+1}; `actuator_force_*` is
/// the magnet force on the ring at t_k (coil current and ring position at t_k).
pub const CSV_HEADER: &str =
    "t_s,rotor_x_m,rotor_y_m,ring_x_m,ring_y_m,shaft_max_deflection_m,contact_force_n,stop_force_n,\
encoder_angle_rad,coil_current_x_a,coil_current_y_a,command_x_a,command_y_a,phase,contact_iterations,\
actuator_force_x_n,actuator_force_y_n";

/// The columns of [`CSV_HEADER`].
const CSV_COLUMNS: usize = {
    let (header, mut commas, mut i) = (CSV_HEADER.as_bytes(), 0, 0);
    while i < header.len() {
        commas += (header[i] == b',') as usize;
        i += 1;
    }
    commas + 1
};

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

/// Writes samples as CSV rows, buffered until [`Self::flush`]; floats in shortest round-trip
/// form (zmij, serde_json's own formatter: a fifth of the cost of `Display`), so two identical
/// runs give identical files.
pub struct TimeseriesWriter {
    out: BufWriter<File>,
    /// The row being formatted.
    row: String,
    floats: zmij::Buffer,
}

impl TimeseriesWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        // Room for a flush's worth and one more row: the buffer never writes out by itself.
        let mut out = BufWriter::with_capacity(2 * FLUSH_BYTES, create_file(path)?);
        writeln!(out, "{CSV_HEADER}")?;
        out.flush()?;
        Ok(Self { out, row: String::with_capacity(512), floats: zmij::Buffer::new() })
    }

    /// Appends one row.
    pub fn write(&mut self, s: &Sample) -> std::io::Result<()> {
        let (f, c) = (&s.frame, &s.command);
        let floats = [
            f.t,
            f.rotor_x,
            f.rotor_y,
            f.ring_x,
            f.ring_y,
            s.shaft_deflection,
            s.contact_force,
            s.stop_force,
            f.encoder_angle,
            s.coil_current[0],
            s.coil_current[1],
            c.current_x,
            c.current_y,
        ];
        self.row.clear();
        for x in floats {
            self.row.push_str(self.floats.format(x));
            self.row.push(',');
        }
        let mut integers = itoa::Buffer::new();
        self.row.push_str(integers.format(c.phase));
        self.row.push(',');
        self.row.push_str(integers.format(s.contact_iterations));
        for x in s.actuator_force {
            self.row.push(',');
            self.row.push_str(self.floats.format(x));
        }
        self.row.push('\n');
        self.out.write_all(self.row.as_bytes())
    }

    /// Bytes written since the last flush.
    pub fn unflushed(&self) -> usize {
        self.out.buffer().len()
    }

    /// Passes the rows written so far to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes what was written.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush()
    }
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
    csv: TimeseriesWriter,
    log: LogWriter<BufWriter<File>>,
    metrics: Accumulator,
    records: u64,
    started: Instant,
    /// When both records were last flushed.
    flushed: Instant,
    /// [`FLUSH_INTERVAL`] (a test sets another).
    interval: Duration,
    realtime: Option<RealtimeReport>,
    transport: Option<Transport>,
}

impl Recorder {
    /// Creates `dir` and its files; `resolved` is the fully resolved scenario text, written to
    /// `dir/scenario.toml` and hashed into the log's header.
    pub fn create(dir: &Path, s: &Scenario, resolved: &str) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        write_file(&dir.join("scenario.toml"), resolved.as_bytes())?;
        let header = LogHeader {
            protocol_version: PROTOCOL_VERSION,
            scenario_hash: scenario_hash(resolved),
            dt_controller: s.timing.dt_controller,
            steps_per_period: s.steps_per_period(),
            periods: s.periods(),
        };
        Ok(Self {
            csv: TimeseriesWriter::create(&dir.join("timeseries.csv"))?,
            log: LogWriter::new(
                BufWriter::with_capacity(2 * FLUSH_BYTES, create_file(&dir.join("sync.log"))?),
                &header,
            )?,
            metrics: Accumulator::new(MetricWindows::of(s)),
            records: 0,
            started: Instant::now(),
            flushed: Instant::now(),
            interval: FLUSH_INTERVAL,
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

    /// Records one period in both files; flushes both, the log first, once [`FLUSH_BYTES`] of
    /// rows wait or [`FLUSH_INTERVAL`] has passed: the log is never behind the time series.
    pub fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        self.metrics.push(sample);
        self.records += 1;
        self.log.append(&LogRecord { frame: sample.frame, command: sample.command, held: sample.held })?;
        self.csv.write(sample)?;
        let due = self.csv.unflushed() >= FLUSH_BYTES
            || (self.records.is_multiple_of(CLOCK_PERIODS) && self.flushed.elapsed() >= self.interval);
        if due {
            self.flush()?;
        }
        Ok(())
    }

    /// Flushes both records, the log first.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.log.flush()?;
        self.csv.flush()?;
        self.flushed = Instant::now();
        Ok(())
    }

    /// Flushes the files and writes `dir/summary.json`; `error` says why the run stopped early.
    pub fn finish(
        self,
        dir: &Path,
        s: &Scenario,
        scenario_file: &Path,
        transport: &str,
        rig: &Rig,
        error: Option<String>,
    ) -> std::io::Result<Summary> {
        let wall_s = self.started.elapsed().as_secs_f64();
        let mut log = self.log;
        log.flush()?;
        self.csv.finish()?;
        log.end(self.records, error.is_none())?;
        let stats = rig.integrator().statistics();
        let simulated_s = self.records as f64 * s.timing.dt_controller;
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
        let mut summary = Summary::new(s, scenario_file, transport, error, self.metrics.finish(), performance, "plant");
        summary.realtime = self.realtime;
        write_json(&dir.join("summary.json"), &summary)?;
        Ok(summary)
    }
}

/// The samples of a `timeseries.csv` up to its last complete row: what a run recorded before it
/// stopped (a row cut by a kill has no line end and is left out).
pub fn read_timeseries(path: &Path) -> std::io::Result<Vec<Sample>> {
    timeseries_rows(path)?.collect()
}

/// The samples of a `timeseries.csv` one row at a time, as [`read_timeseries`] reads them, in
/// memory of one row however long the run was.
pub fn timeseries_rows(path: &Path) -> std::io::Result<impl Iterator<Item = std::io::Result<Sample>>> {
    let mut input = std::io::BufReader::new(File::open(path)?);
    let name = path.display().to_string();
    let bad = move |row: u64, what: &str| {
        std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{name} row {row}: {what}"))
    };
    let mut line = String::new();
    input.read_line(&mut line)?;
    if line.trim_end() != CSV_HEADER {
        return Err(bad(0, "not a rubsim time series (header differs)"));
    }
    let mut k = 0;
    Ok(std::iter::from_fn(move || {
        line.clear();
        match input.read_line(&mut line) {
            Err(e) => Some(Err(e)),
            Ok(_) if !line.ends_with('\n') => None,
            Ok(_) => {
                k += 1;
                Some(parse_row(&line, k - 1).map_err(|what| bad(k, what)))
            }
        }
    })
    .scan(false, |failed, row| {
        // Nothing after the first error.
        (!std::mem::replace(failed, row.is_err())).then_some(row)
    }))
}

/// Row `k` (from 0) of `timeseries.csv` as a sample, or what is wrong with it.
fn parse_row(line: &str, k: u64) -> Result<Sample, &'static str> {
    let mut v = [0.0; CSV_COLUMNS];
    let mut fields = line.trim_end().split(',');
    for x in &mut v {
        *x = fields.next().ok_or("wrong number of columns")?.parse().map_err(|_| "not a number")?;
    }
    if fields.next().is_some() {
        return Err("wrong number of columns");
    }
    Ok(Sample {
        frame: protocol::SensorFrame {
            k,
            t: v[0],
            rotor_x: v[1],
            rotor_y: v[2],
            ring_x: v[3],
            ring_y: v[4],
            encoder_angle: v[8],
        },
        shaft_deflection: v[5],
        contact_force: v[6],
        stop_force: v[7],
        coil_current: [v[9], v[10]],
        actuator_force: [v[15], v[16]],
        command: protocol::ActuatorCommand { k, current_x: v[11], current_y: v[12], phase: v[13] as u64 },
        held: false,
        contact_iterations: v[14] as usize,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// What the writer puts in `timeseries.csv`, `read_timeseries` gives back bit for bit, the
    /// actuator forces of the last two columns included.
    #[test]
    fn the_time_series_reads_back_what_was_written() {
        let samples: Vec<Sample> = (0..5u64)
            .map(|k| {
                let x = (k as f64 + 1.0) / 3.0;
                Sample {
                    frame: protocol::SensorFrame {
                        k,
                        t: k as f64 * 1e-4,
                        rotor_x: 1e-4 * x,
                        rotor_y: -2e-4 * x,
                        ring_x: 3e-5 * x,
                        ring_y: -4e-5 * x,
                        encoder_angle: 0.1 * x,
                    },
                    shaft_deflection: 5e-4 * x,
                    contact_force: 10.0 * x,
                    stop_force: 0.5 * x,
                    coil_current: [0.3 * x, -0.2 * x],
                    actuator_force: [123.456 * x, -1.0 / (7.0 * x)],
                    command: protocol::ActuatorCommand { k, current_x: 0.25 * x, current_y: -0.125 * x, phase: k % 3 },
                    held: false,
                    contact_iterations: k as usize * 7,
                }
            })
            .collect();
        let dir = std::env::temp_dir().join(format!("rubsim-record-roundtrip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("timeseries.csv");
        let mut writer = TimeseriesWriter::create(&path).unwrap();
        for s in &samples {
            writer.write(s).unwrap();
        }
        writer.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with(CSV_HEADER) && CSV_HEADER.ends_with(",actuator_force_x_n,actuator_force_y_n"));
        let back = read_timeseries(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(back, samples);
        let x = 5.0 / 3.0;
        assert_eq!(back[4].actuator_force, [123.456 * x, -1.0 / (7.0 * x)]);
    }

    /// The records are flushed together once FLUSH_BYTES of rows wait, not row by row: until
    /// then the files hold the header alone, after it both hold the same whole periods. With
    /// the interval passed, the next look at the clock flushes both.
    #[test]
    fn both_records_are_flushed_together_in_batches() {
        let s = Scenario::from_toml("", "batches", &[]).unwrap();
        let dir = std::env::temp_dir().join(format!("rubsim-record-batches-{}", std::process::id()));
        let mut recorder = Recorder::create(&dir, &s, "").unwrap();
        // The byte bound alone, however slowly the test runs.
        recorder.interval = Duration::MAX;
        let on_disk = |dir: &Path| {
            let rows = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap().lines().count() - 1;
            let log = std::fs::File::open(dir.join("sync.log")).unwrap();
            let mut reader = protocol::sync_log::LogReader::new(std::io::BufReader::new(log)).unwrap();
            let mut records = 0;
            while let Ok(Some(_)) = reader.next_record() {
                records += 1;
            }
            (rows, records)
        };
        let sample = |k: u64| Sample {
            frame: protocol::SensorFrame { k, t: k as f64 * 1e-4, ..Default::default() },
            ..Default::default()
        };
        let mut k = 0;
        while recorder.csv.unflushed() + 200 < FLUSH_BYTES {
            recorder.record(&sample(k)).unwrap();
            k += 1;
        }
        assert!(k > 100, "{k} rows fill less than a flush");
        assert_eq!(on_disk(&dir), (0, 0), "nothing flushed after {k} periods");
        while recorder.csv.unflushed() > 0 {
            recorder.record(&sample(k)).unwrap();
            k += 1;
        }
        assert_eq!(on_disk(&dir), (k as usize, k as usize), "both flushed after {k} periods");
        recorder.interval = Duration::ZERO;
        let next_look = (k + 2).next_multiple_of(CLOCK_PERIODS);
        while k < next_look - 1 {
            recorder.record(&sample(k)).unwrap();
            k += 1;
        }
        assert!(recorder.csv.unflushed() > 0);
        recorder.record(&sample(k)).unwrap();
        let k = k as usize + 1;
        assert_eq!(on_disk(&dir), (k, k), "both flushed at the look at the clock after {k} periods");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A row cut by a kill (no line end) is left out; a row that is not numbers ends the rows
    /// with an error naming it, after the rows before it.
    #[test]
    fn the_rows_stop_at_a_cut_row_and_at_a_bad_one() {
        let dir = std::env::temp_dir().join(format!("rubsim-record-rows-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("timeseries.csv");
        let row = |t: f64| format!("{t}{}\n", ",0".repeat(CSV_COLUMNS - 1));
        let rows = |text: String| {
            std::fs::write(&path, text).unwrap();
            timeseries_rows(&path).unwrap().map(|r| r.map(|s| s.frame.t).map_err(|e| e.to_string())).collect::<Vec<_>>()
        };
        let cut = rows(format!("{CSV_HEADER}\n{}{}0.0002,1", row(0.0), row(1e-4)));
        assert_eq!(cut, vec![Ok(0.0), Ok(1e-4)]);
        let bad = rows(format!("{CSV_HEADER}\n{}{}{}", row(0.0), row(1e-4).replace(",0,", ",x,"), row(2e-4)));
        assert_eq!(bad.len(), 2, "{bad:?}");
        assert!(bad[1].as_ref().is_err_and(|e| e.ends_with("timeseries.csv row 2: not a number")), "{bad:?}");
        let short = rows(format!("{CSV_HEADER}\n0.0,1\n"));
        assert!(short[0].as_ref().is_err_and(|e| e.ends_with("row 1: wrong number of columns")), "{short:?}");
        std::fs::write(&path, "t,x\n").unwrap();
        assert!(timeseries_rows(&path).is_err_and(|e| e.to_string().contains("header differs")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
