//! The robustness map's tables from a finished map study (`robustness.json`): one configuration
//! per design, the searched mounts folded into the strongest of them, each judged at every point
//! by the paper's criteria against the stiff ring at the same conditions, with its reductions
//! against every passive configuration beside.

use std::path::PathBuf;

use plant::metrics::RunMetrics;
use plant::scenario::{Mode, Scenario};
use serde::Serialize;

use super::{paper_criterion, strongest};
use crate::criteria::{Criteria, Reductions, Verdict, PAPER};
use crate::report::whirl_ratio;
use crate::study::{literal, Aggregate, Goal, Outcome, Status, StudyError, Table};

/// A design's record over the whole map, for the search of the strongest mount.
#[derive(Debug, Clone, Serialize)]
pub struct MountScore {
    /// Base and design values.
    pub label: String,
    /// `key=value` of each design parameter.
    pub parameters: Vec<String>,
    /// Points of the map it passes.
    pub passed: usize,
    /// Its mean combined reduction over the map [-] (none if a point failed).
    pub mean_combined_reduction: Option<f64>,
}

/// One operating condition of a point: a varied key and its value.
#[derive(Debug, Clone, Serialize)]
pub struct Condition {
    /// The dotted key.
    pub key: String,
    /// Its value.
    pub value: toml::Value,
}

/// A configuration at one point of the map.
#[derive(Debug, Clone, Serialize)]
pub struct PointReport {
    /// The point's conditions.
    pub conditions: Vec<Condition>,
    /// Run directory.
    pub dir: PathBuf,
    /// Metrics, if the run finished.
    pub metrics: Option<RunMetrics>,
    /// Why the run failed.
    pub error: Option<String>,
    /// The verdict against the stiff ring at these conditions (none for the stiff ring itself).
    pub verdict: Option<Verdict>,
    /// Reductions against every passive configuration at these conditions, in configuration
    /// order (none against itself or a failed run).
    pub reductions: Vec<Option<Reductions>>,
}

/// One configuration over the map.
#[derive(Debug, Clone, Serialize)]
pub struct ConfigurationReport {
    /// Base and design values.
    pub label: String,
    /// Its base in the study.
    pub base: String,
    /// Passive or active.
    pub mode: Mode,
    /// Every point, in the study's order.
    pub points: Vec<PointReport>,
    /// Points that meet every criterion.
    pub passed: usize,
}

/// The passive floor of the deflection criterion at one point of the map (docs/metrics.md
/// "Baselines").
#[derive(Debug, Clone, Serialize)]
pub struct Floor {
    /// The point's conditions.
    pub conditions: Vec<Condition>,
    /// The least steady largest deflection a passive ring can give here: a rigid ring centred
    /// on the bearing axis in synchronous full rub, in the frequency domain [m] (none: the model
    /// failed, with `error`).
    pub passive_floor_m: Option<f64>,
    /// What the paper's deflection criterion asks here: (1 − 0.75) × the stiff ring's steady
    /// largest deflection [m] (none if the stiff ring's run failed).
    pub paper_asks_m: Option<f64>,
    /// Whether a passive design can meet that criterion: the floor is below what it asks.
    pub passive_reachable: Option<bool>,
    /// Why there is no floor.
    pub error: Option<String>,
}

/// `robustness.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MapReport {
    /// The thresholds.
    pub criteria: Criteria,
    /// The varied conditions' keys.
    pub conditions: Vec<String>,
    /// Every searched mount, in the study's order.
    pub mounts: Vec<MountScore>,
    /// The strongest of them, by [`strongest`]: within its travel everywhere, most points
    /// passed, then the study's objectives.
    pub strongest_mount: Option<usize>,
    /// The configurations, the stiff ring first.
    pub configurations: Vec<ConfigurationReport>,
    /// The passive floor of the deflection criterion at each of the stiff ring's points.
    pub floors: Vec<Floor>,
}

/// The conditions of point `p` as (key, literal), for matching points of two designs.
fn conditions(table: &Table, p: usize) -> Vec<(String, String)> {
    let spec = &table.spec;
    table.points[p]
        .values
        .iter()
        .filter(|(v, _)| spec.vary[*v].condition)
        .map(|(v, x)| (spec.vary[*v].key.clone(), literal(x)))
        .collect()
}

impl MapReport {
    /// The report of a map study's `table` and `records` (in point order or not); `modes` is
    /// each base's and `scenarios` each point's; a mount of `least_stiffness` [N/m] or more can
    /// be built ([`super::buildable_stiffness`]), and the strongest of those joins the strongest
    /// mount.
    pub fn build(
        table: &Table,
        records: &[Outcome],
        modes: &[Mode],
        scenarios: &[Scenario],
        least_stiffness: f64,
    ) -> Result<Self, StudyError> {
        let spec = &table.spec;
        let (paper, stiff) = paper_criterion(spec)?;
        let mut by_point: Vec<Option<&Outcome>> = vec![None; table.points.len()];
        for r in records {
            by_point[r.index] = Some(r);
        }
        let base_of = |d: usize| spec.base_index(&table.designs[d].base).expect("a design's base is the study's");
        let searched = |d: usize| {
            let b = base_of(d);
            b != stiff && modes[b] == Mode::Passive && !table.designs[d].parameters.is_empty()
        };
        let combined = format!("{paper}.combined_reduction");
        let mounts: Vec<usize> = (0..table.designs.len()).filter(|&d| searched(d)).collect();
        let scores = mounts
            .iter()
            .map(|&d| MountScore {
                label: table.designs[d].short_label(),
                parameters: table.designs[d].parameters.clone(),
                passed: table.designs[d].passed,
                mean_combined_reduction: table.aggregate(d, &combined, Aggregate::Mean, Goal::Max),
            })
            .collect();
        let best = mounts.first().and_then(|&d| strongest(table, base_of(d), &paper));
        let stiffest =
            mounts.first().and_then(|&d| super::strongest_stiffer(table, base_of(d), &paper, least_stiffness));
        let buildable = stiffest.filter(|&b| Some(b) != best);
        // Each design a configuration, the searched mounts folded into the strongest at the
        // place of the first of them.
        let mut chosen: Vec<usize> = Vec::new();
        for d in 0..table.designs.len() {
            match (searched(d), best) {
                (false, _) => chosen.push(d),
                (true, Some(b)) if Some(&d) == mounts.first() => chosen.extend([b].into_iter().chain(buildable)),
                _ => {}
            }
        }
        chosen.sort_by_key(|&d| (base_of(d) != stiff, d));
        let passive: Vec<usize> = chosen.iter().copied().filter(|&d| modes[base_of(d)] == Mode::Passive).collect();
        let at = |d: usize, p: usize| {
            let want = conditions(table, p);
            table.designs[d].points.iter().copied().find(|&q| conditions(table, q) == want)
        };
        let complete = |q: Option<usize>| {
            q.and_then(|q| by_point[q]).filter(|r| r.status == Status::Complete).and_then(|r| r.metrics.as_ref())
        };
        let stiff_design = chosen.first().copied();
        let configurations: Vec<ConfigurationReport> = chosen
            .iter()
            .map(|&d| {
                let points: Vec<PointReport> = table.designs[d]
                    .points
                    .iter()
                    .map(|&p| {
                        let record = by_point[p];
                        let own = complete(Some(p));
                        let base_metrics = stiff_design.filter(|&s| s != d).and_then(|s| complete(at(s, p)));
                        let verdict = match (base_metrics, own, record) {
                            (Some(b), Some(m), Some(r)) => Some(PAPER.judge(b, m, r.travel)),
                            _ => None,
                        };
                        let reductions = passive
                            .iter()
                            .map(|&o| match (complete(at(o, p)), own) {
                                (Some(b), Some(m)) if o != d => Some(Reductions::of(b, m)),
                                _ => None,
                            })
                            .collect();
                        let conditions = table.points[p]
                            .values
                            .iter()
                            .filter(|(v, _)| spec.vary[*v].condition)
                            .map(|(v, x)| Condition { key: spec.vary[*v].key.clone(), value: x.clone() })
                            .collect();
                        PointReport {
                            conditions,
                            dir: record.map_or_else(PathBuf::new, |r| r.dir.clone()),
                            metrics: own.cloned(),
                            error: record.and_then(|r| r.error.clone()),
                            verdict,
                            reductions,
                        }
                    })
                    .collect();
                let passed = points.iter().filter(|p| p.verdict.is_some_and(|v| v.success)).count();
                let design = &table.designs[d];
                let label = match (Some(d) == buildable, Some(d) == best) {
                    (true, _) => super::buildable_label(design),
                    (false, true) if stiffest == best => format!("{} (buildable)", design.short_label()),
                    (false, true) => format!("{} (idealised)", design.short_label()),
                    (false, false) => design.short_label(),
                };
                ConfigurationReport { label, base: design.base.clone(), mode: modes[base_of(d)], points, passed }
            })
            .collect();
        let floors = stiff_design.map_or_else(Vec::new, |s| {
            let stiff = &configurations[0];
            table.designs[s].points.iter().zip(&stiff.points).map(|(&p, point)| floor(&scenarios[p], point)).collect()
        });
        let keys = spec.vary.iter().filter(|v| v.condition).map(|v| v.key.clone()).collect();
        let strongest_mount = best.and_then(|b| mounts.iter().position(|&d| d == b));
        Ok(Self { criteria: PAPER, conditions: keys, mounts: scores, strongest_mount, configurations, floors })
    }
}

/// The passive floor at the stiff ring's `point` of scenario `s`.
fn floor(s: &Scenario, point: &PointReport) -> Floor {
    let (passive_floor_m, error) = match plant::steady_rub::passive_floor(s) {
        Ok(f) => (Some(f), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let paper_asks_m =
        point.metrics.as_ref().map(|m| (1.0 - PAPER.deflection_reduction) * m.deflection.shaft_steady_max_m.value);
    let passive_reachable = passive_floor_m.zip(paper_asks_m).map(|(f, asks)| f < asks);
    Floor { conditions: point.conditions.clone(), passive_floor_m, paper_asks_m, passive_reachable, error }
}

/// A condition's column heading: the symbol of a key the rig's maps vary, else the key.
fn heading(key: &str) -> &str {
    match key {
        "unbalance.force" => "F_u",
        "contact.mu" => "μ",
        "spin.speed_rpm" => "rpm",
        "ring.clearance" => "δ0",
        other => other,
    }
}

impl MapReport {
    /// The mounts' scores, then one table per configuration, then the points passed by each.
    pub fn print(&self) {
        if self.mounts.len() > 1 {
            println!("soft mounts on the whole map (points passed, mean combined reduction):");
            for (i, m) in self.mounts.iter().enumerate() {
                let mark = if Some(i) == self.strongest_mount { "  ◀ strongest" } else { "" };
                let combined = m.mean_combined_reduction.map_or("-".into(), |c| format!("{c:.4}"));
                println!("  {:<36} {:>2} passed  {combined}{mark}", m.label, m.passed);
            }
        }
        let passive: Vec<&ConfigurationReport> =
            self.configurations.iter().filter(|c| c.mode == Mode::Passive).collect();
        for (c, config) in self.configurations.iter().enumerate() {
            println!("\n{} ({}, base {})", config.label, config.mode, config.base);
            for key in &self.conditions {
                print!("{:>6} ", heading(key));
            }
            print!(
                "| {:>8} {:>8} {:>7} {:>8} {:>8} {:>7} {:>6}",
                "r_r/Ω", "r_N/Ω", "contact", "peak N", "sust. N", "defl mm", "ring"
            );
            for p in &passive {
                let short: String = p.label.chars().take(19).collect();
                print!(" | {:>23}", format!("vs {short}"));
            }
            println!(" | result");
            for point in &config.points {
                for condition in &point.conditions {
                    print!("{:>6} ", literal(&condition.value));
                }
                print!("| ");
                match &point.metrics {
                    None => print!("{:<57}", format!("failed: {}", point.error.as_deref().unwrap_or(""))),
                    Some(m) => print!(
                        "{:>8} {:>8} {:>7.3} {:>8.1} {:>8.1} {:>7.3} {:>6.3}",
                        whirl_ratio(&m.whirl.rotor, &m.whirl.spin_hz),
                        whirl_ratio(&m.whirl.contact, &m.whirl.spin_hz),
                        m.contact.steady_contact_fraction.value,
                        m.contact.peak_force_n,
                        m.contact.sustained_peak_force_n,
                        1e3 * m.deflection.shaft_steady_max_m.value,
                        1e3 * m.ring.ring_peak_axis_m
                    ),
                }
                for r in &point.reductions {
                    match r {
                        Some(r) => print!(" | ΔF {:>+7.1}% Δd {:>+7.1}%", -100.0 * r.force, -100.0 * r.deflection),
                        None => print!(" | {:>23}", "-"),
                    }
                }
                let result = match (c, &point.verdict) {
                    (0, _) => "baseline",
                    (_, Some(v)) => v.summary(),
                    (_, None) => "-",
                };
                println!(" | {result}");
            }
        }
        self.print_floors();
        let summary: Vec<String> = self
            .configurations
            .iter()
            .skip(1)
            .map(|c| format!("{} {}/{}", c.label, c.passed, c.points.len()))
            .collect();
        println!(
            "\npoints passed (paper's criteria against {} at each point): {}",
            self.configurations.first().map_or("", |c| c.label.as_str()),
            summary.join(", ")
        );
    }

    /// The passive floor of the paper's deflection criterion at each point, and where no passive
    /// design can meet it.
    fn print_floors(&self) {
        if self.floors.is_empty() {
            return;
        }
        println!("\npassive floor of the deflection criterion (a rigid centred ring in synchronous full rub):");
        for key in &self.conditions {
            print!("{:>6} ", heading(key));
        }
        println!("| {:>9} {:>12} | passive designs", "floor mm", "Δd −75 % mm");
        let mm = |x: Option<f64>| x.map_or("-".into(), |x| format!("{:.3}", 1e3 * x));
        for f in &self.floors {
            for condition in &f.conditions {
                print!("{:>6} ", literal(&condition.value));
            }
            let verdict = match (f.passive_reachable, &f.error) {
                (Some(true), _) => "can meet it".to_string(),
                (Some(false), _) => "cannot meet it".to_string(),
                (None, Some(e)) => format!("no floor: {e}"),
                (None, None) => "-".to_string(),
            };
            println!("| {:>9} {:>12} | {verdict}", mm(f.passive_floor_m), mm(f.paper_asks_m));
        }
    }
}
