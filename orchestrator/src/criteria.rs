//! The paper's success criteria, in one place (docs/metrics.md "Judging a run"): at one operating
//! point a configuration succeeds when, against the stiff passive ring at the same point, the rub
//! is forward synchronous (rotor centre and contact direction alike), the contact permanent,
//! the peak contact force −85 % and the steady rotor deflection −75 %, with the ring inside its
//! travel.

use plant::metrics::{RunMetrics, WhirlMetrics};
use serde::Serialize;

/// Thresholds of a success.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criteria {
    /// Least reduction of the peak contact force F_k against the baseline [-] (paper: 0.85).
    pub force_reduction: f64,
    /// Least reduction of the steady maximum of the largest shaft deflection [-] (paper: 0.75).
    pub deflection_reduction: f64,
    /// Largest |whirl/spin − 1| of a synchronous whirl [-] (the rig's test: 0.02).
    pub synchronous_tolerance: f64,
    /// Least fraction of the steady periods in contact [-] (the rig's test: 0.95).
    pub contact_fraction: f64,
    /// A rotor-centre orbit whose RMS is below this fraction of the contact direction's (δ0 in
    /// a full annular rub) is negligible, and its whirl is not judged [-] (0.1). A centre held
    /// within a tenth of the clearance cannot rub by itself; what its spectrum shows is the
    /// residual of another mode (a centred rotor read "forward 9.0× spin").
    pub negligible_orbit: f64,
}

/// The paper's claims (−85 % force, −75 % deflection) with the reference rig's tests of a
/// synchronous forward full annular rub.
pub const PAPER: Criteria = Criteria {
    force_reduction: 0.85,
    deflection_reduction: 0.75,
    synchronous_tolerance: 0.02,
    contact_fraction: 0.95,
    negligible_orbit: 0.1,
};

/// How a run compares with a baseline run at the same point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reductions {
    /// 1 − peak F_k / baseline peak F_k [-]: the paper's force reduction, on one period's peak.
    pub force: f64,
    /// 1 − sustained peak F_k / the baseline's (F_k averaged over `metrics.sustained_window`)
    /// [-]: reported beside the paper's, judged by no criterion.
    pub sustained_force: f64,
    /// 1 − steady max deflection / baseline's [-].
    pub deflection: f64,
    /// 1 − (peak F_k × steady deflection)/(the baseline's): both reductions in one figure, each
    /// counted by its ratio, so that neither can be traded away unseen [-].
    pub combined: f64,
}

impl Reductions {
    /// The reductions of `run` against `baseline`.
    pub fn of(baseline: &RunMetrics, run: &RunMetrics) -> Self {
        let force = run.contact.peak_force_n / baseline.contact.peak_force_n;
        let sustained = run.contact.sustained_peak_force_n / baseline.contact.sustained_peak_force_n;
        let deflection = run.deflection.shaft_steady_max_m.value / baseline.deflection.shaft_steady_max_m.value;
        Self {
            force: 1.0 - force,
            sustained_force: 1.0 - sustained,
            deflection: 1.0 - deflection,
            combined: 1.0 - force * deflection,
        }
    }
}

/// The verdict on one run against the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Verdict {
    /// Reductions against the baseline.
    pub reductions: Reductions,
    /// The contact direction whirls forward, synchronous, and so does the rotor centre unless
    /// its orbit is negligible ([`Criteria::negligible_orbit`]).
    pub synchronous_forward: bool,
    /// Steady contact fraction reaches the criterion.
    pub permanent_contact: bool,
    /// The ring stayed within ±travel on each axis.
    pub within_travel: bool,
    /// The force reduction reaches its threshold.
    pub force_met: bool,
    /// The deflection reduction reaches its threshold.
    pub deflection_met: bool,
    /// min(force − threshold, deflection − threshold): how far the weaker reduction clears its
    /// threshold [-] (negative: misses it).
    pub margin: f64,
    /// Every criterion met.
    pub success: bool,
}

impl Criteria {
    /// Judges `run` against `baseline`; `travel` is the ring's allowed travel per axis [m].
    pub fn judge(&self, baseline: &RunMetrics, run: &RunMetrics, travel: f64) -> Verdict {
        let reductions = Reductions::of(baseline, run);
        let synchronous_forward = self.whirls_forward_synchronous(&run.whirl);
        let permanent_contact = run.contact.steady_contact_fraction.value >= self.contact_fraction;
        let within_travel = run.ring.ring_peak_axis_m <= travel;
        let (force, deflection) =
            (reductions.force - self.force_reduction, reductions.deflection - self.deflection_reduction);
        Verdict {
            reductions,
            synchronous_forward,
            permanent_contact,
            within_travel,
            force_met: force >= 0.0,
            deflection_met: deflection >= 0.0,
            margin: force.min(deflection),
            success: synchronous_forward && permanent_contact && within_travel && force >= 0.0 && deflection >= 0.0,
        }
    }
}

impl Criteria {
    /// The contact direction whirls forward and synchronous, and the rotor centre too where its
    /// orbit is not negligible against the contact direction's.
    pub fn whirls_forward_synchronous(&self, w: &WhirlMetrics) -> bool {
        let negligible = w.rotor.rms_amplitude_m < self.negligible_orbit * w.contact.rms_amplitude_m;
        w.contact.is_synchronous_forward(self.synchronous_tolerance)
            && (negligible || w.rotor.is_synchronous_forward(self.synchronous_tolerance))
    }
}

impl Verdict {
    /// Orders verdicts best first: successes before misses, then by the combined reduction.
    pub fn rank(&self) -> (bool, f64) {
        (self.success, self.reductions.combined)
    }

    /// The first criterion missed, for tables ("ok" when none).
    pub fn summary(&self) -> &'static str {
        if self.success {
            "ok"
        } else if !self.within_travel {
            "travel"
        } else if !self.synchronous_forward {
            "whirl"
        } else if !self.permanent_contact {
            "contact"
        } else if !self.force_met {
            "force"
        } else {
            "deflection"
        }
    }
}

#[cfg(test)]
mod tests {
    use plant::closed_loop::Sample;
    use plant::metrics::{compute, MetricWindows};
    use plant::scenario::Scenario;

    use super::*;

    /// 2 s of a full annular rub at 500 rpm: the contact direction r_r − r_a turns synchronously
    /// at δ0 = 0.3 mm, the rotor centre orbits at `centre` [m] with a 75 Hz residual (9.0× spin).
    fn rub(centre: f64) -> WhirlMetrics {
        let spin = std::f64::consts::TAU * 500.0 / 60.0;
        let samples: Vec<Sample> = (0..20_000u64)
            .map(|k| {
                let t = k as f64 * 1e-4;
                let mut s = Sample::default();
                (s.frame.k, s.frame.t, s.frame.encoder_angle) = (k, t, spin * t);
                let residual = 9.0 * spin * t;
                (s.frame.rotor_x, s.frame.rotor_y) = (centre * residual.cos(), centre * residual.sin());
                (s.frame.ring_x, s.frame.ring_y) =
                    (s.frame.rotor_x - 3e-4 * (spin * t).cos(), s.frame.rotor_y - 3e-4 * (spin * t).sin());
                s
            })
            .collect();
        let w =
            MetricWindows { t_on: 0.0, t_end: 1.9999, steady_window: 2.0, ..MetricWindows::of(&Scenario::default()) };
        compute(&samples, &w).whirl
    }

    /// Issue 30: a rotor centre held within 3 µm reads "forward 9.0× spin" and failed the whirl
    /// criterion (e80a494 judged both orbits always); it is negligible against the contact
    /// direction's 0.3 mm and passes. At 60 µm (a fifth of δ0) the same whirl fails.
    #[test]
    fn a_centred_rotor_is_judged_by_its_contact_direction() {
        let held = rub(3e-6);
        assert!((held.rotor.ratio_to_spin.unwrap() - 9.0).abs() < 0.01, "{:?}", held.rotor);
        assert!(!held.is_synchronous_forward(PAPER.synchronous_tolerance));
        assert!(PAPER.whirls_forward_synchronous(&held));
        assert!(!PAPER.whirls_forward_synchronous(&rub(6e-5)));
    }
}
