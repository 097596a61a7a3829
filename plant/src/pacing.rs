//! What a real-time run measures and reports (docs/realtime.md): per controller period the
//! wake-up error, the plant's compute time and the command's lateness, streamed to
//! `realtime.csv`; their histograms, the misses and the scheduling the system granted, for
//! `summary.json`. Memory is constant in the run's length: the histograms have fixed bins.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

/// What the plant does when u_k has not come by its deadline t_{k+1} (`--miss`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "ipc", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum MissPolicy {
    /// Apply the last command again over the next period and count the miss, as an amplifier
    /// holds its last set point.
    #[default]
    Hold,
    /// Stop the run with an error naming the period.
    Stop,
}

impl MissPolicy {
    /// The command-line word: hold or stop.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Stop => "stop",
        }
    }
}

/// One controller period of a real-time run, times in ns on the monotonic clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PeriodTiming {
    /// Period index k.
    pub k: u64,
    /// Wake-up at t_k minus the deadline t_k [ns] (≥ 0).
    pub wakeup_error_ns: i64,
    /// From the wake-up at t_k to the end of the period's integration [ns].
    pub compute_ns: i64,
    /// Arrival of u_k minus its deadline t_{k+1} [ns]: negative when on time. The plant looks
    /// from the end of its compute on, so a command already there then is stamped with that
    /// time (an upper bound); a missed one when the plant saw it, during the next period;
    /// `None` if not by t_{k+2}.
    pub lateness_ns: Option<i64>,
    /// The plant's compute ended after the deadline t_{k+1}: the plant itself overran.
    pub overrun: bool,
    /// u_k missed its deadline and the last command was held.
    pub held: bool,
}

/// Width of a histogram bin [ns]: the resolution of the reported percentiles.
pub const BIN_NS: i64 = 1_000;
/// The histograms cover ±this [ns] with bins; a value beyond counts in the outer bin and in the
/// exact minimum and maximum.
pub const RANGE_NS: i64 = 20_000_000;

/// A histogram of durations with fixed 1 µs bins (lower, upper] over ±20 ms, and the exact
/// extremes.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Vec<u64>,
    n: u64,
    min_ns: i64,
    max_ns: i64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self { counts: vec![0; (2 * RANGE_NS / BIN_NS) as usize], n: 0, min_ns: i64::MAX, max_ns: i64::MIN }
    }
}

/// A histogram's percentiles [s]; each percentile is the upper edge of its 1 µs bin, clamped to
/// the exact extremes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Percentiles {
    /// Values counted.
    pub count: u64,
    /// Median [s].
    pub p50_s: f64,
    /// 99th percentile [s].
    pub p99_s: f64,
    /// 99.9th percentile [s].
    pub p99_9_s: f64,
    /// Largest value [s].
    pub max_s: f64,
    /// Smallest value [s].
    pub min_s: f64,
}

impl Histogram {
    /// Counts `value_ns`.
    pub fn push(&mut self, value_ns: i64) {
        // Bins are (lower, upper]: a value on an edge belongs to the bin it closes.
        let bin = ((value_ns.clamp(1 - RANGE_NS, RANGE_NS) + RANGE_NS - 1) / BIN_NS) as usize;
        self.counts[bin] += 1;
        self.n += 1;
        self.min_ns = self.min_ns.min(value_ns);
        self.max_ns = self.max_ns.max(value_ns);
    }

    /// The value below which a fraction `q` of the counts lie [ns]: the upper edge of the bin
    /// where the cumulative count first reaches ⌈q·n⌉, within the exact extremes.
    pub fn quantile_ns(&self, q: f64) -> Option<i64> {
        if self.n == 0 {
            return None;
        }
        let rank = ((q * self.n as f64).ceil() as u64).clamp(1, self.n);
        let mut seen = 0;
        let bin = self.counts.iter().position(|&c| {
            seen += c;
            seen >= rank
        })?;
        let upper = (bin as i64 + 1) * BIN_NS - RANGE_NS;
        if bin + 1 == self.counts.len() {
            // The top bin also holds everything beyond the range: its bound is the maximum.
            return Some(self.max_ns);
        }
        Some(upper.clamp(self.min_ns, self.max_ns))
    }

    /// p50, p99, p99.9 and the extremes [s] (all zero for an empty histogram).
    pub fn percentiles(&self) -> Percentiles {
        let s = |q: f64| self.quantile_ns(q).map_or(0.0, |v| v as f64 / 1e9);
        if self.n == 0 {
            return Percentiles::default();
        }
        Percentiles {
            count: self.n,
            p50_s: s(0.5),
            p99_s: s(0.99),
            p99_9_s: s(0.999),
            max_s: self.max_ns as f64 / 1e9,
            min_s: self.min_ns as f64 / 1e9,
        }
    }
}

/// Whether the system granted one scheduling request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Grant {
    /// The run asked for it.
    pub requested: bool,
    /// The system granted it.
    pub granted: bool,
    /// What was asked and what the system said ("core 0", "priority 80", "EPERM: …").
    pub detail: String,
}

/// The scheduling of the plant process in a real-time run.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Scheduling {
    /// Pinned to a core.
    pub pinned: Grant,
    /// Under `SCHED_FIFO`.
    pub fifo: Grant,
    /// Memory locked (`mlockall`).
    pub memory_locked: Grant,
}

/// The `realtime` section of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RealtimeReport {
    /// The miss policy of the run.
    pub miss_policy: MissPolicy,
    /// How the plant waited for deadlines and commands: spin, block or hybrid.
    pub wait: String,
    /// The period the plant paced, ΔtC [s].
    pub dt_controller_s: f64,
    /// What the system granted.
    pub scheduling: Scheduling,
    /// Periods paced.
    pub periods: u64,
    /// Periods whose command u_k had not come by t_{k+1}.
    pub misses: u64,
    /// The first such period k.
    pub first_miss: Option<u64>,
    /// Misses whose command had not come by t_{k+2} either (no lateness measured).
    pub misses_unseen: u64,
    /// Periods whose integration ended after their deadline t_{k+1}: the plant fell behind
    /// the clock (it then runs the next periods at once, until it has caught up).
    pub overruns: u64,
    /// Lateness of the commands against their deadline t_{k+1} [s]: negative is early.
    pub lateness: Percentiles,
    /// Wake-up at t_k after the deadline [s].
    pub wakeup_error: Percentiles,
    /// The plant's compute time per period, from the wake-up to the end of the integration [s].
    pub compute: Percentiles,
    /// Resolution of the percentiles [s].
    pub resolution_s: f64,
}

/// Column header of `realtime.csv`: one row per period, times in seconds.
pub const REALTIME_CSV_HEADER: &str = "k,t_s,wakeup_error_s,compute_s,lateness_s,held";

/// Streams each period's timing to `realtime.csv` and keeps the histograms. A row is written
/// one period late, once the lateness of a missed command is known (it is measured when the
/// plant sees the late command during the next period).
pub struct TimingRecorder {
    out: BufWriter<File>,
    dt_controller: f64,
    pending: Option<PeriodTiming>,
    lateness: Histogram,
    wakeup_error: Histogram,
    compute: Histogram,
    periods: u64,
    misses: u64,
    first_miss: Option<u64>,
    misses_unseen: u64,
    overruns: u64,
}

impl TimingRecorder {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path, dt_controller: f64) -> std::io::Result<Self> {
        let mut out = BufWriter::new(crate::files::create_file(path)?);
        writeln!(out, "{REALTIME_CSV_HEADER}")?;
        Ok(Self {
            out,
            dt_controller,
            pending: None,
            lateness: Histogram::default(),
            wakeup_error: Histogram::default(),
            compute: Histogram::default(),
            periods: 0,
            misses: 0,
            first_miss: None,
            misses_unseen: 0,
            overruns: 0,
        })
    }

    /// The late command of period `k` came, `lateness_ns` after its deadline.
    pub fn late(&mut self, k: u64, lateness_ns: i64) {
        if let Some(p) = self.pending.as_mut().filter(|p| p.k == k && p.lateness_ns.is_none()) {
            p.lateness_ns = Some(lateness_ns);
        }
    }

    /// Counts period `t.k` and writes the row of the period before.
    pub fn period(&mut self, t: PeriodTiming) -> std::io::Result<()> {
        self.periods += 1;
        self.overruns += u64::from(t.overrun);
        if t.held {
            self.misses += 1;
            self.first_miss.get_or_insert(t.k);
        }
        self.wakeup_error.push(t.wakeup_error_ns);
        self.compute.push(t.compute_ns);
        match self.pending.replace(t) {
            Some(done) => self.write(&done),
            None => Ok(()),
        }
    }

    fn write(&mut self, t: &PeriodTiming) -> std::io::Result<()> {
        match t.lateness_ns {
            Some(l) => self.lateness.push(l),
            None => self.misses_unseen += 1,
        }
        // Seconds with nine decimals: the nanoseconds exactly.
        let s = |ns: i64| {
            format!(
                "{}{}.{:09}",
                if ns < 0 { "-" } else { "" },
                ns.unsigned_abs() / 1_000_000_000,
                ns.unsigned_abs() % 1_000_000_000
            )
        };
        let lateness = t.lateness_ns.map_or(String::new(), s);
        let t_s = t.k as f64 * self.dt_controller;
        writeln!(
            self.out,
            "{},{},{},{},{},{}",
            t.k,
            t_s,
            s(t.wakeup_error_ns),
            s(t.compute_ns),
            lateness,
            u8::from(t.held)
        )?;
        self.out.flush()
    }

    /// Writes the last row and gives the report.
    pub fn finish(
        mut self,
        miss_policy: MissPolicy,
        wait: &str,
        scheduling: Scheduling,
    ) -> std::io::Result<RealtimeReport> {
        if let Some(last) = self.pending.take() {
            self.write(&last)?;
        }
        self.out.flush()?;
        Ok(RealtimeReport {
            miss_policy,
            wait: wait.into(),
            dt_controller_s: self.dt_controller,
            scheduling,
            periods: self.periods,
            misses: self.misses,
            first_miss: self.first_miss,
            misses_unseen: self.misses_unseen,
            overruns: self.overruns,
            lateness: self.lateness.percentiles(),
            wakeup_error: self.wakeup_error.percentiles(),
            compute: self.compute.percentiles(),
            resolution_s: BIN_NS as f64 / 1e9,
        })
    }
}

/// The rows of a `realtime.csv` as (t_k [s], lateness [s] or NaN when unseen, held).
pub fn read_lateness(path: &Path) -> std::io::Result<Vec<(f64, f64, bool)>> {
    let text = crate::files::read_regular(path)?;
    let bad = |row: usize| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} row {row}: not a realtime.csv row", path.display()),
        )
    };
    let mut lines = text.lines();
    if lines.next() != Some(REALTIME_CSV_HEADER) {
        return Err(bad(0));
    }
    lines
        .enumerate()
        .map(|(i, line)| {
            let v: Vec<&str> = line.split(',').collect();
            if v.len() != 6 {
                return Err(bad(i + 1));
            }
            let t: f64 = v[1].parse().map_err(|_| bad(i + 1))?;
            let lateness = if v[4].is_empty() { f64::NAN } else { v[4].parse().map_err(|_| bad(i + 1))? };
            Ok((t, lateness, v[5] == "1"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The percentiles of 1, 2, …, 1000 µs are those of the exact order statistics, to the
    /// 1 µs bin: p50 = 500 µs, p99 = 990 µs, p99.9 = 999 µs, max 1000 µs.
    #[test]
    fn percentiles_match_the_order_statistics() {
        let mut h = Histogram::default();
        for i in (1..=1000).rev() {
            h.push(i * 1000);
        }
        let p = h.percentiles();
        assert_eq!(p.count, 1000);
        for (got, want) in
            [(p.p50_s, 500e-6), (p.p99_s, 990e-6), (p.p99_9_s, 999e-6), (p.max_s, 1000e-6), (p.min_s, 1e-6)]
        {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    /// Negative values (early commands) and values beyond the bins keep their exact extremes.
    #[test]
    fn early_and_out_of_range_values_keep_their_extremes() {
        let mut h = Histogram::default();
        for v in [-95_500, -80_000, 30_000_000] {
            h.push(v);
        }
        let p = h.percentiles();
        assert_eq!((p.min_s, p.max_s), (-95_500e-9, 30e-3));
        assert_eq!(h.quantile_ns(0.5), Some(-80_000));
        assert_eq!(h.quantile_ns(1.0), Some(30_000_000));
        assert_eq!(Histogram::default().percentiles(), Percentiles::default());
    }

    /// A missed period's row waits for its late command: the lateness seen in the next period
    /// is written into it, a command never seen leaves it empty and counts as unseen.
    #[test]
    fn a_late_command_fills_the_row_of_its_period() {
        let dir = std::env::temp_dir().join(format!("rubsim-pacing-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("realtime.csv");
        let mut r = TimingRecorder::create(&path, 1e-4).unwrap();
        let t = |k, lateness_ns, held| PeriodTiming {
            k,
            wakeup_error_ns: 5_000,
            compute_ns: 20_000,
            lateness_ns,
            held,
            overrun: k == 2,
        };
        r.period(t(0, Some(-60_000), false)).unwrap();
        r.period(t(1, None, true)).unwrap();
        r.late(1, 35_000);
        r.period(t(2, None, true)).unwrap();
        let report = r.finish(MissPolicy::Hold, "hybrid", Scheduling::default()).unwrap();
        let rows = read_lateness(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!((report.misses, report.first_miss, report.misses_unseen, report.overruns), (2, Some(1), 1, 1));
        assert_eq!(report.lateness.count, 2);
        assert_eq!(rows.len(), 3);
        assert_eq!((rows[1].1, rows[1].2), (35e-6, true));
        assert!(rows[2].1.is_nan() && rows[2].2);
        assert_eq!(rows[0].1, -60e-6);
    }
}
