//! `rubsim study`: controller design by simulation (docs/studies.md). A study file names base
//! scenarios, the parameters to vary and what to judge; every point is checked before the first
//! run, run in a bounded pool (or one shard of it), kept in its own run directory, and gathered
//! into one table, the designs ranked and their Pareto front.

pub mod execute;
mod judge;
mod points;
mod progress;
mod results;
pub mod spec;
mod table;

use std::path::{Path, PathBuf};

use plant::scenario::Scenario;

pub use execute::{execute, Options, Runner, Shard, Timing};
pub use points::{expand, literal, Point};
pub use progress::Reporting;
pub use results::{merge, StudyResults};
pub use spec::{Aggregate, Base, Criterion, Figures, Goal, Heatmap, Kind, Objective, Spacing, Spec, Vary};
pub use table::{Cell, Design, Record, Status, Table};

/// Why a study cannot run or be read; every case names the file, key, point or value.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// An input (the study file, a shard's study.json) cannot be read: bad input.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the file system said.
        message: String,
    },
    /// A study's output cannot be written (a run failure, not bad input).
    #[error("cannot write {path}: {message}")]
    Write {
        /// The file or directory.
        path: String,
        /// What the file system said.
        message: String,
    },
    /// The study file is not valid TOML, or a key is unknown or of the wrong type.
    #[error("study `{path}`: `{key}`: {message}")]
    Spec {
        /// The study file.
        path: String,
        /// Dotted key, or `(syntax)`.
        key: String,
        /// The parser's message.
        message: String,
    },
    /// A value of the study file breaks a rule.
    #[error("study: `{key}` = {value}: {rule}")]
    Invalid {
        /// Dotted key in the study file.
        key: String,
        /// The value as text.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A point's scenario is refused.
    #[error("point {index} (base `{base}`{values}): {message}")]
    Point {
        /// The point's index.
        index: usize,
        /// Its base's label.
        base: String,
        /// Its varied values, `, key=value` each.
        values: String,
        /// The scenario's error.
        message: String,
    },
    /// The output directory holds something else, or is in use.
    #[error("--out {dir}: {message}")]
    OutDir {
        /// The directory.
        dir: String,
        /// What is wrong.
        message: String,
    },
    /// The output directory cannot be locked: not a directory, unusable, or another run's.
    #[error(transparent)]
    Locked(#[from] crate::rundir::RunDirError),
    /// A signal stopped the study; the interrupted points are rerun on a restart.
    #[error("the study was interrupted ({0}); run the same command again to resume")]
    Interrupted(String),
    /// Shards that do not form one study.
    #[error("merge: {0}")]
    Merge(String),
}

impl StudyError {
    /// The value `value` of `key` breaks `rule`.
    pub fn invalid(key: String, value: impl std::fmt::Display, rule: &str) -> Self {
        StudyError::Invalid { key, value: value.to_string(), rule: rule.into() }
    }
}

/// A study ready to run: the file, its points, and each point's checked scenario.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The study file as read.
    pub spec: Spec,
    /// Its text (kept in the outputs: a merge and `--best` re-expand it).
    pub text: String,
    /// The scenario file of each base, resolved against the study file's directory.
    pub scenarios: Vec<PathBuf>,
    /// Every point.
    pub points: Vec<Point>,
    /// Each point's scenario, loaded and checked with its overrides.
    pub loaded: Vec<Scenario>,
    /// CRC-32 of rubsim's version, the study file and every base scenario's text: the study's
    /// identity.
    pub fingerprint: String,
}

/// The `, key=value` list of a point's values.
pub fn describe(spec: &Spec, point: &Point) -> String {
    point.values.iter().map(|(v, x)| format!(", {}={}", spec.vary[*v].key, literal(x))).collect()
}

impl Plan {
    /// Reads a study file and checks everything before any run: its structure, criteria,
    /// objectives and figures, and every point's scenario with its overrides.
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let (spec, text) = spec::read(path)?;
        let points = expand(&spec)?;
        judge::check(&spec)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut hasher = crc32fast::Hasher::new();
        // A rebuilt rubsim of another version does not resume into results of this one.
        hasher.update(env!("CARGO_PKG_VERSION").as_bytes());
        hasher.update(text.as_bytes());
        let mut scenarios = Vec::new();
        for (b, base) in spec.bases.iter().enumerate() {
            let file = dir.join(&base.scenario);
            let unreadable = |e: std::io::Error| StudyError::Invalid {
                key: format!("base[{b}].scenario"),
                value: file.display().to_string(),
                rule: format!("must be a readable scenario file ({e})"),
            };
            // Canonical: the same study resumes whichever spelling of its path is given.
            let file = file.canonicalize().map_err(unreadable)?;
            hasher.update(&std::fs::read(&file).map_err(unreadable)?);
            scenarios.push(file);
        }
        let mut loaded = Vec::with_capacity(points.len());
        for p in &points {
            let s = crate::setup::load(&scenarios[p.base], &p.overrides).map_err(|e| StudyError::Point {
                index: p.index,
                base: spec.bases[p.base].label.clone(),
                values: describe(&spec, p),
                message: e.to_string(),
            })?;
            loaded.push(s);
        }
        let fingerprint = format!("{:08x}", hasher.finalize());
        Ok(Self { spec, text, scenarios, points, loaded, fingerprint })
    }
}
