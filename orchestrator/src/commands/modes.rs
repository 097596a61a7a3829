//! `rubsim modes SCENARIO`: damped natural frequencies with whirl direction and damping ratio,
//! aux node free and pinned; `--plot` the Campbell diagram.

use std::path::PathBuf;

use anyhow::Context;

use super::ScenarioArgs;
use crate::failure::Failure;
use crate::modes::{campbell, print, CampbellRange};

/// Arguments of `rubsim modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Speeds [rpm], comma-separated (default: 0 and the scenario's speed).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    speeds: Vec<f64>,
    /// Highest frequency listed [Hz].
    #[arg(long, default_value_t = 1000.0, allow_negative_numbers = true)]
    max_hz: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also draw the Campbell diagram (0 to --max-rpm, frequencies up to 120 Hz) into this SVG file.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Highest spin speed of the Campbell diagram [rpm].
    #[arg(long, default_value_t = 3500.0, requires = "plot", allow_negative_numbers = true)]
    max_rpm: f64,
}

/// Prints the modes and draws the diagram.
pub fn run(args: Args) -> Result<(), Failure> {
    let s = args.scenario.load()?;
    if !(args.max_hz.is_finite() && args.max_hz > 0.0) {
        return Err(Failure::Input(format!("--max-hz = {}: must be a finite number > 0", args.max_hz)));
    }
    if let Some(bad) = args.speeds.iter().find(|v| !v.is_finite()) {
        return Err(Failure::Input(format!("--speeds contains {bad}: speeds must be finite rpm")));
    }
    let speeds = if args.speeds.is_empty() { vec![0.0, s.spin.speed_rpm] } else { args.speeds };
    if !(args.max_rpm.is_finite() && args.max_rpm > 0.0) {
        return Err(Failure::Input(format!("--max-rpm = {}: must be a finite number > 0", args.max_rpm)));
    }
    if let Some(path) = &args.plot {
        plant::files::check_output_file("--plot", path, &[&args.scenario.scenario]).map_err(Failure::input)?;
    }
    print(&s, &speeds, args.max_hz, args.json)?;
    if let Some(path) = args.plot {
        let range = CampbellRange { max_rpm: args.max_rpm, ..CampbellRange::default() };
        campbell(&s, &range)?.write(&path).with_context(|| format!("cannot write {}", path.display()))?;
        if !args.json {
            println!("-> {}", path.display());
        }
    }
    Ok(())
}
