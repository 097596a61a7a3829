//! A study file (docs/studies.md): the base scenarios, the parameters to vary, how they are
//! combined, and what is judged. Read and checked here; expanded into points by `points`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::StudyError;

/// The study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `[study]`: name, description, overrides for every point.
    pub study: Header,
    /// `[[base]]`: the scenarios every other dimension is applied to; a dimension of its own.
    #[serde(rename = "base")]
    pub bases: Vec<Base>,
    /// `[[vary]]`: one parameter each, any `--set` key.
    #[serde(default, rename = "vary")]
    pub vary: Vec<Vary>,
    /// `[sample]`: a Latin-hypercube sample of the `range` entries that give no `count`.
    #[serde(default)]
    pub sample: Option<Sample>,
    /// `[optimise]`: the `range` entries without a `count` searched by an optimiser instead.
    #[serde(default)]
    pub optimise: Option<Optimise>,
    /// `[[objective]]`: what ranks the designs, first objective first.
    #[serde(default, rename = "objective")]
    pub objectives: Vec<Objective>,
    /// `[[criterion]]`: pass/fail tests of every point.
    #[serde(default, rename = "criterion")]
    pub criteria: Vec<Criterion>,
    /// `[figures]`: heat maps and the Pareto plot's axes.
    #[serde(default)]
    pub figures: Figures,
    /// The rows an optimiser has drawn so far, one value per optimised entry in file order
    /// (kept in `study.json`, never in the file).
    #[serde(skip)]
    pub drawn: Vec<Vec<f64>>,
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Name in tables and progress lines.
    pub name: String,
    /// What the study asks, in a sentence or two.
    #[serde(default)]
    pub description: String,
    /// `KEY=VALUE` overrides applied to every point first (e.g. a shorter `timing.t_end`).
    #[serde(default)]
    pub set: Vec<String>,
    /// A controller of the user's (binary or script), relative to the study file: every active
    /// point runs with it as two processes, as with `--controller`, which overrides it.
    #[serde(default)]
    pub controller: Option<PathBuf>,
}

/// `[[base]]`: one base scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Base {
    /// Name in tables, criteria (`against`) and `bases` lists; unique.
    pub label: String,
    /// Scenario file, relative to the study file.
    pub scenario: PathBuf,
    /// Its own overrides, after the study's.
    #[serde(default)]
    pub set: Vec<String>,
}

/// How the values of a `range` are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spacing {
    /// Evenly.
    #[default]
    Linear,
    /// Evenly in the logarithm (both ends > 0).
    Log,
}

/// `[[vary]]`: one parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// The dotted `--set` key, e.g. `controller.alpha` or `unbalance.force`.
    pub key: String,
    /// The values, any TOML values of the key's type.
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    /// `[low, high]`: `count` values spaced by `spacing`, or sampled by `[sample]` without `count`.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
    /// Values of a `range` on a grid.
    #[serde(default)]
    pub count: Option<usize>,
    /// Spacing of a `range`.
    #[serde(default)]
    pub spacing: Spacing,
    /// Entries of one group are zipped (the i-th values together, equal counts); groups are
    /// crossed. Without a group an entry is its own.
    #[serde(default)]
    pub group: Option<String>,
    /// An operating condition (unbalance, friction, speed…): a design is judged over all of
    /// them, and a baseline is matched at the same conditions. Otherwise a design parameter.
    #[serde(default)]
    pub condition: bool,
    /// The base labels it applies to (default: all).
    #[serde(default)]
    pub bases: Option<Vec<String>>,
    /// Where an optimiser starts in a `range` (default: its middle, in its spacing).
    #[serde(default)]
    pub start: Option<f64>,
}

/// The sampling method of `[sample]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// One value per stratum of every dimension, strata paired by seeded permutations.
    LatinHypercube,
}

/// `[sample]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    /// The method.
    pub method: Method,
    /// Samples.
    pub count: usize,
    /// Seed of the generator (the same seed gives the same sample everywhere).
    pub seed: u64,
}

/// The optimiser of `[optimise]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Optimiser {
    /// CMA-ES (Hansen 2016, "The CMA Evolution Strategy: A Tutorial").
    CmaEs,
}

/// `[optimise]`: a search over the optimised entries, one generation of designs a batch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optimise {
    /// The optimiser.
    pub method: Optimiser,
    /// Generations to run.
    pub generations: usize,
    /// Designs a generation, λ (default 4 + ⌊3 ln n⌋ for n optimised entries).
    #[serde(default)]
    pub population: Option<usize>,
    /// Seed of the generator: the same seed gives the same search on every machine.
    pub seed: u64,
    /// Initial step size σ0, in the unit cube the ranges are mapped to (default 0.3).
    #[serde(default = "default_sigma")]
    pub sigma: f64,
}

fn default_sigma() -> f64 {
    0.3
}

/// Minimise or maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Goal {
    /// Smaller is better.
    Min,
    /// Larger is better.
    Max,
}

/// How an objective is taken over a design's conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Aggregate {
    /// The mean over the conditions.
    #[default]
    Mean,
    /// The worst value over the conditions (the largest for `min`, the smallest for `max`).
    Worst,
}

/// `[[objective]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// A metric of the table: a summary key (`contact.peak_force_n`) or a criterion's figure
    /// (`paper.combined_reduction`).
    pub metric: String,
    /// Minimise or maximise.
    pub goal: Goal,
    /// Over a design's conditions.
    #[serde(default)]
    pub over_conditions: Aggregate,
}

/// The kind of a criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// `metric` within `min` and/or `max`.
    Bound,
    /// 1 − metric/baseline's ≥ `at_least`, against the base `against` at the same conditions.
    Reduction,
    /// The paper's criteria (docs/metrics.md "Judging a run") against `against`.
    Paper,
}

/// `[[criterion]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    /// Column name; unique.
    pub name: String,
    /// Bound, reduction or the paper's.
    pub kind: Kind,
    /// The metric (bound, reduction).
    #[serde(default)]
    pub metric: Option<String>,
    /// Several metrics instead of one (reduction): its figure is the smallest of their
    /// reductions, so it passes when every one reaches `at_least`.
    #[serde(default)]
    pub metrics: Option<Vec<String>>,
    /// Least value (bound).
    #[serde(default)]
    pub min: Option<f64>,
    /// Largest value (bound).
    #[serde(default)]
    pub max: Option<f64>,
    /// The baseline's base label (reduction, paper).
    #[serde(default)]
    pub against: Option<String>,
    /// Least reduction [-] (reduction).
    #[serde(default)]
    pub at_least: Option<f64>,
}

/// `[[figures.heatmap]]`: a metric over two varied parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Heatmap {
    /// Varied key along x.
    pub x: String,
    /// Varied key along y.
    pub y: String,
    /// A metric of the table, or `passed`: the fraction of points passing every criterion.
    pub metric: String,
    /// Only this base's points (default: every base the two keys apply to).
    #[serde(default)]
    pub base: Option<String>,
}

/// `[figures]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figures {
    /// Heat maps, one SVG each.
    #[serde(default)]
    pub heatmap: Vec<Heatmap>,
}

/// Reads a study file; TOML errors name the line, unknown keys and wrong types the dotted key.
pub fn read(path: &Path) -> Result<(Spec, String), StudyError> {
    let origin = path.display().to_string();
    let text =
        plant::files::read_text(path).map_err(|e| StudyError::Io { path: origin.clone(), message: e.to_string() })?;
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let mut message = e.message().to_string();
        if let Some(span) = e.span() {
            let line = text[..span.start].matches('\n').count() + 1;
            message = format!("{message} at line {line}");
        }
        StudyError::Spec { path: origin.clone(), key: "(syntax)".into(), message }
    })?;
    let spec: Spec = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let key = e.path().to_string();
        let message = e.into_inner().to_string().lines().next().unwrap_or_default().to_string();
        StudyError::Spec { path: origin.clone(), key, message }
    })?;
    Ok((spec, text))
}

impl Spec {
    /// The base with this label.
    pub fn base_index(&self, label: &str) -> Option<usize> {
        self.bases.iter().position(|b| b.label == label)
    }

    /// Whether vary entry `v` applies to base `b`.
    pub fn applies(&self, v: usize, b: usize) -> bool {
        self.vary[v].bases.as_ref().is_none_or(|labels| labels.iter().any(|l| *l == self.bases[b].label))
    }

    /// Whether vary entry `v` is drawn by the Latin-hypercube sample or the optimiser.
    pub fn sampled(&self, v: usize) -> bool {
        (self.sample.is_some() || self.optimise.is_some())
            && self.vary[v].range.is_some()
            && self.vary[v].count.is_none()
    }

    /// The entries the optimiser searches, in file order (none without `[optimise]`).
    pub fn optimised(&self) -> Vec<usize> {
        if self.optimise.is_none() {
            return Vec::new();
        }
        (0..self.vary.len()).filter(|&v| self.sampled(v)).collect()
    }
}
