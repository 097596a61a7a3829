//! A study's results: one row per point (its values, every summary metric, each criterion), the
//! designs (a base with its design values, over the conditions) ranked by the objectives, and
//! the Pareto front of two of them. Built from the records on disk only, so a resumed, a
//! sharded-and-merged and a single run give the same bytes.

use std::fmt::Write as _;

use serde::Serialize;

use super::judge::{criterion_columns, flatten, judge, metric_keys};
use super::outcome::{Cell, Outcome, Status};
use super::points::{expand, literal, Point};
use super::spec::{Aggregate, Goal, Spec};
use super::StudyError;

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
    /// Base and the design values alone, numbers in exponent form: `soft mount 9e4/8.5e2`.
    pub fn short_label(&self) -> String {
        if self.parameters.is_empty() {
            return self.base.clone();
        }
        let value = |p: &String| {
            let v = p.split_once('=').map_or(p.as_str(), |(_, v)| v);
            v.parse::<f64>().map_or(v.to_string(), |x| format!("{x:e}"))
        };
        format!("{} {}", self.base, self.parameters.iter().map(value).collect::<Vec<_>>().join("/"))
    }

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
    pub fn build(spec: &Spec, records: &[Outcome]) -> Result<Self, StudyError> {
        let points = expand(spec)?;
        let mut by_point: Vec<Option<&Outcome>> = vec![None; points.len()];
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
            // A complete run passes when every criterion is met (with none, every complete run).
            let passed = record.status == Status::Complete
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::judge::check;
    use plant::metrics::MetricWindows;
    use std::path::PathBuf;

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
    fn record(index: usize, force: f64, deflection: f64) -> Outcome {
        let mut m = plant::metrics::compute(&[], &MetricWindows::of(&plant::scenario::Scenario::default()));
        m.contact.peak_force_n = force;
        m.deflection.shaft_steady_max_m.value = deflection;
        Outcome {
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
