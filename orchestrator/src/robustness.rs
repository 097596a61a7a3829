//! `rubsim robustness`: the robustness map of RIG.md, F_u ∈ {10, 20, 30, 40} N × μ ∈ {0.2, 0.3,
//! 0.5}, passive and active at each point, judged by the paper's criteria.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::Context;
use plant::metrics::RunMetrics;
use plant::scenario::Scenario;
use serde::Serialize;

use crate::run;
use plant::record::write_json;
use rubsim_orchestrator::setup;

/// Unbalance forces of the map [N].
pub const FORCES: [f64; 4] = [10.0, 20.0, 30.0, 40.0];
/// Friction coefficients of the map [-].
pub const FRICTIONS: [f64; 3] = [0.2, 0.3, 0.5];

#[derive(Debug, Serialize)]
struct Point {
    unbalance_n: f64,
    mu: f64,
    passive_whirl_hz: f64,
    passive_peak_force_n: f64,
    passive_steady_deflection_m: f64,
    active_whirl_ratio: Option<f64>,
    active_steady_contact_fraction: f64,
    active_peak_force_n: f64,
    active_steady_deflection_m: f64,
    active_stop_hit_periods: usize,
    force_reduction: f64,
    deflection_reduction: f64,
    success: bool,
}

/// Success at a point (RIG.md): forward synchronous whirl, contact in ≥ 95 % of the steady
/// periods, peak force −85 % and steady deflection −75 % against the passive run.
fn judge(f: f64, mu: f64, p: &RunMetrics, a: &RunMetrics) -> Point {
    let force_reduction = 1.0 - a.contact.peak_force_n / p.contact.peak_force_n;
    let deflection_reduction = 1.0 - a.deflection.shaft_steady_max_m / p.deflection.shaft_steady_max_m;
    let synchronous = a.whirl.ratio_to_spin.is_some_and(|r| (r - 1.0).abs() <= 0.02);
    Point {
        unbalance_n: f,
        mu,
        passive_whirl_hz: p.whirl.frequency_hz,
        passive_peak_force_n: p.contact.peak_force_n,
        passive_steady_deflection_m: p.deflection.shaft_steady_max_m,
        active_whirl_ratio: a.whirl.ratio_to_spin,
        active_steady_contact_fraction: a.contact.steady_contact_fraction,
        active_peak_force_n: a.contact.peak_force_n,
        active_steady_deflection_m: a.deflection.shaft_steady_max_m,
        active_stop_hit_periods: a.ring.stop_hit_periods,
        force_reduction,
        deflection_reduction,
        success: synchronous
            && a.contact.steady_contact_fraction >= 0.95
            && force_reduction >= 0.85
            && deflection_reduction >= 0.75,
    }
}

/// Runs the 24 runs on `jobs` threads into `out`, prints the table, writes `out/robustness.json`.
pub fn robustness(passive: &Path, active: &Path, overrides: &[String], out: &Path, jobs: usize) -> anyhow::Result<()> {
    let mut runs: Vec<(f64, f64, bool, PathBuf)> = Vec::new();
    for &mu in &FRICTIONS {
        for &f in &FORCES {
            for is_active in [false, true] {
                let kind = if is_active { "active" } else { "passive" };
                runs.push((f, mu, is_active, out.join(format!("{kind}-F{f}-mu{mu}"))));
            }
        }
    }
    let load = |file: &Path, f: f64, mu: f64| -> anyhow::Result<Scenario> {
        let mut o = overrides.to_vec();
        o.push(format!("unbalance.force={f:?}"));
        o.push(format!("contact.mu={mu:?}"));
        Ok(Scenario::load(file, &o)?)
    };
    let results: Mutex<Vec<Option<anyhow::Result<RunMetrics>>>> = Mutex::new((0..runs.len()).map(|_| None).collect());
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some((f, mu, is_active, dir)) = runs.get(i) else { break };
                let file = if *is_active { active } else { passive };
                let result = load(file, *f, *mu).and_then(|s| {
                    let controller = setup::controller_config(&s)?;
                    run::run(&s, controller, file, dir)
                });
                results.lock().expect("no thread panics holding the lock")[i] = Some(result);
            });
        }
    });
    let results = results.into_inner().expect("threads joined");
    let mut points = Vec::new();
    for (pair, chunk) in runs.chunks(2).zip(results.chunks(2)) {
        let (f, mu) = (pair[0].0, pair[0].1);
        let get = |r: &Option<anyhow::Result<RunMetrics>>, dir: &Path| match r {
            Some(Ok(m)) => Ok(m.clone()),
            Some(Err(e)) => Err(anyhow::anyhow!("{e:#}")).with_context(|| format!("run {}", dir.display())),
            None => Err(anyhow::anyhow!("run {} did not start", dir.display())),
        };
        points.push(judge(f, mu, &get(&chunk[0], &pair[0].3)?, &get(&chunk[1], &pair[1].3)?));
    }
    println!(
        "{:>5} {:>4} | {:>10} {:>9} {:>8} | {:>8} {:>7} {:>8} {:>8} {:>5} | {:>7} {:>7} | result",
        "F_u", "μ", "whirl Hz", "peak N", "defl mm", "whirl/Ω", "contact", "peak N", "defl mm", "stops", "ΔF", "Δdefl"
    );
    for p in &points {
        println!(
            "{:>5} {:>4} | {:>+10.2} {:>9.1} {:>8.3} | {:>8.4} {:>7.3} {:>8.1} {:>8.3} {:>5} | {:>+6.1}% {:>+6.1}% | {}",
            p.unbalance_n,
            p.mu,
            p.passive_whirl_hz,
            p.passive_peak_force_n,
            p.passive_steady_deflection_m * 1e3,
            p.active_whirl_ratio.unwrap_or(f64::NAN),
            p.active_steady_contact_fraction,
            p.active_peak_force_n,
            p.active_steady_deflection_m * 1e3,
            p.active_stop_hit_periods,
            -100.0 * p.force_reduction,
            -100.0 * p.deflection_reduction,
            if p.success { "success" } else { "miss" }
        );
    }
    let successes = points.iter().filter(|p| p.success).count();
    println!("{successes}/{} points succeed", points.len());
    write_json(&out.join("robustness.json"), &points)?;
    println!("-> {}", out.join("robustness.json").display());
    Ok(())
}
