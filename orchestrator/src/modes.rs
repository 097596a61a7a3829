//! `rubsim modes`: damped modes of the rotor per speed, with the aux node free and pinned.

use anyhow::Context;
use plant::rig::{rotor_definition, rpm_to_rad_per_s};
use plant::rotor::ComplexRotor;
use plant::scenario::Scenario;
use serde::Serialize;

#[derive(Debug, Serialize)]
struct Mode {
    frequency_hz: f64,
    whirl: &'static str,
    damping_ratio: f64,
}

#[derive(Debug, Serialize)]
struct AtSpeed {
    rpm: f64,
    spin_hz: f64,
    modes: Vec<Mode>,
}

#[derive(Debug, Serialize)]
struct Report {
    scenario: String,
    max_hz: f64,
    free: Vec<AtSpeed>,
    pinned: Vec<AtSpeed>,
    pinned_node_z_m: f64,
}

fn modes_at(rotor: &ComplexRotor, speeds: &[f64], max_hz: f64) -> anyhow::Result<Vec<AtSpeed>> {
    speeds
        .iter()
        .map(|&rpm| {
            let modes = rotor
                .modes(rpm_to_rad_per_s(rpm))?
                .into_iter()
                .filter(|m| m.frequency_hz <= max_hz)
                .map(|m| Mode {
                    frequency_hz: m.frequency_hz,
                    whirl: if m.whirl > 0 { "forward" } else { "backward" },
                    damping_ratio: m.damping_ratio,
                })
                .collect();
            Ok(AtSpeed { rpm, spin_hz: rpm / 60.0, modes })
        })
        .collect()
}

/// Prints the modes as a table or JSON.
pub fn print(s: &Scenario, speeds: &[f64], max_hz: f64, json: bool) -> anyhow::Result<()> {
    let free_def = rotor_definition(s, Vec::new());
    let aux = free_def.disc(&s.ring.disc).context("ring disc")?.node;
    let pinned_def = rotor_definition(s, vec![aux]);
    let free = ComplexRotor::new(&free_def.assemble()?)?;
    let pinned = ComplexRotor::new(&pinned_def.assemble()?)?;
    let report = Report {
        scenario: s.name.clone(),
        max_hz,
        free: modes_at(&free, speeds, max_hz)?,
        pinned: modes_at(&pinned, speeds, max_hz)?,
        pinned_node_z_m: free_def.node_z(aux),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    for (title, list) in [("aux node free", &report.free), ("aux node pinned", &report.pinned)] {
        for at in list {
            println!("{title}, {} rpm (spin {:.3} Hz):", at.rpm, at.spin_hz);
            println!("  {:>12}  {:>9}  {:>8}", "f [Hz]", "whirl", "ζ [-]");
            for m in &at.modes {
                println!("  {:>12.4}  {:>9}  {:>8.5}", m.frequency_hz, m.whirl, m.damping_ratio);
            }
        }
    }
    Ok(())
}
