//! The measurements of a run (docs/metrics.md), computed from the per-period samples: contact
//! force, deflections, the whirl of the rotor centre and of the contact direction, the ring, what
//! the actuators deliver, and the steadiness of every figure of the steady window.

mod steady;
mod track;
mod whirl;

use std::collections::VecDeque;

use num_complex::Complex;
use protocol::Phase;
use serde::{Deserialize, Serialize};

pub use steady::Steady;
pub use track::{TrackWhirl, TrackWindow};
pub use whirl::{dominant_frequency, Whirl, WhirlDirection};

use track::Track;

use crate::closed_loop::Sample;
use crate::scenario::Scenario;

/// Windows and thresholds of the metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricWindows {
    /// Unbalance onset t_on [s]: start of the window.
    pub t_on: f64,
    /// End of the run [s].
    pub t_end: f64,
    /// Length of the steady part at the end of the run [s].
    pub steady_window: f64,
    /// F_k above this makes the first contact [N].
    pub contact_threshold: f64,
    /// Plant steps per controller period N [-]: the resolution of the time in contact.
    pub steps_per_period: u64,
    /// Controller periods the sustained peak averages F_k over [-].
    pub sustained_periods: usize,
    /// Controller periods of a window of the whirl along the run [-].
    pub whirl_periods: usize,
    /// RMS orbit amplitude below which there is no whirl [m].
    pub whirl_noise_floor: f64,
    /// Largest relative drift between the steady window's halves of a steady figure [-].
    pub drift_limit: f64,
    /// The ring is on actuators (active mode); without, the actuator figures are zero.
    pub actuated: bool,
}

/// The controller periods that cover `window` [-]: its length over ΔtC, rounded up (a window
/// that is a whole multiple of ΔtC to 1e-9 takes that multiple).
fn periods_covering(window: f64, dt_controller: f64) -> usize {
    crate::timestepping::whole_steps(window, dt_controller).unwrap_or_else(|| (window / dt_controller).ceil() as u64)
        as usize
}

impl MetricWindows {
    /// The windows a scenario asks for.
    pub fn of(s: &Scenario) -> Self {
        Self {
            t_on: s.unbalance.t_on,
            t_end: s.timing.t_end,
            steady_window: s.metrics.steady_window,
            contact_threshold: s.metrics.contact_threshold,
            steps_per_period: s.steps_per_period(),
            sustained_periods: periods_covering(s.metrics.sustained_window, s.timing.dt_controller).max(1),
            whirl_periods: periods_covering(s.metrics.whirl_window, s.timing.dt_controller).max(16),
            whirl_noise_floor: s.metrics.whirl_noise_floor,
            drift_limit: s.metrics.drift_limit,
            actuated: s.mode == crate::scenario::Mode::Active,
        }
    }
}

/// Contact-force metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactMetrics {
    /// Peak F_k over [t_on, t_end] [N]: one period's impulse over ΔtC, the paper's peak.
    pub peak_force_n: f64,
    /// Peak of F_k averaged over `metrics.sustained_window` (1 ms) over [t_on, t_end] [N]: a
    /// force the contact bore for that long, not one period's impact.
    #[serde(default)]
    pub sustained_peak_force_n: f64,
    /// RMS of F_k over [t_on, t_end] [N].
    pub rms_force_n: f64,
    /// Fraction of the steady part's plant steps in which the contact carried load [-]: a graze
    /// of one step counts a step, not a period.
    pub steady_contact_fraction: Steady,
    /// Mean F_k over the steady part [N].
    pub steady_mean_force_n: Steady,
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
    pub shaft_steady_max_m: Steady,
    /// Peak |r_rotor| at the aux sensor over the window [m].
    pub aux_peak_m: f64,
    /// Maximum |r_rotor| at the aux sensor over the steady part [m].
    pub aux_steady_max_m: Steady,
}

/// Whirl over the steady part: of the rotor centre r_r at the aux disc, and of the contact
/// direction r_N = r_r − r_a (a ring rolling around the disc shows there, near −ΩR/δ0, while
/// the centre may whirl forward).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WhirlMetrics {
    /// Mean spin frequency over the steady part, from the encoder angle [Hz]; a speed sweep's
    /// drifts, and its whirl ratios are no steady figure.
    pub spin_hz: Steady,
    /// Whirl of the rotor centre r_r.
    pub rotor: Whirl,
    /// Whirl of the contact direction r_r − r_a.
    pub contact: Whirl,
}

impl WhirlMetrics {
    /// Both the rotor centre and the contact direction whirl forward, synchronous within
    /// `tolerance` (|whirl/spin − 1| ≤ tolerance).
    pub fn is_synchronous_forward(&self, tolerance: f64) -> bool {
        self.rotor.is_synchronous_forward(tolerance) && self.contact.is_synchronous_forward(tolerance)
    }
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
    /// Peak ring displacement along one axis, max(|x_a|, |y_a|) [m]: the travel an actuator or a
    /// soft mount must allow.
    pub ring_peak_axis_m: f64,
}

/// What the actuators deliver over the whole run, sampled once per controller period at t_k
/// (zero for a passive ring, which has no coils).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActuatorMetrics {
    /// Peak magnet force on the ring over the periods and both axes, max |F_x|, |F_y| [N].
    pub peak_force_n: f64,
    /// Peak coil control current over the periods and both axes, max |i_x|, |i_y| [A]; at most
    /// the bias current i0, to which the amplifier limits the command.
    pub peak_current_a: f64,
    /// RMS coil control current over the periods and both axes, √(Σ(i_x² + i_y²)/(2n)) [A]:
    /// the coils' thermal load.
    pub rms_current_a: f64,
    /// Peak stroke along one axis, max(|x_a|, |y_a|) [m]: `ring.ring_peak_axis_m`, as the travel
    /// the actuators must allow.
    pub peak_stroke_m: f64,
}

/// Where the steady part lies and which of its figures are transient.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Steadiness {
    /// Start of the steady part [s].
    pub from_s: f64,
    /// End of the steady part [s].
    pub to_s: f64,
    /// Largest |drift| of a steady figure [-].
    pub drift_limit: f64,
    /// Every steady figure is within the drift limit.
    pub steady: bool,
    /// The figures beyond it, by their keys in the summary.
    pub transient: Vec<String>,
}

/// All metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Contact forces.
    pub contact: ContactMetrics,
    /// Deflections.
    pub deflection: DeflectionMetrics,
    /// Whirl of the rotor centre and of the contact direction.
    pub whirl: WhirlMetrics,
    /// Ring and controller.
    pub ring: RingMetrics,
    /// What the actuators deliver.
    pub actuator: ActuatorMetrics,
    /// Steadiness of the steady part's figures.
    pub steadiness: Steadiness,
}

fn max(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, f64::max)
}

fn mean(values: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = values.len().max(1) as f64;
    values.sum::<f64>() / n
}

/// Mean spin frequency over the samples, from the first and last encoder angle [Hz].
fn spin_hz(samples: &[Sample]) -> f64 {
    match (samples.first(), samples.last()) {
        (Some(a), Some(b)) if b.frame.t > a.frame.t => {
            (b.frame.encoder_angle - a.frame.encoder_angle) / (std::f64::consts::TAU * (b.frame.t - a.frame.t))
        }
        _ => 0.0,
    }
}

/// The metrics of a run as its samples arrive, in memory bounded by the steady part: running
/// peaks and sums over the window, and the samples of the steady part kept for its figures.
#[derive(Debug, Clone)]
pub struct Accumulator {
    w: MetricWindows,
    /// Samples in the window [t_on, t_end].
    window_count: usize,
    peak_force: f64,
    sum_force_squared: f64,
    /// F_k of the last `sustained_periods` periods of the window, oldest first.
    recent: VecDeque<f64>,
    sustained_peak: f64,
    /// The whirl along the run.
    track: Track,
    shaft_peak: f64,
    aux_peak: f64,
    /// First period in contact, and the peak F_k of the 20 ms from it.
    first_contact: Option<(f64, f64)>,
    /// Samples of the steady part, in order.
    steady: Vec<Sample>,
    /// First periods in phase 1 and phase 2.
    activated: Option<f64>,
    contact_phase: Option<f64>,
    stop_hits: usize,
    peak_stop_force: f64,
    ring_peak: f64,
    ring_peak_axis: f64,
    /// Samples of the whole run.
    count: usize,
    peak_actuator_force: f64,
    peak_current: f64,
    /// Σ (i_x² + i_y²) over the whole run, in period order.
    sum_current_squared: f64,
}

impl Accumulator {
    /// Nothing seen yet.
    pub fn new(w: MetricWindows) -> Self {
        Self {
            w,
            window_count: 0,
            peak_force: 0.0,
            sum_force_squared: 0.0,
            recent: VecDeque::with_capacity(w.sustained_periods),
            sustained_peak: 0.0,
            track: Track::new(w.whirl_periods, w.whirl_noise_floor),
            shaft_peak: 0.0,
            aux_peak: 0.0,
            first_contact: None,
            steady: Vec::new(),
            activated: None,
            contact_phase: None,
            stop_hits: 0,
            peak_stop_force: 0.0,
            ring_peak: 0.0,
            ring_peak_axis: 0.0,
            count: 0,
            peak_actuator_force: 0.0,
            peak_current: 0.0,
            sum_current_squared: 0.0,
        }
    }

    /// Takes the sample of the next period.
    pub fn push(&mut self, s: &Sample) {
        let t = s.frame.t;
        if self.activated.is_none() && s.command.phase >= Phase::Approach.code() {
            self.activated = Some(t);
        }
        if self.contact_phase.is_none() && s.command.phase >= Phase::Contact.code() {
            self.contact_phase = Some(t);
        }
        if s.stop_force > 0.0 {
            self.stop_hits += 1;
        }
        self.peak_stop_force = self.peak_stop_force.max(s.stop_force);
        self.ring_peak = self.ring_peak.max(s.frame.ring_x.hypot(s.frame.ring_y));
        self.ring_peak_axis = self.ring_peak_axis.max(s.frame.ring_x.abs().max(s.frame.ring_y.abs()));
        let ([fx, fy], [ix, iy]) = (s.actuator_force, s.coil_current);
        self.count += 1;
        self.peak_actuator_force = self.peak_actuator_force.max(fx.abs().max(fy.abs()));
        self.peak_current = self.peak_current.max(ix.abs().max(iy.abs()));
        self.sum_current_squared += ix * ix + iy * iy;
        if t < self.w.t_on {
            return;
        }
        self.window_count += 1;
        let f = s.contact_force;
        self.peak_force = self.peak_force.max(f);
        self.sum_force_squared += f * f;
        if self.recent.len() == self.w.sustained_periods {
            self.recent.pop_front();
        }
        self.recent.push_back(f);
        if self.recent.len() == self.w.sustained_periods {
            // Summed oldest first every period: no running sum to drift.
            let mean = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
            self.sustained_peak = self.sustained_peak.max(mean);
        }
        self.track.push(s);
        self.shaft_peak = self.shaft_peak.max(s.shaft_deflection);
        self.aux_peak = self.aux_peak.max(s.frame.rotor_x.hypot(s.frame.rotor_y));
        match &mut self.first_contact {
            None if f > self.w.contact_threshold => self.first_contact = Some((t, f)),
            Some((t0, peak)) if t < *t0 + 0.02 => *peak = peak.max(f),
            _ => {}
        }
        if t >= self.w.t_end - self.w.steady_window {
            self.steady.push(*s);
        }
    }

    /// The metrics of everything pushed; the run need not have reached t_end (a failed run).
    pub fn finish(self) -> RunMetrics {
        self.finish_with_track().0
    }

    /// [`Self::finish`] and the whirl along the run.
    pub fn finish_with_track(self) -> (RunMetrics, Vec<TrackWindow>) {
        let w = &self.w;
        let steady = &self.steady;
        let steady_from = w.t_end - w.steady_window;
        let aux = |s: &Sample| s.frame.rotor_x.hypot(s.frame.rotor_y);
        let limit = w.drift_limit;
        let contact = ContactMetrics {
            peak_force_n: self.peak_force,
            sustained_peak_force_n: self.sustained_peak,
            rms_force_n: (self.sum_force_squared / self.window_count.max(1) as f64).sqrt(),
            steady_contact_fraction: Steady::of(steady, limit, |part| {
                let steps = part.iter().map(|s| s.contact_steps as u64).sum::<u64>();
                steps as f64 / (part.len().max(1) as u64 * w.steps_per_period.max(1)) as f64
            }),
            steady_mean_force_n: Steady::of(steady, limit, |part| mean(part.iter().map(|s| s.contact_force))),
            first_contact_s: self.first_contact.map(|c| c.0),
            first_contact_peak_force_n: self.first_contact.map(|c| c.1),
        };
        let deflection = DeflectionMetrics {
            shaft_peak_m: self.shaft_peak,
            shaft_steady_max_m: Steady::of(steady, limit, |part| max(part.iter().map(|s| s.shaft_deflection))),
            aux_peak_m: self.aux_peak,
            aux_steady_max_m: Steady::of(steady, limit, |part| max(part.iter().map(aux))),
        };
        let dt = if steady.len() > 1 { steady[1].frame.t - steady[0].frame.t } else { 0.0 };
        let spin = Steady::of(steady, limit, spin_hz);
        let floor = w.whirl_noise_floor;
        let rotor: Vec<Complex<f64>> = steady.iter().map(|s| Complex::new(s.frame.rotor_x, s.frame.rotor_y)).collect();
        let relative: Vec<Complex<f64>> = steady
            .iter()
            .map(|s| {
                let (x, y) = s.frame.relative_position();
                Complex::new(x, y)
            })
            .collect();
        let whirl = WhirlMetrics {
            spin_hz: spin,
            rotor: Whirl::of(&rotor, dt, spin.value, floor, limit),
            contact: Whirl::of(&relative, dt, spin.value, floor, limit),
        };
        let ring = RingMetrics {
            activated_s: self.activated,
            contact_phase_s: self.contact_phase,
            stop_hit_periods: self.stop_hits,
            peak_stop_force_n: self.peak_stop_force,
            ring_peak_m: self.ring_peak,
            ring_peak_axis_m: self.ring_peak_axis,
        };
        let actuator = if w.actuated {
            ActuatorMetrics {
                peak_force_n: self.peak_actuator_force,
                peak_current_a: self.peak_current,
                rms_current_a: (self.sum_current_squared / (2 * self.count.max(1)) as f64).sqrt(),
                peak_stroke_m: self.ring_peak_axis,
            }
        } else {
            ActuatorMetrics { peak_force_n: 0.0, peak_current_a: 0.0, rms_current_a: 0.0, peak_stroke_m: 0.0 }
        };
        let figures = [
            ("contact.steady_contact_fraction", contact.steady_contact_fraction),
            ("contact.steady_mean_force_n", contact.steady_mean_force_n),
            ("deflection.shaft_steady_max_m", deflection.shaft_steady_max_m),
            ("deflection.aux_steady_max_m", deflection.aux_steady_max_m),
            ("whirl.spin_hz", whirl.spin_hz),
            ("whirl.rotor.frequency_hz", whirl.rotor.frequency_hz),
            ("whirl.contact.frequency_hz", whirl.contact.frequency_hz),
        ];
        let transient: Vec<String> = figures.iter().filter(|(_, f)| !f.steady).map(|(k, _)| k.to_string()).collect();
        let steadiness = Steadiness {
            from_s: steady_from.max(w.t_on),
            to_s: w.t_end,
            drift_limit: limit,
            steady: transient.is_empty(),
            transient,
        };
        (RunMetrics { contact, deflection, whirl, ring, actuator, steadiness }, self.track.finish())
    }
}

/// Computes the metrics of all samples at once; they need not reach t_end (a run that failed).
pub fn compute(samples: &[Sample], w: &MetricWindows) -> RunMetrics {
    let mut a = Accumulator::new(*w);
    for s in samples {
        a.push(s);
    }
    a.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Memory independent of t_end: a million periods keep only the steady part's samples, and
    /// the streamed metrics equal those of the whole record at once.
    #[test]
    fn the_accumulator_keeps_only_the_steady_part() {
        let w = MetricWindows {
            t_on: 0.0,
            t_end: 100.0,
            steady_window: 0.01,
            contact_threshold: 1e-3,
            steps_per_period: 10,
            sustained_periods: 10,
            whirl_periods: 5000,
            whirl_noise_floor: 1e-8,
            drift_limit: 0.01,
            actuated: false,
        };
        let sample = |k: u64| {
            let t = k as f64 * 1e-4;
            let mut s = Sample::default();
            s.frame.k = k;
            s.frame.t = t;
            s.frame.rotor_x = 1e-4 * (52.36 * t).cos();
            s.frame.rotor_y = 1e-4 * (52.36 * t).sin();
            s.frame.encoder_angle = 52.36 * t;
            s.contact_force = (k % 7) as f64;
            s
        };
        let mut a = Accumulator::new(w);
        for k in 0..1_000_000 {
            a.push(&sample(k));
        }
        assert_eq!(a.steady.len(), 100);
        let streamed = a.finish();
        let samples: Vec<Sample> = (999_000..1_000_000).map(sample).collect();
        // The peaks over the window do not depend on the early samples here (k % 7 repeats).
        let tail = compute(&samples, &MetricWindows { t_on: samples[0].frame.t, ..w });
        assert_eq!(streamed.deflection, tail.deflection);
        assert_eq!(streamed.contact.steady_mean_force_n, tail.contact.steady_mean_force_n);
        assert_eq!(streamed.contact.peak_force_n, 6.0);
    }

    /// The four actuator figures against hand-computed values: over one full cycle of 16 periods
    /// i_x = 0.3 sin θ_k, i_y = 0.4 cos θ_k (θ_k = 2πk/16), so Σ sin² = Σ cos² = 8 and
    /// RMS = √((0.09·8 + 0.16·8)/32) = 0.25 A, peak 0.4 A (|cos| = 1 at k = 0 and 8); the peak
    /// force −250 N on y and the peak stroke −0.7 mm on x lie before t_on (whole-run figures).
    /// Zero for a passive ring whatever the samples say.
    #[test]
    fn the_actuator_figures_match_hand_computed_values() {
        let w = MetricWindows {
            t_on: 0.001,
            t_end: 0.0016,
            steady_window: 0.0004,
            contact_threshold: 1e-3,
            steps_per_period: 10,
            sustained_periods: 10,
            whirl_periods: 5000,
            whirl_noise_floor: 1e-8,
            drift_limit: 0.01,
            actuated: true,
        };
        let samples: Vec<Sample> = (0..16u64)
            .map(|k| {
                let theta = std::f64::consts::TAU * k as f64 / 16.0;
                let mut s = Sample::default();
                s.frame.k = k;
                s.frame.t = k as f64 * 1e-4;
                s.coil_current = [0.3 * theta.sin(), 0.4 * theta.cos()];
                s.actuator_force = [100.0 * theta.sin(), -100.0 * theta.cos()];
                s.frame.ring_x = 2e-4 * theta.cos();
                s.frame.ring_y = 3e-4 * theta.sin();
                if k == 3 {
                    s.actuator_force[1] = -250.0;
                    s.frame.ring_x = -7e-4;
                }
                s
            })
            .collect();
        let m = compute(&samples, &w).actuator;
        assert_eq!(m.peak_force_n, 250.0);
        assert_eq!(m.peak_current_a, 0.4);
        assert!((m.rms_current_a - 0.25).abs() < 1e-15, "rms {}", m.rms_current_a);
        assert_eq!(m.peak_stroke_m, 7e-4);
        assert_eq!(m.peak_stroke_m, compute(&samples, &w).ring.ring_peak_axis_m);
        let passive = compute(&samples, &MetricWindows { actuated: false, ..w }).actuator;
        assert_eq!(
            passive,
            ActuatorMetrics { peak_force_n: 0.0, peak_current_a: 0.0, rms_current_a: 0.0, peak_stroke_m: 0.0 }
        );
    }
}
