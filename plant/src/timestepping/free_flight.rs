//! How a step evaluates the free flight u_free = u_n + P [q_M; u_n] + Σ a_k Δt S⁻¹ b_k
//! (docs/numerics.md, step 2): what a rig was built with ([`FreeFlightStep`]) for the choice
//! its parameters make ([`super::FreeFlight`]), one variant per form: the dense map, banded
//! matrices, or blocks in modal coordinates with the DOFs beside them.

use nalgebra::{DMatrix, DVector};

use super::banded::BandedStep;
use super::dense::DenseMap;
use super::kernels::gemv_acc;
use super::modal_block::ModalBlock;
use super::operators::Inverse;
use crate::linalg::axpy;

/// How a step evaluates the free flight, by DOFs (docs/numerics.md): what a run's cost per step
/// follows from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct FreeFlightForm {
    /// DOFs held as modal coordinates [-].
    pub modal_dofs: usize,
    /// DOFs stepped by banded matrices [-].
    pub banded_dofs: usize,
    /// Half-bandwidth of their matrices [-] (0 without banded DOFs).
    pub half_bandwidth: usize,
    /// DOFs stepped by the dense map [-].
    pub dense_dofs: usize,
}

/// The free flight of a built integrator, one variant per form it takes.
#[derive(Debug)]
pub(super) enum FreeFlightStep {
    /// Every DOF by the dense map P (n × 2n) of the operators' spin.
    Dense(DMatrix<f64>),
    /// Every DOF by banded matrices; `increment` holds P [q_M; u_n].
    Banded {
        /// The banded LU of S and the band of K and C + ΩG.
        step: Box<BandedStep>,
        /// P [q_M; u_n] over every DOF.
        increment: Vec<f64>,
    },
    /// Blocks in modal coordinates, and the DOFs beside them.
    Modal(ModalFlight),
}

/// Modal blocks and the DOFs no block holds (the ring's two axes in the rig).
#[derive(Debug)]
pub(super) struct ModalFlight {
    /// The blocks kept in modal coordinates.
    pub(super) blocks: Vec<ModalBlock>,
    /// Δt S⁻¹ b of each excitation column on the DOFs beside the blocks, in their order.
    inputs: Vec<Vec<f64>>,
    /// How the DOFs beside the blocks are stepped.
    beside: Beside,
}

/// The free flight of the DOFs beside modal blocks.
#[derive(Debug)]
enum Beside {
    /// Their rows of the dense map, with the excitation columns.
    Map(DenseMap),
    /// Banded over their (q_M, u_n), gathered into `qu` in order; `increment` is P [q_M; u_n].
    Banded { step: Box<BandedStep>, qu: Vec<f64>, increment: Vec<f64> },
}

impl FreeFlightStep {
    /// The form of a new integrator: modal `blocks` (none if no block diagonalised or the spin
    /// varies), the DOFs beside them `dense` (every DOF without blocks), their `banded` step if
    /// they are banded, else the dense map `free_map` (n × 2n); `input_response` the excitation
    /// columns Δt S⁻¹ b over all DOFs.
    pub(super) fn new(
        blocks: Vec<ModalBlock>,
        dense: &[usize],
        banded: Option<BandedStep>,
        free_map: Option<DMatrix<f64>>,
        input_response: &[DVector<f64>],
    ) -> Self {
        let p = dense.len();
        match (blocks.is_empty(), banded, free_map) {
            (true, Some(step), _) => Self::Banded { step: Box::new(step), increment: vec![0.0; p] },
            (true, None, Some(map)) => Self::Dense(map),
            (false, banded, map) => {
                let inputs = input_response.iter().map(|r| dense.iter().map(|&d| r[d]).collect()).collect();
                let beside = match (banded, map) {
                    (Some(step), _) => {
                        Beside::Banded { step: Box::new(step), qu: vec![0.0; 2 * p], increment: vec![0.0; p] }
                    }
                    (None, Some(map)) => Beside::Map(DenseMap::new(&map, dense)),
                    (None, None) => unreachable!("modal blocks are made from the dense operators, which have the map"),
                };
                Self::Modal(ModalFlight { blocks, inputs, beside })
            }
            (true, None, None) => unreachable!("operators without the dense map come with a banded step"),
        }
    }

    /// The modal blocks (none outside [`Self::Modal`]).
    #[inline(always)]
    pub(super) fn blocks(&self) -> &[ModalBlock] {
        match self {
            Self::Modal(m) => &m.blocks,
            _ => &[],
        }
    }

    /// The modal blocks, to change (none outside [`Self::Modal`]).
    #[inline(always)]
    pub(super) fn blocks_mut(&mut self) -> &mut [ModalBlock] {
        match self {
            Self::Modal(m) => &mut m.blocks,
            _ => &mut [],
        }
    }

    /// The banded step and its DOFs' half-bandwidth, if DOFs are stepped banded.
    pub(super) fn banded(&self) -> Option<&BandedStep> {
        match self {
            Self::Banded { step, .. } | Self::Modal(ModalFlight { beside: Beside::Banded { step, .. }, .. }) => {
                Some(step)
            }
            _ => None,
        }
    }

    /// DOFs modal, banded and dense; `dense` are the DOFs beside the blocks.
    pub(super) fn form(&self, dense: usize) -> FreeFlightForm {
        let (banded_dofs, half_bandwidth) = self.banded().map_or((0, 0), |b| (b.dofs(), b.half_bandwidth()));
        FreeFlightForm {
            modal_dofs: self.blocks().iter().map(|b| b.dofs.len()).sum(),
            banded_dofs,
            half_bandwidth,
            dense_dofs: dense - banded_dofs,
        }
    }

    /// u_free = u_n + P [q_M; u_n] + Σ a_k Δt S⁻¹ b_k on the DOFs beside the blocks (`dense`;
    /// `qu` is [q_M; u_n] over all n DOFs, `u` is u_n, `inputs` the excitation columns with
    /// their amplitudes, `input_response` their Δt S⁻¹ b over all DOFs); Λ w + Σ a_k e_k on the
    /// modal blocks.
    pub(super) fn evaluate(
        &mut self,
        dense: &[usize],
        qu: &[f64],
        u: &[f64],
        inputs: &[(usize, f64)],
        input_response: &[DVector<f64>],
        u_free: &mut [f64],
    ) {
        let n = u.len();
        match self {
            Self::Dense(map) => {
                u_free.copy_from_slice(u);
                gemv_acc(u_free, map, qu);
                all_inputs(inputs, input_response, u_free);
            }
            Self::Banded { step, increment } => {
                let (q_m, u_m) = qu.split_at(n);
                step.increment(q_m, u_m, increment);
                for (j, &d) in dense.iter().enumerate() {
                    u_free[d] = u[d] + increment[j];
                }
                all_inputs(inputs, input_response, u_free);
            }
            Self::Modal(modal) => {
                match &mut modal.beside {
                    Beside::Map(map) => map.increment(dense, qu, inputs, &modal.inputs, u_free),
                    Beside::Banded { step, qu: gathered, increment } => {
                        let p = dense.len();
                        for (j, &d) in dense.iter().enumerate() {
                            gathered[j] = qu[d];
                            gathered[p + j] = qu[n + d];
                        }
                        let (q_m, u_m) = gathered.split_at(p);
                        step.increment(q_m, u_m, increment);
                        for (j, &d) in dense.iter().enumerate() {
                            u_free[d] = u[d] + increment[j];
                        }
                        for &(k, amplitude) in inputs {
                            for (j, &d) in dense.iter().enumerate() {
                                u_free[d] += amplitude * modal.inputs[k][j];
                            }
                        }
                    }
                }
                for b in &mut modal.blocks {
                    b.advance(inputs);
                }
            }
        }
    }

    /// Adds S⁻¹ e_d p for a generalised impulse p [N s] on DOF d before the laws are solved:
    /// into `u_free` on the DOFs beside the blocks (`dense`), into the block that reads d.
    pub(super) fn impulse(&mut self, s_inv: &Inverse, dense: &[usize], d: usize, p: f64, u_free: &mut [f64]) {
        let column = s_inv.column(d);
        let Self::Modal(modal) = self else {
            axpy(u_free, p, column);
            return;
        };
        for &i in dense {
            u_free[i] += p * column[i];
        }
        // A DOF belongs to one block at most.
        let taken = modal.blocks.iter_mut().any(|b| b.impulse(d, p));
        assert!(
            taken || dense.binary_search(&d).is_ok(),
            "a smooth force on DOF {d}, which MoreauJean::with_forces was not told of"
        );
    }
}

/// Adds each excitation column's Δt S⁻¹ b a_k to u_free over every DOF, column by column.
fn all_inputs(inputs: &[(usize, f64)], input_response: &[DVector<f64>], u_free: &mut [f64]) {
    for &(k, amplitude) in inputs {
        axpy(u_free, amplitude, input_response[k].as_slice());
    }
}
