//! From a scenario file to what a run needs: the validated scenario and, for an active ring,
//! the controller's configuration (its `[controller]` table plus the plant's nominal actuator and
//! ring values as its model).

use controller::{ActuatorModel, ControllerConfig, ControllerParameters};
use plant::scenario::{Mode, Scenario, ScenarioError};

/// Why a scenario file was refused: its physics, or its `[controller]` section.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    /// A key of the plant's sections broke its rule.
    #[error(transparent)]
    Scenario(#[from] plant::scenario::ScenarioError),
    /// A `[controller]` key broke its rule.
    #[error(transparent)]
    Controller(#[from] controller::ParameterError),
}

/// Reads, overrides and validates a scenario file with its `[controller]` section: the plant
/// checks its own sections, the controller crate its parameters, so a bad key of either is
/// refused when the file is loaded, whatever the command.
pub fn load(path: &std::path::Path, overrides: &[String]) -> Result<Scenario, LoadError> {
    checked(Scenario::load(path, overrides)?)
}

/// [`load`] of a scenario file's text read before (a calibration reads its file once, so that
/// an edit during its runs cannot reach them); `origin` names it in errors.
pub fn load_text(text: &str, origin: &str, overrides: &[String]) -> Result<Scenario, LoadError> {
    checked(Scenario::from_file_text(text, origin, overrides)?)
}

/// The checks of the `[controller]` section that the plant's validation does not make.
fn checked(s: Scenario) -> Result<Scenario, LoadError> {
    let invalid = |key: &str, value: String, rule: &str| {
        LoadError::Scenario(ScenarioError::Invalid { key: key.into(), value, rule: rule.into() })
    };
    if s.mode == Mode::Passive && !s.controller.is_empty() {
        let keys: Vec<&String> = s.controller.keys().collect();
        return Err(invalid(
            "controller",
            format!("{keys:?}"),
            "a passive scenario (mode = \"passive\") has no controller",
        ));
    }
    if let Some(config) = controller_config(&s)? {
        let limit = config.parameters.target_limit;
        if limit >= s.actuator.stroke {
            return Err(invalid(
                "controller.target_limit",
                limit.to_string(),
                &format!("must lie inside the stroke, below actuator.stroke = {} m", s.actuator.stroke),
            ));
        }
    }
    Ok(s)
}

/// The controller configuration of an active scenario; `None` for a passive ring.
pub fn controller_config(s: &Scenario) -> Result<Option<ControllerConfig>, controller::ParameterError> {
    let parameters = ControllerParameters::from_table(&s.controller)?;
    Ok(match s.mode {
        Mode::Passive => None,
        Mode::Active => Some(ControllerConfig {
            parameters,
            model: ActuatorModel {
                ring_mass: s.ring.mass,
                return_stiffness: s.actuator.return_stiffness,
                guidance_friction: s.actuator.guidance_friction,
                air_gap: s.actuator.air_gap,
                bias_current: s.actuator.bias_current,
                force_constant: s.actuator.force_constant,
            },
            clearance: s.ring.clearance,
            dt: s.timing.dt_controller,
        }),
    })
}

/// The scenario with its controller section resolved (defaults filled in), for `--print`.
pub fn resolved(s: &Scenario) -> Result<Scenario, controller::ParameterError> {
    let mut out = s.clone();
    if s.mode == Mode::Active || !s.controller.is_empty() {
        out.controller = ControllerParameters::from_table(&s.controller)?.to_table();
        let custom = controller_custom(s);
        if !custom.is_empty() {
            out.controller.insert(controller::CUSTOM.into(), toml::Value::Table(custom));
        }
    }
    Ok(out)
}

/// The scenario's `[controller.custom]` table, a user's controller's own parameters (empty if
/// none; [`ControllerParameters::from_table`] has checked it is a table).
pub fn controller_custom(s: &Scenario) -> toml::Table {
    s.controller.get(controller::CUSTOM).and_then(toml::Value::as_table).cloned().unwrap_or_default()
}
