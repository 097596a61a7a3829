//! Linear maps of the positions y = C q evaluated through the modal blocks' reconstruction:
//! the sensor's and the deflection's outputs, at the current state or from a copy of it.

use nalgebra::DMatrix;

use super::kernels::gemv_acc;
use super::MoreauJean;

/// A linear map of the positions, composed with the modal blocks ([`MoreauJean::position_map`]).
#[derive(Debug, Clone)]
pub struct PositionMap {
    /// Per row of C, its nonzero entries (DOF, C_ij) on the dense DOFs, ascending: a node
    /// translation of a full FE model reads one DOF, not all n.
    dense: Vec<Vec<(usize, f64)>>,
    /// Per modal block, C composed with its reconstruction.
    modal: Vec<DMatrix<f64>>,
    /// Plant DOFs: the q at the head of a [`MoreauJean::position_state`] [-].
    dofs: usize,
}

impl PositionMap {
    /// y = C q for a state copied by [`MoreauJean::position_state`] of the integrator that made
    /// this map: the bits of [`MoreauJean::positions_through`] at that state.
    pub fn evaluate(&self, state: &[f64], y: &mut [f64]) {
        let (q, mut coordinates) = state.split_at(self.dofs);
        let blocks = self.modal.iter().map(|rows| {
            let (block, rest) = coordinates.split_at(rows.ncols());
            coordinates = rest;
            block
        });
        self.through(q, blocks, y);
    }

    /// y = C q from q of the dense DOFs and each block's modal coordinates. Each yᵢ is summed
    /// over ascending DOFs without C's zeros, which add nothing: the bits of the dense product.
    fn through<'a>(&self, q: &[f64], blocks: impl Iterator<Item = &'a [f64]>, y: &mut [f64]) {
        for (yi, row) in y.iter_mut().zip(&self.dense) {
            *yi = row.iter().fold(0.0, |s, &(d, cij)| s + cij * q[d]);
        }
        for (rows, coordinates) in self.modal.iter().zip(blocks) {
            gemv_acc(y, rows, coordinates);
        }
    }
}

impl MoreauJean {
    /// A linear map y = C q of the positions (C over all plant DOFs), composed once with the
    /// modal blocks' reconstruction; evaluate it with [`Self::positions_through`].
    pub fn position_map(&self, c: &DMatrix<f64>) -> PositionMap {
        let dense = (0..c.nrows())
            .map(|i| self.operators.dense.iter().map(|&d| (d, c[(i, d)])).filter(|&(_, cij)| cij != 0.0).collect())
            .collect();
        let modal = self.flight.blocks().iter().map(|b| b.compose(c)).collect();
        PositionMap { dense, modal, dofs: self.state.q.len() }
    }

    /// y = C q at the current state for a map from [`Self::position_map`] of this integrator.
    pub fn positions_through(&self, map: &PositionMap, y: &mut [f64]) {
        map.through(&self.state.q, self.flight.blocks().iter().map(|b| b.coordinates()), y);
    }

    /// A copy of what a [`PositionMap`] reads, into `state`: q (its dense DOFs' entries are
    /// the state's), then each modal block's coordinates. [`PositionMap::evaluate`] takes it
    /// elsewhere, later, or on another thread.
    pub fn position_state(&self, state: &mut Vec<f64>) {
        state.clear();
        state.extend_from_slice(&self.state.q);
        for b in self.flight.blocks() {
            state.extend_from_slice(b.coordinates());
        }
    }
}
