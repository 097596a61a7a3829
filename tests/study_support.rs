//! What the study tests share: the scenarios' paths, a 2×2 study file, `rubsim study` under a
//! watchdog, and a summary's number.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::support::{stderr, watchdog};

/// Rubsim's scenarios, absolute.
pub fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name).display().to_string()
}

/// A 2×2 study of the paper's law (F_u × f_perm) with the stiff ring at each F_u as the baseline:
/// 2 + 4 points of 1.3 s each; `extra` is appended to the file.
pub fn write_study(dir: &Path, extra: &str) -> PathBuf {
    let text = format!(
        r#"[study]
name = "two-by-two"
set = ["timing.t_end=1.3", "metrics.steady_window=0.2"]

[[base]]
label = "stiff ring"
scenario = "{passive}"

[[base]]
label = "paper's law"
scenario = "{active}"

[[vary]]
key = "unbalance.force"
values = [20.0, 30.0]
condition = true

[[vary]]
key = "controller.f_perm"
values = [8.0, 12.0]
bases = ["paper's law"]

[[criterion]]
name = "paper"
kind = "paper"
against = "stiff ring"

[[criterion]]
name = "travel"
kind = "bound"
metric = "ring.ring_peak_axis_m"
max = 1e-3

[[objective]]
metric = "contact.peak_force_n"
goal = "min"

[[objective]]
metric = "deflection.shaft_steady_max_m.value"
goal = "min"

[[figures.heatmap]]
x = "unbalance.force"
y = "controller.f_perm"
metric = "contact.peak_force_n"
{extra}"#,
        passive = scenario("passive-500rpm.toml"),
        active = scenario("active-500rpm.toml"),
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `rubsim study` with `args` and environment `env`, under a watchdog of 120 s.
pub fn study(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    study_within(args, env, Duration::from_secs(120))
}

/// [`study`] under a watchdog of `limit`, for a long study.
pub fn study_within(args: &[&str], env: &[(&str, &str)], limit: Duration) -> std::process::Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_rubsim"));
    command.arg("study").args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    for (k, v) in env {
        command.env(k, v);
    }
    for k in ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN", "JOB_COMPLETION_INDEX"] {
        if !env.iter().any(|(e, _)| *e == k) {
            command.env_remove(k);
        }
    }
    watchdog(command.spawn().unwrap(), limit)
}

/// `rubsim study ARGS` started in the background, its output piped (for [`watchdog`]).
pub fn spawn_study(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_rubsim"))
        .arg("study")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

pub fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), stderr(o));
}

/// The value of `key` in a summary.json, as written.
pub fn summary_number(dir: &Path, key: &[&str]) -> f64 {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    key.iter().fold(&v, |v, k| &v[*k]).as_f64().unwrap()
}
