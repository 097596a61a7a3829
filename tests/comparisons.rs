//! End-to-end tests of the comparisons: `rubsim compare` over any number of runs with the passive
//! baselines first, its refusals, `rubsim paper` with the soft-mount search and every figure, and
//! `rubsim robustness` with one table per configuration. Shortened scenarios keep them quick.

use std::path::{Path, PathBuf};

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{rubsim, stderr};

const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
const EXTENDED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-extended-500rpm.toml");
const MAP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../studies/robustness-map.toml");
const SCENARIOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios");
const SHORT: [&str; 6] =
    ["--set", "unbalance.t_on=0.1", "--set", "timing.t_end=1.2", "--set", "metrics.steady_window=0.5"];

fn temp_dir(name: &str) -> PathBuf {
    support::temp_dir("comparisons", name)
}

/// A shortened in-process run of `scenario` with `extra` arguments into `out`.
fn short_run(scenario: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", scenario, "--in-process", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SHORT);
    args.extend_from_slice(extra);
    let o = rubsim(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn number(v: &serde_json::Value, pointer: &str) -> f64 {
    v.pointer(pointer).and_then(serde_json::Value::as_f64).unwrap_or_else(|| panic!("no {pointer}"))
}

#[test]
fn compare_reduces_every_run_against_every_passive_baseline() {
    let dir = temp_dir("compare");
    let (stiff, soft, active) = (dir.join("stiff"), dir.join("soft"), dir.join("active"));
    short_run(PASSIVE, &stiff, &[]);
    short_run(PASSIVE, &soft, &["--set", "ring.mount_stiffness=9e4", "--set", "ring.mount_damping=850"]);
    short_run(ACTIVE, &active, &[]);
    let dirs = [&stiff, &soft, &active].map(|d| d.to_str().unwrap().to_string());
    let o = rubsim(&["compare", &dirs[0], &dirs[1], &dirs[2]]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("whirl of r_r − r_a") && table.contains("against passive-500rpm"), "{table}");
    let c = json(&active.join("comparison.json"));
    let columns = c["columns"].as_array().unwrap();
    assert_eq!(columns.len(), 3);
    // The active run against both baselines, the soft mount against the stiff ring.
    assert_eq!(columns[2]["against"].as_array().unwrap().len(), 2);
    assert_eq!(columns[1]["against"].as_array().unwrap().len(), 1);
    // Every reduction recomputed from the summaries.
    let summary = |d: &Path| json(&d.join("summary.json"));
    let (s, m, a) = (summary(&stiff), summary(&soft), summary(&active));
    for (b, base) in [(0, &s), (1, &m)] {
        let against = &columns[2]["against"][b];
        assert_eq!(against["baseline"], b);
        let force = 1.0 - number(&a, "/contact/peak_force_n") / number(base, "/contact/peak_force_n");
        let deflection = 1.0
            - number(&a, "/deflection/shaft_steady_max_m/value") / number(base, "/deflection/shaft_steady_max_m/value");
        assert_eq!(number(against, "/verdict/reductions/force"), force);
        assert_eq!(number(against, "/verdict/reductions/deflection"), deflection);
    }
}

/// Nonsense is bad input (exit 2), named: one run, two active runs, the order swapped, a passive
/// baseline after an active run, a run of another operating point, a missing directory.
#[test]
fn compare_refuses_runs_that_make_no_sense() {
    let dir = temp_dir("refuse");
    let (stiff, other, active, extended) = (dir.join("stiff"), dir.join("other"), dir.join("active"), dir.join("ext"));
    short_run(PASSIVE, &stiff, &[]);
    short_run(PASSIVE, &other, &["--set", "unbalance.force=20.0"]);
    short_run(ACTIVE, &active, &[]);
    short_run(EXTENDED, &extended, &[]);
    let s = |d: &Path| d.to_str().unwrap().to_string();
    let nowhere = dir.join("nowhere");
    let cases: Vec<(Vec<String>, &[&str])> = vec![
        (vec![s(&stiff)], &["two run directories"]),
        (vec![s(&active), s(&extended)], &["must be passive", "active-500rpm"]),
        (vec![s(&active), s(&stiff)], &["must be passive"]),
        (vec![s(&stiff), s(&active), s(&other)], &["comes after the active run", "other"]),
        (vec![s(&other), s(&active)], &["operating point", "unbalance.force", "20", "30"]),
        (vec![s(&stiff), s(&nowhere)], &["nowhere", "summary.json"]),
    ];
    for (dirs, needles) in cases {
        let mut args = vec!["compare"];
        args.extend(dirs.iter().map(String::as_str));
        let o = rubsim(&args);
        assert_eq!(o.status.code(), Some(2), "{dirs:?}: {}", stderr(&o));
        for n in needles {
            assert!(stderr(&o).contains(n), "{dirs:?}: `{n}` missing from {}", stderr(&o));
        }
        assert!(!stderr(&o).contains("panicked"));
    }
}

#[test]
fn paper_searches_the_soft_mount_and_writes_the_table_and_every_figure() {
    let dir = temp_dir("paper");
    let pair = |name: &str| ["passive", "active"].map(|m| format!("{SCENARIOS}/{name}-{m}.toml"));
    let (run_up, coast_down) = (pair("run-up"), pair("coast-down"));
    let mut args = vec![
        "paper",
        "--out",
        dir.to_str().unwrap(),
        "--map",
        MAP,
        "--baseline",
        PASSIVE,
        "--active",
        ACTIVE,
        "--active",
        EXTENDED,
        "--mount-stiffness",
        "9e4,1e6",
        "--mount-damping",
        "850",
        "--run-up",
        &run_up[0],
        &run_up[1],
        "--coast-down",
        &coast_down[0],
        &coast_down[1],
    ];
    args.extend_from_slice(&SHORT);
    let o = rubsim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("against stiff ring:") && table.contains("against soft mount"), "{table}");
    // The search is a study of the map's passive bases at the reference point: the stiff ring
    // and the two mounts, each a point with its run.
    let search = json(&dir.join("soft-mount/study.json"));
    assert_eq!(search["points"], 3, "{search}");
    let c = json(&dir.join("comparison.json"));
    let labels: Vec<&str> = c["columns"].as_array().unwrap().iter().map(|c| c["label"].as_str().unwrap()).collect();
    // The stiff 1e6 N/m mount whirls backward like the stiff ring; the soft one is the strongest,
    // and stiff enough to carry the ring (≥ 4.9e4 N/m).
    assert_eq!(labels, ["stiff ring", "soft mount 9e4/8.5e2 (buildable)", "active-500rpm", "active-extended-500rpm"]);
    let dirs: Vec<&str> = c["columns"].as_array().unwrap().iter().map(|c| c["dir"].as_str().unwrap()).collect();
    assert!(dirs[..2].iter().all(|d| d.contains("soft-mount/points/")), "{dirs:?}");
    for f in [
        "fig1-contact-force.svg",
        "fig1b-contact-force-without-stiff-ring.svg",
        "fig2-shaft-deflection.svg",
        "fig3-whirl.svg",
        "fig4-orbits-active-500rpm.svg",
        "fig4-orbits-active-extended-500rpm.svg",
        "fig6-run-up-contact-force.svg",
        "fig6-run-up-deflection.svg",
        "fig7-coast-down-contact-force.svg",
        "fig7-coast-down-deflection.svg",
    ] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>") && svg.contains("<path d=\"M"), "{f}");
    }
    assert!(std::fs::read_to_string(dir.join("fig5-campbell.svg")).unwrap().contains("<circle"));
    for run in ["run-up/passive", "run-up/active", "coast-down/passive", "coast-down/active"] {
        assert_eq!(json(&dir.join(run).join("summary.json"))["status"], "ok", "{run}");
    }
}

#[test]
fn robustness_prints_a_table_per_configuration_and_the_points_each_passes() {
    let dir = temp_dir("robustness");
    let args = [
        "robustness",
        "--out",
        dir.to_str().unwrap(),
        "--map",
        MAP,
        "--baseline",
        PASSIVE,
        "--active",
        ACTIVE,
        "--active",
        EXTENDED,
        "--mount",
        "9e4,850",
        "--set",
        "unbalance.t_on=0.1",
        "--set",
        "timing.t_end=0.6",
        "--set",
        "metrics.steady_window=0.3",
    ];
    let o = rubsim(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("points passed (paper's criteria against stiff ring at each point): soft mount 9e4/8.5e2 "),
        "{out}"
    );
    let r = json(&dir.join("robustness.json"));
    // The map is the study file's: F_u × μ of studies/robustness-map.toml, run as that study.
    assert_eq!(r["conditions"], serde_json::json!(["unbalance.force", "contact.mu"]));
    assert!(dir.join("study.csv").is_file() && dir.join("study.json").is_file());
    let configurations = r["configurations"].as_array().unwrap();
    let labels: Vec<&str> = configurations.iter().map(|c| c["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["stiff ring", "soft mount 9e4/8.5e2 (buildable)", "active-500rpm", "active-extended-500rpm"]);
    for c in configurations {
        let points = c["points"].as_array().unwrap();
        assert_eq!(points.len(), 12);
        let passed = points.iter().filter(|p| p["verdict"]["success"] == true).count();
        assert_eq!(c["passed"], passed);
        // Each table's header line, and every point's run directory.
        assert!(out.contains(&format!("{} (", c["label"].as_str().unwrap())));
        assert!(points.iter().all(|p| dir.join(p["dir"].as_str().unwrap()).join("summary.json").is_file()));
    }
    // Every point has its passive floor, below what the stiff ring leaves.
    let floors = r["floors"].as_array().unwrap();
    assert_eq!(floors.len(), 12);
    for (f, p) in floors.iter().zip(configurations[0]["points"].as_array().unwrap()) {
        let floor = f["passive_floor_m"].as_f64().unwrap();
        assert!(floor > 0.0 && floor < p["metrics"]["deflection"]["shaft_steady_max_m"]["value"].as_f64().unwrap());
    }
    assert!(out.contains("passive floor of the deflection criterion"), "{out}");
    // Half a second after the onset the stiff ring already whirls backward wherever μ ≥ 0.3.
    let stiff = configurations[0]["points"].as_array().unwrap();
    let mu = |p: &serde_json::Value| p["conditions"][1]["value"].as_f64().unwrap();
    assert!(stiff
        .iter()
        .filter(|p| mu(p) >= 0.3)
        .all(|p| { p["metrics"]["whirl"]["contact"]["direction"] == "backward" && p["verdict"].is_null() }));
    // Run again, the map resumes as any study does: every point kept, the same table.
    let again = rubsim(&args);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("resuming, 48 finished points kept, 0 cut off and rerun, 0 to run"),
        "{}",
        stderr(&again)
    );
    assert_eq!(json(&dir.join("robustness.json")), r);
}
