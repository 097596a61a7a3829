//! End-to-end tests of `rubsim study` on a shortened scenario: a 2×2 study's table against its
//! runs' summaries, a killed study resumed without redoing a finished point, and bad input
//! refused before any run. The shards and their merge are in tests/study_merge.rs.

#[path = "study_support.rs"]
#[allow(dead_code)]
mod study_support;
#[path = "support.rs"]
#[allow(dead_code)]
mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use study_support::{ok, spawn_study, study, summary_number, write_study};
use support::{rubsim, stderr, temp_dir, watchdog};

#[test]
fn a_two_by_two_study_gives_its_table() {
    let dir = temp_dir("study", "table");
    let spec = write_study(&dir, "");
    let out = dir.join("out");
    let o = study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2", "--quiet"], &[]);
    ok(&o);
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let header = &rows[0];
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    assert_eq!(rows.len(), 1 + 2 + 4, "{csv}");
    let (base, force, f_perm) = (column("base"), column("unbalance.force"), column("controller.f_perm"));
    let described: Vec<(&str, &str, &str)> = rows[1..].iter().map(|r| (r[base], r[force], r[f_perm])).collect();
    assert_eq!(
        described,
        [
            ("stiff ring", "20", ""),
            ("stiff ring", "30", ""),
            ("paper's law", "20", "8"),
            ("paper's law", "20", "12"),
            ("paper's law", "30", "8"),
            ("paper's law", "30", "12"),
        ]
    );
    // Every metric cell is its run's summary, and the paper's reductions are recomputed from the
    // two summaries at the same F_u.
    let peak = column("contact.peak_force_n");
    let reduction = column("paper.force_reduction");
    for (p, row) in rows[1..].iter().enumerate() {
        let point = out.join(format!("points/{p:04}"));
        let own = summary_number(&point, &["contact", "peak_force_n"]);
        assert_eq!(row[peak].parse::<f64>().unwrap().to_bits(), own.to_bits(), "point {p}");
        assert_eq!(row[column("status")], "complete");
        if p >= 2 {
            let baseline =
                summary_number(&out.join(format!("points/{:04}", (p - 2) / 2)), &["contact", "peak_force_n"]);
            let expected = 1.0 - own / baseline;
            assert!((row[reduction].parse::<f64>().unwrap() - expected).abs() <= 1e-15, "point {p}");
            assert!(["true", "false"].contains(&row[column("paper")]));
        } else {
            assert_eq!(row[column("paper")], "", "the baseline is not judged against itself");
        }
    }
    for file in ["study.json", "pareto.svg", "heatmap-0-contact-peak-force-n.svg"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    let best = study(&[out.to_str().unwrap(), "--best"], &[]);
    ok(&best);
    let text = String::from_utf8_lossy(&best.stdout);
    assert!(text.contains("1. ") && text.contains("Pareto front of contact.peak_force_n"), "{text}");
    // The study's points reuse the decomposition of the rotor block they share; each point's
    // resolved scenario, run in a process of its own, gives its files to the byte.
    for p in [0, 5] {
        let point = out.join(format!("points/{p:04}"));
        let alone = dir.join(format!("alone-{p}"));
        let scenario = point.join("scenario.toml");
        let run =
            support::spawn(&["run", scenario.to_str().unwrap(), "--in-process", "--out", alone.to_str().unwrap()]);
        ok(&watchdog(run, Duration::from_secs(60)));
        for file in ["timeseries.csv", "sync.log"] {
            assert!(
                std::fs::read(point.join(file)).unwrap() == std::fs::read(alone.join(file)).unwrap(),
                "point {p}: {file}"
            );
        }
    }
}

#[test]
fn a_killed_study_resumes_without_redoing_a_finished_point() {
    let dir = temp_dir("study", "resume");
    let spec = write_study(&dir, "");
    let out = dir.join("out");
    let args = [spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "1", "--quiet"];
    let mut child = spawn_study(&args);
    let first = out.join("points/0000/outcome.json");
    let start = Instant::now();
    while !first.exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "the first point never finished");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let finished: Vec<(usize, Vec<u8>)> = (0..6)
        .filter_map(|p| std::fs::read(out.join(format!("points/{p:04}/outcome.json"))).ok().map(|b| (p, b)))
        .collect();
    assert!(finished.len() < 6, "the kill came after the last point; the test needs a cut-off one");
    let o = study(&args[..args.len() - 1], &[]);
    ok(&o);
    let kept = format!("resuming, {} finished points kept", finished.len());
    assert!(stderr(&o).contains(&kept), "{}", stderr(&o));
    for (p, bytes) in &finished {
        assert_eq!(
            &std::fs::read(out.join(format!("points/{p:04}/outcome.json"))).unwrap(),
            bytes,
            "point {p} was redone"
        );
    }
    // The resumed table is a fresh run's.
    let fresh = dir.join("fresh");
    ok(&study(&[spec.to_str().unwrap(), "--out", fresh.to_str().unwrap(), "--quiet"], &[]));
    assert_eq!(std::fs::read(out.join("study.csv")).unwrap(), std::fs::read(fresh.join("study.csv")).unwrap());
    // A restart of a finished study reruns nothing.
    let again = study(&args[..args.len() - 1], &[]);
    ok(&again);
    assert!(
        stderr(&again).contains("resuming, 6 finished points kept, 0 cut off and rerun, 0 to run"),
        "{}",
        stderr(&again)
    );
}

#[test]
fn bad_input_is_refused_before_any_run() {
    let dir = temp_dir("study", "refused");
    let out = dir.join("out");
    // Four crossed lists of 100 values: 1e8 points a base, beyond the million a study may have.
    let hundred = format!("[{}]", (1..=100).map(|i| format!("{i}.0")).collect::<Vec<_>>().join(", "));
    let crossed: String = ["ring.mount_damping", "ring.mount_stiffness", "ring.mass", "unbalance.phase"]
        .iter()
        .map(|k| format!("[[vary]]\nkey = \"{k}\"\nvalues = {hundred}\nbases = [\"paper's law\"]\n"))
        .collect();
    let cases: [(&str, &str); 8] = [
        // Sizes that would fill the memory before the first run (issue 31, item 5).
        ("[[vary]]\nkey = \"ring.mount_damping\"\nrange = [200.0, 5000.0]\ncount = 100000000\nbases = [\"paper's law\"]\n", "`vary[2].count` = 100000000: must be ≤ 1000000"),
        ("[[vary]]\nkey = \"ring.mount_damping\"\nrange = [200.0, 5000.0]\nbases = [\"paper's law\"]\n[sample]\nmethod = \"latin-hypercube\"\ncount = 1000000000\nseed = 1\n", "`sample.count` = 1000000000: must be ≤ 1000000"),
        (&crossed, "a study has at most 1000000 points"),
        // A value the controller refuses: the first point with it is named.
        ("[[vary]]\nkey = \"controller.approach_alpha\"\nvalues = [3000.0, -1.0]\nbases = [\"paper's law\"]\n", "point 3 (base `paper's law`, unbalance.force=20.0, controller.f_perm=8.0, controller.approach_alpha=-1.0): `controller.approach_alpha` = -1"),
        ("[[vary]]\nkey = \"controller.alfa\"\nvalues = [1.0]\nbases = [\"paper's law\"]\n", "unknown field `alfa`"),
        ("[[vary]]\nkye = \"ring.clearance\"\n", "`vary[2].kye`: unknown field `kye`"),
        ("[[criterion]]\nname = \"x\"\nkind = \"bound\"\nmetric = \"contact.peak_force\"\nmax = 1.0\n", "`criterion[2].metric` = \"contact.peak_force\""),
        ("[sample]\nmethod = \"latin-hypercube\"\ncount = 0\nseed = 1\n", "`sample.count` = 0"),
    ];
    for (extra, message) in cases {
        let spec = write_study(&dir, extra);
        let o = study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap()], &[]);
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(message), "{extra}: {}", stderr(&o));
        assert!(!out.exists(), "{extra}: nothing may run or be written");
    }
    let o =
        rubsim(&["study", "--shard", "2/2", dir.join("study.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("0 ≤ I < N"), "{}", stderr(&o));
}

/// The same points as co-simulations (plant and controller over iceoryx2, each run on its own
/// service prefix) give the in-process table bit for bit.
#[test]
fn cosim_points_give_the_in_process_table() {
    let dir = temp_dir("study", "cosim");
    let spec = write_study(&dir, "");
    let text = std::fs::read_to_string(&spec).unwrap().replace("values = [8.0, 12.0]", "values = [12.0]");
    std::fs::write(&spec, text.replace("values = [20.0, 30.0]", "values = [30.0]")).unwrap();
    let (inside, apart) = (dir.join("in-process"), dir.join("cosim"));
    ok(&study(&[spec.to_str().unwrap(), "--out", inside.to_str().unwrap(), "--quiet"], &[]));
    ok(&study(&[spec.to_str().unwrap(), "--out", apart.to_str().unwrap(), "--quiet", "--cosim", "--jobs", "1"], &[]));
    let summary = std::fs::read_to_string(apart.join("points/0001/summary.json")).unwrap();
    assert!(summary.contains("\"transport\": \"two-process"), "{summary}");
    assert_eq!(std::fs::read(inside.join("study.csv")).unwrap(), std::fs::read(apart.join("study.csv")).unwrap());
}

/// A point whose run fails (a contact solver allowed one iteration) is recorded with its error;
/// the others run, and the study ends normally (exit 0: a failed point is a result).
#[test]
fn a_failed_point_is_recorded_and_the_study_goes_on() {
    let dir = temp_dir("study", "failed");
    let spec = write_study(
        &dir,
        "[[vary]]\nkey = \"solver.max_iterations\"\nvalues = [10000, 1]\nbases = [\"paper's law\"]\n",
    );
    let text = std::fs::read_to_string(&spec).unwrap().replace("values = [8.0, 12.0]", "values = [12.0]");
    std::fs::write(&spec, text.replace("values = [20.0, 30.0]", "values = [30.0]")).unwrap();
    let out = dir.join("out");
    let o = study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"], &[]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("3 points recorded (1 failed)"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[1].contains(",complete,,") && rows[2].contains(",complete,,"), "{csv}");
    assert!(rows[3].contains(",failed,\"contact solver did not converge at t = "), "{}", rows[3]);
    // A failed run has no metrics and no verdict, and does not pass.
    assert!(rows[3].ends_with(",,false,2"), "{}", rows[3]);
}

/// Ctrl-C during a co-simulated study (whose supervisors catch the signal) stops the study with
/// exit 1: the interrupted point is left unfinished, no further point starts, and the restart
/// reruns it, giving the in-process table.
#[test]
fn an_interrupted_cosim_study_stops_and_resumes() {
    let dir = temp_dir("study", "interrupted");
    let spec = write_study(&dir, "");
    let out = dir.join("out");
    let args = [spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "1", "--quiet", "--cosim"];
    let child = spawn_study(&args);
    // Points 0 and 1 are the stiff ring (in process); point 2 is the first co-simulation.
    let start = Instant::now();
    while !out.join("points/0002/controller.log").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "the first co-simulation never started");
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let o = watchdog(child, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("the study was interrupted"), "{}", stderr(&o));
    assert!(!out.join("points/0002/outcome.json").exists(), "an interrupted point is not finished");
    assert!(!out.join("points/0003").exists(), "no point starts after the signal");
    let resumed = study(&args, &[]);
    ok(&resumed);
    let fresh = dir.join("fresh");
    ok(&study(&[spec.to_str().unwrap(), "--out", fresh.to_str().unwrap(), "--quiet"], &[]));
    assert_eq!(std::fs::read(out.join("study.csv")).unwrap(), std::fs::read(fresh.join("study.csv")).unwrap());
}

/// Ctrl-C during an in-process study stops the point in flight at a period's end, with its
/// records whole and its summary written: the point is left unfinished, no further point
/// starts, and the restart reruns it. Before, the signal ended the process at once, and the
/// point's last batch of records (up to 50 ms) was lost.
#[test]
fn an_interrupted_study_in_process_keeps_the_records_of_its_point() {
    let dir = temp_dir("study", "interrupted-in-process");
    let spec = write_study(&dir, "");
    // Points of 3 s, not 1.3 s: a 1.3 s point ran to its end between the log's first flush and
    // the signal in one run of 25 on two loaded cores.
    let text = std::fs::read_to_string(&spec).unwrap().replace("timing.t_end=1.3", "timing.t_end=3.0");
    std::fs::write(&spec, text).unwrap();
    let out = dir.join("out");
    let args = [spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "1", "--quiet"];
    let child = spawn_study(&args);
    let point = out.join("points/0000");
    support::wait_for_log(&point, 20_000);
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let o = watchdog(child, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("the study was interrupted") && stderr(&o).contains("Ctrl-C"), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(point.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "failed");
    let records = support::verified_records(&point);
    let rows = std::fs::read_to_string(point.join("timeseries.csv")).unwrap().lines().count() - 1;
    assert_eq!(rows, records, "the time series and the log hold the same periods");
    assert!(records < 30_000, "stopped mid-run: {records} of 30 000 periods");
    assert!(!point.join("outcome.json").exists(), "an interrupted point is not finished");
    assert!(!out.join("points/0001").exists(), "no point starts after the signal");
    ok(&study(&args, &[]));
    assert!(point.join("outcome.json").exists());
}

/// Every study shipped in `studies/` loads and passes every check a run makes before its first
/// point (each point's scenario resolved and validated), so none is found broken only when run.
#[test]
fn every_shipped_study_is_checked_before_it_is_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../studies");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    for file in &files {
        let plan = rubsim_orchestrator::study::Plan::load(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert!(!plan.points.is_empty(), "{}", file.display());
    }
}

/// Issue 31, item 8: a study's `points/` replaced by a link to a directory outside it. Resume
/// deleted and refilled the points through the link; now it refuses (exit 2) and leaves both
/// directories as they were.
#[test]
fn resume_does_not_follow_a_linked_points_directory() {
    let dir = temp_dir("study", "linked");
    let spec = write_study(&dir, "");
    let out = dir.join("out");
    ok(&study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"], &[]));
    let elsewhere = dir.join("elsewhere");
    std::fs::rename(out.join("points"), &elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("points")).unwrap();
    std::fs::remove_file(elsewhere.join("0001/outcome.json")).unwrap();
    std::fs::write(elsewhere.join("0001/marker.txt"), "not the study's").unwrap();
    let o = study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is not a directory of this study (a link"), "{}", stderr(&o));
    assert!(elsewhere.join("0001/marker.txt").is_file(), "the linked directory was emptied");
    // Nor a single point's directory: a finished point behind a link was kept as the study's.
    std::fs::remove_file(out.join("points")).unwrap();
    std::fs::rename(&elsewhere, out.join("points")).unwrap();
    let moved = dir.join("moved-0002");
    std::fs::rename(out.join("points/0002"), &moved).unwrap();
    std::os::unix::fs::symlink(&moved, out.join("points/0002")).unwrap();
    let o = study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("points/0002 is not a directory of this study"), "{}", stderr(&o));
}

/// `rubsim study DIR --best | head` panicked on the closed pipe (issue 32, item 7): a command
/// that only prints now ends quietly by SIGPIPE, as other Unix tools do.
#[test]
fn best_into_a_closed_pipe_ends_quietly() {
    let dir = temp_dir("study", "pipe");
    let spec = write_study(&dir, "");
    let out = dir.join("out");
    ok(&study(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"], &[]));
    // The pipe's reader closed before the process starts: its first print meets a closed pipe.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let child = Command::new(env!("CARGO_BIN_EXE_rubsim"))
        .args(["study", out.to_str().unwrap(), "--best"])
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = watchdog(child, Duration::from_secs(60));
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), Some(libc::SIGPIPE), "{:?}: {}", o.status, stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

/// `rubsim study --controller PATH` (issue 32, item 5): every active point runs with that
/// binary as two processes. A wrapper of `rubsim-controller` that leaves a mark gives the
/// in-process table byte for byte, and a resume with another controller is refused.
#[test]
fn a_study_runs_a_users_controller() {
    let dir = temp_dir("study", "controller");
    let spec = write_study(&dir, "");
    let text = std::fs::read_to_string(&spec).unwrap().replace("values = [8.0, 12.0]", "values = [12.0]");
    std::fs::write(&spec, text.replace("values = [20.0, 30.0]", "values = [30.0]")).unwrap();
    let marks = dir.join("marks");
    std::fs::create_dir_all(&marks).unwrap();
    let mine = support::script(&dir, "mine.sh", &format!("touch {}/$$\nexec CONTROLLER \"$@\"", marks.display()));
    let (inside, apart) = (dir.join("in-process"), dir.join("mine"));
    ok(&study(&[spec.to_str().unwrap(), "--out", inside.to_str().unwrap(), "--quiet"], &[]));
    let args = [
        spec.to_str().unwrap(),
        "--out",
        apart.to_str().unwrap(),
        "--quiet",
        "--jobs",
        "1",
        "--controller",
        mine.to_str().unwrap(),
    ];
    ok(&study(&args, &[]));
    assert_eq!(std::fs::read(inside.join("study.csv")).unwrap(), std::fs::read(apart.join("study.csv")).unwrap());
    let active =
        std::fs::read_to_string(apart.join("study.csv")).unwrap().lines().filter(|l| l.contains("paper's law")).count();
    assert_eq!(std::fs::read_dir(&marks).unwrap().count(), active, "one controller process per active point");
    let other = support::script(&dir, "other.sh", "exec CONTROLLER \"$@\"");
    let o = study(
        &[spec.to_str().unwrap(), "--out", apart.to_str().unwrap(), "--quiet", "--controller", other.to_str().unwrap()],
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("was run with the controller"), "{}", stderr(&o));
}

/// The study file's `controller` (relative to the file) runs every active point with that
/// controller, as `--controller` does, which overrides it; a missing one is refused naming the
/// key.
#[test]
fn a_study_file_names_its_controller() {
    let dir = temp_dir("study", "controller-key");
    let spec = write_study(&dir, "");
    let text = std::fs::read_to_string(&spec).unwrap().replace("values = [8.0, 12.0]", "values = [12.0]");
    let text = text.replace("values = [20.0, 30.0]", "values = [30.0]");
    let with_key = |name: &str| {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text.replacen("[study]\n", &format!("[study]\ncontroller = \"{name}.sh\"\n"), 1))
            .unwrap();
        path
    };
    let marks = dir.join("marks");
    std::fs::create_dir_all(&marks).unwrap();
    support::script(&dir, "mine.sh", &format!("touch {}/$$\nexec CONTROLLER \"$@\"", marks.display()));
    let mine = with_key("mine");
    let out = dir.join("mine-out");
    ok(&study(&[mine.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet", "--jobs", "1"], &[]));
    assert_eq!(std::fs::read_dir(&marks).unwrap().count(), 1, "the one active point ran mine.sh");
    let other = support::script(&dir, "other.sh", "exec CONTROLLER \"$@\"");
    let out = dir.join("other-out");
    let args =
        [mine.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet", "--controller", other.to_str().unwrap()];
    ok(&study(&args, &[]));
    assert_eq!(std::fs::read_dir(&marks).unwrap().count(), 1, "--controller overrides the file's");
    let missing = with_key("missing");
    let o = study(&[missing.to_str().unwrap(), "--out", dir.join("missing-out").to_str().unwrap(), "--quiet"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("missing.toml: study.controller") && stderr(&o).contains("missing.sh"),
        "{}",
        stderr(&o)
    );
}
