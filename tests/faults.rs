//! Reliability end to end (issue 8): every run directory is claimed, no child can hang the
//! orchestrator, every process fault is named with its period and cause, and every exit path
//! keeps the records and writes the summary. Each test reproduces a failure first measured on
//! the landed code; every run has a watchdog and its own service prefix.

use std::path::Path;
use std::time::{Duration, Instant};

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{
    controller_with, processes, rubsim, script, signal, spawn, stderr, verified_records, wait_for_log, watchdog,
};

const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const SHORT: [&str; 6] =
    ["--set", "unbalance.t_on=0.05", "--set", "timing.t_end=0.6", "--set", "metrics.steady_window=0.2"];
const LONG: [&str; 2] = ["--set", "timing.t_end=60.0"];

fn temp_dir(name: &str) -> std::path::PathBuf {
    support::temp_dir("faults", name)
}

/// `rubsim run SCENARIO --out OUT` with `extra` arguments.
fn run_args<'a>(scenario: &'a str, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["run", scenario, "--out", out.to_str().unwrap()];
    a.extend_from_slice(extra);
    a
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("a summary")).unwrap()
}

fn rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("timeseries.csv")).unwrap().lines().count() - 1
}

/// Failure 1: two runs into one directory. The second is refused naming the holder; an earlier
/// run is not overwritten without --force, and with it nothing stale survives.
#[test]
fn a_run_directory_is_claimed_for_one_run() {
    let dir = temp_dir("claim");
    let out = dir.join("run");
    let first = spawn(&run_args(ACTIVE, &out, &LONG));
    wait_for_log(&out, 20_000);
    let second = rubsim(&run_args(ACTIVE, &out, &SHORT));
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(stderr(&second).contains("in use by the run of process"), "{}", stderr(&second));
    signal(&format!("rubsim run .*{}", out.display()), "-INT");
    let o = watchdog(first, Duration::from_secs(20));
    assert_ne!(o.status.code(), Some(0));
    assert!(out.join("controller.toml").is_file());
    let again = rubsim(&run_args(PASSIVE, &out, &SHORT));
    assert_eq!(again.status.code(), Some(2));
    assert!(
        stderr(&again).contains("holds an earlier run") && stderr(&again).contains("--force"),
        "{}",
        stderr(&again)
    );
    let forced = rubsim(&run_args(PASSIVE, &out, &[&SHORT[..], &["--force"]].concat()));
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert!(!out.join("controller.toml").exists(), "a stale controller.toml survived the passive run");
    assert_eq!(summary(&out)["mode"], "passive");
}

/// Failure 1: a link inside the run directory is removed, not followed out of it.
#[test]
fn a_link_in_the_run_directory_is_not_followed() {
    let dir = temp_dir("link");
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    std::os::unix::fs::symlink(&victim, out.join("timeseries.csv")).unwrap();
    let o = rubsim(&run_args(PASSIVE, &out, &[&SHORT[..], &["--force"]].concat()));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(out.join("timeseries.csv").symlink_metadata().unwrap().is_file());
}

/// Failure 2: a controller whose child keeps stderr open; the run ends, the child is killed.
#[test]
fn a_controller_child_holding_stderr_open_does_not_hang_the_run() {
    let dir = temp_dir("child");
    let wrapper = script(&dir, "controller.sh", "sleep 100017 &\nexec CONTROLLER \"$@\"");
    let out = dir.join("run");
    let o = rubsim(&run_args(ACTIVE, &out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat()));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(verified_records(&out), 6000);
    assert!(processes("sleep 100017").is_empty(), "the controller's child outlived the run");
}

/// Failure 2: a controller that never connects, with such a child: refused within the connect
/// timeout (peer timeout + 5 s), nothing left running.
#[test]
fn a_controller_that_never_connects_is_named_and_its_child_killed() {
    let dir = temp_dir("silent");
    let wrapper = script(&dir, "controller.sh", "sleep 100018 &\nexec sleep 100019");
    let out = dir.join("run");
    let started = Instant::now();
    let o = rubsim(&run_args(
        ACTIVE,
        &out,
        &[&SHORT[..], &["--controller", wrapper.to_str().unwrap(), "--peer-timeout", "1"]].concat(),
    ));
    eprintln!("a controller that never connects: refused after {:?}", started.elapsed());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no controller process connected"), "{}", stderr(&o));
    assert!(processes("sleep 10001[89]").is_empty(), "left running: {}", processes("sleep 10001[89]"));
    assert_eq!(summary(&out)["status"], "failed");
}

/// Failure 3: a controller that prints a line per period; its stderr is drained into
/// `controller.log`, the run does not stall.
#[test]
fn a_chatty_controller_does_not_stall_the_run() {
    let dir = temp_dir("chatty");
    // The wrapper writes 128 KiB to stderr at once, then as fast as it can while the controller
    // runs: twice a pipe's buffer however fast the run is (a 0.6 s run now ends before a loop of
    // `echo` alone has written 64 KiB).
    let wrapper = script(
        &dir,
        "controller.sh",
        "CONTROLLER \"$@\" &\nc=$!\nyes chatter | head -c 131072 >&2\nwhile kill -0 $c 2>/dev/null; do echo chatter >&2; done\nwait $c",
    );
    let out = dir.join("run");
    let o = rubsim(&run_args(ACTIVE, &out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat()));
    assert!(o.status.success(), "{}", stderr(&o));
    let log = std::fs::metadata(out.join("controller.log")).unwrap().len();
    assert!(log > 64 * 1024, "controller.log holds {log} bytes: more than a pipe's buffer");
}

/// Failure 7: SIGTERM and SIGHUP to `rubsim` stop both processes like Ctrl-C; the log closes.
#[test]
fn sigterm_and_sighup_stop_both_processes() {
    for sig in ["-TERM", "-HUP"] {
        let dir = temp_dir(&format!("signal{sig}"));
        let child = spawn(&run_args(ACTIVE, &dir, &LONG));
        wait_for_log(&dir, 20_000);
        signal(&format!("rubsim run .*{}", dir.display()), sig);
        let o = watchdog(child, Duration::from_secs(20));
        assert_ne!(o.status.code(), Some(0));
        assert!(stderr(&o).contains("interrupted by SIG"), "{sig}: {}", stderr(&o));
        let left = processes(&format!("rubsim-(plant|controller).*{}", dir.display()));
        assert!(left.is_empty(), "{sig}: processes left: {left}");
        verified_records(&dir);
        assert_eq!(summary(&dir)["status"], "failed");
    }
}

/// Issue 12: the records are flushed in batches, so a signal to an in-process run (a passive
/// scenario always runs in process) must stop it at a period's end with both records flushed
/// and the summary written; before, the process died at once and wrote no summary.
#[test]
fn signals_stop_an_in_process_run_with_its_records_whole() {
    for sig in ["-INT", "-TERM", "-HUP"] {
        let dir = temp_dir(&format!("in-process{sig}"));
        let child = spawn(&run_args(PASSIVE, &dir, &LONG));
        wait_for_log(&dir, 20_000);
        signal(&format!("rubsim run .*{}", dir.display()), sig);
        let o = watchdog(child, Duration::from_secs(20));
        assert_eq!(o.status.code(), Some(1), "{sig}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("interrupted by ") && e.contains(&format!("SIG{}", &sig[1..])), "{sig}: {e}");
        let s = summary(&dir);
        assert_eq!((s["status"].as_str(), s["recorded_by"].as_str()), (Some("failed"), Some("plant")), "{sig}");
        let records = verified_records(&dir);
        assert_eq!(rows(&dir), records, "{sig}: the time series and the log hold the same periods");
        let simulated = s["performance"]["simulated_s"].as_f64().unwrap();
        assert!((simulated - records as f64 * 1e-4).abs() < 1e-9, "{sig}: {simulated} s for {records} records");
    }
}

/// `scenarios/NAME.toml` shortened into `dir`: the unbalance from t = 0, 0.3 s, the last 0.1 s
/// steady.
fn short_copy(dir: &Path, name: &str) -> String {
    let text = std::fs::read_to_string(format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let mut short = text.clone();
    for (from, to) in [
        ("t_on = 1.0 ", "t_on = 0.0 "),
        ("t_end = 8.0 ", "t_end = 0.3 "),
        ("steady_window = 2.0 ", "steady_window = 0.1 "),
    ] {
        assert_eq!(text.matches(from).count(), 1, "{name}: {from}");
        short = short.replace(from, to);
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, short).unwrap();
    path.display().to_string()
}

/// A signal stops `rubsim paper` in its speed pairs, after its co-simulations: the run in
/// flight stops at a period's end with its records whole and its summary written, the pair's
/// other run never starts, and no figure of the pair is drawn. Before, the co-simulations'
/// supervisors had replaced the default end on Ctrl-C for the whole process, and the signal was
/// taken and ignored: the paper ran to its end and exited 0.
#[test]
fn a_signal_stops_the_paper_after_its_cosimulations() {
    let dir = temp_dir("paper-signal");
    let (baseline, active) = (short_copy(&dir, "passive-500rpm"), short_copy(&dir, "active-500rpm"));
    let out = dir.join("paper");
    let pair = |name: &str| {
        ["passive", "active"].map(|m| format!("{}/../scenarios/{name}-{m}.toml", env!("CARGO_MANIFEST_DIR")))
    };
    let (run_up, coast_down) = (pair("run-up"), pair("coast-down"));
    let map = format!("{}/../studies/robustness-map.toml", env!("CARGO_MANIFEST_DIR"));
    let args = ["paper", "--out", out.to_str().unwrap(), "--map", &map, "--baseline", &baseline, "--active", &active];
    let pairs = ["--run-up", &run_up[0], &run_up[1], "--coast-down", &coast_down[0], &coast_down[1]];
    let search = ["--mount-stiffness", "1e5", "--mount-damping", "1000", "--jobs", "1"];
    let child = spawn(&[&args[..], &pairs, &search].concat());
    // The run-up pair's passive run (10 s of simulated time) is the first run after them.
    let passive = out.join("run-up/passive");
    wait_for_log(&passive, 20_000);
    signal(&format!("rubsim paper --out {}", out.display()), "-INT");
    let o = watchdog(child, Duration::from_secs(30));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted by Ctrl-C (SIGINT)"), "{}", stderr(&o));
    let s = summary(&passive);
    assert_eq!(s["status"], "failed");
    let records = verified_records(&passive);
    assert_eq!(rows(&passive), records, "the time series and the log hold the same periods");
    assert!(records < 100_000, "stopped mid-run: {records} records");
    assert!(!out.join("run-up/active").exists(), "no run starts after the signal");
    assert!(!out.join("fig6-run-up-contact-force.svg").exists());
}

/// Failure 9: a controller that exits 0 at once is named as such, not as the plant's kill.
#[test]
fn a_controller_that_exits_early_is_named_with_its_code() {
    let dir = temp_dir("early");
    let wrapper = script(&dir, "controller.sh", "exit 0");
    let out = dir.join("run");
    let started = Instant::now();
    let o = rubsim(&run_args(ACTIVE, &out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat()));
    eprintln!("an early exit: detected after {:?}", started.elapsed());
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("the controller process exited with code 0 after 0 periods, before the run ended"), "{e}");
    assert!(!e.contains("signal 9"), "{e}");
}

/// Failure 9: a command that echoes a stale k is a protocol violation, not a hang.
#[test]
fn a_stale_k_is_a_protocol_violation() {
    let dir = temp_dir("stale");
    let wrapper = controller_with(&dir, "--fault-stale-k-at 1234");
    let out = dir.join("run");
    let started = Instant::now();
    let o = rubsim(&run_args(ACTIVE, &out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat()));
    eprintln!("a stale k: detected after {:?}", started.elapsed());
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("protocol violation: a message for period k = 1233 while waiting for k = 1234"), "{e}");
    assert!(!e.contains("hangs"), "{e}");
    assert_eq!(verified_records(&out), 1234);
}

/// Failure 9: a killed plant is named; the orchestrator writes the summary from the rows it
/// recorded, and the CSV keeps pace with the log: both are flushed together, the log first, so
/// a kill between the two writes leaves the log one flush (at most 64 KiB of rows) ahead.
#[test]
fn a_killed_plant_is_named_and_its_records_are_summarised() {
    let dir = temp_dir("plant-kill");
    let child = spawn(&run_args(ACTIVE, &dir, &LONG));
    wait_for_log(&dir, 200_000);
    signal(&format!("rubsim-plant.*{}", dir.display()), "-KILL");
    let killed = Instant::now();
    let o = watchdog(child, Duration::from_secs(20));
    eprintln!("a killed plant: detected after {:?}", killed.elapsed());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("the plant process was killed by signal 9 after "), "{}", stderr(&o));
    let s = summary(&dir);
    assert_eq!((s["status"].as_str(), s["recorded_by"].as_str()), (Some("failed"), Some("orchestrator")));
    let records = {
        let o = rubsim(&["log", dir.join("sync.log").to_str().unwrap(), "--csv"]);
        assert!(stderr(&o).contains("without its end frame"), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).lines().count() - 1
    };
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    // Complete rows: the kill may cut the last one, which the summary does not count either.
    let rows = csv.matches('\n').count() - 1;
    let shortest = csv.lines().skip(1).map(|l| l.len() + 1).min().unwrap();
    let one_flush = 64 * 1024 / shortest + 1;
    assert!(rows <= records && records <= rows + one_flush, "{rows} rows, {records} records");
    let simulated = s["performance"]["simulated_s"].as_f64().unwrap();
    assert!((simulated - rows as f64 * 1e-4).abs() < 1e-9, "{simulated} s for {rows} rows");
}

/// Failure 9: a stopped plant is detected within the controller's peer timeout and killed at
/// once; the summary is written for it.
#[test]
fn a_stopped_plant_is_detected_and_killed() {
    let dir = temp_dir("plant-stop");
    let child = spawn(&run_args(ACTIVE, &dir, &[&LONG[..], &["--peer-timeout", "1"]].concat()));
    wait_for_log(&dir, 200_000);
    signal(&format!("rubsim-plant.*{}", dir.display()), "-STOP");
    let stopped = Instant::now();
    let o = watchdog(child, Duration::from_secs(20));
    eprintln!("a stopped plant: detected and killed after {:?}", stopped.elapsed());
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("the controller process exited with code 1") && e.contains("the plant process sent nothing"),
        "{e}"
    );
    assert!(processes(&format!("rubsim-plant.*{}", dir.display())).is_empty());
    assert_eq!(summary(&dir)["recorded_by"], "orchestrator");
}

/// Failure 6: replay --plant honours --set: bad input is refused, a changed value diverges.
#[test]
fn replay_of_the_plant_takes_its_overrides() {
    let dir = temp_dir("replay-set");
    assert!(rubsim(&run_args(PASSIVE, &dir, &SHORT)).status.success());
    let log = dir.join("sync.log");
    for bad in ["nosuch.key=1", "ring.clearance=-1"] {
        let o = rubsim(&["replay", log.to_str().unwrap(), "--plant", "--set", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains(bad.split(['=', '.']).next().unwrap()), "{bad}: {}", stderr(&o));
    }
    let o = rubsim(&["replay", log.to_str().unwrap(), "--plant", "--set", "contact.mu=0.25"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("first divergence"), "{}", stderr(&o));
}

/// Failure 8: a log cut at a frame boundary is not clean; replay and export say so.
#[test]
fn a_log_cut_between_frames_is_reported_as_unfinished() {
    let dir = temp_dir("cut");
    assert!(rubsim(&run_args(PASSIVE, &dir, &SHORT)).status.success());
    let bytes = std::fs::read(dir.join("sync.log")).unwrap();
    // Magic, header, then 99 records: walk the frames.
    let mut at = 8;
    for _ in 0..100 {
        at += 8 + u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    }
    let cut = dir.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::write(cut.join("sync.log"), &bytes[..at]).unwrap();
    std::fs::copy(dir.join("scenario.toml"), cut.join("scenario.toml")).unwrap();
    let o = rubsim(&["log", cut.join("sync.log").to_str().unwrap(), "--csv"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("ends after 99 records without its end frame"), "{}", stderr(&o));
    let o = rubsim(&["replay", cut.join("sync.log").to_str().unwrap(), "--plant"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("99 records before the damage agree"), "{}", stderr(&o));
}

/// Failure 10: the modes of a finely meshed rotor.
#[test]
fn modes_of_a_finely_meshed_rotor() {
    let o = rubsim(&["modes", PASSIVE, "--set", "shaft.elements=64", "--speeds", "500"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Issue 31, item 4: the drain of a controller's stderr is bytes, not text, and holds no line
/// whole. A byte that is not UTF-8 stopped it: the pipe closed, the controller died of SIGPIPE at
/// k = 0 and controller.log stayed empty. Now the run succeeds and the log has every byte: the
/// bad one, 1 MiB without a newline, and the line after.
#[test]
fn a_controller_writing_bytes_that_are_not_text_is_drained_whole() {
    let dir = temp_dir("bytes");
    let wrapper = script(
        &dir,
        "controller.sh",
        "printf 'a\\377b\\n' >&2\nhead -c 1048576 /dev/zero | tr '\\0' x >&2\necho ' and after' >&2\nexec CONTROLLER \"$@\"",
    );
    let out = dir.join("run");
    let o = rubsim(&run_args(ACTIVE, &out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat()));
    assert!(o.status.success(), "{}", stderr(&o));
    let log = std::fs::read(out.join("controller.log")).unwrap();
    assert!(log.starts_with(b"a\xffb\nxxx"), "{:?}", &log[..log.len().min(16)]);
    let long = log.iter().filter(|&&b| b == b'x').count();
    assert_eq!(long, 1 << 20, "the long line whole in the log");
    assert!(log.windows(10).any(|w| w == b" and after"), "the line after it");
}

/// Issue 31, item 2: SIGKILL of `rubsim` (which cannot clean up) takes the plant and the
/// controller with it, and the run directory stays locked while any process of the run lives:
/// a `--force` run into it is refused until they are gone, then accepted, and nothing of the
/// killed run writes into it afterwards.
#[test]
fn sigkill_of_the_orchestrator_leaves_no_orphan() {
    let dir = temp_dir("sigkill");
    // Ten simulated minutes: about 25 s on its own, far beyond the 10 s the orphans are given.
    let child = spawn(&run_args(ACTIVE, &dir, &["--set", "timing.t_end=600.0"]));
    wait_for_log(&dir, 20_000);
    signal(&format!("rubsim run .*{}", dir.display()), "-KILL");
    let o = watchdog(child, Duration::from_secs(20));
    assert_eq!(o.status.code(), None, "killed by a signal");
    let pattern = format!("rubsim-(plant|controller).*{}", dir.display());
    let started = std::time::Instant::now();
    while !processes(&pattern).is_empty() {
        assert!(started.elapsed() < Duration::from_secs(10), "orphans left: {}", processes(&pattern));
        std::thread::sleep(Duration::from_millis(20));
    }
    let again = rubsim(&run_args(
        PASSIVE,
        &dir,
        &["--force", "--set", "timing.t_end=0.2", "--set", "unbalance.t_on=0.1", "--set", "metrics.steady_window=0.05"],
    ));
    assert!(again.status.success(), "{}", stderr(&again));
    let s = summary(&dir);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(summary(&dir), s, "the killed run's processes wrote into the new run");
    assert_eq!(s["mode"], "passive");
}

/// Issue 31, item 7: `replay --controller` with a controller that starts a child holding
/// stderr and exits at once. Replay waited out its 10 s connect timeout, killed only its direct
/// child, and the child kept the caller's pipe open for 60 s. Now the early end is reported at
/// once and the controller's whole process group is killed.
#[test]
fn replay_reports_a_controller_that_ends_at_once_and_leaves_no_child() {
    let dir = temp_dir("replay-early");
    let out = dir.join("run");
    let o = rubsim(&run_args(ACTIVE, &out, &SHORT));
    assert!(o.status.success(), "{}", stderr(&o));
    let controller = script(&dir, "controller.sh", "sleep 100031 >&2 &\nexit 0");
    let o = rubsim(&["replay", out.join("sync.log").to_str().unwrap(), "--controller", controller.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("ended (exit status: 0) before it connected"), "{}", stderr(&o));
    assert!(processes("sleep 100031").is_empty(), "the controller's child outlived the replay");
}

/// The pace line of a failed run counts the periods the plant looked for u_k, the failed one
/// included: a slow controller (waited for in every period) whose u_100 is NaN was reported as
/// waited for "in 101 of 100 periods".
#[test]
fn the_pace_of_a_failed_run_counts_the_period_it_failed_in() {
    let dir = temp_dir("pace-failed");
    let wrapper = controller_with(&dir, "--fault-slow-every 1 --fault-slow-by 0.0005 --fault-nan-at 100");
    let out = dir.join("run");
    let o = rubsim(&run_args(ACTIVE, &out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat()));
    assert_eq!(o.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let transport = &summary(&out)["performance"]["transport"];
    let (collected, waited) =
        (transport["collected_periods"].as_u64().unwrap(), transport["waited_periods"].as_u64().unwrap());
    assert_eq!(collected, 101, "u_0 … u_100 looked for: {transport}");
    assert!(waited <= collected, "{transport}");
    assert!(
        stdout.contains(&format!("pace: the plant waited for the controller in {waited} of 101 periods")),
        "{stdout}"
    );
}
