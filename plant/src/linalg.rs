//! Small dense linear-algebra helpers on top of nalgebra.

use nalgebra::DMatrix;

/// Eigen-pairs of the symmetric definite pencil (K, M): K φ = ω² M φ.
#[derive(Debug, Clone)]
pub struct GeneralizedEigen {
    /// Eigenvalues ω² [1/s²], ascending.
    pub eigenvalues: Vec<f64>,
    /// Mass-normalised eigenvectors (Φᵀ M Φ = I), one column per eigenvalue, same order.
    pub vectors: DMatrix<f64>,
}

/// Solves K φ = λ M φ for symmetric K and symmetric positive definite M.
///
/// Returns `None` if M is not positive definite. Eigenvalues are sorted ascending; ties keep
/// the solver's order, which is deterministic for a given input.
pub fn generalized_symmetric_eigen(k: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<GeneralizedEigen> {
    let chol = m.clone().cholesky()?;
    let l = chol.l();
    // A = L⁻¹ K L⁻ᵀ, symmetric.
    let linv_k = l.solve_lower_triangular(k)?;
    let a = l.solve_lower_triangular(&linv_k.transpose())?;
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let n = k.nrows();
    let mut y = DMatrix::zeros(n, n);
    let mut eigenvalues = Vec::with_capacity(n);
    for (col, &i) in order.iter().enumerate() {
        y.set_column(col, &eig.eigenvectors.column(i));
        eigenvalues.push(eig.eigenvalues[i]);
    }
    let vectors = l.transpose().solve_upper_triangular(&y)?;
    Some(GeneralizedEigen { eigenvalues, vectors })
}

/// The sub-matrix of `a` with the given rows and columns, in the given order.
pub fn select(a: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

/// Tᵀ A T.
pub fn congruence(a: &DMatrix<f64>, t: &DMatrix<f64>) -> DMatrix<f64> {
    t.transpose() * a * t
}

/// Block-diagonal matrix from square blocks.
pub fn block_diagonal(blocks: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let n = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = DMatrix::zeros(n, n);
    let mut at = 0;
    for b in blocks {
        out.view_mut((at, at), (b.nrows(), b.ncols())).copy_from(b);
        at += b.nrows();
    }
    out
}

/// y ← y + a x, element by element.
#[inline]
pub fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// A count (rows, lanes): a constant the compiler unrolls the loops over ([`Fixed`]), or one
/// known at run time (`usize`). Code generic over it does the same operations for either.
pub(crate) trait Count: Copy {
    fn get(self) -> usize;
}

/// N, known at compile time.
#[derive(Clone, Copy)]
pub(crate) struct Fixed<const N: usize>;

impl<const N: usize> Count for Fixed<N> {
    #[inline(always)]
    fn get(self) -> usize {
        N
    }
}

impl Count for usize {
    #[inline(always)]
    fn get(self) -> usize {
        self
    }
}
