//! The plant and the controller library in one closed loop with the A/B timing: the ring
//! position loop's step response, the active rub against the passive one, the singularity
//! remedy, and bit-exact determinism.

use controller::{ControllerConfig, ControllerParameters, ControllerState, RingPositioner};
use plant::closed_loop::{run_closed_loop, Sample};
use plant::link::Computed;
use plant::metrics::{MetricWindows, RunMetrics, WhirlDirection};
use plant::rig::Rig;
use plant::scenario::Scenario;
use protocol::{ActuatorCommand, Phase, SensorFrame};
use rubsim_orchestrator::criteria::PAPER;

const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");
const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const EXTENDED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-extended-500rpm.toml");

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load(std::path::Path::new(file), &o).unwrap()
}

fn two_phase(s: &Scenario) -> ControllerConfig {
    rubsim_orchestrator::setup::controller_config(s).unwrap().expect("an active scenario")
}

fn run(s: &Scenario, controller: &mut dyn FnMut(&SensorFrame) -> ActuatorCommand) -> Vec<Sample> {
    let mut rig = Rig::from_scenario(s).unwrap();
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

/// The extended controller's position loop (k_p, k_d: poles at −114 and −1586 1/s, ζ = 2, with
/// the friction compensated at rest) was designed to settle a step within 2 % in 50 ms, with the
/// command one period late and the amplifier lag.
#[test]
fn ring_position_loop_settles_a_step_within_its_design_time() {
    let s = scenario(
        EXTENDED,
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

fn summary(s: &Scenario, samples: &[Sample]) -> RunMetrics {
    plant::metrics::compute(samples, &MetricWindows::of(s))
}

/// A shortened reference experiment (onset at 0.1 s, 2 s in all): both controllers turn the
/// passive backward whirl into forward synchronous full annular rub, rotor centre and contact
/// direction alike; the extended one with the paper's reductions (at this length the passive whirl
/// has not grown to its steady size, which the paper's law needs for −75 %).
#[test]
fn active_ring_gives_forward_synchronous_rub_with_a_fraction_of_the_passive_force() {
    let short = ["unbalance.t_on=0.1", "timing.t_end=2.0", "metrics.steady_window=0.5"];
    let p = scenario(PASSIVE, &short);
    let passive = summary(&p, &run(&p, &mut |f| ActuatorCommand { k: f.k, ..Default::default() }));
    assert_eq!(passive.whirl.rotor.direction, WhirlDirection::Backward);
    assert_eq!(passive.whirl.contact.direction, WhirlDirection::Backward);
    for file in [ACTIVE, EXTENDED] {
        let a = scenario(file, &short);
        let active = summary(&a, &run_two_phase(&a));
        assert!(active.whirl.is_synchronous_forward(0.02), "{file}: {:?}", active.whirl);
        assert!(active.contact.steady_contact_fraction.value >= 0.95, "{file}: {:?}", active.contact);
        assert_eq!(active.ring.stop_hit_periods, 0, "{file}");
        let verdict = PAPER.judge(&passive, &active, a.actuator.stroke);
        assert!(verdict.reductions.force >= 0.85, "{file}: {verdict:?}");
        if file == EXTENDED {
            assert!(verdict.success, "{file}: {verdict:?}");
        }
    }
}

/// Regression: the paper's law taken literally (the ring target crossing the centre) at small
/// unbalance. With the extended controller's loop the ring rolls around the disc: the contact
/// direction whirls backward near −ΩR/δ0 while the rotor centre whirls forward — a centre-only
/// whirl metric calls that forward rub. With the reference loop the rub turns into a fast forward
/// whirl of several hundred newtons. The no-crossing remedy keeps both synchronous and light.
#[test]
fn issue_7_literal_law_rolls_the_ring_around_the_disc_and_the_contact_whirl_shows_it() {
    let base = ["unbalance.force=10.0", "unbalance.t_on=0.1", "timing.t_end=0.9", "metrics.steady_window=0.3"];
    let with = |file: &str, extra: &[&str]| {
        let mut o = base.to_vec();
        o.extend_from_slice(extra);
        let s = scenario(file, &o);
        (summary(&s, &run_two_phase(&s)), s)
    };
    let (rolling, s) = with(EXTENDED, &["controller.centre_crossing=true"]);
    let omega = s.spin.speed_rpm * std::f64::consts::TAU / 60.0;
    let radius = s.disc(&s.ring.disc).unwrap().outer_diameter / 2.0;
    let rolling_hz = -omega * radius / s.ring.clearance / std::f64::consts::TAU;
    let contact = rolling.whirl.contact;
    assert_eq!(contact.direction, WhirlDirection::Backward, "{contact:?}");
    assert!(
        (contact.frequency_hz.value / rolling_hz - 1.0).abs() < 0.02,
        "{} Hz vs {rolling_hz} Hz",
        contact.frequency_hz.value
    );
    assert_eq!(rolling.whirl.rotor.direction, WhirlDirection::Forward, "{:?}", rolling.whirl.rotor);
    assert!(!rolling.whirl.is_synchronous_forward(0.02));
    assert!(rolling.contact.steady_mean_force_n.value > 300.0, "{:?}", rolling.contact);
    let (fast, _) = with(ACTIVE, &["controller.centre_crossing=true"]);
    assert!(!fast.whirl.is_synchronous_forward(0.02), "{:?}", fast.whirl);
    assert!(fast.contact.steady_mean_force_n.value > 100.0, "{:?}", fast.contact);
    for file in [ACTIVE, EXTENDED] {
        let (remedied, _) = with(file, &[]);
        assert!(remedied.whirl.is_synchronous_forward(0.02), "{file}: {:?}", remedied.whirl);
        assert!(remedied.contact.peak_force_n < 60.0, "{file}: remedied peak {} N", remedied.contact.peak_force_n);
    }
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
    assert!(first.iter().any(|x| x.command.phase == Phase::Contact.code()), "the run must reach phase 2");
    assert_eq!(bits(&first), bits(&run_two_phase(&s)), "two identical runs diverged");
}

/// The magnet law has a home on each side: the plant's physics and the controller's nominal
/// model, which it inverts and which may differ in a model-mismatch study. On the reference rig
/// they are the same law, bit for bit, over the stroke and the current range.
#[test]
fn the_controllers_magnet_model_is_the_plants_law_on_the_reference_rig() {
    let s = scenario(ACTIVE, &[]);
    let model = two_phase(&s).model;
    let physics = plant::rig::actuator_parameters(&s.actuator);
    for i in -20..=20 {
        for x in -20..=20 {
            let (current, position) = (i as f64 * s.actuator.bias_current / 20.0, x as f64 * s.actuator.stroke / 20.0);
            let (a, b) = (model.force(current, position), physics.force(current, position));
            assert_eq!(a.to_bits(), b.to_bits(), "i {current} A, x {position} m: {a} N vs {b} N");
        }
    }
}
