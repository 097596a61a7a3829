//! The assembled rig against independent answers: the FE frequency response (no contact),
//! energy conservation, bit-exact determinism and the drift projection.

use nalgebra::{Complex, DVector};
use proptest::prelude::*;
use rubsim_plant::closed_loop::run_passive;
use rubsim_plant::rig::{rotor_definition, rpm_to_rad_per_s, Rig};
use rubsim_plant::rotor::{dof, ComplexRotor};
use rubsim_plant::scenario::Scenario;

fn scenario(overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml("", "test", &o).unwrap()
}

/// Steady unbalance response at the three discs against the FE model's own frequency-domain
/// solution, within 0.5 %, for the reduced (default) and the full model.
#[test]
fn unbalance_response_without_contact_matches_the_frequency_domain() {
    for kind in ["craig-bampton", "full"] {
        let s = scenario(&[
            "ring.clearance=0.015",
            "unbalance.t_on=0.0",
            "timing.t_end=8.0",
            &format!("reduction.kind=\"{kind}\""),
        ]);
        let mut rig = Rig::from_scenario(&s).unwrap();
        let omega = rpm_to_rad_per_s(s.spin.speed_rpm);
        let def = rotor_definition(&s, vec![]);
        let complex = ComplexRotor::new(rig.rotor()).unwrap();
        let mb = def.disc("mb").unwrap().node;
        let mut force = DVector::from_element(complex.dofs(), Complex::new(0.0, 0.0));
        force[complex.index_of(rig.rotor().free_index(mb, dof::U).unwrap()).unwrap()] =
            Complex::from_polar(s.unbalance.force, s.unbalance.phase);
        let expected = complex.forced_response(omega, &force).unwrap();
        // Project w(t) = u + iv onto e^{iΩt} over 16 spin periods at the end of the run.
        let period = std::f64::consts::TAU / omega;
        let dt = s.timing.dt_plant;
        let window_steps = (16.0 * period / dt).round() as u64;
        let total = (s.timing.t_end / dt).round() as u64;
        let nodes: Vec<usize> = s.discs.iter().map(|d| def.disc(&d.name).unwrap().node).collect();
        let mut sums = vec![Complex::new(0.0, 0.0); nodes.len()];
        for step in 0..total {
            rig.step().unwrap();
            if step >= total - window_steps {
                let t = rig.integrator().time();
                let rot = Complex::from_polar(1.0, -omega * t);
                for (sum, &node) in sums.iter_mut().zip(&nodes) {
                    let (u, v) = rig.node_translation(node).unwrap();
                    *sum += Complex::new(u, v) * rot;
                }
            }
        }
        for (sum, &node) in sums.iter().zip(&nodes) {
            let measured = sum / window_steps as f64;
            let w = expected[complex.index_of(rig.rotor().free_index(node, dof::U).unwrap()).unwrap()];
            let error = (measured - w).norm() / w.norm();
            assert!(
                error < 5e-3,
                "{kind}, node {node}: |W| {} m vs {} m, relative error {error:.2e}",
                measured.norm(),
                w.norm()
            );
        }
    }
}

fn undamped_rig() -> Rig {
    Rig::from_scenario(&scenario(&[
        "damping.ratio=0.0",
        "bearings.0.damping=0.0",
        "bearings.1.damping=0.0",
        "ring.mount_damping=0.0",
        "unbalance.force=0.0",
        "ring.clearance=0.015",
        "spin.speed_rpm=3000.0",
        "shaft.gyroscopics=true",
        "shaft.rotary_inertia=true",
    ]))
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Without damping or forcing the implicit midpoint rule keeps ½uᵀMu + ½qᵀKq (gyroscopic
    /// forces do no work), whatever the initial state.
    #[test]
    fn energy_is_conserved_without_damping(seed in proptest::collection::vec(-1.0f64..1.0, 64)) {
        let mut rig = undamped_rig();
        let n = rig.integrator().q().len();
        let q: Vec<f64> = (0..n).map(|i| 1e-5 * seed[i % seed.len()]).collect();
        let u: Vec<f64> = (0..n).map(|i| 1e-3 * seed[(i + 7) % seed.len()]).collect();
        rig.set_state(0.0, &q, &u);
        let e0 = rig.integrator().system().energy(&q, &u);
        for _ in 0..2000 {
            rig.step().unwrap();
        }
        let e1 = rig.integrator().system().energy(rig.integrator().q(), rig.integrator().u());
        prop_assert!((e1 - e0).abs() <= 1e-10 * e0, "energy {e0} -> {e1}");
    }
}

fn short_rub(overrides: &[&str]) -> Rig {
    let mut o = vec!["unbalance.t_on=0.0", "timing.t_end=0.5", "metrics.steady_window=0.1"];
    o.extend_from_slice(overrides);
    let s = scenario(&o);
    let mut rig = Rig::from_scenario(&s).unwrap();
    run_passive(&mut rig, s.periods(), |_| Ok::<(), std::io::Error>(())).unwrap();
    rig
}

#[test]
fn two_identical_runs_are_bit_identical() {
    let bits =
        |rig: &Rig| rig.integrator().q().iter().chain(rig.integrator().u()).map(|x| x.to_bits()).collect::<Vec<u64>>();
    let first = short_rub(&[]);
    assert!(first.integrator().statistics().steps_with_laws > 1000, "the run must include contact");
    assert_eq!(bits(&first), bits(&short_rub(&[])), "two identical runs diverged");
}

/// Without the projection, |r_N| creeps outward in persistent contact (docs/numerics.md, step 6).
#[test]
fn drift_projection_keeps_the_rotor_inside_the_ring() {
    let penetration = |rig: &Rig| {
        let q = rig.integrator().q();
        let (rx, ry) = (q[rig.rotor_dofs().0] - q[rig.ring_dofs().0], q[rig.rotor_dofs().1] - q[rig.ring_dofs().1]);
        rx.hypot(ry) - 3e-4
    };
    let projected = short_rub(&[]);
    assert!(projected.integrator().statistics().projections > 1000);
    assert!(penetration(&projected) <= 1e-15, "penetration {}", penetration(&projected));
    let drifting = short_rub(&["solver.projection=false"]);
    assert!(penetration(&drifting) > 1e-7, "penetration without projection {}", penetration(&drifting));
}

/// Samples of a passive run: (largest deflection, F_k) per period.
fn record(overrides: &[&str]) -> Vec<(f64, f64)> {
    let s = scenario(overrides);
    let mut rig = Rig::from_scenario(&s).unwrap();
    let mut out = Vec::new();
    run_passive(&mut rig, s.periods(), |x| {
        out.push((x.shaft_deflection, x.contact_force));
        Ok::<(), std::io::Error>(())
    })
    .unwrap();
    out
}

/// With a speed profile the step operators follow Ω within `solver.spin_tolerance`; against
/// rebuilding them at every step (tolerance 0) a run-up through rub moves the largest deflection
/// by less than 1e-4 of its peak at every period, and the peak and mean contact force by less
/// than 1e-3 (F_k of single periods, a non-smooth signal, moves by up to 1e-3 of the peak).
#[test]
fn the_spin_tolerance_moves_a_run_up_with_rub_by_less_than_1e_3() {
    let profile = ["spin.profile=[[0.0, 500.0], [0.4, 700.0]]", "unbalance.t_on=0.0", "timing.t_end=0.4"];
    let run = |tolerance: &str| {
        let mut o = profile.to_vec();
        o.extend(["metrics.steady_window=0.1", tolerance]);
        record(&o)
    };
    let (exact, held) = (run("solver.spin_tolerance=0.0"), run("solver.spin_tolerance=1e-2"));
    let peak = |v: &[(f64, f64)], f: fn(&(f64, f64)) -> f64| v.iter().map(f).fold(0.0, f64::max);
    let (deflection, force) = (peak(&exact, |x| x.0), peak(&exact, |x| x.1));
    assert!(force > 10.0, "the run must rub: peak F_k {force} N");
    let worst_deflection = exact.iter().zip(&held).map(|(a, b)| (a.0 - b.0).abs()).fold(0.0, f64::max);
    let mean = |v: &[(f64, f64)]| v.iter().map(|x| x.1).sum::<f64>() / v.len() as f64;
    eprintln!(
        "deflection {:.2e}, peak F_k {:.2e}, mean F_k {:.2e} relative",
        worst_deflection / deflection,
        (peak(&held, |x| x.1) - force).abs() / force,
        (mean(&held) - mean(&exact)).abs() / mean(&exact)
    );
    assert!(worst_deflection < 1e-4 * deflection, "deflection off by {worst_deflection} of {deflection} m");
    assert!((peak(&held, |x| x.1) - force).abs() < 1e-3 * force, "peak F_k {force} N moved");
    assert!((mean(&held) - mean(&exact)).abs() < 1e-3 * mean(&exact), "mean F_k moved");
}

/// A mass unbalance m·e at constant speed is the force m e Ω²: the same run to 1e-12.
#[test]
fn a_mass_unbalance_at_constant_speed_is_the_force_m_e_omega_squared() {
    let omega = rpm_to_rad_per_s(500.0);
    let me = 30.0 / (omega * omega);
    let common = ["unbalance.t_on=0.0", "timing.t_end=0.3", "metrics.steady_window=0.1"];
    let mass = format!("unbalance.mass_eccentricity={me:?}");
    let mut by_mass = common.to_vec();
    by_mass.extend(["unbalance.kind=\"mass\"", "unbalance.force=0.0", &mass]);
    let (force, mass) = (record(&common), record(&by_mass));
    let scale = force.iter().map(|x| x.0).fold(0.0, f64::max);
    let worst = force.iter().zip(&mass).map(|(a, b)| (a.0 - b.0).abs()).fold(0.0, f64::max);
    assert!(scale > 1e-4 && worst <= 1e-12 * scale, "{worst} of {scale} m");
}

/// Typed parameters built by a program are checked when the rig is assembled: a wrong disc name
/// or a controller period that is no whole number of plant steps is an error that says so.
#[test]
fn rig_parameters_that_make_no_rig_are_errors_that_name_the_cause() {
    use rubsim_plant::rig::{RigError, RigParameters};
    let s = scenario(&[]);
    let mut p = RigParameters::of(&s);
    p.ring_disc = "nowhere".into();
    assert_eq!(Rig::new(&p).unwrap_err(), RigError::UnknownDisc { name: "nowhere".into() });
    let mut p = RigParameters::of(&s);
    p.dt_controller = 1.5e-5;
    let e = Rig::new(&p).unwrap_err();
    assert!(matches!(e, RigError::NotMultiple { .. }), "{e}");
    assert!(e.to_string().contains("1.5e-5") || e.to_string().contains("0.000015"), "{e}");
}

/// `Rig::actuator_force` is the magnet law at the coil currents and ring position: on an active
/// rig after periods of a nonzero command (currents lagging it, ring moved), and [0, 0] on a
/// passive rig given the same command.
#[test]
fn the_actuator_force_is_the_magnet_law_at_the_coil_current_and_ring_position() {
    use protocol::ActuatorCommand;
    let command = ActuatorCommand { k: 0, current_x: 0.4, current_y: -0.25, phase: 0 };
    let s = scenario(&["mode=\"active\""]);
    let mut rig = Rig::from_scenario(&s).unwrap();
    assert_eq!(rig.actuator_force(), [0.0, 0.0], "no current, ring centred: the magnets cancel");
    rig.apply(&command);
    for _ in 0..3 {
        rig.step_period().unwrap();
    }
    let act = rubsim_plant::rig::actuator_parameters(&s.actuator);
    let [ix, iy] = rig.coil_current();
    let q = rig.integrator().q();
    let (x, y) = (q[rig.ring_dofs().0], q[rig.ring_dofs().1]);
    assert!(ix > 0.0 && ix < command.current_x && iy < 0.0 && iy > command.current_y, "currents {ix}, {iy}");
    assert!(x > 0.0 && y < 0.0, "ring at ({x}, {y})");
    let force = rig.actuator_force();
    assert_eq!(force, [act.force(ix, x), act.force(iy, y)]);
    assert!(force[0] > 100.0 && force[1] < -50.0, "force {force:?}");

    let mut passive = Rig::from_scenario(&scenario(&["mode=\"passive\""])).unwrap();
    passive.apply(&command);
    for _ in 0..3 {
        passive.step_period().unwrap();
    }
    assert_eq!(passive.actuator_force(), [0.0, 0.0]);
}

/// A passive ring on a 1e4 N/m mount without damping, with 2 N of guidance friction
/// (`ring.guidance_friction`), let go 0.5 mm off its centre on x: a Coulomb oscillator loses
/// 2F/k = 0.4 mm a half cycle, so it swings to −0.1 mm in π√(m/k) = 22.2 ms and sticks there,
/// k·0.1 mm = 1 N being less than the friction; without friction it swings back to +0.5 mm.
#[test]
fn a_passive_ring_on_guidance_friction_sticks_where_the_coulomb_oscillator_does() {
    for (friction, expected) in [(2.0, -1e-4), (0.0, 5e-4)] {
        let s = scenario(&[
            "ring.clearance=0.015",
            "unbalance.force=0.0",
            "ring.mount_stiffness=1e4",
            "ring.mount_damping=0.0",
            &format!("ring.guidance_friction={friction}"),
        ]);
        let mut rig = Rig::from_scenario(&s).unwrap();
        let (x, _) = rig.ring_dofs();
        let mut q = rig.integrator().q().to_vec();
        let u = vec![0.0; q.len()];
        q[x] = 5e-4;
        rig.set_state(0.0, &q, &u);
        let half_period = std::f64::consts::PI * (s.ring.mass / 1e4).sqrt();
        let steps = (2.0 * half_period / s.timing.dt_plant).round() as usize;
        let mut lowest = f64::INFINITY;
        for _ in 0..steps {
            rig.step().unwrap();
            lowest = lowest.min(rig.integrator().q()[x]);
        }
        let end = rig.integrator().q()[x];
        assert!((end - expected).abs() < 2e-6, "friction {friction} N: ends at {end} m");
        let swing = if friction > 0.0 { expected } else { -expected };
        assert!((lowest - swing).abs() < 2e-6, "friction {friction} N: swung to {lowest} m");
    }
}
