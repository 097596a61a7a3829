//! `rubsim run`: simulate, stream the time series, summarise.

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use controller::{ControllerConfig, ControllerState};
use plant::metrics::{compute, MetricWindows, RunMetrics};
use plant::rig::Rig;
use plant::run::{run_closed_loop, RunError, Sample};
use plant::scenario::Scenario;
use protocol::ActuatorCommand;
use serde::Serialize;

use crate::output::{open_sync_log, write_json, TimeseriesWriter};
use protocol::sync_log::LogRecord;

#[derive(Debug, Serialize)]
struct Performance {
    wall_s: f64,
    simulated_s: f64,
    real_time_factor: f64,
    plant_steps: u64,
    plant_dofs: usize,
    rotor_fe_dofs: usize,
    steps_with_contact: u64,
    max_contact_iterations: usize,
    mean_contact_iterations: f64,
    projections: u64,
}

#[derive(Debug, Serialize)]
struct Summary<'a> {
    scenario: &'a str,
    scenario_file: String,
    mode: plant::scenario::Mode,
    status: &'static str,
    error: Option<String>,
    t_on: f64,
    t_end: f64,
    dt_plant: f64,
    dt_controller: f64,
    spin_hz: f64,
    #[serde(flatten)]
    metrics: RunMetrics,
    performance: Performance,
}

/// Runs a scenario into `out`, with the controller in this process if there is one; the files
/// hold everything recorded even if the run fails.
pub fn run(
    s: &Scenario,
    controller: Option<ControllerConfig>,
    scenario_file: &Path,
    out: &Path,
) -> anyhow::Result<RunMetrics> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create output directory {}", out.display()))?;
    let mut rig = Rig::new(s).context("cannot build the rig")?;
    let mut csv = TimeseriesWriter::create(&out.join("timeseries.csv")).context("cannot create timeseries.csv")?;
    let mut log = open_sync_log(s, out)?;
    let mut samples: Vec<Sample> = Vec::with_capacity(s.periods() as usize);
    let start = Instant::now();
    let mut state = ControllerState::default();
    let mut control = |frame: &protocol::SensorFrame| match &controller {
        Some(config) => {
            let (next, command, _) = config.step(&state, frame);
            state = next;
            command
        }
        None => ActuatorCommand { k: frame.k, ..Default::default() },
    };
    let result = run_closed_loop(&mut rig, s.periods(), &mut control, |sample| {
        samples.push(*sample);
        log.append(&LogRecord { frame: sample.frame, command: sample.command })?;
        csv.write(sample)
    });
    let wall_s = start.elapsed().as_secs_f64();
    csv.finish().context("cannot write timeseries.csv")?;
    let stats = rig.integrator.statistics();
    let simulated_s = samples.len() as f64 * s.timing.dt_controller;
    let spin_hz = rig.integrator.spin().omega(s.timing.t_end) / std::f64::consts::TAU;
    let windows = MetricWindows {
        t_on: s.unbalance.t_on,
        t_end: s.timing.t_end,
        steady_window: s.metrics.steady_window,
        contact_threshold: s.metrics.contact_threshold,
        whirl_noise_floor: s.metrics.whirl_noise_floor,
        spin_hz,
    };
    let summary = Summary {
        scenario: &s.name,
        scenario_file: scenario_file.display().to_string(),
        mode: s.mode,
        status: if result.is_ok() { "ok" } else { "failed" },
        error: result.as_ref().err().map(|e| e.to_string()),
        t_on: s.unbalance.t_on,
        t_end: s.timing.t_end,
        dt_plant: s.timing.dt_plant,
        dt_controller: s.timing.dt_controller,
        spin_hz,
        metrics: compute(&samples, &windows),
        performance: Performance {
            wall_s,
            simulated_s,
            real_time_factor: simulated_s / wall_s,
            plant_steps: stats.steps,
            plant_dofs: rig.integrator.q().len(),
            rotor_fe_dofs: rig.rotor.dofs(),
            steps_with_contact: stats.steps_with_laws,
            max_contact_iterations: stats.max_iterations,
            mean_contact_iterations: stats.iterations as f64 / stats.steps_with_laws.max(1) as f64,
            projections: stats.projections,
        },
    };
    write_json(&out.join("summary.json"), &summary)?;
    match result {
        Ok(()) => Ok(summary.metrics),
        Err(RunError::Step(e)) => {
            Err(anyhow::Error::new(e).context(format!("run failed; records kept in {}", out.display())))
        }
        Err(RunError::Record(e)) => Err(anyhow::Error::new(e).context("cannot write timeseries.csv")),
    }
}

/// The one-line report of a finished run.
pub fn report(s: &Scenario, m: &RunMetrics, out: &Path) {
    println!(
                "{} ({:?}): whirl {} {:+.3} Hz ({:+.4}× spin), peak F_k {:.1} N, RMS {:.1} N, steady shaft deflection {:.3} mm \
                 -> {}",
        s.name,
        s.mode,
        m.whirl.direction,
        m.whirl.frequency_hz,
        m.whirl.ratio_to_spin.unwrap_or(f64::NAN),
        m.contact.peak_force_n,
        m.contact.rms_force_n,
        m.deflection.shaft_steady_max_m * 1e3,
        out.display()
    );
}
