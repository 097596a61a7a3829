//! The rig's typed parameters, free of the file format: what [`super::Rig::new`] assembles.
//! A scenario maps onto them with [`RigParameters::of`]; a program may build or change them
//! directly (docs/model.md).

use crate::actuator::ActuatorParameters;
use crate::contact::SolverParameters;
use crate::rotor::{Bearing, Disc, Reduction, RotorDamping, RotorDefinition, ShaftSection};
use crate::scenario::{DampingKind, Mode, ReductionKind, Scenario, UnbalanceKind};
use crate::spin::SpinSchedule;
use crate::timestepping::{TimeSteppingParameters, Unbalance};

/// rpm → rad/s.
pub fn rpm_to_rad_per_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::TAU / 60.0
}

/// The actuated ring's hardware per axis (docs/model.md "Actuators").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatedRing {
    /// The magnet pair and its amplifier.
    pub magnets: ActuatorParameters,
    /// Return spring k_c [N/m].
    pub return_stiffness: f64,
    /// Coulomb guidance friction [N].
    pub guidance_friction: f64,
    /// End stops at ±stroke [m].
    pub stroke: f64,
    /// Newton restitution of the end stops [-].
    pub stop_restitution: f64,
}

/// What holds the ring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RingMount {
    /// A passive mount per axis: the stiff ring of the paper, or a soft one.
    Passive {
        /// k_fix [N/m].
        stiffness: f64,
        /// c_fix [N s/m].
        damping: f64,
        /// Coulomb friction of its guidance per axis [N] (0: none).
        guidance_friction: f64,
    },
    /// The two actuators at 90°, under a controller.
    Actuated(ActuatedRing),
}

/// Everything the rig is assembled from.
#[derive(Debug, Clone, PartialEq)]
pub struct RigParameters {
    /// The FE rotor: shaft, discs, bearings, damping.
    pub rotor: RotorDefinition,
    /// How the rotor is reduced, the ring disc's node kept physical.
    pub reduction: Reduction,
    /// Name of the disc that runs in the ring; its radius is the contact radius R.
    pub ring_disc: String,
    /// Radial clearance δ0 [m].
    pub clearance: f64,
    /// Ring mass m_a [kg].
    pub ring_mass: f64,
    /// What holds the ring.
    pub mount: RingMount,
    /// Coulomb coefficient μ of the rotor–ring contact [-].
    pub mu: f64,
    /// Newton restitution ε of the rotor–ring contact [-].
    pub restitution: f64,
    /// Name of the disc the unbalance acts on.
    pub unbalance_disc: String,
    /// The unbalance's magnitude.
    pub unbalance: Unbalance,
    /// Its angle β to the encoder's zero [rad].
    pub unbalance_phase: f64,
    /// Its onset t_on [s].
    pub unbalance_on: f64,
    /// The prescribed spin Ω(t) [rad/s].
    pub spin: SpinSchedule,
    /// The Moreau–Jean step ΔtS and solver settings.
    pub time_stepping: TimeSteppingParameters,
    /// Controller period ΔtC = N ΔtS [s].
    pub dt_controller: f64,
}

impl RigParameters {
    /// The parameters a validated scenario describes.
    pub fn of(s: &Scenario) -> Self {
        let mount = match s.mode {
            Mode::Passive => RingMount::Passive {
                stiffness: s.ring.mount_stiffness,
                damping: s.ring.mount_damping,
                guidance_friction: s.ring.guidance_friction,
            },
            Mode::Active => RingMount::Actuated(ActuatedRing {
                magnets: actuator_parameters(&s.actuator),
                return_stiffness: s.actuator.return_stiffness,
                guidance_friction: s.actuator.guidance_friction,
                stroke: s.actuator.stroke,
                stop_restitution: s.actuator.stop_restitution,
            }),
        };
        Self {
            rotor: rotor_definition(s, Vec::new()),
            reduction: match s.reduction.kind {
                ReductionKind::Full => Reduction::Full,
                ReductionKind::CraigBampton => Reduction::CraigBampton { cutoff_hz: s.reduction.cutoff_hz },
            },
            ring_disc: s.ring.disc.clone(),
            clearance: s.ring.clearance,
            ring_mass: s.ring.mass,
            mount,
            mu: s.contact.mu,
            restitution: s.contact.restitution,
            unbalance_disc: s.unbalance.disc.clone(),
            unbalance: match s.unbalance.kind {
                UnbalanceKind::Force => Unbalance::Force(s.unbalance.force),
                UnbalanceKind::Mass => Unbalance::MassEccentricity(s.unbalance.mass_eccentricity),
            },
            unbalance_phase: s.unbalance.phase,
            unbalance_on: s.unbalance.t_on,
            spin: spin_schedule(s),
            time_stepping: time_stepping_parameters(s),
            dt_controller: s.timing.dt_controller,
        }
    }
}

/// The magnet and amplifier values of a scenario's `[actuator]` section.
pub fn actuator_parameters(a: &crate::scenario::Actuator) -> ActuatorParameters {
    ActuatorParameters {
        air_gap: a.air_gap,
        bias_current: a.bias_current,
        force_constant: a.force_constant,
        amplifier_time_constant: a.amplifier_time_constant,
        slew_rate: a.slew_rate,
    }
}

/// The rotor definition of a scenario (discs from geometry, docs/rig.md), with extra pinned nodes.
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
    let bearings =
        s.bearings.iter().map(|b| Bearing { node: node(b.z), stiffness: b.stiffness, damping: b.damping }).collect();
    RotorDefinition {
        section: ShaftSection { youngs_modulus: sh.youngs_modulus, density: sh.density, diameter: sh.diameter },
        length: sh.length,
        elements: sh.elements,
        rotary_inertia: sh.rotary_inertia,
        shaft_gyroscopics: sh.gyroscopics,
        discs,
        bearings,
        pinned_nodes,
        damping: match s.damping.kind {
            DampingKind::Modal => RotorDamping::Modal { ratio: s.damping.ratio },
            DampingKind::Rayleigh => RotorDamping::Rayleigh { alpha: s.damping.alpha, beta: s.damping.beta },
        },
    }
}

/// The spin schedule of a scenario in rad/s.
pub fn spin_schedule(s: &Scenario) -> SpinSchedule {
    if s.spin.profile.is_empty() {
        SpinSchedule::Constant(rpm_to_rad_per_s(s.spin.speed_rpm))
    } else {
        SpinSchedule::Profile(s.spin.profile.iter().map(|p| (p[0], rpm_to_rad_per_s(p[1]))).collect())
    }
}

/// The time-stepping parameters of a scenario's `[timing]` and `[solver]`.
pub fn time_stepping_parameters(s: &Scenario) -> TimeSteppingParameters {
    TimeSteppingParameters {
        dt: s.timing.dt_plant,
        gap_tolerance: s.solver.gap_tolerance,
        projection: s.solver.projection,
        spin_tolerance: s.solver.spin_tolerance,
        free_flight: s.solver.free_flight,
        solver: SolverParameters {
            velocity_tolerance: s.solver.velocity_tolerance,
            impulse_tolerance: s.solver.impulse_tolerance,
            max_iterations: s.solver.max_iterations,
            r_factor: s.solver.r_factor,
            ..SolverParameters::default()
        },
    }
}
