//! The modal free-flight map against the dense one it replaces (docs/numerics.md, "Free flight
//! in modal coordinates"): the same discretisation evaluated two ways, so the trajectories may
//! differ by rounding only.

mod trajectories;

use trajectories::{
    follows_the_dense_map_through_the_onset_of_rubbing, is_deterministic_to_the_bit, relative_difference, rig,
    trajectory,
};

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
    follows_the_dense_map_through_the_onset_of_rubbing(&["unbalance.t_on=0.0"], "modal");
}

#[test]
fn a_speed_profile_keeps_the_dense_map() {
    let o = ["spin.profile=[[0.0, 100.0], [0.1, 500.0]]"];
    assert!(rig(&o, "modal").integrator().modal_blocks().is_empty());
}

#[test]
fn the_modal_map_is_deterministic_to_the_bit() {
    is_deterministic_to_the_bit(&["unbalance.t_on=0.0"], "modal");
}
