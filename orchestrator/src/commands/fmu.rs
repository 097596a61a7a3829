//! `rubsim fmu SCENARIO --out plant.fmu`: the plant as an FMI 3.0 Co-Simulation FMU
//! (docs/fmu.md).

use std::path::PathBuf;

use super::ScenarioArgs;
use crate::failure::Failure;
use crate::fmu::{built_library, write_fmu};
use crate::setup;

/// Arguments of `rubsim fmu`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// The archive to write, e.g. plant.fmu.
    #[arg(long)]
    out: PathBuf,
}

/// Writes the archive.
pub fn run(args: Args) -> Result<(), Failure> {
    let s = args.scenario.load()?;
    plant::files::check_output_file("--out", &args.out, &[&args.scenario.scenario]).map_err(Failure::input)?;
    write_fmu(&s, &setup::resolved(&s)?.to_toml(), &built_library()?, &args.out)?;
    println!("-> {}", args.out.display());
    Ok(())
}
