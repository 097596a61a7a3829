//! The paper's experiment in one command, against the strongest passive alternative: the stiff
//! ring (the paper's passive run), the strongest soft mount of the map study's grid at the
//! reference point, every controller (plant and controller as two processes), the table with
//! every reduction against the stiff ring and the soft mount, the figures and the Campbell
//! diagram.

use std::path::{Path, PathBuf};

use anyhow::Context;
use plant::closed_loop::Sample;
use plant::files::write_json;
use plant::metrics::TrackWindow;
use plant::record::read_timeseries;
use plant::scenario::Scenario;

use crate::compare::{compare, Column};
use crate::cosim::{run_two_process, CosimOptions};
use crate::figures::{Chart, Series, Style};
use crate::in_process::run_scenario;
use crate::map::{paper_criterion, strongest};
use crate::study::{self, Plan, Reporting};
use crate::{modes, report, setup};

/// A directory name for a configuration's label.
fn slug(label: &str) -> String {
    label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '.' { c } else { '-' }).collect()
}

/// Line colours, one per configuration in order: stiff ring, soft mount, then the controllers.
const COLOURS: [&str; 6] = ["#c0392b", "#e67e22", "#2471a3", "#27ae60", "#8e44ad", "#7f8c8d"];

/// A run's recorded periods, as `timeseries.csv` holds them, for the figures.
struct Timeseries {
    samples: Vec<Sample>,
}

impl Timeseries {
    fn read(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join("timeseries.csv");
        Ok(Self { samples: read_timeseries(&path).with_context(|| format!("cannot read {}", path.display()))? })
    }

    /// f(sample) for the samples with t ∈ [from, to].
    fn pairs(&self, from: f64, to: f64, f: impl Fn(&Sample) -> (f64, f64)) -> Vec<(f64, f64)> {
        self.samples.iter().filter(|s| s.frame.t >= from && s.frame.t <= to).map(f).collect()
    }

    /// (spin speed [rpm], y(sample)) from the unbalance onset on, ordered by speed (the
    /// profile's speed is monotonic, so the order in time is kept within each speed).
    fn over_speed(&self, s: &Scenario, y: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
        let spin = plant::rig::spin_schedule(s);
        let mut points = self
            .pairs(s.unbalance.t_on, f64::INFINITY, |x| (spin.omega(x.frame.t) * 60.0 / std::f64::consts::TAU, y(x)));
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        points
    }

    /// The unwrapped polar angle of the rotor centre at the aux disc [revolutions] over
    /// t ∈ [from, to], starting at 0: its slope is the signed whirl frequency.
    fn whirl_angle(&self, from: f64, to: f64) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let (mut total, mut last) = (0.0, None::<f64>);
        for x in self.samples.iter().filter(|x| x.frame.t >= from && x.frame.t <= to) {
            let a = x.frame.rotor_y.atan2(x.frame.rotor_x);
            if let Some(prev) = last {
                let mut d = a - prev;
                d -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                total += d;
            }
            last = Some(a);
            out.push((x.frame.t, total / std::f64::consts::TAU));
        }
        out
    }
}

/// Time and F_k [N].
fn force(x: &Sample) -> (f64, f64) {
    (x.frame.t, x.contact_force)
}

/// Time and the largest shaft deflection [mm].
fn deflection(x: &Sample) -> (f64, f64) {
    (x.frame.t, 1e3 * x.shaft_deflection)
}

/// One configuration's run for the figures.
struct Curve {
    label: String,
    colour: &'static str,
    series: Timeseries,
}

/// A passive and an active scenario run over a speed profile (the paper's outlook).
pub struct SpeedPair {
    /// Name of the pair and of its directory and figures: "run-up", "coast-down".
    pub name: &'static str,
    /// The passive scenario.
    pub passive: PathBuf,
    /// The active scenario.
    pub active: PathBuf,
}

/// Runs the paper's experiment into `out`: `search`, the map study's stiff ring and soft-mount
/// grid at the reference point ([`crate::map::MapStudy::passive_at_reference`]), as a study in
/// `out/soft-mount` with its strongest mount by [`strongest`]; every controller (label, scenario
/// file, overrides) as two processes; the comparison and the figures; then the speed pairs with
/// their figures over spin speed.
pub fn paper(
    search: &Plan,
    controllers: &[(String, PathBuf, Vec<String>)],
    speed_pairs: &[SpeedPair],
    jobs: usize,
    out: &Path,
) -> anyhow::Result<()> {
    let (paper_name, stiff) = paper_criterion(&search.spec)?;
    let mounts = (0..search.spec.bases.len()).find(|&b| b != stiff).context("the map study has no soft-mount base")?;
    println!("searching {} soft mounts …", search.points.iter().filter(|p| p.base == mounts).count());
    let search_dir = out.join("soft-mount");
    let options = study::Options {
        jobs,
        shard: None,
        force: false,
        reporting: Reporting::detect(false),
        cosim: false,
        keep: study::Keep::All,
        controller: None,
    };
    let (results, table) = study::execute(search, &search_dir, &options)?;
    study::print_best(&table, 5, None)?;
    let best =
        strongest(&table, mounts, &paper_name).context("no soft mount of the grid kept the ring within its travel")?;
    let stiff_design = table.designs.iter().position(|d| d.base == search.spec.bases[stiff].label);
    let stiff_design = stiff_design.context("the stiff ring's design")?;
    let point_dir = |d: usize| -> anyhow::Result<PathBuf> {
        let p = table.designs[d].points[0];
        let record = results.records.iter().find(|r| r.index == p).context("every point of the search ran")?;
        Ok(search_dir.join(&record.dir))
    };
    let baseline = &search.loaded[table.designs[stiff_design].points[0]];
    let mut dirs: Vec<PathBuf> = vec![point_dir(stiff_design)?, point_dir(best)?];
    let mut labels = vec![table.designs[stiff_design].short_label(), table.designs[best].short_label()];
    // The strongest mount a ring can be built on (docs/metrics.md "Baselines"): the strongest of
    // all when it is stiff enough, else a column of its own beside the idealised one.
    let least = crate::map::buildable_stiffness(baseline);
    match crate::map::strongest_stiffer(&table, mounts, &paper_name, least) {
        Some(buildable) if buildable == best => labels[1].push_str(" (buildable)"),
        Some(buildable) => {
            labels[1].push_str(" (idealised)");
            dirs.push(point_dir(buildable)?);
            labels.push(crate::map::buildable_label(&table.designs[buildable]));
        }
        None => println!("no soft mount of {least:.3e} N/m or more stayed within its travel"),
    }
    // The controllers as the paper ran its own: plant and controller in two processes.
    let options = CosimOptions::lock_step(None, protocol::ipc::WaitMode::Hybrid, std::time::Duration::from_secs(5));
    for (label, file, overrides) in controllers {
        let s = setup::load(file, overrides)?;
        let controller = setup::controller_config(&s)?.context("an active scenario has a controller")?;
        let dir = out.join(slug(label));
        let metrics = run_two_process(&s, controller, file, &dir, &options)?;
        report::run_line(&s, &metrics, &dir);
        dirs.push(dir);
        labels.push(label.clone());
    }
    let mut columns = Column::read_all(&dirs)?;
    for (c, label) in columns.iter_mut().zip(&labels) {
        c.label = label.clone();
    }
    let comparison = compare(&columns);
    comparison.print();
    write_json(&out.join("comparison.json"), &comparison)?;
    println!("-> {}", out.join("comparison.json").display());
    let curves = dirs
        .iter()
        .zip(&labels)
        .zip(COLOURS.iter().cycle())
        .map(|((dir, label), &colour)| Ok(Curve { label: label.clone(), colour, series: Timeseries::read(dir)? }))
        .collect::<anyhow::Result<Vec<_>>>()?;
    figures(baseline, &curves, out)?;
    let campbell = out.join("fig5-campbell.svg");
    modes::campbell(baseline, &modes::CampbellRange::default())?.write(&campbell)?;
    println!("-> {}", campbell.display());
    for (i, pair) in speed_pairs.iter().enumerate() {
        speed_pair(pair, 6 + i, &search.spec.study.set, jobs, out)?;
    }
    Ok(())
}

/// Runs a speed pair into `out/NAME/{passive,active}` (in process) and draws its contact force
/// and largest deflection over spin speed as figure `number`.
fn speed_pair(pair: &SpeedPair, number: usize, overrides: &[String], jobs: usize, out: &Path) -> anyhow::Result<()> {
    let runs = [("passive", &pair.passive, COLOURS[0]), ("active", &pair.active, COLOURS[2])];
    let decompositions = plant::timestepping::Decompositions::default();
    let results = crate::parallel::map(jobs, &runs, |(role, file, _)| -> anyhow::Result<_> {
        let s = setup::load(file, overrides)?;
        let dir = out.join(pair.name).join(role);
        let metrics = run_scenario(&s, setup::controller_config(&s)?, file, &dir, &decompositions)?;
        report::run_line(&s, &metrics, &dir);
        let track = plant::record::Summary::read(&dir).context("the run's summary")?.whirl_track;
        Ok((s, Timeseries::read(&dir)?, track))
    });
    let (mut forces, mut deflections, mut whirls) = (Vec::new(), Vec::new(), Vec::new());
    for ((role, _, colour), result) in runs.iter().zip(results) {
        let (s, series, track) = result?;
        let label = format!("{role} ({})", s.name);
        forces.push(Series::line(label.clone(), colour, series.over_speed(&s, |x| x.contact_force)));
        deflections.push(Series::line(label.clone(), colour, series.over_speed(&s, |x| 1e3 * x.shaft_deflection)));
        // Each window of the track at its mean spin; none near rest or below the noise floor.
        let ratios = |orbit: fn(&TrackWindow) -> Option<f64>| -> Vec<(f64, f64)> {
            track.iter().filter_map(|w| Some((60.0 * w.spin_hz, orbit(w)?))).collect()
        };
        whirls
            .push(Series::line(format!("{label}, r_r"), colour, ratios(|w| w.rotor.ratio_to_spin)).styled(Style::Dots));
        let contact = ratios(|w| w.contact.ratio_to_spin);
        whirls.push(Series::line(format!("{label}, r_r − r_a"), colour, contact).styled(Style::Rings));
    }
    for (what, y_label, series) in [
        ("contact-force", "F_k [N]", forces),
        ("deflection", "largest shaft deflection [mm]", deflections),
        ("whirl", "whirl / spin [-]", whirls),
    ] {
        let name = format!("fig{number}-{}-{what}.svg", pair.name);
        let chart = Chart {
            title: format!("{}: {} over spin speed", pair.name, y_label.split(" [").next().unwrap_or(y_label)),
            x_label: "spin speed [rpm]",
            y_label,
            series,
            equal_axes: false,
        };
        chart.write(&out.join(&name)).with_context(|| format!("cannot write {name}"))?;
        println!("-> {}", out.join(name).display());
    }
    Ok(())
}

/// Figures 1–4: contact force, deflection, whirl angle, and each controller's orbits.
fn figures(s: &Scenario, curves: &[Curve], out: &Path) -> anyhow::Result<()> {
    let (t_on, t_end) = (s.unbalance.t_on, s.timing.t_end);
    let from = (t_on - 0.1).max(0.0);
    let spin_period = 60.0 / s.spin.speed_rpm.abs().max(1e-9);
    let last = (t_end - spin_period).max(from);
    let steady = (t_end - s.metrics.steady_window).max(from);
    let lines = |f: &dyn Fn(&Curve) -> Vec<(f64, f64)>| -> Vec<Series> {
        curves.iter().map(|c| Series::line(c.label.clone(), c.colour, f(c))).collect()
    };
    let mut whirl =
        vec![Series::line("spin (encoder)", "#999", spin_revolutions(s, steady, (steady + 0.5).min(t_end)))];
    whirl.extend(lines(&|c| c.series.whirl_angle(steady, (steady + 0.5).min(t_end))));
    let mut charts = vec![
        (
            "fig1-contact-force.svg".to_string(),
            Chart {
                title: "Contact force per controller period F_k".into(),
                x_label: "t [s]",
                y_label: "F_k [N]",
                series: lines(&|c| c.series.pairs(from, t_end, force)),
                equal_axes: false,
            },
        ),
        (
            "fig1b-contact-force-without-stiff-ring.svg".into(),
            Chart {
                title: "Contact force per controller period F_k, the stiff ring left out".into(),
                x_label: "t [s]",
                y_label: "F_k [N]",
                series: lines(&|c| c.series.pairs(from, t_end, force)).into_iter().skip(1).collect(),
                equal_axes: false,
            },
        ),
        (
            "fig2-shaft-deflection.svg".into(),
            Chart {
                title: "Largest lateral shaft deflection".into(),
                x_label: "t [s]",
                y_label: "max |r| along the shaft [mm]",
                series: lines(&|c| c.series.pairs(from, t_end, deflection)),
                equal_axes: false,
            },
        ),
        (
            "fig3-whirl.svg".into(),
            Chart {
                title: "Whirl of the rotor centre at the aux disc, first 0.5 s of the steady part (slope = whirl frequency)"
                    .into(),
                x_label: "t [s]",
                y_label: "polar angle of r_r, unwrapped [rev]",
                series: whirl,
                equal_axes: false,
            },
        ),
    ];
    for c in curves.iter().skip(2) {
        let name = format!("fig4-orbits-{}.svg", c.label.replace(|ch: char| !ch.is_ascii_alphanumeric(), "-"));
        charts.push((
            name,
            Chart {
                title: format!("{}: rotor centre and ring centre over the last spin period", c.label),
                x_label: "x [mm]",
                y_label: "y [mm]",
                series: vec![
                    Series::line(
                        "rotor r_r",
                        "#2471a3",
                        c.series.pairs(last, t_end, |x| (1e3 * x.frame.rotor_x, 1e3 * x.frame.rotor_y)),
                    ),
                    Series::line(
                        "ring r_a",
                        "#27ae60",
                        c.series.pairs(last, t_end, |x| (1e3 * x.frame.ring_x, 1e3 * x.frame.ring_y)),
                    ),
                ],
                equal_axes: true,
            },
        ));
    }
    for (name, chart) in charts {
        chart.write(&out.join(&name)).with_context(|| format!("cannot write {name}"))?;
        println!("-> {}", out.join(name).display());
    }
    Ok(())
}

/// Revolutions of the spin from `from`, for reference in the whirl figure.
fn spin_revolutions(s: &Scenario, from: f64, to: f64) -> Vec<(f64, f64)> {
    let spin = plant::rig::spin_schedule(s);
    let start = spin.angle(from);
    (0..=200)
        .map(|i| from + (to - from) * i as f64 / 200.0)
        .map(|t| (t, (spin.angle(t) - start) / std::f64::consts::TAU))
        .collect()
}
