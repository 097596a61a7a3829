//! A study ready to run: its file (or a spec made by a command from a shipped study), its
//! points, and each point's scenario loaded and checked before the first run.

use std::path::{Path, PathBuf};

use plant::scenario::Scenario;

use super::judge;
use super::points::{expand, literal, Point};
use super::spec::{self, Spec};
use super::StudyError;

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
        Self::new(spec, text, path.parent().unwrap_or(Path::new(".")))
    }

    /// The plan of a study a command made (`rubsim robustness`, `rubsim paper`): checked as a
    /// file is, its text the spec as TOML; base scenarios relative to `dir` (or absolute).
    pub fn from_spec(spec: Spec, dir: &Path) -> Result<Self, StudyError> {
        let text = toml::to_string(&spec).map_err(|e| StudyError::Spec {
            path: spec.study.name.clone(),
            key: "(spec)".into(),
            message: e.to_string(),
        })?;
        Self::new(spec, text, dir)
    }

    /// The plan with the optimiser's rows `drawn` (docs/studies.md "[optimise]"): the points
    /// of a new generation append to the plan's, whose loaded scenarios are kept.
    pub fn with_drawn(&self, drawn: Vec<Vec<f64>>) -> Result<Self, StudyError> {
        let mut spec = self.spec.clone();
        spec.drawn = drawn;
        let points = expand(&spec)?;
        debug_assert!(self.points.iter().zip(&points).all(|(a, b)| a == b), "a generation appends its points");
        let mut loaded = self.loaded.clone();
        for p in &points[self.points.len()..] {
            loaded.push(load_point(&spec, &self.scenarios, p)?);
        }
        Ok(Self { spec, points, loaded, ..self.clone() })
    }

    /// Checks `spec` (its `text`, base scenarios relative to `dir`) and loads every point.
    fn new(spec: Spec, text: String, dir: &Path) -> Result<Self, StudyError> {
        let points = expand(&spec)?;
        judge::check(&spec)?;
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
            hasher.update(plant::files::read_text(&file).map_err(unreadable)?.as_bytes());
            scenarios.push(file);
        }
        let loaded = points.iter().map(|p| load_point(&spec, &scenarios, p)).collect::<Result<Vec<_>, _>>()?;
        let fingerprint = format!("{:08x}", hasher.finalize());
        Ok(Self { spec, text, scenarios, points, loaded, fingerprint })
    }
}

/// A point's scenario, loaded and checked with its overrides.
fn load_point(spec: &Spec, scenarios: &[PathBuf], p: &Point) -> Result<Scenario, StudyError> {
    crate::setup::load(&scenarios[p.base], &p.overrides).map_err(|e| StudyError::Point {
        index: p.index,
        base: spec.bases[p.base].label.clone(),
        values: describe(spec, p),
        message: e.to_string(),
    })
}
