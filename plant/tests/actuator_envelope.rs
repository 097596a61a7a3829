//! The actuators' envelope as the paper states it: forces up to 1000 N, a stroke up to 1 mm at
//! frequencies up to 250 Hz. The amplifier follows a full-bias sinusoidal command as its lag
//! alone would up to 250 Hz; beyond, its slew limit (the supply voltage over the coils'
//! inductance) caps the current at S/(4f), the amplitude of a triangle slewing at S. Driven at
//! 250 Hz the ring on its springs and magnets moves about 1 mm.

use protocol::ActuatorCommand;
use rubsim_plant::rig::{actuator_parameters, Rig};
use rubsim_plant::scenario::Scenario;

fn reference() -> Scenario {
    // The ring far from the rotor: what it does is the actuators' alone.
    Scenario::from_toml("mode = \"active\"\n", "envelope", &["ring.clearance=1e-2".to_string()]).unwrap()
}

/// The steady amplitude of the coil current under i_cmd = i0 sin(2π f t), stepped at `dt`.
fn current_amplitude(f: f64, dt: f64) -> f64 {
    let a = actuator_parameters(&reference().actuator);
    let (mut i, mut peak) = (0.0f64, 0.0f64);
    let steps = (20.0 / f / dt).round() as usize;
    for n in 0..steps {
        let t = n as f64 * dt;
        i = a.advance_current(i, a.bias_current * (std::f64::consts::TAU * f * t).sin(), dt);
        if n > steps / 2 {
            peak = peak.max(i.abs());
        }
    }
    peak
}

#[test]
fn the_amplifier_follows_full_current_up_to_250_hz_and_slews_beyond() {
    let a = actuator_parameters(&reference().actuator);
    assert!((a.force(a.bias_current, 0.0) - 1000.0).abs() < 1e-9, "1000 N at the bias current");
    let tau = a.amplifier_time_constant;
    for f in [10.0, 50.0, 100.0, 250.0] {
        let lag = 1.0 / (1.0 + (std::f64::consts::TAU * f * tau).powi(2)).sqrt();
        let got = current_amplitude(f, 1e-6);
        assert!((got - lag).abs() < 2e-3, "{f} Hz: {got:.4} A against the lag's {lag:.4} A");
    }
    for f in [500.0, 1000.0, 2000.0] {
        let (lag, slew) = (1.0 / (1.0 + (std::f64::consts::TAU * f * tau).powi(2)).sqrt(), a.slew_rate / (4.0 * f));
        let got = current_amplitude(f, 1e-6);
        assert!(slew < lag && got <= slew * 1.001, "{f} Hz: {got:.4} A, slew bound {slew:.4} A, lag {lag:.4} A");
        assert!(got > 0.8 * slew, "{f} Hz: {got:.4} A, the slew bound {slew:.4} A is the limit, not a cut");
    }
    // The step of the rig (1e-5 s) gives the same amplitude as a fine one.
    assert!((current_amplitude(500.0, 1e-5) - current_amplitude(500.0, 1e-7)).abs() < 1e-3);
}

#[test]
fn at_250_hz_the_actuators_move_the_ring_about_a_millimetre() {
    let s = reference();
    let mut rig = Rig::from_scenario(&s).unwrap();
    let (f, i0) = (250.0, s.actuator.bias_current);
    // The amplitude raised over 0.15 s (a raised cosine), so that the start leaves the ring's
    // own 71 Hz mode, which only the guidance friction damps, nearly unexcited.
    let (ramp, t_end) = (0.15, 0.3);
    let periods = (t_end / s.timing.dt_controller).round() as u64;
    let mut peak = 0.0f64;
    for k in 0..periods {
        let t = k as f64 * s.timing.dt_controller;
        let envelope = if t < ramp { 0.5 * (1.0 - (std::f64::consts::PI * t / ramp).cos()) } else { 1.0 };
        let current = envelope * i0 * (std::f64::consts::TAU * f * t).sin();
        rig.apply(&ActuatorCommand { k, current_x: current, current_y: 0.0, phase: 1 });
        let period = rig.step_period().unwrap();
        assert_eq!(period.stop_impulse, 0.0, "the ring stays off its stops at k = {k}");
        if t > t_end - 0.1 {
            peak = peak.max(rig.sensor_frame(k).ring_x.abs());
        }
    }
    eprintln!("ring amplitude at 250 Hz: {:.3} mm", peak * 1e3);
    // 0.95 of 1000 N against the ring's 0.5 kg beyond its 71 Hz resonance: about 0.84 mm.
    assert!(peak > 0.7e-3 && peak < s.actuator.stroke, "ring amplitude at 250 Hz {:.3} mm", peak * 1e3);
}
