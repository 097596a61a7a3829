//! The rotor held in the auxiliary bearing keeps the damping of the free rotor: the ring holds
//! the aux node, it does not re-damp the rotor's modes. `RotorModes::pinned` (what `rubsim modes`
//! and the Campbell diagram show) is held to a second construction of the same rotor: the free
//! rotor's own M, C, G, K with a stiff spring on the aux node's translations.

use rubsim_plant::rig::{rotor_definition, RotorModes};
use rubsim_plant::rotor::{dof, ComplexRotor, DampedMode};
use rubsim_plant::scenario::Scenario;

/// The spring that holds the aux node in the second construction [N/m]: 1e5 times the bearings',
/// so the pinned frequencies below 1 kHz agree to about 1e-5.
const HOLD: f64 = 1e12;

fn modes_below(modes: Vec<DampedMode>, hz: f64) -> Vec<DampedMode> {
    modes.into_iter().filter(|m| m.frequency_hz < hz).collect()
}

#[test]
fn the_held_rotor_keeps_the_free_rotors_damping() {
    let s = Scenario::from_toml("", "reference", &[]).unwrap();
    let rotors = RotorModes::of(&s).unwrap();
    let free = rotor_definition(&s, Vec::new());
    let aux = free.disc(&s.ring.disc).unwrap().node;
    let mut held = free.assemble().unwrap();
    for local in [dof::U, dof::V] {
        let i = held.free_index(aux, local).unwrap();
        held.stiffness[(i, i)] += HOLD;
    }
    let reference = ComplexRotor::new(&held).unwrap();
    let omega = 500.0 * std::f64::consts::TAU / 60.0;
    let pinned = modes_below(rotors.pinned.modes(omega).unwrap(), 1000.0);
    let spring = modes_below(reference.modes(omega).unwrap(), 1000.0);
    assert_eq!(pinned.len(), spring.len(), "{pinned:?}\n{spring:?}");
    for (p, r) in pinned.iter().zip(&spring) {
        assert_eq!(p.whirl, r.whirl);
        assert!((p.frequency_hz - r.frequency_hz).abs() < 1e-4 * r.frequency_hz, "{p:?} against {r:?}");
        assert!((p.damping_ratio - r.damping_ratio).abs() < 1e-4 * r.damping_ratio, "{p:?} against {r:?}");
    }
    // The mode the held rotor whips in (27.5 Hz) keeps less than the free rotor's 1 %.
    let whip = pinned.iter().find(|m| (m.frequency_hz - 27.5).abs() < 1.0).expect("the 27.5 Hz mode");
    assert!(whip.damping_ratio < 0.0065 && whip.damping_ratio > 0.006, "{whip:?}");
}
