//! What rubsim prints of a run: its one-line report, and the whirl in words or as a ratio to the
//! spin, the two forms every table takes.

use std::path::Path;

use plant::metrics::{RunMetrics, Steady, Whirl};
use plant::scenario::Scenario;

/// The whirl in a few words: direction, frequency and ratio to the spin; `none` below the noise
/// floor.
pub fn whirl(w: &Whirl) -> String {
    match w.ratio_to_spin {
        Some(r) => format!("{} {:+.3} Hz ({:+.4}× spin)", w.direction, w.frequency_hz.value, r),
        None => "none".into(),
    }
}

/// The whirl's ratio to the spin for a table cell, `*` after a transient one (its frequency or
/// the `spin` drifts over the steady window); `none` below the noise floor and near rest.
pub fn whirl_ratio(w: &Whirl, spin: &Steady) -> String {
    match w.ratio_to_spin {
        Some(r) => format!("{r:+.3}{}", if w.frequency_hz.steady && spin.steady { "" } else { "*" }),
        None => "none".into(),
    }
}

/// The one-line report of a finished run. A whirl whose frequency or spin drifts over the
/// steady window (a speed sweep) has no ratio worth a headline: the run's `whirl_track` has it
/// along the run.
pub fn run_line(s: &Scenario, m: &RunMetrics, out: &Path) {
    println!("{}", run_text(s, m, out));
}

/// The text of [`run_line`].
fn run_text(s: &Scenario, m: &RunMetrics, out: &Path) -> String {
    let (rotor, contact) = (&m.whirl.rotor, &m.whirl.contact);
    let whirls = if m.whirl.spin_hz.steady && rotor.frequency_hz.steady && contact.frequency_hz.steady {
        format!("whirl of r_r {}, of r_r − r_a {}", whirl(rotor), whirl(contact))
    } else {
        "whirl transient (along the run: whirl_track in summary.json)".to_string()
    };
    format!(
        "{} ({}): {whirls}; peak F_k {:.1} N ({:.1} N over {} ms), steady mean {:.1} N, steady shaft deflection \
         {:.3} mm{} -> {}",
        s.name,
        s.mode,
        m.contact.peak_force_n,
        m.contact.sustained_peak_force_n,
        s.metrics.sustained_window * 1e3,
        m.contact.steady_mean_force_n.value,
        m.deflection.shaft_steady_max_m.value * 1e3,
        if m.steadiness.steady {
            String::new()
        } else {
            format!(" (transient: {})", m.steadiness.transient.join(", "))
        },
        out.display()
    )
}

#[cfg(test)]
mod tests {
    use plant::closed_loop::Sample;
    use plant::metrics::{compute, MetricWindows};

    use super::*;

    /// A coast-down's last 2 s as the passive reference has them (issue 29): the spin falls
    /// from 3.32 Hz to rest at mid-window and stays there, while the rotor's free 11.49 Hz mode
    /// rings on. Its whirl frequency is steady, its spin is not: the line must not headline
    /// "+13.8× spin", the table cell carries its `*`, and the ratio is none at rest.
    #[test]
    fn a_coast_down_headlines_no_whirl_ratio() {
        let s = Scenario::default();
        let (dt, n) = (1e-4, 20_000u64);
        let samples: Vec<Sample> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                // φ(t) of a spin falling linearly from 3.32 Hz at t = 0 to 0 at t = 1 s: 0.83 Hz mean.
                let tau = t.min(1.0);
                let angle = std::f64::consts::TAU * 3.32 * (tau - 0.5 * tau * tau);
                let ring = std::f64::consts::TAU * 11.49 * t;
                let mut x = Sample::default();
                (x.frame.k, x.frame.t, x.frame.encoder_angle) = (k, t, angle);
                (x.frame.rotor_x, x.frame.rotor_y) = (1e-5 * ring.cos(), 1e-5 * ring.sin());
                x
            })
            .collect();
        let w = MetricWindows { t_on: 0.0, t_end: (n - 1) as f64 * dt, steady_window: 2.0, ..MetricWindows::of(&s) };
        let m = compute(&samples, &w);
        assert!(m.whirl.rotor.frequency_hz.steady, "{:?}", m.whirl.rotor);
        assert!((m.whirl.rotor.frequency_hz.value - 11.49).abs() < 0.01, "{:?}", m.whirl.rotor);
        assert!(!m.whirl.spin_hz.steady && (m.whirl.spin_hz.value - 0.83).abs() < 0.01, "{:?}", m.whirl.spin_hz);
        let line = run_text(&s, &m, Path::new("out"));
        assert!(line.contains("whirl transient") && !line.contains("× spin"), "{line}");
        assert!(m.steadiness.transient.contains(&"whirl.spin_hz".to_string()), "{:?}", m.steadiness);
        // The window's mean spin 0.83 Hz is below its 1 Hz resolution: no ratio at all.
        assert_eq!((m.whirl.rotor.ratio_to_spin, whirl_ratio(&m.whirl.rotor, &m.whirl.spin_hz)), (None, "none".into()));
        // At 1.5 Hz and up the ratio is there, and starred.
        let spinning: Vec<Sample> = samples
            .iter()
            .map(|x| Sample {
                frame: protocol::SensorFrame { encoder_angle: x.frame.encoder_angle + 3.0 * x.frame.t, ..x.frame },
                ..*x
            })
            .collect();
        let m = compute(&spinning, &w);
        assert!(whirl_ratio(&m.whirl.rotor, &m.whirl.spin_hz).ends_with('*'), "{:?}", m.whirl);
        assert!(!run_text(&s, &m, Path::new("out")).contains("× spin"));
    }
}
