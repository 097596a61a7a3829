//! What a real-time run needs of the operating system (docs/realtime.md, feature `ipc`): the
//! monotonic clock in nanoseconds, a sleep to an absolute deadline on it (no drift, however long
//! the run), and the scheduling requests (core pinning, `SCHED_FIFO`, locked memory), each
//! reporting whether the system granted it.

use std::io;

/// Nanoseconds of `CLOCK_MONOTONIC`: the clock the deadlines of a real-time run are on.
pub fn now_ns() -> u64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec we own; CLOCK_MONOTONIC always exists on Linux.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t);
    }
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Sleeps until `CLOCK_MONOTONIC` reads `deadline_ns` (`clock_nanosleep` with `TIMER_ABSTIME`:
/// the wake-up is tied to the deadline, not to when the sleep began). Returns at once if the
/// deadline has passed; a signal that interrupts the sleep resumes it.
pub fn sleep_until_ns(deadline_ns: u64) {
    let t = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: clock_nanosleep reads one timespec we own; the remainder pointer may be null
        // with TIMER_ABSTIME.
        let r = unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &t, std::ptr::null_mut()) };
        if r != libc::EINTR {
            return;
        }
    }
}

/// Sets the calling thread's timer slack to 1 ns (`PR_SET_TIMERSLACK`): a normal thread's
/// sleeps may end up to 50 µs late by default, half a controller period.
pub fn tighten_timer_slack() -> io::Result<()> {
    // SAFETY: prctl with PR_SET_TIMERSLACK takes an integer argument only.
    if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

/// Pins the calling thread to CPU core `cpu` (the threads and processes it starts later inherit
/// the pinning), or says why the system refused.
pub fn pin_to_cpu(cpu: usize) -> io::Result<()> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET writes inside it for a cpu below
    // its bit count (checked), and sched_setaffinity only reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if cpu >= 8 * std::mem::size_of::<libc::cpu_set_t>() {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("core {cpu} is beyond the CPU set")));
        }
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The `SCHED_FIFO` priorities Linux accepts.
pub const FIFO_PRIORITY_RANGE: std::ops::RangeInclusive<i32> = 1..=99;

/// Runs the calling process under `SCHED_FIFO` at `priority` (1–99), or says why the system
/// refused (an unprivileged user without `CAP_SYS_NICE` or an `RLIMIT_RTPRIO` gets `EPERM`).
pub fn set_fifo_priority(priority: i32) -> io::Result<()> {
    if !FIFO_PRIORITY_RANGE.contains(&priority) {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("priority {priority} is not in 1..=99")));
    }
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: sched_setscheduler reads one sched_param we own.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

/// Locks the process's present and future pages in memory (`mlockall`), so no page fault
/// stalls a period, or says why the system refused (`RLIMIT_MEMLOCK`, `EPERM`, `ENOMEM`).
pub fn lock_memory() -> io::Result<()> {
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sleep ends at its deadline, not before, and a deadline in the past returns at once.
    #[test]
    fn the_sleep_ends_at_its_absolute_deadline() {
        let start = now_ns();
        let deadline = start + 2_000_000;
        sleep_until_ns(deadline);
        let woke = now_ns();
        assert!(woke >= deadline, "woke {} ns before the deadline", deadline - woke);
        sleep_until_ns(start);
        assert!(now_ns() >= woke);
    }

    /// A priority outside 1–99 is refused before the system is asked.
    #[test]
    fn a_fifo_priority_out_of_range_is_refused() {
        for p in [0, 100, -5] {
            let e = set_fifo_priority(p).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{p}: {e}");
        }
    }
}
