//! `rubsim calibrate` (docs/calibration.md): fits scenario keys to a measured run, the second
//! half of the paper's method ("verified on the test rig and optimized again" on a model
//! brought in line with the rig). A measured CSV ([`measured`]), the model and its fitted keys
//! ([`model`]), the χ² of their difference ([`discrepancy`]), the search, polish and covariance
//! ([`fit`]), and what is written ([`output`]).

pub mod discrepancy;
pub mod fit;
pub mod measured;
pub mod model;
mod output;
pub mod synthetic;

use std::path::{Path, PathBuf};

use crate::failure::Failure;
use discrepancy::{estimate_noise, Discrepancy};
use fit::{Evaluator, Search};
use measured::{Channel, Measured};
use model::{Fit, Model};

/// A calibration's inputs; the command line's options.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The scenario file of the model.
    pub scenario: PathBuf,
    /// `--set` overrides applied to it first.
    pub overrides: Vec<String>,
    /// The measured run.
    pub measured: PathBuf,
    /// The fitted keys.
    pub fits: Vec<Fit>,
    /// Time windows of the sample-by-sample block [s]; none: the whole measured run.
    pub windows: Vec<(f64, f64)>,
    /// The steady window of the statistics block [s], if any.
    pub steady: Option<(f64, f64)>,
    /// The positions' noise σ [m]; none: estimated from the measured run.
    pub noise: Option<f64>,
    /// The search.
    pub search: Search,
    /// No progress lines on standard error.
    pub quiet: bool,
}

/// What `identity.json` holds: every input that changes the result. A directory holding the
/// same identity is resumed; another is refused.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Identity {
    version: String,
    scenario: String,
    scenario_crc: String,
    overrides: Vec<String>,
    measured: String,
    measured_crc: String,
    fits: Vec<String>,
    windows: Vec<(f64, f64)>,
    steady: Option<(f64, f64)>,
    noise: Option<f64>,
    generations: usize,
    searches: usize,
    population: usize,
    sigma: f64,
    seed: u64,
    polish: usize,
}

/// Smallest number of samples of a window.
const MIN_WINDOW_SAMPLES: u64 = 10;

/// A window [t0, t1] on the grid of `measured`, inside it (to one ΔtC past its end) and within the
/// scenario's run.
fn grid_window(
    flag: &str,
    (t0, t1): (f64, f64),
    measured: &measured::Resampled,
    dt: f64,
    periods: u64,
    file: &str,
) -> Result<(u64, u64), Failure> {
    if !(t0.is_finite() && t1.is_finite() && t0 < t1) {
        return Err(Failure::Input(format!("{flag} {t0}..{t1}: must be T0..T1 with finite T0 < T1")));
    }
    let (first, end) = (measured.first, measured.first + measured.len() as u64);
    let last = (end - 1) as f64 * dt;
    let round = |t: f64| (t * 1e9).round() / 1e9;
    let span = format!("{} … {} s", round(first as f64 * dt), round(last));
    // In seconds first, so that no window's end can overflow an index; a window that ends at
    // most one period past the last row (`0..0.4` of a run whose last row is at 0.3999 s) ends
    // there.
    if t0 < (first as f64 - 1e-9) * dt || t1 > last + dt * (1.0 + 1e-9) {
        return Err(Failure::Input(format!("--measured {file}: too short for {flag} {t0}..{t1}: it spans {span}")));
    }
    let a = ((t0 / dt) - 1e-9).ceil().max(0.0) as u64;
    let b = if t1 >= last { end } else { ((t1 / dt) + 1e-9).floor() as u64 + 1 };
    if b > periods {
        return Err(Failure::Input(format!(
            "{flag} {t0}..{t1}: ends after the scenario's run ({} s): raise timing.t_end",
            periods as f64 * dt
        )));
    }
    if b.saturating_sub(a) < MIN_WINDOW_SAMPLES {
        return Err(Failure::Input(format!(
            "{flag} {t0}..{t1}: holds {} samples of ΔtC = {dt} s, fewer than {MIN_WINDOW_SAMPLES}",
            b.saturating_sub(a)
        )));
    }
    Ok((a, b))
}

/// Checks the inputs, then fits into `out` (resumed when it holds this calibration), and writes
/// its results there.
pub fn calibrate(c: &Calibration, out: &Path, force: bool) -> Result<output::Report, Failure> {
    if let Some(sigma) = c.noise.filter(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Failure::Input(format!("--noise {sigma}: must be a finite number > 0 [m]")));
    }
    let model = Model::new(c.scenario.clone(), c.overrides.clone(), c.fits.clone()).map_err(Failure::Input)?;
    let scenario = model.scenario_at(&vec![0.5; model.fits.len()])?;
    let file = c.measured.display().to_string();
    let measured = Measured::read(&c.measured).map_err(Failure::input)?;
    let has = |ch: Channel| measured.channel(ch).is_some();
    if has(Channel::RingX) != has(Channel::RingY) {
        let missing = if has(Channel::RingX) { "ring_y_m" } else { "ring_x_m" };
        return Err(Failure::Input(format!("--measured {file}: line 1, column `{missing}`: the ring needs x and y")));
    }
    let dt = model.dt_controller;
    let resampled = measured.resample(dt);
    let periods = scenario.periods();
    let whole = (resampled.first as f64 * dt, (resampled.first + resampled.len() as u64 - 1) as f64 * dt);
    let given = if c.windows.is_empty() { vec![whole] } else { c.windows.clone() };
    let windows = given
        .iter()
        .map(|&w| grid_window("--window", w, &resampled, dt, periods, &file))
        .collect::<Result<Vec<_>, _>>()?;
    let steady = c.steady.map(|w| grid_window("--steady", w, &resampled, dt, periods, &file)).transpose()?;
    let noise: Vec<(Channel, f64)> = Channel::ALL
        .iter()
        .filter(|ch| ch.is_position())
        .filter_map(|&ch| measured.channel(ch).map(|x| (ch, c.noise.unwrap_or_else(|| estimate_noise(x)))))
        .collect();
    let discrepancy = Discrepancy { measured: resampled, dt_controller: dt, windows, steady, noise };
    let identity = Identity {
        version: env!("CARGO_PKG_VERSION").into(),
        scenario: c.scenario.display().to_string(),
        scenario_crc: model.scenario_crc(),
        overrides: c.overrides.clone(),
        measured: file.clone(),
        measured_crc: measured.crc.clone(),
        fits: c
            .fits
            .iter()
            .map(|f| format!("{}={:?}..{:?}:{}", f.key, f.low, f.high, if f.log { "log" } else { "lin" }))
            .collect(),
        windows: given,
        steady: c.steady,
        noise: c.noise,
        generations: c.search.generations,
        searches: c.search.searches,
        population: c.search.population,
        sigma: c.search.sigma,
        seed: c.search.seed,
        polish: c.search.polish,
    };
    let _lock = claim(out, &identity, force)?;
    let started = std::time::Instant::now();
    let mut evaluator = Evaluator::new(&model, &discrepancy, &out.join("evaluations.csv"))
        .map_err(|e| Failure::Run(anyhow::anyhow!("{}: {e}", out.join("evaluations.csv").display())))?;
    let quiet = c.quiet;
    let optimum = fit::fit(&mut evaluator, &c.search, |g| {
        if !quiet {
            eprintln!(
                "calibrate: search {}, generation {}: best χ² {:.6e}, σ {:.3e}",
                g.search + 1,
                g.generation + 1,
                g.best_chi2,
                g.sigma
            );
        }
    })?;
    let inputs = output::Inputs { model: &model, discrepancy: &discrepancy, calibration: c };
    let report =
        output::write(out, &inputs, &optimum, (evaluator.runs(), evaluator.reused), started.elapsed().as_secs_f64())?;
    Ok(report)
}

/// Claims `out` for this calibration: resumed if it holds the same identity, refused if it
/// holds another or anything else; `force` empties it first, whatever it holds.
fn claim(out: &Path, identity: &Identity, force: bool) -> Result<std::fs::File, Failure> {
    let lock = crate::rundir::lock(out).map_err(Failure::input)?;
    let path = out.join("identity.json");
    let held = plant::files::read_regular(&path).ok().and_then(|t| serde_json::from_str::<Identity>(&t).ok());
    let entries = crate::rundir::entries(out).map_err(|e| Failure::Input(format!("--out {}: {e}", out.display())))?;
    match held {
        _ if force || entries.is_empty() => {
            for entry in &entries {
                crate::rundir::remove(entry).map_err(|e| Failure::Input(format!("--out {}: {e}", entry.display())))?;
            }
        }
        Some(h) if h == *identity => return Ok(lock),
        Some(_) => {
            return Err(Failure::Input(format!(
                "--out {}: holds another calibration (other inputs); give --force to replace it",
                out.display()
            )))
        }
        None => {
            return Err(Failure::Input(format!(
                "--out {}: holds something other than a calibration; give --force to replace it",
                out.display()
            )))
        }
    }
    plant::files::write_json(&path, identity).map_err(|e| Failure::Run(anyhow::anyhow!("{e}")))?;
    Ok(lock)
}
