//! A step whose state is no longer finite is an error that names the step and its time, in
//! physical coordinates and in a modal block: a NaN or an infinite force is not integrated on.

use rubsim_plant::spin::SpinSchedule;
use rubsim_plant::timestepping::{LinearSystem, MoreauJean, StepError, TimeSteppingParameters};

const DT: f64 = 1e-5;

/// A chain of `n` 1 kg masses on 1e6 N/m springs, the first tied to ground, with
/// stiffness-proportional damping: one coupled block, modal when it is large enough.
fn chain(n: usize) -> LinearSystem {
    let mut system = LinearSystem::with_mass(&vec![1.0; n]);
    for i in 0..n {
        system.stiffness[(i, i)] = if i + 1 < n { 2e6 } else { 1e6 };
        if i + 1 < n {
            system.stiffness[(i, i + 1)] = -1e6;
            system.stiffness[(i + 1, i)] = -1e6;
        }
    }
    system.damping = &system.stiffness * 1e-5;
    system
}

/// Steps with a force `bad` on DOF 0 from step index 3 on; the error the integrator gives.
fn error_after_a_bad_force(n: usize, bad: f64) -> (StepError, usize) {
    let params = TimeSteppingParameters { dt: DT, ..Default::default() };
    let mut sim = MoreauJean::with_forces(
        params,
        chain(n),
        vec![],
        vec![],
        SpinSchedule::Constant(0.0),
        &[0],
        &Default::default(),
    )
    .expect("a chain the integrator takes");
    let blocks = sim.modal_blocks().len();
    for k in 0..10 {
        let force = if k >= 3 { bad } else { 1.0 };
        if let Err(e) = sim.step_with(&mut |_, _, _, out| out.push((0, force))) {
            return (e, blocks);
        }
    }
    panic!("{n} DOFs, force {bad}: ten steps without an error");
}

#[test]
fn a_force_that_is_not_finite_stops_the_step_it_acts_in() {
    // Three DOFs stay physical; eight are one modal block.
    for (n, modal_blocks) in [(3, 0), (8, 1)] {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (error, blocks) = error_after_a_bad_force(n, bad);
            assert_eq!(blocks, modal_blocks, "{n} DOFs");
            let StepError::NotFinite { time, step } = error else { panic!("{n} DOFs, {bad}: {error:?}") };
            assert_eq!(step, 4, "{n} DOFs, {bad}: the fourth step, the first with the force");
            assert_eq!(time, 4.0 * DT, "{n} DOFs, {bad}");
        }
    }
}
