//! `rubsim calibrate SCENARIO --measured FILE --fit KEY=LO..HI … --out DIR`: fits scenario keys
//! to a measured run (docs/calibration.md); and `rubsim calibrate --synthesize RUN`, a
//! measurement made from a recorded run, to check what a calibration can recover.

use std::path::PathBuf;

use crate::calibrate::fit::Search;
use crate::calibrate::model::Fit;
use crate::calibrate::{calibrate, synthetic, Calibration};
use crate::failure::Failure;

/// Arguments of `rubsim calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file of the model (with --synthesize: a run directory instead).
    input: PathBuf,
    /// The measured run: a CSV with the columns of timeseries.csv (t_s, rotor_x_m, rotor_y_m
    /// required; ring_x_m and ring_y_m, encoder_angle_rad, contact_force_n used if there).
    #[arg(long, value_name = "FILE", required_unless_present = "synthesize")]
    measured: Option<PathBuf>,
    /// A fitted key and its range, `KEY=LO..HI[:log|:lin]` (any --set key, or sensor.delay [s]);
    /// a positive range of a decade or more is searched in the logarithm. Repeatable.
    #[arg(long = "fit", value_name = "KEY=LO..HI", required_unless_present = "synthesize")]
    fits: Vec<String>,
    /// Override a value of the scenario first: `KEY=VALUE`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// A time window of the sample-by-sample block, `T0..T1` [s]. Repeatable; default: the whole
    /// measured run.
    #[arg(long = "window", value_name = "T0..T1", value_parser = parse_window)]
    windows: Vec<(f64, f64)>,
    /// The steady window of the statistics block (synchronous whirl components, F_k's mean and
    /// RMS), `T0..T1` [s]; default: none.
    #[arg(long, value_name = "T0..T1", value_parser = parse_window)]
    steady: Option<(f64, f64)>,
    /// The position sensors' noise σ [m]; default: estimated from the measured run (with
    /// --synthesize: the noise added, default 2e-6).
    #[arg(long, value_name = "SIGMA")]
    noise: Option<f64>,
    /// CMA-ES generations of each search.
    #[arg(long, default_value_t = 20)]
    generations: usize,
    /// Searches, each with the next seed and twice the population of the one before; the best
    /// of all is polished.
    #[arg(long, default_value_t = 3)]
    searches: usize,
    /// Candidates a generation (default 4 + ⌊3 ln n⌋ for n fitted keys).
    #[arg(long)]
    population: Option<usize>,
    /// Seed of the search (with --synthesize: of the noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Levenberg–Marquardt iterations at most, after the search.
    #[arg(long, default_value_t = 10)]
    polish: usize,
    /// Runs at once (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory (with --synthesize: the measured file to write). A directory holding
    /// this calibration already is resumed.
    #[arg(long)]
    out: PathBuf,
    /// Replace what --out holds.
    #[arg(long)]
    force: bool,
    /// No progress lines on standard error.
    #[arg(long)]
    quiet: bool,
    /// Make a measured file from the run directory given instead of a scenario: its channels
    /// delayed by --delay and its positions with --noise added, seeded by --seed.
    #[arg(long)]
    synthesize: bool,
    /// With --synthesize: the sensors' delay [s].
    #[arg(long, default_value_t = 0.0, requires = "synthesize")]
    delay: f64,
}

/// `T0..T1` as two numbers.
fn parse_window(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once("..").ok_or("must be T0..T1 [s]")?;
    let number = |x: &str| x.trim().parse::<f64>().map_err(|_| format!("{x:?} is not a number"));
    Ok((number(a)?, number(b)?))
}

/// Calibrates, or synthesizes a measurement.
pub fn run(args: Args) -> Result<(), Failure> {
    if args.synthesize {
        return synthesize(&args);
    }
    let fits = args.fits.iter().map(|f| Fit::parse(f)).collect::<Result<Vec<_>, _>>().map_err(Failure::Input)?;
    let mut search = Search::defaults(fits.len());
    search.generations = args.generations;
    if !(1..=8).contains(&args.searches) {
        return Err(Failure::Input(format!("--searches {}: must be 1 … 8", args.searches)));
    }
    search.searches = args.searches;
    search.seed = args.seed;
    search.polish = args.polish;
    search.jobs = super::jobs(args.jobs)?;
    if let Some(p) = args.population {
        if !(2..=10_000).contains(&p) {
            return Err(Failure::Input(format!("--population {p}: must be 2 … 10000")));
        }
        search.population = p;
    }
    let c = Calibration {
        scenario: args.input.clone(),
        overrides: args.overrides.clone(),
        measured: args.measured.clone().expect("required without --synthesize"),
        fits,
        windows: args.windows.clone(),
        steady: args.steady,
        noise: args.noise,
        search,
        quiet: args.quiet,
    };
    crate::signals::watch_stop();
    let report = calibrate(&c, &args.out, args.force)?;
    println!(
        "calibrate: χ² {:.6e} over {} residuals (reduced {:.3}), {} runs now, {} kept from before, {:.1} s",
        report.chi2, report.residuals, report.reduced_chi2, report.runs, report.reused, report.wall_s
    );
    if !report.explained {
        println!(
            "  warning: the reduced χ² {:.3} is not 1 within the noise: a local minimum (more --searches), or a model or \
             noise that does not explain the measurement (docs/calibration.md \"Reading the result\")",
            report.reduced_chi2
        );
    }
    for f in &report.fitted {
        let sigma = f.sigma.map_or("unbounded".to_string(), |s| format!("± {s:.3e}"));
        let verdict = match &f.why {
            None => String::new(),
            Some(why) => format!("  not identifiable: {why}"),
        };
        println!("  {} = {:.6e} {sigma}{verdict}", f.key, f.value);
    }
    println!("-> {}", args.out.join("calibration.json").display());
    Ok(())
}

/// `--synthesize RUN --out FILE`.
fn synthesize(args: &Args) -> Result<(), Failure> {
    let noise = args.noise.unwrap_or(2e-6);
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(Failure::Input(format!("--noise {noise}: must be a finite number ≥ 0 [m]")));
    }
    if !(args.delay.is_finite() && args.delay >= 0.0) {
        return Err(Failure::Input(format!("--delay {}: must be a finite number ≥ 0 [s]", args.delay)));
    }
    plant::files::check_output_file("--out", &args.out, &[&args.input.join("timeseries.csv")])
        .map_err(Failure::input)?;
    let text = synthetic::synthesize(&args.input, noise, args.delay, args.seed).map_err(Failure::Input)?;
    plant::files::write_file(&args.out, text.as_bytes()).map_err(|e| Failure::Run(anyhow::anyhow!("{e}")))?;
    println!(
        "synthesized {} from {}: noise {noise} m on the positions, delay {} s, seed {}",
        args.out.display(),
        args.input.display(),
        args.delay,
        args.seed
    );
    Ok(())
}
