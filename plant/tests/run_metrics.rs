//! The run metrics that issue 29 found foolable, against hand-computed answers on synthetic
//! records (docs/metrics.md): the sustained peak, the time in contact and the whirl along the
//! run.

use rubsim_plant::closed_loop::Sample;
use rubsim_plant::metrics::{compute, Accumulator, MetricWindows, TrackWindow};
use rubsim_plant::scenario::Scenario;

/// The windows of the default scenario over [0, t_end] with controller period `dt_controller`.
fn windows(t_end: f64, dt_controller: f64) -> MetricWindows {
    let mut s = Scenario::default();
    s.timing.dt_controller = dt_controller;
    s.timing.dt_plant = dt_controller / 10.0;
    MetricWindows { t_on: 0.0, t_end, steady_window: t_end, ..MetricWindows::of(&s) }
}

/// `n` samples every `dt`, each from `at(k, t)`.
fn record(n: u64, dt: f64, at: impl Fn(u64, f64, &mut Sample)) -> Vec<Sample> {
    (0..n)
        .map(|k| {
            let mut s = Sample::default();
            (s.frame.k, s.frame.t) = (k, k as f64 * dt);
            at(k, s.frame.t, &mut s);
            s
        })
        .collect()
}

/// One impact of 7.71 mN s (the paper's law's 77.1 N period at ΔtC = 0.1 ms) and, later, a
/// contact that bears 40 N for 3 ms. Recorded at ΔtC = 0.1 ms the impact is the period peak,
/// 77.1 N; at 0.2 ms the same impulse is 38.55 N and the period peak is the 40 N contact: the
/// period peak depends on ΔtC. The sustained peak (1 ms) is 40 N at both, and the impact alone
/// is 7.71 mN s / 1 ms = 7.71 N at both.
#[test]
fn the_sustained_peak_does_not_depend_on_the_controller_period() {
    let (impulse, bearing) = (7.71e-3, 40.0);
    for dt in [1e-4, 2e-4] {
        let impact = |k: u64| k as f64 * dt == 0.01;
        let bears = |t: f64| (0.05..0.053 - 1e-9).contains(&t);
        let force = |k, t| {
            if impact(k) {
                impulse / dt
            } else if bears(t) {
                bearing
            } else {
                0.0
            }
        };
        let samples = record((0.1 / dt) as u64, dt, |k, t, s| s.contact_force = force(k, t));
        let m = compute(&samples, &windows(0.1, dt)).contact;
        assert_eq!(m.peak_force_n, (impulse / dt).max(bearing), "ΔtC {dt}");
        assert!((m.sustained_peak_force_n - bearing).abs() < 1e-12, "ΔtC {dt}: {m:?}");
        let alone = record((0.04 / dt) as u64, dt, |k, t, s| s.contact_force = force(k, t));
        let m = compute(&alone, &windows(0.04, dt)).contact;
        assert!((m.sustained_peak_force_n - impulse / 1e-3).abs() < 1e-12, "ΔtC {dt}: {m:?}");
    }
}

/// The steady contact fraction counts plant steps: a period that grazes at one of its N = 10
/// steps (F_k = 0.05 N, above the first-contact threshold) counts 1/10, not 1. Half the periods
/// in contact throughout and half grazing give 0.5 + 0.5/10 = 0.55 (the period count of
/// e80a494 gave 1.0).
#[test]
fn a_graze_counts_its_steps_not_its_period() {
    let dt = 1e-4;
    let w = windows(0.01, dt);
    assert_eq!(w.steps_per_period, 10);
    let samples = record(100, dt, |k, _, s| {
        (s.contact_force, s.contact_steps) = if k % 2 == 0 { (15.0, 10) } else { (0.05, 1) };
    });
    let fraction = compute(&samples, &w).contact.steady_contact_fraction;
    assert!((fraction.value - 0.55).abs() < 1e-15, "{fraction:?}");
    assert!(samples.iter().all(|s| s.contact_force > w.contact_threshold));
}

/// The whirl along the run of a synchronous forward orbit on a run-up from 5 Hz at 5 Hz/s:
/// every window's ratio is +1 to 1 mHz over its spin, while the steady window's
/// spin drifts and its ratio is no steady figure. Windows near rest (|spin| below the
/// resolution) and below the noise floor have no ratio.
#[test]
fn a_run_up_is_tracked_window_by_window() {
    let dt = 1e-4;
    let (f0, rate) = (5.0, 5.0);
    let angle = |t: f64| std::f64::consts::TAU * (f0 * t + 0.5 * rate * t * t);
    let samples = record(40_000, dt, |_, t, s| {
        s.frame.encoder_angle = angle(t);
        (s.frame.rotor_x, s.frame.rotor_y) = (1e-4 * angle(t).cos(), 1e-4 * angle(t).sin());
    });
    assert!(!compute(&samples, &windows(4.0, dt)).whirl.spin_hz.steady);
    let windows_of_run = track(&samples, windows(4.0, dt));
    // 0.5 s windows: eight, from 0, 0.5, …, 3.5 s.
    assert_eq!(windows_of_run.len(), 8);
    for (i, w) in windows_of_run.iter().enumerate() {
        let mid = 0.5 * (w.from_s + w.to_s);
        assert!((w.from_s - 0.5 * i as f64).abs() < 1e-9, "{w:?}");
        assert!((w.spin_hz - (f0 + rate * mid)).abs() < 1e-9, "{w:?}");
        assert!((w.resolution_hz - 4.0).abs() < 1e-9);
        // A linear chirp's Hann spectrum peaks at its mean frequency: to 1 mHz here.
        let ratio = w.rotor.ratio_to_spin.expect("a whirl well above the noise floor");
        assert!((ratio - 1.0).abs() < 1e-3 / w.spin_hz, "{w:?}");
        assert_eq!(w.rotor, w.contact);
    }
    // A shaft at rest with a 11.49 Hz mode ringing, and a shaft at 8 Hz with an orbit below
    // the noise floor: a frequency but no ratio, then nothing.
    let resting = record(10_000, dt, |_, t, s| {
        let ring = std::f64::consts::TAU * 11.49 * t;
        (s.frame.rotor_x, s.frame.rotor_y) = (1e-5 * ring.cos(), 1e-5 * ring.sin());
    });
    for w in track(&resting, windows(1.0, dt)) {
        assert!((w.rotor.frequency_hz.unwrap() - 11.49).abs() < 0.1 && w.rotor.ratio_to_spin.is_none(), "{w:?}");
    }
    let quiet = record(10_000, dt, |_, t, s| {
        s.frame.encoder_angle = std::f64::consts::TAU * 8.0 * t;
        (s.frame.rotor_x, s.frame.rotor_y) = (1e-9 * (50.0 * t).cos(), 1e-9 * (50.0 * t).sin());
    });
    for w in track(&quiet, windows(1.0, dt)) {
        assert_eq!((w.rotor.frequency_hz, w.rotor.ratio_to_spin), (None, None), "{w:?}");
    }
}

/// The whirl track of `samples`.
fn track(samples: &[Sample], w: MetricWindows) -> Vec<TrackWindow> {
    let mut a = Accumulator::new(w);
    for s in samples {
        a.push(s);
    }
    a.finish_with_track().1
}
