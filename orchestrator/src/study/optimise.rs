//! `[optimise]` (docs/studies.md): the optimised entries searched by CMA-ES, one generation of
//! designs a batch over the pool. Each generation's designs are judged with the study's
//! criteria and ranked by its ranking (points passed, then the objectives); that ranking is what
//! the optimiser learns from. A restart replays the search from the seed: the finished points
//! are found again by their descriptions, so a study killed at any moment resumes to the same
//! result.

use std::path::Path;

use serde::Serialize;

use super::cma::{default_population, Cma};
use super::execute::{claim, run_plan, run_points, Identity, Options};
use super::points::at;
use super::results::StudyResults;
use super::spec::{Spacing, Spec};
use super::table::Table;
use super::{Plan, StudyError};
use crate::figures::{Chart, Series, Style};

/// A value of an entry's range as a fraction of it, in its spacing (the optimiser's unit cube).
fn fraction(range: [f64; 2], spacing: Spacing, x: f64) -> f64 {
    let [low, high] = range;
    match spacing {
        Spacing::Linear => (x - low) / (high - low),
        Spacing::Log => (x / low).ln() / (high / low).ln(),
    }
}

/// One generation of the search, for the convergence table and figure.
#[derive(Debug, Clone, Serialize)]
pub struct Generation {
    /// Its index, from 0.
    pub generation: usize,
    /// The step size σ it was drawn with, in the unit cube.
    pub sigma: f64,
    /// Points passed by its best design.
    pub best_passed: usize,
    /// The first objective of its best design (none: no objective, or not a number).
    pub best_objective: Option<f64>,
    /// The median of the first objective over its designs that have it.
    pub median_objective: Option<f64>,
    /// Its best design's index in the table.
    pub best_design: usize,
    /// The search distribution's mean after it, one value per optimised entry.
    pub mean: Vec<f64>,
}

/// Runs the optimisation `template` describes into `out` (its bases and conditions; the drawn
/// rows are the optimiser's): generation after generation, every design judged at every
/// condition; writes `convergence.csv` and `convergence.svg`.
pub fn optimise(
    template: &Plan,
    out: &Path,
    options: &Options,
) -> Result<(StudyResults, Table, Vec<Generation>), StudyError> {
    let spec = &template.spec;
    let o = spec.optimise.expect("an optimisation study");
    let entries = spec.optimised();
    let start: Vec<f64> = entries
        .iter()
        .map(|&v| {
            let e = &spec.vary[v];
            let range = e.range.expect("optimised entries have a range");
            e.start.map_or(0.5, |x| fraction(range, e.spacing, x))
        })
        .collect();
    let lambda = o.population.unwrap_or_else(|| default_population(entries.len()));
    // A point of the unit cube as the entries' values.
    let values = |u: &[f64]| -> Vec<f64> {
        entries
            .iter()
            .zip(u)
            .map(|(&v, &f)| at(spec.vary[v].range.expect("checked"), spec.vary[v].spacing, f))
            .collect()
    };
    let label = &spec.bases[(0..spec.bases.len()).find(|&b| spec.applies(entries[0], b)).expect("checked")].label;
    run_points(options, |runner| {
        let _lock = crate::rundir::lock(out)?;
        claim(out, &Identity::of(template, options), options.force)?;
        let mut cma = Cma::new(&start, o.sigma, lambda, o.seed);
        let mut plan = template.clone();
        let mut history = Vec::new();
        let mut last = None;
        for g in 0..o.generations {
            let sigma = cma.sigma();
            let candidates = cma.ask();
            let mut drawn = plan.spec.drawn.clone();
            drawn.extend(candidates.iter().map(|u| values(u)));
            let earlier = if g == 0 { 0 } else { plan.points.len() };
            plan = plan.with_drawn(drawn)?;
            let name = format!("{} generation {}/{} (σ {sigma:.3})", spec.study.name, g + 1, o.generations);
            let (results, table) = run_plan(&plan, out, options, runner, earlier, &name)?;
            // The designs of the optimised base in order of their rows: this generation's last.
            let ours: Vec<usize> = (0..table.designs.len()).filter(|&d| table.designs[d].base == *label).collect();
            let generation = &ours[g * lambda..(g + 1) * lambda];
            let ranking: Vec<usize> =
                table.ranking().into_iter().filter_map(|d| generation.iter().position(|&e| e == d)).collect();
            cma.tell(&ranking);
            let mut objectives: Vec<f64> =
                generation.iter().filter_map(|&d| table.designs[d].objectives.first().copied().flatten()).collect();
            objectives.sort_by(f64::total_cmp);
            let best = generation[ranking[0]];
            history.push(Generation {
                generation: g,
                sigma,
                best_passed: table.designs[best].passed,
                best_objective: table.designs[best].objectives.first().copied().flatten(),
                median_objective: (!objectives.is_empty()).then(|| objectives[objectives.len() / 2]),
                best_design: best,
                mean: values(&cma.mean()),
            });
            last = Some((results, table));
        }
        write_convergence(spec, &history, out)?;
        let (results, table) = last.expect("at least one generation");
        Ok((results, table, history))
    })
}

/// `convergence.csv` and `convergence.svg`: each generation's best and median first objective.
fn write_convergence(spec: &Spec, history: &[Generation], out: &Path) -> Result<(), StudyError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |e: std::io::Error| StudyError::Write { path: path.clone(), message: e.to_string() }
    };
    let mut csv = String::from("generation,sigma,best_passed,best_objective,median_objective,best_design");
    for v in spec.optimised() {
        csv.push_str(&format!(",mean {}", spec.vary[v].key));
    }
    csv.push('\n');
    let cell = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:?}"));
    for h in history {
        csv.push_str(&format!(
            "{},{:?},{},{},{},{}",
            h.generation,
            h.sigma,
            h.best_passed,
            cell(h.best_objective),
            cell(h.median_objective),
            h.best_design
        ));
        for x in &h.mean {
            csv.push_str(&format!(",{x:?}"));
        }
        csv.push('\n');
    }
    let path = out.join("convergence.csv");
    plant::files::write_file(&path, csv.as_bytes()).map_err(io(&path))?;
    let Some(objective) = spec.objectives.first() else { return Ok(()) };
    let points = |pick: fn(&Generation) -> Option<f64>| -> Vec<(f64, f64)> {
        history.iter().filter_map(|h| Some(((h.generation + 1) as f64, pick(h)?))).collect()
    };
    let passed: Vec<(f64, f64)> = history.iter().map(|h| ((h.generation + 1) as f64, h.best_passed as f64)).collect();
    let chart = Chart {
        title: format!("{}: {} per generation (CMA-ES)", spec.study.name, objective.metric),
        x_label: "generation",
        y_label: &objective.metric,
        series: vec![
            Series::line("best design", "#1f77b4", points(|h| h.best_objective)),
            Series::line("median design", "#ff7f0e", points(|h| h.median_objective)).styled(Style::Dashed),
        ],
        equal_axes: false,
    };
    let path = out.join("convergence.svg");
    chart.write(&path).map_err(io(&path))?;
    let chart = Chart {
        title: format!("{}: points passed by each generation's best design", spec.study.name),
        x_label: "generation",
        y_label: "points passed",
        series: vec![Series::line("best design", "#2ca02c", passed).styled(Style::Dots)],
        equal_axes: false,
    };
    let path = out.join("convergence-passed.svg");
    chart.write(&path).map_err(io(&path))
}
