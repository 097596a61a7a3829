//! The eigen-decomposition A = V Λ V⁻¹ of a real one-step map (docs/numerics.md, "Free flight
//! in modal coordinates"). Each conjugate pair of eigenvalues becomes one complex modal
//! coordinate w_k = ξ_k + i η_k, kept in real arithmetic; a real eigenvalue gives a real one.

use std::sync::{Mutex, PoisonError};

use nalgebra::{Complex, DMatrix, DVector};

type C64 = Complex<f64>;

/// Decompositions a caller keeps across the rigs it builds, the newest last, each with the
/// exact bits of its map (its dimensions first). The points of a study that change neither the
/// rotor, its bearings, the speed nor ΔtS build the same rotor block, and its decomposition is
/// 95 % of a rig's build (12 ms of the reference rig's). Whoever builds the rigs holds it and
/// passes it on; a rig built without one decomposes afresh.
#[derive(Debug, Default)]
pub struct Decompositions {
    made: Mutex<Vec<(Vec<u64>, Option<ModalForm>)>>,
}

/// Decompositions a [`Decompositions`] keeps: the oldest goes first.
const REMEMBERED: usize = 8;

impl Decompositions {
    /// [`ModalForm::new`] of `a`, or a copy of the decomposition of the same map made before:
    /// the same bits, since [`ModalForm::new`] is a function of the bits of `a` alone.
    pub fn of(&self, a: &DMatrix<f64>) -> Option<ModalForm> {
        let key: Vec<u64> =
            [a.nrows() as u64, a.ncols() as u64].into_iter().chain(a.iter().map(|x| x.to_bits())).collect();
        let made = || self.made.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, form)) = made().iter().find(|(k, _)| *k == key) {
            return form.clone();
        }
        let form = ModalForm::new(a);
        let mut made = made();
        if made.len() == REMEMBERED {
            made.remove(0);
        }
        made.push((key, form.clone()));
        form
    }
}

/// Largest accepted ‖A − V Λ V⁻¹‖_max / ‖A‖_max: the decomposition must reproduce the map to a
/// few hundred roundings, or the block keeps the dense map.
pub const RECONSTRUCTION_TOLERANCE: f64 = 1e-11;
/// Largest accepted condition estimate N ‖V‖_max ‖V⁻¹‖_max of the eigenvector matrix (N its
/// size): nearly parallel eigenvectors would amplify rounding in both directions of the map.
pub const CONDITION_LIMIT: f64 = 1e7;
/// Steps of inverse iteration on each eigenvector.
const INVERSE_ITERATIONS: usize = 2;
/// Eigenvalues closer than this (relative) count as one repeated eigenvalue [-].
const REPEATED: f64 = 1e-10;
/// |Im λ| below this (relative to |λ|) makes an eigenvalue real [-].
const REAL_EIGENVALUE: f64 = 1e-10;

/// A diagonalised real map z ↦ A z: z = Σ_k Re(c_k w_k) with w = V⁻¹ z over the kept modes.
#[derive(Debug, Clone)]
pub struct ModalForm {
    /// Re λ_k of each kept mode.
    pub re: Vec<f64>,
    /// Im λ_k (> 0 for a pair's representative, 0 for a real mode).
    pub im: Vec<f64>,
    /// Reconstruction columns, N × modes: c_k = 2 v_k for a pair (the partner's share), v_k for a
    /// real mode (then real).
    pub columns: DMatrix<C64>,
    /// Rows of V⁻¹ of the kept modes, modes × N (real for a real mode).
    pub rows: DMatrix<C64>,
    /// ‖A − V Λ V⁻¹‖_max / ‖A‖_max achieved.
    pub residual: f64,
    /// N ‖V‖_max ‖V⁻¹‖_max.
    pub condition: f64,
}

impl ModalForm {
    /// Diagonalises `a`; `None` if the Schur form fails, the eigenvalues do not pair, or the
    /// result misses [`RECONSTRUCTION_TOLERANCE`] or [`CONDITION_LIMIT`].
    pub fn new(a: &DMatrix<f64>) -> Option<Self> {
        let n = a.nrows();
        let scale = a.amax();
        if n == 0 || !scale.is_finite() || scale == 0.0 {
            return None;
        }
        let (q, t) = a.map(|x| C64::new(x, 0.0)).try_schur(f64::EPSILON, 100_000)?.unpack();
        let vectors = &q * triangular_eigenvectors(&t);
        let (mut pairs, mut reals) = (Vec::new(), Vec::new());
        for k in 0..n {
            let lambda = t[(k, k)];
            if lambda.im.abs() <= REAL_EIGENVALUE * lambda.norm() {
                reals.push(k);
            } else if lambda.im > 0.0 {
                pairs.push(k);
            }
        }
        if 2 * pairs.len() + reals.len() != n {
            return None;
        }
        // V = [v_pairs | conj(v_pairs) | v_reals], each real eigenvector rotated to be real.
        let mut full = DMatrix::zeros(n, n);
        let mut eigenvalues = Vec::with_capacity(n);
        for (c, &k) in pairs.iter().enumerate() {
            full.set_column(c, &vectors.column(k));
            full.set_column(pairs.len() + c, &vectors.column(k).map(|z| z.conj()));
            eigenvalues.push(t[(k, k)]);
        }
        eigenvalues.extend(pairs.iter().map(|&k| t[(k, k)].conj()));
        for (c, &k) in reals.iter().enumerate() {
            full.set_column(2 * pairs.len() + c, &made_real(&vectors.column(k).into_owned()));
            eigenvalues.push(C64::new(t[(k, k)].re, 0.0));
        }
        // The eigenvalues decide each mode's phase and decay over 10⁵ steps, and the forward and
        // backward whirl of a mode lie close: steps of inverse iteration on each eigenvector at
        // its two-sided Rayleigh quotient (yᵀ A v)/(yᵀ v), evaluated in compensated sums. An
        // eigenvalue repeated to within `REPEATED` (two equal oscillators) keeps its Schur
        // eigenvectors: any basis of its eigenspace will do, and inverse iteration would merge them.
        let a_complex = a.map(|x| C64::new(x, 0.0));
        let repeated = |j: usize| {
            (0..n).any(|i| i != j && (eigenvalues[i] - eigenvalues[j]).norm() <= REPEATED * eigenvalues[j].norm())
        };
        let refined: Vec<usize> = (0..pairs.len()).chain(2 * pairs.len()..n).filter(|&j| !repeated(j)).collect();
        for _pass in 0..INVERSE_ITERATIONS {
            let inverse = full.clone().lu().try_inverse()?;
            for &j in &refined {
                let lambda = rayleigh_quotient(a, &full, &inverse, j);
                let mut shifted = a_complex.clone();
                for i in 0..n {
                    shifted[(i, i)] -= lambda;
                }
                let mut v = shifted.lu().solve(&full.column(j).into_owned())?;
                let largest = v.iter().map(|z| z.norm()).fold(0.0, f64::max);
                if !(largest.is_finite() && largest > 0.0) {
                    return None;
                }
                v.iter_mut().for_each(|z| *z /= largest);
                if j < pairs.len() {
                    full.set_column(pairs.len() + j, &v.map(|z| z.conj()));
                    full.set_column(j, &v);
                } else {
                    full.set_column(j, &made_real(&v));
                }
            }
        }
        let inverse = full.clone().lu().try_inverse()?;
        for j in 0..pairs.len() {
            eigenvalues[j] = rayleigh_quotient(a, &full, &inverse, j);
            eigenvalues[pairs.len() + j] = eigenvalues[j].conj();
        }
        for (j, lambda) in eigenvalues.iter_mut().enumerate().skip(2 * pairs.len()) {
            *lambda = C64::new(rayleigh_quotient(a, &full, &inverse, j).re, 0.0);
        }
        let mut v_lambda = full.clone();
        for (j, lambda) in eigenvalues.iter().enumerate() {
            v_lambda.column_mut(j).iter_mut().for_each(|z| *z *= *lambda);
        }
        let reconstructed = v_lambda * &inverse;
        let residual = (0..n * n).map(|i| (reconstructed[i] - C64::new(a[i], 0.0)).norm()).fold(0.0, f64::max) / scale;
        let amax = |m: &DMatrix<C64>| m.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let condition = n as f64 * amax(&full) * amax(&inverse);
        if !(residual <= RECONSTRUCTION_TOLERANCE && condition <= CONDITION_LIMIT) {
            return None;
        }
        let kept: Vec<usize> = (0..pairs.len()).chain(2 * pairs.len()..n).collect();
        let modes = kept.len();
        let mut columns = DMatrix::zeros(n, modes);
        let mut rows = DMatrix::zeros(modes, n);
        let (mut re, mut im) = (Vec::with_capacity(modes), Vec::with_capacity(modes));
        for (m, &j) in kept.iter().enumerate() {
            let pair = j < pairs.len();
            let weight = if pair { 2.0 } else { 1.0 };
            columns.set_column(m, &full.column(j).map(|z| z * weight));
            let row = inverse.row(j);
            rows.set_row(m, &if pair { row.into_owned() } else { row.map(|z| C64::new(z.re, 0.0)) });
            re.push(eigenvalues[j].re);
            im.push(if pair { eigenvalues[j].im } else { 0.0 });
        }
        Some(Self { re, im, columns, rows, residual, condition })
    }

    /// Number of kept modal coordinates.
    pub fn modes(&self) -> usize {
        self.re.len()
    }
}

/// The eigenvector of a real eigenvalue, rotated so that its largest entry is real, with the
/// imaginary rounding dropped.
fn made_real(v: &DVector<C64>) -> DVector<C64> {
    let pivot = v.iter().copied().max_by(|x, y| x.norm().total_cmp(&y.norm())).unwrap_or(C64::new(1.0, 0.0));
    let phase = if pivot.norm() > 0.0 { pivot / pivot.norm() } else { C64::new(1.0, 0.0) };
    v.map(|z| C64::new((z / phase).re, 0.0))
}

/// (y_j · A v_j)/(y_j · v_j) for column j of V and row j of V⁻¹, in double-double sums.
fn rayleigh_quotient(a: &DMatrix<f64>, v: &DMatrix<C64>, inverse: &DMatrix<C64>, j: usize) -> C64 {
    let n = a.nrows();
    // A v_j as (hi, lo) pairs per component, re and im apart.
    let av: Vec<[(f64, f64); 2]> = (0..n)
        .map(|i| {
            let re = Compensated::sum((0..n).map(|l| (a[(i, l)], v[(l, j)].re)));
            let im = Compensated::sum((0..n).map(|l| (a[(i, l)], v[(l, j)].im)));
            [re, im]
        })
        .collect();
    let (av, y) = (&av, |i: usize| inverse[(j, i)]);
    // yᵀ (A v): Re = Σ y.re·av.re − y.im·av.im, Im = Σ y.re·av.im + y.im·av.re, hi and lo parts.
    let terms = |part: usize| {
        (0..n).flat_map(move |i| {
            let (yr, yi) = (y(i).re, y(i).im);
            let [(rh, rl), (ih, il)] = av[i];
            if part == 0 {
                [(yr, rh), (yr, rl), (-yi, ih), (-yi, il)]
            } else {
                [(yr, ih), (yr, il), (yi, rh), (yi, rl)]
            }
        })
    };
    let num = C64::new(Compensated::sum(terms(0)).hi(), Compensated::sum(terms(1)).hi());
    let den_re = Compensated::sum((0..n).flat_map(|i| [(y(i).re, v[(i, j)].re), (-y(i).im, v[(i, j)].im)]));
    let den_im = Compensated::sum((0..n).flat_map(|i| [(y(i).re, v[(i, j)].im), (y(i).im, v[(i, j)].re)]));
    num / C64::new(den_re.hi(), den_im.hi())
}

/// Ogita–Rump–Oishi's Dot2: Σ a_i b_i as an unevaluated sum hi + lo, as if in twice the
/// precision (error-free products by fused multiply-add, which is IEEE-exact on every target).
struct Compensated;

impl Compensated {
    fn sum(terms: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for (a, b) in terms {
            let p = a * b;
            let p_err = a.mul_add(b, -p);
            let t = s + p;
            let z = t - s;
            let s_err = (s - (t - z)) + (p - z);
            s = t;
            c += p_err + s_err;
        }
        let hi = s + c;
        (hi, c - (hi - s))
    }
}

trait Hi {
    fn hi(self) -> f64;
}

impl Hi for (f64, f64) {
    fn hi(self) -> f64 {
        self.0 + self.1
    }
}

/// Eigenvectors of an upper-triangular T by back substitution, one column per diagonal entry,
/// each scaled to unit largest entry. A near-zero pivot T_jj − T_kk (a repeated eigenvalue) is
/// raised to ε‖T‖, as LAPACK's `ztrevc` does; the caller's checks catch a defective map.
fn triangular_eigenvectors(t: &DMatrix<C64>) -> DMatrix<C64> {
    let n = t.nrows();
    let smallest = f64::EPSILON * t.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut x = DMatrix::zeros(n, n);
    for k in 0..n {
        x[(k, k)] = C64::new(1.0, 0.0);
        for j in (0..k).rev() {
            let mut sum = C64::new(0.0, 0.0);
            for l in j + 1..=k {
                sum += t[(j, l)] * x[(l, k)];
            }
            let mut pivot = t[(j, j)] - t[(k, k)];
            if pivot.norm() < smallest {
                pivot = C64::new(smallest, 0.0);
            }
            x[(j, k)] = -sum / pivot;
        }
        let largest = x.column(k).iter().map(|z| z.norm()).fold(0.0, f64::max);
        x.column_mut(k).iter_mut().for_each(|z| *z /= largest);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z_{n+1} = A z_n by the map and by the modal coordinates, 1000 steps.
    fn agree(a: &DMatrix<f64>) -> f64 {
        let form = ModalForm::new(a).expect("diagonalisable");
        let n = a.nrows();
        let z0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37 + 0.1).sin()).collect();
        let mut z = nalgebra::DVector::from_column_slice(&z0);
        let mut w = &form.rows * z.map(|x| C64::new(x, 0.0));
        for _ in 0..1000 {
            z = a * z;
            for k in 0..form.modes() {
                w[k] *= C64::new(form.re[k], form.im[k]);
            }
        }
        let back = (&form.columns * w).map(|c| c.re);
        (back - &z).amax() / z.amax().max(1e-300)
    }

    #[test]
    fn a_damped_oscillator_pair_and_a_real_mode_propagate_as_the_map_does() {
        // A rotation-contraction (a pair) beside a real decay, mixed by a similarity.
        let (c, s, r) = (0.999f64.cos() * 0.9995, 0.999f64.sin() * 0.9995, 0.97);
        let d = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, r]);
        let p = DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.1, -0.3, 1.0, 0.4, 0.2, 0.1, 1.0]);
        let a = &p * d * p.clone().try_inverse().unwrap();
        let form = ModalForm::new(&a).unwrap();
        assert_eq!((form.modes(), form.im.iter().filter(|&&x| x == 0.0).count()), (2, 1));
        assert!(agree(&a) < 1e-11, "{}", agree(&a));
    }

    #[test]
    fn a_repeated_eigenvalue_with_two_eigenvectors_is_diagonalised() {
        // Two identical uncoupled oscillators (an isotropic rotor at rest has such pairs).
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let a = DMatrix::from_row_slice(4, 4, &[c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c]);
        assert!(agree(&a) < 1e-11, "{}", agree(&a));
    }

    fn bits(form: &Option<ModalForm>) -> Vec<u64> {
        let Some(f) = form else { return Vec::new() };
        let complex = |m: &DMatrix<C64>| m.iter().flat_map(|z| [z.re.to_bits(), z.im.to_bits()]).collect::<Vec<_>>();
        let reals = f.re.iter().chain(&f.im).chain([&f.residual, &f.condition]).map(|x| x.to_bits());
        reals.chain(complex(&f.columns)).chain(complex(&f.rows)).collect()
    }

    /// A remembered decomposition is the one of its own map to the bit, for a map seen before and
    /// for one that differs from it in the last bit of one entry (whose eigenvalues differ).
    #[test]
    fn a_remembered_decomposition_is_that_of_the_same_bits() {
        let (c, s) = (0.7f64.cos() * 0.999, 0.7f64.sin() * 0.999);
        let p = DMatrix::from_row_slice(3, 3, &[1.0, 0.3, 0.1, -0.2, 1.0, 0.5, 0.1, 0.2, 1.0]);
        let d = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.95]);
        let a = &p * d * p.clone().try_inverse().unwrap();
        let mut b = a.clone();
        b[(1, 2)] = f64::from_bits(b[(1, 2)].to_bits() + 1);
        let (fresh_a, fresh_b) = (ModalForm::new(&a), ModalForm::new(&b));
        assert_ne!(bits(&fresh_a), bits(&fresh_b));
        let kept = Decompositions::default();
        for _ in 0..2 {
            assert_eq!(bits(&kept.of(&a)), bits(&fresh_a));
            assert_eq!(bits(&kept.of(&b)), bits(&fresh_b));
        }
        assert_eq!(kept.made.lock().unwrap().len(), 2, "each map decomposed once");
        let jordan = DMatrix::from_row_slice(2, 2, &[0.9, 1.0, 0.0, 0.9]);
        assert!(kept.of(&jordan).is_none() && kept.of(&jordan).is_none());
    }

    #[test]
    fn a_jordan_block_is_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[0.9, 1.0, 0.0, 0.9]);
        assert!(ModalForm::new(&a).is_none());
    }
}
