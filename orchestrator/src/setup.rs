//! From a scenario file to what a run needs: the validated scenario and, for an active ring,
//! the controller's configuration (its `[controller]` table plus the plant's nominal actuator and
//! ring values as its model).

use controller::{ActuatorModel, ControllerConfig, ControllerParameters};
use plant::scenario::{Mode, Scenario};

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
    }
    Ok(out)
}
