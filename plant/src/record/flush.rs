//! When a run's two records reach the disk: both flushed together every [`FLUSH_BYTES`] of rows
//! or [`FLUSH_INTERVAL`], and whenever the run stops.

use std::time::Duration;

/// The time series buffered before both records are flushed [bytes]: about 250 periods. Each
/// flush is two writes of the kernel's (1.5–2 µs each on this project's machine), which per
/// period would be a quarter of the plant's step time.
pub const FLUSH_BYTES: usize = 64 * 1024;

/// The longest wall time between two flushes while a run goes on: what a `tail -f` lags and
/// what a SIGKILL loses at most [s].
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(50);

/// Periods between two looks at the clock for [`FLUSH_INTERVAL`] (a look costs about 40 ns).
pub(super) const CLOCK_PERIODS: u64 = 16;
