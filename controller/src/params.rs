//! Controller parameters: the `[controller]` section of a scenario (docs/rig.md "Controller starting
//! point"), each with unit and default.

use serde::{Deserialize, Serialize};

use crate::ring_loop::RingLoop;
use crate::synchronous::SynchronousLaw;

/// The two-phase controller's tuning. Symbols as in the paper (docs/model.md, glossary).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParameters {
    /// Activation threshold r_limit on |r_N| [m] (default 1.5e-4).
    pub r_limit: f64,
    /// Phase 1 approach-speed law v_pmax = A e^{α|r_r|}: A [m/s] (default 1e-3).
    pub approach_a: f64,
    /// α [1/m] (default 3000).
    pub approach_alpha: f64,
    /// Phase 2 desired permanent contact force f_perm [N] (default 10).
    pub f_perm: f64,
    /// Phase 2 conversion coefficient K_P [N/m] (default 4.5e4 = m_a × position_kp: the position
    /// loop's stiffness, so that the commanded overlap f_perm/K_P gives about f_perm).
    pub conversion_coefficient: f64,
    /// Ring position loop after feedback linearisation, proportional gain [1/s²] (default 9e4).
    pub position_kp: f64,
    /// Ring position loop, derivative gain [1/s] (default 1200).
    pub position_kd: f64,
    /// Per-axis limit of the ring target, well inside the ±1 mm stroke [m] (default 5e-4).
    pub target_limit: f64,
    /// Our remedy for the singularity at the origin: below this |r_r| the target angle φ_r is
    /// held at its last value [m] (default 5e-5).
    pub hold_radius: f64,
    /// Phase 2 starts when |r_N| ≥ δ0 − this [m] (default 1e-6).
    pub contact_tolerance: f64,
    /// Velocity scale v of the guidance-friction compensation [m/s] (default 1e-3).
    pub friction_velocity: f64,
    /// Let the ring target cross the centre (the paper's law taken literally, a negative
    /// radius) instead of holding it at the centre while |r_r| < |r_N,des| (default false).
    pub centre_crossing: bool,
    /// Soft stop of the position loop: beyond this |x| per axis [m] (default 6e-4) …
    pub soft_stop_start: f64,
    /// … the loop adds this stiffness [1/s²] (default 0: off).
    pub soft_stop_kp: f64,
    /// Phase 2 contact force rising with the rotor's orbit (our extension): f_des = f_perm +
    /// orbit_stiffness·(|r_r| − orbit_radius)⁺ [N/m] (default 0: the paper's constant f_perm).
    pub orbit_stiffness: f64,
    /// Orbit radius above which the contact force rises [m] (default 3e-4).
    pub orbit_radius: f64,
    /// Phase 2 builds the contact force up linearly over this time after first contact instead
    /// of commanding it as a step (our extension) [s] (default 0: a step, as the paper).
    pub contact_ramp: f64,
    /// Delay compensation (our extension): the stiffness cancellation uses the ring position
    /// predicted this many periods ΔtC ahead [-] (default 0: the measured position, as the
    /// paper; 1.5 reaches the middle of the period in which the command acts).
    pub prediction_periods: f64,
    /// Guidance-friction compensation along the loop's demand while the ring rests, not only
    /// along its velocity (our extension; default false).
    pub friction_at_rest: bool,
    /// Phase 2 runs the synchronous law instead of the paper's (our extension, docs/controller.md
    /// "Synchronous phase 2"): a ring target C e^{iφ} turning with the encoder, its amplitude C
    /// adapted (default false).
    pub synchronous: bool,
    /// Its adaptation gain g [1/s] (default 10).
    pub sync_gain: f64,
    /// Time constant τ of its demodulating low-passes [s] (default 0.05).
    pub sync_filter: f64,
    /// Real part of γ, the rotor displacement at the aux disc per synchronous contact force
    /// sought [m/N] (default 0: the aux disc held at the centre).
    pub sync_compliance_re: f64,
    /// Imaginary part of γ [m/N] (default 0).
    pub sync_compliance_im: f64,
}

impl Default for ControllerParameters {
    fn default() -> Self {
        Self {
            r_limit: 1.5e-4,
            approach_a: 1e-3,
            approach_alpha: 3000.0,
            f_perm: 10.0,
            conversion_coefficient: 4.5e4,
            position_kp: 9e4,
            position_kd: 1200.0,
            target_limit: 5e-4,
            hold_radius: 5e-5,
            contact_tolerance: 1e-6,
            friction_velocity: 1e-3,
            centre_crossing: false,
            soft_stop_start: 6e-4,
            soft_stop_kp: 0.0,
            orbit_stiffness: 0.0,
            orbit_radius: 3e-4,
            contact_ramp: 0.0,
            prediction_periods: 0.0,
            friction_at_rest: false,
            synchronous: false,
            sync_gain: 10.0,
            sync_filter: 0.05,
            sync_compliance_re: 0.0,
            sync_compliance_im: 0.0,
        }
    }
}

/// A parameter broke a rule: names the key (below `controller.`), the value and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// The `[controller]` table did not deserialise: an unknown key or a value of the wrong type.
    #[error("`controller.{key}`: {message}")]
    Field {
        /// Dotted path of the offending key below `controller.`.
        key: String,
        /// The deserialiser's message (its first line).
        message: String,
    },
    /// A parameter is not finite or breaks its rule in [`ControllerParameters::validate`].
    #[error("`controller.{key}` = {value}: {rule}")]
    Invalid {
        /// The parameter's key below `controller.`.
        key: String,
        /// The rejected value, in the parameter's own unit (see its field in [`ControllerParameters`]).
        value: f64,
        /// The rule it breaks, e.g. `must be > 0`.
        rule: String,
    },
}

/// The key of the `[controller]` table that holds a user's controller's own parameters,
/// passed to its parameter file as they are.
pub const CUSTOM: &str = "custom";

impl ControllerParameters {
    /// The ring position loop these parameters describe.
    pub fn ring_loop(&self) -> RingLoop {
        RingLoop {
            kp: self.position_kp,
            kd: self.position_kd,
            soft_stop_start: self.soft_stop_start,
            soft_stop_kp: self.soft_stop_kp,
            friction_velocity: self.friction_velocity,
            prediction_periods: self.prediction_periods,
            friction_at_rest: self.friction_at_rest,
        }
    }

    /// The synchronous phase 2 these parameters describe, for a ring of mass `ring_mass` [kg].
    pub fn synchronous_law(&self, ring_mass: f64) -> SynchronousLaw {
        SynchronousLaw {
            gain: self.sync_gain,
            filter: self.sync_filter,
            compliance: (self.sync_compliance_re, self.sync_compliance_im),
            ring_mass,
            kp: self.position_kp,
            kd: self.position_kd,
        }
    }

    /// Typed parameters from the `[controller]` table (defaults filled in), validated.
    pub fn from_table(table: &toml::Table) -> Result<Self, ParameterError> {
        // `custom` is the table of a user's own controller (docs/controller.md "Your own
        // controller's parameters"): passed through, none of ours.
        let mut table = table.clone();
        if let Some(custom) = table.remove(CUSTOM) {
            if !custom.is_table() {
                return Err(ParameterError::Field {
                    key: CUSTOM.into(),
                    message: format!(
                        "`{custom}` must be a table (`[controller.custom]`, or `--set controller.custom.KEY=VALUE`)"
                    ),
                });
            }
        }
        let p: Self = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let key = e.path().to_string();
            ParameterError::Field {
                key,
                message: e.into_inner().to_string().lines().next().unwrap_or_default().to_string(),
            }
        })?;
        p.validate()?;
        Ok(p)
    }

    /// The parameters as a TOML table (for `--print`).
    pub fn to_table(&self) -> toml::Table {
        toml::Table::try_from(self).expect("parameters always serialise")
    }

    /// Checks the rules.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let rule = |key: &str, value: f64, ok: bool, rule: &str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ParameterError::Invalid { key: key.into(), value, rule: rule.into() })
            }
        };
        rule("r_limit", self.r_limit, self.r_limit > 0.0, "must be > 0")?;
        rule("approach_a", self.approach_a, self.approach_a > 0.0, "must be > 0")?;
        rule("approach_alpha", self.approach_alpha, self.approach_alpha >= 0.0, "must be ≥ 0")?;
        rule("f_perm", self.f_perm, self.f_perm >= 0.0, "must be ≥ 0")?;
        rule("conversion_coefficient", self.conversion_coefficient, self.conversion_coefficient > 0.0, "must be > 0")?;
        rule("position_kp", self.position_kp, self.position_kp > 0.0, "must be > 0")?;
        rule("position_kd", self.position_kd, self.position_kd >= 0.0, "must be ≥ 0")?;
        rule("target_limit", self.target_limit, self.target_limit > 0.0, "must be > 0")?;
        rule("hold_radius", self.hold_radius, self.hold_radius >= 0.0, "must be ≥ 0")?;
        rule("contact_tolerance", self.contact_tolerance, self.contact_tolerance >= 0.0, "must be ≥ 0")?;
        rule("friction_velocity", self.friction_velocity, self.friction_velocity > 0.0, "must be > 0")?;
        rule("soft_stop_start", self.soft_stop_start, self.soft_stop_start > 0.0, "must be > 0")?;
        rule("soft_stop_kp", self.soft_stop_kp, self.soft_stop_kp >= 0.0, "must be ≥ 0")?;
        rule("orbit_stiffness", self.orbit_stiffness, self.orbit_stiffness >= 0.0, "must be ≥ 0")?;
        rule("orbit_radius", self.orbit_radius, self.orbit_radius >= 0.0, "must be ≥ 0")?;
        rule("contact_ramp", self.contact_ramp, self.contact_ramp >= 0.0, "must be ≥ 0")?;
        rule("prediction_periods", self.prediction_periods, self.prediction_periods >= 0.0, "must be ≥ 0")?;
        rule("sync_gain", self.sync_gain, self.sync_gain > 0.0, "must be > 0")?;
        rule("sync_filter", self.sync_filter, self.sync_filter > 0.0, "must be > 0")?;
        rule("sync_compliance_re", self.sync_compliance_re, true, "must be finite")?;
        rule("sync_compliance_im", self.sync_compliance_im, true, "must be finite")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `custom` is a user's controller's table: passed by, never read as ours; anything but a
    /// table there is refused naming it.
    #[test]
    fn a_custom_table_is_passed_by_and_must_be_a_table() {
        let mut table: toml::Table = toml::from_str("f_perm = 12.0\n[custom]\nkp = 50.0\nname = \"mine\"\n").unwrap();
        let p = ControllerParameters::from_table(&table).unwrap();
        assert_eq!(p.f_perm, 12.0);
        assert!(!p.to_table().contains_key(CUSTOM));
        table.insert(CUSTOM.into(), toml::Value::Float(3.0));
        let e = ControllerParameters::from_table(&table).unwrap_err().to_string();
        assert!(e.contains("custom") && e.contains("must be a table"), "{e}");
        table.insert("kp".into(), toml::Value::Float(3.0));
        table.insert(CUSTOM.into(), toml::Value::Table(toml::Table::new()));
        let e = ControllerParameters::from_table(&table).unwrap_err().to_string();
        assert!(e.contains("kp"), "an unknown key outside `custom` is still refused: {e}");
    }
}
