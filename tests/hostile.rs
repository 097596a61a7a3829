//! A hostile corpus (issue 8): scenario files, `--set` forms, command-line flags and logs that a
//! careless or hostile user gives. Every case must exit with 2, name the key or the path in its
//! message, and never panic.

use std::path::{Path, PathBuf};

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{bin, rubsim, stderr};

const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
const MAP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../studies/robustness-map.toml");
const SHORT: [&str; 6] =
    ["--set", "unbalance.t_on=0.05", "--set", "timing.t_end=0.3", "--set", "metrics.steady_window=0.1"];

/// One case: its name, the arguments, and the texts its message must hold.
struct Case {
    name: &'static str,
    args: Vec<String>,
    needles: Vec<String>,
}

fn case(name: &'static str, args: &[&str], needles: &[&str]) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// The cases that did not exit 2 with their texts and without a panic, one line each.
fn not_refused(cases: &[Case]) -> Vec<String> {
    let mut failures = Vec::new();
    for c in cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let o = rubsim(&args);
        let e = stderr(&o);
        if o.status.code() != Some(2) || e.contains("panicked") || !c.needles.iter().all(|n| e.contains(n.as_str())) {
            failures.push(format!("{} ({:?}): exit {:?}, {e}", c.name, c.args, o.status.code()));
        }
    }
    failures
}

fn file(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path.display().to_string()
}

/// A short passive run and its log, to damage.
fn recorded(dir: &Path) -> PathBuf {
    let out = dir.join("recorded");
    let mut args = vec!["run", PASSIVE, "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SHORT);
    let o = rubsim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

/// Scenario files: empty, not TOML, unknown keys, wrong types, broken rules; as a file, a
/// directory or nothing there.
fn scenario_cases(dir: &Path) -> Vec<Case> {
    let mut cases = Vec::new();
    let mode = "mode = \"passive\"\n";
    for (name, text, needle) in [
        ("empty file", String::new(), "mode"),
        ("comments only", "# nothing here\n".to_string(), "mode"),
        ("not TOML", "this is = not toml =\n".to_string(), "not valid TOML"),
        ("duplicate key", format!("{mode}[ring]\nclearance = 1e-3\nclearance = 2e-3\n"), "duplicate key at line 4"),
        ("unknown top-level key", format!("{mode}colour = 1\n"), "colour"),
        ("mode of the wrong type", "mode = 3\n".to_string(), "mode"),
        ("unknown mode", "mode = \"semi\"\n".to_string(), "mode"),
        ("negative element count", format!("{mode}[shaft]\nelements = -1\n"), "shaft.elements"),
        ("disc without its fields", format!("{mode}[[discs]]\nname = \"a\"\n"), "discs"),
        ("control characters in the name", format!("{mode}name = \"a\\u001b[31mred\"\n"), "name"),
        ("controller on a passive ring", format!("{mode}[controller]\nf_perm = 3.0\n"), "controller"),
        (
            "spin profile running backwards",
            format!("{mode}[spin]\nprofile = [[1.0, 100.0], [0.5, 200.0]]\n"),
            "spin.profile.1",
        ),
    ] {
        let path = file(dir, &format!("{}.toml", name.replace(' ', "-")), text.as_bytes());
        cases.push(case(name, &["check", &path], &[needle]));
    }
    let garbage = file(dir, "garbage.toml", &[0xff, 0xfe, 0x00, 0x81]);
    cases.push(case("binary garbage", &["check", &garbage], &[&garbage]));
    cases.push(case("no such scenario", &["check", "/nonexistent/s.toml"], &["/nonexistent/s.toml"]));
    let directory = dir.display().to_string();
    cases.push(case("a directory as scenario", &["check", &directory], &[&directory]));
    cases
}

/// `--set` forms: the key, the value and the rule of each.
fn set_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for (set, needle) in [
        ("ring.clearance", "KEY=VALUE"),
        ("=1", "dotted path"),
        ("ring..clearance=1", "dotted path"),
        ("ring.clearance=abc", "ring.clearance"),
        ("ring.clearance=nan", "ring.clearance"),
        ("ring.clearance=inf", "ring.clearance"),
        ("ring.clearance=-inf", "ring.clearance"),
        ("timing.t_end=1e300", "timing.t_end"),
        ("timing.dt_controller=1.5e-5", "timing.dt_controller"),
        ("discs.9.width=1", "out of range"),
        ("discs.x=1", "index it with a number"),
        ("spin.speed_rpm=1e9", "spin.speed_rpm"),
        ("contact.mu=1e6", "contact.mu"),
        ("unbalance.kind=\"spring\"", "unbalance.kind"),
        ("name=\"bell\\u0007\"", "name"),
        ("solver.r_factor=2", "solver.r_factor"),
    ] {
        cases.push(case("--set", &["check", PASSIVE, "--set", set], &[needle]));
    }
    for (set, needle) in
        [("controller.target_limit=2e-3", "controller.target_limit"), ("controller.nosuch=1", "nosuch")]
    {
        cases.push(case("--set on the controller", &["check", ACTIVE, "--set", set], &[needle]));
    }
    cases
}

/// Command-line flags of `run`, `paper`, `robustness`, `study`, `modes` and `compare`; `run` is
/// an earlier run directory, `out` a fresh one.
fn flag_cases(dir: &Path, run: &Path, out: &str) -> Vec<Case> {
    let mut cases = Vec::new();
    let not_executable = file(dir, "not-executable.sh", b"#!/bin/sh\nexit 0\n");
    let a_file = file(dir, "a-file", b"x");
    let no_interpreter = file(dir, "no-interpreter.py", b"#!/nonexistent/python3\nprint()\n");
    let no_env_interpreter = file(dir, "no-env-interpreter.py", b"#!/usr/bin/env -S rubsim-no-such-python -u\n");
    for script in [&no_interpreter, &no_env_interpreter] {
        std::fs::set_permissions(script, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    }
    let controller = bin("rubsim-controller").display().to_string();
    for (name, extra, needle) in [
        ("peer timeout too long", vec!["--peer-timeout", "1e300"], "--peer-timeout"),
        ("peer timeout too short", vec!["--peer-timeout", "1e-300"], "--peer-timeout"),
        ("peer timeout not a number", vec!["--peer-timeout", "nan"], "--peer-timeout"),
        ("unknown wait mode", vec!["--wait", "sometimes"], "--wait"),
        ("missing controller", vec!["--controller", "/nonexistent/controller"], "/nonexistent/controller"),
        ("controller not executable", vec!["--controller", &not_executable], "not executable"),
        ("controller's interpreter missing", vec!["--controller", &no_interpreter], "/nonexistent/python3"),
        ("controller's env interpreter missing", vec!["--controller", &no_env_interpreter], "rubsim-no-such-python"),
    ] {
        let mut args = vec!["run", ACTIVE, "--out", &out];
        args.extend(extra);
        cases.push(case(name, &args, &[needle]));
    }
    cases.push(case(
        "controller on a passive run",
        &["run", PASSIVE, "--out", out, "--controller", &controller],
        &["passive"],
    ));
    cases.push(case("--out is a file", &["run", PASSIVE, "--out", &a_file], &[&a_file]));
    let earlier = run.display().to_string();
    cases.push(case("--out holds an earlier run", &["run", PASSIVE, "--out", &earlier], &["--force"]));
    cases.push(case("--out cannot be created", &["run", PASSIVE, "--out", "/proc/rubsim/out"], &["/proc/rubsim/out"]));
    cases.push(case(
        "no jobs",
        &["paper", "--out", out, "--map", MAP, "--baseline", PASSIVE, "--active", ACTIVE, "--jobs", "0"],
        &["--jobs"],
    ));
    cases.push(case(
        "negative mount stiffness",
        &["paper", "--out", out, "--map", MAP, "--baseline", PASSIVE, "--active", ACTIVE, "--mount-stiffness", "-1"],
        &["--mount-stiffness"],
    ));
    cases.push(case(
        "mount of three numbers",
        &["robustness", "--out", out, "--map", MAP, "--baseline", PASSIVE, "--active", ACTIVE, "--mount", "1,2,3"],
        &["--mount"],
    ));
    cases.push(case("study --best on a file", &["study", MAP, "--best"], &["--best", "output directory"]));
    cases.push(case(
        "study file missing",
        &["study", "/nonexistent/study.toml", "--out", out],
        &["/nonexistent/study.toml"],
    ));
    cases.push(case("study without --out", &["study", MAP], &["--out"]));
    cases.push(case(
        "study merge of nothing there",
        &["study", "merge", "/nonexistent", "--out", out],
        &["/nonexistent"],
    ));
    cases.push(case(
        "map that is not a study file",
        &["robustness", "--out", out, "--map", PASSIVE, "--baseline", PASSIVE, "--active", ACTIVE],
        &["passive-500rpm.toml", "unknown field"],
    ));
    cases.push(case(
        "active baseline",
        &["paper", "--out", out, "--map", MAP, "--baseline", ACTIVE, "--active", ACTIVE],
        &["--baseline"],
    ));
    let plot = dir.join("c.svg").display().to_string();
    cases.push(case("no speed range", &["modes", PASSIVE, "--plot", &plot, "--max-rpm", "0"], &["--max-rpm"]));
    cases.push(case("speed not a number", &["modes", PASSIVE, "--speeds", "nan"], &["--speeds"]));
    cases.push(case("compare one run", &["compare", &earlier], &["two run directories"]));
    cases
}

/// Sync logs: missing, not a log, empty, without or with an edited scenario, and replays of them.
fn log_cases(dir: &Path, log: &str) -> Vec<Case> {
    let mut cases = Vec::new();
    let directory = dir.display().to_string();
    let not_a_log = file(dir, "not-a-log", b"hello, this is text");
    let empty_log = file(dir, "empty.log", b"");
    cases.push(case("no such log", &["log", "/nonexistent/sync.log", "--csv"], &["/nonexistent/sync.log"]));
    cases.push(case("a directory as log", &["log", &directory, "--csv"], &[&directory]));
    cases.push(case("not a log", &["log", &not_a_log, "--csv"], &[&not_a_log, "not a rubsim sync log"]));
    cases.push(case("empty log", &["log", &empty_log, "--csv"], &[&empty_log]));
    let lonely = dir.join("lonely");
    std::fs::create_dir_all(&lonely).unwrap();
    std::fs::copy(log, lonely.join("sync.log")).unwrap();
    let lonely_log = lonely.join("sync.log").display().to_string();
    cases.push(case("log without its scenario", &["replay", &lonely_log, "--plant"], &["scenario.toml"]));
    let edited = dir.join("edited");
    std::fs::create_dir_all(&edited).unwrap();
    std::fs::copy(log, edited.join("sync.log")).unwrap();
    std::fs::write(edited.join("scenario.toml"), "mode = \"passive\"\nname = \"other\"\n").unwrap();
    let edited_log = edited.join("sync.log").display().to_string();
    cases.push(case("log with an edited scenario", &["replay", &edited_log, "--plant"], &["hash differs"]));
    cases.push(case(
        "replay with a bad --set",
        &["replay", log, "--in-process", "--set", "ring.mass=-1"],
        &["ring.mass"],
    ));
    cases.push(case("replay of nothing", &["replay", log], &["say what to replay"]));
    cases.push(case(
        "replay with a missing controller",
        &["replay", log, "--controller", "/nonexistent/c"],
        &["/nonexistent/c"],
    ));
    cases
}

#[test]
fn every_hostile_input_exits_2_naming_what_is_wrong_without_a_panic() {
    let dir = support::temp_dir("hostile", "corpus");
    let run = recorded(&dir);
    let log = run.join("sync.log").display().to_string();
    let out = dir.join("out").display().to_string();
    let mut cases = scenario_cases(&dir);
    cases.extend(set_cases());
    cases.extend(flag_cases(&dir, &run, &out));
    cases.extend(log_cases(&dir, &log));
    assert!(cases.len() >= 40, "{} cases", cases.len());
    let failures = not_refused(&cases);
    eprintln!("{} hostile cases, {} not refused as they should be", cases.len(), failures.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Issue 31, items 10 and 11: an output path never names an input of the command, a record of
/// a run or a device; an input that is a FIFO or a device is refused before it is read (a FIFO
/// blocked, /dev/zero read until memory ran out); replaying a controller from a passive log is
/// bad input. Each exits 2, names what is wrong, and the run's log is whole afterwards.
#[test]
fn outputs_never_replace_inputs_and_inputs_are_regular_files() {
    let dir = support::temp_dir("hostile", "outputs");
    let run = recorded(&dir);
    let log = run.join("sync.log");
    let before = std::fs::read(&log).unwrap();
    let other = dir.join("other");
    let mut args = vec!["run", PASSIVE, "--out", other.to_str().unwrap(), "--set", "ring.mount_stiffness=1e5"];
    args.extend_from_slice(&SHORT);
    let o = rubsim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let mkfifo = |path: &Path| assert!(std::process::Command::new("mkfifo").arg(path).status().unwrap().success());
    let fifo = dir.join("fifo.toml");
    mkfifo(&fifo);
    // A run directory whose records are FIFOs: every reader of a record opened it and blocked,
    // deaf to SIGTERM (the re-probe of issue 31).
    let piped = dir.join("piped");
    std::fs::create_dir_all(&piped).unwrap();
    for name in ["sync.log", "summary.json", "study.json"] {
        mkfifo(&piped.join(name));
    }
    let piped_log = piped.join("sync.log").display().to_string();
    let piped_dir = piped.display().to_string();
    let (log, run, other, fifo) =
        (log.to_str().unwrap(), run.to_str().unwrap(), other.to_str().unwrap(), fifo.to_str().unwrap());
    let out = dir.join("out").display().to_string();
    let controller = bin("rubsim-controller").display().to_string();
    let cases = [
        case("log onto its own log", &["log", log, "--csv", "--out", log], &["--out", "is an input of this command"]),
        case("compare onto a run's log", &["compare", run, other, "--json", log], &["is the `sync.log` of a run"]),
        case("compare onto a device", &["compare", run, other, "--json", "/dev/null"], &["not a regular file"]),
        case("fmu onto a device", &["fmu", PASSIVE, "--out", "/dev/full"], &["/dev/full", "not a regular file"]),
        case("a FIFO as scenario", &["check", fifo], &[fifo, "not a regular file"]),
        case("a device as scenario", &["check", "/dev/zero"], &["/dev/zero", "not a regular file"]),
        case("a FIFO as study", &["study", fifo, "--out", &out], &[fifo, "not a regular file"]),
        case("controller replay of a passive log", &["replay", log, "--in-process"], &["passive run", "--plant"]),
        case("binary replay of a passive log", &["replay", log, "--controller", &controller], &["passive run"]),
        case("a FIFO as log", &["log", &piped_log, "--csv"], &["not a regular file"]),
        case("a FIFO as log to replay", &["replay", &piped_log, "--plant"], &["not a regular file"]),
        case("a run whose summary is a FIFO", &["compare", run, &piped_dir], &["not a regular file"]),
        case("a study whose study.json is a FIFO", &["study", &piped_dir, "--best"], &["not a regular file"]),
        case(
            "a shard whose study.json is a FIFO",
            &["study", "merge", &piped_dir, "--out", &out],
            &["not a regular file"],
        ),
    ];
    let failures = not_refused(&cases);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(std::fs::read(log).unwrap(), before, "the run's sync.log was changed");
}
