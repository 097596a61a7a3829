//! The discrepancy between a simulated and the measured run (docs/calibration.md "The
//! discrepancy"): residuals each divided by its noise, so that their sum of squares is a χ².
//! Two blocks: the positions sample by sample over the time windows, where the two runs stay
//! phase-coherent; and over the steady window, where they need not, the forward and backward
//! synchronous whirl components of the orbits and the mean and RMS contact force.

use super::measured::{Channel, Resampled};
use super::model::Simulated;

/// The smallest noise a channel is given [m]: a noise-free (synthetic) channel would otherwise
/// weigh infinitely.
pub const NOISE_FLOOR_M: f64 = 1e-9;
/// The smallest spread given to the measured contact force's statistics [N].
pub const FORCE_FLOOR_N: f64 = 1e-3;

/// The discrepancy of a measured run, its windows on the grid and its noise.
#[derive(Debug, Clone)]
pub struct Discrepancy {
    /// The measured run on the grid.
    pub measured: Resampled,
    /// ΔtC [s].
    pub dt_controller: f64,
    /// Time windows as grid ranges [first, last) of k.
    pub windows: Vec<(u64, u64)>,
    /// The steady window as a grid range, if any.
    pub steady: Option<(u64, u64)>,
    /// The noise σ of each measured position channel [m].
    pub noise: Vec<(Channel, f64)>,
}

/// The noise of a sampled signal, estimated from its second differences: for white noise σ
/// their spread is √6 σ, and the median absolute deviation (× 1.4826) ignores the few large
/// ones of impacts. A smooth orbit's own second difference (A Ω² ΔtC², 10 nm at 0.3 mm and
/// 500 rpm) is far below the sensors' noise.
pub fn estimate_noise(x: &[f64]) -> f64 {
    let mut d: Vec<f64> = x.windows(3).map(|w| (w[2] - 2.0 * w[1] + w[0]).abs()).collect();
    if d.is_empty() {
        return NOISE_FLOOR_M;
    }
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    (1.4826 * median / 6f64.sqrt()).max(NOISE_FLOOR_M)
}

/// The simulated channel at time t − delay, linearly between its samples (before t = 0: the
/// first sample, the rig at rest).
pub(super) fn delayed(sim: &Simulated, column: usize, k: u64, dt: f64, delay: f64) -> f64 {
    let tau = (k as f64 * dt - delay) / dt;
    if tau <= 0.0 {
        return sim.samples[0][column];
    }
    let i = tau.floor() as usize;
    let f = tau - i as f64;
    let last = sim.samples.len() - 1;
    if i >= last {
        return sim.samples[last][column];
    }
    sim.samples[i][column] + f * (sim.samples[i + 1][column] - sim.samples[i][column])
}

/// The simulated sample's column of a channel.
pub(super) fn column(channel: Channel) -> usize {
    match channel {
        Channel::RotorX => 0,
        Channel::RotorY => 1,
        Channel::RingX => 2,
        Channel::RingY => 3,
        Channel::Encoder => 4,
        Channel::ContactForce => 5,
    }
}

impl Discrepancy {
    /// Periods a simulation must run to cover every window (their ends are exclusive).
    pub fn periods_needed(&self) -> u64 {
        self.windows.iter().chain(&self.steady).map(|w| w.1).max().unwrap_or(0)
    }

    /// Number of residuals.
    pub fn len(&self) -> usize {
        let samples: u64 = self.windows.iter().map(|(a, b)| b - a).sum();
        let steady = self.steady.map_or(0, |_| {
            let orbits = self.noise.len() / 2;
            4 * orbits + if self.measured.channel(Channel::ContactForce).is_some() { 2 } else { 0 }
        });
        samples as usize * self.noise.len() + steady
    }

    /// Whether it has no residual.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every residual of `sim` with the sensor `delay` [s], in a fixed order: windows, samples,
    /// channels; then the steady block.
    pub fn residuals(&self, sim: &Simulated, delay: f64) -> Vec<f64> {
        let dt = self.dt_controller;
        let mut r = Vec::with_capacity(self.len());
        let first = self.measured.first;
        for &(a, b) in &self.windows {
            for k in a..b {
                for &(channel, sigma) in &self.noise {
                    let measured = self.measured.channel(channel).expect("noise only of measured channels");
                    let simulated = delayed(sim, column(channel), k, dt, delay);
                    r.push((simulated - measured[(k - first) as usize]) / sigma);
                }
            }
        }
        if let Some((a, b)) = self.steady {
            let n = (b - a) as f64;
            let angle = |k: u64| match self.measured.channel(Channel::Encoder) {
                Some(phi) => phi[(k - first) as usize],
                None => delayed(sim, column(Channel::Encoder), k, dt, 0.0),
            };
            for pair in self.noise.chunks(2) {
                let [(cx, sigma_x), (cy, sigma_y)] = [pair[0], pair[1]];
                let sigma = ((sigma_x * sigma_x + sigma_y * sigma_y) / 2.0).sqrt();
                let (mx, my) = (self.measured.channel(cx).unwrap(), self.measured.channel(cy).unwrap());
                // z = x + i y against e^{∓iφ}: the forward and backward synchronous components.
                let mut c = [0.0f64; 8];
                for k in a..b {
                    let (s, co) = angle(k).sin_cos();
                    let m = (mx[(k - first) as usize], my[(k - first) as usize]);
                    let z = (delayed(sim, column(cx), k, dt, delay), delayed(sim, column(cy), k, dt, delay));
                    for (j, (x, y)) in [z, m].into_iter().enumerate() {
                        c[4 * j] += x * co + y * s;
                        c[4 * j + 1] += y * co - x * s;
                        c[4 * j + 2] += x * co - y * s;
                        c[4 * j + 3] += y * co + x * s;
                    }
                }
                let scale = sigma / n.sqrt();
                r.extend((0..4).map(|i| (c[i] - c[4 + i]) / n / scale));
            }
            if let Some(force) = self.measured.channel(Channel::ContactForce) {
                let window = &force[(a - first) as usize..(b - first) as usize];
                let mean = window.iter().sum::<f64>() / n;
                let rms = (window.iter().map(|f| f * f).sum::<f64>() / n).sqrt();
                let spread = (window.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n).sqrt().max(FORCE_FLOOR_N);
                let sim: Vec<f64> = (a..b).map(|k| delayed(sim, column(Channel::ContactForce), k, dt, delay)).collect();
                let sim_mean = sim.iter().sum::<f64>() / n;
                let sim_rms = (sim.iter().map(|f| f * f).sum::<f64>() / n).sqrt();
                let scale = spread / n.sqrt();
                r.push((sim_mean - mean) / scale);
                r.push((sim_rms - rms) / scale);
            }
        }
        r
    }
}

/// χ² of residuals, summed in order.
pub fn chi2(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::SplitMix64;

    /// The estimate finds white noise of known σ under a smooth orbit, and ignores a few
    /// impacts.
    #[test]
    fn the_noise_estimate_recovers_a_known_sigma() {
        let mut rng = SplitMix64(7);
        let sigma = 2e-6;
        let mut x: Vec<f64> =
            (0..20_000).map(|k| 3e-4 * (52.36 * k as f64 * 1e-4).sin() + sigma * rng.normal()).collect();
        for k in (0..20_000).step_by(997) {
            x[k] += 5e-5;
        }
        let estimate = estimate_noise(&x);
        assert!((estimate / sigma - 1.0).abs() < 0.03, "{estimate} against {sigma}");
    }

    /// A delayed linear signal is the signal shifted: x(t − d) = x(t) − v d.
    #[test]
    fn the_delay_shifts_the_simulation_by_interpolation() {
        let sim = Simulated { samples: (0..100).map(|k| [k as f64 * 1e-4, 0.0, 0.0, 0.0, 0.0, 0.0]).collect() };
        let x = delayed(&sim, 0, 50, 1e-4, 0.37e-4);
        assert!((x - (50.0 - 0.37) * 1e-4).abs() < 1e-15, "{x}");
        assert_eq!(delayed(&sim, 0, 0, 1e-4, 1e-4), 0.0);
    }
}
