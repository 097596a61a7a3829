//! What a row of a study's table holds besides the point: every summary metric under its dotted
//! key, and each criterion's pass flag and figures, judged against the baseline at the same
//! conditions; and the check, on load, that criteria, objectives and figures name real columns.

use plant::metrics::{MetricWindows, RunMetrics};

use super::outcome::{Cell, Outcome};
use super::points::{literal, Point};
use super::spec::{Kind, Spec};
use super::StudyError;
use crate::criteria::PAPER;

/// The metrics of a run as (dotted key, cell), in the summary's order.
pub(super) fn flatten(metrics: &RunMetrics) -> Vec<(String, Cell)> {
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
pub(super) fn metric_keys() -> Vec<String> {
    let w = MetricWindows::of(&plant::scenario::Scenario::default());
    flatten(&plant::metrics::compute(&[], &w)).into_iter().map(|(k, _)| k).collect()
}

/// The figures of a paper criterion, after its pass flag.
const PAPER_FIGURES: [&str; 10] = [
    "force_reduction",
    "sustained_force_reduction",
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
pub(super) fn criterion_columns(spec: &Spec) -> Vec<String> {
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

/// Checks criteria, objectives and figures against the metrics and the bases: each name a known
/// metric, each baseline matched at the same conditions.
pub fn check(spec: &Spec) -> Result<(), StudyError> {
    let metrics = metric_keys();
    let columns = criterion_columns(spec);
    let known = |m: &str| metrics.iter().any(|k| k == m) || columns.iter().any(|k| k == m);
    check_criteria(spec, &metrics)?;
    check_objectives_and_figures(spec, &known)
}

/// Each criterion's name, kind, metric, bounds and baseline.
fn check_criteria(spec: &Spec, metrics: &[String]) -> Result<(), StudyError> {
    let roots: Vec<&str> = metrics.iter().filter_map(|k| k.split('.').next()).collect();
    for (i, c) in spec.criteria.iter().enumerate() {
        let key = |f: &str| format!("criterion[{i}].{f}");
        if c.name.is_empty()
            || roots.contains(&c.name.as_str())
            || ["point", "base", "status", "error", "passed", "design"].contains(&c.name.as_str())
        {
            return Err(StudyError::invalid(
                key("name"),
                format!("{:?}", c.name),
                "must be non-empty and not a metric's or a column's name",
            ));
        }
        if spec.criteria[..i].iter().any(|o| o.name == c.name) {
            return Err(StudyError::invalid(key("name"), format!("{:?}", c.name), "criterion names are unique"));
        }
        if let Some(list) = &c.metrics {
            let bad = list.iter().find(|m| !metrics.contains(m));
            if c.kind != Kind::Reduction || c.metric.is_some() || list.is_empty() || bad.is_some() {
                return Err(StudyError::invalid(
                    key("metrics"),
                    format!("{list:?}"),
                    "a reduction's summary metrics, instead of its `metric`, at least one, each a metric docs/studies.md lists",
                ));
            }
        }
        let needs_metric = c.kind != Kind::Paper && c.metrics.is_none();
        match (&c.metric, needs_metric) {
            (Some(m), true) if !metrics.contains(m) => {
                return Err(StudyError::invalid(
                    key("metric"),
                    format!("{m:?}"),
                    "names no summary metric (docs/studies.md lists them)",
                ));
            }
            (None, true) => {
                return Err(StudyError::invalid(key("metric"), "(none)", "a bound or reduction names its metric"))
            }
            (Some(m), false) => {
                return Err(StudyError::invalid(
                    key("metric"),
                    format!("{m:?}"),
                    "the paper's criterion has its own metrics",
                ))
            }
            _ => {}
        }
        if c.kind == Kind::Bound {
            if c.min.is_none() && c.max.is_none() {
                return Err(StudyError::invalid(key("max"), "(none)", "a bound gives `min`, `max` or both"));
            }
            if c.against.is_some() || c.at_least.is_some() {
                return Err(StudyError::invalid(
                    key("against"),
                    format!("{:?}", c.against),
                    "a bound has no baseline (`against`, `at_least`)",
                ));
            }
            continue;
        }
        if c.min.is_some() || c.max.is_some() {
            return Err(StudyError::invalid(
                key("max"),
                format!("{:?}", c.max.or(c.min)),
                "`min` and `max` belong to a bound",
            ));
        }
        match (c.kind, c.at_least) {
            (Kind::Reduction, None) => {
                return Err(StudyError::invalid(key("at_least"), "(none)", "a reduction gives `at_least`"))
            }
            (Kind::Reduction, Some(x)) if !x.is_finite() => {
                return Err(StudyError::invalid(key("at_least"), x, "must be finite"))
            }
            (Kind::Paper, Some(x)) => {
                return Err(StudyError::invalid(
                    key("at_least"),
                    x,
                    "the paper's thresholds are fixed (criteria::PAPER)",
                ))
            }
            _ => {}
        }
        let against = c.against.as_deref().unwrap_or_default();
        let Some(b0) = spec.base_index(against) else {
            return Err(StudyError::invalid(key("against"), format!("{against:?}"), "names no [[base]] label"));
        };
        let baseline_keys: Vec<&str> =
            (0..spec.vary.len()).filter(|&v| spec.applies(v, b0)).map(|v| spec.vary[v].key.as_str()).collect();
        for b in (0..spec.bases.len()).filter(|&b| b != b0) {
            let conditions: Vec<&str> = (0..spec.vary.len())
                .filter(|&v| spec.applies(v, b) && spec.vary[v].condition)
                .map(|v| spec.vary[v].key.as_str())
                .collect();
            if conditions != baseline_keys {
                return Err(StudyError::invalid(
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
    Ok(())
}

/// Each objective's metric, each heat map's keys, metric and base.
fn check_objectives_and_figures(spec: &Spec, known: &dyn Fn(&str) -> bool) -> Result<(), StudyError> {
    for (i, o) in spec.objectives.iter().enumerate() {
        if !known(&o.metric) {
            return Err(StudyError::invalid(
                format!("objective[{i}].metric"),
                format!("{:?}", o.metric),
                "names no metric or criterion figure",
            ));
        }
    }
    for (i, h) in spec.figures.heatmap.iter().enumerate() {
        for (field, k) in [("x", &h.x), ("y", &h.y)] {
            if !spec.vary.iter().any(|v| v.key == *k) {
                return Err(StudyError::invalid(
                    format!("figures.heatmap[{i}].{field}"),
                    format!("{k:?}"),
                    "must be a varied key",
                ));
            }
        }
        if h.metric != "passed" && !known(&h.metric) {
            return Err(StudyError::invalid(
                format!("figures.heatmap[{i}].metric"),
                format!("{:?}", h.metric),
                "names no metric, criterion figure or `passed`",
            ));
        }
        if let Some(b) = &h.base {
            if spec.base_index(b).is_none() {
                return Err(StudyError::invalid(
                    format!("figures.heatmap[{i}].base"),
                    format!("{b:?}"),
                    "names no [[base]] label",
                ));
            }
        }
    }
    Ok(())
}

/// The number of a metric in a record.
fn metric(record: &Outcome, key: &str) -> Option<f64> {
    record.metrics.as_ref().and_then(|m| flatten(m).into_iter().find(|(k, _)| k == key)).and_then(|(_, c)| c.number())
}

/// The criterion cells of one point: pass flags and figures; empty where a criterion does not
/// apply (the baseline itself) or a run is missing.
pub(super) fn judge(
    spec: &Spec,
    points: &[Point],
    records: &[Option<&Outcome>],
    point: &Point,
    record: &Outcome,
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
                let one = c.metric.iter().cloned().collect::<Vec<String>>();
                let keys = c.metrics.as_ref().unwrap_or(&one);
                let reduction = |b: &Outcome, key: &str| Some(1.0 - metric(record, key)? / metric(b, key)?);
                let r = baseline.and_then(|b| {
                    keys.iter().map(|k| reduction(b, k)).try_fold(f64::INFINITY, |low, r| Some(low.min(r?)))
                });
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
                let figures: [Option<Cell>; 10] = match verdict {
                    None => Default::default(),
                    Some(v) => [
                        Some(Cell::Number(v.reductions.force)),
                        Some(Cell::Number(v.reductions.sustained_force)),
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
