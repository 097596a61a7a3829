//! `rubsim paper`: the paper's experiment in one command. The passive run and the active run of
//! the same rig (plant and controller as two processes), the comparison against −85 %/−75 %, and
//! the figures.

use std::path::Path;

use anyhow::Context;
use plant::scenario::Scenario;

use crate::cosim::{run_two_process, CosimOptions};
use crate::figures::{Chart, Series};
use crate::{compare, run};
use rubsim_orchestrator::setup;

/// Columns of a time series, by header name.
struct Timeseries {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Timeseries {
    fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut lines = text.lines();
        let header = lines.next().context("empty time series")?.split(',').map(str::to_string).collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse::<f64>().with_context(|| format!("bad value `{v}`"))).collect())
            .collect::<anyhow::Result<_>>()?;
        Ok(Self { header, rows })
    }

    fn column(&self, name: &str) -> anyhow::Result<usize> {
        self.header.iter().position(|h| h == name).with_context(|| format!("no column {name}"))
    }

    /// (x, y) pairs of two columns, y scaled, over t ∈ [from, to].
    fn pairs(&self, x: &str, y: &str, scale: f64, from: f64, to: f64) -> anyhow::Result<Vec<(f64, f64)>> {
        let (t, xi, yi) = (self.column("t_s")?, self.column(x)?, self.column(y)?);
        let xs = if x == "t_s" { 1.0 } else { scale };
        Ok(self.rows.iter().filter(|r| r[t] >= from && r[t] <= to).map(|r| (r[xi] * xs, r[yi] * scale)).collect())
    }

    /// The unwrapped polar angle of the rotor centre at the aux disc [revolutions] over
    /// t ∈ [from, to], starting at 0: its slope is the signed whirl frequency.
    fn whirl_angle(&self, from: f64, to: f64) -> anyhow::Result<Vec<(f64, f64)>> {
        let (t, rx, ry) = (self.column("t_s")?, self.column("rotor_x_m")?, self.column("rotor_y_m")?);
        let mut out = Vec::new();
        let (mut total, mut last) = (0.0, None::<f64>);
        for r in self.rows.iter().filter(|r| r[t] >= from && r[t] <= to) {
            let a = r[ry].atan2(r[rx]);
            if let Some(prev) = last {
                let mut d = a - prev;
                d -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                total += d;
            }
            last = Some(a);
            out.push((r[t], total / std::f64::consts::TAU));
        }
        Ok(out)
    }
}

/// Runs both experiments into `out` and writes the comparison and the figures.
pub fn paper(
    passive: &Scenario,
    active: &Scenario,
    passive_file: &Path,
    active_file: &Path,
    out: &Path,
) -> anyhow::Result<()> {
    let (p_dir, a_dir) = (out.join("passive"), out.join("active"));
    let metrics = run::run(passive, setup::controller_config(passive)?, passive_file, &p_dir)?;
    run::report(passive, &metrics, &p_dir);
    // The active ring as the paper ran it: plant and controller in two processes.
    let config = setup::controller_config(active)?.context("the active scenario has no controller")?;
    let options = CosimOptions { controller: None, wait: "hybrid".into(), peer_timeout: 5.0 };
    let metrics = run_two_process(active, config, active_file, &a_dir, &options)?;
    run::report(active, &metrics, &a_dir);
    compare::compare(&p_dir, &a_dir, &out.join("comparison.json"))?;
    let (p, a) = (Timeseries::read(&p_dir.join("timeseries.csv"))?, Timeseries::read(&a_dir.join("timeseries.csv"))?);
    let (t_on, t_end) = (active.unbalance.t_on, active.timing.t_end);
    let from = (t_on - 0.1).max(0.0);
    let spin_period = 60.0 / active.spin.speed_rpm.abs().max(1e-9);
    let last = (t_end - spin_period).max(from);
    let steady = (t_end - active.metrics.steady_window).max(from);
    let figures = [
        (
            "fig1-contact-force.svg",
            Chart {
                title: "Contact force per controller period F_k",
                x_label: "t [s]",
                y_label: "F_k [N]",
                series: vec![
                    Series {
                        label: "passive ring",
                        color: "#c0392b",
                        points: p.pairs("t_s", "contact_force_n", 1.0, from, t_end)?,
                    },
                    Series {
                        label: "active ring",
                        color: "#2471a3",
                        points: a.pairs("t_s", "contact_force_n", 1.0, from, t_end)?,
                    },
                ],
                equal_axes: false,
            },
        ),
        (
            "fig2-shaft-deflection.svg",
            Chart {
                title: "Largest lateral shaft deflection",
                x_label: "t [s]",
                y_label: "max |r| along the shaft [mm]",
                series: vec![
                    Series {
                        label: "passive ring",
                        color: "#c0392b",
                        points: p.pairs("t_s", "shaft_max_deflection_m", 1e3, from, t_end)?,
                    },
                    Series {
                        label: "active ring",
                        color: "#2471a3",
                        points: a.pairs("t_s", "shaft_max_deflection_m", 1e3, from, t_end)?,
                    },
                ],
                equal_axes: false,
            },
        ),
        (
            "fig3-whirl.svg",
            Chart {
                title: "Whirl of the rotor centre at the aux disc (slope = whirl frequency)",
                x_label: "t [s]",
                y_label: "polar angle of r_r, unwrapped [rev]",
                series: vec![
                    Series { label: "spin (encoder)", color: "#999", points: spin_revolutions(active, steady, t_end) },
                    Series { label: "passive ring", color: "#c0392b", points: p.whirl_angle(steady, t_end)? },
                    Series { label: "active ring", color: "#2471a3", points: a.whirl_angle(steady, t_end)? },
                ],
                equal_axes: false,
            },
        ),
        (
            "fig4-active-orbits.svg",
            Chart {
                title: "Active ring: rotor centre and ring centre over the last spin period",
                x_label: "x [mm]",
                y_label: "y [mm]",
                series: vec![
                    Series {
                        label: "rotor r_r",
                        color: "#2471a3",
                        points: a.pairs("rotor_x_m", "rotor_y_m", 1e3, last, t_end)?,
                    },
                    Series {
                        label: "ring r_a",
                        color: "#27ae60",
                        points: a.pairs("ring_x_m", "ring_y_m", 1e3, last, t_end)?,
                    },
                ],
                equal_axes: true,
            },
        ),
    ];
    for (name, chart) in figures {
        chart.write(&out.join(name)).with_context(|| format!("cannot write {name}"))?;
        println!("-> {}", out.join(name).display());
    }
    Ok(())
}

/// Revolutions of the spin from `from`, for reference in the whirl figure.
fn spin_revolutions(s: &Scenario, from: f64, to: f64) -> Vec<(f64, f64)> {
    let spin = plant::rig::spin_schedule(s);
    let start = spin.angle(from);
    (0..=200)
        .map(|i| from + (to - from) * i as f64 / 200.0)
        .map(|t| (t, (spin.angle(t) - start) / std::f64::consts::TAU))
        .collect()
}
