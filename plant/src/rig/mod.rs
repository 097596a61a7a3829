//! The rig assembled from its typed parameters (a scenario maps onto them): the reduced rotor
//! and the ring as one linear system, the unbalance, the spin and the rotor–ring contact.
//!
//! Plant DOFs: the reduced rotor coordinates, then the ring's x_a, y_a. The passive ring is held
//! by its stiff mount (k_fix, c_fix) at the origin; the active ring sits on its return springs
//! k_c, moved by the electromagnets, with guidance friction and end stops as set-valued links.
//! Links: 0 the rotor–ring contact, then (active) guidance x, y and the stops +x, −x, +y, −y.

mod modes;
mod parameters;

pub use modes::RotorModes;
pub use parameters::{
    actuator_parameters, rotor_definition, rpm_to_rad_per_s, spin_schedule, time_stepping_parameters, ActuatedRing,
    RigParameters, RingMount,
};

use nalgebra::{DMatrix, DVector};
use protocol::{ActuatorCommand, SensorFrame};

use crate::actuator::{ActuatorParameters, Coils};
use crate::contact::{LinearContact, LinearFriction, Link, RingContact, SparseRow};
use crate::linalg::block_diagonal;
use crate::rotor::reduction::ReductionError;
use crate::rotor::{dof, Disc, ReducedRotor, RotorDefinition, RotorError, RotorModel};
use crate::scenario::Scenario;
use crate::timestepping::{whole_steps, Decompositions, Excitation, LinearSystem, MoreauJean, PositionMap, StepError};

/// Why the rig could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// The rotor (free, or with the aux node pinned) cannot be assembled from the scenario.
    #[error(transparent)]
    Rotor(#[from] RotorError),
    /// The reduction of the rotor with the ring disc's node kept physical failed.
    #[error(transparent)]
    Reduction(#[from] ReductionError),
    /// The Moreau–Jean integrator cannot be set up: M not positive definite, or S singular at the initial spin.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The rotor is not isotropic, so the complex form for its damped modes does not apply.
    #[error(transparent)]
    Complex(#[from] crate::rotor::complex::ComplexRotorError),
    /// The ring or the unbalance names a disc the rotor does not have.
    #[error("no disc named `{name}` on the rotor")]
    UnknownDisc {
        /// The name asked for.
        name: String,
    },
    /// The unbalance acts on a disc whose node is pinned.
    #[error("the unbalance disc `{name}` sits on a pinned node")]
    PinnedUnbalance {
        /// The disc's name.
        name: String,
    },
    /// ΔtC is not a whole number of plant steps ΔtS.
    #[error("the controller period {dt_controller} s is not a whole number of plant steps of {dt_plant} s")]
    NotMultiple {
        /// ΔtC [s].
        dt_controller: f64,
        /// ΔtS [s].
        dt_plant: f64,
    },
}

/// The assembled rig: integrator plus the maps from plant DOFs to what is measured. Its state
/// advances only through [`Rig::step`] and [`Rig::step_period`], which apply the actuators.
#[derive(Debug)]
pub struct Rig {
    /// The integrator with its state.
    integrator: MoreauJean,
    /// The full FE rotor (for modes and frequency responses).
    rotor: RotorModel,
    /// The reduced rotor (its basis maps plant DOFs to FE DOFs).
    reduced: ReducedRotor,
    /// Plant DOF of the rotor centre at the aux disc (x, y).
    rotor_dofs: (usize, usize),
    /// Plant DOF of the ring centre (x, y).
    ring_dofs: (usize, usize),
    /// Rows: u and v of every free node translation; columns: plant DOFs (composed with the
    /// integrator's modal coordinates).
    node_translations: PositionMap,
    /// Scratch for the node translations.
    translations: Vec<f64>,
    /// Plant steps N per controller period.
    steps_per_period: u64,
    /// ΔtC [s].
    dt_controller: f64,
    /// The actuators' force law (active mode only).
    actuator: Option<ActuatorParameters>,
    /// The coil currents and the command they follow.
    coils: Coils,
    /// The amplifier lag e^{−Δt/τ_i} over half a plant step and over a whole one [-].
    lag: [f64; 2],
}

/// What one plant step produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepResult {
    /// The rotor–ring normal impulse [N s].
    pub contact_impulse: f64,
    /// The end stops' normal impulses, summed [N s].
    pub stop_impulse: f64,
    /// Prox iterations of the step.
    pub iterations: usize,
}

/// What a run of plant steps produced: a controller period ([`Rig::step_period`]) or any
/// number of steps ([`Rig::step_many`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PeriodResult {
    /// Σ of the rotor–ring normal impulses [N s].
    pub contact_impulse: f64,
    /// Σ of the end-stop impulses [N s].
    pub stop_impulse: f64,
    /// Largest number of prox iterations in a step.
    pub max_iterations: usize,
    /// Steps whose rotor–ring normal impulse was above zero: the contact closed and carrying
    /// load [-].
    pub contact_steps: usize,
}

/// The ring guidance's Coulomb friction per axis (x, y) as links.
fn guidance_friction_links(force_limit: f64, ring: (usize, usize)) -> Vec<Box<dyn Link>> {
    [("x", ring.0), ("y", ring.1)]
        .into_iter()
        .map(|(axis, dof)| -> Box<dyn Link> {
            Box::new(LinearFriction {
                name: format!("guidance-{axis}"),
                row: SparseRow::new(&[(dof, 1.0)]),
                force_limit,
            })
        })
        .collect()
}

/// The active ring's guidance friction (x, y) and end stops (±x, ±y) as links.
fn ring_guidance_links(a: &ActuatedRing, ring: (usize, usize)) -> Vec<Box<dyn Link>> {
    let mut links = guidance_friction_links(a.guidance_friction, ring);
    for (axis, dof) in [("x", ring.0), ("y", ring.1)] {
        for (side, sign) in [("+", -1.0), ("-", 1.0)] {
            // g = stroke ∓ x ≥ 0.
            links.push(Box::new(LinearContact {
                name: format!("stop{side}{axis}"),
                normal: SparseRow::new(&[(dof, sign)]),
                gap_offset: a.stroke,
                tangent: None,
                mu: 0.0,
                restitution: a.stop_restitution,
            }));
        }
    }
    links
}

/// The disc of this name.
fn disc<'a>(def: &'a RotorDefinition, name: &str) -> Result<&'a Disc, RigError> {
    def.disc(name).ok_or_else(|| RigError::UnknownDisc { name: name.into() })
}

/// The rotor, its reduction with the ring disc's node physical, and that disc.
fn reduced_rotor(p: &RigParameters) -> Result<(RotorModel, Disc, ReducedRotor), RigError> {
    let rotor = p.rotor.assemble()?;
    let aux = disc(&p.rotor, &p.ring_disc)?.clone();
    let reduced = ReducedRotor::new(&rotor, aux.node, p.reduction)?;
    Ok((rotor, aux, reduced))
}

/// The reduced rotor and the ring as one linear system. Passive: the ring on its stiff mount.
/// Active: on the return springs; the guidance has only Coulomb friction (a link), no viscous
/// damping.
fn linear_system(p: &RigParameters, reduced: &ReducedRotor) -> LinearSystem {
    let (ring_stiffness, ring_damping) = match p.mount {
        RingMount::Passive { stiffness, damping, .. } => (stiffness, damping),
        RingMount::Actuated(a) => (a.return_stiffness, 0.0),
    };
    let eye = DMatrix::identity(2, 2);
    LinearSystem {
        mass: block_diagonal(&[&reduced.mass, &(&eye * p.ring_mass)]),
        damping: block_diagonal(&[&reduced.damping, &(&eye * ring_damping)]),
        gyroscopic: block_diagonal(&[&reduced.gyroscopic, &DMatrix::zeros(2, 2)]),
        stiffness: block_diagonal(&[&reduced.stiffness, &(&eye * ring_stiffness)]),
    }
}

/// The unbalance at its disc: a unit force on u (v) of the node is row u (v) of the reduction
/// basis, in the `n` plant DOFs.
fn unbalance(p: &RigParameters, rotor: &RotorModel, reduced: &ReducedRotor, n: usize) -> Result<Excitation, RigError> {
    let r = reduced.dofs();
    let mb = disc(&p.rotor, &p.unbalance_disc)?;
    let direction = |local: usize| {
        let free =
            rotor.free_index(mb.node, local).ok_or_else(|| RigError::PinnedUnbalance { name: mb.name.clone() })?;
        let mut f = DVector::zeros(n);
        f.rows_mut(0, r).copy_from(&reduced.basis.row(free).transpose());
        Ok::<_, RigError>(f)
    };
    Ok(Excitation::Rotating {
        x: direction(dof::U)?,
        y: direction(dof::V)?,
        amplitude: p.unbalance,
        phase: p.unbalance_phase,
        t_on: p.unbalance_on,
    })
}

/// Rows u and v of every free node translation in the `n` plant DOFs.
fn node_translation_map(def: &RotorDefinition, rotor: &RotorModel, reduced: &ReducedRotor, n: usize) -> DMatrix<f64> {
    let mut rows = Vec::new();
    for node in 0..def.nodes() {
        if let (Some(u), Some(v)) = (rotor.free_index(node, dof::U), rotor.free_index(node, dof::V)) {
            rows.push(u);
            rows.push(v);
        }
    }
    let mut map = DMatrix::zeros(rows.len(), n);
    for (i, &row) in rows.iter().enumerate() {
        for j in 0..reduced.dofs() {
            map[(i, j)] = reduced.basis[(row, j)];
        }
    }
    map
}

impl Rig {
    /// Index of the rotor–ring contact among the integrator's links.
    pub const CONTACT_LINK: usize = 0;
    /// Index of the first end stop among the links (active mode: after the two guidances).
    pub const FIRST_STOP_LINK: usize = 3;

    /// The rig a validated scenario describes.
    pub fn from_scenario(s: &Scenario) -> Result<Self, RigError> {
        Self::new(&RigParameters::of(s))
    }

    /// Assembles the rig: the reduced rotor and the ring as one linear system, the unbalance,
    /// the rotor–ring contact and (actuated) the ring's guidance and stops, the integrator at
    /// rest, and the map to the node translations. The rotor block is decomposed afresh.
    pub fn new(p: &RigParameters) -> Result<Self, RigError> {
        Self::with_decompositions(p, &Decompositions::default())
    }

    /// [`Self::new`] taking the rotor block's decomposition from `decompositions` if one was
    /// made there for the same map (a study's rigs of one rotor, speed and ΔtS).
    pub fn with_decompositions(p: &RigParameters, decompositions: &Decompositions) -> Result<Self, RigError> {
        let dt = p.time_stepping.dt;
        let steps = whole_steps(p.dt_controller, dt)
            .ok_or(RigError::NotMultiple { dt_controller: p.dt_controller, dt_plant: dt })?;
        let (rotor, aux, reduced) = reduced_rotor(p)?;
        let r = reduced.dofs();
        let n = r + 2;
        let rotor_dofs = (reduced.boundary_x, reduced.boundary_y);
        let ring_dofs = (r, r + 1);
        let contact = RingContact {
            name: "rotor-ring".into(),
            rotor: rotor_dofs,
            ring: Some(ring_dofs),
            clearance: p.clearance,
            radius: aux.radius,
            mu: p.mu,
            restitution: p.restitution,
        };
        let mut links: Vec<Box<dyn Link>> = vec![Box::new(contact)];
        let actuator = match p.mount {
            RingMount::Passive { guidance_friction, .. } => {
                if guidance_friction > 0.0 {
                    links.extend(guidance_friction_links(guidance_friction, ring_dofs));
                }
                None
            }
            RingMount::Actuated(a) => {
                links.extend(ring_guidance_links(&a, ring_dofs));
                Some(a.magnets)
            }
        };
        let integrator = MoreauJean::with_forces(
            p.time_stepping,
            linear_system(p, &reduced),
            vec![unbalance(p, &rotor, &reduced, n)?],
            links,
            p.spin.clone(),
            &[ring_dofs.0, ring_dofs.1],
            decompositions,
        )?;
        let node_translations = node_translation_map(&p.rotor, &rotor, &reduced, n);
        Ok(Self {
            translations: vec![0.0; node_translations.nrows()],
            node_translations: integrator.position_map(&node_translations),
            integrator,
            rotor,
            reduced,
            rotor_dofs,
            ring_dofs,
            steps_per_period: steps,
            dt_controller: p.dt_controller,
            lag: actuator.map_or([1.0, 1.0], |a| [a.lag(0.5 * dt), a.lag(dt)]),
            actuator,
            coils: Coils::default(),
        })
    }

    /// The integrator, to read its state, time, links and statistics.
    pub fn integrator(&self) -> &MoreauJean {
        &self.integrator
    }

    /// The full FE rotor (for modes and frequency responses).
    pub fn rotor(&self) -> &RotorModel {
        &self.rotor
    }

    /// The reduced rotor (its basis maps plant DOFs to FE DOFs).
    pub fn reduced(&self) -> &ReducedRotor {
        &self.reduced
    }

    /// Plant DOFs of the rotor centre at the aux disc (x, y).
    pub fn rotor_dofs(&self) -> (usize, usize) {
        self.rotor_dofs
    }

    /// Plant DOFs of the ring centre (x, y).
    pub fn ring_dofs(&self) -> (usize, usize) {
        self.ring_dofs
    }

    /// Coil control currents (i_x, i_y) [A].
    pub fn coil_current(&self) -> [f64; 2] {
        self.coils.current
    }

    /// The actuators' magnet forces on the ring (F_x, F_y) [N], + towards +x (+y): the force law
    /// [`ActuatorParameters::force`] that [`Rig::step`] applies, here at the present coil currents
    /// and ring position (the step takes both at its midpoint); [0, 0] without actuators.
    pub fn actuator_force(&self) -> [f64; 2] {
        match self.actuator {
            None => [0.0, 0.0],
            Some(act) => [
                act.force(self.coils.current[0], self.integrator.position(self.ring_dofs.0)),
                act.force(self.coils.current[1], self.integrator.position(self.ring_dofs.1)),
            ],
        }
    }

    /// Sets the mechanical state (q, u) at time `t` (tests, initial conditions); the coils keep
    /// theirs.
    pub fn set_state(&mut self, t: f64, q: &[f64], u: &[f64]) {
        self.integrator.set_state(t, q, u);
    }

    /// Plant steps per controller period N.
    pub fn steps_per_period(&self) -> u64 {
        self.steps_per_period
    }

    /// ΔtC [s].
    pub fn dt_controller(&self) -> f64 {
        self.dt_controller
    }

    /// Synchronisation B: the command to hold over the coming period (ignored without actuators).
    pub fn apply(&mut self, command: &ActuatorCommand) {
        self.coils.command = [command.current_x, command.current_y];
    }

    /// One plant step ΔtS with the command held. The actuator forces are taken explicitly at
    /// the step's midpoint position and midpoint coil current; the currents then advance exactly
    /// over the step.
    pub fn step(&mut self) -> Result<StepResult, StepError> {
        let (ring_x, ring_y) = self.ring_dofs;
        let iterations_before = self.integrator.statistics().iterations;
        match self.actuator {
            None => self.integrator.step()?,
            Some(act) => {
                let coils = &mut self.coils;
                let ([half, full], dt) = (self.lag, self.integrator.parameters().dt);
                let mid = [
                    act.advance_current_by(coils.current[0], coils.command[0], 0.5 * dt, half),
                    act.advance_current_by(coils.current[1], coils.command[1], 0.5 * dt, half),
                ];
                self.integrator.step_with(&mut |_, q, _, out| {
                    out.push((ring_x, act.force(mid[0], q[ring_x])));
                    out.push((ring_y, act.force(mid[1], q[ring_y])));
                })?;
                for axis in 0..2 {
                    coils.current[axis] = act.advance_current_by(coils.current[axis], coils.command[axis], dt, full);
                }
            }
        }
        let impulses = self.integrator.link_impulses();
        let stop_impulse = match self.actuator {
            Some(_) => impulses[Self::FIRST_STOP_LINK..].iter().map(|l| l.impulse[0]).sum::<f64>(),
            None => 0.0,
        };
        Ok(StepResult {
            contact_impulse: impulses[Self::CONTACT_LINK].impulse[0],
            stop_impulse,
            iterations: (self.integrator.statistics().iterations - iterations_before) as usize,
        })
    }

    /// Integrates one controller period, N plant steps, with the command held.
    pub fn step_period(&mut self) -> Result<PeriodResult, StepError> {
        self.step_many(self.steps_per_period)
    }

    /// Integrates `n` plant steps with the command held, their impulses summed in step order
    /// (a controller period, or an FMU's communication step).
    pub fn step_many(&mut self, n: u64) -> Result<PeriodResult, StepError> {
        let mut result = PeriodResult::default();
        for _ in 0..n {
            let step = self.step()?;
            result.contact_impulse += step.contact_impulse;
            result.stop_impulse += step.stop_impulse;
            result.max_iterations = result.max_iterations.max(step.iterations);
            result.contact_steps += usize::from(step.contact_impulse > 0.0);
        }
        Ok(result)
    }

    /// The sensor frame of period k at the current state, stamped t_k = k·ΔtC (docs/protocol.md:
    /// never accumulated). The encoder angle is read at the integrator's own time.
    pub fn sensor_frame(&self, k: u64) -> SensorFrame {
        let q = |dof| self.integrator.position(dof);
        let t = k as f64 * self.dt_controller;
        SensorFrame {
            k,
            t,
            rotor_x: q(self.rotor_dofs.0),
            rotor_y: q(self.rotor_dofs.1),
            ring_x: q(self.ring_dofs.0),
            ring_y: q(self.ring_dofs.1),
            encoder_angle: self.integrator.spin().angle(self.integrator.time()),
        }
    }

    /// Translation (u, v) of a shaft node at the current state [m]; `None` if pinned.
    pub fn node_translation(&self, node: usize) -> Option<(f64, f64)> {
        let u = self.rotor.free_index(node, dof::U)?;
        let v = self.rotor.free_index(node, dof::V)?;
        let q = &self.integrator.q()[..self.reduced.dofs()];
        let row = |i: usize| self.reduced.basis.row(i).iter().zip(q).fold(0.0, |s, (b, x)| s + b * x);
        Some((row(u), row(v)))
    }

    /// Largest lateral deflection |r| over the shaft's nodes at the current state [m].
    pub fn largest_deflection(&mut self) -> f64 {
        self.integrator.positions_through(&self.node_translations, &mut self.translations);
        largest(&self.translations)
    }

    /// A copy of the state [`Self::largest_deflection`] reads, for a [`Deflection`] of this rig to
    /// evaluate elsewhere.
    pub fn deflection_state(&self, state: &mut Vec<f64>) {
        self.integrator.position_state(state);
    }

    /// [`Self::largest_deflection`] as a function of a state copied by [`Self::deflection_state`].
    pub fn deflection(&self) -> Deflection {
        Deflection { map: self.node_translations.clone(), translations: vec![0.0; self.translations.len()] }
    }
}

/// The largest lateral deflection over the shaft's nodes from a copied state: what the records'
/// writer evaluates on its own thread, with the same bits as [`Rig::largest_deflection`].
#[derive(Debug, Clone)]
pub struct Deflection {
    map: PositionMap,
    translations: Vec<f64>,
}

impl Deflection {
    /// Largest |r| over the nodes at `state` from [`Rig::deflection_state`] [m].
    pub fn of(&mut self, state: &[f64]) -> f64 {
        self.map.evaluate(state, &mut self.translations);
        largest(&self.translations)
    }
}

/// The root of the largest u² + v² over translations (u, v) (the root is monotonic, so that is
/// the largest root; millimetres squared cannot overflow, so no `hypot` is needed) [m].
fn largest(translations: &[f64]) -> f64 {
    translations.chunks_exact(2).map(|p| p[0] * p[0] + p[1] * p[1]).fold(0.0, f64::max).sqrt()
}
