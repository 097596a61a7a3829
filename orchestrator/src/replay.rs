//! `rubsim replay` and `rubsim log`: read a sync log back, feed one side of the loop with the
//! other side's logged messages, and compare bit for bit.

use std::fs::File;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};

use crate::setup;
use anyhow::Context;
use controller::ControllerState;
use plant::rig::Rig;
use plant::scenario::Scenario;
use protocol::sync_log::{scenario_hash, LogError, LogReader, LogRecord};
use protocol::{ActuatorCommand, SensorFrame};

/// The first field where a replayed message differs from the logged one.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Period index.
    pub k: u64,
    /// t_k [s].
    pub t: f64,
    /// Field name.
    pub field: &'static str,
    /// Logged value.
    pub logged: f64,
    /// Replayed value.
    pub replayed: f64,
}

/// What a replay found.
#[derive(Debug)]
pub struct ReplayReport {
    /// Records compared.
    pub records: u64,
    /// The first divergence, if any.
    pub divergence: Option<Divergence>,
    /// Why reading stopped early (a truncated or corrupted log), if it did.
    pub log_error: Option<LogError>,
    /// Periods the recorded run planned.
    pub planned: u64,
}

fn frame_fields(f: &SensorFrame) -> [(&'static str, f64); 7] {
    [
        ("k", f.k as f64),
        ("t", f.t),
        ("rotor_x", f.rotor_x),
        ("rotor_y", f.rotor_y),
        ("ring_x", f.ring_x),
        ("ring_y", f.ring_y),
        ("encoder_angle", f.encoder_angle),
    ]
}

fn command_fields(c: &ActuatorCommand) -> [(&'static str, f64); 4] {
    [("k", c.k as f64), ("current_x", c.current_x), ("current_y", c.current_y), ("phase", c.phase as f64)]
}

/// The first field whose bits differ.
fn first_difference<const N: usize>(
    logged: [(&'static str, f64); N],
    replayed: [(&'static str, f64); N],
    k: u64,
    t: f64,
) -> Option<Divergence> {
    logged.iter().zip(replayed.iter()).find(|(a, b)| a.1.to_bits() != b.1.to_bits()).map(|(a, b)| Divergence {
        k,
        t,
        field: a.0,
        logged: a.1,
        replayed: b.1,
    })
}

/// The first field where `replayed` differs from the logged answer; none for a held record,
/// whose logged command is the one the plant held, not the controller's late answer.
fn compare_command(record: &LogRecord, replayed: &ActuatorCommand) -> Option<Divergence> {
    if record.held {
        return None;
    }
    first_difference(command_fields(&record.command), command_fields(replayed), record.frame.k, record.frame.t)
}

/// The log's reader and the path of the scenario it was recorded with: `scenario.toml` beside
/// it, checked against the header's hash.
pub fn recorded_scenario(log: &Path) -> anyhow::Result<(PathBuf, LogReader<BufReader<File>>)> {
    let file = plant::files::open_regular(log).with_context(|| format!("cannot open {}", log.display()))?;
    let reader = LogReader::new(BufReader::new(file)).with_context(|| format!("{}", log.display()))?;
    let scenario_path: PathBuf = log.with_file_name("scenario.toml");
    let text = plant::files::read_text(&scenario_path)
        .with_context(|| format!("cannot read the log's scenario {}", scenario_path.display()))?;
    if scenario_hash(&text) != reader.header.scenario_hash {
        anyhow::bail!(
            "{} is not the scenario {} was recorded with (hash differs)",
            scenario_path.display(),
            log.display()
        );
    }
    Ok((scenario_path, reader))
}

/// The log's records up to the first unreadable frame, and its scenario with `overrides`.
fn open(log: &Path, overrides: &[String]) -> anyhow::Result<(Scenario, LogReader<BufReader<File>>)> {
    let (scenario_path, reader) = recorded_scenario(log)?;
    Ok((Scenario::load(&scenario_path, overrides)?, reader))
}

fn replay(
    log: &Path,
    overrides: &[String],
    mut compare: impl FnMut(&Scenario, &LogRecord) -> anyhow::Result<Option<Divergence>>,
) -> anyhow::Result<ReplayReport> {
    let (s, mut reader) = open(log, overrides)?;
    let planned = reader.header.periods;
    let mut records = 0;
    loop {
        match reader.next_record() {
            Ok(Some(record)) => {
                records += 1;
                if let Some(d) = compare(&s, &record)? {
                    return Ok(ReplayReport { records, divergence: Some(d), log_error: None, planned });
                }
            }
            Ok(None) => return Ok(ReplayReport { records, divergence: None, log_error: None, planned }),
            Err(e) => return Ok(ReplayReport { records, divergence: None, log_error: Some(e), planned }),
        }
    }
}

/// Drives the plant of the log's scenario (with `overrides`) open loop with the logged commands
/// (u_{k−1} applied at t_k) and compares its sensor frames with the logged y_k.
pub fn replay_plant(log: &Path, overrides: &[String]) -> anyhow::Result<ReplayReport> {
    let mut rig: Option<Rig> = None;
    let mut previous = ActuatorCommand::default();
    replay(log, overrides, |s, record| {
        if rig.is_none() {
            rig = Some(Rig::from_scenario(s)?);
        }
        let rig = rig.as_mut().expect("built above");
        rig.apply(&previous);
        let frame = rig.sensor_frame(record.frame.k);
        let d = first_difference(frame_fields(&record.frame), frame_fields(&frame), record.frame.k, record.frame.t);
        rig.step_period()?;
        previous = record.command;
        Ok(d)
    })
}

/// Feeds the logged frames to the controller library configured by the log's scenario (with
/// `overrides`), and compares its commands with the logged u_k.
pub fn replay_controller_library(log: &Path, overrides: &[String]) -> anyhow::Result<ReplayReport> {
    let mut state = ControllerState::default();
    replay(log, overrides, |s, record| {
        let config = setup::controller_config(s)?.context("the log's scenario has no controller (a passive run)")?;
        let (next, command, _) = config.step(&state, &record.frame);
        state = next;
        Ok(compare_command(record, &command))
    })
}

/// Feeds the logged frames to a controller binary over the transport, as the plant would, and
/// compares its commands with the logged u_k.
pub fn replay_controller_binary(log: &Path, binary: &Path, overrides: &[String]) -> anyhow::Result<ReplayReport> {
    use protocol::ipc::{Hello, PlantEndpoint, Timeouts, WaitMode};
    let (s, _) = open(log, overrides)?;
    let config = setup::controller_config(&s)?.context("the log's scenario has no controller (a passive run)")?;
    let prefix = crate::cosim::run_prefix();
    let params = std::env::temp_dir().join(format!("{prefix}-controller.toml"));
    std::fs::write(
        &params,
        controller::ControllerFile { periods: s.periods(), config, custom: setup::controller_custom(&s) }.to_toml(),
    )?;
    use std::os::unix::process::CommandExt;
    // A group of its own: whatever the controller starts ends with it.
    let mut child = std::process::Command::new(binary)
        .args(["--service", &prefix, "--params", &params.display().to_string(), "--wait", "hybrid"])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .process_group(0)
        .spawn()
        .with_context(|| format!("cannot start {}", binary.display()))?;
    let group = child.id();
    let result = (|| {
        // A controller that ends before it greets is reported at once, not after the timeout.
        let alive = || match child.try_wait() {
            Ok(Some(status)) => Err(protocol::ipc::IpcError::Handshake(format!(
                "the controller {} ended ({status}) before it connected",
                binary.display()
            ))),
            _ => Ok(()),
        };
        let endpoint = PlantEndpoint::connect_while(
            &prefix,
            WaitMode::Hybrid,
            Timeouts::default(),
            &Hello::new(config.dt, s.periods()),
            alive,
        )?;
        replay(log, overrides, |_, record| {
            endpoint.send(record.frame)?;
            let command = endpoint.receive(record.frame.k, |c| c.k)?;
            Ok(compare_command(record, &command))
        })
    })();
    // SAFETY: killpg(2) on the group our own child leads has no memory effects.
    unsafe {
        libc::killpg(group as libc::pid_t, libc::SIGKILL);
    }
    let _ = child.wait();
    let _ = std::fs::remove_file(&params);
    let _ = protocol::ipc::cleanup_dead_nodes();
    result
}

/// Prints a replay's outcome; an error if it diverged or the log is damaged.
pub fn report(what: &str, r: &ReplayReport) -> anyhow::Result<()> {
    match (&r.divergence, &r.log_error) {
        (Some(d), _) => anyhow::bail!(
            "{what}: first divergence at k = {}, t = {} s, field `{}`: logged {:e} ({:#018x}), replayed {:e} ({:#018x})",
            d.k,
            d.t,
            d.field,
            d.logged,
            d.logged.to_bits(),
            d.replayed,
            d.replayed.to_bits()
        ),
        (None, Some(e)) => anyhow::bail!("{what}: the {} records before the damage agree bit for bit; then {e}", r.records),
        (None, None) => {
            let stopped = if r.records < r.planned {
                format!(" (the recorded run stopped after {} of its {} periods)", r.records, r.planned)
            } else {
                String::new()
            };
            println!("{what}: no divergence in {} records{stopped}", r.records);
            Ok(())
        }
    }
}

/// `rubsim log LOG --csv`: every record as a CSV row, then an error if the log is damaged.
pub fn export_csv(log: &Path, out: &mut dyn Write) -> anyhow::Result<()> {
    let file = plant::files::open_regular(log).with_context(|| format!("cannot open {}", log.display()))?;
    let mut reader = LogReader::new(BufReader::new(file)).with_context(|| format!("{}", log.display()))?;
    writeln!(
        out,
        "k,t_s,rotor_x_m,rotor_y_m,ring_x_m,ring_y_m,encoder_angle_rad,command_k,command_x_a,command_y_a,phase,held"
    )?;
    loop {
        match reader.next_record() {
            Ok(Some(r)) => {
                let (f, c) = (&r.frame, &r.command);
                writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{}",
                    f.k,
                    f.t,
                    f.rotor_x,
                    f.rotor_y,
                    f.ring_x,
                    f.ring_y,
                    f.encoder_angle,
                    c.k,
                    c.current_x,
                    c.current_y,
                    c.phase,
                    u8::from(r.held)
                )?;
            }
            Ok(None) => return Ok(()),
            Err(e) => return Err(e).with_context(|| format!("{}", log.display())),
        }
    }
}
