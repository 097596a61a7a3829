//! End-to-end tests of the two-process co-simulation: the real `rubsim`, `rubsim-plant` and
//! controller binaries over iceoryx2. Every run has a watchdog and its own service prefix (the
//! orchestrator makes one per run), so these tests run in parallel.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{bin, controller_with, rubsim as run, signal, spawn, stderr, verified_records, wait_for_log, watchdog};

const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
const SHORT: [&str; 6] =
    ["--set", "unbalance.t_on=0.05", "--set", "timing.t_end=0.6", "--set", "metrics.steady_window=0.2"];
const LONG: [&str; 2] = ["--set", "timing.t_end=60.0"];

fn temp_dir(name: &str) -> PathBuf {
    support::temp_dir("cosim", name)
}

fn active(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = ["run", ACTIVE, "--out", out.to_str().unwrap()].iter().map(|s| s.to_string()).collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// The short active run in process into `dir/in-process`, the reference of the two-process runs.
fn in_process_reference(dir: &Path) -> PathBuf {
    let reference = dir.join("in-process");
    let mut args = active(&reference, &SHORT);
    args.push("--in-process".into());
    assert!(run(&strs(&args)).status.success());
    reference
}

/// `out` holds the same `sync.log` and `timeseries.csv` as `reference`, byte for byte.
fn same_records(out: &Path, reference: &Path, what: &str) {
    for file in ["sync.log", "timeseries.csv"] {
        assert!(
            std::fs::read(out.join(file)).unwrap() == std::fs::read(reference.join(file)).unwrap(),
            "{what}: {file} differs"
        );
    }
}

/// The same files in every wait mode, whichever wake-ups the plant leaves out: all for a
/// controller that never blocks, none for one that blocks at once, and in hybrid those of the
/// periods whose y_k came while the controller still polled. Which those are depends on the
/// host's timing (most of them on a quiet one, few on a loaded one; the benchmark counts
/// them), so here hybrid wakes at least y_0's and at most one per period; the rule itself is
/// `protocol::ipc`'s unit test.
#[test]
fn two_processes_give_bit_identical_files_to_one_process_in_every_wait_mode() {
    let dir = temp_dir("identical");
    let reference = in_process_reference(&dir);
    for wait in ["spin", "block", "hybrid"] {
        let out = dir.join(wait);
        let o = run(&strs(&active(&out, &[&SHORT[..], &["--wait", wait]].concat())));
        assert!(o.status.success(), "{wait}: {}", stderr(&o));
        same_records(&out, &reference, wait);
        let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(text.contains("\"transport\": \"two-process rubsim-"), "{text}");
        let woken = summary(&out)["performance"]["transport"]["woken_periods"].as_u64().unwrap();
        match wait {
            "spin" => assert_eq!(woken, 0),
            "block" => assert_eq!(woken, 6000),
            _ => assert!((1..=6000).contains(&woken), "hybrid woke the controller in {woken} of 6000 periods"),
        }
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A controller that sleeps 10 ms before 12 of its 6 000 answers sets the pace in those
/// periods: the plant waits for each at least 10 ms less the rest of its period, counts them in
/// `summary.json` and says so; the files are those of the run in process, which counts no wait.
#[test]
fn the_periods_a_slow_controller_sets_the_pace_in_are_counted() {
    let dir = temp_dir("pace");
    let reference = in_process_reference(&dir);
    assert!(summary(&reference)["performance"].get("transport").is_none());
    let slow = controller_with(&dir, "--fault-slow-every 500 --fault-slow-by 0.010");
    let out = dir.join("slow");
    let o = run(&strs(&active(&out, &[&SHORT[..], &["--controller", slow.to_str().unwrap()]].concat())));
    assert!(o.status.success(), "{}", stderr(&o));
    let performance = &summary(&out)["performance"];
    let transport = &performance["transport"];
    let (periods, wait_s) = (transport["waited_periods"].as_u64().unwrap(), transport["wait_s"].as_f64().unwrap());
    assert!(periods >= 12, "{transport}");
    for cost in ["publish_s", "take_s"] {
        assert!(transport[cost].as_f64().unwrap() > 0.0 && transport[cost].as_f64().unwrap() < 1e-3, "{transport}");
    }
    assert!(wait_s >= 12.0 * 0.0099 && wait_s < performance["wall_s"].as_f64().unwrap(), "{performance}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("pace: the plant waited for the controller in {periods} of 6000 periods")),
        "{stdout}"
    );
    same_records(&out, &reference, "slow controller");
}

#[test]
fn two_runs_at_once_do_not_see_each_other() {
    let dir = temp_dir("parallel");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let first = spawn(&strs(&active(&a, &SHORT)));
    let second = spawn(&strs(&active(&b, &SHORT)));
    let (first, second) = (watchdog(first, Duration::from_secs(60)), watchdog(second, Duration::from_secs(60)));
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(second.status.success(), "{}", stderr(&second));
    assert_eq!(std::fs::read(a.join("sync.log")).unwrap(), std::fs::read(b.join("sync.log")).unwrap());
}

#[test]
fn a_killed_controller_is_named_with_its_period_and_the_log_verifies() {
    let dir = temp_dir("kill");
    let child = spawn(&strs(&active(&dir, &LONG)));
    wait_for_log(&dir, 200_000);
    signal(&format!("rubsim-controller.*{}", dir.display()), "-KILL");
    let killed = Instant::now();
    let o = watchdog(child, Duration::from_secs(20));
    let detected = killed.elapsed();
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("the controller process died (while waiting for period k = "), "{e}");
    // The detection time is a figure, not a test: the watchdog bounds it.
    eprintln!("killed controller detected after {detected:?}");
    let records = verified_records(&dir);
    assert!(records > 1000, "{records} records");
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"failed\""));
}

#[test]
fn a_hung_controller_is_detected_within_the_peer_timeout() {
    let dir = temp_dir("stop");
    let child = spawn(&strs(&active(&dir, &[&LONG[..], &["--peer-timeout", "1"]].concat())));
    wait_for_log(&dir, 200_000);
    signal(&format!("rubsim-controller.*{}", dir.display()), "-STOP");
    let stopped = Instant::now();
    let o = watchdog(child, Duration::from_secs(20));
    // Detected after the 1 s timeout, the stopped controller killed after it: a figure, bounded
    // by the watchdog.
    eprintln!("hung controller detected and stopped after {:?}", stopped.elapsed());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("it hangs"), "{}", stderr(&o));
    verified_records(&dir);
}

#[test]
fn ctrl_c_stops_both_processes_and_keeps_the_log() {
    let dir = temp_dir("sigint");
    let child = spawn(&strs(&active(&dir, &LONG)));
    wait_for_log(&dir, 200_000);
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let o = watchdog(child, Duration::from_secs(20));
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let left =
        Command::new("pgrep").args(["-f", &format!("rubsim-(plant|controller).*{}", dir.display())]).output().unwrap();
    assert!(left.stdout.is_empty(), "processes left: {}", String::from_utf8_lossy(&left.stdout));
    verified_records(&dir);
}

#[test]
fn a_controller_of_another_protocol_version_is_rejected_at_the_handshake() {
    let dir = temp_dir("version");
    let wrapper = controller_with(&dir, "--protocol-version 99");
    let out = dir.join("run");
    let o = run(&strs(&active(&out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat())));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("protocol version 99"), "{}", stderr(&o));
}

#[test]
fn another_controller_binary_can_be_swapped_in() {
    let dir = temp_dir("swap");
    let positioner = bin("rubsim-ring-positioner");
    let o = run(&strs(&active(&dir, &[&SHORT[..], &["--controller", positioner.to_str().unwrap()]].concat())));
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let phase = csv.lines().next().unwrap().split(',').position(|c| c == "phase").unwrap();
    // The positioner never leaves "phase 0" and still commands currents.
    assert!(csv.lines().skip(1).all(|l| l.split(',').nth(phase) == Some("0")));
    let command_x = csv.lines().next().unwrap().split(',').position(|c| c == "command_x_a").unwrap();
    assert!(csv.lines().skip(1).any(|l| l.split(',').nth(command_x) != Some("0")));
}

#[test]
fn replay_against_the_controller_binary_agrees_and_finds_a_changed_parameter() {
    let dir = temp_dir("replay-binary");
    assert!(run(&strs(&active(&dir, &SHORT))).status.success());
    let log = dir.join("sync.log");
    let controller = bin("rubsim-controller");
    let same = run(&["replay", log.to_str().unwrap(), "--controller", controller.to_str().unwrap()]);
    assert!(same.status.success(), "{}", stderr(&same));
    assert!(String::from_utf8_lossy(&same.stdout).contains("no divergence in 6000 records"));
    let changed = run(&[
        "replay",
        log.to_str().unwrap(),
        "--controller",
        controller.to_str().unwrap(),
        "--set",
        "controller.f_perm=10.5",
    ]);
    assert_eq!(changed.status.code(), Some(1));
    let e = stderr(&changed);
    assert!(e.contains("first divergence at k = ") && e.contains("field `current_"), "{e}");
}

/// The run's service prefix, from its summary.
fn prefix_of(dir: &Path) -> String {
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let start = summary.find("two-process ").expect("a two-process run") + "two-process ".len();
    summary[start..].split('"').next().unwrap().to_string()
}

#[test]
fn a_non_finite_command_is_refused_and_no_service_is_left_behind() {
    let dir = temp_dir("nan");
    let wrapper = controller_with(&dir, "--fault-nan-at 1234");
    let out = dir.join("run");
    let o = run(&strs(&active(&out, &[&SHORT[..], &["--controller", wrapper.to_str().unwrap()]].concat())));
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("the controller process sent a bad command at k = 1234: current_x = NaN"), "{e}");
    assert_eq!(verified_records(&out), 1234);
    assert_eq!(protocol::ipc::services_under(&prefix_of(&out)).unwrap(), Vec::<String>::new());
}

#[test]
fn a_killed_controller_leaves_no_service_behind() {
    let dir = temp_dir("residue");
    let child = spawn(&strs(&active(&dir, &LONG)));
    wait_for_log(&dir, 100_000);
    // While the run goes, its services exist (so the check below can fail).
    let plant = Command::new("pgrep").args(["-af", &format!("rubsim-plant.*{}", dir.display())]).output().unwrap();
    let line = String::from_utf8_lossy(&plant.stdout).into_owned();
    let prefix =
        line.split_whitespace().skip_while(|w| *w != "--service").nth(1).expect("the plant's --service").to_string();
    assert!(protocol::ipc::services_under(&prefix).unwrap().len() >= 5, "services of a running co-simulation");
    signal(&format!("rubsim-controller.*{}", dir.display()), "-KILL");
    let o = watchdog(child, Duration::from_secs(20));
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(prefix_of(&dir), prefix);
    assert_eq!(protocol::ipc::services_under(&prefix).unwrap(), Vec::<String>::new());
}

#[test]
fn on_one_cpu_a_busy_polling_wait_is_warned_of_and_the_run_still_matches() {
    // Measured: under a one-CPU affinity the two processes share the core, and with the hybrid
    // wait the active reference run took 11.0 s instead of 1.2 s.
    let dir = temp_dir("one-cpu");
    let mut ran = Vec::new();
    for wait in ["hybrid", "block"] {
        let out = dir.join(wait);
        let args = active(&out, &[&SHORT[..], &["--wait", wait, "--force"]].concat());
        let child = Command::new("taskset")
            .args(["-c", "0"])
            .arg(bin("rubsim"))
            .args(&args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("taskset");
        let o = watchdog(child, Duration::from_secs(120));
        assert!(o.status.success(), "{wait}: {}", stderr(&o));
        let warned = stderr(&o).contains("only 1 CPU is available to this run");
        assert_eq!(warned, wait == "hybrid", "{wait}: {}", stderr(&o));
        ran.push(std::fs::read(out.join("sync.log")).unwrap());
    }
    assert_eq!(ran[0], ran[1], "the wait mode changed the run");
}
