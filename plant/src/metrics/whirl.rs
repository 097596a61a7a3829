//! Whirl: the dominant signed frequency of a planar orbit written as x + i y, its ratio to the
//! spin and the direction that ratio's sign gives (docs/metrics.md).
//!
//! The spectrum is the Hann-windowed DTFT of the orbit about its mean; the peak is found on an
//! 8× zero-padded FFT and refined on the continuous DTFT. Two tones closer than the Hann main
//! lobe's half-width 2/T (T the window length) merge into one peak: that is the resolution
//! reported beside every frequency.

use num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

use super::steady::Steady;

/// Direction of a whirl relative to the spin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WhirlDirection {
    /// Whirl/spin > 0: the orbit turns with the shaft.
    Forward,
    /// Whirl/spin < 0: the orbit turns against the shaft.
    Backward,
    /// No orbit above the noise floor, or no spin to compare with.
    None,
}

impl std::fmt::Display for WhirlDirection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            WhirlDirection::Forward => "forward",
            WhirlDirection::Backward => "backward",
            WhirlDirection::None => "none",
        })
    }
}

/// The whirl of one orbit over the steady window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Whirl {
    /// Decided by the sign of `ratio_to_spin`.
    pub direction: WhirlDirection,
    /// Dominant frequency of x + i y, signed (+ counter-clockwise about +z) [Hz]; 0 without an
    /// orbit above the noise floor.
    pub frequency_hz: Steady,
    /// frequency_hz / spin frequency over the same window (null without whirl, and near rest:
    /// |spin| below `resolution_hz`).
    pub ratio_to_spin: Option<f64>,
    /// RMS orbit amplitude about the mean [m].
    pub rms_amplitude_m: f64,
    /// Hann main-lobe half-width 2/T of the window [Hz]: closer tones merge (null: too short).
    pub resolution_hz: Option<f64>,
}

/// Fewest samples a frequency is estimated from.
const MIN_SAMPLES: usize = 16;

impl Whirl {
    /// The whirl of `orbit`, sampled every `dt`, against the mean spin `spin_hz` of the window.
    pub fn of(orbit: &[Complex<f64>], dt: f64, spin_hz: f64, noise_floor: f64, drift_limit: f64) -> Self {
        let (first, second) = orbit.split_at(orbit.len() / 2);
        let tone = |o: &[Complex<f64>]| dominant_tone(o, dt, noise_floor);
        let whole = tone(orbit);
        let frequency = whole.map_or(0.0, |t| t.frequency_hz);
        let frequency_hz = Steady::from_parts(
            frequency,
            tone(first).map_or(0.0, |t| t.frequency_hz),
            tone(second).map_or(0.0, |t| t.frequency_hz),
            drift_limit,
        );
        let resolution_hz = (orbit.len() >= MIN_SAMPLES && dt > 0.0).then(|| 2.0 / (orbit.len() as f64 * dt));
        // Near rest (|spin| below the resolution) a ratio means nothing: a free mode ringing on
        // a stopped shaft is no whirl of ×13.
        let spinning = resolution_hz.is_some_and(|r| spin_hz.abs() >= r);
        let ratio_to_spin = (whole.is_some() && spinning).then(|| frequency / spin_hz);
        let direction = match ratio_to_spin {
            Some(r) if r > 0.0 => WhirlDirection::Forward,
            Some(r) if r < 0.0 => WhirlDirection::Backward,
            _ => WhirlDirection::None,
        };
        Self { direction, frequency_hz, ratio_to_spin, rms_amplitude_m: rms_about_mean(orbit), resolution_hz }
    }

    /// Whether the whirl is forward and synchronous: |whirl/spin − 1| ≤ `tolerance`.
    pub fn is_synchronous_forward(&self, tolerance: f64) -> bool {
        self.ratio_to_spin.is_some_and(|r| (r - 1.0).abs() <= tolerance)
    }
}

/// The dominant tone of an orbit.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tone {
    frequency_hz: f64,
}

fn rms_about_mean(orbit: &[Complex<f64>]) -> f64 {
    if orbit.is_empty() {
        return 0.0;
    }
    let mean = orbit.iter().sum::<Complex<f64>>() / orbit.len() as f64;
    (orbit.iter().map(|z| (z - mean).norm_sqr()).sum::<f64>() / orbit.len() as f64).sqrt()
}

/// The dominant frequency of the orbit about its mean from the interpolated FFT peak
/// ([`interpolated_frequency`]) [Hz]; `None` when it is too short or its RMS amplitude is below
/// `noise_floor`.
pub(super) fn interpolated_tone_hz(orbit: &[Complex<f64>], dt: f64, noise_floor: f64) -> Option<f64> {
    about_mean(orbit, dt, noise_floor).map(|centred| interpolated_frequency(&centred, dt))
}

/// The dominant tone of the orbit about its mean; `None` when it is too short or its RMS
/// amplitude is below `noise_floor`.
fn dominant_tone(orbit: &[Complex<f64>], dt: f64, noise_floor: f64) -> Option<Tone> {
    about_mean(orbit, dt, noise_floor).map(|centred| Tone { frequency_hz: dominant_frequency(&centred, dt) })
}

/// The orbit about its mean; `None` when it is too short for a spectrum or its RMS amplitude is
/// below `noise_floor`.
fn about_mean(orbit: &[Complex<f64>], dt: f64, noise_floor: f64) -> Option<Vec<Complex<f64>>> {
    if orbit.len() < MIN_SAMPLES || dt <= 0.0 || rms_about_mean(orbit) < noise_floor {
        return None;
    }
    let mean = orbit.iter().sum::<Complex<f64>>() / orbit.len() as f64;
    Some(orbit.iter().map(|z| z - mean).collect())
}

thread_local! {
    /// The FFT plans of this thread, one per length: the whirl along the run takes a spectrum of
    /// the same length every window, and planning one costs more than the transform. A plan
    /// depends only on the length and the processor, so the cache changes no bit.
    static PLANNER: std::cell::RefCell<FftPlanner<f64>> = std::cell::RefCell::new(FftPlanner::new());
}

/// The Hann-windowed signal and the squared magnitude of its 8× zero-padded FFT, with the bin
/// spacing [Hz].
fn padded_spectrum(signal: &[Complex<f64>], dt: f64) -> (Vec<Complex<f64>>, Vec<f64>, f64) {
    let n = signal.len();
    let windowed: Vec<Complex<f64>> = signal
        .iter()
        .enumerate()
        .map(|(k, z)| z * (0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1) as f64).cos()))
        .collect();
    let padded_len = (8 * n).next_power_of_two();
    let mut buffer = windowed.clone();
    buffer.resize(padded_len, Complex::new(0.0, 0.0));
    PLANNER.with_borrow_mut(|planner| planner.plan_fft_forward(padded_len)).process(&mut buffer);
    (windowed, buffer.iter().map(|z| z.norm_sqr()).collect(), 1.0 / (padded_len as f64 * dt))
}

/// The highest bin of a spectrum, signed (negative frequencies in the upper half).
fn peak_bin(power: &[f64]) -> (usize, f64) {
    let len = power.len();
    let peak = (0..len).max_by(|&a, &b| power[a].total_cmp(&power[b])).unwrap_or(0);
    (peak, if peak > len / 2 { peak as f64 - len as f64 } else { peak as f64 })
}

/// The peak of the Hann-windowed spectrum from the 8× zero-padded FFT alone, interpolated by the
/// parabola through the logarithms of the three bins around it [Hz]: within 1e-4 of a bin of
/// [`dominant_frequency`], at a fraction of its cost (no DTFT evaluations).
/// The whirl along the run takes one every window.
pub(super) fn interpolated_frequency(signal: &[Complex<f64>], dt: f64) -> f64 {
    let (_, power, df) = padded_spectrum(signal, dt);
    let (peak, signed_bin) = peak_bin(&power);
    let len = power.len();
    let ln = |i: usize| power[i].max(f64::MIN_POSITIVE).ln();
    let (below, at, above) = (ln((peak + len - 1) % len), ln(peak), ln((peak + 1) % len));
    let curvature = below - 2.0 * at + above;
    let offset = if curvature < 0.0 { 0.5 * (below - above) / curvature } else { 0.0 };
    (signed_bin + offset) * df
}

/// Peak of the Hann-windowed spectrum: coarse on an 8× zero-padded FFT, then refined by
/// golden-section search on the continuous DTFT magnitude (exact for a single tone).
pub fn dominant_frequency(signal: &[Complex<f64>], dt: f64) -> f64 {
    let (windowed, power, df) = padded_spectrum(signal, dt);
    let (_, signed_bin) = peak_bin(&power);
    let magnitude = |f: f64| {
        let step = Complex::from_polar(1.0, -std::f64::consts::TAU * f * dt);
        let mut phasor = Complex::new(1.0, 0.0);
        let mut sum = Complex::new(0.0, 0.0);
        for z in &windowed {
            sum += z * phasor;
            phasor *= step;
        }
        sum.norm_sqr()
    };
    let (mut a, mut b) = ((signed_bin - 1.0) * df, (signed_bin + 1.0) * df);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut fc, mut fd) = (magnitude(c), magnitude(d));
    for _ in 0..60 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - ratio * (b - a);
            fc = magnitude(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + ratio * (b - a);
            fd = magnitude(d);
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn tones(parts: &[(f64, f64, f64)], dt: f64, n: usize) -> Vec<Complex<f64>> {
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                parts.iter().map(|&(amp, f, phase)| Complex::from_polar(amp, TAU * f * t + phase)).sum()
            })
            .collect()
    }

    /// The interpolated FFT peak against the refined one, for tones across a bin of the 8×
    /// padded spectrum (0.153 Hz over 0.5 s), forward and backward, alone and with a 1 % tone at
    /// 3 Hz: within 1e-4 of a bin of each other (measured ≤ 7.4e-5), and the refined peak of a
    /// lone tone within 1e-5 of a bin of it (≤ 5.0e-6). The second tone's leakage moves both,
    /// by up to 4.6e-3 of a bin near it.
    #[test]
    fn the_interpolated_peak_is_within_a_ten_thousandth_of_a_bin_of_the_refined_one() {
        let (dt, n) = (1e-4, 5000usize);
        let bin = 1.0 / ((8 * n).next_power_of_two() as f64 * dt);
        for f in [8.33, -26.3, 11.49, 123.456, -501.3] {
            for shift in [0.0, 0.25, 0.5, 0.75] {
                let tone = f + shift * bin;
                for (second, signal) in [
                    (false, tones(&[(1e-4, tone, 0.3)], dt, n)),
                    (true, tones(&[(1e-4, tone, 0.3), (1e-6, 3.0, 0.0)], dt, n)),
                ] {
                    let (refined, interpolated) =
                        (dominant_frequency(&signal, dt), interpolated_frequency(&signal, dt));
                    assert!((interpolated - refined).abs() < 1e-4 * bin, "{tone} Hz: {interpolated} vs {refined}");
                    assert!(second || (refined - tone).abs() < 1e-5 * bin, "{tone} Hz: refined {refined}");
                }
            }
        }
    }

    #[test]
    fn finds_a_backward_tone_between_bins() {
        let signal = tones(&[(1e-4, -123.456, 0.0), (1e-6, 8.3, 0.0)], 1e-4, 5000);
        let found = dominant_frequency(&signal, 1e-4);
        assert!((found - -123.456).abs() < 1e-3, "{found}");
    }

    /// The synchronous response beating against the rotor's 11.49 Hz mode (the reference rig at
    /// 500 rpm): over a 2 s window a whirl within 0.5 % of the spin reads within ±1 % of it,
    /// whatever the phase and a mode of up to 0.9 the synchronous amplitude.
    #[test]
    fn a_synchronous_whirl_beating_against_a_nearby_mode_reads_within_one_percent() {
        let spin = 500.0 / 60.0;
        let dt = 1e-4;
        for ratio in [0.995, 1.0, 1.005] {
            for mode_amplitude in [0.3, 0.6, 0.9] {
                for phase in [0.0, 1.0, 2.5, 4.0] {
                    let f = ratio * spin;
                    let orbit = tones(&[(4e-4, f, 0.0), (4e-4 * mode_amplitude, 11.49, phase)], dt, 20_000);
                    let w = Whirl::of(&orbit, dt, spin, 1e-8, 0.01);
                    let error = w.frequency_hz.value / f - 1.0;
                    assert!(error.abs() <= 0.01, "ratio {ratio}, mode {mode_amplitude}, phase {phase}: {error:+.4}");
                    assert_eq!(w.direction, WhirlDirection::Forward);
                    assert_eq!(w.resolution_hz, Some(1.0));
                }
            }
        }
    }

    /// The reason for the 2 s window: over 0.5 s (resolution 4 Hz) the same beating pulls the
    /// reading off by more than the ±2 % synchronous test allows.
    #[test]
    fn a_short_window_cannot_separate_the_beating_mode() {
        let spin = 500.0 / 60.0;
        let orbit = tones(&[(4e-4, spin, 0.0), (3.6e-4, 11.49, 0.0)], 1e-4, 5_000);
        let w = Whirl::of(&orbit, 1e-4, spin, 1e-8, 0.01);
        assert_eq!(w.resolution_hz, Some(4.0));
        assert!(!w.is_synchronous_forward(0.02), "ratio {:?}", w.ratio_to_spin);
    }

    /// The direction follows the ratio to the spin, not the frequency's sign: against a
    /// clockwise spin a counter-clockwise whirl is backward.
    #[test]
    fn direction_is_decided_by_the_ratio_to_the_spin() {
        let dt = 1e-4;
        let orbit = tones(&[(1e-3, 26.5, 0.0)], dt, 10_000);
        let against = Whirl::of(&orbit, dt, -500.0 / 60.0, 1e-8, 0.01);
        assert_eq!(against.direction, WhirlDirection::Backward);
        assert!(against.ratio_to_spin.unwrap() < -3.0);
        let with = Whirl::of(&orbit, dt, 500.0 / 60.0, 1e-8, 0.01);
        assert_eq!(with.direction, WhirlDirection::Forward);
        let standstill = Whirl::of(&orbit, dt, 0.0, 1e-8, 0.01);
        assert_eq!((standstill.direction, standstill.ratio_to_spin), (WhirlDirection::None, None));
        let quiet = Whirl::of(&tones(&[(1e-9, 26.5, 0.0)], dt, 10_000), dt, 8.0, 1e-8, 0.01);
        assert_eq!((quiet.direction, quiet.frequency_hz.value), (WhirlDirection::None, 0.0));
    }

    /// A whirl that changes frequency across the window is flagged as not steady.
    #[test]
    fn a_chirping_whirl_is_not_steady() {
        let dt = 1e-4;
        let n = 20_000;
        let orbit: Vec<Complex<f64>> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                // f(t) = 8 + 2t Hz: 9 Hz mean in the first half, 11 Hz in the second.
                Complex::from_polar(1e-4, TAU * (8.0 * t + t * t))
            })
            .collect();
        let w = Whirl::of(&orbit, dt, 8.0, 1e-8, 0.01);
        assert!(!w.frequency_hz.steady, "{:?}", w.frequency_hz);
        assert!(w.frequency_hz.second_half > w.frequency_hz.first_half + 1.5);
    }
}
