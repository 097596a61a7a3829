//! The banded free flight against the dense map (docs/numerics.md, "Banded free flight"): the
//! same discretisation, S⁻¹ applied by a banded LU instead of the explicit inverse, so the
//! trajectories may differ by rounding only.

mod trajectories;

use trajectories::{
    follows_the_dense_map_through_the_onset_of_rubbing, is_deterministic_to_the_bit, relative_difference, rig,
    trajectory,
};

/// The full FE rotor with Rayleigh damping of 1 % at its first mode (11.5 Hz) and at 600 Hz:
/// α = 2ζ ω₁ω₂/(ω₁ + ω₂), β = 2ζ/(ω₁ + ω₂).
const RAYLEIGH: [&str; 4] =
    ["reduction.kind=\"full\"", "damping.kind=\"rayleigh\"", "damping.alpha=1.417", "damping.beta=5.2e-6"];

fn with(base: &[&'static str], more: &[&'static str]) -> Vec<&'static str> {
    base.iter().chain(more).copied().collect()
}

#[test]
fn the_banded_step_follows_the_dense_map_to_rounding_in_free_flight() {
    let o = with(&RAYLEIGH, &["ring.clearance=0.015", "unbalance.t_on=0.0"]);
    let (mut dense, mut banded) = (rig(&o, "dense"), rig(&o, "banded"));
    assert_eq!(dense.integrator().banded(), None);
    let dofs = banded.integrator().q().len();
    // 4 DOFs a node, an element couples two nodes: the band reaches 7 DOFs; the ring's axes
    // come after the rotor's DOFs and couple to nothing.
    assert_eq!(banded.integrator().banded(), Some((dofs, 7)));
    let (a, b) = (trajectory(&mut dense, 5000), trajectory(&mut banded, 5000));
    let d = relative_difference(&a, &b);
    assert!(d[..3].iter().all(|&x| x < 1e-9), "{d:?}");
    assert!(d[..3].iter().any(|&x| x > 0.0), "the two are different arithmetic");
    let (qd, qb) = (dense.integrator().q(), banded.integrator().q());
    let scale = qd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(qd.iter().zip(qb).all(|(x, y)| (x - y).abs() <= 1e-9 * scale));
}

#[test]
fn the_banded_step_follows_the_dense_map_through_the_onset_of_rubbing() {
    follows_the_dense_map_through_the_onset_of_rubbing(&with(&RAYLEIGH, &["unbalance.t_on=0.0"]), "banded");
}

#[test]
fn a_speed_profile_is_banded_too() {
    let o = with(&RAYLEIGH, &["unbalance.t_on=0.0", "spin.profile=[[0.0, 300.0], [0.05, 500.0]]"]);
    let (mut dense, mut banded) = (rig(&o, "dense"), rig(&o, "modal"));
    assert!(banded.integrator().modal_blocks().is_empty());
    assert!(banded.integrator().banded().is_some(), "the default steps the whole rig banded");
    let (a, b) = (trajectory(&mut dense, 1000), trajectory(&mut banded, 1000));
    let d = relative_difference(&a, &b);
    assert!(d[..3].iter().all(|&x| x < 1e-9), "{d:?}");
}

#[test]
fn the_default_keeps_modal_blocks_and_the_reference_rig_unbanded() {
    // The reference (Craig–Bampton, modal damping): the rotor modal, the ring's two axes dense.
    let reference = rig(&[], "modal");
    assert_eq!(reference.integrator().modal_blocks().len(), 1);
    assert_eq!(reference.integrator().banded(), None);
    // The full FE model with modal damping: C is dense, so is the band.
    let full = rig(&["reduction.kind=\"full\"", "shaft.elements=40"], "modal");
    assert!(full.integrator().modal_blocks().is_empty(), "the rotor's 164 DOFs exceed MODAL_MAX_DOFS");
    assert_eq!(full.integrator().banded(), None);
    // With Rayleigh damping the same mesh is banded, ring and all.
    let rayleigh = rig(&with(&RAYLEIGH, &["shaft.elements=40"]), "modal");
    assert_eq!(rayleigh.integrator().banded().map(|b| b.1), Some(7));
    let form = rayleigh.integrator().free_flight_form();
    assert_eq!((form.modal_dofs, form.banded_dofs, form.dense_dofs), (0, 166, 0));
}

#[test]
fn the_banded_step_is_deterministic_to_the_bit() {
    is_deterministic_to_the_bit(&with(&RAYLEIGH, &["unbalance.t_on=0.0"]), "banded");
}
