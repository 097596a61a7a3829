//! A study's figures: `pareto.svg` (peak contact force against steady deflection, each design
//! over its conditions) and one heat map per `[[figures.heatmap]]`.

use std::path::Path;

use super::{literal, Heatmap as HeatmapSpec, StudyError, Table};
use crate::figures::{Chart, Heatmap, Series, Style};

const PALETTE: [&str; 8] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
const PEAK_FORCE: &str = "contact.peak_force_n";
const DEFLECTION: &str = "deflection.shaft_steady_max_m.value";

/// pareto.svg (peak contact force against steady deflection, each design over its conditions,
/// each base in its colour, the front dashed) and one SVG per `[[figures.heatmap]]`.
pub fn write_figures(table: &Table, out: &Path) -> Result<(), StudyError> {
    let spec = &table.spec;
    let value = |d: usize, m: &str| {
        let (goal, over) = table.sense(m);
        table.aggregate(d, m, over, goal)
    };
    let point = |d: usize| Some((value(d, PEAK_FORCE)?, 1e3 * value(d, DEFLECTION)?));
    let front: Vec<(f64, f64)> = table.pareto(PEAK_FORCE, DEFLECTION).into_iter().filter_map(point).collect();
    // The frame: three times the front's extent, so that a baseline far off (the stiff ring, an
    // order of magnitude out) does not squash the designs; what lies beyond is named in the legend.
    let limit = |pick: fn(&(f64, f64)) -> f64| front.iter().map(pick).fold(0.0, f64::max) * 3.0;
    let (x_max, y_max) =
        if front.is_empty() { (f64::INFINITY, f64::INFINITY) } else { (limit(|p| p.0), limit(|p| p.1)) };
    let mut series: Vec<Series> = spec
        .bases
        .iter()
        .enumerate()
        .map(|(b, base)| {
            let all: Vec<(f64, f64)> =
                (0..table.designs.len()).filter(|&d| table.designs[d].base == base.label).filter_map(point).collect();
            let (inside, outside): (Vec<_>, Vec<_>) = all.into_iter().partition(|&(x, y)| x <= x_max && y <= y_max);
            let mut label = base.label.clone();
            if !outside.is_empty() {
                let shown: Vec<String> = outside.iter().take(2).map(|(x, y)| format!("{x:.0} N, {y:.2} mm")).collect();
                let more = if outside.len() > 2 { format!(" and {} more", outside.len() - 2) } else { String::new() };
                label = format!("{label} (off the frame: {}{more})", shown.join("; "));
            }
            Series::line(label, PALETTE[b % PALETTE.len()], inside).styled(Style::Dots)
        })
        .collect();
    series.push(Series::line("Pareto front", "black", front).styled(Style::Dashed));
    let chart = Chart {
        title: format!(
            "{}: peak contact force against steady deflection (each design over its conditions)",
            spec.study.name
        ),
        x_label: "peak F_k [N]",
        y_label: "steady largest shaft deflection [mm]",
        series,
        equal_axes: false,
    };
    let path = out.join("pareto.svg");
    chart.write(&path).map_err(|e| StudyError::Write { path: path.display().to_string(), message: e.to_string() })?;
    for (i, h) in spec.figures.heatmap.iter().enumerate() {
        let map = heatmap(table, h);
        let slug: String = h.metric.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect();
        let path = out.join(format!("heatmap-{i}-{slug}.svg"));
        map.write(&path).map_err(|e| StudyError::Write { path: path.display().to_string(), message: e.to_string() })?;
    }
    Ok(())
}

/// The distinct values of vary entry `v` over the points, numbers in increasing order.
fn axis(table: &Table, v: usize) -> Vec<toml::Value> {
    let mut values: Vec<toml::Value> = Vec::new();
    for p in &table.points {
        if let Some((_, x)) = p.values.iter().find(|(e, _)| *e == v) {
            if !values.contains(x) {
                values.push(x.clone());
            }
        }
    }
    let number = |x: &toml::Value| x.as_float().or(x.as_integer().map(|i| i as f64));
    if values.iter().all(|x| number(x).is_some()) {
        values.sort_by(|a, b| number(a).unwrap_or(0.0).total_cmp(&number(b).unwrap_or(0.0)));
    }
    values
}

/// The heat map of one `[[figures.heatmap]]`: per cell the mean of the metric (or the fraction
/// passing every criterion) over the other dimensions' points.
fn heatmap<'a>(table: &Table, h: &'a HeatmapSpec) -> Heatmap<'a> {
    let spec = &table.spec;
    let vx = spec.vary.iter().position(|v| v.key == h.x).expect("checked on load");
    let vy = spec.vary.iter().position(|v| v.key == h.y).expect("checked on load");
    let (xs, ys) = (axis(table, vx), axis(table, vy));
    let base = h.base.as_deref().and_then(|b| spec.base_index(b));
    let values = ys
        .iter()
        .map(|y| {
            xs.iter()
                .map(|x| {
                    let cell: Vec<usize> = table
                        .points
                        .iter()
                        .filter(|p| base.is_none_or(|b| p.base == b))
                        .filter(|p| p.values.contains(&(vx, x.clone())) && p.values.contains(&(vy, y.clone())))
                        .map(|p| p.index)
                        .filter(|&p| table.cell(p, "status").is_some())
                        .collect();
                    let numbers: Vec<f64> = if h.metric == "passed" {
                        cell.iter().map(|&p| f64::from(u8::from(table.point_passed(p)))).collect()
                    } else {
                        cell.iter().filter_map(|&p| table.value(p, &h.metric)).collect()
                    };
                    (!numbers.is_empty()).then(|| numbers.iter().sum::<f64>() / numbers.len() as f64)
                })
                .collect()
        })
        .collect();
    let label = |x: &toml::Value| literal(x);
    Heatmap {
        title: format!(
            "{}: {} (mean over the other dimensions{})",
            spec.study.name,
            if h.metric == "passed" { "fraction of points passing every criterion" } else { &h.metric },
            h.base.as_ref().map_or(String::new(), |b| format!(", base {b}"))
        ),
        x_label: &h.x,
        y_label: &h.y,
        columns: xs.iter().map(label).collect(),
        rows: ys.iter().map(label).collect(),
        values,
    }
}
