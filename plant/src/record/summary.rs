//! `summary.json`: what a run was, how it ended, its metrics (docs/metrics.md) and its effort;
//! written by the plant at the end of every run, or by the orchestrator from `timeseries.csv`
//! for a plant process that died.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::closed_loop::Sample;
use crate::link::Transport;
use crate::metrics::{Accumulator, MetricWindows, RunMetrics, TrackWindow};
use crate::pacing::RealtimeReport;
use crate::scenario::{Mode, Scenario};
use crate::timestepping::FreeFlightForm;

/// Solver effort and speed of a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Performance {
    /// Wall time of the loop [s].
    pub wall_s: f64,
    /// Simulated time reached [s].
    pub simulated_s: f64,
    /// simulated_s / wall_s.
    pub real_time_factor: f64,
    /// Plant steps taken.
    pub plant_steps: u64,
    /// Plant DOFs (reduced rotor and ring).
    pub plant_dofs: usize,
    /// FE DOFs of the rotor.
    pub rotor_fe_dofs: usize,
    /// Steps with an active law.
    pub steps_with_contact: u64,
    /// Most prox iterations in one step.
    pub max_contact_iterations: usize,
    /// Mean prox iterations per step with an active law.
    pub mean_contact_iterations: f64,
    /// Steps after which positions were projected.
    pub projections: u64,
    /// A controller in another process: what the exchange with it cost the plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transport: Option<Transport>,
    /// How the plant evaluated the free flight (modal, banded and dense DOFs); `None` in a
    /// summary the orchestrator wrote for a plant that died.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_flight: Option<FreeFlightForm>,
}

/// Whether a run reached its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Every period ran.
    Ok,
    /// The run stopped early; `error` says why.
    Failed,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// The scenario file given.
    pub scenario_file: String,
    /// Passive or active.
    pub mode: Mode,
    /// Where the controller ran: "in-process", or "two-process SERVICE_PREFIX".
    pub transport: String,
    /// Whether every period ran.
    pub status: RunStatus,
    /// Why the run failed.
    pub error: Option<String>,
    /// Unbalance onset [s].
    pub t_on: f64,
    /// End time [s].
    pub t_end: f64,
    /// ΔtS [s].
    pub dt_plant: f64,
    /// ΔtC [s].
    pub dt_controller: f64,
    /// Spin frequency at t_end [Hz].
    pub spin_hz: f64,
    /// The metrics of docs/metrics.md.
    #[serde(flatten)]
    pub metrics: RunMetrics,
    /// Speed and solver effort.
    pub performance: Performance,
    /// Who wrote the summary: `plant`, or `orchestrator` from `timeseries.csv` when the plant
    /// process died without writing one (then the solver statistics are unknown and 0).
    pub recorded_by: String,
    /// A real-time run's timing: lateness, wake-up error, misses, scheduling (docs/realtime.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime: Option<RealtimeReport>,
    /// The whirl along the run: consecutive windows of `metrics.whirl_window` from the onset,
    /// each with its spin (docs/metrics.md "Whirl along the run").
    #[serde(default)]
    pub whirl_track: Vec<TrackWindow>,
}

impl Summary {
    /// A run's summary: the scenario's figures, `error` (none: the run is ok), its metrics and
    /// effort, and who wrote it.
    pub(super) fn new(
        s: &Scenario,
        scenario_file: &Path,
        transport: &str,
        error: Option<String>,
        metrics: RunMetrics,
        performance: Performance,
        recorded_by: &str,
    ) -> Self {
        Summary {
            scenario: s.name.clone(),
            scenario_file: scenario_file.display().to_string(),
            mode: s.mode,
            transport: transport.into(),
            status: if error.is_none() { RunStatus::Ok } else { RunStatus::Failed },
            error,
            t_on: s.unbalance.t_on,
            t_end: s.timing.t_end,
            dt_plant: s.timing.dt_plant,
            dt_controller: s.timing.dt_controller,
            spin_hz: crate::rig::spin_schedule(s).omega(s.timing.t_end) / std::f64::consts::TAU,
            metrics,
            performance,
            recorded_by: recorded_by.into(),
            realtime: None,
            whirl_track: Vec::new(),
        }
    }

    /// The summary of a run whose plant process died before writing its own: the metrics of the
    /// `samples` it recorded (streamed, as the run's own accumulator takes them), status failed
    /// with `error`, solver statistics unknown (0).
    pub fn of_recorded(
        s: &Scenario,
        scenario_file: &Path,
        transport: &str,
        samples: impl IntoIterator<Item = Sample>,
        error: String,
        wall_s: f64,
    ) -> Self {
        let mut metrics = Accumulator::new(MetricWindows::of(s));
        let (mut periods, mut max_contact_iterations) = (0u64, 0);
        for sample in samples {
            metrics.push(&sample);
            periods += 1;
            max_contact_iterations = max_contact_iterations.max(sample.contact_iterations);
        }
        let simulated_s = periods as f64 * s.timing.dt_controller;
        let performance = Performance {
            wall_s,
            simulated_s,
            real_time_factor: simulated_s / wall_s,
            plant_steps: periods * s.steps_per_period(),
            plant_dofs: 0,
            rotor_fe_dofs: 0,
            steps_with_contact: 0,
            max_contact_iterations,
            mean_contact_iterations: 0.0,
            projections: 0,
            transport: None,
            free_flight: None,
        };
        let error = format!("{error} (summary written by the orchestrator from {periods} recorded periods)");
        let (metrics, whirl_track) = metrics.finish_with_track();
        let summary = Self::new(s, scenario_file, transport, Some(error), metrics, performance, "orchestrator");
        Self { whirl_track, ..summary }
    }

    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> std::io::Result<Self> {
        let path = dir.join("summary.json");
        let text = crate::files::read_regular(&path)?;
        serde_json::from_str(&text).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
    }
}
