//! The fit (docs/calibration.md "The fit"): the studies' CMA-ES over the fitted keys' unit
//! cube, ranking candidates by χ²; then Levenberg–Marquardt from the best, on central-difference
//! Jacobians of the residuals; then the covariance (JᵀJ)⁻¹ scaled by the reduced χ² at the
//! optimum, its correlations, and which keys the run cannot tell.

use std::collections::BTreeMap;
use std::io::Write;

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::discrepancy::{chi2, Discrepancy};
use super::model::Model;
use crate::study::cma::{default_population, Cma};

/// How the fit searches; every field has a default (docs/calibration.md "Options").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Search {
    /// CMA-ES generations of each search [-]. Default 20.
    pub generations: usize,
    /// Searches, each from the middle of the cube with its own seed (seed, seed + 1, …) and
    /// twice the population of the one before (IPOP-CMA-ES, Auger and Hansen 2005); the best of
    /// all is polished [-]. Default 3: a rub's χ² has local minima.
    pub searches: usize,
    /// Candidates a generation [-]. Default 4 + ⌊3 ln n⌋.
    pub population: usize,
    /// Initial step size in the unit cube [-]. Default 0.25.
    pub sigma: f64,
    /// Seed of the search [-]. Default 1.
    pub seed: u64,
    /// Levenberg–Marquardt iterations at most [-]. Default 10.
    pub polish: usize,
    /// Runs at once [-]. Default: the machine's cores.
    pub jobs: usize,
}

impl Search {
    /// The defaults for `n` fitted keys.
    pub fn defaults(n: usize) -> Self {
        Self {
            generations: 20,
            searches: 3,
            population: default_population(n),
            sigma: 0.25,
            seed: 1,
            polish: 10,
            jobs: crate::parallel::default_jobs(),
        }
    }
}

/// Step of the central differences in the unit cube [-].
const STEP: f64 = 1e-3;
/// A standard deviation of more than this fraction of its range: the run does not bound the key.
const UNBOUNDED: f64 = 0.25;

/// The evaluations of a fit, the search's kept in `evaluations.csv` (one line per candidate:
/// the bits of its coordinates and of its χ²), so that a fit run again takes them instead of
/// running them.
pub struct Evaluator<'a> {
    model: &'a Model,
    discrepancy: &'a Discrepancy,
    kept: BTreeMap<Vec<u64>, u64>,
    log: std::fs::File,
    /// Runs made now (the search's new candidates, the polish and the Jacobians).
    runs: std::sync::atomic::AtomicUsize,
    /// Evaluations taken from the file.
    pub reused: usize,
}

impl<'a> Evaluator<'a> {
    /// The evaluator whose kept evaluations are in `path` (created if missing).
    pub fn new(model: &'a Model, discrepancy: &'a Discrepancy, path: &std::path::Path) -> std::io::Result<Self> {
        let mut kept = BTreeMap::new();
        if path.is_file() {
            // Whole lines only, n + 1 fields of 16 hex digits: a line cut by a crash is dropped.
            let n = model.fits.len();
            for line in plant::files::read_text(path)?.split_inclusive('\n') {
                let Some(line) = line.strip_suffix('\n') else { continue };
                let fields: Vec<&str> = line.split(',').collect();
                if fields.len() != n + 1 || fields.iter().any(|f| f.len() != 16) {
                    continue;
                }
                let bits: Option<Vec<u64>> = fields.iter().map(|w| u64::from_str_radix(w, 16).ok()).collect();
                if let Some((chi, u)) = bits.as_ref().and_then(|b| b.split_last()) {
                    kept.insert(u.to_vec(), *chi);
                }
            }
        }
        let log = std::fs::OpenOptions::new().create(true).append(true).open(path)?;
        Ok(Self { model, discrepancy, kept, log, runs: Default::default(), reused: 0 })
    }

    /// The residuals at `u`, or `None` where the run failed.
    pub fn residuals(&self, u: &[f64]) -> Option<Vec<f64>> {
        self.runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let sim = self.model.simulate(u, self.discrepancy.periods_needed()).ok()?;
        (sim.samples.len() as u64 >= self.discrepancy.periods_needed())
            .then(|| self.discrepancy.residuals(&sim, self.model.delay_at(u)))
    }

    /// χ² of each candidate (∞ where its run failed), kept ones from the file, the others run
    /// `jobs` at once and appended to it in candidate order.
    pub fn chi2_all(&mut self, candidates: &[Vec<f64>], jobs: usize) -> std::io::Result<Vec<f64>> {
        let key = |u: &[f64]| u.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        let missing: Vec<Vec<f64>> = candidates.iter().filter(|u| !self.kept.contains_key(&key(u))).cloned().collect();
        let this = &*self;
        // A failed run, or a non-finite χ², ranks last.
        let values = crate::parallel::map(jobs, &missing, |u| {
            this.residuals(u).map(|r| chi2(&r)).filter(|c| c.is_finite()).unwrap_or(f64::INFINITY)
        });
        for (u, chi) in missing.iter().zip(&values) {
            let mut line: Vec<String> = key(u).iter().map(|b| format!("{b:016x}")).collect();
            line.push(format!("{:016x}", chi.to_bits()));
            writeln!(self.log, "{}", line.join(","))?;
            self.kept.insert(key(u), chi.to_bits());
        }
        self.log.flush()?;
        self.reused += candidates.len() - missing.len();
        Ok(candidates.iter().map(|u| f64::from_bits(self.kept[&key(u)])).collect())
    }

    /// Runs made so far.
    pub fn runs(&self) -> usize {
        self.runs.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Central-difference Jacobian of the residuals at `u` (one-sided at a face of the cube),
    /// its columns computed `jobs` at once; `None` if a run failed.
    pub fn jacobian(&self, u: &[f64], jobs: usize) -> Option<DMatrix<f64>> {
        let n = u.len();
        let points: Vec<(usize, f64, f64)> = (0..n)
            .map(|i| {
                let (lo, hi) = ((u[i] - STEP).max(0.0), (u[i] + STEP).min(1.0));
                (i, lo, hi)
            })
            .collect();
        let columns = crate::parallel::map(jobs, &points, |&(i, lo, hi)| {
            let at = |x: f64| {
                let mut v = u.to_vec();
                v[i] = x;
                self.residuals(&v)
            };
            let (a, b) = (at(lo)?, at(hi)?);
            Some(a.iter().zip(&b).map(|(a, b)| (b - a) / (hi - lo)).collect::<Vec<f64>>())
        });
        let m = self.discrepancy.len();
        let mut j = DMatrix::zeros(m, n);
        for (i, column) in columns.into_iter().enumerate() {
            let column = column?;
            j.set_column(i, &DVector::from_vec(column));
        }
        Some(j)
    }
}

/// One generation of a search, for `convergence.csv`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Generation {
    /// The search, from 0.
    pub search: usize,
    /// Generation number in it, from 0.
    pub generation: usize,
    /// Smallest χ² so far.
    pub best_chi2: f64,
    /// The step size σ after it.
    pub sigma: f64,
}

/// Where the fit ended and what it knows there.
#[derive(Debug, Clone)]
pub struct Optimum {
    /// Coordinates in the unit cube.
    pub u: Vec<f64>,
    /// χ² there.
    pub chi2: f64,
    /// Standard deviation of each coordinate (∞: not bounded by the run): the curvature's and
    /// the spread's together.
    pub sigma_u: Vec<f64>,
    /// The part of it from the curvature of χ², s² (JᵀJ)⁺.
    pub sigma_curvature: Vec<f64>,
    /// The part of it from the spread of the polished optima that fit alike.
    pub sigma_spread: Vec<f64>,
    /// Polished optima that fit alike, the best included.
    pub alike: usize,
    /// χ² of each search's polished best.
    pub polished: Vec<f64>,
    /// Correlation matrix of the coordinates (NaN where a σ is ∞).
    pub correlation: DMatrix<f64>,
    /// Norm of each Jacobian column, relative to the largest.
    pub sensitivity: Vec<f64>,
    /// Residuals m.
    pub residuals: usize,
    /// The search's generations.
    pub history: Vec<Generation>,
    /// Levenberg–Marquardt steps taken.
    pub polish_steps: usize,
}

impl Optimum {
    /// Whether the run bounds coordinate `i`, and if not, why.
    pub fn identifiable(&self, i: usize) -> Result<(), String> {
        if self.sensitivity[i] < 1e-9 {
            return Err("the run does not depend on it (its residuals do not move)".into());
        }
        if !self.sigma_u[i].is_finite() {
            return Err("a combination of it with other keys leaves the run unchanged".into());
        }
        if self.sigma_u[i] > UNBOUNDED {
            return Err(format!(
                "its standard deviation is {:.0} % of its range (more than {:.0} %)",
                100.0 * self.sigma_u[i],
                100.0 * UNBOUNDED
            ));
        }
        Ok(())
    }
}

/// Ranks χ² values, smallest first, ties (and ∞) by index.
fn ranking(values: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    order
}

/// Levenberg–Marquardt in the unit cube from `u`, on central-difference Jacobians; returns
/// the point, its residuals and χ², and the steps taken.
fn polish(evaluator: &Evaluator, u: Vec<f64>, search: &Search) -> anyhow::Result<(Vec<f64>, Vec<f64>, f64, usize)> {
    let n = u.len();
    let mut u = u;
    let mut r =
        evaluator.residuals(&u).ok_or_else(|| anyhow::anyhow!("the best candidate's run failed when run again"))?;
    let mut chi = chi2(&r);
    let (mut lambda, mut steps) = (1e-3, 0);
    for _ in 0..search.polish {
        crate::signals::check("the calibration's polish")?;
        let Some(j) = evaluator.jacobian(&u, search.jobs) else { break };
        let a = j.transpose() * &j;
        let g = j.transpose() * DVector::from_column_slice(&r);
        let mut accepted = false;
        for _ in 0..6 {
            let mut damped = a.clone();
            for i in 0..n {
                damped[(i, i)] += lambda * a[(i, i)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 4.0;
                continue;
            };
            let next: Vec<f64> = u.iter().zip(step.iter()).map(|(x, d)| (x + d).clamp(0.0, 1.0)).collect();
            if let Some(r_next) = evaluator.residuals(&next) {
                let chi_next = chi2(&r_next);
                if chi_next < chi {
                    let gain = (chi - chi_next) / chi.max(f64::MIN_POSITIVE);
                    (u, r, chi) = (next, r_next, chi_next);
                    lambda = (lambda / 3.0).max(1e-9);
                    accepted = gain > 1e-10;
                    steps += 1;
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    Ok((u, r, chi, steps))
}

/// The searches, the polish of each one's best, and the covariance at the best polished point.
/// The polished points whose χ² is within n + 2√(2n) of the best (fits the data cannot tell
/// apart) add their spread about it to the curvature's variance: the χ² of a non-smooth model
/// is rough at that scale, so its curvature alone understates how far an optimum can lie.
/// `progress` is told each generation.
pub fn fit(
    evaluator: &mut Evaluator,
    search: &Search,
    mut progress: impl FnMut(&Generation),
) -> anyhow::Result<Optimum> {
    let n = evaluator.model.fits.len();
    let middle = vec![0.5; n];
    let start = evaluator.chi2_all(std::slice::from_ref(&middle), 1)?[0];
    let mut history = Vec::new();
    let mut bests = Vec::new();
    for restart in 0..search.searches.max(1) {
        let population = search.population.max(2) << restart.min(8);
        let mut cma = Cma::new(&middle, search.sigma, population, search.seed.wrapping_add(restart as u64));
        let (mut best_u, mut best_chi) = (middle.clone(), start);
        for generation in 0..search.generations {
            crate::signals::check("the calibration's search")?;
            let candidates = cma.ask();
            let values = evaluator.chi2_all(&candidates, search.jobs)?;
            let order = ranking(&values);
            if values[order[0]] < best_chi {
                (best_u, best_chi) = (candidates[order[0]].clone(), values[order[0]]);
            }
            cma.tell(&order);
            let g = Generation { search: restart, generation, best_chi2: best_chi, sigma: cma.sigma() };
            progress(&g);
            history.push(g);
        }
        bests.push((best_u, best_chi));
    }
    anyhow::ensure!(
        bests.iter().any(|(_, chi)| chi.is_finite()),
        "every run of the search failed: the fitted ranges admit no run"
    );
    let mut polished = Vec::new();
    for (u, chi) in bests.into_iter().filter(|(_, chi)| chi.is_finite()) {
        let (u, r, chi_polished, steps) = polish(evaluator, u, search)?;
        debug_assert!(chi_polished <= chi, "the polish never raises χ²");
        polished.push((u, r, chi_polished, steps));
    }
    let best = (0..polished.len()).min_by(|&a, &b| polished[a].2.total_cmp(&polished[b].2)).expect("one search");
    let (u, r, chi, polish_steps) = polished[best].clone();
    let j = evaluator
        .jacobian(&u, search.jobs)
        .ok_or_else(|| anyhow::anyhow!("a run of the Jacobian at the optimum failed"))?;
    let m = r.len();
    let (sigma_curvature, correlation, sensitivity) = covariance(&j, chi / (m.saturating_sub(n).max(1)) as f64);
    let alike = chi + n as f64 + 2.0 * (2.0 * n as f64).sqrt();
    let others: Vec<&Vec<f64>> = polished.iter().filter(|p| p.2 <= alike).map(|p| &p.0).collect();
    let sigma_spread: Vec<f64> = (0..n)
        .map(|i| (others.iter().map(|v| (v[i] - u[i]).powi(2)).sum::<f64>() / others.len() as f64).sqrt())
        .collect();
    let sigma_u = sigma_curvature.iter().zip(&sigma_spread).map(|(c, s)| (c * c + s * s).sqrt()).collect();
    Ok(Optimum {
        u,
        chi2: chi,
        sigma_u,
        sigma_curvature,
        sigma_spread,
        alike: others.len(),
        polished: polished.iter().map(|p| p.2).collect(),
        correlation,
        sensitivity,
        residuals: m,
        history,
        polish_steps,
    })
}

/// Standard deviations, correlations and relative sensitivities from the Jacobian `j` of the
/// residuals and the variance factor `s2`: C = s2 (JᵀJ)⁺, directions of JᵀJ with an
/// eigenvalue below 1e-12 of the largest taken as unbounded.
fn covariance(j: &DMatrix<f64>, s2: f64) -> (Vec<f64>, DMatrix<f64>, Vec<f64>) {
    let n = j.ncols();
    let norms: Vec<f64> = (0..n).map(|i| j.column(i).norm()).collect();
    let largest = norms.iter().cloned().fold(0.0, f64::max);
    let sensitivity: Vec<f64> = norms.iter().map(|x| if largest > 0.0 { x / largest } else { 0.0 }).collect();
    let eigen = SymmetricEigen::new(j.transpose() * j);
    let top = eigen.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let mut c = DMatrix::zeros(n, n);
    let mut unbounded = vec![false; n];
    for (e, v) in eigen.eigenvalues.iter().zip(eigen.eigenvectors.column_iter()) {
        if *e > 1e-12 * top && *e > 0.0 {
            c += v * v.transpose() * (s2 / e);
        } else {
            for i in 0..n {
                unbounded[i] |= v[i].abs() > 1e-3;
            }
        }
    }
    let sigma: Vec<f64> =
        (0..n).map(|i| if unbounded[i] { f64::INFINITY } else { c[(i, i)].max(0.0).sqrt() }).collect();
    let correlation = DMatrix::from_fn(n, n, |a, b| {
        if sigma[a].is_finite() && sigma[b].is_finite() && sigma[a] > 0.0 && sigma[b] > 0.0 {
            c[(a, b)] / (sigma[a] * sigma[b])
        } else if a == b {
            1.0
        } else {
            f64::NAN
        }
    });
    (sigma, correlation, sensitivity)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear model y = J u + noise: the covariance is s² (JᵀJ)⁻¹ exactly, and a column of
    /// zeros is unbounded.
    #[test]
    fn the_covariance_of_a_linear_model_is_its_closed_form() {
        let j = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 1.0, 0.0, 2.0]);
        let (sigma, corr, _) = covariance(&j, 2.0);
        let inv = (j.transpose() * &j).try_inverse().unwrap() * 2.0;
        assert!((sigma[0] - inv[(0, 0)].sqrt()).abs() < 1e-12 && (sigma[1] - inv[(1, 1)].sqrt()).abs() < 1e-12);
        let rho = inv[(0, 1)] / (inv[(0, 0)] * inv[(1, 1)]).sqrt();
        assert!((corr[(0, 1)] - rho).abs() < 1e-12);
        let flat = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 2.0, 0.0, 3.0, 0.0]);
        let (sigma, _, sensitivity) = covariance(&flat, 1.0);
        assert!(sigma[0].is_finite() && sigma[1].is_infinite());
        assert_eq!(sensitivity[1], 0.0);
    }
}
