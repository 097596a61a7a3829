//! The two-phase controller of docs/controller.md as a pure step function
//! (state, sensor frame) → (state, command), explicit Euler at ΔtC.
//!
//! Per period k it sees only what the rig measures: ring position r_a, rotor position r_r in the
//! auxiliary bearing and the encoder. Velocities are backward differences over ΔtC, as a rig's
//! sampled controller would form them.
//!
//! Our extensions of the paper, each a parameter (docs/controller.md: the reference needs the first two):
//! - the singularity at r_r = 0: the ring target never crosses the centre (`centre_crossing`
//!   off: the radius |r_r| − |r_N,des| stops at 0) and the target angle is held below
//!   `hold_radius`. Taken literally, the law drops ring and disc into the rolling whirl at
//!   −ΩR/δ0 at small unbalance (F_u = 10 N on the reference rig);
//! - the target is limited per axis to `target_limit`, and a soft stop in the position loop
//!   (`soft_stop_*`) keeps the ring off the hard end stops;
//! - phase 2 may raise the contact force with the rotor's orbit (`orbit_stiffness`), so a large
//!   unbalance is held in with more than f_perm, and builds the force up over `contact_ramp`;
//! - the stiffness cancellation predicts the ring position to the middle of the period in which
//!   the command acts (the command is applied one period late and held);
//! - the phase-1 approach speed is the radial one, d|r_N|/dt (see [`approach`]).

pub use protocol::Phase;
use protocol::{ActuatorCommand, SensorFrame};

use crate::actuator_model::ActuatorModel;
use crate::geometry::{limit_per_axis, norm, ring_target, Point};
use crate::params::ControllerParameters;
use crate::synchronous::SynchronousState;

/// Everything the controller needs besides its tuning.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Tuning.
    pub parameters: ControllerParameters,
    /// The actuator model the feedback linearisation inverts.
    pub model: ActuatorModel,
    /// Radial clearance δ0 [m].
    pub clearance: f64,
    /// Controller period ΔtC [s].
    pub dt: f64,
}

/// The controller's state between periods.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerState {
    /// Current phase.
    pub phase: Phase,
    /// The previous frame's positions (r_r, r_a), `None` before the first frame.
    pub previous: Option<(Point, Point)>,
    /// The phase-1 integral ∫(|ṙ_N| − v_pmax) dt [m].
    pub approach_integral: f64,
    /// Last valid target angle φ_r [rad].
    pub angle: f64,
    /// The previous ring target (for its velocity), `None` right after a phase change.
    pub previous_target: Option<Point>,
    /// Periods spent in phase 2 (for the force ramp).
    pub contact_periods: u64,
    /// The previous frame's encoder angle [rad] (for the spin of the synchronous law).
    pub previous_angle: f64,
    /// The synchronous phase 2's state (docs/controller.md "Synchronous phase 2").
    pub synchronous: SynchronousState,
}

/// What one step decided, for tests and records.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The ring target r_a,des after the per-axis limit [m].
    pub target: Point,
    /// Desired relative distance |r_N,des| [m].
    pub rho: f64,
    /// Desired actuator forces (x, y) [N].
    pub force: Point,
    /// Whether a current had to be limited to ±i0.
    pub saturated: bool,
}

/// Phase-1 desired relative distance |r_N,des| = |r_N| − ∫(|ṙ_N| − A e^{α|r_r|}) dt (eqs. 4–5),
/// and the integral advanced by explicit Euler.
///
/// |ṙ_N| is read as the radial approach speed d|r_N|/dt: the paper's aim is to limit "the
/// approach speed of the contact points"; the tangential part of ṙ_N does not close the gap.
/// The law then lets |r_N,des| grow at v_pmax from its value at activation.
pub fn approach(
    p: &ControllerParameters,
    gap_rate: f64,
    rotor_radius: f64,
    relative: f64,
    integral: f64,
    dt: f64,
) -> (f64, f64) {
    let v_pmax = p.approach_a * (p.approach_alpha * rotor_radius).exp();
    (relative - integral, integral + dt * (gap_rate - v_pmax))
}

impl ControllerConfig {
    /// One controller period: the command u_k for frame y_k and the next state.
    pub fn step(&self, state: &ControllerState, frame: &SensorFrame) -> (ControllerState, ActuatorCommand, StepReport) {
        let p = &self.parameters;
        let dt = self.dt;
        let rotor = (frame.rotor_x, frame.rotor_y);
        let ring = (frame.ring_x, frame.ring_y);
        let relative = (rotor.0 - ring.0, rotor.1 - ring.1);
        let relative_distance = norm(relative);
        let (rotor_prev, ring_prev) = state.previous.unwrap_or((rotor, ring));
        let relative_distance_prev = norm((rotor_prev.0 - ring_prev.0, rotor_prev.1 - ring_prev.1));
        let ring_velocity = ((ring.0 - ring_prev.0) / dt, (ring.1 - ring_prev.1) / dt);
        let gap_rate = (relative_distance - relative_distance_prev) / dt;
        let rotor_radius = norm(rotor);
        let omega = if state.previous.is_some() { (frame.encoder_angle - state.previous_angle) / dt } else { 0.0 };
        let mut next = *state;
        next.previous = Some((rotor, ring));
        next.previous_angle = frame.encoder_angle;
        // Activation (latched) and phase changes.
        if next.phase == Phase::Inactive && relative_distance > p.r_limit {
            next.phase = Phase::Approach;
            next.approach_integral = 0.0;
            next.previous_target = None;
        }
        if next.phase == Phase::Approach && relative_distance >= self.clearance - p.contact_tolerance {
            next.phase = Phase::Contact;
        }
        // Target angle, held near the origin where φ_r is undefined (our remedy).
        if rotor_radius >= p.hold_radius {
            next.angle = rotor.1.atan2(rotor.0);
        }
        let (target, rho) = match next.phase {
            Phase::Inactive => ((0.0, 0.0), relative_distance),
            Phase::Approach => {
                let (rho, integral) =
                    approach(p, gap_rate, rotor_radius, relative_distance, next.approach_integral, dt);
                next.approach_integral = integral;
                (ring_target(rotor_radius, next.angle, rho, p.centre_crossing), rho)
            }
            Phase::Contact if p.synchronous => {
                if state.phase != Phase::Contact {
                    next.synchronous = SynchronousState::start(rotor, ring, frame.encoder_angle);
                }
                let law = p.synchronous_law(self.model.ring_mass);
                let (synchronous, target) =
                    law.step(&next.synchronous, rotor, ring, frame.encoder_angle, omega, dt, p.target_limit);
                next.synchronous = synchronous;
                (target, relative_distance)
            }
            Phase::Contact => {
                let ramp = if p.contact_ramp > 0.0 {
                    (next.contact_periods as f64 * dt / p.contact_ramp).min(1.0)
                } else {
                    1.0
                };
                next.contact_periods += 1;
                let force = ramp * (p.f_perm + p.orbit_stiffness * (rotor_radius - p.orbit_radius).max(0.0));
                let rho = self.clearance + force / p.conversion_coefficient;
                (ring_target(rotor_radius, next.angle, rho, p.centre_crossing), rho)
            }
        };
        let target = limit_per_axis(target, p.target_limit);
        let target_velocity = match state.previous_target {
            Some(prev) if state.phase == next.phase => ((target.0 - prev.0) / dt, (target.1 - prev.1) / dt),
            _ => (0.0, 0.0),
        };
        next.previous_target = Some(target);
        let ring_loop = p.ring_loop();
        let x = ring_loop.axis(&self.model, dt, target.0, target_velocity.0, ring.0, ring_velocity.0);
        let y = ring_loop.axis(&self.model, dt, target.1, target_velocity.1, ring.1, ring_velocity.1);
        let command =
            ActuatorCommand { k: frame.k, current_x: x.current, current_y: y.current, phase: next.phase.code() };
        (next, command, StepReport { target, rho, force: (x.force, y.force), saturated: x.saturated || y.saturated })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ControllerConfig {
        ControllerConfig {
            parameters: ControllerParameters::default(),
            model: crate::actuator_model::RIG,
            clearance: 3e-4,
            dt: 1e-4,
        }
    }

    fn frame(k: u64, rotor: Point, ring: Point) -> SensorFrame {
        SensorFrame {
            k,
            t: k as f64 * 1e-4,
            rotor_x: rotor.0,
            rotor_y: rotor.1,
            ring_x: ring.0,
            ring_y: ring.1,
            encoder_angle: 0.0,
        }
    }

    #[test]
    fn stays_inactive_within_r_limit_then_activates_and_latches() {
        let c = config();
        let mut state = ControllerState::default();
        let (s, cmd, _) = c.step(&state, &frame(0, (1.4e-4, 0.0), (0.0, 0.0)));
        assert_eq!(s.phase, Phase::Inactive);
        assert_eq!(cmd.phase, 0);
        state = s;
        let (s, _, report) = c.step(&state, &frame(1, (1.6e-4, 0.0), (0.0, 0.0)));
        assert_eq!(s.phase, Phase::Approach);
        // At activation the target keeps |r_N| as it is: ρ = |r_N|.
        assert!((report.rho - 1.6e-4).abs() < 1e-15);
        // Latched: back inside r_limit it stays active.
        let (s, _, _) = c.step(&s, &frame(2, (1.0e-4, 0.0), (0.0, 0.0)));
        assert_eq!(s.phase, Phase::Approach);
    }

    #[test]
    fn phase_one_opens_the_desired_distance_at_v_pmax_then_phase_two_commands_the_overlap() {
        let c = config();
        let p = c.parameters;
        let mut state = ControllerState::default();
        // Rotor standing still at 0.2 mm: ρ grows by v_pmax ΔtC per period.
        let rotor = (2e-4, 0.0);
        let v_pmax = p.approach_a * (p.approach_alpha * 2e-4).exp();
        let mut rho = Vec::new();
        for k in 0..5 {
            let (s, cmd, report) = c.step(&state, &frame(k, rotor, (0.0, 0.0)));
            assert_eq!(cmd.phase, 1);
            rho.push(report.rho);
            state = s;
        }
        for w in rho.windows(2).skip(1) {
            assert!((w[1] - w[0] - v_pmax * c.dt).abs() < 1e-15, "{rho:?}");
        }
        // Touching: phase 2, target overlap f_perm/K_P beyond δ0.
        let (s, cmd, report) = c.step(&state, &frame(5, (3.5e-4, 0.0), (0.5e-4, 0.0)));
        assert_eq!(s.phase, Phase::Contact);
        assert_eq!(cmd.phase, 2);
        assert!((report.rho - (3e-4 + p.f_perm / p.conversion_coefficient)).abs() < 1e-15);
        // |r_r| − ρ < 0: our remedy keeps the ring target at the centre …
        assert_eq!(report.target, (0.0, 0.0));
        // … the paper's law taken literally puts it across the origin, on the rotor's ray.
        let literal = ControllerConfig { parameters: ControllerParameters { centre_crossing: true, ..p }, ..c };
        let (_, _, report) = literal.step(&state, &frame(5, (3.5e-4, 0.0), (0.5e-4, 0.0)));
        assert!((report.target.0 - (3.5e-4 - report.rho)).abs() < 1e-15);
        assert!(report.target.0 < 0.0);
    }

    #[test]
    fn target_angle_is_held_near_the_origin() {
        let c = config();
        let mut state = ControllerState { phase: Phase::Contact, angle: 1.0, ..Default::default() };
        let (s, _, _) = c.step(&state, &frame(0, (1e-5, -1e-5), (0.0, 0.0)));
        assert_eq!(s.angle, 1.0, "angle moved below the hold radius");
        state = s;
        let (s, _, _) = c.step(&state, &frame(1, (0.0, 2e-4), (0.0, 0.0)));
        assert!((s.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn currents_saturate_at_the_bias_current() {
        let c = config();
        // The ring rushing away from a target that is limited to 0.5 mm: far beyond 1000 N.
        let previous = Some(((2e-3, 0.0), (0.0, 0.0)));
        let state = ControllerState { phase: Phase::Contact, previous, ..Default::default() };
        let (_, cmd, report) = c.step(&state, &frame(0, (2e-3, 0.0), (-9e-4, 0.0)));
        assert_eq!(report.target.0, 5e-4);
        assert!(report.saturated);
        assert_eq!(cmd.current_x, 1.0);
    }
}
