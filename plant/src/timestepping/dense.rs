//! Step 2 on the dense DOFs beside modal blocks (docs/numerics.md, "Free flight in modal
//! coordinates"): the few DOFs no block holds, the ring's two axes in the rig, stepped by their
//! rows of the dense free-flight map.

use nalgebra::DMatrix;

use crate::linalg::{Count, Fixed};

/// The rows of the free-flight map P of the dense DOFs over their own (q_M, u_n): p × 2p, the row
/// of each dense DOF in `dense` order, the q_M columns before the u_n ones.
#[derive(Debug, Clone)]
pub(super) struct DenseMap {
    rows: Vec<f64>,
}

impl DenseMap {
    /// The dense DOFs' rows and columns of the full map P (n × 2n).
    pub(super) fn new(map: &DMatrix<f64>, dense: &[usize]) -> Self {
        let n = map.nrows();
        let columns: Vec<usize> = dense.iter().copied().chain(dense.iter().map(|&d| n + d)).collect();
        Self { rows: dense.iter().flat_map(|&d| columns.iter().map(move |&c| map[(d, c)])).collect() }
    }

    /// u_free_d = u_d + P_d [q_M; u_n] + Σ_k a_k x_kd on each dense DOF d: the row summed in
    /// column order, then the excitation columns `inputs` (column k, amplitude a_k) in their
    /// order, x_k over the dense DOFs in `columns`. `qu` is [q_M; u_n] over all n DOFs. The bits
    /// of the product over the gathered (q_M, u_n) followed by one axpy per column.
    pub(super) fn increment(
        &self,
        dense: &[usize],
        qu: &[f64],
        inputs: &[(usize, f64)],
        columns: &[Vec<f64>],
        u_free: &mut [f64],
    ) {
        // The rig's case, the ring's two axes, with its count a constant: the loops unroll.
        match dense.len() {
            2 => self.rows_of(Fixed::<2>, dense, qu, inputs, columns, u_free),
            p => self.rows_of(p, dense, qu, inputs, columns, u_free),
        }
    }

    #[inline(always)]
    fn rows_of(
        &self,
        p: impl Count,
        dense: &[usize],
        qu: &[f64],
        inputs: &[(usize, f64)],
        columns: &[Vec<f64>],
        u_free: &mut [f64],
    ) {
        let (p, n) = (p.get(), qu.len() / 2);
        let (q_m, u) = qu.split_at(n);
        let dense = &dense[..p];
        for (j, &d) in dense.iter().enumerate() {
            let row = &self.rows[2 * p * j..2 * p * (j + 1)];
            let (on_q, on_u) = row.split_at(p);
            let from_q = on_q.iter().zip(dense).fold(u[d], |s, (a, &e)| s + a * q_m[e]);
            let from_u = on_u.iter().zip(dense).fold(from_q, |s, (a, &e)| s + a * u[e]);
            u_free[d] = inputs.iter().fold(from_u, |s, &(k, a)| s + a * columns[k][j]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timestepping::kernels::gemv_acc;
    use proptest::prelude::*;

    proptest! {
        /// The rows give the bits of the gathered product and the axpys after it (the way the
        /// dense DOFs were stepped before), with the rig's count a constant and at run time.
        #[test]
        fn the_rows_give_the_gathered_products_bits(
            p in 1usize..=4,
            map in proptest::collection::vec(-1.0f64..1.0, 64),
            qu in proptest::collection::vec(-1.0f64..1.0, 12),
            columns in proptest::collection::vec(proptest::collection::vec(-1.0f64..1.0, 4), 3),
            amplitudes in proptest::collection::vec(-1.0f64..1.0, 3),
        ) {
            // Six DOFs, the dense ones scattered among them.
            let n = 6;
            let dense = [4, 1, 5, 2][..p].to_vec();
            let full = DMatrix::from_fn(n, 2 * n, |i, j| map[(i * 2 * n + j) % 64]);
            let columns: Vec<Vec<f64>> = columns.iter().map(|c| c[..p].to_vec()).collect();
            let inputs: Vec<(usize, f64)> = [2, 0, 1].iter().zip(&amplitudes).map(|(&k, &a)| (k, a)).collect();
            // Before: (q_M, u_n) gathered, u_n + the p × 2p product, then one axpy per column.
            let gathered: Vec<f64> = dense.iter().map(|&d| qu[d]).chain(dense.iter().map(|&d| qu[n + d])).collect();
            let block = DMatrix::from_fn(p, 2 * p, |i, j| full[(dense[i], if j < p { dense[j] } else { n + dense[j - p] })]);
            let mut y: Vec<f64> = dense.iter().map(|&d| qu[n + d]).collect();
            gemv_acc(&mut y, &block, &gathered);
            for &(k, a) in &inputs {
                for (yj, x) in y.iter_mut().zip(&columns[k]) {
                    *yj += a * x;
                }
            }
            let rows = DenseMap::new(&full, &dense);
            let (mut dispatched, mut counted) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            rows.increment(&dense, &qu, &inputs, &columns, &mut dispatched);
            rows.rows_of(p, &dense, &qu, &inputs, &columns, &mut counted);
            for (j, &d) in dense.iter().enumerate() {
                prop_assert_eq!(dispatched[d].to_bits(), y[j].to_bits(), "DOF {}", d);
                prop_assert_eq!(counted[d].to_bits(), y[j].to_bits(), "DOF {}", d);
            }
        }
    }
}
