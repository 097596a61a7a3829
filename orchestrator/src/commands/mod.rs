//! One module per command of `rubsim`: its arguments and `run(args)`. The binary parses the
//! command line and calls one of them; what they share is here: the scenario arguments, the
//! number of jobs, and the checks of an executable and of a sync log given as input.

pub mod calibrate;
pub mod check;
pub mod compare;
pub mod fmu;
pub mod log;
pub mod modes;
pub mod paper;
pub mod protocol_layouts;
pub mod replay;
pub mod robustness;
pub mod run;
pub mod study;

use std::path::{Path, PathBuf};

use plant::scenario::{Mode, Scenario};

use crate::failure::Failure;
use crate::map::Configurations;
use crate::{parallel, setup};

/// Options shared by every command that reads a scenario.
#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML, SI units).
    pub scenario: PathBuf,
    /// Override a value: dotted key and TOML value, e.g. `--set ring.clearance=1e-3`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Run for T seconds (`timing.t_end = T`); where they no longer fit, the unbalance's onset
    /// moves to T/4 and the steady window to half of the time after it, in whole controller
    /// periods (said on stderr).
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
}

impl ScenarioArgs {
    /// The scenario with its overrides (and `--duration`), checked with its `[controller]`
    /// section.
    pub fn load(&self) -> Result<Scenario, setup::LoadError> {
        let Some(t_end) = self.duration else { return setup::load(&self.scenario, &self.overrides) };
        if !(t_end.is_finite() && t_end > 0.0) {
            let rule = "must be a finite number of seconds > 0".into();
            let invalid =
                plant::scenario::ScenarioError::Invalid { key: "--duration".into(), value: t_end.to_string(), rule };
            return Err(invalid.into());
        }
        // The file and the overrides as given, checked, then the times that no longer fit.
        let s = setup::load(&self.scenario, &self.overrides)?;
        let t_on = if s.unbalance.t_on < t_end { s.unbalance.t_on } else { t_end / 4.0 };
        // Half of what follows the onset, in whole controller periods (the 1e-12 keeps a
        // quotient a rounding below a whole number, 2249.9999999999995, from losing a period).
        let dt = s.timing.dt_controller;
        let window = s.metrics.steady_window.min(((t_end - t_on) / 2.0 / dt * (1.0 + 1e-12)).floor().max(1.0) * dt);
        let mut overrides = self.overrides.clone();
        overrides.push(format!("timing.t_end={t_end:?}"));
        let mut moved = Vec::new();
        if t_on != s.unbalance.t_on {
            overrides.push(format!("unbalance.t_on={t_on:?}"));
            moved.push(format!("unbalance.t_on {} → {t_on} s", s.unbalance.t_on));
        }
        if window != s.metrics.steady_window {
            overrides.push(format!("metrics.steady_window={window:?}"));
            moved.push(format!("metrics.steady_window {} → {window} s", s.metrics.steady_window));
        }
        if !moved.is_empty() {
            eprintln!("--duration {t_end} s: {}, to fit", moved.join(", "));
        }
        setup::load(&self.scenario, &overrides)
    }
}

/// The map study and what takes the place of its configurations (`rubsim paper`,
/// `rubsim robustness`).
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// The map study: the stiff ring, the soft-mount grid and the controllers over the operating
    /// conditions.
    #[arg(long, default_value = "studies/robustness-map.toml")]
    pub map: PathBuf,
    /// The stiff passive ring, the baseline of every reduction and verdict, and the ring the
    /// soft mounts hold (default: the map study's).
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Active scenarios, one configuration each, instead of the map study's (repeatable).
    #[arg(long)]
    pub active: Vec<PathBuf>,
    /// Soft-mount stiffnesses to search [N/m], comma-separated (default: the map study's grid).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub mount_stiffness: Vec<f64>,
    /// Soft-mount dampings to search [N s/m], comma-separated (default: the map study's grid).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub mount_damping: Vec<f64>,
    /// Override a value in every scenario (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

impl MapArgs {
    /// The configurations the command line gives, checked: the baseline passive, each active
    /// scenario active, the grid's values finite and ≥ 0. The map study checks every point.
    pub fn configurations(&self) -> Result<Configurations, Failure> {
        if let Some(b) = &self.baseline {
            if setup::load(b, &self.overrides)?.mode != Mode::Passive {
                return Err(Failure::Input(format!("--baseline {}: must be a passive scenario", b.display())));
            }
        }
        for file in &self.active {
            if setup::load(file, &self.overrides)?.mode != Mode::Active {
                return Err(Failure::Input(format!("--active {}: must be an active scenario", file.display())));
            }
        }
        for (flag, values) in [("--mount-stiffness", &self.mount_stiffness), ("--mount-damping", &self.mount_damping)] {
            if let Some(bad) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(Failure::Input(format!("{flag} contains {bad}: values must be finite and ≥ 0")));
            }
        }
        let given = |v: &Vec<f64>| (!v.is_empty()).then(|| v.clone());
        Ok(Configurations {
            baseline: self.baseline.clone(),
            active: self.active.clone(),
            stiffness: given(&self.mount_stiffness),
            damping: given(&self.mount_damping),
            overrides: self.overrides.clone(),
        })
    }
}

/// `--jobs`: at least one; by default the machine's cores.
pub fn jobs(given: Option<usize>) -> Result<usize, Failure> {
    match given {
        Some(0) => Err(Failure::Input("--jobs = 0: must be ≥ 1".into())),
        Some(n) => Ok(n),
        None => Ok(parallel::default_jobs()),
    }
}

/// A file that must be a program this user may run.
pub fn check_executable(flag: &str, path: &Path) -> Result<(), Failure> {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::metadata(path) {
        Err(e) => Err(Failure::Input(format!("{flag} {}: {e}", path.display()))),
        Ok(m) if !m.is_file() => Err(Failure::Input(format!("{flag} {}: not a file", path.display()))),
        Ok(m) if m.permissions().mode() & 0o111 == 0 => {
            Err(Failure::Input(format!("{flag} {}: not executable (chmod +x it)", path.display())))
        }
        Ok(_) => interpreter(path).map_err(|e| Failure::Input(format!("{flag} {}: {e}", path.display()))),
    }
}

/// A script's `#!` interpreter must be there: an absolute path that is an executable file, or
/// for `/usr/bin/env [-S] NAME`, a NAME found on PATH. Otherwise exec fails with "No such file"
/// naming the script, not what is missing.
fn interpreter(script: &Path) -> Result<(), String> {
    use std::io::Read;
    let mut head = [0u8; 256];
    let n = plant::files::open_regular(script).and_then(|mut f| f.read(&mut head)).map_err(|e| e.to_string())?;
    let Some(line) = head[..n].strip_prefix(b"#!") else { return Ok(()) };
    let line = String::from_utf8_lossy(line.split(|&b| b == b'\n').next().unwrap_or_default()).into_owned();
    let mut words = line.split_whitespace();
    let Some(program) = words.next() else { return Err("its #! line names no interpreter".into()) };
    let runnable = |p: &Path| {
        use std::os::unix::fs::PermissionsExt;
        std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    };
    if !runnable(Path::new(program)) {
        return Err(format!("its #! interpreter {program} is missing or not executable"));
    }
    if Path::new(program).file_name().is_some_and(|n| n == "env") {
        // The first word that is neither an option of env's nor NAME=VALUE: what env runs.
        let Some(name) = words.find(|w| !w.starts_with('-') && !w.contains('=')) else { return Ok(()) };
        let path = std::env::var_os("PATH").unwrap_or_default();
        if !name.contains('/') && !std::env::split_paths(&path).any(|dir| runnable(&dir.join(name))) {
            return Err(format!(
                "its #! line runs `{name}` through env, and no {name} is on PATH (activate its venv?)"
            ));
        }
    }
    Ok(())
}

/// A file the user gave as a sync log: it must be one, of this protocol version (bad input, exit 2,
/// otherwise); damage further in is the replay's or the export's to report.
pub fn check_log(path: &Path) -> Result<(), Failure> {
    // Opened only if a regular file: a FIFO would block the open itself.
    let file = plant::files::open_regular(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    protocol::sync_log::LogReader::new(std::io::BufReader::new(file))
        .map(|_| ())
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}
