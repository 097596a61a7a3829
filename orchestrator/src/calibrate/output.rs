//! What a calibration writes into its directory (docs/calibration.md "Output"):
//! `calibration.json`, the calibrated scenario `calibrated.toml`, `convergence.csv`, and the
//! overlays of measured against simulated: orbit, contact force and spectrum.

use std::path::Path;

use super::discrepancy::{column, delayed, Discrepancy};
use super::fit::Optimum;
use super::measured::Channel;
use super::model::{Model, Simulated, DELAY_KEY};
use super::Calibration;
use crate::failure::Failure;
use crate::figures::{Chart, Series, Style};

/// What the writer needs of the calibration.
pub struct Inputs<'a> {
    /// The model and its fitted keys.
    pub model: &'a Model,
    /// The discrepancy, with the resampled measurement.
    pub discrepancy: &'a Discrepancy,
    /// The options.
    pub calibration: &'a Calibration,
}

/// One fitted key's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Fitted {
    /// The key.
    pub key: String,
    /// Its fitted value.
    pub value: f64,
    /// Its standard deviation (none: not bounded by the run): the two below together.
    pub sigma: Option<f64>,
    /// The part from the curvature of χ² at the optimum.
    pub sigma_curvature: Option<f64>,
    /// The part from the spread of the searches' polished optima that fit alike.
    pub sigma_spread: f64,
    /// The search range.
    pub range: [f64; 2],
    /// Searched in the logarithm.
    pub log: bool,
    /// Whether the run tells it.
    pub identifiable: bool,
    /// Why not, if not.
    pub why: Option<String>,
}

/// `calibration.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// The scenario file.
    pub scenario: String,
    /// The measured file.
    pub measured: String,
    /// How the measured rows were put on the ΔtC grid.
    pub resampling: String,
    /// The positions' noise σ used, per channel [m], and whether it was estimated.
    pub noise: Vec<(Channel, f64)>,
    /// Whether the noise was estimated from the measured run.
    pub noise_estimated: bool,
    /// Time windows [s] and the steady window.
    pub windows: Vec<(f64, f64)>,
    /// The steady window [s].
    pub steady: Option<(f64, f64)>,
    /// The fitted keys.
    pub fitted: Vec<Fitted>,
    /// Correlations of the fitted keys, row by row (none where a key is unbounded).
    pub correlations: Vec<Vec<Option<f64>>>,
    /// χ² at the optimum.
    pub chi2: f64,
    /// Residuals m.
    pub residuals: usize,
    /// χ²/(m − n): near 1 when the model and the noise explain the measurement.
    pub reduced_chi2: f64,
    /// Whether the reduced χ² is within 5 of its standard deviations √(2/(m − n)) of 1: if
    /// not, the fit sits in a local minimum, or the model or the noise does not explain the
    /// measurement, and the uncertainties (scaled by it) are only as good as that.
    pub explained: bool,
    /// The search.
    pub search: super::fit::Search,
    /// Levenberg–Marquardt steps taken from the best search's best.
    pub polish_steps: usize,
    /// χ² of each search's best after its polish.
    pub searches_chi2: Vec<f64>,
    /// How many of them fit alike (χ² within n + 2√(2n) of the best), the best included.
    pub alike: usize,
    /// Runs made now, and evaluations taken from `evaluations.csv` of an earlier attempt.
    pub runs: usize,
    /// Evaluations reused.
    pub reused: usize,
    /// Wall time [s].
    pub wall_s: f64,
}

fn run_error(e: impl std::fmt::Display) -> Failure {
    Failure::Run(anyhow::anyhow!("{e}"))
}

/// Writes everything; returns the report.
pub fn write(
    out: &Path,
    inputs: &Inputs,
    optimum: &Optimum,
    (runs, reused): (usize, usize),
    wall_s: f64,
) -> Result<Report, Failure> {
    let model = inputs.model;
    let fitted: Vec<Fitted> = model
        .fits
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let u = optimum.u[i];
            let sigma = optimum.sigma_u[i];
            let identifiable = optimum.identifiable(i);
            let curvature = optimum.sigma_curvature[i];
            Fitted {
                key: f.key.clone(),
                value: f.value(u),
                sigma: sigma.is_finite().then(|| sigma * f.slope(u)),
                sigma_curvature: curvature.is_finite().then(|| curvature * f.slope(u)),
                sigma_spread: optimum.sigma_spread[i] * f.slope(u),
                range: [f.low, f.high],
                log: f.log,
                identifiable: identifiable.is_ok(),
                why: identifiable.err(),
            }
        })
        .collect();
    let n = fitted.len();
    let correlations =
        (0..n).map(|a| (0..n).map(|b| Some(optimum.correlation[(a, b)]).filter(|x| x.is_finite())).collect()).collect();
    let m = optimum.residuals;
    let c = inputs.calibration;
    let report = Report {
        scenario: c.scenario.display().to_string(),
        measured: c.measured.display().to_string(),
        resampling: inputs.discrepancy.measured.note.clone(),
        noise: inputs.discrepancy.noise.clone(),
        noise_estimated: c.noise.is_none(),
        windows: inputs.discrepancy.windows.iter().map(|&(a, b)| grid_span(a, b, model.dt_controller)).collect(),
        steady: inputs.discrepancy.steady.map(|(a, b)| grid_span(a, b, model.dt_controller)),
        fitted,
        correlations,
        chi2: optimum.chi2,
        residuals: m,
        reduced_chi2: optimum.chi2 / (m.saturating_sub(n).max(1)) as f64,
        explained: (optimum.chi2 / (m.saturating_sub(n).max(1)) as f64 - 1.0).abs()
            <= 5.0 * (2.0 / m.saturating_sub(n).max(1) as f64).sqrt(),
        search: c.search,
        polish_steps: optimum.polish_steps,
        searches_chi2: optimum.polished.clone(),
        alike: optimum.alike,
        runs,
        reused,
        wall_s,
    };
    plant::files::write_json(&out.join("calibration.json"), &report).map_err(run_error)?;
    let mut convergence = String::from("search,generation,best_chi2,sigma\n");
    for g in &optimum.history {
        convergence.push_str(&format!("{},{},{:?},{:?}\n", g.search, g.generation, g.best_chi2, g.sigma));
    }
    plant::files::write_file(&out.join("convergence.csv"), convergence.as_bytes()).map_err(run_error)?;
    let s = model.scenario_at(&optimum.u).map_err(run_error)?;
    let mut text = format!(
        "# Calibrated by `rubsim calibrate` from {} to the measured run {}; calibration.json has the\n# uncertainties.\n",
        report.scenario, report.measured
    );
    for f in &report.fitted {
        let sigma = f.sigma.map_or("unbounded".to_string(), |x| format!("± {x:.3e}"));
        let note = if f.identifiable { String::new() } else { " (not identifiable from this run)".into() };
        let place = if f.key == DELAY_KEY { " (of the sensors, not of the scenario)" } else { "" };
        text.push_str(&format!("# {} = {:?} {sigma}{note}{place}\n", f.key, f.value));
    }
    text.push_str(&crate::setup::resolved(&s).map_err(run_error)?.to_toml());
    plant::files::write_file(&out.join("calibrated.toml"), text.as_bytes()).map_err(run_error)?;
    let sim = model.simulate(&optimum.u, inputs.discrepancy.periods_needed()).map_err(run_error)?;
    figures(out, inputs, &sim, model.delay_at(&optimum.u)).map_err(run_error)?;
    Ok(report)
}

/// [a, b) on the grid as times [s].
fn grid_span(a: u64, b: u64, dt: f64) -> (f64, f64) {
    (a as f64 * dt, (b - 1) as f64 * dt)
}

/// The overlays: the rotor's orbit, F_k and the spectrum of the rotor's x, measured against
/// simulated at the optimum, over the windows.
fn figures(out: &Path, inputs: &Inputs, sim: &Simulated, delay: f64) -> std::io::Result<()> {
    let d = inputs.discrepancy;
    let dt = d.dt_controller;
    let first = d.measured.first;
    // The model's channel as the discrepancy compares it: at t_k − delay.
    let at = |k: u64, channel: Channel| delayed(sim, column(channel), k, dt, delay);
    let ks: Vec<u64> = d.windows.iter().flat_map(|&(a, b)| a..b).collect();
    let mx = d.measured.channel(Channel::RotorX).expect("required");
    let my = d.measured.channel(Channel::RotorY).expect("required");
    let mm = 1e3;
    let measured_orbit: Vec<(f64, f64)> =
        ks.iter().map(|&k| (mx[(k - first) as usize] * mm, my[(k - first) as usize] * mm)).collect();
    let simulated_orbit: Vec<(f64, f64)> =
        ks.iter().map(|&k| (at(k, Channel::RotorX) * mm, at(k, Channel::RotorY) * mm)).collect();
    Chart {
        title: "rotor orbit at the auxiliary bearing, measured and calibrated model".into(),
        x_label: "x [mm]",
        y_label: "y [mm]",
        series: vec![
            Series::line("measured", "#999999", measured_orbit).styled(Style::Dots),
            Series::line("calibrated model", "#d62728", simulated_orbit),
        ],
        equal_axes: true,
    }
    .write(&out.join("overlay-orbit.svg"))?;
    let mut force = vec![Series::line(
        "calibrated model",
        "#d62728",
        ks.iter().map(|&k| (k as f64 * dt, at(k, Channel::ContactForce))).collect(),
    )];
    if let Some(f) = d.measured.channel(Channel::ContactForce) {
        force.insert(
            0,
            Series::line("measured", "#999999", ks.iter().map(|&k| (k as f64 * dt, f[(k - first) as usize])).collect()),
        );
    }
    Chart {
        title: "contact force F_k, measured and calibrated model".into(),
        x_label: "t [s]",
        y_label: "F_k [N]",
        series: force,
        equal_axes: false,
    }
    .write(&out.join("overlay-contact-force.svg"))?;
    // The amplitude spectrum of rotor x over the longest window, by a direct DFT on 400 bins.
    let &(a, b) = d.windows.iter().max_by_key(|(a, b)| b - a).expect("a window");
    let n = (b - a) as f64;
    let top = 0.5 / dt;
    let bins: Vec<f64> = (1..=400).map(|i| i as f64 * top.min(200.0) / 400.0).collect();
    let spectrum = |x: &dyn Fn(u64) -> f64| -> Vec<(f64, f64)> {
        bins.iter()
            .map(|&f| {
                let (mut re, mut im) = (0.0, 0.0);
                for k in a..b {
                    let (s, c) = (std::f64::consts::TAU * f * (k - a) as f64 * dt).sin_cos();
                    re += x(k) * c;
                    im -= x(k) * s;
                }
                (f, 2.0 * (re * re + im * im).sqrt() / n * mm)
            })
            .collect()
    };
    Chart {
        title: "amplitude spectrum of the rotor's x, measured and calibrated model".into(),
        x_label: "f [Hz]",
        y_label: "|X(f)| [mm]",
        series: vec![
            Series::line("measured", "#999999", spectrum(&|k| mx[(k - first) as usize])),
            Series::line("calibrated model", "#d62728", spectrum(&|k| at(k, Channel::RotorX))).styled(Style::Dashed),
        ],
        equal_axes: false,
    }
    .write(&out.join("overlay-spectrum.svg"))?;
    Ok(())
}
