//! `rubsim compare DIR... [--json FILE]`: runs of one operating point side by side, passive
//! baselines first (docs/metrics.md "Comparing runs").

use std::path::PathBuf;

use crate::compare::{compare, Column};
use crate::failure::Failure;

/// Arguments of `rubsim compare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run directories, passive baselines first.
    #[arg(required = true, num_args = 1..)]
    dirs: Vec<PathBuf>,
    /// Where to write the comparison as JSON (default: LAST_DIR/comparison.json).
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Prints the comparison and writes it as JSON.
pub fn run(args: Args) -> Result<(), Failure> {
    let json = args.json.unwrap_or_else(|| args.dirs[args.dirs.len() - 1].join("comparison.json"));
    let inputs: Vec<&std::path::Path> = args.dirs.iter().map(PathBuf::as_path).collect();
    plant::files::check_output_file("--json", &json, &inputs).map_err(Failure::input)?;
    // The directories are the user's input: a missing, failed or foreign run is bad input.
    let columns = Column::read_all(&args.dirs).map_err(Failure::input)?;
    let comparison = compare(&columns);
    comparison.print();
    plant::files::write_json(&json, &comparison).map_err(anyhow::Error::from)?;
    println!("-> {}", json.display());
    Ok(())
}
