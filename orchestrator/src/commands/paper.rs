//! `rubsim paper --out DIR`: the paper's experiment against every baseline (the stiff ring and
//! the strongest soft mount of the map study's grid), the controllers as two processes, the
//! table, the figures and the Campbell diagram, then the run-up and coast-down pairs.

use std::path::PathBuf;

use plant::scenario::Mode;

use super::MapArgs;
use crate::failure::Failure;
use crate::map::MapStudy;
use crate::paper::{paper, SpeedPair};
use crate::study::Plan;
use crate::{rundir, setup, signals};

/// Arguments of `rubsim paper`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    map: MapArgs,
    /// Replace an earlier experiment in the output directory.
    #[arg(long)]
    force: bool,
    /// The run-up pair, passive and active scenario (the paper's outlook: a resonance passed).
    #[arg(long, num_args = 2, value_names = ["PASSIVE", "ACTIVE"],
          default_values = ["scenarios/run-up-passive.toml", "scenarios/run-up-active.toml"])]
    run_up: Vec<PathBuf>,
    /// The coast-down pair, passive and active scenario.
    #[arg(long, num_args = 2, value_names = ["PASSIVE", "ACTIVE"],
          default_values = ["scenarios/coast-down-passive.toml", "scenarios/coast-down-active.toml"])]
    coast_down: Vec<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// Checks every input, then runs the experiment into `--out`.
pub fn run(args: Args) -> Result<(), Failure> {
    let map = MapStudy::read(&args.map.map, &args.map.configurations()?)?;
    let search = Plan::from_spec(map.passive_at_reference(), &map.dir)?;
    let controllers = map.active();
    for (_, file, overrides) in &controllers {
        setup::load(file, overrides)?;
    }
    let jobs = super::jobs(args.map.jobs)?;
    let mut pairs = Vec::new();
    for (name, files) in [("run-up", args.run_up), ("coast-down", args.coast_down)] {
        for (file, mode) in files.iter().zip([Mode::Passive, Mode::Active]) {
            if setup::load(file, &map.spec.study.set)?.mode != mode {
                return Err(Failure::Input(format!("--{name} {}: must be a {mode} scenario", file.display())));
            }
        }
        pairs.push(SpeedPair { name, passive: files[0].clone(), active: files[1].clone() });
    }
    let _claim = rundir::claim(&args.out, args.force).map_err(Failure::input)?;
    signals::watch_stop();
    paper(&search, &controllers, &pairs, jobs, &args.out)?;
    Ok(())
}
