//! `rubsim robustness`: the robustness map of the reference rig, F_u × μ as the study file
//! `studies/robustness-map.toml` gives them ({10, 20, 30, 40} N × {0.2, 0.3, 0.5}), for every configuration (stiff ring, soft mount, controllers), each
//! judged at every point by the paper's criteria against the stiff ring at that point, with its
//! reductions against every passive configuration beside (docs/metrics.md "Robustness map").

use std::path::{Path, PathBuf};

use plant::metrics::RunMetrics;
use plant::scenario::{Mode, Scenario};
use serde::Serialize;

use crate::criteria::{Criteria, Reductions, Verdict, PAPER};
use crate::study::StudyError;
use crate::{parallel, run};

/// The points of the map: every unbalance force with every friction coefficient.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Map {
    /// Unbalance forces F_u [N].
    pub forces: Vec<f64>,
    /// Friction coefficients μ [-].
    pub frictions: Vec<f64>,
}

impl Map {
    /// The map of a study file: its two conditions, `unbalance.force` and `contact.mu`, each a
    /// list of numbers (the map's one home is `studies/robustness-map.toml`).
    pub fn from_study(path: &Path) -> Result<Self, StudyError> {
        let (spec, _) = crate::study::spec::read(path)?;
        let mut forces = None;
        let mut frictions = None;
        for (i, v) in spec.vary.iter().enumerate().filter(|(_, v)| v.condition) {
            let numbers: Option<Vec<f64>> = v
                .values
                .as_ref()
                .and_then(|values| values.iter().map(|x| x.as_float().or(x.as_integer().map(|i| i as f64))).collect());
            let slot = match v.key.as_str() {
                "unbalance.force" => &mut forces,
                "contact.mu" => &mut frictions,
                other => {
                    return Err(StudyError::invalid(
                        format!("vary[{i}].key"),
                        format!("{other:?}"),
                        "the robustness map's conditions are unbalance.force and contact.mu",
                    ))
                }
            };
            *slot = Some(numbers.ok_or_else(|| {
                StudyError::invalid(
                    format!("vary[{i}].values"),
                    v.key.clone(),
                    "the map's conditions are lists of numbers",
                )
            })?);
        }
        match (forces, frictions) {
            (Some(forces), Some(frictions)) => Ok(Self { forces, frictions }),
            _ => Err(StudyError::invalid(
                "vary".into(),
                path.display().to_string(),
                "the map needs the conditions unbalance.force and contact.mu",
            )),
        }
    }

    /// Points of the map.
    pub fn points(&self) -> usize {
        self.forces.len() * self.frictions.len()
    }

    /// (F_u, μ) of point `p`, μ-major then F_u.
    fn point(&self, p: usize) -> (f64, f64) {
        (self.forces[p % self.forces.len()], self.frictions[p / self.forces.len()])
    }
}

/// One configuration: a scenario file with its own `--set` arguments.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Configuration {
    /// Name in tables and directory names.
    pub label: String,
    /// Scenario file.
    pub file: PathBuf,
    /// Its own overrides (a soft mount's stiffness and damping).
    pub overrides: Vec<String>,
}

impl Configuration {
    /// The configuration's scenario with `extra` overrides after its own.
    pub fn load(&self, extra: &[String]) -> Result<Scenario, plant::scenario::ScenarioError> {
        let mut o = self.overrides.clone();
        o.extend_from_slice(extra);
        Scenario::load(&self.file, &o)
    }

    /// A directory name for the label.
    pub fn slug(&self) -> String {
        self.label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '.' { c } else { '-' }).collect()
    }
}

/// A finished run of the map.
#[derive(Debug, Clone)]
pub struct Finished {
    /// Passive or active.
    pub mode: Mode,
    /// The ring's travel per axis [m].
    pub travel: f64,
    /// Its metrics.
    pub metrics: RunMetrics,
}

/// One configuration's runs over the map, μ-major then F_u, each finished or its error.
#[derive(Debug, Clone)]
pub struct MapRuns {
    /// The configuration.
    pub configuration: Configuration,
    /// Where each point ran.
    pub dirs: Vec<PathBuf>,
    /// Each point's outcome.
    pub outcomes: Vec<Result<Finished, String>>,
}

/// Runs every configuration at every point into `dir_of(configuration)/F…-mu…/` on `jobs`
/// threads, in process, all in one pool.
pub fn run_map(
    map: &Map,
    configurations: &[(Configuration, PathBuf)],
    overrides: &[String],
    jobs: usize,
) -> Vec<MapRuns> {
    let runs: Vec<(usize, usize, PathBuf)> = configurations
        .iter()
        .enumerate()
        .flat_map(|(c, (_, dir))| {
            (0..map.points()).map(move |p| {
                let (f, mu) = map.point(p);
                (c, p, dir.join(format!("F{f}-mu{mu}")))
            })
        })
        .collect();
    let decompositions = plant::timestepping::Decompositions::default();
    let mut outcomes = parallel::map(jobs, &runs, |(c, p, dir)| {
        let (f, mu) = map.point(*p);
        let mut o = overrides.to_vec();
        o.push(format!("unbalance.force={f:?}"));
        o.push(format!("contact.mu={mu:?}"));
        let config = &configurations[*c].0;
        config
            .load(&o)
            .map_err(anyhow::Error::from)
            .and_then(|s| {
                let controller = crate::setup::controller_config(&s)?;
                let metrics = run::run(&s, controller, &config.file, dir, &decompositions)?;
                Ok(Finished { mode: s.mode, travel: s.actuator.stroke, metrics })
            })
            .map_err(|e| format!("{e:#}"))
    })
    .into_iter();
    let mut dirs = runs.into_iter().map(|r| r.2);
    configurations
        .iter()
        .map(|(configuration, _)| MapRuns {
            configuration: configuration.clone(),
            dirs: dirs.by_ref().take(map.points()).collect(),
            outcomes: outcomes.by_ref().take(map.points()).collect(),
        })
        .collect()
}

impl MapRuns {
    /// The verdict at every point against the stiff ring's runs.
    pub fn verdicts(&self, stiff: &MapRuns) -> Vec<Option<Verdict>> {
        self.outcomes
            .iter()
            .zip(&stiff.outcomes)
            .map(|(own, base)| match (own, base) {
                (Ok(m), Ok(b)) => Some(PAPER.judge(&b.metrics, &m.metrics, m.travel)),
                _ => None,
            })
            .collect()
    }

    /// Points that meet every criterion against the stiff ring, and the mean combined reduction
    /// over the map (−∞ if a run failed): how a soft mount ranks on the whole map.
    pub fn score(&self, stiff: &MapRuns) -> (usize, f64) {
        let verdicts = self.verdicts(stiff);
        let passed = verdicts.iter().filter(|v| v.is_some_and(|v| v.success)).count();
        let combined = verdicts.iter().map(|v| v.map_or(f64::NEG_INFINITY, |v| v.reductions.combined)).sum::<f64>()
            / verdicts.len() as f64;
        (passed, combined)
    }
}

/// A configuration at one point of the map.
#[derive(Debug, Clone, Serialize)]
pub struct PointResult {
    /// F_u [N].
    pub unbalance_n: f64,
    /// μ [-].
    pub mu: f64,
    /// Run directory.
    pub dir: PathBuf,
    /// Metrics, if the run finished.
    pub metrics: Option<RunMetrics>,
    /// Why the run failed.
    pub error: Option<String>,
    /// The verdict against the first (stiff) configuration at this point.
    pub verdict: Option<Verdict>,
    /// Reductions against every passive configuration at this point, in configuration order
    /// (null against itself or a failed run).
    pub reductions: Vec<Option<Reductions>>,
}

/// One configuration over the map.
#[derive(Debug, Clone, Serialize)]
pub struct ConfigurationResult {
    /// The configuration.
    pub configuration: Configuration,
    /// Passive or active.
    pub mode: Mode,
    /// Every point, μ-major then F_u.
    pub points: Vec<PointResult>,
    /// Points that meet every criterion.
    pub passed: usize,
}

/// `robustness.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Robustness {
    /// The thresholds.
    pub criteria: Criteria,
    /// F_u values [N].
    pub forces: Vec<f64>,
    /// μ values [-].
    pub frictions: Vec<f64>,
    /// The configurations, the stiff ring first.
    pub configurations: Vec<ConfigurationResult>,
}

/// The map's tables from the runs of each configuration, the stiff ring first: verdicts against
/// it, reductions against every passive configuration.
pub fn assemble(map_points: &Map, maps: &[&MapRuns]) -> Robustness {
    let stiff = maps[0];
    let mode = |m: &MapRuns| m.outcomes.iter().find_map(|o| o.as_ref().ok().map(|f| f.mode));
    let passive: Vec<usize> = (0..maps.len()).filter(|&c| mode(maps[c]) == Some(Mode::Passive)).collect();
    let configurations = maps
        .iter()
        .enumerate()
        .map(|(c, map)| {
            let verdicts = map.verdicts(stiff);
            let points: Vec<PointResult> = (0..map_points.points())
                .map(|p| {
                    let (unbalance_n, mu) = map_points.point(p);
                    let own = map.outcomes[p].as_ref().ok();
                    let reductions = passive
                        .iter()
                        .map(|&b| match (maps[b].outcomes[p].as_ref(), own) {
                            (Ok(base), Some(m)) if b != c => Some(Reductions::of(&base.metrics, &m.metrics)),
                            _ => None,
                        })
                        .collect();
                    PointResult {
                        unbalance_n,
                        mu,
                        dir: map.dirs[p].clone(),
                        metrics: own.map(|f| f.metrics.clone()),
                        error: map.outcomes[p].as_ref().err().cloned(),
                        verdict: if c == 0 { None } else { verdicts[p] },
                        reductions,
                    }
                })
                .collect();
            let passed = points.iter().filter(|p| p.verdict.is_some_and(|v| v.success)).count();
            ConfigurationResult {
                configuration: map.configuration.clone(),
                mode: mode(map).unwrap_or(Mode::Active),
                points,
                passed,
            }
        })
        .collect();
    Robustness {
        criteria: PAPER,
        forces: map_points.forces.clone(),
        frictions: map_points.frictions.clone(),
        configurations,
    }
}

fn ratio(w: &plant::metrics::Whirl) -> String {
    w.ratio_to_spin.map_or("none".into(), |r| format!("{r:+.3}"))
}

impl Robustness {
    /// One table per configuration, then the points passed by each.
    pub fn print(&self) {
        let passive: Vec<&ConfigurationResult> =
            self.configurations.iter().filter(|c| c.mode == Mode::Passive).collect();
        for (c, config) in self.configurations.iter().enumerate() {
            println!("\n{} ({}, {})", config.configuration.label, config.mode, config.configuration.file.display());
            print!(
                "{:>4} {:>4} | {:>8} {:>8} {:>7} {:>8} {:>7} {:>6}",
                "F_u", "μ", "r_r/Ω", "r_N/Ω", "contact", "peak N", "defl mm", "ring"
            );
            for p in &passive {
                let short: String = p.configuration.label.chars().take(19).collect();
                print!(" | {:>23}", format!("vs {short}"));
            }
            println!(" | result");
            for point in &config.points {
                print!("{:>4} {:>4} | ", point.unbalance_n, point.mu);
                match &point.metrics {
                    None => print!("{:<48}", format!("failed: {}", point.error.as_deref().unwrap_or(""))),
                    Some(m) => print!(
                        "{:>8} {:>8} {:>7.3} {:>8.1} {:>7.3} {:>6.3}",
                        ratio(&m.whirl.rotor),
                        ratio(&m.whirl.contact),
                        m.contact.steady_contact_fraction.value,
                        m.contact.peak_force_n,
                        1e3 * m.deflection.shaft_steady_max_m.value,
                        1e3 * m.ring.ring_peak_axis_m
                    ),
                }
                for r in &point.reductions {
                    match r {
                        Some(r) => print!(" | ΔF {:>+7.1}% Δd {:>+7.1}%", -100.0 * r.force, -100.0 * r.deflection),
                        None => print!(" | {:>23}", "-"),
                    }
                }
                let result = match (c, &point.verdict) {
                    (0, _) => "baseline",
                    (_, Some(v)) => v.summary(),
                    (_, None) => "-",
                };
                println!(" | {result}");
            }
        }
        let summary: Vec<String> = self
            .configurations
            .iter()
            .skip(1)
            .map(|c| format!("{} {}/{}", c.configuration.label, c.passed, c.points.len()))
            .collect();
        println!(
            "\npoints passed (paper's criteria against {} at each point): {}",
            self.configurations.first().map_or("", |c| c.configuration.label.as_str()),
            summary.join(", ")
        );
    }
}

/// A soft mount's record over the whole map.
#[derive(Debug, Clone, Serialize)]
pub struct MountScore {
    /// k [N/m].
    pub stiffness: f64,
    /// c [N s/m].
    pub damping: f64,
    /// Points of the map it passes.
    pub passed: usize,
    /// Its mean combined reduction over the map [-].
    pub mean_combined_reduction: f64,
}

/// The map of the stiff ring, the strongest soft mount of `mounts` on the whole map, and the
/// controllers; with the score of every mount tried.
#[derive(Debug, Clone, Serialize)]
pub struct MapStudy {
    /// Every mount tried, in the grid's order.
    pub mounts: Vec<MountScore>,
    /// Index of the strongest: most points passed, then the largest mean combined reduction.
    pub best_mount: usize,
    /// The tables of the stiff ring, that mount and the controllers.
    pub map: Robustness,
}

/// Runs the map for the stiff ring `stiff`, every mount (k, c) on it and every active
/// configuration, all in one pool, into `out/stiff-ring`, `out/soft-mount/k…-c…` and
/// `out/LABEL`; keeps the strongest mount.
pub fn study(
    map: &Map,
    stiff: &Configuration,
    mounts: &[(f64, f64)],
    active: &[Configuration],
    overrides: &[String],
    out: &Path,
    jobs: usize,
) -> MapStudy {
    let mut all = vec![(stiff.clone(), out.join("stiff-ring"))];
    for &(k, c) in mounts {
        let configuration = Configuration {
            label: format!("soft mount {k:e}/{c:e}"),
            file: stiff.file.clone(),
            overrides: crate::soft_mount::mount_overrides(k, c),
        };
        all.push((configuration, out.join("soft-mount").join(format!("k{k:e}-c{c:e}"))));
    }
    all.extend(active.iter().map(|a| (a.clone(), out.join(a.slug()))));
    let maps = run_map(map, &all, overrides, jobs);
    let (stiff_map, rest) = maps.split_first().expect("the stiff ring is always run");
    let (mount_maps, active_maps) = rest.split_at(mounts.len());
    let scores: Vec<MountScore> = mounts
        .iter()
        .zip(mount_maps)
        .map(|(&(stiffness, damping), m)| {
            let (passed, mean_combined_reduction) = m.score(stiff_map);
            MountScore { stiffness, damping, passed, mean_combined_reduction }
        })
        .collect();
    let best_mount = (0..scores.len())
        .max_by(|&a, &b| {
            let (x, y) = (&scores[a], &scores[b]);
            x.passed.cmp(&y.passed).then(x.mean_combined_reduction.total_cmp(&y.mean_combined_reduction))
        })
        .unwrap_or(0);
    let mut chosen: Vec<&MapRuns> = vec![stiff_map];
    chosen.extend(mount_maps.get(best_mount));
    chosen.extend(active_maps.iter());
    MapStudy { mounts: scores, best_mount, map: assemble(map, &chosen) }
}

impl MapStudy {
    /// The mounts' scores, then the map's tables.
    pub fn print(&self) {
        if self.mounts.len() > 1 {
            println!("soft mounts on the whole map (points passed, mean combined reduction):");
            for (i, m) in self.mounts.iter().enumerate() {
                let mark = if i == self.best_mount { "  ◀ strongest" } else { "" };
                println!(
                    "  k {:>8.0e} N/m  c {:>6.0e} N s/m  {:>2}/{}  {:.4}{mark}",
                    m.stiffness,
                    m.damping,
                    m.passed,
                    self.map.forces.len() * self.map.frictions.len(),
                    m.mean_combined_reduction
                );
            }
        }
        self.map.print();
    }
}
