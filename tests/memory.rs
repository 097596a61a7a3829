//! Memory constant in `t_end` (issue 12): the peak resident memory of `rubsim run` and of the
//! processes it starts is the same for a 1.5 s and a 10 s run, in process and as two processes.
//! The only test of its binary: the peak is read from `getrusage(RUSAGE_CHILDREN)`, which covers
//! every process this one has waited for, so no other test may start processes beside it.

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{rubsim, stderr, temp_dir};

/// The largest resident set of any process waited for so far (this test's children and theirs) [KiB].
fn peak_of_children_kib() -> i64 {
    // SAFETY: getrusage writes one rusage struct, which lives on this stack frame.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) }, 0, "getrusage");
    usage.ru_maxrss
}

#[test]
fn the_peak_memory_of_a_run_does_not_grow_with_t_end() {
    let dir = temp_dir("memory", "t_end");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
    let run = |t_end: f64, extra: &[&str]| {
        let out = dir.join(format!("{t_end}{}", extra.join("")));
        let set = format!("timing.t_end={t_end:.1}");
        let mut args = vec!["run", scenario, "--out", out.to_str().unwrap(), "--set", &set];
        args.extend(["--set", "metrics.steady_window=0.4"]);
        args.extend(extra);
        let o = rubsim(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        // 17 columns of ~20 characters per period: the 10 s time series is ~26 MB.
        std::fs::metadata(out.join("timeseries.csv")).unwrap().len()
    };
    for extra in [&["--in-process"][..], &[]] {
        run(1.5, extra);
    }
    let short = peak_of_children_kib();
    let mut written = 0;
    for extra in [&["--in-process"][..], &[]] {
        written = written.max(run(10.0, extra));
    }
    let long = peak_of_children_kib();
    eprintln!("peak resident memory: {short} KiB for 1.5 s runs, {long} KiB for 10 s runs ({written} bytes of CSV)");
    assert!(written > 20_000_000, "{written} bytes: the runs are too short to show a growth");
    assert!(long <= short + 4096, "{long} KiB after the 10 s runs against {short} KiB after the 1.5 s runs");
    let _ = std::fs::remove_dir_all(&dir);
}
