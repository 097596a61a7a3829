//! End-to-end tests of the `rubsim` binary: scenario checking, bad input, a short passive run,
//! modes. Each test works in its own temporary directory.

use std::path::{Path, PathBuf};
use std::process::Output;

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{rubsim, stderr};

const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");

fn temp_dir(name: &str) -> PathBuf {
    support::temp_dir("cli", name)
}

#[test]
fn the_reference_scenario_checks_and_prints_a_scenario_that_reparses_identically() {
    let o = rubsim(&["check", PASSIVE]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = rubsim(&["check", PASSIVE, "--print"]);
    assert!(printed.status.success());
    let dir = temp_dir("print");
    let path = dir.join("resolved.toml");
    std::fs::write(&path, &printed.stdout).unwrap();
    let again = rubsim(&["check", path.to_str().unwrap(), "--print"]);
    assert_eq!(printed.stdout, again.stdout, "the resolved scenario does not round-trip");
    let text = String::from_utf8(printed.stdout).unwrap();
    assert!(text.contains("clearance = 0.0003") && text.contains("cutoff_hz"), "{text}");
}

/// Each bad value exits with 2 and names the key, the value and the rule.
#[test]
fn bad_input_is_rejected_with_exit_code_2_naming_key_value_and_rule() {
    let cases: &[(&str, &[&str])] = &[
        ("ring.mass=-0.5", &["ring.mass", "-0.5", "> 0"]),
        ("ring.clearance=0", &["ring.clearance", "0", "> 0"]),
        ("timing.dt_plant=0", &["timing.dt_plant", "0", "> 0"]),
        ("timing.dt_plant=-1e-5", &["timing.dt_plant", "-0.00001", "> 0"]),
        ("timing.t_end=0.5", &["timing.t_end", "0.5", "later than unbalance.t_on"]),
        ("timing.dt_controller=1.5e-5", &["timing.dt_controller", "integer multiple"]),
        ("discs.0.z=0.21", &["discs.0.z", "0.21", "node"]),
        ("contact.mu=-0.1", &["contact.mu", "-0.1", "≥ 0"]),
        ("shaft.elements=0", &["shaft.elements", "0", "between 1 and 400"]),
        ("unbalance.disc=nowhere", &["unbalance.disc", "nowhere", "one of the discs"]),
        ("ring.colour=1", &["ring", "unknown field `colour`"]),
        ("ring.clearance=\"wide\"", &["ring.clearance", "invalid type"]),
        ("shaft.elements=1.5", &["shaft.elements", "invalid type"]),
        ("no-equals-sign", &["no-equals-sign", "KEY=VALUE"]),
    ];
    for (set, needles) in cases {
        let o = rubsim(&["check", PASSIVE, "--set", set]);
        assert_eq!(o.status.code(), Some(2), "--set {set}: {}", stderr(&o));
        let e = stderr(&o);
        for n in *needles {
            assert!(e.contains(n), "--set {set}: `{n}` missing from: {e}");
        }
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn unknown_keys_and_type_errors_in_the_file_name_the_key() {
    let dir = temp_dir("file");
    let cases = [
        ("[ring]\nclearence = 3e-4\n", "ring"),
        ("[timing]\nt_end = \"3\"\n", "timing.t_end"),
        ("[[discs]]\nname = \"a\"\nz = 0.1\nwidth = 0.1\n", "discs[0]"),
        ("this is = not toml =\n", "not valid TOML"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let o = rubsim(&["check", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{text}: `{needle}` missing from {}", stderr(&o));
    }
    let o = rubsim(&["check", "/nonexistent/scenario.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/scenario.toml"));
}

fn short_run(out: &Path) -> Output {
    rubsim(&[
        "run",
        PASSIVE,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "unbalance.t_on=0.1",
        "--set",
        "timing.t_end=0.7",
        "--set",
        "metrics.steady_window=0.3",
    ])
}

#[test]
fn a_short_passive_run_writes_the_summary_and_a_bit_identical_timeseries() {
    let dir = temp_dir("run");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let o = short_run(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(short_run(&b).status.success());
    let csv = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    assert_eq!(csv, std::fs::read_to_string(b.join("timeseries.csv")).unwrap(), "two identical runs diverged");
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t_s,rotor_x_m,rotor_y_m,ring_x_m,ring_y_m,shaft_max_deflection_m,contact_force_n"));
    let columns = header.split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 7000, "one row per controller period");
    assert!(rows.iter().all(|r| r.split(',').count() == columns), "a row does not match the header");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    for key in [
        "/scenario",
        "/mode",
        "/t_on",
        "/t_end",
        "/contact/peak_force_n",
        "/contact/rms_force_n",
        "/contact/steady_contact_fraction/value",
        "/contact/steady_contact_fraction/drift",
        "/contact/steady_mean_force_n/steady",
        "/deflection/shaft_peak_m",
        "/deflection/shaft_steady_max_m/value",
        "/deflection/aux_peak_m",
        "/deflection/aux_steady_max_m/first_half",
        "/whirl/spin_hz",
        "/whirl/rotor/direction",
        "/whirl/rotor/frequency_hz/value",
        "/whirl/rotor/ratio_to_spin",
        "/whirl/rotor/resolution_hz",
        "/whirl/contact/direction",
        "/whirl/contact/frequency_hz/drift",
        "/ring/ring_peak_axis_m",
        "/steadiness/steady",
        "/steadiness/transient",
        "/performance/wall_s",
        "/performance/simulated_s",
        "/performance/real_time_factor",
        "/performance/plant_steps",
        "/performance/max_contact_iterations",
    ] {
        assert!(summary.pointer(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["performance"]["plant_steps"], 70_000);
    // The reference rig: the 30 rotor DOFs modal, the ring's two axes dense.
    let form = &summary["performance"]["free_flight"];
    assert_eq!((&form["modal_dofs"], &form["banded_dofs"], &form["dense_dofs"]), (&30.into(), &0.into(), &2.into()));
    assert!(summary["contact"]["peak_force_n"].as_f64().unwrap() > 10.0, "the rotor reached the ring");
}

#[test]
fn modes_json_has_free_and_pinned_lists_sorted_by_frequency() {
    let o = rubsim(&["modes", PASSIVE, "--speeds", "0,500", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for list in ["free", "pinned"] {
        let speeds = v[list].as_array().unwrap();
        assert_eq!(speeds.len(), 2);
        assert_eq!(speeds[0]["rpm"], 0.0);
        let modes = speeds[1]["modes"].as_array().unwrap();
        assert!(modes.len() >= 2);
        let f: Vec<f64> = modes.iter().map(|m| m["frequency_hz"].as_f64().unwrap()).collect();
        assert!(f.windows(2).all(|w| w[0] <= w[1]), "{list} not sorted: {f:?}");
        for m in modes {
            assert!(["forward", "backward"].contains(&m["whirl"].as_str().unwrap()));
            assert!(m["damping_ratio"].as_f64().unwrap() > 0.0);
        }
    }
    // Pinning the aux node stiffens the rotor.
    let first = |list: &str| v[list][1]["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!(first("pinned") > first("free"));
    let bad = rubsim(&["modes", PASSIVE, "--speeds", "abc"]);
    assert_eq!(bad.status.code(), Some(2));
}

/// The Campbell diagram: every speed of the sweep carries the free and pinned rotor's modes,
/// forward as dots and backward as rings, under the dashed 1× line.
#[test]
fn modes_plot_draws_the_campbell_diagram() {
    let dir = temp_dir("campbell");
    let path = dir.join("campbell.svg");
    let o = rubsim(&["modes", PASSIVE, "--speeds", "500", "--plot", path.to_str().unwrap(), "--max-rpm", "2000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&path).unwrap();
    for label in ["aux free, forward", "aux free, backward", "aux pinned, forward", "aux pinned, backward", "1× spin"]
    {
        assert!(svg.contains(label), "{label} missing");
    }
    let dots = svg.matches("<circle").count();
    let rings = svg.matches(r#"fill="none" stroke"#).count();
    // 71 speeds × (free, pinned) × at least the first forward and backward mode, plus legends.
    assert!(dots >= 4 * 71 && rings >= 2 * 71, "{dots} markers, {rings} rings");
    assert!(svg.contains("stroke-dasharray"), "no dashed 1× line");
    let bad = rubsim(&["modes", PASSIVE, "--plot", path.to_str().unwrap(), "--max-rpm", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--max-rpm"));
}

#[test]
fn the_active_scenario_checks_and_rejects_bad_controller_values() {
    let o = rubsim(&["check", ACTIVE, "--print"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("[controller]") && text.contains("centre_crossing = false"), "{text}");
    for (set, needles) in [
        ("controller.conversion_coefficient=-1", &["controller.conversion_coefficient", "-1", "> 0"][..]),
        ("controller.stiffness=1", &["controller", "unknown field `stiffness`"][..]),
        ("actuator.stroke=3e-3", &["actuator.stroke", "air_gap"][..]),
    ] {
        let o = rubsim(&["check", ACTIVE, "--set", set]);
        assert_eq!(o.status.code(), Some(2), "--set {set}: {}", stderr(&o));
        for n in needles {
            assert!(stderr(&o).contains(n), "--set {set}: `{n}` missing from {}", stderr(&o));
        }
    }
    // Bad co-simulation options are input errors too.
    let dir = temp_dir("active-options");
    for extra in
        [&["--wait", "sometimes"][..], &["--peer-timeout", "0"][..], &["--controller", "/nonexistent/controller"][..]]
    {
        let mut args = vec!["run", ACTIVE, "--out", dir.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = rubsim(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(extra[0]), "{extra:?}: {}", stderr(&o));
    }
}

/// A step that does not converge stops the run with its time and step; everything recorded
/// until then stays on disk, and the summary says the run failed.
#[test]
fn a_failing_run_names_time_and_step_and_keeps_its_records() {
    let dir = temp_dir("fail");
    let o = rubsim(&[
        "run",
        PASSIVE,
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "unbalance.t_on=0.1",
        "--set",
        "timing.t_end=0.7",
        "--set",
        "metrics.steady_window=0.3",
        "--set",
        "solver.max_iterations=2",
        "--set",
        "solver.r_factor=0.05",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("did not converge") && e.contains("t = ") && e.contains("step") && e.contains("rotor-ring"),
        "{e}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(summary["error"].as_str().unwrap().contains("did not converge"));
    let rows = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap().lines().count() - 1;
    // Contact starts about 13 ms after the onset at 0.1 s: the rows up to there are kept.
    assert!((1000..7000).contains(&rows), "{rows} rows kept");
    assert!((summary["performance"]["simulated_s"].as_f64().unwrap() - rows as f64 * 1e-4).abs() < 1e-12);
}

#[test]
fn a_run_up_profile_runs_and_the_encoder_follows_it() {
    let dir = temp_dir("profile");
    let o = rubsim(&[
        "run",
        PASSIVE,
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "spin.profile=[[0.0, 0.0], [0.5, 500.0]]",
        "--set",
        "unbalance.t_on=0.2",
        "--set",
        "timing.t_end=0.8",
        "--set",
        "metrics.steady_window=0.2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let row = csv.lines().nth(1 + 5000).unwrap();
    let fields: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
    // φ(0.5 s) = ∫ Ω dt over a linear run-up to 500 rpm = ½ · 0.5 s · 52.36 rad/s.
    let expected = 0.5 * 0.5 * 500.0 * std::f64::consts::TAU / 60.0;
    assert_eq!(fields[0], 0.5);
    assert!((fields[8] - expected).abs() < 1e-9 * expected, "encoder {} vs {expected}", fields[8]);
    let bad = rubsim(&["check", PASSIVE, "--set", "spin.profile=[[1.0, 0.0], [0.5, 500.0]]"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("spin.profile.1") && stderr(&bad).contains("increasing"));
}

fn short_active(out: &Path) -> Output {
    rubsim(&[
        "run",
        ACTIVE,
        "--in-process",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "unbalance.t_on=0.05",
        "--set",
        "timing.t_end=0.6",
        "--set",
        "metrics.steady_window=0.2",
    ])
}

#[test]
fn the_sync_log_replays_bit_for_bit_and_reports_the_first_divergence() {
    let dir = temp_dir("replay");
    let (a, b) = (dir.join("a"), dir.join("b"));
    assert!(short_active(&a).status.success());
    assert!(short_active(&b).status.success());
    let log = a.join("sync.log");
    assert_eq!(std::fs::read(&log).unwrap(), std::fs::read(b.join("sync.log")).unwrap(), "two identical runs diverged");
    let log = log.to_str().unwrap();
    for what in ["--plant", "--in-process"] {
        let o = rubsim(&["replay", log, what]);
        assert!(o.status.success(), "{what}: {}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("no divergence in 6000 records"), "{what}");
    }
    let o = rubsim(&["replay", log, "--in-process", "--set", "controller.f_perm=10.5"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("first divergence at k = ") && e.contains("t = ") && e.contains("field `current_"), "{e}");
    // The CSV export has one row per record.
    let csv = rubsim(&["log", log, "--csv"]);
    assert!(csv.status.success());
    assert_eq!(String::from_utf8_lossy(&csv.stdout).lines().count(), 1 + 6000);
    // A log cut in the middle of a record: the records before it still replay, the damage is named.
    let bytes = std::fs::read(log).unwrap();
    let cut = dir.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::write(cut.join("sync.log"), &bytes[..bytes.len() - 37]).unwrap();
    std::fs::copy(a.join("scenario.toml"), cut.join("scenario.toml")).unwrap();
    let o = rubsim(&["replay", cut.join("sync.log").to_str().unwrap(), "--plant"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("5999 records before the damage agree") && stderr(&o).contains("truncated"),
        "{}",
        stderr(&o)
    );
    // A log whose scenario beside it was edited is refused.
    std::fs::write(cut.join("scenario.toml"), "name = \"other\"\n").unwrap();
    let o = rubsim(&["replay", cut.join("sync.log").to_str().unwrap(), "--plant"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("hash differs"), "{}", stderr(&o));
}

/// `--duration T` shortens a run with one option (issue 32, item 7): t_end = T, and the onset
/// and the steady window that no longer fit are moved, and said so; a bad T is refused.
#[test]
fn duration_shortens_a_run_and_moves_what_no_longer_fits() {
    let dir = temp_dir("duration");
    let out = dir.join("run");
    let passive = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
    let o = rubsim(&["run", passive, "--duration", "0.6", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--duration 0.6 s: unbalance.t_on 1 → 0.15 s, metrics.steady_window 2 → 0.225 s, to fit"),
        "{}",
        stderr(&o)
    );
    let resolved = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert!(resolved.contains("t_end = 0.6") && resolved.contains("t_on = 0.15"), "{resolved}");
    let o = rubsim(&["check", passive, "--duration", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--duration") && stderr(&o).contains("> 0"), "{}", stderr(&o));
}
