//! `rubsim run --realtime` (docs/realtime.md): the options the plant process gets, the report
//! printed at the end of the run, and the figure of lateness over time.

use std::path::Path;

use anyhow::Context;
use plant::pacing::{read_lateness, MissPolicy, Percentiles, RealtimeReport};

use crate::figures::{Chart, Series, Style};

/// The real-time options of `rubsim run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RealtimeArgs {
    /// Pace the plant to the wall clock, one controller period ΔtC per period, as a
    /// hardware-in-the-loop stand-in (docs/realtime.md; needs the controller as a process).
    #[arg(long, conflicts_with = "in_process")]
    pub realtime: bool,
    /// Real-time: when a command misses its deadline, hold the last one and count the miss, or
    /// stop the run with an error naming the period.
    #[arg(long, value_enum, default_value_t = MissPolicy::Hold, requires = "realtime")]
    pub miss: MissPolicy,
    /// Real-time: run the plant under SCHED_FIFO at this priority (1–99) if the system permits.
    #[arg(long, requires = "realtime", value_parser = clap::value_parser!(i32).range(1..=99))]
    pub fifo_priority: Option<i32>,
    /// Real-time: lock the plant's memory (mlockall) if the system permits.
    #[arg(long, requires = "realtime")]
    pub mlock: bool,
    /// Do not pin the plant and the controller to cores 0 and 1.
    #[arg(long)]
    pub no_pin: bool,
}

impl RealtimeArgs {
    /// The plant process's arguments for these options.
    pub fn plant_args(&self) -> Vec<String> {
        if !self.realtime {
            return Vec::new();
        }
        let mut a = vec!["--realtime".to_string(), "--miss".into(), self.miss.name().into()];
        if let Some(p) = self.fifo_priority {
            a.extend(["--fifo-priority".into(), p.to_string()]);
        }
        if self.mlock {
            a.push("--mlock".into());
        }
        a
    }
}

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
