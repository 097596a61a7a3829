//! The strongest passive alternative to the active ring: the ring on a soft mount of stiffness k
//! and damping c per axis instead of the stiff one, searched over a grid at one operating point
//! and ranked by the paper's criteria against the stiff ring (docs/metrics.md "Baselines").
//! A mount whose ring leaves the ±stroke travel the actuated ring has is out of the running.

use std::path::{Path, PathBuf};

use plant::metrics::RunMetrics;
use plant::scenario::Scenario;
use serde::Serialize;

use crate::criteria::{Verdict, PAPER};
use crate::{parallel, run};

/// The grid: every stiffness with every damping.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountGrid {
    /// Mount stiffness per axis [N/m].
    pub stiffness: Vec<f64>,
    /// Mount damping per axis [N s/m].
    pub damping: Vec<f64>,
}

impl Default for MountGrid {
    /// Stiffness 1e4–1e6 N/m in 1-2-5 steps (at 17 N of steady contact force the ring of the
    /// softest moves 1.7 mm, beyond the travel; the stiffest approaches the stiff ring's
    /// backward whirl) × damping 200–5000 N s/m (0.2 to 10 times the critical damping of the
    /// 0.5 kg ring on 1e5 N/m).
    fn default() -> Self {
        Self { stiffness: vec![1e4, 2e4, 5e4, 1e5, 2e5, 5e5, 1e6], damping: vec![200.0, 500.0, 1000.0, 2000.0, 5000.0] }
    }
}

/// The `--set` arguments that put the ring on mount (k, c), and name the run after it.
pub fn mount_overrides(stiffness: f64, damping: f64) -> Vec<String> {
    vec![
        format!("ring.mount_stiffness={stiffness:?}"),
        format!("ring.mount_damping={damping:?}"),
        format!("name=\"soft mount {stiffness:e} N/m {damping:e} N s/m\""),
    ]
}

/// One mount of the grid and how it did.
#[derive(Debug, Clone, Serialize)]
pub struct MountPoint {
    /// k [N/m].
    pub stiffness: f64,
    /// c [N s/m].
    pub damping: f64,
    /// Its run directory.
    pub dir: PathBuf,
    /// Its metrics, if the run finished.
    pub metrics: Option<RunMetrics>,
    /// Why the run failed.
    pub error: Option<String>,
    /// Its verdict against the stiff ring.
    pub verdict: Option<Verdict>,
}

/// The search and its best mount.
#[derive(Debug, Clone, Serialize)]
pub struct MountSearch {
    /// The grid searched.
    pub grid: MountGrid,
    /// Every mount, stiffness-major.
    pub points: Vec<MountPoint>,
    /// Index of the best mount: a success with the largest combined reduction of peak force and
    /// steady deflection, else the largest within the travel; `None` if no mount stayed within it.
    pub best: Option<usize>,
}

impl MountSearch {
    /// The best mount, if any.
    pub fn best(&self) -> Option<&MountPoint> {
        self.best.map(|i| &self.points[i])
    }
}

/// Runs every mount of `grid` on the stiff-ring scenario `file` (with `overrides`) into
/// `out/k…-c…/`, judges each against the stiff ring's `baseline` metrics, and picks the best.
pub fn search(
    file: &Path,
    overrides: &[String],
    baseline: &RunMetrics,
    grid: &MountGrid,
    out: &Path,
    jobs: usize,
) -> MountSearch {
    let mounts: Vec<(f64, f64)> =
        grid.stiffness.iter().flat_map(|&k| grid.damping.iter().map(move |&c| (k, c))).collect();
    let decompositions = plant::timestepping::Decompositions::default();
    let points = parallel::map(jobs, &mounts, |&(k, c)| {
        let dir = out.join(format!("k{k:e}-c{c:e}"));
        let mut o = overrides.to_vec();
        o.extend(mount_overrides(k, c));
        let result = Scenario::load(file, &o)
            .map_err(anyhow::Error::from)
            .and_then(|s| run::run(&s, None, file, &dir, &decompositions).map(|m| (m, s.actuator.stroke)));
        match result {
            Ok((m, travel)) => MountPoint {
                stiffness: k,
                damping: c,
                dir,
                verdict: Some(PAPER.judge(baseline, &m, travel)),
                metrics: Some(m),
                error: None,
            },
            Err(e) => MountPoint {
                stiffness: k,
                damping: c,
                dir,
                metrics: None,
                error: Some(format!("{e:#}")),
                verdict: None,
            },
        }
    });
    let best = points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.verdict.filter(|v| v.within_travel).map(|v| (i, v.rank())))
        .max_by(|a, b| a.1 .0.cmp(&b.1 .0).then(a.1 .1.total_cmp(&b.1 .1)))
        .map(|(i, _)| i);
    MountSearch { grid: grid.clone(), points, best }
}

impl MountSearch {
    /// Prints the grid: per mount the first criterion missed (or ok) and the combined reduction.
    pub fn print(&self) {
        print!("{:>14}", "k \\ c [N s/m]");
        for c in &self.grid.damping {
            print!("{c:>16}");
        }
        println!();
        for (row, k) in self.grid.stiffness.iter().enumerate() {
            print!("{:>10.0e} N/m", k);
            for col in 0..self.grid.damping.len() {
                let p = &self.points[row * self.grid.damping.len() + col];
                let cell = match (&p.verdict, &p.error) {
                    (Some(v), _) => format!("{} {:.4}", v.summary(), v.reductions.combined),
                    (None, _) => "failed".into(),
                };
                let mark = if self.best == Some(row * self.grid.damping.len() + col) { "◀" } else { " " };
                print!("{cell:>15}{mark}");
            }
            println!();
        }
        match self.best() {
            Some(b) => println!(
                "best passive mount: k = {:e} N/m, c = {:e} N s/m -> {}",
                b.stiffness,
                b.damping,
                b.dir.display()
            ),
            None => println!("no mount of the grid kept the ring within its travel"),
        }
    }
}
