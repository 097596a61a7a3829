//! The real-time paced loop (docs/realtime.md): the A/B timing of docs/protocol.md on the wall
//! clock. Period k starts at the absolute deadline D_k = D_0 + k·ΔtC on the monotonic clock
//! (computed from k, so a long run does not drift): the plant takes the command it has, publishes
//! y_k, integrates the period, and waits for u_k until D_{k+1}. A command that has not come by
//! then is a miss: the plant holds the last command and counts it, or stops.

use protocol::ipc::WaitMode;
use protocol::realtime::{now_ns, sleep_until_ns};
use protocol::ActuatorCommand;

use crate::closed_loop::{publish, RunError, Sample};
use crate::link::ControllerLink;
use crate::pacing::{MissPolicy, PeriodTiming, Scheduling, TimingRecorder};
use crate::record::Writing;
use crate::recorded::{record_run, RunFailure, RunFiles};
use crate::rig::Rig;

/// How a real-time run paces and what it does on a miss.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeOptions {
    /// Hold the last command or stop when u_k misses t_{k+1}. Default hold.
    pub miss_policy: MissPolicy,
    /// How the plant waits for a deadline: spin (busy-wait), block (`clock_nanosleep` to the
    /// absolute deadline) or hybrid (sleep to 50 µs before it, then spin). Default hybrid.
    pub wait: WaitMode,
    /// What the system granted the plant process (reported in `summary.json`).
    pub scheduling: Scheduling,
}

impl Default for RealtimeOptions {
    fn default() -> Self {
        Self { miss_policy: MissPolicy::Hold, wait: WaitMode::Hybrid, scheduling: Scheduling::default() }
    }
}

/// The first deadline D_0 lies this far after the loop starts [ns], so period 0 is paced too.
const START_LEAD_NS: u64 = 1_000_000;
/// Hybrid waits sleep to this before the deadline, then spin [ns].
const SPIN_BEFORE_NS: u64 = 50_000;

/// What came of waiting for u_k until its deadline; times in ns on `now_ns`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    /// u_k, seen in time, and when.
    OnTime(ActuatorCommand, u64),
    /// u_k came while the plant waited, but after the deadline: a miss; when it was seen.
    Late(u64),
    /// Nothing by the deadline.
    Missing,
}

/// A controller that can be waited for until a deadline: the controller process.
pub trait DeadlineLink: ControllerLink {
    /// Waits for u_k until `deadline_ns`. A late answer to an earlier period j that comes
    /// meanwhile goes to `late(j, seen_ns)`.
    fn collect_until(
        &mut self,
        k: u64,
        deadline_ns: u64,
        late: &mut dyn FnMut(u64, u64),
    ) -> Result<Answer, Self::Error>;
}

/// Waits for `deadline_ns` as `wait` says.
fn wait_for_deadline(deadline_ns: u64, wait: WaitMode) {
    match wait {
        WaitMode::Block => sleep_until_ns(deadline_ns),
        WaitMode::Hybrid | WaitMode::Spin => {
            if wait == WaitMode::Hybrid {
                sleep_until_ns(deadline_ns.saturating_sub(SPIN_BEFORE_NS));
            }
            while now_ns() < deadline_ns {
                std::hint::spin_loop();
            }
        }
    }
}

/// Runs `periods` periods paced to the wall clock; every sample goes to `record`, every
/// period's timing to `timing`.
pub fn run_realtime<C: DeadlineLink>(
    rig: &mut Rig,
    periods: u64,
    controller: &mut C,
    options: &RealtimeOptions,
    timing: &mut TimingRecorder,
    mut record: impl FnMut(&Sample) -> std::io::Result<()>,
) -> Result<(), RunError<C::Error>> {
    let dt_controller = rig.dt_controller();
    let start = now_ns() + START_LEAD_NS;
    let deadline = |k: u64| start + (k as f64 * dt_controller * 1e9).round() as u64;
    let mut applied = ActuatorCommand::default();
    for k in 0..periods {
        let due = deadline(k);
        wait_for_deadline(due, options.wait);
        let woke = now_ns();
        let published = publish(rig, k, &applied, controller, None)?;
        let period = rig.step_period()?;
        let computed = now_ns();
        let next = deadline(k + 1);
        let answer = {
            let mut late = |j: u64, arrived: u64| timing.late(j, arrived as i64 - deadline(j + 1) as i64);
            controller.collect_until(k, next, &mut late).map_err(RunError::Controller)?
        };
        let (lateness_ns, held) = match answer {
            Answer::OnTime(_, seen) => (Some(seen as i64 - next as i64), false),
            Answer::Late(seen) => (Some(seen as i64 - next as i64), true),
            Answer::Missing => (None, true),
        };
        timing
            .period(PeriodTiming {
                k,
                wakeup_error_ns: woke as i64 - due as i64,
                compute_ns: computed as i64 - woke as i64,
                lateness_ns,
                held,
                overrun: computed > next,
            })
            .map_err(RunError::Recording)?;
        match answer {
            Answer::OnTime(command, _) => applied = command,
            _ if options.miss_policy == MissPolicy::Stop => {
                return Err(RunError::Missed { k, deadline_s: (k + 1) as f64 * dt_controller })
            }
            _ => {}
        }
        record(&published.sample(&period, dt_controller, applied, held)).map_err(RunError::Recording)?;
    }
    Ok(())
}

/// [`crate::recorded::run_recorded`] paced to the wall clock: also writes `out/realtime.csv`, and the
/// timing report into `summary.json`, whatever stopped the run.
pub fn run_recorded_realtime<C: DeadlineLink>(
    s: &crate::scenario::Scenario,
    files: &RunFiles,
    options: &RealtimeOptions,
    connect: impl FnOnce() -> Result<C, C::Error>,
) -> Result<crate::record::Summary, RunFailure> {
    let drive = |rig: &mut Rig, link: &mut C, recorder: &mut crate::record::Recorder| {
        let mut timing = match TimingRecorder::create(&files.out.join("realtime.csv"), s.timing.dt_controller) {
            Ok(t) => t,
            Err(e) => return Some(format!("cannot create realtime.csv: {e}")),
        };
        let stopped = run_realtime(rig, s.periods(), link, options, &mut timing, |x| recorder.record(x)).err();
        let error = stopped.map(|e| e.to_string());
        match timing.finish(options.miss_policy, options.wait.name(), options.scheduling.clone()) {
            Ok(report) => {
                recorder.attach_realtime(report);
                error
            }
            Err(e) => error.or(Some(format!("cannot write realtime.csv: {e}"))),
        }
    };
    // The paced thread keeps its records: a writer thread would inherit its real-time priority.
    record_run(s, &RunFiles { writing: Writing::Inline, ..*files }, connect, drive)
}
