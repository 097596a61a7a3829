//! A run's records: `timeseries.csv` row by row, `sync.log` record by record, and
//! `summary.json` at the end. Both records are flushed together
//! every [`FLUSH_BYTES`] or [`FLUSH_INTERVAL`], and whenever the run stops: an error, a signal
//! the run handles, the end. Only a kill the process cannot see (SIGKILL) loses the last
//! interval (docs/protocol.md "Run directories"). They are written on the run's thread or, where
//! the machine has a core to spare, on a writer thread of their own ([`Writing`]).

use std::path::Path;
use std::time::Instant;

use crate::closed_loop::{Sample, SampleSink};
use crate::files::write_json;
use crate::link::Transport;
use crate::pacing::RealtimeReport;
use crate::rig::Rig;
use crate::scenario::Scenario;

mod flush;
mod streams;
mod summary;
mod timeseries;
mod writer;

pub use flush::{FLUSH_BYTES, FLUSH_INTERVAL};
use streams::Streams;
pub use summary::{Performance, RunStatus, Summary};
pub use timeseries::{read_timeseries, timeseries_rows, TimeseriesWriter, CSV_HEADER};
use writer::Writer;
pub use writer::Writing;

/// Writes the files of one run as it goes.
pub struct Recorder {
    writer: Writer,
    started: Instant,
    realtime: Option<RealtimeReport>,
    transport: Option<Transport>,
}

impl Recorder {
    /// Creates the time series and the log in `dir`, which exists; `resolved` is the fully
    /// resolved scenario text, hashed into the log's header. `writing` says on which thread the
    /// records are written; a writer of its own evaluates the largest deflection of `rig`'s
    /// samples too.
    pub fn create(dir: &Path, s: &Scenario, resolved: &str, writing: Writing, rig: &Rig) -> std::io::Result<Self> {
        Ok(Self {
            writer: Writer::new(Streams::create(dir, s, resolved)?, writing, rig)?,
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
        let (streams, written) = self.writer.finish();
        let wall_s = self.started.elapsed().as_secs_f64();
        // A background writer's failure in the periods after the loop's last look at it.
        let error = match written {
            Err(e) if error.is_none() => Some(format!("recording failed: {e}")),
            _ => error,
        };
        let Streams { csv, mut log, metrics, periods, .. } = streams;
        log.flush()?;
        csv.finish()?;
        log.end(periods, error.is_none())?;
        let stats = rig.integrator().statistics();
        let simulated_s = periods as f64 * s.timing.dt_controller;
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
        let (metrics, whirl_track) = metrics.finish_with_track();
        let mut summary = Summary::new(s, scenario_file, transport, error, metrics, performance, "plant");
        (summary.realtime, summary.whirl_track) = (self.realtime, whirl_track);
        write_json(&dir.join("summary.json"), &summary)?;
        Ok(summary)
    }
}

impl SampleSink for &mut Recorder {
    fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        Recorder::record(self, sample)
    }

    fn deflection_state(&mut self) -> Option<&mut Vec<f64>> {
        self.writer.deflection_state()
    }
}
