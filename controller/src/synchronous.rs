//! The synchronous phase 2 (docs/controller.md "Synchronous phase 2"): a ring target that turns
//! with the encoder, C e^{iφ}, whose complex amplitude C is adapted until the rotor's
//! synchronous displacement at the aux disc is γ times the synchronous contact force on the
//! ring. It may cross the centre and push the rotor inward; it is never singular, because it
//! takes its phase from the encoder, not from φ_r.
//!
//! Per period, in the frame turning with the encoder (z·e^{−iφ}), explicit Euler at ΔtC:
//! - Z_R, Z_X: first-order low-passes (time constant τ) of r_r e^{−iφ} and r_a e^{−iφ};
//! - F̂ = (m_a(k_p − Ω²) + iΩ m_a k_d) Z_X − m_a(k_p + iΩ k_d) C: the force on the ring that
//!   holds it at Z_X against its position loop pulling it to C (the loop's linear model);
//! - C ← C − g ΔtC (Z_R − γ F̂).
//!
//! γ = 0 holds the aux disc at the centre. The rotor's frequency response puts the least
//! largest deflection elsewhere: a contact force on the rotor that nearly cancels the unbalance,
//! with the aux disc pushed beyond the centre, R = γ F with γ ≈ −6.3 µm/N at 500 rpm on the
//! reference rig (docs/controller.md).

use crate::geometry::{norm, Point};

/// The law's tuning (part of [`crate::ControllerParameters`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynchronousLaw {
    /// Adaptation gain g [1/s].
    pub gain: f64,
    /// Time constant τ of the demodulating low-passes [s].
    pub filter: f64,
    /// γ: the rotor displacement per contact force sought, as a complex number (re, im) [m/N].
    pub compliance: Point,
    /// The ring's mass m_a [kg] and its loop's gains k_p [1/s²], k_d [1/s], for F̂.
    pub ring_mass: f64,
    /// k_p [1/s²].
    pub kp: f64,
    /// k_d [1/s].
    pub kd: f64,
}

/// The law's state: the adapted amplitude and the two filtered displacements, in the encoder's
/// frame [m].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SynchronousState {
    /// C, the ring target's amplitude.
    pub amplitude: Point,
    /// Z_R, the rotor's synchronous displacement at the aux disc.
    pub rotor: Point,
    /// Z_X, the ring's.
    pub ring: Point,
}

fn mul(a: Point, b: Point) -> Point {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// z e^{−iφ}: a point in the frame turning with the encoder.
fn turned_back(z: Point, angle: f64) -> Point {
    let (s, c) = angle.sin_cos();
    mul(z, (c, -s))
}

impl SynchronousState {
    /// The state on entering phase 2: the ring target where the ring is, both filters at the
    /// present displacements.
    pub fn start(rotor: Point, ring: Point, angle: f64) -> Self {
        let ring = turned_back(ring, angle);
        Self { amplitude: ring, rotor: turned_back(rotor, angle), ring }
    }
}

impl SynchronousLaw {
    /// The estimated synchronous force on the ring F̂ [N], at spin `omega` [rad/s].
    pub fn force(&self, state: &SynchronousState, omega: f64) -> Point {
        let m = self.ring_mass;
        let holding = (m * (self.kp - omega * omega), omega * m * self.kd);
        let pulling = (m * self.kp, omega * m * self.kd);
        let (a, b) = (mul(holding, state.ring), mul(pulling, state.amplitude));
        (a.0 - b.0, a.1 - b.1)
    }

    /// One period: filters and amplitude advanced, and the ring target C e^{iφ} [m]. |C| is
    /// held to `limit`, the target's per-axis limit, so that the integral cannot wind up
    /// against it.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &self,
        state: &SynchronousState,
        rotor: Point,
        ring: Point,
        angle: f64,
        omega: f64,
        dt: f64,
        limit: f64,
    ) -> (SynchronousState, Point) {
        let blend = dt / self.filter;
        let filter = |old: Point, new: Point| (old.0 + blend * (new.0 - old.0), old.1 + blend * (new.1 - old.1));
        let mut next = *state;
        next.rotor = filter(state.rotor, turned_back(rotor, angle));
        next.ring = filter(state.ring, turned_back(ring, angle));
        let sought = mul(self.compliance, self.force(&next, omega));
        let error = (next.rotor.0 - sought.0, next.rotor.1 - sought.1);
        let amplitude = (state.amplitude.0 - self.gain * dt * error.0, state.amplitude.1 - self.gain * dt * error.1);
        let size = norm(amplitude);
        let scale = if size > limit { limit / size } else { 1.0 };
        next.amplitude = (scale * amplitude.0, scale * amplitude.1);
        let (s, c) = angle.sin_cos();
        (next, mul(next.amplitude, (c, s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(compliance: Point) -> SynchronousLaw {
        SynchronousLaw { gain: 10.0, filter: 0.05, compliance, ring_mass: 0.5, kp: 1.8e5, kd: 1700.0 }
    }

    /// A ring resting at its target carries no force: F̂ = m_a(k_p − Ω²)X − m_a k_p X = −m_aΩ²X,
    /// the force that keeps a ring on a circle of radius |X| at Ω, and nothing else.
    #[test]
    fn the_force_estimate_of_a_ring_on_its_target_is_its_centripetal_force() {
        let l = law((0.0, 0.0));
        let x = (2e-4, -1e-4);
        let state = SynchronousState { amplitude: x, rotor: (0.0, 0.0), ring: x };
        let omega = 52.36;
        let f = l.force(&state, omega);
        let expected = (-0.5 * omega * omega * x.0, -0.5 * omega * omega * x.1);
        assert!((f.0 - expected.0).abs() < 1e-12 && (f.1 - expected.1).abs() < 1e-12, "{f:?}");
    }

    /// With γ = 0 a rotor that stays at a fixed synchronous displacement R drives C at −g R per
    /// second once the filter has settled, in the encoder's frame whatever the angle; and the
    /// target turns with the encoder.
    #[test]
    fn a_synchronous_displacement_is_integrated_away_in_the_encoder_frame() {
        let l = law((0.0, 0.0));
        let (omega, dt) = (52.36, 1e-4);
        let r = (1e-4, 5e-5);
        let mut state = SynchronousState { amplitude: (0.0, 0.0), rotor: r, ring: (0.0, 0.0) };
        for k in 0..1000 {
            let angle = omega * k as f64 * dt;
            let (s, c) = angle.sin_cos();
            let rotor = mul(r, (c, s));
            let (next, target) = l.step(&state, rotor, (0.0, 0.0), angle, omega, dt, 1e-3);
            assert!((target.0 - mul(next.amplitude, (c, s)).0).abs() < 1e-18);
            state = next;
        }
        let expected = (-10.0 * 0.1 * r.0, -10.0 * 0.1 * r.1);
        assert!((state.amplitude.0 - expected.0).abs() < 1e-12 && (state.amplitude.1 - expected.1).abs() < 1e-12);
    }
}
