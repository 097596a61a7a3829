//! CMA-ES with ask and tell, after Hansen, "The CMA Evolution Strategy: A Tutorial" (2016):
//! the (μ/μ_w, λ) strategy with its default parameters (Table 1), cumulative step-size
//! adaptation and the rank-one and rank-μ updates of the covariance. It searches the unit cube
//! [0, 1]ⁿ through a reflection at its faces, so any candidate is a point inside.
//!
//! Only the ranking of a generation enters the update, not the values: a study ranks its designs
//! by the points they pass and then its objectives (docs/studies.md), and that ranking is what
//! the optimiser is told. The generator is the study's SplitMix64 with Box–Muller normals: the
//! same seed and rankings give the same search.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::points::SplitMix64;

/// The state of a search.
#[derive(Debug, Clone)]
pub struct Cma {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    covariance: DMatrix<f64>,
    basis: DMatrix<f64>,
    scales: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    generation: usize,
    rng: SplitMix64,
    /// The last generation asked: the steps y_k = B D z_k of each candidate.
    steps: Vec<DVector<f64>>,
}

/// The default population λ = 4 + ⌊3 ln n⌋.
pub fn default_population(n: usize) -> usize {
    4 + (3.0 * (n as f64).ln()).floor() as usize
}

/// x reflected into [0, 1] at the faces: the triangle wave of period 2.
pub fn reflect(x: f64) -> f64 {
    let r = x.rem_euclid(2.0);
    if r > 1.0 {
        2.0 - r
    } else {
        r
    }
}

impl Cma {
    /// A search from `start` (in the unit cube) with step size `sigma` and `lambda` candidates a
    /// generation.
    pub fn new(start: &[f64], sigma: f64, lambda: usize, seed: u64) -> Self {
        let n = start.len();
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu).map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self {
            n,
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean: DVector::from_column_slice(start),
            sigma,
            covariance: DMatrix::identity(n, n),
            basis: DMatrix::identity(n, n),
            scales: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            rng: SplitMix64(seed),
            steps: Vec::new(),
        }
    }

    /// A standard normal number.
    fn normal(&mut self) -> f64 {
        self.rng.normal()
    }

    /// The next generation's λ candidates, each inside the unit cube.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        self.steps = (0..self.lambda)
            .map(|_| {
                let z = DVector::from_iterator(self.n, (0..self.n).map(|_| self.normal()));
                &self.basis * z.component_mul(&self.scales)
            })
            .collect();
        self.steps.iter().map(|y| (&self.mean + y * self.sigma).iter().map(|&x| reflect(x)).collect()).collect()
    }

    /// Tells the ranking of the candidates last asked, best first (indices into `ask`'s list).
    pub fn tell(&mut self, ranking: &[usize]) {
        let n = self.n;
        let mut y_w = DVector::zeros(n);
        for (w, &k) in self.weights.iter().zip(ranking) {
            y_w += &self.steps[k] * *w;
        }
        self.mean += &y_w * self.sigma;
        let inverse_root = &self.basis * DMatrix::from_diagonal(&self.scales.map(|d| 1.0 / d)) * self.basis.transpose();
        self.p_sigma = &self.p_sigma * (1.0 - self.c_sigma)
            + inverse_root * &y_w * (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        let g = (self.generation + 1) as f64;
        let norm = self.p_sigma.norm() / (1.0 - (1.0 - self.c_sigma).powf(2.0 * g)).sqrt();
        let h_sigma = if norm < (1.4 + 2.0 / (n as f64 + 1.0)) * self.chi_n { 1.0 } else { 0.0 };
        self.p_c = &self.p_c * (1.0 - self.c_c) + &y_w * (h_sigma * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt());
        let mut rank_mu = DMatrix::zeros(n, n);
        for (w, &k) in self.weights.iter().zip(ranking) {
            rank_mu += &self.steps[k] * self.steps[k].transpose() * *w;
        }
        let keep = 1.0 - self.c_1 - self.c_mu + (1.0 - h_sigma) * self.c_1 * self.c_c * (2.0 - self.c_c);
        self.covariance = &self.covariance * keep + &self.p_c * self.p_c.transpose() * self.c_1 + rank_mu * self.c_mu;
        self.covariance = (&self.covariance + self.covariance.transpose()) * 0.5;
        self.sigma *= ((self.c_sigma / self.d_sigma) * (self.p_sigma.norm() / self.chi_n - 1.0)).exp();
        let eigen = SymmetricEigen::new(self.covariance.clone());
        self.basis = eigen.eigenvectors;
        self.scales = eigen.eigenvalues.map(|e| e.max(1e-300).sqrt());
        self.generation += 1;
    }

    /// The distribution's mean, reflected into the unit cube.
    pub fn mean(&self) -> Vec<f64> {
        self.mean.iter().map(|&x| reflect(x)).collect()
    }

    /// The step size σ.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `generations` of a search on `f` from `start`, ranking by f; returns the best value
    /// seen and the evaluations made.
    fn minimise(f: impl Fn(&[f64]) -> f64, start: &[f64], generations: usize, seed: u64) -> (f64, Vec<f64>) {
        let mut cma = Cma::new(start, 0.3, default_population(start.len()), seed);
        let mut best = (f64::INFINITY, Vec::new());
        for _ in 0..generations {
            let candidates = cma.ask();
            let values: Vec<f64> = candidates.iter().map(|x| f(x)).collect();
            let mut ranking: Vec<usize> = (0..values.len()).collect();
            ranking.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
            if values[ranking[0]] < best.0 {
                best = (values[ranking[0]], candidates[ranking[0]].clone());
            }
            cma.tell(&ranking);
        }
        best
    }

    /// A shifted sphere in 4 dimensions, its optimum at (0.3, 0.7, 0.2, 0.9) inside the cube:
    /// found to 1e-6 in 120 generations from the cube's centre, whatever the seed.
    #[test]
    fn finds_the_optimum_of_a_shifted_sphere() {
        let optimum = [0.3, 0.7, 0.2, 0.9];
        let f = |x: &[f64]| x.iter().zip(optimum).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        for seed in [1, 2, 3] {
            let (value, x) = minimise(f, &[0.5; 4], 120, seed);
            assert!(value < 1e-12, "seed {seed}: {value} at {x:?}");
        }
    }

    /// The Rosenbrock valley scaled into the cube, (u, v) = 4x − 2, optimum at (0.75, 0.75):
    /// the covariance learns the curved valley (a sphere's step cannot follow it in 200
    /// generations of 6).
    #[test]
    fn follows_the_rosenbrock_valley() {
        let f = |x: &[f64]| {
            let (u, v) = (4.0 * x[0] - 2.0, 4.0 * x[1] - 2.0);
            100.0 * (v - u * u).powi(2) + (1.0 - u).powi(2)
        };
        let (value, x) = minimise(f, &[0.2, 0.8], 200, 7);
        assert!(value < 1e-8 && (x[0] - 0.75).abs() < 1e-3 && (x[1] - 0.75).abs() < 1e-3, "{value} at {x:?}");
    }

    /// An optimum on a face of the cube is reached through the reflection, and every candidate
    /// lies inside.
    #[test]
    fn reaches_an_optimum_on_a_face_and_stays_inside() {
        let f = |x: &[f64]| (x[0] - 1.0).powi(2) + (x[1] - 0.4).powi(2);
        let mut cma = Cma::new(&[0.5, 0.5], 0.3, 6, 11);
        for _ in 0..100 {
            let c = cma.ask();
            assert!(c.iter().flatten().all(|x| (0.0..=1.0).contains(x)));
            let mut ranking: Vec<usize> = (0..c.len()).collect();
            ranking.sort_by(|&a, &b| f(&c[a]).total_cmp(&f(&c[b])));
            cma.tell(&ranking);
        }
        let m = cma.mean();
        assert!((m[0] - 1.0).abs() < 1e-3 && (m[1] - 0.4).abs() < 1e-3, "{m:?}");
    }

    #[test]
    fn the_same_seed_and_rankings_give_the_same_search() {
        let run = || {
            let mut cma = Cma::new(&[0.5; 3], 0.3, 7, 5);
            for _ in 0..10 {
                let c = cma.ask();
                let mut ranking: Vec<usize> = (0..c.len()).collect();
                ranking.sort_by(|&a, &b| c[a][0].total_cmp(&c[b][0]));
                cma.tell(&ranking);
            }
            cma.ask().concat().iter().map(|x| x.to_bits()).collect::<Vec<u64>>()
        };
        assert_eq!(run(), run());
    }
}
