//! Physical validation of a typed scenario: each rule names the key, the value and the rule.

use super::{DampingKind, Scenario, ScenarioError};
use crate::timestepping::whole_steps;

fn invalid(key: impl Into<String>, value: impl std::fmt::Display, rule: &str) -> ScenarioError {
    ScenarioError::Invalid { key: key.into(), value: value.to_string(), rule: rule.into() }
}

fn positive(key: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, value, "must be a finite number > 0"))
    }
}

fn non_negative(key: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(key, value, "must be a finite number ≥ 0"))
    }
}

/// Highest drive speed a scenario may ask for [rpm]: ten times the rotor's first critical
/// speeds and far beyond any rig of this kind (the paper's runs up to 3500 rpm).
const MAX_SPEED_RPM: f64 = 1e5;

/// Largest Coulomb coefficient of the rotor–ring contact [-]; dry steel on steel is 0.2–0.8.
const MAX_MU: f64 = 10.0;

/// Most controller periods of one run (1e6 s at ΔtC = 1e-4 s).
const MAX_PERIODS: f64 = 1e10;

/// Whether `x` is a whole multiple N ≥ 1 of `unit` ([`whole_steps`]).
fn is_multiple(x: f64, unit: f64) -> bool {
    whole_steps(x, unit).is_some()
}

impl Scenario {
    /// Checks every physical rule, section by section in the file's order; the first violation
    /// is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if let Some(c) = self.name.chars().find(|c| c.is_control()) {
            return Err(invalid(
                "name",
                format!("{:?}", self.name),
                &format!("must not hold control characters ({c:?})"),
            ));
        }
        self.validate_rotor()?;
        self.validate_spin()?;
        self.validate_unbalance()?;
        self.validate_ring()?;
        self.validate_actuator()?;
        self.validate_timing()?;
        self.validate_solver()?;
        self.validate_metrics()
    }

    /// The shaft, its damping, the discs and the bearings, each on a node of the shaft.
    fn validate_rotor(&self) -> Result<(), ScenarioError> {
        let s = &self.shaft;
        positive("shaft.youngs_modulus", s.youngs_modulus)?;
        positive("shaft.density", s.density)?;
        positive("shaft.diameter", s.diameter)?;
        positive("shaft.length", s.length)?;
        if s.elements == 0 || s.elements > 400 {
            return Err(invalid("shaft.elements", s.elements, "must be between 1 and 400"));
        }
        let element = s.length / s.elements as f64;
        let on_node = |key: &str, z: f64| {
            if !(z.is_finite() && (0.0..=s.length * (1.0 + 1e-12)).contains(&z)) {
                return Err(invalid(key, z, &format!("must lie on the shaft, 0 ≤ z ≤ {}", s.length)));
            }
            if (z / element - (z / element).round()).abs() > 1e-6 {
                return Err(invalid(
                    key,
                    z,
                    &format!("must be a node of the shaft (a multiple of L/elements = {element} m)"),
                ));
            }
            Ok(())
        };
        let d = &self.damping;
        match d.kind {
            DampingKind::Modal => {
                if !(d.ratio.is_finite() && (0.0..1.0).contains(&d.ratio)) {
                    return Err(invalid("damping.ratio", d.ratio, "must satisfy 0 ≤ ζ < 1"));
                }
            }
            DampingKind::Rayleigh => {
                non_negative("damping.alpha", d.alpha)?;
                non_negative("damping.beta", d.beta)?;
            }
        }
        for (i, disc) in self.discs.iter().enumerate() {
            let key = |f: &str| format!("discs.{i}.{f}");
            if disc.name.is_empty() {
                return Err(invalid(key("name"), "\"\"", "must not be empty"));
            }
            if self.discs[..i].iter().any(|o| o.name == disc.name) {
                return Err(invalid(key("name"), format!("\"{}\"", disc.name), "disc names must be unique"));
            }
            on_node(&key("z"), disc.z)?;
            positive(&key("outer_diameter"), disc.outer_diameter)?;
            if disc.outer_diameter <= s.diameter {
                return Err(invalid(key("outer_diameter"), disc.outer_diameter, "must exceed the shaft diameter"));
            }
            positive(&key("width"), disc.width)?;
            if let Some(rho) = disc.density {
                positive(&key("density"), rho)?;
            }
        }
        for (i, b) in self.bearings.iter().enumerate() {
            on_node(&format!("bearings.{i}.z"), b.z)?;
            positive(&format!("bearings.{i}.stiffness"), b.stiffness)?;
            non_negative(&format!("bearings.{i}.damping"), b.damping)?;
        }
        let node = |z: f64| (z / element).round() as i64;
        let distinct = {
            let mut nodes: Vec<i64> = self.bearings.iter().map(|b| node(b.z)).collect();
            nodes.sort_unstable();
            nodes.dedup();
            nodes.len()
        };
        if distinct < 2 {
            return Err(invalid(
                "bearings",
                self.bearings.len(),
                "the rotor needs bearings at two different nodes at least",
            ));
        }
        Ok(())
    }

    /// The drive speed and its profile: finite, within the speed limit, times increasing.
    fn validate_spin(&self) -> Result<(), ScenarioError> {
        if !(self.spin.speed_rpm.is_finite() && self.spin.speed_rpm.abs() <= MAX_SPEED_RPM) {
            return Err(invalid(
                "spin.speed_rpm",
                self.spin.speed_rpm,
                &format!("must satisfy |speed| ≤ {MAX_SPEED_RPM} rpm"),
            ));
        }
        for (i, p) in self.spin.profile.iter().enumerate() {
            if !(p[0].is_finite() && p[0] >= 0.0 && p[1].is_finite() && p[1].abs() <= MAX_SPEED_RPM) {
                return Err(invalid(
                    format!("spin.profile.{i}"),
                    format!("{p:?}"),
                    &format!("must be [t ≥ 0, speed with |speed| ≤ {MAX_SPEED_RPM} rpm]"),
                ));
            }
            if i > 0 && p[0] <= self.spin.profile[i - 1][0] {
                return Err(invalid(
                    format!("spin.profile.{i}"),
                    format!("{p:?}"),
                    "times must be strictly increasing",
                ));
            }
        }
        Ok(())
    }

    /// The unbalance: on a disc, its force or mass eccentricity, phase and onset.
    fn validate_unbalance(&self) -> Result<(), ScenarioError> {
        let u = &self.unbalance;
        if self.disc(&u.disc).is_none() {
            return Err(invalid("unbalance.disc", format!("\"{}\"", u.disc), "must name one of the discs"));
        }
        non_negative("unbalance.force", u.force)?;
        non_negative("unbalance.mass_eccentricity", u.mass_eccentricity)?;
        if !u.phase.is_finite() {
            return Err(invalid("unbalance.phase", u.phase, "must be finite"));
        }
        non_negative("unbalance.t_on", u.t_on)?;
        Ok(())
    }

    /// The ring around a disc, its passive mount, and the contact's friction and restitution.
    fn validate_ring(&self) -> Result<(), ScenarioError> {
        let r = &self.ring;
        let Some(ring_disc) = self.disc(&r.disc) else {
            return Err(invalid("ring.disc", format!("\"{}\"", r.disc), "must name one of the discs"));
        };
        positive("ring.clearance", r.clearance)?;
        if r.clearance >= 0.5 * ring_disc.outer_diameter {
            return Err(invalid("ring.clearance", r.clearance, "must be smaller than the disc radius"));
        }
        positive("ring.mass", r.mass)?;
        non_negative("ring.mount_stiffness", r.mount_stiffness)?;
        non_negative("ring.mount_damping", r.mount_damping)?;
        non_negative("ring.guidance_friction", r.guidance_friction)?;
        non_negative("contact.mu", self.contact.mu)?;
        if self.contact.mu > MAX_MU {
            return Err(invalid("contact.mu", self.contact.mu, &format!("must satisfy 0 ≤ μ ≤ {MAX_MU}")));
        }
        if !(0.0..=1.0).contains(&self.contact.restitution) {
            return Err(invalid("contact.restitution", self.contact.restitution, "must satisfy 0 ≤ ε ≤ 1"));
        }
        Ok(())
    }

    /// The actuators: magnets, amplifier, return spring, guidance and stops.
    fn validate_actuator(&self) -> Result<(), ScenarioError> {
        let a = &self.actuator;
        positive("actuator.air_gap", a.air_gap)?;
        positive("actuator.bias_current", a.bias_current)?;
        positive("actuator.force_constant", a.force_constant)?;
        positive("actuator.amplifier_time_constant", a.amplifier_time_constant)?;
        positive("actuator.slew_rate", a.slew_rate)?;
        non_negative("actuator.return_stiffness", a.return_stiffness)?;
        non_negative("actuator.guidance_friction", a.guidance_friction)?;
        positive("actuator.stroke", a.stroke)?;
        if a.stroke >= a.air_gap {
            return Err(invalid(
                "actuator.stroke",
                a.stroke,
                &format!("must be smaller than actuator.air_gap = {}", a.air_gap),
            ));
        }
        if !(0.0..=1.0).contains(&a.stop_restitution) {
            return Err(invalid("actuator.stop_restitution", a.stop_restitution, "must satisfy 0 ≤ ε ≤ 1"));
        }
        Ok(())
    }

    /// ΔtS, ΔtC = N ΔtS and t_end, a whole number of periods after the onset.
    fn validate_timing(&self) -> Result<(), ScenarioError> {
        let u = &self.unbalance;
        let t = &self.timing;
        positive("timing.dt_plant", t.dt_plant)?;
        positive("timing.dt_controller", t.dt_controller)?;
        if !is_multiple(t.dt_controller, t.dt_plant) {
            return Err(invalid(
                "timing.dt_controller",
                t.dt_controller,
                &format!("must be an integer multiple N ≥ 1 of timing.dt_plant = {}", t.dt_plant),
            ));
        }
        positive("timing.t_end", t.t_end)?;
        if t.t_end <= u.t_on {
            return Err(invalid("timing.t_end", t.t_end, &format!("must be later than unbalance.t_on = {}", u.t_on)));
        }
        if t.t_end / t.dt_controller > MAX_PERIODS {
            return Err(invalid(
                "timing.t_end",
                t.t_end,
                &format!(
                    "must be at most {MAX_PERIODS:e} controller periods of timing.dt_controller = {}",
                    t.dt_controller
                ),
            ));
        }
        if !is_multiple(t.t_end, t.dt_controller) {
            return Err(invalid(
                "timing.t_end",
                t.t_end,
                &format!("must be a multiple of timing.dt_controller = {}", t.dt_controller),
            ));
        }
        Ok(())
    }

    /// The prox solver's tolerances and settings, and the model reduction.
    fn validate_solver(&self) -> Result<(), ScenarioError> {
        let v = &self.solver;
        positive("solver.gap_tolerance", v.gap_tolerance)?;
        positive("solver.velocity_tolerance", v.velocity_tolerance)?;
        positive("solver.impulse_tolerance", v.impulse_tolerance)?;
        non_negative("solver.spin_tolerance", v.spin_tolerance)?;
        if v.max_iterations == 0 {
            return Err(invalid("solver.max_iterations", v.max_iterations, "must be ≥ 1"));
        }
        if !(v.r_factor > 0.0 && v.r_factor < 2.0) {
            return Err(invalid("solver.r_factor", v.r_factor, "must satisfy 0 < α < 2"));
        }
        positive("reduction.cutoff_hz", self.reduction.cutoff_hz)?;
        Ok(())
    }

    /// The metrics' window and thresholds: the steady window between the onset and the end.
    fn validate_metrics(&self) -> Result<(), ScenarioError> {
        let (t, u) = (&self.timing, &self.unbalance);
        let m = &self.metrics;
        positive("metrics.steady_window", m.steady_window)?;
        if m.steady_window > t.t_end - u.t_on {
            return Err(invalid(
                "metrics.steady_window",
                m.steady_window,
                &format!("must fit between unbalance.t_on and timing.t_end ({} s)", t.t_end - u.t_on),
            ));
        }
        non_negative("metrics.contact_threshold", m.contact_threshold)?;
        non_negative("metrics.whirl_noise_floor", m.whirl_noise_floor)?;
        positive("metrics.drift_limit", m.drift_limit)?;
        positive("metrics.sustained_window", m.sustained_window)?;
        positive("metrics.whirl_window", m.whirl_window)?;
        Ok(())
    }
}
