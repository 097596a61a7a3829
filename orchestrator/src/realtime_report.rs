//! What `rubsim run --realtime` reports (docs/realtime.md): the lines printed at the end of the
//! run, and the figure of lateness over time.

use std::path::Path;

use anyhow::Context;
use plant::pacing::{read_lateness, Percentiles, RealtimeReport};

use crate::figures::{Chart, Series, Style};

fn micro(p: &Percentiles) -> String {
    let us = |s: f64| s * 1e6;
    format!(
        "p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs ({} values)",
        us(p.p50_s),
        us(p.p99_s),
        us(p.p99_9_s),
        us(p.max_s),
        p.count
    )
}

/// Prints the report of a real-time run and writes `out/lateness.svg`.
pub fn report(r: &RealtimeReport, out: &Path) -> anyhow::Result<()> {
    println!(
        "real time: {} periods of {} µs, wait {}, miss policy {}",
        r.periods,
        r.dt_controller_s * 1e6,
        r.wait,
        r.miss_policy.name()
    );
    for (what, g) in
        [("pinning", &r.scheduling.pinned), ("SCHED_FIFO", &r.scheduling.fifo), ("mlock", &r.scheduling.memory_locked)]
    {
        let state = match (g.requested, g.granted) {
            (false, _) => "not requested",
            (true, true) => "granted",
            (true, false) => "refused, best effort",
        };
        println!("  {what}: {state} ({})", g.detail);
    }
    println!("  lateness of u_k against t_(k+1): {}", micro(&r.lateness));
    println!("  wake-up error at t_k:            {}", micro(&r.wakeup_error));
    println!("  plant compute per period:        {}", micro(&r.compute));
    if r.overruns > 0 {
        println!("  plant overruns (integration ended after t_(k+1)): {}", r.overruns);
    }
    match r.first_miss {
        Some(k) => println!("  misses: {} (first at k = {k}); {} not seen by t_(k+2)", r.misses, r.misses_unseen),
        None => println!("  misses: none"),
    }
    lateness_figure(r, out)
}

/// Lateness over time, the misses ringed, the deadline at zero: `out/lateness.svg`.
fn lateness_figure(r: &RealtimeReport, out: &Path) -> anyhow::Result<()> {
    let rows = read_lateness(&out.join("realtime.csv")).context("cannot read realtime.csv")?;
    let on_time: Vec<(f64, f64)> =
        rows.iter().filter(|x| !x.2 && x.1.is_finite()).map(|&(t, l, _)| (t, l * 1e6)).collect();
    let missed: Vec<(f64, f64)> =
        rows.iter().filter(|x| x.2).map(|&(t, l, _)| (t, if l.is_finite() { l * 1e6 } else { 0.0 })).collect();
    let span = rows.last().map_or(0.0, |x| x.0);
    let mut series = vec![
        Series::line("command arrival (µs after its deadline)", "#1f77b4", on_time).styled(Style::Dots),
        Series::line("deadline t_(k+1)", "#555555", vec![(0.0, 0.0), (span, 0.0)]).styled(Style::Dashed),
    ];
    if !missed.is_empty() {
        series.push(
            Series::line("missed: last command held (at 0 if not seen by t_(k+2))", "#d62728", missed)
                .styled(Style::Rings),
        );
    }
    let chart = Chart {
        title: format!("Lateness of the controller's commands, ΔtC = {} µs", r.dt_controller_s * 1e6),
        x_label: "t [s]",
        y_label: "lateness [µs]",
        series,
        equal_axes: false,
    };
    let path = out.join("lateness.svg");
    chart.write(&path).with_context(|| format!("cannot write {}", path.display()))?;
    println!("  -> {}", path.display());
    Ok(())
}
