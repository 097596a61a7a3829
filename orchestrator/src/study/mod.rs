//! `rubsim study`: controller design by simulation (docs/studies.md). A study file names base
//! scenarios, the parameters to vary and what to judge; every point is checked before the first
//! run, run in a bounded pool (or one shard of it), kept in its own run directory, and gathered
//! into one table, the designs ranked and their Pareto front.

pub(crate) mod cma;
mod error;
pub mod execute;
mod figures;
mod judge;
pub mod optimise;
mod outcome;
mod plan;
mod points;
mod progress;
mod report;
mod results;
mod shard;
pub mod spec;
mod table;

pub use error::StudyError;
pub use execute::{execute, write_results, Keep, Options};
pub use figures::write_figures;
pub use optimise::{optimise, Generation};
pub use outcome::{Cell, Outcome, Status};
pub use plan::{describe, Plan};
pub(crate) use points::SplitMix64;
pub use points::{expand, literal, Point};
pub use progress::Reporting;
pub use report::print_best;
pub use results::{merge, StudyResults, Timing};
pub use shard::Shard;
pub use spec::{
    Aggregate, Base, Criterion, Figures, Goal, Heatmap, Kind, Objective, Optimise, Optimiser, Spacing, Spec, Vary,
};
pub use table::{Design, Table};
