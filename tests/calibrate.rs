//! `rubsim calibrate` end to end (docs/calibration.md): synthetic measurements made from the
//! reference scenarios with hidden values, 2 µm of sensor noise and a 0.1 ms delay; the fit
//! must recover each value the run can tell within a few of its stated standard deviations,
//! report as unidentifiable what it cannot, resume to the same result, and refuse bad files
//! naming the row and the column.

#[path = "support.rs"]
#[allow(dead_code)]
mod support;

use std::path::{Path, PathBuf};

use support::{rubsim, stderr, temp_dir};

const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
/// Short runs: the unbalance at 0.05 s, 0.4 s in all.
const SHORT: [&str; 6] =
    ["--set", "timing.t_end=0.4", "--set", "unbalance.t_on=0.05", "--set", "metrics.steady_window=0.1"];
/// The fitted keys and their ranges.
const FITS: [&str; 8] = [
    "--fit",
    "contact.mu=0.1..0.5",
    "--fit",
    "damping.ratio=0.003..0.05",
    "--fit",
    "unbalance.force=1..50",
    "--fit",
    "sensor.delay=0..3e-4",
];

fn ok(o: &std::process::Output) -> String {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A run of `scenario` with `hidden` values, turned into a measured file.
fn synthetic(dir: &Path, scenario: &str, hidden: &[&str], seed: &str) -> PathBuf {
    let truth = dir.join("truth");
    let mut args = vec!["run", scenario, "--out", truth.to_str().unwrap()];
    args.extend(SHORT);
    for h in hidden {
        args.extend(["--set", h]);
    }
    ok(&rubsim(&args));
    let measured = dir.join("measured.csv");
    let args = ["calibrate", truth.to_str().unwrap(), "--synthesize", "--noise", "2e-6", "--delay", "1e-4"];
    ok(&rubsim(&[&args[..], &["--seed", seed, "--out", measured.to_str().unwrap()]].concat()));
    measured
}

/// `rubsim calibrate` of `measured` into `out` with `extra` options.
fn calibrate(scenario: &str, measured: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args =
        vec!["calibrate", scenario, "--measured", measured.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(SHORT);
    args.extend(FITS);
    args.extend(["--quiet", "--jobs", "2"]);
    args.extend(extra);
    rubsim(&args)
}

fn report(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap()).unwrap()
}

/// The fitted entry of `key`.
fn fitted<'a>(report: &'a serde_json::Value, key: &str) -> &'a serde_json::Value {
    report["fitted"].as_array().unwrap().iter().find(|f| f["key"] == key).unwrap()
}

/// Each true value within `k` standard deviations of its fit, and the fit identifiable.
fn recovered(report: &serde_json::Value, truth: &[(&str, f64)], k: f64) {
    for &(key, value) in truth {
        let f = fitted(report, key);
        assert_eq!(f["identifiable"], true, "{key}: {f}");
        let (fit, sigma) = (f["value"].as_f64().unwrap(), f["sigma"].as_f64().unwrap());
        let error = (fit - value).abs() / sigma;
        eprintln!("{key}: true {value}, fitted {fit} ± {sigma} ({error:.2} σ)");
        assert!(error < k, "{key}: fitted {fit} ± {sigma} against {value}: {error:.1} σ");
    }
}

/// A passive run with contact: μ, ζ, F_u and the delay come back within 3 σ, the reduced χ²
/// near 1 (the noise estimated from the file); run again, it resumes to the same bits.
#[test]
fn a_passive_rub_recovers_its_hidden_values_and_resumes_to_them() {
    let dir = temp_dir("calibrate", "passive");
    let measured = synthetic(&dir, PASSIVE, &["contact.mu=0.25", "damping.ratio=0.015", "unbalance.force=25.0"], "7");
    let out = dir.join("fit");
    let said = ok(&calibrate(PASSIVE, &measured, &out, &["--window", "0..0.3"]));
    let first = report(&out);
    recovered(
        &first,
        &[("contact.mu", 0.25), ("damping.ratio", 0.015), ("unbalance.force", 25.0), ("sensor.delay", 1e-4)],
        3.0,
    );
    let reduced = first["reduced_chi2"].as_f64().unwrap();
    assert!((0.8..1.25).contains(&reduced), "reduced χ² {reduced}: {said}");
    assert_eq!(first["explained"], true, "{said}");
    // The calibrated scenario is one rubsim takes.
    ok(&rubsim(&["check", out.join("calibrated.toml").to_str().unwrap()]));
    for figure in ["overlay-orbit.svg", "overlay-contact-force.svg", "overlay-spectrum.svg"] {
        assert!(std::fs::metadata(out.join(figure)).unwrap().len() > 1000, "{figure}");
    }
    let again = ok(&calibrate(PASSIVE, &measured, &out, &["--window", "0..0.3"]));
    assert!(again.contains("kept from before") && !again.contains(" 0 kept from before"), "{again}");
    let second = report(&out);
    for key in ["contact.mu", "damping.ratio", "unbalance.force", "sensor.delay"] {
        assert_eq!(fitted(&first, key)["value"], fitted(&second, key)["value"], "{key}");
        assert_eq!(fitted(&first, key)["sigma"], fitted(&second, key)["sigma"], "{key}");
    }
    // Another calibration into the same directory is refused.
    let o = calibrate(PASSIVE, &measured, &out, &["--window", "0..0.2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds another calibration"), "{}", stderr(&o));
}

/// The active ring's run, its first half sample by sample and its second by the statistics
/// block (synchronous components, F_k's mean and RMS): the same keys come back within 3 σ.
#[test]
fn an_active_rub_recovers_its_hidden_values() {
    let dir = temp_dir("calibrate", "active");
    let measured = synthetic(&dir, ACTIVE, &["contact.mu=0.35", "damping.ratio=0.008", "unbalance.force=35.0"], "8");
    let out = dir.join("fit");
    ok(&calibrate(ACTIVE, &measured, &out, &["--window", "0..0.2", "--steady", "0.2..0.4"]));
    // 2000 samples × 4 positions, then 4 components × 2 orbits and F_k's mean and RMS.
    assert_eq!(report(&out)["residuals"], 8014);
    recovered(
        &report(&out),
        &[("contact.mu", 0.35), ("damping.ratio", 0.008), ("unbalance.force", 35.0), ("sensor.delay", 1e-4)],
        3.0,
    );
}

/// A run without contact cannot tell μ: it is reported so, the others recovered.
#[test]
fn friction_without_contact_is_reported_unidentifiable() {
    let dir = temp_dir("calibrate", "no-contact");
    let measured = synthetic(&dir, PASSIVE, &["contact.mu=0.2", "damping.ratio=0.02", "unbalance.force=2.0"], "9");
    let out = dir.join("fit");
    let said = ok(&calibrate(PASSIVE, &measured, &out, &[]));
    let r = report(&out);
    let mu = fitted(&r, "contact.mu");
    assert_eq!(mu["identifiable"], false, "{mu}");
    assert!(mu["why"].as_str().unwrap().contains("does not depend on it"), "{mu}");
    assert!(said.contains("contact.mu") && said.contains("not identifiable"), "{said}");
    recovered(&r, &[("damping.ratio", 0.02), ("unbalance.force", 2.0), ("sensor.delay", 1e-4)], 3.0);
}

/// A run's own timeseries.csv is a measured file as it is; rows off the ΔtC grid (offset by
/// 0.3 ΔtC, every other one dropped) are resampled and it is said so.
#[test]
fn a_runs_own_records_and_offset_rows_are_taken() {
    let dir = temp_dir("calibrate", "as-is");
    synthetic(&dir, PASSIVE, &["unbalance.force=25.0"], "3");
    let records = dir.join("truth/timeseries.csv");
    let quick = ["--generations", "2", "--searches", "1", "--polish", "1", "--window", "0.001..0.1"];
    let out = dir.join("as-is");
    ok(&calibrate(PASSIVE, &records, &out, &quick));
    assert!(report(&out)["resampling"].as_str().unwrap().contains("taken as they are"));
    let text = std::fs::read_to_string(&records).unwrap();
    let mut lines = text.lines();
    let mut offset = format!("{}\n", lines.next().unwrap());
    for line in lines.step_by(2) {
        let (t, rest) = line.split_once(',').unwrap();
        offset.push_str(&format!("{},{rest}\n", t.parse::<f64>().unwrap() + 0.3e-4));
    }
    let shifted = dir.join("offset.csv");
    std::fs::write(&shifted, offset).unwrap();
    let out = dir.join("offset");
    ok(&calibrate(PASSIVE, &shifted, &out, &quick));
    let note = report(&out)["resampling"].as_str().unwrap().to_string();
    assert!(note.contains("off the ΔtC grid: resampled linearly"), "{note}");
}

/// Every class of bad measured file, and bad fits and windows, exit 2 naming what is wrong.
#[test]
fn bad_measured_files_and_options_are_refused_naming_row_and_column() {
    let dir = temp_dir("calibrate", "bad");
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let rows: String = (0..200).map(|k| format!("{},0,0\n", k as f64 * 1e-4)).collect();
    let good = write("good.csv", &format!("t_s,rotor_x_m,rotor_y_m\n{rows}"));
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (write("missing.csv", "t_s,rotor_x_m\n0,0\n1,0\n"), vec![], "line 1, column `rotor_y_m`: is required"),
        (
            write("unknown.csv", "t_s,rotor_x_m,rotor_y_m,rotor_z_m\n0,0,0,0\n"),
            vec![],
            "column `rotor_z_m`: is no column",
        ),
        (
            write("nan.csv", "t_s,rotor_x_m,rotor_y_m\n0,0,0\n0.0001,nan,0\n"),
            vec![],
            "line 3, column `rotor_x_m` = \"nan\": must be finite",
        ),
        (
            write("back.csv", "t_s,rotor_x_m,rotor_y_m\n0.0001,0,0\n0,0,0\n"),
            vec![],
            "line 3, column `t_s` = \"0\": time must increase",
        ),
        (
            write("ring.csv", "t_s,rotor_x_m,rotor_y_m,ring_x_m\n0,0,0,0\n0.0001,0,0,0\n"),
            vec![],
            "column `ring_y_m`: the ring needs x and y",
        ),
        (good.clone(), vec!["--window", "0..0.05"], "too short for --window 0..0.05: it spans 0 … 0.0199 s"),
        (good.clone(), vec!["--window", "0..0.0005"], "holds 6 samples"),
        (good.clone(), vec!["--window", "0..inf"], "--window 0..inf: must be T0..T1 with finite T0 < T1"),
        (good.clone(), vec!["--window", "0.001..1e20"], "too short for --window 0.001..100000000000000000000"),
        (good.clone(), vec!["--fit", "timing.t_end=1..2"], "the time grid (timing.*)"),
        (
            write("early.csv", "t_s,rotor_x_m,rotor_y_m\n-0.01,0,0\n0,0,0\n"),
            vec![],
            "line 2, column `t_s` = \"-0.01\": must be ≥ 0",
        ),
        (good.clone(), vec!["--fit", "contact.nosuch=0..1"], "nosuch"),
        (good.clone(), vec!["--fit", "contact.mu=0.5..0.1"], "must be KEY=LO..HI"),
        (good.clone(), vec!["--fit", "contact.mu=0..1"], "--fit contact.mu: the key is fitted twice"),
        (good.clone(), vec!["--noise=-1"], "--noise -1: must be a finite number > 0"),
    ];
    for (i, (file, extra, needle)) in cases.iter().enumerate() {
        let out = dir.join(format!("out-{i}"));
        let o = calibrate(PASSIVE, file, &out, extra);
        assert_eq!(o.status.code(), Some(2), "{needle}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{needle}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}
