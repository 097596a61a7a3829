//! The free flight of the dense DOFs by banded matrices (docs/numerics.md, "Banded free flight"):
//! u_free − u_n = S⁻¹ (−Δt K q_M − Δt (C + ΩG) u_n), with S = M + ½Δt(C + ΩG) + ¼Δt² K
//! factored once per spin speed. A full FE shaft numbered node by node couples only the DOFs
//! of neighbouring nodes, so with Rayleigh damping the step costs O(n b) instead of the dense
//! map's O(n²).

use nalgebra::DMatrix;

use super::simd::{self, Kernel, Lanes};
use super::LinearSystem;

/// −(Δt K q_M + Δt (C + ΩG) u_n) into `product` from the matrices by diagonals and the padded
/// vectors of [`BandedStep`]: each row summed over ascending columns, K's term before C's, all
/// rows of a diagonal in one pass (plain loops over the rows, vectorised for the lanes'
/// instructions: AVX where the CPU has it).
struct DiagonalProducts<'a> {
    product: &'a mut [f64],
    stiffness: &'a [f64],
    damping: &'a [f64],
    q: &'a [f64],
    u: &'a [f64],
}

impl Kernel for DiagonalProducts<'_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lanes>(self) {
        let n = self.product.len();
        let product = &mut self.product[..n];
        product.fill(0.0);
        for o in 0..self.stiffness.len() / n {
            let (k, c) = (&self.stiffness[o * n..(o + 1) * n], &self.damping[o * n..(o + 1) * n]);
            let (q, v) = (&self.q[o..o + n], &self.u[o..o + n]);
            for (((s, kij), cij), (qj, vj)) in product.iter_mut().zip(k).zip(c).zip(q.iter().zip(v)) {
                *s = *s + kij * qj + cij * vj;
            }
        }
        product.iter_mut().for_each(|p| *p = -*p);
    }
}

/// Band storage of a square matrix, for the factorisation: row i holds the columns i − b ..= i + b at
/// `i * (2b + 1) + (j + b − i)`; entries outside the matrix are zero.
#[derive(Debug, Clone)]
struct Band {
    /// Half-bandwidth b [-].
    half: usize,
    values: Vec<f64>,
}

impl Band {
    /// The band of `a(i, j)` over `0..n`, half-bandwidth `half`.
    fn new(n: usize, half: usize, a: impl Fn(usize, usize) -> f64) -> Self {
        let width = 2 * half + 1;
        let mut values = vec![0.0; n * width];
        for i in 0..n {
            for j in i.saturating_sub(half)..(i + half + 1).min(n) {
                values[i * width + j + half - i] = a(i, j);
            }
        }
        Self { half, values }
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.values[i * (2 * self.half + 1) + j + self.half - i]
    }

    fn at_mut(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.values[i * (2 * self.half + 1) + j + self.half - i]
    }
}

/// The largest |i − j| of a nonzero entry of any of `matrices` over the DOFs `dofs` (local
/// indices: the position in `dofs`).
pub(super) fn half_bandwidth(matrices: &[&DMatrix<f64>], dofs: &[usize]) -> usize {
    let mut half = 0;
    for m in matrices {
        for (j, &dj) in dofs.iter().enumerate() {
            for (i, &di) in dofs.iter().enumerate() {
                if m[(di, dj)] != 0.0 {
                    half = half.max(i.abs_diff(j));
                }
            }
        }
    }
    half
}

/// The banded free flight of a set of DOFs at one spin speed.
#[derive(Debug, Clone)]
pub(super) struct BandedStep {
    /// Half-bandwidth b [-].
    half: usize,
    /// Δt K by diagonals: diagonal o = 0 ..= 2b holds K_{i, i+o−b} at `o * n + i` (zero where
    /// the column lies outside), so that a product runs over rows in lanes.
    stiffness: Vec<f64>,
    /// Δt (C + ΩG) by diagonals, as `stiffness`.
    damping: Vec<f64>,
    /// S = L U without pivoting, L with a unit diagonal: row i's b entries L_{i, i−b+t} at
    /// `i * b + t` (zero left of the matrix).
    lower: Vec<f64>,
    /// U's row i right of the diagonal, U_{i, i+1+t} at `i * b + t` (zero right of the matrix).
    upper: Vec<f64>,
    /// 1 / U_ii.
    pivots: Vec<f64>,
    /// q_M and u_n with b zeros before and after: `padded_q[b + j]` = q_M,j.
    padded_q: Vec<f64>,
    padded_u: Vec<f64>,
    /// Scratch: the right-hand side r of S x = r (−Δt K q_M − Δt (C + ΩG) u_n in a step).
    product: Vec<f64>,
    /// The forward solution L y = r after b zeros, the backward one U x = y before b zeros, so
    /// that every row of a solve has b terms.
    forward: Vec<f64>,
    backward: Vec<f64>,
}

impl BandedStep {
    /// The step of the DOFs `dofs` (with nothing outside them coupled to them) at spin Ω
    /// [rad/s] and step Δt [s], half-bandwidth `half`; `None` if a pivot of S vanishes or is
    /// not finite.
    pub(super) fn new(system: &LinearSystem, dofs: &[usize], half: usize, dt: f64, omega: f64) -> Option<Self> {
        let n = dofs.len();
        let entry = |m: &DMatrix<f64>, i: usize, j: usize| m[(dofs[i], dofs[j])];
        let d = |i: usize, j: usize| entry(&system.damping, i, j) + omega * entry(&system.gyroscopic, i, j);
        let diagonals = |a: &dyn Fn(usize, usize) -> f64| {
            let mut v = vec![0.0; (2 * half + 1) * n];
            for o in 0..=2 * half {
                for i in 0..n {
                    if let Some(j) = (i + o).checked_sub(half).filter(|&j| j < n) {
                        v[o * n + i] = a(i, j);
                    }
                }
            }
            v
        };
        let stiffness = diagonals(&|i, j| dt * entry(&system.stiffness, i, j));
        let damping = diagonals(&|i, j| dt * d(i, j));
        // The same S as the dense operators', entry by entry.
        let mut factors = Band::new(n, half, |i, j| {
            entry(&system.mass, i, j) + d(i, j) * (0.5 * dt) + entry(&system.stiffness, i, j) * (0.25 * dt * dt)
        });
        let mut pivots = vec![0.0; n];
        for (k, inverse) in pivots.iter_mut().enumerate() {
            let pivot = factors.at(k, k);
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            *inverse = 1.0 / pivot;
            for i in k + 1..(k + half + 1).min(n) {
                let l = factors.at(i, k) / pivot;
                *factors.at_mut(i, k) = l;
                if l != 0.0 {
                    for j in k + 1..(k + half + 1).min(n) {
                        let u = factors.at(k, j);
                        *factors.at_mut(i, j) -= l * u;
                    }
                }
            }
        }
        let (mut lower, mut upper) = (vec![0.0; n * half], vec![0.0; n * half]);
        for i in 0..n {
            for t in 0..half {
                if let Some(j) = (i + t).checked_sub(half) {
                    lower[i * half + t] = factors.at(i, j);
                }
                if i + 1 + t < n {
                    upper[i * half + t] = factors.at(i, i + 1 + t);
                }
            }
        }
        let padded = vec![0.0; n + 2 * half];
        Some(Self {
            half,
            stiffness,
            damping,
            lower,
            upper,
            pivots,
            padded_q: padded.clone(),
            padded_u: padded,
            product: vec![0.0; n],
            forward: vec![0.0; n + half],
            backward: vec![0.0; n + half],
        })
    }

    /// Number of DOFs.
    pub(super) fn dofs(&self) -> usize {
        self.product.len()
    }

    /// Half-bandwidth b [-].
    pub(super) fn half_bandwidth(&self) -> usize {
        self.half
    }

    /// `increment` = S⁻¹ (−Δt K q_M − Δt (C + ΩG) u_n) over the DOFs (local order). Each row of
    /// the product is summed over ascending columns, K's term before C's, all rows of a
    /// diagonal in one pass.
    pub(super) fn increment(&mut self, q_m: &[f64], u: &[f64], increment: &mut [f64]) {
        let (n, b) = (self.product.len(), self.half);
        self.padded_q[b..b + n].copy_from_slice(q_m);
        self.padded_u[b..b + n].copy_from_slice(u);
        simd::run(DiagonalProducts {
            product: &mut self.product,
            stiffness: &self.stiffness,
            damping: &self.damping,
            q: &self.padded_q,
            u: &self.padded_u,
        });
        self.solve_product(increment);
    }

    /// x = S⁻¹ r over the DOFs (local order).
    pub(super) fn solve(&mut self, r: &[f64], x: &mut [f64]) {
        self.product.copy_from_slice(r);
        self.solve_product(x);
    }

    /// x = S⁻¹ r for r in `product`: L y = r (unit lower), then U x = y. Each row adds the term of the
    /// unknown found last at the end of its sum, so that consecutive rows overlap. A full FE
    /// shaft's band (b = 7) has its rows unrolled; the arithmetic is the same for every b.
    fn solve_product(&mut self, x: &mut [f64]) {
        match self.half {
            7 => self.solve_rows::<7>(),
            _ => self.solve_rows_of(self.half),
        }
        x.copy_from_slice(&self.backward[..self.product.len()]);
    }

    /// The two solves for a half-bandwidth known when compiled.
    fn solve_rows<const B: usize>(&mut self) {
        let n = self.product.len();
        for (i, (&p, row)) in self.product.iter().zip(self.lower.chunks_exact(B)).enumerate() {
            let known: &[f64; B] = self.forward[i..i + B].try_into().expect("B entries");
            self.forward[B + i] = row.iter().zip(known).fold(p, |s, (lij, yj)| s - lij * yj);
        }
        for i in (0..n).rev() {
            let row: &[f64; B] = self.upper[i * B..(i + 1) * B].try_into().expect("B entries");
            let known: &[f64; B] = self.backward[i + 1..i + 1 + B].try_into().expect("B entries");
            let s = row.iter().zip(known).rev().fold(self.forward[B + i], |s, (uij, xj)| s - uij * xj);
            self.backward[i] = s * self.pivots[i];
        }
    }

    /// The two solves for any half-bandwidth `b`.
    fn solve_rows_of(&mut self, b: usize) {
        let n = self.product.len();
        for (i, &p) in self.product.iter().enumerate() {
            let row = &self.lower[i * b..(i + 1) * b];
            let known = &self.forward[i..i + b];
            self.forward[b + i] = row.iter().zip(known).fold(p, |s, (lij, yj)| s - lij * yj);
        }
        for i in (0..n).rev() {
            let row = &self.upper[i * b..(i + 1) * b];
            let known = &self.backward[i + 1..i + 1 + b];
            let s = row.iter().zip(known).rev().fold(self.forward[b + i], |s, (uij, xj)| s - uij * xj);
            self.backward[i] = s * self.pivots[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `n` masses with springs, dampers and a gyroscopic coupling of neighbours.
    fn chain(n: usize) -> LinearSystem {
        let mut s = LinearSystem::with_mass(&vec![1.0; n]);
        for i in 0..n {
            s.mass[(i, i)] = 1.0 + 0.1 * i as f64;
            s.stiffness[(i, i)] = 2.0e6;
            s.damping[(i, i)] = 30.0;
            if i + 1 < n {
                s.stiffness[(i, i + 1)] = -1.0e6;
                s.stiffness[(i + 1, i)] = -1.0e6;
                s.damping[(i, i + 1)] = -10.0;
                s.damping[(i + 1, i)] = -10.0;
            }
            if i + 2 < n {
                s.gyroscopic[(i, i + 2)] = 0.5;
                s.gyroscopic[(i + 2, i)] = -0.5;
            }
        }
        s
    }

    #[test]
    fn the_band_is_the_widest_coupling_of_the_dofs() {
        let s = chain(9);
        let all: Vec<usize> = (0..9).collect();
        let m = [&s.mass, &s.damping, &s.gyroscopic, &s.stiffness];
        assert_eq!(half_bandwidth(&m, &all), 2);
        assert_eq!(half_bandwidth(&m[..1], &all), 0);
        assert_eq!(half_bandwidth(&m, &[0, 4, 8]), 0);
    }

    /// The banded increment of `s` against a dense LU solve of the same S.
    fn matches_the_dense_solve(s: &LinearSystem, half: usize) {
        let (n, dt, omega) = (s.dofs(), 1e-5, 300.0);
        let dofs: Vec<usize> = (0..n).collect();
        let mut banded = BandedStep::new(s, &dofs, half, dt, omega).unwrap();
        let q: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 1e-4).collect();
        let u: Vec<f64> = (0..n).map(|i| (i as f64 * 0.91).cos() * 1e-2).collect();
        let mut x = vec![0.0; n];
        banded.increment(&q, &u, &mut x);
        let d = &s.damping + &s.gyroscopic * omega;
        let big_s = &s.mass + &d * (0.5 * dt) + &s.stiffness * (0.25 * dt * dt);
        let (qv, uv) = (nalgebra::DVector::from_vec(q), nalgebra::DVector::from_vec(u));
        let r = -(&s.stiffness * &qv + &d * &uv) * dt;
        let lu = big_s.lu();
        let dense = lu.solve(&r).unwrap();
        let scale = dense.amax();
        assert!(x.iter().zip(dense.iter()).all(|(a, b)| (a - b).abs() <= 1e-13 * scale), "{x:?} vs {dense}");
        // A unit load on the middle DOF: a column of S⁻¹.
        let mut e = vec![0.0; n];
        e[n / 2] = 1.0;
        banded.solve(&e, &mut x);
        let column = lu.solve(&nalgebra::DVector::from_vec(e)).unwrap();
        let scale = column.amax();
        assert!(x.iter().zip(column.iter()).all(|(a, b)| (a - b).abs() <= 1e-13 * scale), "{x:?} vs {column}");
    }

    #[test]
    fn the_banded_increment_is_the_dense_solve() {
        matches_the_dense_solve(&chain(23), 2);
        // Uncoupled DOFs: a band of zero width.
        let mut diagonal = chain(5);
        for m in [&mut diagonal.stiffness, &mut diagonal.damping, &mut diagonal.gyroscopic] {
            m.fill_lower_triangle(0.0, 1);
            m.fill_upper_triangle(0.0, 1);
        }
        matches_the_dense_solve(&diagonal, 0);
    }

    #[test]
    fn the_products_give_the_same_bits_in_either_instruction_set() {
        let (n, half) = (37, 7);
        let s = chain(n);
        let dofs: Vec<usize> = (0..n).collect();
        let mut banded = BandedStep::new(&s, &dofs, half, 1e-5, 300.0).unwrap();
        let q: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 1e-4).collect();
        let u: Vec<f64> = (0..n).map(|i| (i as f64 * 0.91).cos() * 1e-2).collect();
        let mut x = vec![0.0; n];
        banded.increment(&q, &u, &mut x);
        let dispatched = banded.product.clone();
        let mut baseline = vec![0.0; n];
        DiagonalProducts {
            product: &mut baseline,
            stiffness: &banded.stiffness,
            damping: &banded.damping,
            q: &banded.padded_q,
            u: &banded.padded_u,
        }
        .run::<wide::f64x4>();
        // Row by row in the order the doc gives: K's term, then C's, over ascending columns.
        let scalar: Vec<f64> = (0..n)
            .map(|i| {
                -(0..=2 * half).fold(0.0, |acc, o| {
                    acc + banded.stiffness[o * n + i] * banded.padded_q[o + i]
                        + banded.damping[o * n + i] * banded.padded_u[o + i]
                })
            })
            .collect();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&dispatched), bits(&scalar));
        assert_eq!(bits(&baseline), bits(&scalar));
        assert!(scalar.iter().all(|&x| x != 0.0));
    }

    #[test]
    fn the_unrolled_rows_give_the_bits_of_the_general_ones() {
        // Couplings up to seven DOFs apart, as a full FE shaft's; a long step, so that the band
        // weighs as much as the diagonal and a change of order would show.
        let n = 40;
        let mut s = chain(n);
        for i in 0..n - 7 {
            s.stiffness[(i, i + 7)] = 2.0e5;
            s.stiffness[(i + 7, i)] = 2.0e5;
            s.gyroscopic[(i, i + 5)] = 0.25;
            s.gyroscopic[(i + 5, i)] = -0.25;
        }
        let dofs: Vec<usize> = (0..n).collect();
        let mut banded = BandedStep::new(&s, &dofs, 7, 1e-3, 300.0).unwrap();
        let r: Vec<f64> = (0..n).map(|i| (i as f64 * 0.61).sin()).collect();
        let mut unrolled = vec![0.0; n];
        banded.solve(&r, &mut unrolled);
        banded.product.copy_from_slice(&r);
        banded.solve_rows_of(7);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&unrolled), bits(&banded.backward[..n]));
        assert!(unrolled.iter().any(|&x| x != 0.0));
    }
}
