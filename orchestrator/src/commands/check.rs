//! `rubsim check SCENARIO [--print]`: validate a scenario without running it.

use super::ScenarioArgs;
use crate::failure::Failure;
use crate::setup;

/// Arguments of `rubsim check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Print the fully resolved scenario (defaults filled in) as TOML.
    #[arg(long)]
    print: bool,
}

/// Checks the scenario; prints its periods and steps, or the resolved file with `--print`.
pub fn run(args: Args) -> Result<(), Failure> {
    let s = args.scenario.load()?;
    if args.print {
        print!("{}", setup::resolved(&s)?.to_toml());
    } else {
        println!(
            "ok: `{}` ({:?}), {} controller periods of {} s, {} plant steps each",
            s.name,
            s.mode,
            s.periods(),
            s.timing.dt_controller,
            s.steps_per_period()
        );
    }
    Ok(())
}
