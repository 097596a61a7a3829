//! The reference rig assembled from a scenario: the reduced rotor and the ring as one linear
//! system, the unbalance, the spin and the rotor–ring contact.
//!
//! Plant DOFs: the reduced rotor coordinates, then the ring's x_a, y_a. The passive ring is held
//! by its stiff mount (k_fix, c_fix) at the origin.

use nalgebra::{DMatrix, DVector};
use protocol::SensorFrame;

use crate::contact::SolverParameters;
use crate::contact::{Link, RingContact};
use crate::linalg::block_diagonal;
use crate::rotor::reduction::ReductionError;
use crate::rotor::{
    dof, Bearing, Disc, ReducedRotor, Reduction, RotorDamping, RotorDefinition, RotorError,
    RotorModel, ShaftSection,
};
use crate::scenario::{DampingKind, ReductionKind, Scenario};
use crate::spin::SpinSchedule;
use crate::timestepping::{
    Excitation, LinearSystem, MoreauJean, StepError, TimeSteppingParameters,
};

/// rpm → rad/s.
pub fn rpm_to_rad_per_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::TAU / 60.0
}

/// Why the rig could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    #[error(transparent)]
    Rotor(#[from] RotorError),
    #[error(transparent)]
    Reduction(#[from] ReductionError),
    #[error(transparent)]
    Step(#[from] StepError),
}

/// The rotor definition of a scenario (discs from geometry, RIG.md), with extra pinned nodes.
pub fn rotor_definition(s: &Scenario, pinned_nodes: Vec<usize>) -> RotorDefinition {
    let sh = &s.shaft;
    let element = sh.length / sh.elements as f64;
    let node = |z: f64| (z / element).round() as usize;
    let r_i = 0.5 * sh.diameter;
    let discs = s
        .discs
        .iter()
        .map(|d| {
            let r_o = 0.5 * d.outer_diameter;
            let rho = d.density.unwrap_or(sh.density);
            let m = rho * std::f64::consts::PI * (r_o * r_o - r_i * r_i) * d.width;
            Disc {
                name: d.name.clone(),
                node: node(d.z),
                mass: m,
                polar_inertia: m * (r_o * r_o + r_i * r_i) / 2.0,
                diametral_inertia: m * (3.0 * (r_o * r_o + r_i * r_i) + d.width * d.width) / 12.0,
                radius: r_o,
            }
        })
        .collect();
    let bearings = s
        .bearings
        .iter()
        .map(|b| Bearing {
            node: node(b.z),
            stiffness: b.stiffness,
            damping: b.damping,
        })
        .collect();
    RotorDefinition {
        section: ShaftSection {
            youngs_modulus: sh.youngs_modulus,
            density: sh.density,
            diameter: sh.diameter,
        },
        length: sh.length,
        elements: sh.elements,
        rotary_inertia: sh.rotary_inertia,
        shaft_gyroscopics: sh.gyroscopics,
        discs,
        bearings,
        pinned_nodes,
        damping: match s.damping.kind {
            DampingKind::Modal => RotorDamping::Modal {
                ratio: s.damping.ratio,
            },
            DampingKind::Rayleigh => RotorDamping::Rayleigh {
                alpha: s.damping.alpha,
                beta: s.damping.beta,
            },
        },
    }
}

/// The spin schedule of a scenario in rad/s.
pub fn spin_schedule(s: &Scenario) -> SpinSchedule {
    if s.spin.profile.is_empty() {
        SpinSchedule::Constant(rpm_to_rad_per_s(s.spin.speed_rpm))
    } else {
        SpinSchedule::Profile(
            s.spin
                .profile
                .iter()
                .map(|p| (p[0], rpm_to_rad_per_s(p[1])))
                .collect(),
        )
    }
}

/// The assembled rig: integrator plus the maps from plant DOFs to what is measured.
#[derive(Debug)]
pub struct Rig {
    /// The integrator with its state.
    pub integrator: MoreauJean,
    /// The full FE rotor (for modes and frequency responses).
    pub rotor: RotorModel,
    /// The reduced rotor (its basis maps plant DOFs to FE DOFs).
    pub reduced: ReducedRotor,
    /// Plant DOF of the rotor centre at the aux disc (x, y).
    pub rotor_dofs: (usize, usize),
    /// Plant DOF of the ring centre (x, y).
    pub ring_dofs: (usize, usize),
    /// Rows: u and v of every free node translation; columns: plant DOFs.
    node_translations: DMatrix<f64>,
    /// Scratch for the node translations.
    translations: Vec<f64>,
    /// Plant steps per controller period N.
    steps_per_period: u64,
    /// ΔtC [s].
    dt_controller: f64,
}

impl Rig {
    /// Index of the rotor–ring contact among the integrator's links.
    pub const CONTACT_LINK: usize = 0;

    /// Builds the rig of a validated scenario.
    pub fn new(s: &Scenario) -> Result<Self, RigError> {
        let def = rotor_definition(s, Vec::new());
        let rotor = def.assemble()?;
        let aux = def
            .disc(&s.ring.disc)
            .expect("validated: the ring disc exists")
            .clone();
        let reduction = match s.reduction.kind {
            ReductionKind::Full => Reduction::Full,
            ReductionKind::CraigBampton => Reduction::CraigBampton {
                cutoff_hz: s.reduction.cutoff_hz,
            },
        };
        let reduced = ReducedRotor::new(&rotor, aux.node, reduction)?;
        let r = reduced.dofs();
        let ring_mass = DMatrix::identity(2, 2) * s.ring.mass;
        let system = LinearSystem {
            mass: block_diagonal(&[&reduced.mass, &ring_mass]),
            damping: block_diagonal(&[
                &reduced.damping,
                &(DMatrix::identity(2, 2) * s.ring.mount_damping),
            ]),
            gyroscopic: block_diagonal(&[&reduced.gyroscopic, &DMatrix::zeros(2, 2)]),
            stiffness: block_diagonal(&[
                &reduced.stiffness,
                &(DMatrix::identity(2, 2) * s.ring.mount_stiffness),
            ]),
        };
        let n = r + 2;
        let rotor_dofs = (reduced.boundary_x, reduced.boundary_y);
        let ring_dofs = (r, r + 1);
        // Unbalance: a unit force on u (v) of the mb node is row u (v) of the basis in plant DOFs.
        let mb = def
            .disc(&s.unbalance.disc)
            .expect("validated: the unbalance disc exists");
        let direction = |local: usize| {
            let free = rotor
                .free_index(mb.node, local)
                .expect("the unbalance node is not pinned");
            let mut f = DVector::zeros(n);
            f.rows_mut(0, r)
                .copy_from(&reduced.basis.row(free).transpose());
            f
        };
        let unbalance = Excitation::Rotating {
            x: direction(dof::U),
            y: direction(dof::V),
            amplitude: s.unbalance.force,
            phase: s.unbalance.phase,
            t_on: s.unbalance.t_on,
        };
        let contact = RingContact {
            name: "rotor-ring".into(),
            rotor: rotor_dofs,
            ring: Some(ring_dofs),
            clearance: s.ring.clearance,
            radius: aux.radius,
            mu: s.contact.mu,
            restitution: s.contact.restitution,
        };
        let links: Vec<Box<dyn Link>> = vec![Box::new(contact)];
        let params = TimeSteppingParameters {
            dt: s.timing.dt_plant,
            gap_tolerance: s.solver.gap_tolerance,
            projection: s.solver.projection,
            solver: SolverParameters {
                velocity_tolerance: s.solver.velocity_tolerance,
                impulse_tolerance: s.solver.impulse_tolerance,
                max_iterations: s.solver.max_iterations,
                r_factor: s.solver.r_factor,
                ..SolverParameters::default()
            },
        };
        let integrator = MoreauJean::new(params, system, vec![unbalance], links, spin_schedule(s))?;
        let mut rows = Vec::new();
        for node in 0..def.nodes() {
            if let (Some(u), Some(v)) = (
                rotor.free_index(node, dof::U),
                rotor.free_index(node, dof::V),
            ) {
                rows.push(u);
                rows.push(v);
            }
        }
        let mut node_translations = DMatrix::zeros(rows.len(), n);
        for (i, &row) in rows.iter().enumerate() {
            for j in 0..r {
                node_translations[(i, j)] = reduced.basis[(row, j)];
            }
        }
        Ok(Self {
            integrator,
            rotor,
            reduced,
            rotor_dofs,
            ring_dofs,
            translations: vec![0.0; rows.len()],
            node_translations,
            steps_per_period: s.steps_per_period(),
            dt_controller: s.timing.dt_controller,
        })
    }

    /// Plant steps per controller period N.
    pub fn steps_per_period(&self) -> u64 {
        self.steps_per_period
    }

    /// The sensor frame of period k at the current state, stamped t_k = k·ΔtC (DESIGN.md §5:
    /// never accumulated). The encoder angle is read at the integrator's own time.
    pub fn sensor_frame(&self, k: u64) -> SensorFrame {
        let q = self.integrator.q();
        let t = k as f64 * self.dt_controller;
        SensorFrame {
            k,
            t,
            rotor_x: q[self.rotor_dofs.0],
            rotor_y: q[self.rotor_dofs.1],
            ring_x: q[self.ring_dofs.0],
            ring_y: q[self.ring_dofs.1],
            encoder_angle: self.integrator.spin().angle(self.integrator.time()),
        }
    }

    /// Translation (u, v) of a shaft node at the current state [m]; `None` if pinned.
    pub fn node_translation(&self, node: usize) -> Option<(f64, f64)> {
        let u = self.rotor.free_index(node, dof::U)?;
        let v = self.rotor.free_index(node, dof::V)?;
        let q = &self.integrator.q()[..self.reduced.dofs()];
        let row = |i: usize| {
            self.reduced
                .basis
                .row(i)
                .iter()
                .zip(q)
                .fold(0.0, |s, (b, x)| s + b * x)
        };
        Some((row(u), row(v)))
    }

    /// Largest lateral deflection |r| over the shaft's nodes at the current state [m].
    pub fn largest_deflection(&mut self) -> f64 {
        self.translations.fill(0.0);
        crate::linalg::gemv_acc(
            &mut self.translations,
            &self.node_translations,
            self.integrator.q(),
        );
        self.translations
            .chunks_exact(2)
            .map(|p| p[0].hypot(p[1]))
            .fold(0.0, f64::max)
    }
}
