//! `rubsim log DIR/sync.log --csv [--out FILE]`: export a sync log.

use std::path::PathBuf;

use super::check_log;
use crate::failure::Failure;
use crate::replay::export_csv;

/// Arguments of `rubsim log`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The sync.log.
    log: PathBuf,
    /// As CSV (the only format so far).
    #[arg(long, required = true)]
    csv: bool,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Writes the log's records as CSV.
pub fn run(args: Args) -> Result<(), Failure> {
    check_log(&args.log)?;
    match args.out {
        Some(path) => {
            plant::files::check_output_file("--out", &path, &[&args.log]).map_err(Failure::input)?;
            let file =
                std::fs::File::create(&path).map_err(|e| Failure::Input(format!("--out {}: {e}", path.display())))?;
            export_csv(&args.log, &mut std::io::BufWriter::new(file))?;
        }
        None => export_csv(&args.log, &mut std::io::stdout().lock())?,
    }
    Ok(())
}
