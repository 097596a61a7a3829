//! The best designs of a study in words: the ranking, the best of each base with the best
//! design's margins over it, and the Pareto front of two metrics (`rubsim study DIR --best`).

use super::{Goal, StudyError, Table};

/// A number for tables: four significant digits.
fn show(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.4e}"))
}

/// The best designs, the best of each base with the margins of the best over it, and the Pareto
/// front of two metrics.
pub fn print_best(table: &Table, top: usize, pareto: Option<&(String, String)>) -> Result<(), StudyError> {
    let spec = &table.spec;
    let numbered = |m: &str| {
        let (goal, over) = table.sense(m);
        (0..table.designs.len()).any(|d| table.aggregate(d, m, over, goal).is_some())
    };
    // A front asked for must exist; the default one (the first two objectives) is left out
    // where the table has no number for them (a shard's part of the conditions, failed runs).
    let mut unnumbered = None;
    let front = match pareto {
        Some((a, b)) => {
            if let Some(m) = [a, b].into_iter().find(|m| !numbered(m)) {
                return Err(StudyError::invalid(
                    "--pareto".into(),
                    format!("{m:?}"),
                    "is no number of this study's table",
                ));
            }
            Some((a.clone(), b.clone()))
        }
        None if spec.objectives.len() >= 2 => {
            let (a, b) = (spec.objectives[0].metric.clone(), spec.objectives[1].metric.clone());
            unnumbered = [&a, &b].into_iter().find(|m| !numbered(m)).cloned();
            unnumbered.is_none().then_some((a, b))
        }
        None => None,
    };
    let objectives: Vec<String> = spec
        .objectives
        .iter()
        .map(|o| {
            format!(
                "{} ({}, {:?} over the conditions)",
                o.metric,
                if o.goal == Goal::Min { "min" } else { "max" },
                o.over_conditions
            )
            .to_lowercase()
        })
        .collect();
    let order = table.ranking();
    println!(
        "study {}: {} designs; ranked by points passing every criterion{}{}",
        spec.study.name,
        table.designs.len(),
        if objectives.is_empty() { "" } else { ", then " },
        objectives.join(", then ")
    );
    let line = |d: usize| {
        let design = &table.designs[d];
        let values: Vec<String> =
            spec.objectives.iter().zip(&design.objectives).map(|(o, v)| format!("{} {}", o.metric, show(*v))).collect();
        let failed = if design.failed > 0 { format!(" ({} failed)", design.failed) } else { String::new() };
        format!(
            "{} | passed {}/{}{failed} | {}",
            design.label(),
            design.passed,
            design.points.len(),
            values.join(" | ")
        )
    };
    for (rank, &d) in order.iter().take(top).enumerate() {
        println!("  {:>2}. {}", rank + 1, line(d));
    }
    if let Some(&best) = order.first() {
        println!("best of each base, and the best design's margin over it:");
        for base in &spec.bases {
            let Some(&d) = order.iter().find(|&&d| table.designs[d].base == base.label) else { continue };
            let margins: Vec<String> = spec
                .objectives
                .iter()
                .enumerate()
                .filter_map(|(o, objective)| {
                    let (x, y) = (table.designs[best].objectives[o]?, table.designs[d].objectives[o]?);
                    (d != best && y != 0.0).then(|| format!("{} {:+.1} %", objective.metric, 100.0 * (x - y) / y.abs()))
                })
                .collect();
            let passed = table.designs[best].passed as i64 - table.designs[d].passed as i64;
            let margin = if d == best {
                "(the best)".to_string()
            } else {
                format!("best: {passed:+} points passed, {}", margins.join(", "))
            };
            println!("  {} | {margin}", line(d));
        }
    }
    if let Some(m) = unnumbered {
        println!("no Pareto front: no design has a number for {m} over every condition");
    }
    let Some((a, b)) = front else { return Ok(()) };
    println!("Pareto front of {a} and {b}:");
    for d in table.pareto(&a, &b) {
        let (ga, oa) = table.sense(&a);
        let (gb, ob) = table.sense(&b);
        println!(
            "  {} | {a} {} | {b} {} | passed {}/{}",
            table.designs[d].label(),
            show(table.aggregate(d, &a, oa, ga)),
            show(table.aggregate(d, &b, ob, gb)),
            table.designs[d].passed,
            table.designs[d].points.len()
        );
    }
    Ok(())
}
