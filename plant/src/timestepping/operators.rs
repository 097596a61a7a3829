//! The operators of one spin speed: S⁻¹, the dense free-flight map and the excitation
//! responses, the modal blocks built from them, and the banded step (docs/numerics.md).

use nalgebra::{DMatrix, DVector};

use super::banded::{half_bandwidth, BandedStep};
use super::free_flight::{coupled_blocks, BlockOperators, ModalBlock};
use super::{Excitation, FreeFlight, LinearSystem, StepError, BANDED_MIN_DOFS, MODAL_MAX_DOFS, MODAL_MIN_DOFS};

/// Operators that depend on Ω and Δt, rebuilt when the spin changes.
#[derive(Debug, Clone)]
pub(super) struct Operators {
    /// Ω the operators were built for [rad/s].
    pub(super) omega: f64,
    /// S⁻¹, S = M + ½Δt(C + ΩG) + ¼Δt² K.
    pub(super) s_inv: DMatrix<f64>,
    /// −Δt S⁻¹ [K | C + ΩG]: u_free = u_n + P [q_M; u_n] + Δt S⁻¹ f.
    pub(super) free_map: DMatrix<f64>,
    /// Δt S⁻¹ b for each excitation vector, in excitation order (x then y for rotating ones).
    pub(super) input_response: Vec<DVector<f64>>,
}

pub(super) fn build_operators(
    system: &LinearSystem,
    excitations: &[Excitation],
    dt: f64,
    omega: f64,
) -> Result<Operators, StepError> {
    let n = system.dofs();
    let d = &system.damping + &system.gyroscopic * omega;
    let s = &system.mass + &d * (0.5 * dt) + &system.stiffness * (0.25 * dt * dt);
    let s_inv = s.lu().try_inverse().ok_or(StepError::SingularIteration { omega })?;
    let mut kd = DMatrix::zeros(n, 2 * n);
    kd.view_mut((0, 0), (n, n)).copy_from(&system.stiffness);
    kd.view_mut((0, n), (n, n)).copy_from(&d);
    let free_map = &s_inv * kd * (-dt);
    let mut input_response = Vec::new();
    for e in excitations {
        match e {
            Excitation::Constant(b) => input_response.push(&s_inv * b * dt),
            Excitation::Rotating { x, y, .. } => {
                input_response.push(&s_inv * x * dt);
                input_response.push(&s_inv * y * dt);
            }
        }
    }
    Ok(Operators { omega, s_inv, free_map, input_response })
}

/// The blocks of coupled DOFs with between [`MODAL_MIN_DOFS`] and [`MODAL_MAX_DOFS`] DOFs whose
/// step map diagonalises cleanly, in modal coordinates; `read` are the DOFs links and forces use.
pub(super) fn modal_blocks(
    system: &LinearSystem,
    ops: &Operators,
    mass_inv: &DMatrix<f64>,
    dt: f64,
    read: &[usize],
) -> Vec<ModalBlock> {
    let blocks = coupled_blocks(&[&system.mass, &system.damping, &system.gyroscopic, &system.stiffness]);
    blocks
        .iter()
        .filter(|dofs| (MODAL_MIN_DOFS..=MODAL_MAX_DOFS).contains(&dofs.len()))
        .filter_map(|dofs| {
            let read: Vec<usize> = read.iter().copied().filter(|d| dofs.binary_search(d).is_ok()).collect();
            ModalBlock::new(&BlockOperators {
                dofs,
                read: &read,
                free_map: &ops.free_map,
                s_inv: &ops.s_inv,
                mass_inv,
                excitation: &ops.input_response,
                dt,
            })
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
