//! `rubsim compare DIR...`: runs of one operating point side by side, one column each. The
//! passive runs come first and are the baselines; every other column gives its reductions and the
//! paper's verdict against each of them (docs/metrics.md "Comparing runs").

use std::path::{Path, PathBuf};

use plant::metrics::RunMetrics;
use plant::record::{RunStatus, Summary};
use plant::scenario::{Mode, Scenario};
use serde::Serialize;

use crate::criteria::{Verdict, PAPER};
use crate::report::whirl_ratio;

/// Why a set of run directories cannot be compared (bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A run directory's `summary.json` or `scenario.toml` cannot be read or parsed.
    #[error("{dir}: {message}")]
    Read {
        /// The run directory.
        dir: String,
        /// Which file failed and why.
        message: String,
    },
    /// Fewer than two run directories were given.
    #[error("compare needs two run directories at least, a passive baseline first; {given} given")]
    TooFew {
        /// Number of run directories given.
        given: usize,
    },
    /// The first run, the baseline, is an active run.
    #[error("{dir}: the first run is the baseline and must be passive, but `{label}` is active")]
    FirstNotPassive {
        /// The first run directory.
        dir: String,
        /// Its scenario name.
        label: String,
    },
    /// A passive run comes after an active one: the passive baselines must be given first.
    #[error("{passive} is passive but comes after the active run {active}: give the passive baselines first")]
    PassiveAfterActive {
        /// The passive run directory that came late.
        passive: String,
        /// The first active run directory given before it.
        active: String,
    },
    /// A run's summary has status failed: its metrics cover only part of the run.
    #[error("{dir}: the run failed ({error}); its metrics cover only part of the run")]
    Failed {
        /// The failed run's directory.
        dir: String,
        /// The error the run stopped with, from its `summary.json`.
        error: String,
    },
    /// A run's scenario differs from the first run's in more than name, mode, ring mount, actuator and controller.
    #[error("{dir} is not at the operating point of {baseline}: `{key}` = {value} against {baseline_value}")]
    DifferentPoint {
        /// The run directory that differs.
        dir: String,
        /// The first run's directory, whose operating point is the reference.
        baseline: String,
        /// The first dotted scenario key (in sorted order) whose values differ.
        key: String,
        /// That key's value in this run, as TOML (or `(missing)`).
        value: String,
        /// That key's value in the first run, as TOML (or `(missing)`).
        baseline_value: String,
    },
}

/// One run directory, read.
#[derive(Debug, Clone)]
pub struct Column {
    /// The directory.
    pub dir: PathBuf,
    /// The scenario's name.
    pub label: String,
    /// Passive or active.
    pub mode: Mode,
    /// Its metrics.
    pub metrics: RunMetrics,
    /// The ring's travel per axis on this rig, the actuator stroke [m].
    pub travel: f64,
}

/// The keys of a resolved scenario that make the operating point: everything but the name, the
/// mode, the passive mount, the actuators and the controller.
fn operating_point(s: &Scenario) -> toml::Table {
    let mut t = toml::Table::try_from(s).expect("a scenario always serialises");
    for key in ["name", "mode", "actuator", "controller"] {
        t.remove(key);
    }
    if let Some(toml::Value::Table(ring)) = t.get_mut("ring") {
        ring.remove("mount_stiffness");
        ring.remove("mount_damping");
    }
    t
}

/// The first dotted key where two tables differ, with both values.
fn first_difference(a: &toml::Table, b: &toml::Table, prefix: &str) -> Option<(String, String, String)> {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    for key in keys {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match (a.get(key), b.get(key)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                if let Some(d) = first_difference(x, y, &path) {
                    return Some(d);
                }
            }
            (x, y) if x != y => {
                let show = |v: Option<&toml::Value>| v.map_or("(missing)".to_string(), |v| v.to_string());
                return Some((path, show(x), show(y)));
            }
            _ => {}
        }
    }
    None
}

impl Column {
    /// Reads `dir/summary.json` and `dir/scenario.toml`.
    pub fn read(dir: &Path) -> Result<(Self, Scenario), CompareError> {
        let fail = |message: String| CompareError::Read { dir: dir.display().to_string(), message };
        let summary = Summary::read(dir).map_err(|e| fail(format!("cannot read summary.json: {e}")))?;
        if summary.status == RunStatus::Failed {
            return Err(CompareError::Failed {
                dir: dir.display().to_string(),
                error: summary.error.unwrap_or_default(),
            });
        }
        let scenario =
            Scenario::load(&dir.join("scenario.toml"), &[]).map_err(|e| fail(format!("scenario.toml: {e}")))?;
        let column = Column {
            dir: dir.to_path_buf(),
            label: summary.scenario,
            mode: summary.mode,
            metrics: summary.metrics,
            travel: scenario.actuator.stroke,
        };
        Ok((column, scenario))
    }

    /// Reads every directory and checks that they make a comparison: two at least, the passive
    /// baselines first, no failed run, all at the first run's operating point.
    pub fn read_all(dirs: &[PathBuf]) -> Result<Vec<Self>, CompareError> {
        if dirs.len() < 2 {
            return Err(CompareError::TooFew { given: dirs.len() });
        }
        let mut columns: Vec<Column> = Vec::new();
        let mut point: Option<toml::Table> = None;
        for dir in dirs {
            let (column, scenario) = Column::read(dir)?;
            if columns.is_empty() && column.mode != Mode::Passive {
                return Err(CompareError::FirstNotPassive { dir: dir.display().to_string(), label: column.label });
            }
            if let Some(active) = columns.iter().find(|c| c.mode == Mode::Active) {
                if column.mode == Mode::Passive {
                    return Err(CompareError::PassiveAfterActive {
                        passive: dir.display().to_string(),
                        active: active.dir.display().to_string(),
                    });
                }
            }
            let this = operating_point(&scenario);
            match &point {
                None => point = Some(this),
                Some(first) => {
                    if let Some((key, value, baseline_value)) = first_difference(&this, first, "") {
                        return Err(CompareError::DifferentPoint {
                            dir: dir.display().to_string(),
                            baseline: columns[0].dir.display().to_string(),
                            key,
                            value,
                            baseline_value,
                        });
                    }
                }
            }
            columns.push(column);
        }
        Ok(columns)
    }
}

/// A column against one baseline.
#[derive(Debug, Clone, Serialize)]
pub struct Against {
    /// The baseline's column index.
    pub baseline: usize,
    /// The baseline's label.
    pub baseline_label: String,
    /// The verdict by the paper's criteria (reductions included).
    pub verdict: Verdict,
}

/// A column of the comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnReport {
    /// Scenario name.
    pub label: String,
    /// Run directory.
    pub dir: String,
    /// Passive or active.
    pub mode: Mode,
    /// The run's metrics.
    pub metrics: RunMetrics,
    /// Against every passive baseline but itself.
    pub against: Vec<Against>,
}

/// `comparison.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The thresholds the verdicts use.
    pub criteria: crate::criteria::Criteria,
    /// The columns in the order given; the passive ones are the baselines.
    pub columns: Vec<ColumnReport>,
}

/// Every column against every passive baseline.
pub fn compare(columns: &[Column]) -> Comparison {
    let baselines: Vec<(usize, &Column)> =
        columns.iter().enumerate().filter(|(_, c)| c.mode == Mode::Passive).collect();
    let reports = columns
        .iter()
        .enumerate()
        .map(|(i, c)| ColumnReport {
            label: c.label.clone(),
            dir: c.dir.display().to_string(),
            mode: c.mode,
            metrics: c.metrics.clone(),
            against: baselines
                .iter()
                .filter(|&&(b, _)| b != i)
                .map(|&(b, baseline)| Against {
                    baseline: b,
                    baseline_label: baseline.label.clone(),
                    verdict: PAPER.judge(&baseline.metrics, &c.metrics, c.travel),
                })
                .collect(),
        })
        .collect();
    Comparison { criteria: PAPER, columns: reports }
}

/// A steady figure with a `*` when it is transient.
fn steady(value: f64, steady: bool) -> String {
    format!("{value:.3}{}", if steady { " " } else { "*" })
}

impl Comparison {
    /// Prints the table: one column per run, then the reductions against each baseline.
    pub fn print(&self) {
        let width = self.columns.iter().map(|c| c.label.chars().count()).max().unwrap_or(0).max(16) + 2;
        let row = |name: &str, cells: Vec<String>| {
            print!("{name:<44}");
            for c in cells {
                print!("{c:>width$}");
            }
            println!();
        };
        let each = |f: &dyn Fn(&ColumnReport) -> String| self.columns.iter().map(f).collect::<Vec<_>>();
        row("", each(&|c| c.label.clone()));
        row("ring", each(&|c| c.mode.to_string()));
        row("peak contact force F_k [N]", each(&|c| format!("{:.1} ", c.metrics.contact.peak_force_n)));
        row("sustained peak F_k [N]", each(&|c| format!("{:.1} ", c.metrics.contact.sustained_peak_force_n)));
        row("RMS contact force [N]", each(&|c| format!("{:.1} ", c.metrics.contact.rms_force_n)));
        row(
            "steady mean F_k [N]",
            each(&|c| {
                let f = c.metrics.contact.steady_mean_force_n;
                steady(f.value, f.steady)
            }),
        );
        row(
            "steady contact fraction [-]",
            each(&|c| {
                let f = c.metrics.contact.steady_contact_fraction;
                steady(f.value, f.steady)
            }),
        );
        row(
            "largest shaft deflection, peak [mm]",
            each(&|c| format!("{:.3} ", 1e3 * c.metrics.deflection.shaft_peak_m)),
        );
        row(
            "largest shaft deflection, steady max [mm]",
            each(&|c| {
                let f = c.metrics.deflection.shaft_steady_max_m;
                steady(1e3 * f.value, f.steady)
            }),
        );
        row(
            "aux-sensor |r_r|, steady max [mm]",
            each(&|c| {
                let f = c.metrics.deflection.aux_steady_max_m;
                steady(1e3 * f.value, f.steady)
            }),
        );
        row("ring travel per axis, peak [mm]", each(&|c| format!("{:.3} ", 1e3 * c.metrics.ring.ring_peak_axis_m)));
        row("whirl of r_r (×spin)", each(&|c| whirl_ratio(&c.metrics.whirl.rotor, &c.metrics.whirl.spin_hz)));
        row("whirl of r_r − r_a (×spin)", each(&|c| whirl_ratio(&c.metrics.whirl.contact, &c.metrics.whirl.spin_hz)));
        row(
            "spectral resolution [Hz]",
            each(&|c| c.metrics.whirl.rotor.resolution_hz.map_or("-".into(), |r| format!("{r:.2} "))),
        );
        for (b, baseline) in self.columns.iter().enumerate().filter(|(_, c)| c.mode == Mode::Passive) {
            println!("against {}:", baseline.label);
            let find = |c: &ColumnReport| c.against.iter().find(|a| a.baseline == b).map(|a| a.verdict);
            let cell = |c: &ColumnReport, f: &dyn Fn(&Verdict) -> String| find(c).map_or(String::new(), |v| f(&v));
            row("  peak F_k change", each(&|c| cell(c, &|v| format!("{:+.1} % ", -100.0 * v.reductions.force))));
            row(
                "  sustained peak F_k change",
                each(&|c| cell(c, &|v| format!("{:+.1} % ", -100.0 * v.reductions.sustained_force))),
            );
            row(
                "  steady deflection change",
                each(&|c| cell(c, &|v| format!("{:+.1} % ", -100.0 * v.reductions.deflection))),
            );
            row(
                "  paper's criteria (−85 %, −75 %, sync, contact)",
                each(&|c| cell(c, &|v| format!("{} ", v.summary()))),
            );
        }
        let transient: Vec<String> = self
            .columns
            .iter()
            .filter(|c| !c.metrics.steadiness.steady)
            .map(|c| format!("{} ({})", c.label, c.metrics.steadiness.transient.join(", ")))
            .collect();
        if transient.is_empty() {
            println!(
                "every steady figure is steady: drift between the halves of the steady window ≤ {} %",
                100.0 * self.limit()
            );
        } else {
            println!(
                "* transient (drift > {} % between the halves of the steady window): {}",
                100.0 * self.limit(),
                transient.join("; ")
            );
        }
    }

    fn limit(&self) -> f64 {
        self.columns.first().map_or(0.0, |c| c.metrics.steadiness.drift_limit)
    }
}
