//! Every section's defaults: the reference rig of docs/rig.md, so that a scenario file need only
//! say what differs from it and `--print` shows the fully resolved scenario.

use super::*;

impl Default for Actuator {
    fn default() -> Self {
        Self {
            air_gap: 2e-3,
            bias_current: 1.0,
            force_constant: 1e-3,
            amplifier_time_constant: 2e-4,
            slew_rate: 1570.8,
            return_stiffness: 6e5,
            guidance_friction: 2.0,
            stroke: 1e-3,
            stop_restitution: 0.0,
        }
    }
}

impl Default for Scenario {
    fn default() -> Self {
        let disc = |name: &str, z: f64, outer_diameter: f64, width: f64| DiscSpec {
            name: name.into(),
            z,
            outer_diameter,
            width,
            density: None,
        };
        let bearing = |z: f64| BearingSpec { z, stiffness: 1e7, damping: 100.0 };
        Self {
            name: "reference rig".into(),
            mode: Mode::Passive,
            shaft: Shaft::default(),
            damping: Damping::default(),
            discs: vec![disc("mb", 0.2, 0.06, 0.03), disc("big", 0.4, 0.16, 0.02), disc("aux", 0.6, 0.04, 0.02)],
            bearings: vec![bearing(0.0), bearing(0.8)],
            spin: Spin::default(),
            unbalance: Unbalance::default(),
            ring: Ring::default(),
            contact: Contact::default(),
            actuator: Actuator::default(),
            controller: toml::Table::new(),
            timing: Timing::default(),
            solver: Solver::default(),
            reduction: ReductionSpec::default(),
            metrics: Metrics::default(),
        }
    }
}

impl Default for Shaft {
    fn default() -> Self {
        Self {
            youngs_modulus: 211e9,
            density: 7810.0,
            diameter: 0.012,
            length: 0.8,
            elements: 16,
            rotary_inertia: false,
            gyroscopics: false,
        }
    }
}

impl Default for Damping {
    fn default() -> Self {
        Self { kind: DampingKind::Modal, ratio: 0.01, alpha: 0.0, beta: 0.0 }
    }
}

impl Default for Spin {
    fn default() -> Self {
        Self { speed_rpm: 500.0, profile: Vec::new() }
    }
}

impl Default for Unbalance {
    fn default() -> Self {
        Self {
            disc: "mb".into(),
            kind: UnbalanceKind::Force,
            force: 30.0,
            mass_eccentricity: 0.0,
            phase: 0.0,
            t_on: 1.0,
        }
    }
}

impl Default for Ring {
    fn default() -> Self {
        Self {
            disc: "aux".into(),
            clearance: 3e-4,
            mass: 0.5,
            mount_stiffness: 1e7,
            mount_damping: 200.0,
            guidance_friction: 0.0,
        }
    }
}

impl Default for Contact {
    fn default() -> Self {
        Self { mu: 0.3, restitution: 0.0 }
    }
}

impl Default for Timing {
    fn default() -> Self {
        Self { dt_plant: 1e-5, dt_controller: 1e-4, t_end: 8.0 }
    }
}

impl Default for Solver {
    /// The integrator's own defaults: they have one home,
    /// [`crate::timestepping::TimeSteppingParameters`].
    fn default() -> Self {
        let t = crate::timestepping::TimeSteppingParameters::default();
        Self {
            gap_tolerance: t.gap_tolerance,
            velocity_tolerance: t.solver.velocity_tolerance,
            impulse_tolerance: t.solver.impulse_tolerance,
            max_iterations: t.solver.max_iterations,
            r_factor: t.solver.r_factor,
            projection: t.projection,
            spin_tolerance: t.spin_tolerance,
            free_flight: t.free_flight,
        }
    }
}

impl Default for ReductionSpec {
    fn default() -> Self {
        Self { kind: ReductionKind::CraigBampton, cutoff_hz: 5000.0 }
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Self {
            steady_window: 2.0,
            contact_threshold: 1e-3,
            whirl_noise_floor: 1e-8,
            drift_limit: 0.01,
            sustained_window: 1e-3,
            whirl_window: 0.5,
        }
    }
}
