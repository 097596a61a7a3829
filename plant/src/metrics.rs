//! The measurements of DESIGN.md §6, computed from the per-period samples.

use num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

use crate::run::Sample;

/// Windows and thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricWindows {
    /// Unbalance onset t_on [s]: start of the window.
    pub t_on: f64,
    /// End of the run [s].
    pub t_end: f64,
    /// Length of the steady part [s].
    pub steady_window: f64,
    /// Contact threshold on F_k [N].
    pub contact_threshold: f64,
    /// RMS orbit amplitude below which there is no whirl [m].
    pub whirl_noise_floor: f64,
    /// Spin frequency over the steady part [Hz].
    pub spin_hz: f64,
}

/// Contact-force metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactMetrics {
    /// Peak F_k over [t_on, t_end] [N].
    pub peak_force_n: f64,
    /// RMS of F_k over [t_on, t_end] [N].
    pub rms_force_n: f64,
    /// Fraction of steady periods with F_k above the threshold [-].
    pub steady_contact_fraction: f64,
    /// Mean F_k over the steady part [N].
    pub steady_mean_force_n: f64,
    /// First period in contact after t_on: its time [s] (null if none).
    pub first_contact_s: Option<f64>,
    /// Peak F_k in the first 20 ms after first contact [N] (null if none).
    pub first_contact_peak_force_n: Option<f64>,
}

/// Deflection metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeflectionMetrics {
    /// Peak of the largest shaft deflection over the window [m].
    pub shaft_peak_m: f64,
    /// Maximum of the largest shaft deflection over the steady part [m].
    pub shaft_steady_max_m: f64,
    /// Peak |r_rotor| at the aux sensor over the window [m].
    pub aux_peak_m: f64,
    /// Maximum |r_rotor| at the aux sensor over the steady part [m].
    pub aux_steady_max_m: f64,
}

/// Whirl of the rotor centre at the aux disc over the steady part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WhirlMetrics {
    /// "forward", "backward" or "none".
    pub direction: String,
    /// Dominant frequency of x + i y, signed (+ with the spin) [Hz]; 0 for "none".
    pub frequency_hz: f64,
    /// frequency_hz / spin frequency (null at standstill).
    pub ratio_to_spin: Option<f64>,
    /// RMS orbit amplitude about the mean [m].
    pub rms_amplitude_m: f64,
}

/// The ring and its controller (zero for a passive ring).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RingMetrics {
    /// First period the controller was active [s] (null if never).
    pub activated_s: Option<f64>,
    /// First period in phase 2 (permanent contact) [s] (null if never).
    pub contact_phase_s: Option<f64>,
    /// Periods with an end-stop impulse [-].
    pub stop_hit_periods: usize,
    /// Peak end-stop force over a period [N].
    pub peak_stop_force_n: f64,
    /// Peak ring displacement |r_a| [m].
    pub ring_peak_m: f64,
}

/// All metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Contact forces.
    pub contact: ContactMetrics,
    /// Deflections.
    pub deflection: DeflectionMetrics,
    /// Whirl.
    pub whirl: WhirlMetrics,
    /// Ring and controller.
    pub ring: RingMetrics,
}

/// Computes the metrics; samples need not reach t_end (a run that failed).
pub fn compute(samples: &[Sample], w: &MetricWindows) -> RunMetrics {
    let window: Vec<&Sample> = samples.iter().filter(|s| s.frame.t >= w.t_on).collect();
    let steady_from = w.t_end - w.steady_window;
    let steady: Vec<&Sample> = window.iter().copied().filter(|s| s.frame.t >= steady_from).collect();
    let max = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0, f64::max);
    let aux = |s: &Sample| s.frame.rotor_x.hypot(s.frame.rotor_y);
    let count = window.len().max(1) as f64;
    let first = window.iter().position(|s| s.contact_force > w.contact_threshold);
    let first_contact_s = first.map(|i| window[i].frame.t);
    let first_contact_peak_force_n = first_contact_s.map(|t0| {
        max(&mut window.iter().filter(|s| s.frame.t < t0 + 0.02 && s.frame.t >= t0).map(|s| s.contact_force))
    });
    let contact = ContactMetrics {
        peak_force_n: max(&mut window.iter().map(|s| s.contact_force)),
        rms_force_n: (window.iter().map(|s| s.contact_force * s.contact_force).sum::<f64>() / count).sqrt(),
        steady_contact_fraction: if steady.is_empty() {
            0.0
        } else {
            steady.iter().filter(|s| s.contact_force > w.contact_threshold).count() as f64 / steady.len() as f64
        },
        steady_mean_force_n: steady.iter().map(|s| s.contact_force).sum::<f64>() / steady.len().max(1) as f64,
        first_contact_s,
        first_contact_peak_force_n,
    };
    let deflection = DeflectionMetrics {
        shaft_peak_m: max(&mut window.iter().map(|s| s.shaft_deflection)),
        shaft_steady_max_m: max(&mut steady.iter().map(|s| s.shaft_deflection)),
        aux_peak_m: max(&mut window.iter().map(|s| aux(s))),
        aux_steady_max_m: max(&mut steady.iter().map(|s| aux(s))),
    };
    let orbit: Vec<Complex<f64>> = steady.iter().map(|s| Complex::new(s.frame.rotor_x, s.frame.rotor_y)).collect();
    let dt = if steady.len() > 1 { steady[1].frame.t - steady[0].frame.t } else { 0.0 };
    let whirl = whirl(&orbit, dt, w);
    let first_phase = |code: u64| samples.iter().find(|s| s.command.phase >= code).map(|s| s.frame.t);
    let ring = RingMetrics {
        activated_s: first_phase(1),
        contact_phase_s: first_phase(2),
        stop_hit_periods: samples.iter().filter(|s| s.stop_force > 0.0).count(),
        peak_stop_force_n: max(&mut samples.iter().map(|s| s.stop_force)),
        ring_peak_m: max(&mut samples.iter().map(|s| s.frame.ring_x.hypot(s.frame.ring_y))),
    };
    RunMetrics { contact, deflection, whirl, ring }
}

/// The dominant signed frequency of a complex orbit sampled at `dt`.
fn whirl(orbit: &[Complex<f64>], dt: f64, w: &MetricWindows) -> WhirlMetrics {
    let none =
        |rms| WhirlMetrics { direction: "none".into(), frequency_hz: 0.0, ratio_to_spin: None, rms_amplitude_m: rms };
    if orbit.len() < 16 || dt <= 0.0 {
        return none(0.0);
    }
    let n = orbit.len();
    let mean = orbit.iter().sum::<Complex<f64>>() / n as f64;
    let centred: Vec<Complex<f64>> = orbit.iter().map(|z| z - mean).collect();
    let rms = (centred.iter().map(|z| z.norm_sqr()).sum::<f64>() / n as f64).sqrt();
    if rms < w.whirl_noise_floor {
        return none(rms);
    }
    let frequency_hz = dominant_frequency(&centred, dt);
    let direction = if frequency_hz > 0.0 { "forward" } else { "backward" };
    WhirlMetrics {
        direction: direction.into(),
        frequency_hz,
        ratio_to_spin: (w.spin_hz != 0.0).then(|| frequency_hz / w.spin_hz),
        rms_amplitude_m: rms,
    }
}

/// Peak of the Hann-windowed spectrum: coarse on an 8× zero-padded FFT, then refined by
/// golden-section search on the continuous DTFT magnitude (exact for a single tone).
pub fn dominant_frequency(signal: &[Complex<f64>], dt: f64) -> f64 {
    let n = signal.len();
    let windowed: Vec<Complex<f64>> = signal
        .iter()
        .enumerate()
        .map(|(k, z)| z * (0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1) as f64).cos()))
        .collect();
    let padded_len = (8 * n).next_power_of_two();
    let mut buffer = windowed.clone();
    buffer.resize(padded_len, Complex::new(0.0, 0.0));
    FftPlanner::new().plan_fft_forward(padded_len).process(&mut buffer);
    let peak = (0..padded_len).max_by(|&a, &b| buffer[a].norm_sqr().total_cmp(&buffer[b].norm_sqr())).unwrap_or(0);
    let df = 1.0 / (padded_len as f64 * dt);
    let signed_bin = if peak > padded_len / 2 { peak as f64 - padded_len as f64 } else { peak as f64 };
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

    #[test]
    fn finds_a_backward_tone_between_bins() {
        let dt = 1e-4;
        let f = -123.456;
        let signal: Vec<Complex<f64>> = (0..5000)
            .map(|k| {
                let t = k as f64 * dt;
                Complex::from_polar(1e-4, std::f64::consts::TAU * f * t)
                    + Complex::from_polar(1e-6, std::f64::consts::TAU * 8.3 * t)
            })
            .collect();
        let found = dominant_frequency(&signal, dt);
        assert!((found - f).abs() < 1e-3, "{found}");
    }
}
