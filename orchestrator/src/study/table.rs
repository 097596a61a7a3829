//! A study's results: one row per point (its values, every summary metric, each criterion), the
//! designs (a base with its design values, over the conditions) ranked by the objectives, and
//! the Pareto front of two of them. Built from the records on disk only, so a resumed, a
//! sharded-and-merged and a single run give the same bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plant::metrics::{MetricWindows, RunMetrics};
use serde::{Deserialize, Serialize};

use super::execute::{Shard, Timing};
use super::points::{expand, literal, Point};
use super::spec::{Aggregate, Goal, Kind, Spec};
use super::StudyError;
use crate::criteria::PAPER;

/// How a point ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Every period ran.
    Complete,
    /// The run stopped with an error.
    Failed,
}

/// A finished point as recorded beside its run (`outcome.json`) and gathered into `study.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The point's index in the study.
    pub index: usize,
    /// Complete or failed.
    pub status: Status,
    /// Why it failed.
    pub error: Option<String>,
    /// Its run's wall time [s] (not in the table: it differs between runs).
    pub wall_s: f64,
    /// The ring's travel per axis [m] (the paper's travel criterion).
    pub travel: f64,
    /// Its run directory.
    pub dir: PathBuf,
    /// The run's metrics (none for a failed run: a partial run is not comparable).
    pub metrics: Option<RunMetrics>,
}

/// One cell of the table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Not applicable, or unknown.
    Empty,
    /// A number.
    Number(f64),
    /// A flag.
    Bool(bool),
    /// Text.
    Text(String),
}

impl Cell {
    /// The number, if it is one.
    pub fn number(&self) -> Option<f64> {
        match self {
            Cell::Number(x) => Some(*x),
            _ => None,
        }
    }

    fn csv(&self) -> String {
        match self {
            Cell::Empty => String::new(),
            Cell::Number(x) => x.to_string(),
            Cell::Bool(b) => b.to_string(),
            Cell::Text(t) if t.contains([',', '"', '\n']) => format!("\"{}\"", t.replace('"', "\"\"")),
            Cell::Text(t) => t.clone(),
        }
    }
}

/// The metrics of a run as (dotted key, cell), in the summary's order.
fn flatten(metrics: &RunMetrics) -> Vec<(String, Cell)> {
    fn walk(prefix: &str, value: &serde_json::Value, out: &mut Vec<(String, Cell)>) {
        let key = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
        match value {
            serde_json::Value::Object(map) => map.iter().for_each(|(k, v)| walk(&key(k), v, out)),
            serde_json::Value::Null => out.push((prefix.into(), Cell::Empty)),
            serde_json::Value::Bool(b) => out.push((prefix.into(), Cell::Bool(*b))),
            serde_json::Value::Number(n) => out.push((prefix.into(), n.as_f64().map_or(Cell::Empty, Cell::Number))),
            serde_json::Value::String(s) => out.push((prefix.into(), Cell::Text(s.clone()))),
            serde_json::Value::Array(items) => {
                let parts: Vec<String> =
                    items.iter().map(|i| i.as_str().map_or(i.to_string(), str::to_string)).collect();
                out.push((prefix.into(), Cell::Text(parts.join(" "))));
            }
        }
    }
    let mut out = Vec::new();
    walk("", &serde_json::to_value(metrics).expect("metrics serialise"), &mut out);
    out
}

/// The summary metrics' keys, from the metrics of an empty run.
fn metric_keys() -> Vec<String> {
    let w = MetricWindows::of(&plant::scenario::Scenario::default());
    flatten(&plant::metrics::compute(&[], &w)).into_iter().map(|(k, _)| k).collect()
}

/// The figures of a paper criterion, after its pass flag.
const PAPER_FIGURES: [&str; 9] = [
    "force_reduction",
    "deflection_reduction",
    "combined_reduction",
    "margin",
    "synchronous_forward",
    "permanent_contact",
    "within_travel",
    "force_met",
    "deflection_met",
];

/// The table's criterion columns: each criterion's pass flag, then its figures.
fn criterion_columns(spec: &Spec) -> Vec<String> {
    let mut out = Vec::new();
    for c in &spec.criteria {
        out.push(c.name.clone());
        match c.kind {
            Kind::Bound => {}
            Kind::Reduction => out.push(format!("{}.reduction", c.name)),
            Kind::Paper => out.extend(PAPER_FIGURES.iter().map(|f| format!("{}.{f}", c.name))),
        }
    }
    out
}

fn invalid(key: String, value: impl std::fmt::Display, rule: &str) -> StudyError {
    StudyError::Invalid { key, value: value.to_string(), rule: rule.into() }
}

/// Checks criteria, objectives and figures against the metrics and the bases: each name a known
/// metric, each baseline matched at the same conditions.
pub fn check(spec: &Spec) -> Result<(), StudyError> {
    let metrics = metric_keys();
    let roots: Vec<&str> = metrics.iter().filter_map(|k| k.split('.').next()).collect();
    let columns = criterion_columns(spec);
    let known = |m: &str| metrics.iter().any(|k| k == m) || columns.iter().any(|k| k == m);
    for (i, c) in spec.criteria.iter().enumerate() {
        let key = |f: &str| format!("criterion[{i}].{f}");
        if c.name.is_empty()
            || roots.contains(&c.name.as_str())
            || ["point", "base", "status", "error", "passed", "design"].contains(&c.name.as_str())
        {
            return Err(invalid(
                key("name"),
                format!("{:?}", c.name),
                "must be non-empty and not a metric's or a column's name",
            ));
        }
        if spec.criteria[..i].iter().any(|o| o.name == c.name) {
            return Err(invalid(key("name"), format!("{:?}", c.name), "criterion names are unique"));
        }
        let needs_metric = c.kind != Kind::Paper;
        match (&c.metric, needs_metric) {
            (Some(m), true) if !metrics.contains(m) => {
                return Err(invalid(
                    key("metric"),
                    format!("{m:?}"),
                    "names no summary metric (docs/studies.md lists them)",
                ));
            }
            (None, true) => return Err(invalid(key("metric"), "(none)", "a bound or reduction names its metric")),
            (Some(m), false) => {
                return Err(invalid(key("metric"), format!("{m:?}"), "the paper's criterion has its own metrics"))
            }
            _ => {}
        }
        if c.kind == Kind::Bound {
            if c.min.is_none() && c.max.is_none() {
                return Err(invalid(key("max"), "(none)", "a bound gives `min`, `max` or both"));
            }
            if c.against.is_some() || c.at_least.is_some() {
                return Err(invalid(
                    key("against"),
                    format!("{:?}", c.against),
                    "a bound has no baseline (`against`, `at_least`)",
                ));
            }
            continue;
        }
        if c.min.is_some() || c.max.is_some() {
            return Err(invalid(key("max"), format!("{:?}", c.max.or(c.min)), "`min` and `max` belong to a bound"));
        }
        match (c.kind, c.at_least) {
            (Kind::Reduction, None) => return Err(invalid(key("at_least"), "(none)", "a reduction gives `at_least`")),
            (Kind::Reduction, Some(x)) if !x.is_finite() => return Err(invalid(key("at_least"), x, "must be finite")),
            (Kind::Paper, Some(x)) => {
                return Err(invalid(key("at_least"), x, "the paper's thresholds are fixed (criteria::PAPER)"))
            }
            _ => {}
        }
        let against = c.against.as_deref().unwrap_or_default();
        let Some(b0) = spec.base_index(against) else {
            return Err(invalid(key("against"), format!("{against:?}"), "names no [[base]] label"));
        };
        let baseline_keys: Vec<&str> =
            (0..spec.vary.len()).filter(|&v| spec.applies(v, b0)).map(|v| spec.vary[v].key.as_str()).collect();
        for b in (0..spec.bases.len()).filter(|&b| b != b0) {
            let conditions: Vec<&str> = (0..spec.vary.len())
                .filter(|&v| spec.applies(v, b) && spec.vary[v].condition)
                .map(|v| spec.vary[v].key.as_str())
                .collect();
            if conditions != baseline_keys {
                return Err(invalid(
                    key("against"),
                    format!("{against:?}"),
                    &format!(
                        "a baseline varies exactly the conditions of the bases it judges: `{against}` varies {baseline_keys:?}, \
                         base `{}` has the conditions {conditions:?}",
                        spec.bases[b].label
                    ),
                ));
            }
        }
    }
    for (i, o) in spec.objectives.iter().enumerate() {
        if !known(&o.metric) {
            return Err(invalid(
                format!("objective[{i}].metric"),
                format!("{:?}", o.metric),
                "names no metric or criterion figure",
            ));
        }
    }
    for (i, h) in spec.figures.heatmap.iter().enumerate() {
        for (field, k) in [("x", &h.x), ("y", &h.y)] {
            if !spec.vary.iter().any(|v| v.key == *k) {
                return Err(invalid(format!("figures.heatmap[{i}].{field}"), format!("{k:?}"), "must be a varied key"));
            }
        }
        if h.metric != "passed" && !known(&h.metric) {
            return Err(invalid(
                format!("figures.heatmap[{i}].metric"),
                format!("{:?}", h.metric),
                "names no metric, criterion figure or `passed`",
            ));
        }
        if let Some(b) = &h.base {
            if spec.base_index(b).is_none() {
                return Err(invalid(format!("figures.heatmap[{i}].base"), format!("{b:?}"), "names no [[base]] label"));
            }
        }
    }
    Ok(())
}

/// A design: a base with one value for each design parameter, over its conditions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// Its base's label.
    pub base: String,
    /// `key=value` of each design parameter.
    pub parameters: Vec<String>,
    /// Its points, one per condition.
    pub points: Vec<usize>,
    /// Points passing every criterion.
    pub passed: usize,
    /// Points that failed to run.
    pub failed: usize,
    /// Each objective over the conditions (none if a point lacks it).
    pub objectives: Vec<Option<f64>>,
}

impl Design {
    /// Base and parameters in one line.
    pub fn label(&self) -> String {
        if self.parameters.is_empty() {
            self.base.clone()
        } else {
            format!("{} [{}]", self.base, self.parameters.join(", "))
        }
    }
}

/// The table of a study.
#[derive(Debug, Clone)]
pub struct Table {
    /// The study file.
    pub spec: Spec,
    /// Every point of the study.
    pub points: Vec<Point>,
    /// Column names.
    pub header: Vec<String>,
    /// One row per recorded point, in point order.
    pub rows: Vec<Vec<Cell>>,
    /// The point of each row.
    pub row_points: Vec<usize>,
    /// The designs, in order of first appearance.
    pub designs: Vec<Design>,
    /// Each point's metrics and criterion figures (none if not recorded).
    values: Vec<Option<Vec<(String, Cell)>>>,
    /// Each point passes every criterion.
    passed: Vec<bool>,
}

/// The oriented value of objective `o` (smaller is better), for ranking.
fn oriented(spec: &Spec, o: usize, value: f64) -> f64 {
    match spec.objectives[o].goal {
        Goal::Min => value,
        Goal::Max => -value,
    }
}

impl Table {
    /// The table of the recorded points of a study (records in any order; each once).
    pub fn build(spec: &Spec, records: &[Record]) -> Result<Self, StudyError> {
        let points = expand(spec)?;
        let mut by_point: Vec<Option<&Record>> = vec![None; points.len()];
        for r in records {
            match by_point.get_mut(r.index) {
                Some(slot @ None) => *slot = Some(r),
                Some(Some(_)) => return Err(StudyError::Merge(format!("point {} is recorded twice", r.index))),
                None => return Err(StudyError::Merge(format!("point {} is not a point of this study", r.index))),
            }
        }
        let metrics = metric_keys();
        let criteria = criterion_columns(spec);
        let mut header: Vec<String> = ["point", "base"].map(String::from).to_vec();
        header.extend(spec.vary.iter().map(|v| v.key.clone()));
        header.extend(["status", "error"].map(String::from));
        header.extend(metrics.iter().cloned());
        header.extend(criteria.iter().cloned());
        header.extend(["passed", "design"].map(String::from));
        let designs_of = design_index(spec, &points);
        let metric_cells = |p: usize| -> Vec<(String, Cell)> {
            by_point[p].and_then(|r| r.metrics.as_ref()).map(flatten).unwrap_or_default()
        };
        let mut rows = Vec::new();
        let mut row_points = Vec::new();
        let mut values: Vec<Option<Vec<(String, Cell)>>> = vec![None; points.len()];
        let mut passes = vec![false; points.len()];
        for (p, point) in points.iter().enumerate() {
            let Some(record) = by_point[p] else { continue };
            let own = metric_cells(p);
            let crit = judge(spec, &points, &by_point, point, record);
            let applicable = !spec.criteria.is_empty() || record.status == Status::Complete;
            let passed = applicable
                && record.status == Status::Complete
                && spec
                    .criteria
                    .iter()
                    .all(|c| crit.iter().find(|(k, _)| *k == c.name).is_some_and(|(_, v)| *v == Cell::Bool(true)));
            let mut row = vec![Cell::Number(p as f64), Cell::Text(spec.bases[point.base].label.clone())];
            row.extend((0..spec.vary.len()).map(|v| {
                point.values.iter().find(|(e, _)| *e == v).map_or(Cell::Empty, |(_, x)| match x {
                    toml::Value::Float(f) => Cell::Number(*f),
                    toml::Value::Integer(i) => Cell::Number(*i as f64),
                    toml::Value::Boolean(b) => Cell::Bool(*b),
                    toml::Value::String(s) => Cell::Text(s.clone()),
                    other => Cell::Text(literal(other)),
                })
            }));
            row.push(Cell::Text(match record.status {
                Status::Complete => "complete".into(),
                Status::Failed => "failed".into(),
            }));
            row.push(record.error.clone().map_or(Cell::Empty, Cell::Text));
            row.extend(
                metrics.iter().map(|k| own.iter().find(|(m, _)| m == k).map_or(Cell::Empty, |(_, c)| c.clone())),
            );
            row.extend(
                criteria.iter().map(|k| crit.iter().find(|(m, _)| m == k).map_or(Cell::Empty, |(_, c)| c.clone())),
            );
            row.push(Cell::Bool(passed));
            row.push(Cell::Number(designs_of[p] as f64));
            passes[p] = passed;
            values[p] = Some(own.into_iter().chain(crit).collect());
            rows.push(row);
            row_points.push(p);
        }
        let mut designs: Vec<Design> = Vec::new();
        for (p, point) in points.iter().enumerate() {
            let d = designs_of[p];
            if d == designs.len() {
                let parameters = point
                    .values
                    .iter()
                    .filter(|(v, _)| !spec.vary[*v].condition)
                    .map(|(v, x)| format!("{}={}", spec.vary[*v].key, literal(x)))
                    .collect();
                designs.push(Design {
                    base: spec.bases[point.base].label.clone(),
                    parameters,
                    points: Vec::new(),
                    passed: 0,
                    failed: 0,
                    objectives: Vec::new(),
                });
            }
            designs[d].points.push(p);
        }
        let mut table = Self { spec: spec.clone(), points, header, rows, row_points, designs, values, passed: passes };
        for d in 0..table.designs.len() {
            let design = &table.designs[d];
            let passed = design.points.iter().filter(|&&p| table.passed[p]).count();
            let failed =
                design.points.iter().filter(|&&p| by_point[p].is_some_and(|r| r.status == Status::Failed)).count();
            let objectives =
                spec.objectives.iter().map(|o| table.aggregate(d, &o.metric, o.over_conditions, o.goal)).collect();
            let design = &mut table.designs[d];
            (design.passed, design.failed, design.objectives) = (passed, failed, objectives);
        }
        Ok(table)
    }

    /// The table as CSV.
    pub fn csv(&self) -> String {
        let mut out = self.header.join(",");
        out.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(Cell::csv).collect();
            let _ = writeln!(out, "{}", cells.join(","));
        }
        out
    }

    /// The cell of column `name` in the row of point `p`.
    pub fn cell(&self, p: usize, name: &str) -> Option<&Cell> {
        let row = self.row_points.iter().position(|&q| q == p)?;
        let column = self.header.iter().position(|h| h == name)?;
        self.rows[row].get(column)
    }

    /// Design indices best first: most points passed, then each objective in order, then the
    /// file's order.
    pub fn ranking(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.designs.len()).collect();
        let key =
            |d: usize, o: usize| self.designs[d].objectives[o].map_or(f64::INFINITY, |x| oriented(&self.spec, o, x));
        order.sort_by(|&a, &b| {
            let (x, y) = (&self.designs[a], &self.designs[b]);
            y.passed.cmp(&x.passed).then_with(|| {
                (0..self.spec.objectives.len())
                    .map(|o| key(a, o).total_cmp(&key(b, o)))
                    .find(|c| c.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        });
        order
    }

    /// A metric of design `d` over its conditions: the mean, or the worst by `goal`; none if a
    /// point lacks it.
    pub fn aggregate(&self, d: usize, metric: &str, over: Aggregate, goal: Goal) -> Option<f64> {
        let values: Option<Vec<f64>> = self.designs[d]
            .points
            .iter()
            .map(|&p| self.values[p].as_ref()?.iter().find(|(k, _)| k == metric)?.1.number())
            .collect();
        let values = values.filter(|v| !v.is_empty())?;
        let sign = if goal == Goal::Min { 1.0 } else { -1.0 };
        Some(match over {
            Aggregate::Mean => values.iter().sum::<f64>() / values.len() as f64,
            Aggregate::Worst => {
                values.iter().copied().max_by(|a, b| (sign * a).total_cmp(&(sign * b))).expect("not empty")
            }
        })
    }

    /// The goal and aggregate of a metric: its objective's, else minimised over the mean.
    pub fn sense(&self, metric: &str) -> (Goal, Aggregate) {
        self.spec
            .objectives
            .iter()
            .find(|o| o.metric == metric)
            .map_or((Goal::Min, Aggregate::Mean), |o| (o.goal, o.over_conditions))
    }

    /// Whether point `p` passes every criterion.
    pub fn point_passed(&self, p: usize) -> bool {
        self.passed[p]
    }

    /// A number of point `p` (a metric or a criterion figure).
    pub fn value(&self, p: usize, metric: &str) -> Option<f64> {
        self.values[p].as_ref()?.iter().find(|(k, _)| k == metric)?.1.number()
    }

    /// The designs no other design beats on both metrics `a` and `b` (each by its goal and
    /// aggregate, `sense`), ordered by `a`: the Pareto front.
    pub fn pareto(&self, a: &str, b: &str) -> Vec<usize> {
        let value = |d: usize, m: &str| {
            let (goal, over) = self.sense(m);
            self.aggregate(d, m, over, goal).map(|x| if goal == Goal::Min { x } else { -x })
        };
        let known: Vec<(usize, f64, f64)> =
            (0..self.designs.len()).filter_map(|d| Some((d, value(d, a)?, value(d, b)?))).collect();
        let mut front: Vec<(usize, f64, f64)> = known
            .iter()
            .copied()
            .filter(|&(d, x, y)| !known.iter().any(|&(e, u, v)| e != d && u <= x && v <= y && (u < x || v < y)))
            .collect();
        front.sort_by(|p, q| p.1.total_cmp(&q.1).then(p.0.cmp(&q.0)));
        front.into_iter().map(|(d, _, _)| d).collect()
    }
}

/// The design of each point: points with the same base and design values share one, numbered
/// in order of first appearance.
fn design_index(spec: &Spec, points: &[Point]) -> Vec<usize> {
    let mut keys: Vec<(usize, Vec<String>)> = Vec::new();
    points
        .iter()
        .map(|p| {
            let key = (
                p.base,
                p.values
                    .iter()
                    .filter(|(v, _)| !spec.vary[*v].condition)
                    .map(|(v, x)| format!("{v}={}", literal(x)))
                    .collect(),
            );
            keys.iter().position(|k| *k == key).unwrap_or_else(|| {
                keys.push(key);
                keys.len() - 1
            })
        })
        .collect()
}

/// The number of a metric in a record.
fn metric(record: &Record, key: &str) -> Option<f64> {
    record.metrics.as_ref().and_then(|m| flatten(m).into_iter().find(|(k, _)| k == key)).and_then(|(_, c)| c.number())
}

/// The criterion cells of one point: pass flags and figures; empty where a criterion does not
/// apply (the baseline itself) or a run is missing.
fn judge(
    spec: &Spec,
    points: &[Point],
    records: &[Option<&Record>],
    point: &Point,
    record: &Record,
) -> Vec<(String, Cell)> {
    let mut out = Vec::new();
    for c in &spec.criteria {
        let baseline = c.against.as_deref().and_then(|a| spec.base_index(a)).and_then(|b0| {
            if b0 == point.base {
                return None;
            }
            points
                .iter()
                .find(|q| {
                    q.base == b0
                        && q.values.iter().all(|(v, x)| {
                            point
                                .values
                                .iter()
                                .any(|(w, y)| spec.vary[*w].key == spec.vary[*v].key && literal(x) == literal(y))
                        })
                })
                .and_then(|q| records[q.index])
        });
        let own = record.metrics.as_ref();
        match c.kind {
            Kind::Bound => {
                let value = metric(record, c.metric.as_deref().unwrap_or_default());
                let pass = value.map(|x| c.min.is_none_or(|m| x >= m) && c.max.is_none_or(|m| x <= m));
                out.push((c.name.clone(), pass.map_or(Cell::Empty, Cell::Bool)));
            }
            Kind::Reduction => {
                let key = c.metric.as_deref().unwrap_or_default();
                let r = baseline.and_then(|b| Some(1.0 - metric(record, key)? / metric(b, key)?));
                let pass = r.map(|r| r >= c.at_least.unwrap_or(0.0));
                out.push((c.name.clone(), pass.map_or(Cell::Empty, Cell::Bool)));
                out.push((format!("{}.reduction", c.name), r.map_or(Cell::Empty, Cell::Number)));
            }
            Kind::Paper => {
                let verdict = match (baseline.and_then(|b| b.metrics.as_ref()), own) {
                    (Some(b), Some(m)) => Some(PAPER.judge(b, m, record.travel)),
                    _ => None,
                };
                out.push((c.name.clone(), verdict.map_or(Cell::Empty, |v| Cell::Bool(v.success))));
                let figures: [Option<Cell>; 9] = match verdict {
                    None => Default::default(),
                    Some(v) => [
                        Some(Cell::Number(v.reductions.force)),
                        Some(Cell::Number(v.reductions.deflection)),
                        Some(Cell::Number(v.reductions.combined)),
                        Some(Cell::Number(v.margin)),
                        Some(Cell::Bool(v.synchronous_forward)),
                        Some(Cell::Bool(v.permanent_contact)),
                        Some(Cell::Bool(v.within_travel)),
                        Some(Cell::Bool(v.force_met)),
                        Some(Cell::Bool(v.deflection_met)),
                    ],
                };
                for (f, cell) in PAPER_FIGURES.iter().zip(figures) {
                    out.push((format!("{}.{f}", c.name), cell.unwrap_or(Cell::Empty)));
                }
            }
        }
    }
    out
}

/// `study.json`: the study's identity and text, its shard, timing and every record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResults {
    /// The study's name.
    pub name: String,
    /// CRC-32 of the study file and its base scenarios.
    pub fingerprint: String,
    /// The study file's text.
    pub spec_text: String,
    /// Points in the whole study.
    pub points: usize,
    /// The slice this run covered (none: all of it).
    pub shard: Option<Shard>,
    /// Wall times of this run (none for a merge).
    pub timing: Option<Timing>,
    /// The recorded points, in point order.
    pub records: Vec<Record>,
}

impl StudyResults {
    /// Reads `DIR/study.json`.
    pub fn read(dir: &Path) -> Result<Self, StudyError> {
        let path = dir.join("study.json");
        let io = |message: String| StudyError::Io { path: path.display().to_string(), message };
        let text = std::fs::read_to_string(&path).map_err(|e| io(e.to_string()))?;
        serde_json::from_str(&text).map_err(|e| io(format!("not a rubsim study.json: {e}")))
    }

    /// The study file of these results.
    pub fn spec(&self) -> Result<Spec, StudyError> {
        toml::from_str(&self.spec_text).map_err(|e| StudyError::Spec {
            path: "study.json".into(),
            key: "spec_text".into(),
            message: e.message().to_string(),
        })
    }
}

/// Joins the shards' results into the study's: refuses shards of different studies, of different
/// shard counts, a shard twice or one missing. Record directories become relative to `out`'s
/// parent-free form: they keep the shard directory they were run in.
pub fn merge(dirs: &[PathBuf]) -> Result<StudyResults, StudyError> {
    let mut parts = Vec::new();
    for dir in dirs {
        let mut r = StudyResults::read(dir)?;
        for record in &mut r.records {
            record.dir = dir.join(&record.dir);
        }
        parts.push((dir, r));
    }
    let Some((first_dir, first)) = parts.first() else {
        return Err(StudyError::Merge("give the shards' directories".into()));
    };
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen = vec![None; count];
    for (dir, r) in &parts {
        if r.fingerprint != first.fingerprint {
            return Err(StudyError::Merge(format!(
                "{} is of another study (fingerprint {}, `{}`) than {} ({}, `{}`)",
                dir.display(),
                r.fingerprint,
                r.name,
                first_dir.display(),
                first.fingerprint,
                first.name
            )));
        }
        let shard = r.shard.unwrap_or(Shard { index: 0, count: 1 });
        if shard.count != count {
            return Err(StudyError::Merge(format!(
                "{} is shard {shard} of a split into {}, not {count}",
                dir.display(),
                shard.count
            )));
        }
        if let Some(other) = seen[shard.index].replace(dir) {
            return Err(StudyError::Merge(format!("{} and {} are both shard {shard}", other.display(), dir.display())));
        }
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(StudyError::Merge(format!("shard {missing}/{count} is missing")));
    }
    let mut records: Vec<Record> = parts.iter().flat_map(|(_, r)| r.records.iter().cloned()).collect();
    records.sort_by_key(|r| r.index);
    Ok(StudyResults {
        name: first.name.clone(),
        fingerprint: first.fingerprint.clone(),
        spec_text: first.spec_text.clone(),
        points: first.points,
        shard: None,
        timing: None,
        records,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"
[study]
name = "t"
[[base]]
label = "ref"
scenario = "a.toml"
[[base]]
label = "ctl"
scenario = "a.toml"
[[vary]]
key = "unbalance.force"
values = [10.0, 20.0]
condition = true
[[vary]]
key = "controller.f_perm"
values = [1.0, 2.0, 3.0]
bases = ["ctl"]
[[criterion]]
name = "force"
kind = "reduction"
metric = "contact.peak_force_n"
against = "ref"
at_least = 0.5
[[objective]]
metric = "contact.peak_force_n"
goal = "min"
[[objective]]
metric = "deflection.shaft_steady_max_m.value"
goal = "min"
"#;

    /// A complete record of point `index` with peak F_k `force` and steady deflection `deflection`.
    fn record(index: usize, force: f64, deflection: f64) -> Record {
        let mut m = plant::metrics::compute(&[], &MetricWindows::of(&plant::scenario::Scenario::default()));
        m.contact.peak_force_n = force;
        m.deflection.shaft_steady_max_m.value = deflection;
        Record {
            index,
            status: Status::Complete,
            error: None,
            wall_s: 0.0,
            travel: 1e-3,
            dir: PathBuf::new(),
            metrics: Some(m),
        }
    }

    /// Points: ref at 10, 20 N (0, 1); ctl (10 N, f 1/2/3) = 2, 3, 4 and (20 N, …) = 5, 6, 7.
    fn table() -> Table {
        let spec: Spec = toml::from_str(SPEC).unwrap();
        check(&spec).unwrap();
        let records = [
            record(0, 100.0, 5.0),
            record(1, 200.0, 5.0),
            record(2, 10.0, 3.0),
            record(3, 20.0, 1.0),
            record(4, 30.0, 4.0),
            record(5, 20.0, 3.0),
            record(6, 40.0, 1.0),
            record(7, 150.0, 4.0),
        ];
        Table::build(&spec, &records).unwrap()
    }

    /// The baseline is the reference run at the same unbalance: its reduction, its pass flag.
    #[test]
    fn a_baseline_is_matched_at_the_same_conditions() {
        let t = table();
        let reduction = |p: usize| t.value(p, "force.reduction");
        assert_eq!(reduction(2), Some(1.0 - 10.0 / 100.0));
        assert_eq!(reduction(5), Some(1.0 - 20.0 / 200.0));
        assert_eq!(reduction(7), Some(1.0 - 150.0 / 200.0));
        assert_eq!(reduction(0), None, "the baseline is not judged against itself");
        assert_eq!(t.cell(7, "force"), Some(&Cell::Bool(false)));
        assert!(!t.point_passed(0) && t.point_passed(2) && !t.point_passed(7));
    }

    /// Designs: ref, ctl f=1, f=2, f=3; f=3 passes once and is dominated by f=1 on both means.
    #[test]
    fn designs_rank_by_passes_then_objectives_and_the_front_is_non_dominated() {
        let t = table();
        assert_eq!(t.designs.len(), 4);
        assert_eq!(t.designs[1].parameters, ["controller.f_perm=1.0"]);
        assert_eq!(t.designs[1].points, [2, 5]);
        assert_eq!(t.designs[1].objectives, [Some(15.0), Some(3.0)]);
        assert_eq!((t.designs[0].passed, t.designs[1].passed, t.designs[2].passed, t.designs[3].passed), (0, 2, 2, 1));
        // f=1 and f=2 pass both; f=1 has the lower mean force.
        assert_eq!(t.ranking(), [1, 2, 3, 0]);
        assert_eq!(t.pareto("contact.peak_force_n", "deflection.shaft_steady_max_m.value"), [1, 2]);
        assert_eq!(t.aggregate(3, "contact.peak_force_n", Aggregate::Worst, Goal::Min), Some(150.0));
        let csv = t.csv();
        assert_eq!(csv.lines().count(), 1 + 8);
        assert!(csv.lines().next().unwrap().starts_with("point,base,unbalance.force,controller.f_perm,status,error,"));
    }

    #[test]
    fn a_record_twice_or_out_of_the_study_is_refused() {
        let spec: Spec = toml::from_str(SPEC).unwrap();
        assert!(Table::build(&spec, &[record(1, 1.0, 1.0), record(1, 1.0, 1.0)]).is_err());
        assert!(Table::build(&spec, &[record(8, 1.0, 1.0)]).is_err());
    }
}
