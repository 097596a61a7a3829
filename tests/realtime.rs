//! The real-time paced mode end to end (issue 14, docs/realtime.md): a controller that sleeps
//! past its deadline every fifth period misses exactly those periods, the hold policy keeps the
//! run going and holds the last command, the stop policy stops it naming the period, and the
//! sync log of the paced run replays bit for bit, misses included. Every run has a watchdog and
//! its own service prefix. The controller period is 50 ms here, so the margins (25 ms either side
//! of each deadline) dwarf the wake-up jitter of a loaded 2-core machine (up to 15 ms was seen
//! with four busy loops beside the tests), and ΔtS is 1e-4 s, so the plant's 500 steps per period
//! take ~1.5 ms. With 20 ms periods, ΔtS = 1e-5 s and 10 ms margins, the 2 000 steps per period
//! took 5–11 ms, and on a CI machine whose core 0 (where paced plants pin) was shared by the two
//! paced runs of this file they overran the period.

use std::path::Path;

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{controller_with, rubsim, stderr};

const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
/// 20 periods of 50 ms: ΔtC = 500 ΔtS, the unbalance from t = 0.25 s.
const PACED: [&str; 10] = [
    "--set",
    "timing.dt_controller=0.05",
    "--set",
    "timing.dt_plant=1e-4",
    "--set",
    "unbalance.t_on=0.25",
    "--set",
    "timing.t_end=1.0",
    "--set",
    "metrics.steady_window=0.25",
];
/// The slow controller: it sleeps 75 ms (1.5 ΔtC) before answering periods 4, 9, 14 and 19.
const SLOW: &str = "--fault-slow-every 5 --fault-slow-by 0.075";

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("a summary")).unwrap()
}

/// The periods `realtime.csv` marks as held.
fn held_periods(dir: &Path) -> Vec<u64> {
    let text = std::fs::read_to_string(dir.join("realtime.csv")).expect("realtime.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(plant::pacing::REALTIME_CSV_HEADER));
    lines.filter(|l| l.ends_with(",1")).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect()
}

fn paced_run(name: &str, policy: &str) -> (std::process::Output, std::path::PathBuf) {
    let dir = support::temp_dir("realtime", name);
    let wrapper = controller_with(&dir, SLOW);
    let out = dir.join("run");
    let mut args = vec!["run", ACTIVE, "--out", out.to_str().unwrap(), "--realtime", "--miss", policy];
    args.extend(["--controller", wrapper.to_str().unwrap()]);
    args.extend(PACED);
    (rubsim(&args), out)
}

/// Hold: the misses are exactly the slow periods, each holds the command before it, the late
/// answers are measured 25 ms after their deadline, and the paced run's log replays the plant
/// bit for bit.
#[test]
fn a_slow_controller_misses_exactly_its_slow_periods_and_the_run_replays() {
    let (o, out) = paced_run("hold", "hold");
    assert!(o.status.success(), "{}", stderr(&o));
    let report = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(report.contains("misses: 4 (first at k = 4)"), "{report}");
    assert_eq!(held_periods(&out), [4, 9, 14, 19]);
    let rt = &summary(&out)["realtime"];
    assert_eq!(
        (rt["misses"].as_u64(), rt["first_miss"].as_u64(), rt["periods"].as_u64()),
        (Some(4), Some(4), Some(20))
    );
    assert_eq!(rt["miss_policy"], "hold");
    // A late answer comes 75 ms after y_k, 25 ms after its deadline; the last one never.
    let max = rt["lateness"]["max_s"].as_f64().unwrap();
    assert!((0.0125..0.05).contains(&max), "largest lateness {max} s");
    assert_eq!(rt["misses_unseen"].as_u64(), Some(1));
    assert!(out.join("lateness.svg").is_file());

    // The log records what the plant applied: a held period repeats the command before it.
    let log = rubsim(&["log", out.join("sync.log").to_str().unwrap(), "--csv"]);
    let text = String::from_utf8_lossy(&log.stdout).into_owned();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 20);
    for k in [4usize, 9, 14, 19] {
        assert_eq!(rows[k][11], "1", "period {k} is held");
        assert_eq!(rows[k][7..10], rows[k - 1][7..10], "period {k} holds the command of period {}", k - 1);
    }
    assert!(rows.iter().enumerate().all(|(k, r)| (r[11] == "1") == [4, 9, 14, 19].contains(&k)));

    let replay = rubsim(&["replay", out.join("sync.log").to_str().unwrap(), "--plant"]);
    assert!(replay.status.success(), "{}", stderr(&replay));
    assert!(String::from_utf8_lossy(&replay.stdout).contains("no divergence in 20 records"));
    let controller = rubsim(&["replay", out.join("sync.log").to_str().unwrap(), "--in-process"]);
    assert!(controller.status.success(), "held records are not compared: {}", stderr(&controller));
}

/// Stop: the first slow period ends the run with an error naming it; the records before it
/// are kept and the summary says why.
#[test]
fn the_stop_policy_ends_the_run_at_the_first_miss() {
    let (o, out) = paced_run("stop", "stop");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("the controller missed its deadline: no command for period k = 4 by t_{k+1} = 0.25 s"), "{e}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    assert_eq!((s["realtime"]["misses"].as_u64(), s["realtime"]["first_miss"].as_u64()), (Some(1), Some(4)));
    assert_eq!(support::verified_records(&out), 4);
}

/// The real-time flags are refused where they mean nothing: a passive scenario has no
/// controller process, the in-process mode no transport, and the priority range is 1–99.
#[test]
fn realtime_options_are_refused_where_they_do_not_apply() {
    let dir = support::temp_dir("realtime", "refused");
    let passive = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
    let out = dir.join("run");
    let o = rubsim(&["run", passive, "--out", out.to_str().unwrap(), "--realtime"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--realtime") && stderr(&o).contains("passive scenario"), "{}", stderr(&o));
    let o = rubsim(&["run", ACTIVE, "--out", out.to_str().unwrap(), "--realtime", "--in-process"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = rubsim(&["run", ACTIVE, "--out", out.to_str().unwrap(), "--realtime", "--fifo-priority", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--fifo-priority"), "{}", stderr(&o));
    let o = rubsim(&["run", ACTIVE, "--out", out.to_str().unwrap(), "--miss", "stop"]);
    assert_eq!(o.status.code(), Some(2), "--miss needs --realtime: {}", stderr(&o));
}

/// A controller that stops answering a paced run of the reference's 0.1 ms periods (it sleeps
/// 30 s at period 1999) ends the run after the peer timeout, not after its sleep: the plant's
/// wait near a deadline never rounds to "wait for ever", and an overrunning plant still checks
/// its peer. Before, the 1 s run stalled for 40 s and ended `ok` with 8 000 misses.
#[test]
fn a_controller_that_stops_answering_a_paced_run_is_reported_after_the_peer_timeout() {
    let dir = support::temp_dir("realtime", "stopped");
    let wrapper = controller_with(&dir, "--fault-slow-every 2000 --fault-slow-by 30");
    let out = dir.join("run");
    let o = rubsim(&[
        "run",
        ACTIVE,
        "--out",
        out.to_str().unwrap(),
        "--realtime",
        "--peer-timeout",
        "0.5",
        "--controller",
        wrapper.to_str().unwrap(),
        "--set",
        "timing.t_end=1.0",
        "--set",
        "unbalance.t_on=0.01",
        "--set",
        "metrics.steady_window=0.1",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("the controller process sent nothing for") && e.contains("it hangs"), "{e}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert!(
        support::processes(&format!("rubsim-controller.*{}", dir.display())).is_empty(),
        "the controller outlived the run"
    );
}
