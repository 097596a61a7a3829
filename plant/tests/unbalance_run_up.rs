//! The mass unbalance under a spin that accelerates: its force on the shaft is the reaction of
//! the eccentric mass, so a free rotor's centre of mass (shaft and mass together) stays at rest
//! whatever Ω(t) does. The oracle is the balance of linear momentum, not the force's formula.

use rubsim_plant::spin::SpinSchedule;
use rubsim_plant::timestepping::{Excitation, LinearSystem, MoreauJean, TimeSteppingParameters, Unbalance};

/// Shaft mass M [kg] and mass unbalance m e [kg m] of the free rotor.
const M: f64 = 2.0;
const ME: f64 = 1e-4;

/// The largest distance of the centre of mass from the origin over the run, relative to the
/// unbalance's own excursion m e / M, for the shaft started where the centre of mass is at rest.
fn centre_of_mass_drift(spin: SpinSchedule, t_end: f64) -> f64 {
    let system = LinearSystem::with_mass(&[M, M]);
    let unit = |i: usize| nalgebra::DVector::from_fn(2, |j, _| if i == j { 1.0 } else { 0.0 });
    let unbalance = Excitation::Rotating {
        x: unit(0),
        y: unit(1),
        amplitude: Unbalance::MassEccentricity(ME),
        phase: 0.0,
        t_on: 0.0,
    };
    let params = TimeSteppingParameters::default();
    let mut sim = MoreauJean::new(params, system, vec![unbalance], vec![], spin.clone()).unwrap();
    // z_cm = z + (m e / M) e^{iφ} = 0 and ż_cm = 0 at t = 0 (φ = 0, Ω = Ω₀; the shaft's mass M
    // stands for the whole rotor, the unbalance mass a small part of it).
    let (r, w0) = (ME / M, spin.omega(0.0));
    sim.set_state(0.0, &[-r, 0.0], &[0.0, -r * w0]);
    let steps = (t_end / params.dt).round() as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        sim.step().unwrap();
        let phi = spin.angle(sim.time());
        let (x, y) = (sim.q()[0] + r * phi.cos(), sim.q()[1] + r * phi.sin());
        worst = worst.max(x.hypot(y) / r);
    }
    worst
}

#[test]
fn an_accelerating_unbalance_leaves_the_centre_of_mass_at_rest() {
    // Run-up 20 → 100 rad/s in 0.4 s (Ω̇ = 200 rad/s², Ω̇/Ω² from 0.5 to 0.02): a tangential force
    // of the wrong sign moves the centre of mass by about 2 Ω̇/Ω² of the excursion.
    let run_up = centre_of_mass_drift(SpinSchedule::Profile(vec![(0.0, 20.0), (0.4, 100.0)]), 0.4);
    assert!(run_up < 1e-3, "run-up: the centre of mass moved {run_up:.3e} of m e / M");
    let coast_down = centre_of_mass_drift(SpinSchedule::Profile(vec![(0.0, 100.0), (0.4, 20.0)]), 0.4);
    assert!(coast_down < 1e-3, "coast-down: the centre of mass moved {coast_down:.3e} of m e / M");
    // At constant speed the same holds (the centrifugal term alone), the reference of the above.
    let constant = centre_of_mass_drift(SpinSchedule::Constant(60.0), 0.4);
    assert!(constant < 1e-3, "constant speed: {constant:.3e}");
    eprintln!(
        "centre of mass drift / (m e / M): run-up {run_up:.2e}, coast-down {coast_down:.2e}, constant {constant:.2e}"
    );
}
