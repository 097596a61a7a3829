//! What the tests of the free-flight maps compare: a rig with a chosen map and the per-period
//! trajectory of its passive run.

use rubsim_plant::closed_loop::run_passive;
use rubsim_plant::rig::Rig;
use rubsim_plant::scenario::Scenario;

/// The default rig with `overrides` and `solver.free_flight = free_flight`.
pub fn rig(overrides: &[&str], free_flight: &str) -> Rig {
    let mut o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    o.push(format!("solver.free_flight=\"{free_flight}\""));
    Rig::from_scenario(&Scenario::from_toml("", "test", &o).unwrap()).unwrap()
}

/// (rotor x, rotor y, largest deflection, contact force) of every period.
pub fn trajectory(rig: &mut Rig, periods: u64) -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    run_passive(rig, periods, |s| {
        out.push([s.frame.rotor_x, s.frame.rotor_y, s.shaft_deflection, s.contact_force]);
        Ok(())
    })
    .unwrap();
    out
}

/// Largest difference of each column over its largest magnitude.
pub fn relative_difference(a: &[[f64; 4]], b: &[[f64; 4]]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let scale = a.iter().map(|r| r[c].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        *o = a.iter().zip(b).map(|(x, y)| (x[c] - y[c]).abs()).fold(0.0, f64::max) / scale;
    }
    out
}

/// The passive rub's first 0.3 s after the sudden unbalance with `free_flight` follows the dense
/// map's: every column within 1e-7 relative, the peak contact force within 1e-9.
pub fn follows_the_dense_map_through_the_onset_of_rubbing(overrides: &[&str], free_flight: &str) {
    let (mut dense, mut other) = (rig(overrides, "dense"), rig(overrides, free_flight));
    let (a, b) = (trajectory(&mut dense, 3000), trajectory(&mut other, 3000));
    assert!(a.iter().any(|r| r[3] > 100.0), "the rotor rubs");
    let d = relative_difference(&a, &b);
    assert!(d.iter().all(|&x| x < 1e-7), "{free_flight}: {d:?}");
    let peak = |t: &[[f64; 4]]| t.iter().map(|r| r[3]).fold(0.0, f64::max);
    assert!((peak(&a) - peak(&b)).abs() <= 1e-9 * peak(&a), "{} vs {}", peak(&a), peak(&b));
}

/// Two runs of 1500 periods with `free_flight` give the same bits.
pub fn is_deterministic_to_the_bit(overrides: &[&str], free_flight: &str) {
    let bits = |t: Vec<[f64; 4]>| t.iter().flat_map(|r| r.map(f64::to_bits)).collect::<Vec<u64>>();
    let first = bits(trajectory(&mut rig(overrides, free_flight), 1500));
    assert_eq!(first, bits(trajectory(&mut rig(overrides, free_flight), 1500)));
}
