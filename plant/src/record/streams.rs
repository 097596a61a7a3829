//! The two streams of a run written together: each period's row of `timeseries.csv` and record
//! of `sync.log`, with the metrics' accumulator beside them; both flushed at once, the log
//! first, so that the log is never behind the time series.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::time::{Duration, Instant};

use protocol::sync_log::{scenario_hash, LogHeader, LogRecord, LogWriter};
use protocol::PROTOCOL_VERSION;

use super::flush::{CLOCK_PERIODS, FLUSH_BYTES, FLUSH_INTERVAL};
use super::timeseries::TimeseriesWriter;
use crate::closed_loop::Sample;
use crate::files::create_file;
use crate::metrics::{Accumulator, MetricWindows};
use crate::scenario::Scenario;

/// `timeseries.csv`, `sync.log` and the metrics of one run, period by period.
pub(super) struct Streams {
    pub(super) csv: TimeseriesWriter,
    pub(super) log: LogWriter<BufWriter<File>>,
    pub(super) metrics: Accumulator,
    /// Periods recorded [-].
    pub(super) periods: u64,
    /// When both records were last flushed.
    flushed: Instant,
    /// Longest wall time between two flushes: [`FLUSH_INTERVAL`] on the run's thread (a test
    /// sets another, the background writer half of it).
    pub(super) interval: Duration,
}

impl Streams {
    /// Creates `dir/timeseries.csv` and `dir/sync.log` with their headers; `resolved` is hashed
    /// into the log's.
    pub(super) fn create(dir: &Path, s: &Scenario, resolved: &str) -> std::io::Result<Self> {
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
            periods: 0,
            flushed: Instant::now(),
            interval: FLUSH_INTERVAL,
        })
    }

    /// Records one period in both files; flushes both once [`FLUSH_BYTES`] of rows wait or, at
    /// every [`CLOCK_PERIODS`]th period, the interval has passed.
    pub(super) fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        self.metrics.push(sample);
        self.periods += 1;
        self.log.append(&LogRecord { frame: sample.frame, command: sample.command, held: sample.held })?;
        self.csv.write(sample)?;
        let due = self.csv.unflushed() >= FLUSH_BYTES
            || (self.periods.is_multiple_of(CLOCK_PERIODS) && self.flushed.elapsed() >= self.interval);
        if due {
            self.flush()?;
        }
        Ok(())
    }

    /// Flushes both records, the log first.
    pub(super) fn flush(&mut self) -> std::io::Result<()> {
        self.log.flush()?;
        self.csv.flush()?;
        self.flushed = Instant::now();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The records are flushed together once FLUSH_BYTES of rows wait, not row by row: until
    /// then the files hold the header alone, after it both hold the same whole periods. With
    /// the interval passed, the next look at the clock flushes both.
    #[test]
    fn both_records_are_flushed_together_in_batches() {
        let s = Scenario::from_toml("", "batches", &[]).unwrap();
        let dir = std::env::temp_dir().join(format!("rubsim-record-batches-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut recorder = Streams::create(&dir, &s, "").unwrap();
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
}
