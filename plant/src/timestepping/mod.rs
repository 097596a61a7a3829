//! Moreau–Jean time-stepping of a linear mechanical system with set-valued links
//! (docs/numerics.md): midpoint active set, implicit linear forces (θ = ½), prox solver on the
//! Delassus problem, drift projection.
//!
//! Between contacts the scheme is the implicit midpoint rule on
//! M q̈ + (C + Ω G) q̇ + K q = f(t): A-stable, so the shaft's 59 kHz FE modes do not limit ΔtS.

use std::cell::OnceCell;

use nalgebra::DMatrix;

use crate::contact::{ActiveLaw, DelassusProblem, Link, LinkInput, SparseRow};
use crate::linalg::axpy;
use crate::spin::SpinSchedule;
use kernels::gemv_acc;

mod banded;
mod dense;
mod free_flight;
mod gaps;
mod kernels;
mod laws;
mod modal;
mod operators;
mod parameters;
mod simd;
mod system;

use banded::BandedStep;
use dense::DenseMap;
use free_flight::ModalBlock;
pub use free_flight::{FreeFlight, BANDED_MIN_DOFS, MODAL_MAX_DOFS, MODAL_MIN_DOFS};
pub use gaps::MAX_LINKS;
use gaps::{Gap, LinkSet};
use laws::LiveSpace;
use operators::{banded_operators, banded_step, build_operators, modal_blocks, modal_candidates, Operators};
pub use parameters::{Statistics, StepError, TimeSteppingParameters};
pub use system::{Excitation, LinearSystem, SmoothForces, Unbalance};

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

/// Per-link results of the last step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinkImpulse {
    /// Whether the law was active in the step.
    pub active: bool,
    /// Impulses Λ of its rows [N s] (normal, tangent).
    pub impulse: [f64; 2],
}

/// The Moreau–Jean integrator with its state.
#[derive(Debug)]
pub struct MoreauJean {
    params: TimeSteppingParameters,
    system: LinearSystem,
    excitations: Vec<Excitation>,
    links: Vec<Box<dyn Link>>,
    spin: SpinSchedule,
    ops: Operators,
    mass_inv: DMatrix<f64>,
    /// The DOFs links and forces read, ascending: where the laws and forces take S⁻¹ and M⁻¹.
    read: Vec<usize>,
    /// Physical q and u: every entry of a dense DOF, the read DOFs of a modal block (the
    /// others are NaN, their state is the block's).
    q: Vec<f64>,
    u: Vec<f64>,
    /// Blocks kept in modal coordinates.
    modal: Vec<ModalBlock>,
    /// DOFs outside modal blocks, ascending.
    dense: Vec<usize>,
    /// The free-flight map of the dense DOFs alone, when there are modal blocks and the dense
    /// DOFs are not banded.
    dense_map: Option<DenseMap>,
    /// The banded free flight of the dense DOFs, in `dense` order, when they are banded.
    banded: Option<BandedStep>,
    /// Δt S⁻¹ b of each excitation column on the dense DOFs, in `dense` order.
    dense_input: Vec<Vec<f64>>,
    /// Dense DOFs and the read DOFs of the modal blocks, ascending: the entries a step updates.
    /// Their q and u are physical, updated by each step, never rebuilt from the modal state.
    live: Vec<usize>,
    /// Position of each DOF in `live` (`usize::MAX` for a DOF a modal block holds alone).
    live_at: Vec<usize>,
    /// S⁻¹, M⁻¹ and the laws' vectors on the live DOFs.
    space: LiveSpace,
    /// The full (q, u), rebuilt from the modal state on first request after a step.
    full: OnceCell<(Vec<f64>, Vec<f64>)>,
    t0: f64,
    step: u64,
    stats: Statistics,
    // Scratch, sized once.
    nonlinear: Vec<(usize, f64)>,
    qu: Vec<f64>,
    u_free: Vec<f64>,
    results: Vec<LinkImpulse>,
    active_links: Vec<usize>,
    laws: Vec<ActiveLaw>,
    rows: Vec<SparseRow>,
    rheonomic: Vec<f64>,
    /// Per link: the unilateral links whose DOFs projecting it moves.
    projection_couples: Vec<LinkSet>,
    /// Per link: how its gap is evaluated.
    gaps: Vec<Gap>,
    /// The links with a gap (unilateral laws), the only kind the projection looks at.
    unilateral: LinkSet,
    /// Amplitudes (column, value) of the excitation columns acting in the step.
    inputs: Vec<(usize, f64)>,
    problem: DelassusProblem,
    dense_qu: Vec<f64>,
    dense_u_free: Vec<f64>,
    /// (W Λ)_d summed over the rows before a modal block takes it [N s].
    generalised_impulse: Vec<f64>,
}

impl MoreauJean {
    /// An integrator at rest at t0 = 0.
    pub fn new(
        params: TimeSteppingParameters,
        system: LinearSystem,
        excitations: Vec<Excitation>,
        links: Vec<Box<dyn Link>>,
        spin: SpinSchedule,
    ) -> Result<Self, StepError> {
        Self::with_forces(params, system, excitations, links, spin, &[])
    }

    /// An integrator at rest at t0 = 0 whose smooth forces ([`Self::step_with`]) act on and read
    /// `force_dofs` only: those stay physical in a modal block, as the links' DOFs do.
    pub fn with_forces(
        params: TimeSteppingParameters,
        system: LinearSystem,
        excitations: Vec<Excitation>,
        links: Vec<Box<dyn Link>>,
        spin: SpinSchedule,
        force_dofs: &[usize],
    ) -> Result<Self, StepError> {
        let n = system.dofs();
        if links.len() > MAX_LINKS {
            return Err(StepError::TooManyLinks { links: links.len() });
        }
        let mass_inv = system.mass.clone().cholesky().ok_or(StepError::MassNotDefinite)?.inverse();
        let (dt, omega) = (params.dt, spin.omega(0.5 * params.dt));
        let mut read: Vec<usize> = links.iter().flat_map(|l| l.dofs()).chain(force_dofs.iter().copied()).collect();
        read.sort_unstable();
        read.dedup();
        let candidates = match (params.free_flight, &spin) {
            (FreeFlight::Modal, SpinSchedule::Constant(_)) => modal_candidates(&system),
            _ => Vec::new(),
        };
        // The dense operators when a block may be modal: its decomposition starts from them.
        let dense_ops =
            if candidates.is_empty() { None } else { Some(build_operators(&system, &excitations, dt, omega)?) };
        let modal = dense_ops.as_ref().map_or(Vec::new(), |ops| modal_blocks(&candidates, ops, &mass_inv, dt, &read));
        let in_modal = |d: usize| modal.iter().any(|b| b.dofs.binary_search(&d).is_ok());
        let dense: Vec<usize> = (0..n).filter(|&d| !in_modal(d)).collect();
        let live: Vec<usize> = (0..n).filter(|&d| !in_modal(d) || read.binary_search(&d).is_ok()).collect();
        let mut live_at = vec![usize::MAX; n];
        live.iter().enumerate().for_each(|(at, &d)| live_at[d] = at);
        let space = LiveSpace::new(live.len(), 2 * links.len());
        let mut banded = banded_step(&system, &dense, params.free_flight, dt, omega);
        // Without modal blocks a banded step covers every DOF and needs S⁻¹ at the read DOFs only.
        let ops = match (dense_ops, &mut banded) {
            (Some(ops), _) => ops,
            (None, Some(b)) => banded_operators(b, &excitations, dt, omega, &read),
            (None, None) => build_operators(&system, &excitations, dt, omega)?,
        };
        let dense_map = match (&ops.free_map, modal.is_empty(), &banded) {
            (Some(map), false, None) => Some(DenseMap::new(map, &dense)),
            _ => None,
        };
        let dense_input = ops.input_response.iter().map(|r| dense.iter().map(|&d| r[d]).collect()).collect();
        let max_rows = 2 * links.len();
        let ops_columns = ops.input_response.len();
        let mut problem = DelassusProblem::default();
        problem.reset(max_rows);
        let p = dense.len();
        let at_rest = LinkInput { q: &vec![0.0; n], spin: 0.0 };
        let gaps: Vec<Gap> = links.iter().map(|l| Gap::of(l.as_ref(), &at_rest)).collect();
        let unilateral = LinkSet::from_fn(links.len(), |a| gaps[a] != Gap::Never);
        let mut integrator = Self {
            params,
            excitations,
            spin,
            ops,
            mass_inv,
            read,
            q: vec![0.0; n],
            u: vec![0.0; n],
            modal,
            dense,
            dense_map,
            banded,
            dense_input,
            live,
            live_at,
            space,
            full: OnceCell::new(),
            t0: 0.0,
            step: 0,
            stats: Statistics::default(),
            nonlinear: Vec::with_capacity(n),
            qu: vec![0.0; 2 * n],
            u_free: vec![0.0; n],
            results: vec![LinkImpulse::default(); links.len()],
            active_links: Vec::with_capacity(links.len()),
            laws: Vec::with_capacity(links.len()),
            rows: Vec::with_capacity(max_rows),
            rheonomic: Vec::with_capacity(max_rows),
            projection_couples: Vec::new(),
            gaps,
            unilateral,
            inputs: Vec::with_capacity(ops_columns),
            problem,
            links,
            system,
            dense_qu: vec![0.0; 2 * p],
            dense_u_free: vec![0.0; p],
            generalised_impulse: vec![0.0; n],
        };
        integrator.live_operators();
        integrator.projection_couples = integrator.projection_couples();
        integrator.set_state(0.0, &vec![0.0; n], &vec![0.0; n]);
        Ok(integrator)
    }

    /// Sets the state (q, u) at time `t`; the step counter restarts at 0 from there.
    pub fn set_state(&mut self, t: f64, q: &[f64], u: &[f64]) {
        self.q.copy_from_slice(q);
        self.u.copy_from_slice(u);
        for b in &mut self.modal {
            b.set_state(q, u);
        }
        self.forget_unread();
        self.t0 = t;
        self.step = 0;
    }

    /// NaN in the entries of q and u that the modal blocks hold: a read of one is loud.
    fn forget_unread(&mut self) {
        self.full.take();
        if self.modal.is_empty() {
            return;
        }
        let mut live = self.live.iter().peekable();
        for d in 0..self.q.len() {
            if live.next_if_eq(&&d).is_none() {
                self.q[d] = f64::NAN;
                self.u[d] = f64::NAN;
            }
        }
    }

    /// The blocks kept in modal coordinates: (DOFs, modal coordinates, residual, condition).
    pub fn modal_blocks(&self) -> Vec<(usize, usize, f64, f64)> {
        self.modal.iter().map(|b| (b.dofs.len(), b.modes(), b.residual, b.condition)).collect()
    }

    /// The DOFs in modal coordinates, banded and dense.
    pub fn free_flight_form(&self) -> FreeFlightForm {
        let (banded_dofs, half_bandwidth) = self.banded().unwrap_or((0, 0));
        FreeFlightForm {
            modal_dofs: self.modal.iter().map(|b| b.dofs.len()).sum(),
            banded_dofs,
            half_bandwidth,
            dense_dofs: self.dense.len() - banded_dofs,
        }
    }

    /// The DOFs stepped by banded matrices and their half-bandwidth, if any are.
    pub fn banded(&self) -> Option<(usize, usize)> {
        self.banded.as_ref().map(|b| (b.dofs(), b.half_bandwidth()))
    }

    /// Current time t_n = t0 + n·Δt [s] (never accumulated).
    pub fn time(&self) -> f64 {
        self.t0 + self.step as f64 * self.params.dt
    }

    /// Steps taken since the last `set_state`.
    pub fn step_index(&self) -> u64 {
        self.step
    }

    /// Generalised positions q (rebuilt from the modal coordinates where a block has them).
    pub fn q(&self) -> &[f64] {
        if self.modal.is_empty() {
            return &self.q;
        }
        &self.full_state().0
    }

    /// Generalised velocities u (rebuilt from the modal coordinates where a block has them).
    pub fn u(&self) -> &[f64] {
        if self.modal.is_empty() {
            return &self.u;
        }
        &self.full_state().1
    }

    /// q of one DOF at the current state: one row of the reconstruction, not all of [`Self::q`].
    pub fn position(&self, dof: usize) -> f64 {
        if self.live_at[dof] != usize::MAX {
            return self.q[dof];
        }
        self.modal.iter().find_map(|b| b.position(dof)).unwrap_or(self.q[dof])
    }

    /// A linear map y = C q of the positions (C over all plant DOFs), composed once with the
    /// modal blocks' reconstruction; evaluate it with [`Self::positions_through`].
    pub fn position_map(&self, c: &DMatrix<f64>) -> PositionMap {
        let dense = (0..c.nrows())
            .map(|i| self.dense.iter().map(|&d| (d, c[(i, d)])).filter(|&(_, cij)| cij != 0.0).collect())
            .collect();
        PositionMap { dense, modal: self.modal.iter().map(|b| b.compose(c)).collect(), dofs: self.q.len() }
    }

    /// y = C q at the current state for a map from [`Self::position_map`] of this integrator.
    pub fn positions_through(&self, map: &PositionMap, y: &mut [f64]) {
        map.through(&self.q, self.modal.iter().map(ModalBlock::coordinates), y);
    }

    /// A copy of what a [`PositionMap`] reads, into `state`: q (its dense DOFs' entries are
    /// the state's), then each modal block's coordinates. [`PositionMap::evaluate`] takes it
    /// elsewhere, later, or on another thread.
    pub fn position_state(&self, state: &mut Vec<f64>) {
        state.clear();
        state.extend_from_slice(&self.q);
        for b in &self.modal {
            state.extend_from_slice(b.coordinates());
        }
    }

    fn full_state(&self) -> &(Vec<f64>, Vec<f64>) {
        self.full.get_or_init(|| {
            let (mut q, mut u) = (self.q.clone(), self.u.clone());
            for b in &self.modal {
                b.reconstruct(&mut q, &mut u);
            }
            for &d in &self.live {
                (q[d], u[d]) = (self.q[d], self.u[d]);
            }
            (q, u)
        })
    }

    /// The linear system.
    pub fn system(&self) -> &LinearSystem {
        &self.system
    }

    /// The spin schedule.
    pub fn spin(&self) -> &SpinSchedule {
        &self.spin
    }

    /// The links, in the order of [`Self::link_impulses`].
    pub fn links(&self) -> &[Box<dyn Link>] {
        &self.links
    }

    /// Per-link impulses of the last step.
    pub fn link_impulses(&self) -> &[LinkImpulse] {
        &self.results
    }

    /// Solver statistics.
    pub fn statistics(&self) -> Statistics {
        self.stats
    }

    /// The parameters.
    pub fn parameters(&self) -> &TimeSteppingParameters {
        &self.params
    }

    /// One step of ΔtS from t_n to t_{n+1}.
    pub fn step(&mut self) -> Result<(), StepError> {
        self.step_with(&mut |_, _, _, _| {})
    }

    /// One step with extra smooth forces taken explicitly (docs/numerics.md, step 2: the actuators):
    /// `forces(t_M, q_M, u_n, out)` pushes (DOF, generalised force) pairs.
    pub fn step_with(&mut self, forces: &mut SmoothForces) -> Result<(), StepError> {
        let dt = self.params.dt;
        let n = self.q.len();
        let t_n = self.time();
        let t_m = t_n + 0.5 * dt;
        let omega = self.spin.omega(t_m);
        if (omega - self.ops.omega).abs() > self.params.spin_tolerance {
            // Modal blocks exist under a constant spin only, so only the dense operators and the
            // banded step are rebuilt.
            self.ops = match &self.banded {
                Some(b) => {
                    let rebuilt = BandedStep::new(&self.system, &self.dense, b.half_bandwidth(), dt, omega);
                    let b = self.banded.insert(rebuilt.ok_or(StepError::SingularIteration { omega })?);
                    banded_operators(b, &self.excitations, dt, omega, &self.read)
                }
                None => build_operators(&self.system, &self.excitations, dt, omega)?,
            };
            self.live_operators();
        }
        self.full.take();
        // 1. Midpoint positions of the live DOFs (their q_n, u_n are physical).
        let ((q_m, u_m), (q, u)) = (self.qu.split_at_mut(n), (&self.q[..n], &self.u[..n]));
        for &i in &self.live {
            q_m[i] = q[i] + 0.5 * dt * u[i];
            u_m[i] = u[i];
        }
        // 2. Free velocities with the linear forces implicit.
        self.excitation_inputs(t_m, omega);
        self.free_flight();
        self.nonlinear.clear();
        forces(t_m, &self.qu[..n], &self.u, &mut self.nonlinear);
        for f in 0..self.nonlinear.len() {
            let (d, force) = self.nonlinear[f];
            self.impulse(d, dt * force);
        }
        for b in &self.modal {
            b.read_velocity(&mut self.u_free);
        }
        // 3.–4. Active set at the midpoint, Delassus problem, prox solver.
        self.solve_laws(omega, t_n)?;
        // 5. New velocities and positions.
        self.apply_impulses();
        // W Λ on each modal block's read DOFs, added with the projection's shifts at the end.
        for b in &mut self.modal {
            b.take_impulses(&mut self.generalised_impulse);
        }
        let (q, q_m, u) = (&mut self.q[..n], &self.qu[..n], &self.u[..n]);
        for &i in &self.live {
            q[i] = q_m[i] + 0.5 * dt * u[i];
        }
        // 6. Drift projection onto g_N ≥ 0.
        if self.params.projection {
            self.project(omega);
        }
        self.step += 1;
        self.stats.steps += 1;
        // Σ 0·x stays zero unless some x is NaN or infinite: one test, not one per entry.
        let (q, u) = (&self.q[..n], &self.u[..n]);
        let mut finite = self.live.iter().fold(0.0, |s, &i| s + 0.0 * q[i] + 0.0 * u[i]) == 0.0;
        // Each block's W Λ and shifts in one pass over its modes, which checks them too.
        for b in &mut self.modal {
            finite &= b.commit();
        }
        if !finite {
            return Err(StepError::NotFinite { time: self.time(), step: self.step });
        }
        Ok(())
    }

    /// The excitation columns acting at the midpoint t_M, with their amplitudes, into `inputs`.
    fn excitation_inputs(&mut self, t_m: f64, omega: f64) {
        self.inputs.clear();
        let phi = self.spin.angle(t_m);
        let mut k = 0;
        for e in &self.excitations {
            match *e {
                Excitation::Constant(_) => {
                    self.inputs.push((k, 1.0));
                    k += 1;
                }
                Excitation::Rotating { amplitude, phase, t_on, .. } => {
                    if t_m >= t_on {
                        let (fx, fy) = amplitude.force(phi + phase, omega, self.spin.acceleration(t_m));
                        self.inputs.extend([(k, fx), (k + 1, fy)]);
                    }
                    k += 2;
                }
            }
        }
    }

    /// u_free = u_n + P [q_M; u_n] + Σ a_k Δt S⁻¹ b_k on the dense DOFs (P [q_M; u_n] by the
    /// banded step where there is one); Λ w + Σ a_k e_k on the modal blocks.
    fn free_flight(&mut self) {
        let (n, p) = (self.q.len(), self.dense.len());
        match (&mut self.banded, &self.dense_map) {
            (Some(banded), _) => {
                // With modal blocks the dense DOFs are a subset: their (q_M, u_n) gathered in order.
                let (q_m, u) = if self.modal.is_empty() {
                    self.qu.split_at(n)
                } else {
                    for (j, &d) in self.dense.iter().enumerate() {
                        self.dense_qu[j] = self.qu[d];
                        self.dense_qu[p + j] = self.qu[n + d];
                    }
                    self.dense_qu.split_at(p)
                };
                banded.increment(q_m, u, &mut self.dense_u_free);
                for (j, &d) in self.dense.iter().enumerate() {
                    self.u_free[d] = self.u[d] + self.dense_u_free[j];
                }
                self.dense_inputs();
            }
            (None, None) => {
                self.u_free.copy_from_slice(&self.u);
                let map = self.ops.free_map.as_ref().expect("the dense operators without a banded step");
                gemv_acc(&mut self.u_free, map, &self.qu);
                self.dense_inputs();
            }
            (None, Some(map)) => {
                map.increment(&self.dense, &self.qu, &self.inputs, &self.dense_input, &mut self.u_free)
            }
        }
        for b in &mut self.modal {
            b.advance(&self.inputs);
        }
    }

    /// Adds each excitation column's Δt S⁻¹ b a_k to the dense DOFs' u_free, column by column.
    fn dense_inputs(&mut self) {
        for &(k, amplitude) in &self.inputs {
            if self.modal.is_empty() {
                axpy(&mut self.u_free, amplitude, self.ops.input_response[k].as_slice());
            } else {
                for (j, &d) in self.dense.iter().enumerate() {
                    self.u_free[d] += amplitude * self.dense_input[k][j];
                }
            }
        }
    }

    /// Adds S⁻¹ e_d p for a generalised impulse p [N s] on DOF d before the laws are solved.
    fn impulse(&mut self, d: usize, p: f64) {
        let column = self.ops.s_inv.column(d);
        if self.modal.is_empty() {
            axpy(&mut self.u_free, p, column);
            return;
        }
        for &i in &self.dense {
            self.u_free[i] += p * column[i];
        }
        // A DOF belongs to one block at most.
        let taken = self.modal.iter_mut().any(|b| b.impulse(d, p));
        assert!(
            taken || self.dense.binary_search(&d).is_ok(),
            "a smooth force on DOF {d}, which MoreauJean::with_forces was not told of"
        );
    }
}
