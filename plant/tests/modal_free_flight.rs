//! The modal free-flight map against the dense one it replaces (docs/numerics.md, "Free flight
//! in modal coordinates"): the same discretisation evaluated two ways, so the trajectories may
//! differ by rounding only.

use rubsim_plant::rig::Rig;
use rubsim_plant::run::run_passive;
use rubsim_plant::scenario::Scenario;

fn rig(overrides: &[&str], free_flight: &str) -> Rig {
    let mut o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    o.push(format!("solver.free_flight=\"{free_flight}\""));
    Rig::from_scenario(&Scenario::from_toml("", "test", &o).unwrap()).unwrap()
}

/// (rotor x, rotor y, largest deflection, contact force) of every period.
fn trajectory(rig: &mut Rig, periods: u64) -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    run_passive(rig, periods, |s| {
        out.push([s.frame.rotor_x, s.frame.rotor_y, s.shaft_deflection, s.contact_force]);
        Ok(())
    })
    .unwrap();
    out
}

/// Largest difference of each column over its largest magnitude.
fn relative_difference(a: &[[f64; 4]], b: &[[f64; 4]]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let scale = a.iter().map(|r| r[c].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        *o = a.iter().zip(b).map(|(x, y)| (x[c] - y[c]).abs()).fold(0.0, f64::max) / scale;
    }
    out
}

#[test]
fn the_modal_map_follows_the_dense_one_to_rounding_in_free_flight() {
    for kind in ["craig-bampton", "full"] {
        let o = ["ring.clearance=0.015", "unbalance.t_on=0.0", &format!("reduction.kind=\"{kind}\"")];
        let (mut dense, mut modal) = (rig(&o, "dense"), rig(&o, "modal"));
        assert!(dense.integrator().modal_blocks().is_empty());
        let blocks = modal.integrator().modal_blocks();
        assert_eq!(blocks.len(), 1, "{kind}: the rotor is one modal block");
        assert_eq!(blocks[0].0, modal.reduced().dofs(), "{kind}: the block is the rotor");
        // 0.5 s: the lowest mode (11.5 Hz, ζ ≈ 1 %) has not yet forgotten its start, so an error in
        // its eigenvalue would show as a growing difference.
        let (a, b) = (trajectory(&mut dense, 5000), trajectory(&mut modal, 5000));
        let d = relative_difference(&a, &b);
        assert!(d[..3].iter().all(|&x| x < 1e-9), "{kind}: {d:?}");
        assert!(d[..3].iter().any(|&x| x > 0.0), "{kind}: the two maps are different arithmetic");
        // The full state the modal coordinates rebuild is the dense one's.
        let (qd, qm) = (dense.integrator().q(), modal.integrator().q());
        let scale = qd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(qd.iter().zip(qm).all(|(x, y)| (x - y).abs() <= 1e-9 * scale), "{kind}");
    }
}

#[test]
fn the_modal_map_follows_the_dense_one_through_the_onset_of_rubbing() {
    // The passive backward whirl's first contacts after the sudden unbalance.
    let o = ["unbalance.t_on=0.0"];
    let (mut dense, mut modal) = (rig(&o, "dense"), rig(&o, "modal"));
    let (a, b) = (trajectory(&mut dense, 3000), trajectory(&mut modal, 3000));
    assert!(a.iter().any(|r| r[3] > 100.0), "the rotor rubs");
    let d = relative_difference(&a, &b);
    assert!(d.iter().all(|&x| x < 1e-7), "{d:?}");
    let peak = |t: &[[f64; 4]]| t.iter().map(|r| r[3]).fold(0.0, f64::max);
    assert!((peak(&a) - peak(&b)).abs() <= 1e-9 * peak(&a), "{} vs {}", peak(&a), peak(&b));
}

#[test]
fn a_speed_profile_keeps_the_dense_map() {
    let o = ["spin.profile=[[0.0, 100.0], [0.1, 500.0]]"];
    assert!(rig(&o, "modal").integrator().modal_blocks().is_empty());
}

#[test]
fn the_modal_map_is_deterministic_to_the_bit() {
    let o = ["unbalance.t_on=0.0"];
    let bits = |t: Vec<[f64; 4]>| t.iter().flat_map(|r| r.map(f64::to_bits)).collect::<Vec<u64>>();
    let first = bits(trajectory(&mut rig(&o, "modal"), 1500));
    assert_eq!(first, bits(trajectory(&mut rig(&o, "modal"), 1500)));
}
