//! The robustness map and the strongest passive mount as study plans on the one study engine
//! (docs/studies.md, docs/metrics.md "Robustness map"). The map is a shipped study file
//! (`studies/robustness-map.toml`): the stiff ring (the base its paper criterion is `against`),
//! a soft mount over its grid, and the controllers, over the operating conditions. A command may
//! put other scenarios in place of its passive and active bases and another grid in place of the
//! mount's; `rubsim paper` runs its passive bases at the scenario's own operating point.

mod report;

use std::path::{Path, PathBuf};

use plant::scenario::Mode;

pub use report::{ConfigurationReport, MapReport, MountScore, PointReport};

use crate::setup;
use crate::study::{Kind, Spec, StudyError, Table};

/// The mount grid's keys in a map study: soft-mount stiffness and damping per axis.
pub const MOUNT_KEYS: [&str; 2] = ["ring.mount_stiffness", "ring.mount_damping"];

/// What a command puts in place of the map study's own configurations; `None` or empty: the
/// study's.
#[derive(Debug, Clone, Default)]
pub struct Configurations {
    /// The scenario of every passive base (`--baseline`).
    pub baseline: Option<PathBuf>,
    /// One active base per scenario, labelled by its name, instead of the study's (`--active`).
    pub active: Vec<PathBuf>,
    /// The mount grid's stiffnesses [N/m] and dampings [N s/m] (`--mount-stiffness`,
    /// `--mount-damping`, `--mount K,C`).
    pub stiffness: Option<Vec<f64>>,
    /// See `stiffness`.
    pub damping: Option<Vec<f64>>,
    /// `--set` overrides for every point, after the study's own.
    pub overrides: Vec<String>,
}

/// A map study ready to be planned: its spec, the directory its base scenarios are relative
/// to, and each base's mode.
#[derive(Debug, Clone)]
pub struct MapStudy {
    /// The study, configurations applied.
    pub spec: Spec,
    /// Where the study file lies.
    pub dir: PathBuf,
    /// Passive or active, per base.
    pub modes: Vec<Mode>,
}

/// An absolute path for a scenario given on the command line, which the study resolves against
/// its own directory otherwise.
fn absolute(file: &Path) -> Result<PathBuf, StudyError> {
    file.canonicalize().map_err(|e| StudyError::Io { path: file.display().to_string(), message: e.to_string() })
}

impl MapStudy {
    /// Reads the map study `file` and applies `c`: every passive base takes `c.baseline`, the
    /// active bases become one per `c.active`, the mount grid takes `c.stiffness` and
    /// `c.damping`, every point takes `c.overrides` after the study's own `set`.
    pub fn read(file: &Path, c: &Configurations) -> Result<Self, StudyError> {
        let (mut spec, _) = crate::study::spec::read(file)?;
        let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut modes = Vec::new();
        for b in &spec.bases {
            modes.push(base_mode(&spec, &dir, b)?);
        }
        if let Some(baseline) = &c.baseline {
            let baseline = absolute(baseline)?;
            for (b, _) in spec.bases.iter_mut().zip(&modes).filter(|(_, m)| **m == Mode::Passive) {
                b.scenario = baseline.clone();
            }
        }
        if !c.active.is_empty() {
            let mut bases = Vec::new();
            for file in &c.active {
                let scenario = absolute(file)?;
                let label = setup::load(&scenario, &spec.study.set)
                    .map_err(|e| StudyError::Io { path: file.display().to_string(), message: e.to_string() })?;
                bases.push(crate::study::Base { label: label.name, scenario, set: Vec::new() });
            }
            let passive: Vec<_> =
                spec.bases.iter().zip(&modes).filter(|(_, m)| **m == Mode::Passive).map(|(b, _)| b.clone()).collect();
            spec.bases = passive.into_iter().chain(bases).collect();
            retain_bases(&mut spec);
        }
        for (key, values) in MOUNT_KEYS.iter().zip([&c.stiffness, &c.damping]) {
            let Some(values) = values else { continue };
            let Some(v) = spec.vary.iter_mut().find(|v| v.key == *key) else {
                return Err(StudyError::invalid(
                    "vary".into(),
                    file.display(),
                    &format!("a mount grid was given, and the map study varies no `{key}`"),
                ));
            };
            v.values = Some(values.iter().map(|&x| toml::Value::Float(x)).collect());
            (v.range, v.count) = (None, None);
        }
        spec.study.set.extend(c.overrides.iter().cloned());
        let mut modes = Vec::new();
        for b in &spec.bases {
            modes.push(base_mode(&spec, &dir, b)?);
        }
        Ok(Self { spec, dir, modes })
    }

    /// The map's passive bases alone at the scenario's own operating point (no condition
    /// varied): the stiff ring and the soft-mount grid of `rubsim paper`.
    pub fn passive_at_reference(&self) -> Spec {
        let mut spec = self.spec.clone();
        spec.bases =
            spec.bases.iter().zip(&self.modes).filter(|(_, m)| **m == Mode::Passive).map(|(b, _)| b.clone()).collect();
        spec.vary.retain(|v| !v.condition);
        retain_bases(&mut spec);
        spec.study.name = format!("{} at the reference point", spec.study.name);
        spec
    }

    /// The active bases: label, scenario file and the overrides of a run of each.
    pub fn active(&self) -> Vec<(String, PathBuf, Vec<String>)> {
        self.spec
            .bases
            .iter()
            .zip(&self.modes)
            .filter(|(_, m)| **m == Mode::Active)
            .map(|(b, _)| {
                let overrides = self.spec.study.set.iter().chain(&b.set).cloned().collect();
                (b.label.clone(), self.dir.join(&b.scenario), overrides)
            })
            .collect()
    }
}

/// The mode of base `b`'s scenario with the study's and its own overrides.
fn base_mode(spec: &Spec, dir: &Path, b: &crate::study::Base) -> Result<Mode, StudyError> {
    let overrides: Vec<String> = spec.study.set.iter().chain(&b.set).cloned().collect();
    let file = dir.join(&b.scenario);
    setup::load(&file, &overrides)
        .map(|s| s.mode)
        .map_err(|e| StudyError::Io { path: file.display().to_string(), message: e.to_string() })
}

/// Drops what names a base no longer there: labels from `bases` lists, an entry whose list is
/// left empty, a criterion against it, a heat map of it or of a key no longer varied.
fn retain_bases(spec: &mut Spec) {
    let labels: Vec<String> = spec.bases.iter().map(|b| b.label.clone()).collect();
    let known = |l: &String| labels.contains(l);
    spec.vary.retain_mut(|v| match &mut v.bases {
        Some(list) => {
            list.retain(known);
            !list.is_empty()
        }
        None => true,
    });
    spec.criteria.retain(|c| c.against.as_ref().is_none_or(known));
    let varied: Vec<String> = spec.vary.iter().map(|v| v.key.clone()).collect();
    spec.figures
        .heatmap
        .retain(|h| h.base.as_ref().is_none_or(known) && varied.contains(&h.x) && varied.contains(&h.y));
}

/// The map's paper criterion: its name and the base it judges against (the stiff ring).
pub fn paper_criterion(spec: &Spec) -> Result<(String, usize), StudyError> {
    spec.criteria
        .iter()
        .find(|c| c.kind == Kind::Paper)
        .and_then(|c| Some((c.name.clone(), spec.base_index(c.against.as_deref()?)?)))
        .ok_or_else(|| {
            StudyError::invalid(
                "criterion".into(),
                &spec.study.name,
                "a map study judges by a paper criterion against its stiff ring (kind = \"paper\")",
            )
        })
}

/// The strongest design of base `b` (a passive mount over its grid): of the designs whose ring
/// stayed within its travel at every point (criterion `paper`'s `within_travel`), the first by
/// the study's ranking (most points passed, then the objectives in order). `None` if every
/// design left its travel somewhere or failed.
pub fn strongest(table: &Table, b: usize, paper: &str) -> Option<usize> {
    strongest_stiffer(table, b, paper, 0.0)
}

/// The strongest design of base `b`, as [`strongest`], among the mounts of at least
/// `least_stiffness` [N/m]: the strongest buildable mount with [`buildable_stiffness`].
pub fn strongest_stiffer(table: &Table, b: usize, paper: &str, least_stiffness: f64) -> Option<usize> {
    let label = &table.spec.bases[b].label;
    let within = format!("{paper}.within_travel");
    let inside = |d: usize| {
        table.designs[d].points.iter().all(|&p| table.cell(p, &within) == Some(&crate::study::Cell::Bool(true)))
    };
    let stiff_enough = |d: usize| {
        let prefix = format!("{}=", MOUNT_KEYS[0]);
        table.designs[d]
            .parameters
            .iter()
            .find_map(|p| p.strip_prefix(&prefix)?.parse::<f64>().ok())
            .is_some_and(|k| k >= least_stiffness)
    };
    table.ranking().into_iter().find(|&d| table.designs[d].base == *label && inside(d) && stiff_enough(d))
}

/// A buildable mount's label in tables: its design's, with `buildable` for the base's name.
pub fn buildable_label(design: &crate::study::Design) -> String {
    design.short_label().replacen(&design.base, "buildable", 1)
}

/// Standard gravity [m/s²].
const GRAVITY: f64 = 9.80665;

/// The least mount stiffness per axis a ring can be built on [N/m]: under its own weight on a
/// horizontal rotor it sags m_a g / k, which must stay within a third of the clearance δ0, or the
/// ring sits on the rotor at rest. 4.9e4 N/m for the reference rig's 0.5 kg ring and 0.3 mm.
pub fn buildable_stiffness(s: &plant::scenario::Scenario) -> f64 {
    3.0 * s.ring.mass * GRAVITY / s.ring.clearance
}
