//! Where a run's records are formatted and written: on the run's own thread, or on a thread of
//! their own that takes the periods' samples in batches, so that the rows' formatting and the
//! largest deflection over every node (about 4 000 and 3 700 instructions a period, 9–14 % of the
//! reference runs) leave the core that steps the plant when the machine has a core to spare.
//! The files are the same bytes either way.

use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;
use std::time::Instant;

use super::flush::CLOCK_PERIODS;
use super::streams::Streams;
use crate::closed_loop::Sample;
use crate::rig::{Deflection, Rig};

/// Samples the run's thread hands over at once [-]: one wake-up of the writer for this many
/// periods, where one a period would cost more than the row it saves.
const BATCH: usize = 128;

/// How a run writes its records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Writing {
    /// On the run's thread, period by period.
    Inline,
    /// On a thread of its own, in batches.
    Background,
}

impl Writing {
    /// [`Writing::Background`] when this machine has a core beyond the `taken` ones the
    /// process's runs keep busy (a run in process takes one, a plant with its controller in
    /// another process two, a pool of parallel runs one each); else [`Writing::Inline`], where
    /// a writer would take its time from a run or a controller.
    pub fn beside(taken: usize) -> Self {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        if cores > taken {
            Self::Background
        } else {
            Self::Inline
        }
    }
}

/// The records of a run, written where its [`Writing`] says: on this thread while `records`
/// is here, on the writer thread while there is one.
pub(super) struct Writer {
    records: Option<Streams>,
    background: Option<Background>,
}

/// A thread that writes the batches it is sent and returns the emptied ones.
struct Background {
    batch: Batch,
    full: SyncSender<Batch>,
    empty: Receiver<Batch>,
    thread: JoinHandle<(Streams, std::io::Result<()>)>,
    /// The state at t_k of the period being integrated, copied for the writer's [`Deflection`].
    state: Vec<f64>,
    /// `state` was handed out for the next sample.
    deferred: bool,
    periods: u64,
    /// When the last batch was handed over.
    sent: Instant,
    /// Longest wall time a sample waits here, looked at every [`CLOCK_PERIODS`]th period: half
    /// the flush interval, the writer's flushes the other half, so that a kill loses about the
    /// interval, as on the run's thread (plus a few dozen periods and the batches in flight).
    interval: std::time::Duration,
}

/// Samples in period order, each with whether its largest deflection is the writer's to
/// evaluate, from the next state of `stride` entries in `states`.
struct Batch {
    samples: Vec<(Sample, bool)>,
    states: Vec<f64>,
    stride: usize,
}

impl Batch {
    fn new() -> Self {
        Self { samples: Vec::with_capacity(BATCH), states: Vec::new(), stride: 0 }
    }

    /// Adds a sample, with the state its deflection is to be evaluated at, if it is deferred.
    fn push(&mut self, sample: &Sample, state: Option<&[f64]>) {
        if let Some(state) = state {
            self.stride = state.len();
            self.states.extend_from_slice(state);
        }
        self.samples.push((*sample, state.is_some()));
    }

    /// Completes each sample and records it.
    fn write(&mut self, records: &mut Streams, deflection: &mut Deflection) -> std::io::Result<()> {
        let mut states = self.states.chunks_exact(self.stride.max(1));
        for (sample, deferred) in &mut self.samples {
            if *deferred {
                sample.shaft_deflection = deflection.of(states.next().expect("a state for each deferred sample"));
            }
            records.record(sample)?;
        }
        self.samples.clear();
        self.states.clear();
        Ok(())
    }
}

impl Writer {
    /// Writes `records` as `writing` says; a background writer evaluates the samples' largest
    /// deflection as `rig` does.
    pub(super) fn new(mut records: Streams, writing: Writing, rig: &Rig) -> std::io::Result<Self> {
        if writing == Writing::Inline {
            return Ok(Self { records: Some(records), background: None });
        }
        let mut deflection = rig.deflection();
        let interval = records.interval / 2;
        records.interval = interval;
        // Two batches in flight at most: a writer behind holds the run back, memory stays bounded.
        let (full, batches) = mpsc::sync_channel::<Batch>(2);
        let (returned, empty) = mpsc::channel();
        let thread = std::thread::Builder::new().name("rubsim-records".into()).spawn(move || {
            for mut batch in batches {
                if let Err(e) = batch.write(&mut records, &mut deflection) {
                    return (records, Err(e));
                }
                // The run may have dropped its end already: then nothing is to be returned.
                let _ = returned.send(batch);
            }
            (records, Ok(()))
        })?;
        let background = Background {
            batch: Batch::new(),
            full,
            empty,
            thread,
            state: Vec::new(),
            deferred: false,
            periods: 0,
            sent: Instant::now(),
            interval,
        };
        Ok(Self { records: None, background: Some(background) })
    }

    /// Where the run loop copies the state at t_k for the next sample's deflection: only a
    /// background writer evaluates it.
    pub(super) fn deflection_state(&mut self) -> Option<&mut Vec<f64>> {
        let b = self.background.as_mut()?;
        b.deferred = true;
        Some(&mut b.state)
    }

    /// Streams one period; a background writer's failure comes back at the next hand-over.
    pub(super) fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        let Some(b) = &mut self.background else {
            return self.records.as_mut().expect("the records are here without a writer").record(sample);
        };
        let deferred = std::mem::take(&mut b.deferred);
        b.batch.push(sample, deferred.then_some(&b.state[..]));
        b.periods += 1;
        let due = b.batch.samples.len() == BATCH
            || (b.periods.is_multiple_of(CLOCK_PERIODS) && b.sent.elapsed() >= b.interval);
        if due && !b.hand_over() {
            return self.stop();
        }
        Ok(())
    }

    /// The records with every sample written, and the first error in writing them.
    pub(super) fn finish(mut self) -> (Streams, std::io::Result<()>) {
        let written = self.stop();
        (self.records.take().expect("stop brings the records back"), written)
    }

    /// Joins the writer thread, if there is one, after its last batch: the records come back here.
    fn stop(&mut self) -> std::io::Result<()> {
        let Some(mut b) = self.background.take() else { return Ok(()) };
        if !b.batch.samples.is_empty() {
            // Fails only if the writer has stopped on an error, which the join returns.
            b.hand_over();
        }
        let (records, written) = b.join();
        self.records = Some(records);
        written
    }
}

/// A writer dropped without [`Writer::finish`] (the run's thread unwinding from a panic) still
/// writes the samples it was given, as the buffers of an inline one flush as they are dropped.
impl Drop for Writer {
    fn drop(&mut self) {
        if let Some(mut b) = self.background.take() {
            if !b.batch.samples.is_empty() {
                b.hand_over();
            }
            drop(b.full);
            // The records flush as they drop on the writer's thread; a panic there stays there.
            let _ = b.thread.join();
        }
    }
}

impl Background {
    /// Hands the batch to the writer and takes an empty one; false if the writer has stopped.
    fn hand_over(&mut self) -> bool {
        let next = self.empty.try_recv().unwrap_or_else(|_| Batch::new());
        let batch = std::mem::replace(&mut self.batch, next);
        self.sent = Instant::now();
        self.full.send(batch).is_ok()
    }

    /// Ends the writer's channel and takes its records back.
    fn join(self) -> (Streams, std::io::Result<()>) {
        drop(self.full);
        match self.thread.join() {
            Ok(result) => result,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// A background writer leaves the same bytes as the run's own thread: over several batches,
    /// more than a flush's worth of rows, a last batch that is not full, and the largest
    /// deflection evaluated from the copied states (the rig rubbing from t = 0) against
    /// [`Rig::largest_deflection`] on the run's thread.
    #[test]
    fn the_background_writer_writes_the_same_bytes() {
        let s = Scenario::from_toml("", "writer", &["unbalance.t_on=0.0".to_string()]).unwrap();
        let base = std::env::temp_dir().join(format!("rubsim-writer-{}", std::process::id()));
        let periods = 20 * BATCH as u64 + 17;
        let files = [Writing::Inline, Writing::Background].map(|writing| {
            let dir = base.join(format!("{writing:?}"));
            std::fs::create_dir_all(&dir).unwrap();
            let mut rig = Rig::from_scenario(&s).unwrap();
            let mut writer = Writer::new(Streams::create(&dir, &s, "").unwrap(), writing, &rig).unwrap();
            assert_eq!(writer.background.is_some(), writing == Writing::Background);
            for k in 0..periods {
                let shaft_deflection = match writer.deflection_state() {
                    Some(state) => {
                        rig.deflection_state(state);
                        f64::NAN
                    }
                    None => rig.largest_deflection(),
                };
                let frame = rig.sensor_frame(k);
                writer.record(&Sample { frame, shaft_deflection, ..Default::default() }).unwrap();
                rig.step().unwrap();
            }
            let (records, written) = writer.finish();
            written.unwrap();
            assert_eq!(records.periods, periods);
            let Streams { csv, mut log, .. } = records;
            csv.finish().unwrap();
            log.end(periods, true).unwrap();
            ["timeseries.csv", "sync.log"].map(|f| std::fs::read(dir.join(f)).unwrap())
        });
        std::fs::remove_dir_all(&base).unwrap();
        assert!(files[0][0].len() > 2 * crate::record::FLUSH_BYTES);
        assert!(!String::from_utf8_lossy(&files[1][0]).contains("NaN"));
        assert!(files[0] == files[1], "the background writer's files differ");
    }

    /// A background writer dropped without `finish` (the run's thread unwinding from a panic)
    /// writes every sample it was given, the last batch's too, as an inline one flushes its
    /// buffers when it drops.
    #[test]
    fn a_dropped_background_writer_writes_what_it_was_given() {
        let s = Scenario::from_toml("", "dropped", &[]).unwrap();
        let dir = std::env::temp_dir().join(format!("rubsim-writer-dropped-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rig = Rig::from_scenario(&s).unwrap();
        let mut writer = Writer::new(Streams::create(&dir, &s, "").unwrap(), Writing::Background, &rig).unwrap();
        let periods = BATCH as u64 + 50;
        for k in 0..periods {
            let frame = protocol::SensorFrame { k, t: k as f64 * 1e-4, ..Default::default() };
            writer.record(&Sample { frame, ..Default::default() }).unwrap();
        }
        drop(writer);
        let rows = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap().lines().count() - 1;
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(rows as u64, periods);
    }
}
