//! Moreau–Jean time-stepping of a linear mechanical system with set-valued links
//! (docs/numerics.md): midpoint active set, implicit linear forces (θ = ½), prox solver on the
//! Delassus problem, drift projection.
//!
//! Between contacts the scheme is the implicit midpoint rule on
//! M q̈ + (C + Ω G) q̇ + K q = f(t): A-stable, so the shaft's 59 kHz FE modes do not limit ΔtS.

use std::cell::OnceCell;

use nalgebra::DMatrix;

use crate::contact::{ActiveLaw, DelassusProblem, Link, LinkInput, SparseRow};
use crate::spin::SpinSchedule;

mod banded;
mod dense;
mod free_flight;
mod gaps;
mod kernels;
mod live_space;
mod modal;
mod modal_block;
mod operators;
mod parameters;
mod positions;
mod simd;
mod system;

use banded::BandedStep;
pub use free_flight::FreeFlightForm;
use free_flight::FreeFlightStep;
pub use gaps::MAX_LINKS;
use gaps::{Gap, LinkSet};
use live_space::LiveSpace;
pub use modal::Decompositions;
use operators::{banded_operators, banded_step, build_operators, modal_blocks, modal_candidates, Operators};
pub use parameters::{
    whole_steps, FreeFlight, Statistics, StepError, TimeSteppingParameters, BANDED_MIN_DOFS, MODAL_MAX_DOFS,
    MODAL_MIN_DOFS,
};
pub use positions::PositionMap;
pub use system::{Excitation, LinearSystem, SmoothForces, Unbalance};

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
    /// How step 2 evaluates the free flight.
    flight: FreeFlightStep,
    /// What the step reads: the operators, the sets of DOFs, the links' gaps.
    operators: StepOperators,
    /// What the step advances.
    state: State,
    /// What each step overwrites, sized once.
    scratch: Scratch,
}

/// What the step reads besides the model: fixed when the integrator is built, the operators
/// rebuilt when the spin moves.
#[derive(Debug)]
struct StepOperators {
    /// S⁻¹ and the excitation responses of the current spin speed.
    at_spin: Operators,
    /// M⁻¹ (n × n).
    mass_inv: DMatrix<f64>,
    /// The DOFs links and forces read, ascending: where the laws and forces take S⁻¹ and M⁻¹.
    read: Vec<usize>,
    /// DOFs outside modal blocks, ascending (every DOF without blocks).
    dense: Vec<usize>,
    /// Dense DOFs and the read DOFs of the modal blocks, ascending: the entries a step updates.
    /// Their q and u are physical, updated by each step, never rebuilt from the modal state.
    live: Vec<usize>,
    /// Position of each DOF in `live` (`usize::MAX` for a DOF a modal block holds alone).
    live_at: Vec<usize>,
    /// S⁻¹, M⁻¹ and the laws' vectors on the live DOFs.
    space: LiveSpace,
    /// Per link: how its gap is evaluated.
    gaps: Vec<Gap>,
    /// The links with a gap (unilateral laws), the only kind the projection looks at.
    unilateral: LinkSet,
    /// Per link: the unilateral links whose DOFs projecting it moves.
    projection_couples: Vec<LinkSet>,
}

/// The integrator's state: (q, u) at t_n, the links' impulses of the last step (the warm start)
/// and the effort so far.
#[derive(Debug)]
struct State {
    /// Physical q and u: every entry of a dense DOF, the read DOFs of a modal block (the
    /// others are NaN, their state is the block's).
    q: Vec<f64>,
    u: Vec<f64>,
    /// The full (q, u), rebuilt from the modal state on first request after a step.
    full: OnceCell<(Vec<f64>, Vec<f64>)>,
    /// t0 [s] and the steps taken since: t_n = t0 + n·Δt.
    t0: f64,
    step: u64,
    /// Per link, its impulses of the last step.
    results: Vec<LinkImpulse>,
    stats: Statistics,
}

/// Vectors each step overwrites, sized once.
#[derive(Debug)]
struct Scratch {
    /// The smooth forces (DOF, force) of the step.
    nonlinear: Vec<(usize, f64)>,
    /// [q_M; u_M] over all DOFs.
    qu: Vec<f64>,
    u_free: Vec<f64>,
    /// The active links, their laws, W's rows and rheonomic terms.
    active_links: Vec<usize>,
    laws: Vec<ActiveLaw>,
    rows: Vec<SparseRow>,
    rheonomic: Vec<f64>,
    /// Amplitudes (column, value) of the excitation columns acting in the step.
    inputs: Vec<(usize, f64)>,
    problem: DelassusProblem,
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
        Self::with_forces(params, system, excitations, links, spin, &[], &Decompositions::default())
    }

    /// An integrator at rest at t0 = 0 whose smooth forces ([`Self::step_with`]) act on and read
    /// `force_dofs` only: those stay physical in a modal block, as the links' DOFs do. A modal
    /// block's decomposition made before for the same map is taken from `decompositions`.
    pub fn with_forces(
        params: TimeSteppingParameters,
        system: LinearSystem,
        excitations: Vec<Excitation>,
        links: Vec<Box<dyn Link>>,
        spin: SpinSchedule,
        force_dofs: &[usize],
        decompositions: &Decompositions,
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
        let blocks = dense_ops.as_ref().map_or(Vec::new(), |(ops, map)| {
            modal_blocks(&candidates, (ops, map), &mass_inv, dt, &read, decompositions)
        });
        let in_modal = |d: usize| blocks.iter().any(|b| b.dofs.binary_search(&d).is_ok());
        let dense: Vec<usize> = (0..n).filter(|&d| !in_modal(d)).collect();
        let live: Vec<usize> = (0..n).filter(|&d| !in_modal(d) || read.binary_search(&d).is_ok()).collect();
        let mut live_at = vec![usize::MAX; n];
        live.iter().enumerate().for_each(|(at, &d)| live_at[d] = at);
        let mut banded = banded_step(&system, &dense, params.free_flight, dt, omega);
        // Without modal blocks a banded step covers every DOF and needs S⁻¹ at the read DOFs only.
        let (at_spin, free_map) = match (dense_ops, &mut banded) {
            (Some((ops, map)), _) => (ops, Some(map)),
            (None, Some(b)) => (banded_operators(b, &excitations, dt, omega, &read), None),
            (None, None) => build_operators(&system, &excitations, dt, omega).map(|(ops, map)| (ops, Some(map)))?,
        };
        let flight = FreeFlightStep::new(blocks, &dense, banded, free_map, &at_spin.input_response);
        let max_rows = 2 * links.len();
        let ops_columns = at_spin.input_response.len();
        let mut problem = DelassusProblem::default();
        problem.reset(max_rows);
        let at_rest = LinkInput { q: &vec![0.0; n], spin: 0.0 };
        let gaps: Vec<Gap> = links.iter().map(|l| Gap::of(l.as_ref(), &at_rest)).collect();
        let unilateral = LinkSet::from_fn(links.len(), |a| gaps[a] != Gap::Never);
        let projection_couples = projection_couples(&links, &gaps, &mass_inv);
        let space = LiveSpace::new(live.len(), max_rows);
        let operators = StepOperators {
            at_spin,
            mass_inv,
            read,
            dense,
            live,
            live_at,
            space,
            gaps,
            unilateral,
            projection_couples,
        };
        let state = State {
            q: vec![0.0; n],
            u: vec![0.0; n],
            full: OnceCell::new(),
            t0: 0.0,
            step: 0,
            results: vec![LinkImpulse::default(); links.len()],
            stats: Statistics::default(),
        };
        let scratch = Scratch {
            nonlinear: Vec::with_capacity(n),
            qu: vec![0.0; 2 * n],
            u_free: vec![0.0; n],
            active_links: Vec::with_capacity(links.len()),
            laws: Vec::with_capacity(links.len()),
            rows: Vec::with_capacity(max_rows),
            rheonomic: Vec::with_capacity(max_rows),
            inputs: Vec::with_capacity(ops_columns),
            problem,
            generalised_impulse: vec![0.0; n],
        };
        let mut integrator = Self { params, system, excitations, links, spin, flight, operators, state, scratch };
        integrator.operators.live_operators();
        integrator.set_state(0.0, &vec![0.0; n], &vec![0.0; n]);
        Ok(integrator)
    }

    /// Sets the state (q, u) at time `t`; the step counter restarts at 0 from there.
    pub fn set_state(&mut self, t: f64, q: &[f64], u: &[f64]) {
        self.state.q.copy_from_slice(q);
        self.state.u.copy_from_slice(u);
        for b in self.flight.blocks_mut() {
            b.set_state(q, u);
        }
        self.forget_unread();
        self.state.t0 = t;
        self.state.step = 0;
    }

    /// NaN in the entries of q and u that the modal blocks hold: a read of one is loud.
    fn forget_unread(&mut self) {
        self.state.full.take();
        if !matches!(self.flight, FreeFlightStep::Modal(_)) {
            return;
        }
        let mut live = self.operators.live.iter().peekable();
        for d in 0..self.state.q.len() {
            if live.next_if_eq(&&d).is_none() {
                self.state.q[d] = f64::NAN;
                self.state.u[d] = f64::NAN;
            }
        }
    }

    /// The blocks kept in modal coordinates: (DOFs, modal coordinates, residual, condition).
    pub fn modal_blocks(&self) -> Vec<(usize, usize, f64, f64)> {
        self.flight.blocks().iter().map(|b| (b.dofs.len(), b.modes(), b.residual, b.condition)).collect()
    }

    /// The DOFs in modal coordinates, banded and dense.
    pub fn free_flight_form(&self) -> FreeFlightForm {
        self.flight.form(self.operators.dense.len())
    }

    /// The DOFs stepped by banded matrices and their half-bandwidth, if any are.
    pub fn banded(&self) -> Option<(usize, usize)> {
        self.flight.banded().map(|b| (b.dofs(), b.half_bandwidth()))
    }

    /// Current time t_n = t0 + n·Δt [s] (never accumulated).
    pub fn time(&self) -> f64 {
        self.state.t0 + self.state.step as f64 * self.params.dt
    }

    /// Steps taken since the last `set_state`.
    pub fn step_index(&self) -> u64 {
        self.state.step
    }

    /// Generalised positions q (rebuilt from the modal coordinates where a block has them).
    pub fn q(&self) -> &[f64] {
        match self.flight {
            FreeFlightStep::Modal(_) => &self.full_state().0,
            _ => &self.state.q,
        }
    }

    /// Generalised velocities u (rebuilt from the modal coordinates where a block has them).
    pub fn u(&self) -> &[f64] {
        match self.flight {
            FreeFlightStep::Modal(_) => &self.full_state().1,
            _ => &self.state.u,
        }
    }

    /// q of one DOF at the current state: one row of the reconstruction, not all of [`Self::q`].
    pub fn position(&self, dof: usize) -> f64 {
        if self.operators.live_at[dof] != usize::MAX {
            return self.state.q[dof];
        }
        self.flight.blocks().iter().find_map(|b| b.position(dof)).unwrap_or(self.state.q[dof])
    }

    fn full_state(&self) -> &(Vec<f64>, Vec<f64>) {
        self.state.full.get_or_init(|| {
            let (mut q, mut u) = (self.state.q.clone(), self.state.u.clone());
            for b in self.flight.blocks() {
                b.reconstruct(&mut q, &mut u);
            }
            for &d in &self.operators.live {
                (q[d], u[d]) = (self.state.q[d], self.state.u[d]);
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
        &self.state.results
    }

    /// Solver statistics.
    pub fn statistics(&self) -> Statistics {
        self.state.stats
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
        let n = self.state.q.len();
        let t_n = self.time();
        let t_m = t_n + 0.5 * dt;
        let omega = self.spin.omega(t_m);
        if (omega - self.operators.at_spin.omega).abs() > self.params.spin_tolerance {
            self.rebuild(omega)?;
        }
        self.state.full.take();
        // 1. Midpoint positions of the live DOFs (their q_n, u_n are physical).
        let ((q_m, u_m), (q, u)) = (self.scratch.qu.split_at_mut(n), (&self.state.q[..n], &self.state.u[..n]));
        for &i in &self.operators.live {
            q_m[i] = q[i] + 0.5 * dt * u[i];
            u_m[i] = u[i];
        }
        // 2. Free velocities with the linear forces implicit.
        self.excitation_inputs(t_m, omega);
        let (ops, scratch) = (&self.operators, &mut self.scratch);
        let input_response = &ops.at_spin.input_response;
        self.flight.evaluate(
            &ops.dense,
            &scratch.qu,
            &self.state.u,
            &scratch.inputs,
            input_response,
            &mut scratch.u_free,
        );
        scratch.nonlinear.clear();
        forces(t_m, &scratch.qu[..n], &self.state.u, &mut scratch.nonlinear);
        for &(d, force) in &scratch.nonlinear {
            self.flight.impulse(&ops.at_spin.s_inv, &ops.dense, d, dt * force, &mut scratch.u_free);
        }
        for b in self.flight.blocks() {
            b.read_velocity(&mut self.scratch.u_free);
        }
        // 3.–4. Active set at the midpoint, Delassus problem, prox solver.
        self.solve_laws(omega, t_n)?;
        // 5. New velocities and positions.
        self.apply_impulses();
        // W Λ on each modal block's read DOFs, added with the projection's shifts at the end.
        for b in self.flight.blocks_mut() {
            b.take_impulses(&mut self.scratch.generalised_impulse);
        }
        let (q, q_m, u) = (&mut self.state.q[..n], &self.scratch.qu[..n], &self.state.u[..n]);
        for &i in &self.operators.live {
            q[i] = q_m[i] + 0.5 * dt * u[i];
        }
        // 6. Drift projection onto g_N ≥ 0.
        if self.params.projection {
            self.project(omega);
        }
        self.state.step += 1;
        self.state.stats.steps += 1;
        // Σ 0·x stays zero unless some x is NaN or infinite: one test, not one per entry.
        let (q, u) = (&self.state.q[..n], &self.state.u[..n]);
        let mut finite = self.operators.live.iter().fold(0.0, |s, &i| s + 0.0 * q[i] + 0.0 * u[i]) == 0.0;
        // Each block's W Λ and shifts in one pass over its modes, which checks them too.
        for b in self.flight.blocks_mut() {
            finite &= b.commit();
        }
        if !finite {
            return Err(StepError::NotFinite { time: self.time(), step: self.state.step });
        }
        Ok(())
    }

    /// The operators for spin speed `omega`: the dense map or the banded step rebuilt with
    /// them. Modal blocks exist under a constant spin only, whose operators never move.
    fn rebuild(&mut self, omega: f64) -> Result<(), StepError> {
        let (dt, n) = (self.params.dt, self.state.q.len());
        let ops = &mut self.operators;
        match &mut self.flight {
            FreeFlightStep::Dense(map) => {
                (ops.at_spin, *map) = build_operators(&self.system, &self.excitations, dt, omega)?;
            }
            FreeFlightStep::Banded { step, .. } => {
                let dofs: Vec<usize> = (0..n).collect();
                let rebuilt = BandedStep::new(&self.system, &dofs, step.half_bandwidth(), dt, omega);
                **step = rebuilt.ok_or(StepError::SingularIteration { omega })?;
                ops.at_spin = banded_operators(step, &self.excitations, dt, omega, &ops.read);
            }
            FreeFlightStep::Modal(_) => return Ok(()),
        }
        ops.live_operators();
        Ok(())
    }

    /// The excitation columns acting at the midpoint t_M, with their amplitudes, into `inputs`.
    fn excitation_inputs(&mut self, t_m: f64, omega: f64) {
        let inputs = &mut self.scratch.inputs;
        inputs.clear();
        let phi = self.spin.angle(t_m);
        let mut k = 0;
        for e in &self.excitations {
            match *e {
                Excitation::Constant(_) => {
                    inputs.push((k, 1.0));
                    k += 1;
                }
                Excitation::Rotating { amplitude, phase, t_on, .. } => {
                    if t_m >= t_on {
                        let (fx, fy) = amplitude.force(phi + phase, omega, self.spin.acceleration(t_m));
                        inputs.extend([(k, fx), (k + 1, fy)]);
                    }
                    k += 2;
                }
            }
        }
    }
}

/// Which links a projection of each link moves: per link a, the unilateral links b ≠ a to
/// whose DOFs M⁻¹ couples a DOF of a.
fn projection_couples(links: &[Box<dyn Link>], gaps: &[Gap], mass_inv: &DMatrix<f64>) -> Vec<LinkSet> {
    let dofs: Vec<Vec<usize>> = links.iter().map(|l| l.dofs()).collect();
    let k = dofs.len();
    let couples = |a: usize, b: usize| {
        b != a && gaps[b] != Gap::Never && dofs[a].iter().any(|&i| dofs[b].iter().any(|&j| mass_inv[(j, i)] != 0.0))
    };
    (0..k).map(|a| LinkSet::from_fn(k, |b| couples(a, b))).collect()
}
