//! The paper's success criteria, in one place (docs/metrics.md "Judging a run"): at one operating
//! point a configuration succeeds when, against the stiff passive ring at the same point, the rub
//! is forward synchronous (rotor centre and contact direction alike), the contact permanent,
//! the peak contact force −85 % and the steady rotor deflection −75 %, with the ring inside its
//! travel.

use plant::metrics::RunMetrics;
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
}

/// The paper's claims (−85 % force, −75 % deflection) with the reference rig's tests of a
/// synchronous forward full annular rub.
pub const PAPER: Criteria =
    Criteria { force_reduction: 0.85, deflection_reduction: 0.75, synchronous_tolerance: 0.02, contact_fraction: 0.95 };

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
    /// Rotor centre and contact direction whirl forward, synchronous.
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
        let synchronous_forward = run.whirl.is_synchronous_forward(self.synchronous_tolerance);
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
