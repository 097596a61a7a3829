//! The run's files: `timeseries.csv` written row by row, `summary.json` at the end.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use plant::run::Sample;
use plant::scenario::Scenario;
use protocol::sync_log::{scenario_hash, LogHeader, LogWriter};
use protocol::PROTOCOL_VERSION;
use rubsim_orchestrator::setup;

/// Column header of `timeseries.csv`, units in the names. Row k: state at t_k, force over
/// [t_k, t_k + ΔtC].
/// The actuator columns are zero for a passive ring; `phase` is the controller's (0 inactive,
/// 1 approach, 2 contact) and `command_*` is u_k, applied from t_{k+1}.
pub const CSV_HEADER: &str =
    "t_s,rotor_x_m,rotor_y_m,ring_x_m,ring_y_m,shaft_max_deflection_m,contact_force_n,stop_force_n,\
encoder_angle_rad,coil_current_x_a,coil_current_y_a,command_x_a,command_y_a,phase,contact_iterations";

/// Writes samples as CSV rows; floats in shortest round-trip form, so two identical runs give
/// identical files.
pub struct TimeseriesWriter {
    out: BufWriter<File>,
}

impl TimeseriesWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{CSV_HEADER}")?;
        Ok(Self { out })
    }

    /// Appends one row.
    pub fn write(&mut self, s: &Sample) -> std::io::Result<()> {
        let f = &s.frame;
        let c = &s.command;
        writeln!(
            self.out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            f.t,
            f.rotor_x,
            f.rotor_y,
            f.ring_x,
            f.ring_y,
            s.shaft_deflection,
            s.contact_force,
            s.stop_force,
            f.encoder_angle,
            s.coil_current[0],
            s.coil_current[1],
            c.current_x,
            c.current_y,
            c.phase,
            s.contact_iterations
        )
    }

    /// Flushes what was written.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Writes the resolved scenario to `DIR/scenario.toml` and opens `DIR/sync.log` with a header
/// that carries that text's hash, so a replay can check it has the scenario the log was made with.
pub fn open_sync_log(s: &Scenario, dir: &Path) -> anyhow::Result<LogWriter<BufWriter<File>>> {
    let text = setup::resolved(s)?.to_toml();
    std::fs::write(dir.join("scenario.toml"), &text)?;
    let header = LogHeader {
        protocol_version: PROTOCOL_VERSION,
        scenario_hash: scenario_hash(&text),
        dt_controller: s.timing.dt_controller,
        steps_per_period: s.steps_per_period(),
    };
    Ok(LogWriter::new(BufWriter::new(File::create(dir.join("sync.log"))?), &header)?)
}

/// Writes pretty JSON.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n")?;
    Ok(())
}
