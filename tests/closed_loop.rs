//! The plant and the controller library in one closed loop with the A/B timing: the ring
//! position loop's step response, the active rub against the passive one, the singularity
//! remedy, and bit-exact determinism.

use controller::{ControllerConfig, ControllerParameters, ControllerState, RingPositioner};
use plant::rig::Rig;
use plant::run::{run_closed_loop, Computed, Sample};
use plant::scenario::Scenario;
use protocol::{ActuatorCommand, SensorFrame};

const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(std::path::Path::new(file), &o).unwrap()
}

fn two_phase(s: &Scenario) -> ControllerConfig {
    rubsim_orchestrator::setup::controller_config(s).unwrap().expect("an active scenario")
}

fn run(s: &Scenario, controller: &mut dyn FnMut(&SensorFrame) -> ActuatorCommand) -> Vec<Sample> {
    let mut rig = Rig::new(s).unwrap();
    let mut samples = Vec::new();
    run_closed_loop(&mut rig, s.periods(), &mut Computed::new(controller), |x| {
        samples.push(*x);
        Ok(())
    })
    .unwrap();
    samples
}

fn run_two_phase(s: &Scenario) -> Vec<Sample> {
    let config = two_phase(s);
    let mut state = ControllerState::default();
    run(s, &mut |frame| {
        let (next, command, _) = config.step(&state, frame);
        state = next;
        command
    })
}

/// The position loop (k_p, k_d of the scenario: poles at −114 and −1586 1/s, ζ = 2) was designed
/// to settle a step within 2 % in 50 ms, with the command one period late and the amplifier lag.
#[test]
fn ring_position_loop_settles_a_step_within_its_design_time() {
    let s = scenario(
        ACTIVE,
        &["unbalance.force=0.0", "unbalance.t_on=0.0", "timing.t_end=0.6", "metrics.steady_window=0.1"],
    );
    let step = 2e-4;
    let positioner = RingPositioner {
        ring_loop: ControllerParameters::from_table(&s.controller).unwrap().ring_loop(),
        model: two_phase(&s).model,
        target: (step, -0.5 * step),
        dt: s.timing.dt_controller,
    };
    let mut previous = None;
    let samples = run(&s, &mut |frame| {
        let (command, ring) = positioner.step(previous, frame);
        previous = Some(ring);
        command
    });
    // Distance to the target relative to the step.
    let size = step * 1.25f64.sqrt();
    let error = |x: &Sample| (x.frame.ring_x - step).hypot(x.frame.ring_y + 0.5 * step) / size;
    let settled = samples.iter().rposition(|x| error(x) > 0.02).map_or(0.0, |k| samples[k + 1].frame.t);
    let overshoot = samples.iter().map(|x| x.frame.ring_x / step - 1.0).fold(f64::NEG_INFINITY, f64::max);
    eprintln!("ring step: 2 % settling {settled} s, overshoot {overshoot:+.4}");
    assert!(settled <= 0.05, "settled within 2 % only after {settled} s");
    assert!(overshoot < 0.02, "overshoot {overshoot}");
    // It never touched the rotor.
    assert!(samples.iter().all(|x| x.contact_force == 0.0));
}

fn summary(s: &Scenario, samples: &[Sample]) -> plant::metrics::RunMetrics {
    plant::metrics::compute(
        samples,
        &plant::metrics::MetricWindows {
            t_on: s.unbalance.t_on,
            t_end: s.timing.t_end,
            steady_window: s.metrics.steady_window,
            contact_threshold: s.metrics.contact_threshold,
            whirl_noise_floor: s.metrics.whirl_noise_floor,
            spin_hz: s.spin.speed_rpm / 60.0,
        },
    )
}

/// A shortened reference experiment (onset at 0.1 s, 1.2 s in all): the active ring turns the
/// passive backward whirl into forward synchronous full annular rub with small forces.
#[test]
fn active_ring_gives_forward_synchronous_rub_with_a_fraction_of_the_passive_force() {
    let short = ["unbalance.t_on=0.1", "timing.t_end=1.2"];
    let p = scenario(PASSIVE, &short);
    let a = scenario(ACTIVE, &short);
    let passive = summary(&p, &run(&p, &mut |f| ActuatorCommand { k: f.k, ..Default::default() }));
    let active = summary(&a, &run_two_phase(&a));
    assert_eq!(passive.whirl.direction, "backward");
    let ratio = active.whirl.ratio_to_spin.unwrap();
    assert!((ratio - 1.0).abs() <= 0.02, "active whirl/spin = {ratio}");
    assert!(active.contact.steady_contact_fraction >= 0.95, "{}", active.contact.steady_contact_fraction);
    let force = 1.0 - active.contact.peak_force_n / passive.contact.peak_force_n;
    let deflection = 1.0 - active.deflection.shaft_steady_max_m / passive.deflection.shaft_steady_max_m;
    assert!(force >= 0.85, "force reduction {force}");
    assert!(deflection >= 0.75, "deflection reduction {deflection}");
    assert_eq!(active.ring.stop_hit_periods, 0);
}

/// Regression: the paper's law taken literally (target across the centre) drops ring and disc
/// into the rolling whirl at small unbalance; our remedy keeps the rub light.
#[test]
fn issue_3_centre_crossing_rolling_whirl_at_small_unbalance() {
    let base = ["unbalance.force=10.0", "unbalance.t_on=0.1", "timing.t_end=0.9", "metrics.steady_window=0.3"];
    let literal = scenario(ACTIVE, &[base[0], base[1], base[2], base[3], "controller.centre_crossing=true"]);
    let remedied = scenario(ACTIVE, &base);
    let literal = summary(&literal, &run_two_phase(&literal));
    let remedied = summary(&remedied, &run_two_phase(&remedied));
    assert!(literal.contact.peak_force_n > 300.0, "literal law peak {} N", literal.contact.peak_force_n);
    assert!(remedied.contact.peak_force_n < 60.0, "remedied peak {} N", remedied.contact.peak_force_n);
    assert!((remedied.whirl.ratio_to_spin.unwrap() - 1.0).abs() <= 0.02);
}

#[test]
fn two_identical_active_runs_are_bit_identical() {
    let s = scenario(ACTIVE, &["unbalance.t_on=0.05", "timing.t_end=0.3", "metrics.steady_window=0.1"]);
    let bits = |v: &[Sample]| {
        v.iter()
            .flat_map(|x| [x.frame.rotor_x, x.frame.ring_y, x.contact_force, x.command.current_x, x.coil_current[1]])
            .map(f64::to_bits)
            .collect::<Vec<u64>>()
    };
    let first = run_two_phase(&s);
    assert!(first.iter().any(|x| x.command.phase == 2), "the run must reach phase 2");
    assert_eq!(bits(&first), bits(&run_two_phase(&s)), "two identical runs diverged");
}
