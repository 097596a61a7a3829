//! `rubsim compare PASSIVE_DIR ACTIVE_DIR`: the paper's comparison, side by side.

use std::path::Path;

use anyhow::Context;
use serde::Serialize;
use serde_json::Value;

use plant::record::write_json;

/// The paper's claims: contact force −85 %, rotor deflection −75 % (DESIGN.md §6).
const PAPER_FORCE_REDUCTION: f64 = 0.85;
const PAPER_DEFLECTION_REDUCTION: f64 = 0.75;

#[derive(Debug, Serialize)]
struct Row {
    metric: &'static str,
    unit: &'static str,
    passive: f64,
    active: f64,
    /// (passive − active)/passive.
    reduction: f64,
    /// The paper's reduction, where it claims one.
    paper_reduction: Option<f64>,
    /// Whether the reduction reaches the paper's.
    meets_paper: Option<bool>,
}

#[derive(Debug, Serialize)]
struct Whirl {
    direction: String,
    frequency_hz: f64,
    ratio_to_spin: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Comparison {
    passive_dir: String,
    active_dir: String,
    rows: Vec<Row>,
    passive_whirl: Whirl,
    active_whirl: Whirl,
    active_steady_contact_fraction: f64,
    active_first_contact_peak_force_n: Option<f64>,
}

fn summary(dir: &Path) -> anyhow::Result<Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a run summary", path.display()))
}

fn number(v: &Value, pointer: &str) -> anyhow::Result<f64> {
    v.pointer(pointer).and_then(Value::as_f64).with_context(|| format!("summary lacks {pointer}"))
}

fn whirl(v: &Value) -> anyhow::Result<Whirl> {
    Ok(Whirl {
        direction: v
            .pointer("/whirl/direction")
            .and_then(Value::as_str)
            .context("summary lacks /whirl/direction")?
            .to_string(),
        frequency_hz: number(v, "/whirl/frequency_hz")?,
        ratio_to_spin: v.pointer("/whirl/ratio_to_spin").and_then(Value::as_f64),
    })
}

/// Reads both summaries, prints the table and writes it as JSON to `json`.
pub fn compare(passive_dir: &Path, active_dir: &Path, json: &Path) -> anyhow::Result<()> {
    let (p, a) = (summary(passive_dir)?, summary(active_dir)?);
    let specs: [(&'static str, &'static str, &str, f64, Option<f64>); 6] = [
        ("peak contact force", "N", "/contact/peak_force_n", 1.0, Some(PAPER_FORCE_REDUCTION)),
        ("RMS contact force", "N", "/contact/rms_force_n", 1.0, None),
        ("largest shaft deflection, peak", "mm", "/deflection/shaft_peak_m", 1e3, None),
        (
            "largest shaft deflection, steady max",
            "mm",
            "/deflection/shaft_steady_max_m",
            1e3,
            Some(PAPER_DEFLECTION_REDUCTION),
        ),
        ("aux-sensor deflection, peak", "mm", "/deflection/aux_peak_m", 1e3, None),
        ("aux-sensor deflection, steady max", "mm", "/deflection/aux_steady_max_m", 1e3, None),
    ];
    let mut rows = Vec::new();
    for (metric, unit, pointer, scale, paper) in specs {
        let (passive, active) = (number(&p, pointer)? * scale, number(&a, pointer)? * scale);
        let reduction = (passive - active) / passive;
        rows.push(Row {
            metric,
            unit,
            passive,
            active,
            reduction,
            paper_reduction: paper,
            meets_paper: paper.map(|r| reduction >= r),
        });
    }
    let comparison = Comparison {
        passive_dir: passive_dir.display().to_string(),
        active_dir: active_dir.display().to_string(),
        rows,
        passive_whirl: whirl(&p)?,
        active_whirl: whirl(&a)?,
        active_steady_contact_fraction: number(&a, "/contact/steady_contact_fraction")?,
        active_first_contact_peak_force_n: a.pointer("/contact/first_contact_peak_force_n").and_then(Value::as_f64),
    };
    println!("{:<38} {:>12} {:>12} {:>10} {:>8}", "", "passive", "active", "change", "paper");
    for r in &comparison.rows {
        let paper = r.paper_reduction.map(|x| format!("−{:.0} %", 100.0 * x)).unwrap_or_default();
        println!(
            "{:<38} {:>9.3} {:<2} {:>9.3} {:<2} {:>+8.1} % {:>8}",
            r.metric,
            r.passive,
            r.unit,
            r.active,
            r.unit,
            -100.0 * r.reduction,
            paper
        );
    }
    for (label, w) in [("passive", &comparison.passive_whirl), ("active", &comparison.active_whirl)] {
        println!(
            "whirl, {label:<31} {} {:+.3} Hz ({:+.4}× spin)",
            w.direction,
            w.frequency_hz,
            w.ratio_to_spin.unwrap_or(f64::NAN)
        );
    }
    println!("active: contact in {:.1} % of the steady periods", 100.0 * comparison.active_steady_contact_fraction);
    write_json(json, &comparison)?;
    println!("-> {}", json.display());
    Ok(())
}
