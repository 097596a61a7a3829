//! `rubsim robustness --out DIR`: the robustness map, a shipped study (`--map`, default
//! `studies/robustness-map.toml`) run on the study engine (resumed when run again): the stiff
//! ring, the strongest soft mount of its grid on the whole map, and every controller, one table
//! each, and `DIR/robustness.json`.

use std::path::PathBuf;

use super::MapArgs;
use crate::failure::Failure;
use crate::map::{MapReport, MapStudy};
use crate::signals;
use crate::study::{self, Plan, Reporting};

/// Arguments of `rubsim robustness`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    map: MapArgs,
    /// Use this soft mount, `K,C` [N/m, N s/m], instead of searching the map study's grid.
    #[arg(long, value_delimiter = ',', value_name = "K,C", allow_negative_numbers = true,
          conflicts_with_all = ["mount_stiffness", "mount_damping"])]
    mount: Option<Vec<f64>>,
    /// Output directory: the study's points, study.csv, robustness.json. A directory holding
    /// this map already is resumed.
    #[arg(long)]
    out: PathBuf,
    /// Replace another study in the output directory.
    #[arg(long)]
    force: bool,
}

/// Runs the map and prints its tables.
pub fn run(args: Args) -> Result<(), Failure> {
    let mut configurations = args.map.configurations()?;
    match args.mount.as_deref() {
        None => {}
        Some(&[k, c]) => (configurations.stiffness, configurations.damping) = (Some(vec![k]), Some(vec![c])),
        Some(other) => {
            return Err(Failure::Input(format!(
                "--mount {other:?}: give the stiffness and the damping, `K,C` [N/m, N s/m]"
            )))
        }
    }
    let map = MapStudy::read(&args.map.map, &configurations)?;
    let plan = Plan::from_spec(map.spec.clone(), &map.dir)?;
    let jobs = super::jobs(args.map.jobs)?;
    println!("running {} points of `{}` on {jobs} jobs …", plan.points.len(), plan.spec.study.name);
    signals::watch_stop();
    let options = study::Options {
        jobs,
        shard: None,
        force: args.force,
        reporting: Reporting::detect(false),
        cosim: false,
        keep: study::Keep::All,
        controller: None,
    };
    let (results, table) = study::execute(&plan, &args.out, &options)?;
    study::write_figures(&table, &args.out)?;
    let least = plan.loaded.first().map_or(0.0, crate::map::buildable_stiffness);
    let report = MapReport::build(&table, &results.records, &map.modes, &plan.loaded, least)?;
    report.print();
    let path = args.out.join("robustness.json");
    plant::files::write_json(&path, &report).map_err(anyhow::Error::from)?;
    println!("-> {}", path.display());
    Ok(())
}
