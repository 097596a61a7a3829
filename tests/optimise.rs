//! End-to-end tests of `rubsim study` with `[optimise]` (docs/studies.md): CMA-ES reaches the
//! grid search's best soft mount in fewer runs, and a study killed with SIGKILL resumes to the
//! same result, byte for byte.

#[path = "study_support.rs"]
#[allow(dead_code)]
mod study_support;
#[path = "support.rs"]
#[allow(dead_code)]
mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use study_support::{scenario, study_within};
use support::{stderr, temp_dir};

/// The soft mount over k ∈ [1e4, 1e6] N/m and c ∈ [200, 50000] N s/m (both log) at F_u = 10 and
/// 30 N, 2 s runs, ranked by the mean steady largest deflection: a valley along c ≈ 3000 N s/m,
/// nearly flat in k up to 2e5 N/m (docs/studies.md "Optimise"); searched on a grid of `grid`
/// (stiffness, damping) values, or by the `[optimise]` section `search`.
fn write_study(dir: &Path, name: &str, grid: Option<(usize, usize)>, search: &str) -> PathBuf {
    let count = |n: Option<usize>| n.map_or(String::new(), |n| format!("count = {n}\n"));
    let (k_count, c_count) = (count(grid.map(|g| g.0)), count(grid.map(|g| g.1)));
    let text = format!(
        r#"[study]
name = "{name}"
set = ["timing.t_end=2.0", "metrics.steady_window=0.5"]

[[base]]
label = "stiff ring"
scenario = "{passive}"

[[base]]
label = "soft mount"
scenario = "{passive}"

[[vary]]
key = "unbalance.force"
values = [10.0, 30.0]
condition = true

[[vary]]
key = "ring.mount_stiffness"
range = [1e4, 1e6]
spacing = "log"
bases = ["soft mount"]
{k_count}
[[vary]]
key = "ring.mount_damping"
range = [200.0, 50000.0]
spacing = "log"
bases = ["soft mount"]
{c_count}
{search}
[[objective]]
metric = "deflection.shaft_steady_max_m.value"
goal = "min"
"#,
        passive = scenario("passive-500rpm.toml"),
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `rubsim study ARGS`, under a watchdog of 300 s (the grid study runs 162 points).
fn rubsim_study(args: &[&str]) -> std::process::Output {
    study_within(args, &[], Duration::from_secs(300))
}

/// The best design's objective, from the ranking `rubsim study` prints.
fn best_objective(o: &std::process::Output) -> f64 {
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out.lines().find(|l| l.trim_start().starts_with("1. ")).unwrap_or_else(|| panic!("{out}"));
    let value = line.split("deflection.shaft_steady_max_m.value ").nth(1).unwrap().split_whitespace().next().unwrap();
    value.parse().unwrap()
}

/// A 9 × 9 grid (81 designs, 162 runs) against CMA-ES with λ = 6 over 10 generations (60
/// designs, 120 runs) from three seeds. CMA-ES is a local search and the valley is flat: two of
/// the three reach the grid's best or better, and none stays more than 2 % above it (seed 1
/// settles at k ≈ 2e5 N/m, 1.5 % above the grid's 1.8e4 N/m).
#[test]
fn cma_es_reaches_the_grid_search_best_in_fewer_runs() {
    let dir = temp_dir("optimise", "grid");
    let grid = write_study(&dir, "grid", Some((9, 9)), "");
    let o = rubsim_study(&[grid.to_str().unwrap(), "--out", dir.join("grid-out").to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let grid_best = best_objective(&o);
    let mut reached = 0;
    for seed in [1, 2, 3] {
        let search = format!("[optimise]\nmethod = \"cma-es\"\ngenerations = 10\npopulation = 6\nseed = {seed}\n");
        let cma = write_study(&dir, &format!("cma-{seed}"), None, &search);
        let out = dir.join(format!("cma-{seed}-out"));
        let o = rubsim_study(&[cma.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let found = best_objective(&o);
        assert!(found <= 1.02 * grid_best, "seed {seed}: CMA-ES {found} m against the grid's {grid_best} m");
        reached += usize::from(found <= grid_best);
        let csv = std::fs::read_to_string(out.join("convergence.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 10, "{csv}");
    }
    assert!(reached >= 2, "{reached} of 3 seeds reached the grid's best {grid_best} m");
}

/// SIGKILL in the middle of the second generation, then the same command: the same table and
/// convergence, byte for byte, as a run never killed.
#[test]
fn a_killed_optimisation_resumes_to_the_same_result() {
    let dir = temp_dir("optimise", "killed");
    let search = "[optimise]\nmethod = \"cma-es\"\ngenerations = 3\npopulation = 6\nseed = 9\n";
    let spec = write_study(&dir, "resume", None, search);
    let whole = dir.join("whole");
    let o = rubsim_study(&[spec.to_str().unwrap(), "--out", whole.to_str().unwrap(), "--quiet", "--keep", "summary"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let killed = dir.join("killed");
    let args =
        [spec.to_str().unwrap(), "--out", killed.to_str().unwrap(), "--quiet", "--keep", "summary", "--jobs", "1"];
    let mut child = Command::new(env!("CARGO_BIN_EXE_rubsim"))
        .arg("study")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Generation 1 is 2 baseline points and 12 designs' points; kill once a point of generation 2
    // has started.
    let started = std::time::Instant::now();
    while !killed.join("points/0016").exists() {
        assert!(started.elapsed() < Duration::from_secs(120), "the study did not reach generation 2");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!killed.join("convergence.csv").exists(), "killed before the end");
    let o = rubsim_study(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in ["study.csv", "convergence.csv"] {
        let (a, b) = (std::fs::read(whole.join(file)).unwrap(), std::fs::read(killed.join(file)).unwrap());
        assert!(a == b, "{file} differs after the resume");
    }
    // `--keep summary`: a finished point keeps its summary, not its records.
    assert!(killed.join("points/0003/summary.json").exists() && !killed.join("points/0003/timeseries.csv").exists());
}
