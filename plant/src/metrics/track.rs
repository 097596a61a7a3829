//! The whirl along the run: the dominant frequency of the rotor centre and of the contact
//! direction in consecutive windows from the onset, each against the mean spin of its window
//! (docs/metrics.md "Whirl along the run"). A speed sweep is judged by this track, not by one
//! window's ratio at its end.

use num_complex::Complex;
use serde::{Deserialize, Serialize};

use super::whirl::interpolated_tone_hz;
use crate::closed_loop::Sample;

/// One orbit's whirl in a window of the track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackWhirl {
    /// Dominant frequency of x + i y, signed (+ with the spin) [Hz]; none below the noise floor.
    pub frequency_hz: Option<f64>,
    /// Its ratio to the window's mean spin; none below the noise floor or near rest (|spin| below
    /// the window's resolution, where no ratio means anything).
    pub ratio_to_spin: Option<f64>,
}

/// One window of the track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackWindow {
    /// Time of its first period [s].
    pub from_s: f64,
    /// Time of its last period [s].
    pub to_s: f64,
    /// Mean spin frequency over it, from the encoder angle [Hz].
    pub spin_hz: f64,
    /// Hann main-lobe half-width 2/T of the window: closer tones merge [Hz].
    pub resolution_hz: f64,
    /// The rotor centre r_r.
    pub rotor: TrackWhirl,
    /// The contact direction r_r − r_a.
    pub contact: TrackWhirl,
}

/// The track as the samples come: the current window's orbits, the windows finished.
#[derive(Debug, Clone)]
pub(super) struct Track {
    /// Periods of a window [-].
    periods: usize,
    noise_floor: f64,
    rotor: Vec<Complex<f64>>,
    contact: Vec<Complex<f64>>,
    /// First and last sample of the current window: (t [s], encoder angle [rad]).
    first: Option<(f64, f64)>,
    last: (f64, f64),
    windows: Vec<TrackWindow>,
}

impl Track {
    /// An empty track of windows of `periods` periods.
    pub(super) fn new(periods: usize, noise_floor: f64) -> Self {
        Self {
            periods,
            noise_floor,
            rotor: Vec::with_capacity(periods),
            contact: Vec::with_capacity(periods),
            first: None,
            last: (0.0, 0.0),
            windows: Vec::new(),
        }
    }

    /// Takes the next sample of the window [t_on, t_end].
    pub(super) fn push(&mut self, s: &Sample) {
        let (x, y) = s.frame.relative_position();
        self.rotor.push(Complex::new(s.frame.rotor_x, s.frame.rotor_y));
        self.contact.push(Complex::new(x, y));
        let point = (s.frame.t, s.frame.encoder_angle);
        self.first.get_or_insert(point);
        self.last = point;
        if self.rotor.len() == self.periods {
            self.close();
        }
    }

    /// The finished windows; a last window cut short by the run's end is left out.
    pub(super) fn finish(self) -> Vec<TrackWindow> {
        self.windows
    }

    fn close(&mut self) {
        let Some((t0, phi0)) = self.first.take() else { return };
        let (t1, phi1) = self.last;
        let dt = (t1 - t0) / (self.rotor.len() - 1).max(1) as f64;
        let spin_hz = if t1 > t0 { (phi1 - phi0) / (std::f64::consts::TAU * (t1 - t0)) } else { 0.0 };
        let resolution_hz = 2.0 / (self.rotor.len() as f64 * dt);
        let whirl = |orbit: &[Complex<f64>]| {
            let frequency_hz = interpolated_tone_hz(orbit, dt, self.noise_floor);
            let ratio_to_spin = frequency_hz.filter(|_| spin_hz.abs() >= resolution_hz).map(|f| f / spin_hz);
            TrackWhirl { frequency_hz, ratio_to_spin }
        };
        self.windows.push(TrackWindow {
            from_s: t0,
            to_s: t1,
            spin_hz,
            resolution_hz,
            rotor: whirl(&self.rotor),
            contact: whirl(&self.contact),
        });
        self.rotor.clear();
        self.contact.clear();
    }
}
