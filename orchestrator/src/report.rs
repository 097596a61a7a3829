//! What rubsim prints of a run: its one-line report, and the whirl in words or as a ratio to the
//! spin, the two forms every table takes.

use std::path::Path;

use plant::metrics::{RunMetrics, Whirl};
use plant::scenario::Scenario;

/// The whirl in a few words: direction, frequency and ratio to the spin; `none` below the noise
/// floor.
pub fn whirl(w: &Whirl) -> String {
    match w.ratio_to_spin {
        Some(r) => format!("{} {:+.3} Hz ({:+.4}× spin)", w.direction, w.frequency_hz.value, r),
        None => "none".into(),
    }
}

/// The whirl's ratio to the spin for a table cell, `*` after a transient one; `none` below the
/// noise floor.
pub fn whirl_ratio(w: &Whirl) -> String {
    match w.ratio_to_spin {
        Some(r) => format!("{r:+.3}{}", if w.frequency_hz.steady { "" } else { "*" }),
        None => "none".into(),
    }
}

/// The one-line report of a finished run.
pub fn run_line(s: &Scenario, m: &RunMetrics, out: &Path) {
    println!(
        "{} ({}): whirl of r_r {}, of r_r − r_a {}; peak F_k {:.1} N, steady mean {:.1} N, steady shaft deflection \
         {:.3} mm{} -> {}",
        s.name,
        s.mode,
        whirl(&m.whirl.rotor),
        whirl(&m.whirl.contact),
        m.contact.peak_force_n,
        m.contact.steady_mean_force_n.value,
        m.deflection.shaft_steady_max_m.value * 1e3,
        if m.steadiness.steady {
            String::new()
        } else {
            format!(" (transient: {})", m.steadiness.transient.join(", "))
        },
        out.display()
    );
}
