//! The operators of one spin speed: S⁻¹, the dense free-flight map and the excitation
//! responses, the modal blocks built from them, and the banded step (docs/numerics.md).

use nalgebra::{DMatrix, DVector};

use super::banded::{half_bandwidth, BandedStep};
use super::modal::Decompositions;
use super::modal_block::{coupled_blocks, BlockOperators, ModalBlock};
use super::parameters::{FreeFlight, BANDED_MIN_DOFS, MODAL_MAX_DOFS, MODAL_MIN_DOFS};
use super::{Excitation, LinearSystem, StepError};

/// S⁻¹ by columns: every column (the dense operators), or only those at the DOFs links and
/// forces read (the banded operators), which is all the laws and the forces take of it.
#[derive(Debug, Clone)]
pub(super) enum Inverse {
    /// S⁻¹ (n × n).
    Dense(DMatrix<f64>),
    /// (DOF, S⁻¹ e_DOF over all n DOFs), ascending in DOF.
    Columns(Vec<(usize, Vec<f64>)>),
}

impl Inverse {
    /// S⁻¹ e_d over all DOFs; `d` must be a DOF a link or a force reads unless S⁻¹ is dense.
    pub(super) fn column(&self, d: usize) -> &[f64] {
        match self {
            Inverse::Dense(m) => {
                let n = m.nrows();
                &m.as_slice()[d * n..(d + 1) * n]
            }
            Inverse::Columns(columns) => {
                let at = columns.binary_search_by_key(&d, |(e, _)| *e);
                &columns[at.unwrap_or_else(|_| panic!("S⁻¹ e_{d} of a DOF no link or force reads"))].1
            }
        }
    }
}

/// Operators that depend on Ω and Δt, rebuilt when the spin changes.
#[derive(Debug, Clone)]
pub(super) struct Operators {
    /// Ω the operators were built for [rad/s].
    pub(super) omega: f64,
    /// S⁻¹, S = M + ½Δt(C + ΩG) + ¼Δt² K.
    pub(super) s_inv: Inverse,
    /// Δt S⁻¹ b for each excitation vector, in excitation order (x then y for rotating ones).
    pub(super) input_response: Vec<DVector<f64>>,
}

/// The excitation vectors b in excitation order (x then y for rotating ones).
fn excitation_vectors(excitations: &[Excitation]) -> impl Iterator<Item = &DVector<f64>> {
    excitations.iter().flat_map(|e| match e {
        Excitation::Constant(b) => vec![b],
        Excitation::Rotating { x, y, .. } => vec![x, y],
    })
}

/// The dense operators, S⁻¹ by an LU inverse, O(n³), and the dense free-flight map
/// P = −Δt S⁻¹ [K | C + ΩG] (n × 2n): u_free = u_n + P [q_M; u_n] + Δt S⁻¹ f.
pub(super) fn build_operators(
    system: &LinearSystem,
    excitations: &[Excitation],
    dt: f64,
    omega: f64,
) -> Result<(Operators, DMatrix<f64>), StepError> {
    let n = system.dofs();
    let d = &system.damping + &system.gyroscopic * omega;
    let s = &system.mass + &d * (0.5 * dt) + &system.stiffness * (0.25 * dt * dt);
    let s_inv = s.lu().try_inverse().ok_or(StepError::SingularIteration { omega })?;
    let mut kd = DMatrix::zeros(n, 2 * n);
    kd.view_mut((0, 0), (n, n)).copy_from(&system.stiffness);
    kd.view_mut((0, n), (n, n)).copy_from(&d);
    let free_map = &s_inv * kd * (-dt);
    let input_response = excitation_vectors(excitations).map(|b| &s_inv * b * dt).collect();
    Ok((Operators { omega, s_inv: Inverse::Dense(s_inv), input_response }, free_map))
}

/// The operators of a rig stepped banded throughout (`banded` over every DOF): S⁻¹'s columns at
/// the `read` DOFs and the excitation responses by banded solves, O(n b) each.
pub(super) fn banded_operators(
    banded: &mut BandedStep,
    excitations: &[Excitation],
    dt: f64,
    omega: f64,
    read: &[usize],
) -> Operators {
    let n = banded.dofs();
    let mut solve = |r: &[f64]| {
        let mut x = vec![0.0; n];
        banded.solve(r, &mut x);
        x
    };
    let mut unit = vec![0.0; n];
    let columns = read
        .iter()
        .map(|&d| {
            unit[d] = 1.0;
            let column = solve(&unit);
            unit[d] = 0.0;
            (d, column)
        })
        .collect();
    let input_response = excitation_vectors(excitations).map(|b| DVector::from_vec(solve(b.as_slice())) * dt).collect();
    Operators { omega, s_inv: Inverse::Columns(columns), input_response }
}

/// The blocks of coupled DOFs with between [`MODAL_MIN_DOFS`] and [`MODAL_MAX_DOFS`] DOFs: the
/// candidates for modal coordinates.
pub(super) fn modal_candidates(system: &LinearSystem) -> Vec<Vec<usize>> {
    let blocks = coupled_blocks(&[&system.mass, &system.damping, &system.gyroscopic, &system.stiffness]);
    blocks.into_iter().filter(|dofs| (MODAL_MIN_DOFS..=MODAL_MAX_DOFS).contains(&dofs.len())).collect()
}

/// The `candidates` whose step map diagonalises cleanly, in modal coordinates, from dense
/// operators and their map `free_map` (none from banded ones); `read` are the DOFs links and
/// forces use; a decomposition made before for the same map is taken from `decompositions`.
pub(super) fn modal_blocks(
    candidates: &[Vec<usize>],
    (ops, free_map): (&Operators, &DMatrix<f64>),
    mass_inv: &DMatrix<f64>,
    dt: f64,
    read: &[usize],
    decompositions: &Decompositions,
) -> Vec<ModalBlock> {
    let Inverse::Dense(s_inv) = &ops.s_inv else {
        return Vec::new();
    };
    candidates
        .iter()
        .filter_map(|dofs| {
            let read: Vec<usize> = read.iter().copied().filter(|d| dofs.binary_search(d).is_ok()).collect();
            ModalBlock::new(
                &BlockOperators { dofs, read: &read, free_map, s_inv, mass_inv, excitation: &ops.input_response, dt },
                decompositions,
            )
        })
        .collect()
}

/// The banded step of the DOFs outside modal blocks (`dense`, ascending) when `free_flight`
/// asks for it: always under [`FreeFlight::Banded`], under [`FreeFlight::Modal`] when there are
/// at least [`BANDED_MIN_DOFS`] of them and their half-bandwidth is at most a quarter of their
/// number (then the band costs less than half the dense product). `None` also if a pivot of S
/// vanishes without pivoting; the dense map then serves.
pub(super) fn banded_step(
    system: &LinearSystem,
    dense: &[usize],
    free_flight: FreeFlight,
    dt: f64,
    omega: f64,
) -> Option<BandedStep> {
    if dense.is_empty() || free_flight == FreeFlight::Dense {
        return None;
    }
    let half = half_bandwidth(&[&system.mass, &system.damping, &system.gyroscopic, &system.stiffness], dense);
    let banded = dense.len() >= BANDED_MIN_DOFS && 4 * half <= dense.len();
    if free_flight == FreeFlight::Modal && !banded {
        return None;
    }
    BandedStep::new(system, dense, half, dt, omega)
}
