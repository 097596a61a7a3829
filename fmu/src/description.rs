//! `modelDescription.xml` of the plant FMU, from the variables the `FmuModel` derive declares
//! (the same definitions the library's C API serves), plus what only the scenario knows: the
//! plant step, the controller period and the run's end as the default experiment.

use fmi::fmi3::binding;
use fmi::schema::fmi3::{Category, DefaultExperiment, Fmi3CoSimulation, Fmi3ModelDescription, LogCategories};
use fmi_export::fmi3::Model;

use crate::PlantFmu;

/// The model identifier: the library's file name (without `lib` and `.so`) in the archive, the
/// crate's library name (fmu/Cargo.toml).
pub const MODEL_IDENTIFIER: &str = env!("CARGO_CRATE_NAME");

/// The scenario-dependent part of the description.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioTiming {
    /// The scenario's name, used as the model name.
    pub name: String,
    /// ΔtS, the plant step: the FMU's fixed internal step [s].
    pub dt_plant: f64,
    /// ΔtC, the controller period: the default experiment's step [s].
    pub dt_controller: f64,
    /// The run's end, the default experiment's stop time [s].
    pub t_end: f64,
}

/// Why the description could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot serialise modelDescription.xml: {0}")]
pub struct DescriptionError(String);

/// The FMI version the library implements, as `fmi3GetVersion` returns it.
fn fmi_version() -> String {
    String::from_utf8_lossy(binding::fmi3Version.strip_suffix(b"\0").unwrap_or(binding::fmi3Version)).into_owned()
}

/// The complete description for a scenario.
pub fn model_description(timing: &ScenarioTiming) -> Fmi3ModelDescription {
    let metadata = <PlantFmu as Model>::build_toplevel_metadata();
    let category = |name: &str, description: &str| Category {
        annotations: None,
        name: name.into(),
        description: Some(description.into()),
    };
    Fmi3ModelDescription {
        fmi_version: fmi_version(),
        model_name: timing.name.clone(),
        instantiation_token: <PlantFmu as Model>::INSTANTIATION_TOKEN.to_string(),
        description: Some(
            "Elastic rotor rubbing in an actively positioned auxiliary-bearing ring (rubsim; docs/fmu.md)".into(),
        ),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        license: Some(env!("CARGO_PKG_LICENSE").into()),
        generation_tool: Some(format!("rubsim {} (fmi-export)", env!("CARGO_PKG_VERSION"))),
        variable_naming_convention: Some("structured".into()),
        co_simulation: Some(Fmi3CoSimulation {
            model_identifier: MODEL_IDENTIFIER.into(),
            can_handle_variable_communication_step_size: Some(true),
            fixed_internal_step_size: Some(timing.dt_plant),
            can_get_and_set_fmu_state: Some(false),
            can_serialize_fmu_state: Some(false),
            has_event_mode: Some(false),
            ..Default::default()
        }),
        log_categories: Some(LogCategories {
            categories: vec![
                category("logAll", "Errors: refused parameters, scenarios, steps and currents, failed plant steps"),
                category("trace", "Every FMI call"),
            ],
        }),
        default_experiment: Some(DefaultExperiment {
            annotations: None,
            start_time: Some(0.0),
            stop_time: Some(timing.t_end),
            tolerance: None,
            step_size: Some(timing.dt_controller),
        }),
        model_variables: metadata.model_variables,
        model_structure: metadata.model_structure,
        ..Default::default()
    }
}

/// The description as XML text.
pub fn model_description_xml(timing: &ScenarioTiming) -> Result<String, DescriptionError> {
    fmi::schema::serialize(&model_description(timing), false).map_err(|e| DescriptionError(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_description_declares_every_variable_and_the_timing() {
        let timing = ScenarioTiming { name: "t".into(), dt_plant: 1e-5, dt_controller: 1e-4, t_end: 8.0 };
        let xml = model_description_xml(&timing).unwrap();
        for name in [
            "scenario",
            "unbalance.force",
            "current_x",
            "current_y",
            "rotor_x",
            "ring_y",
            "encoder_angle",
            "contact_force",
            "largest_deflection",
        ] {
            assert!(xml.contains(&format!("name=\"{name}\"")), "{name} missing in {xml}");
        }
        assert!(xml.contains("fmiVersion=\"3.0"), "{xml}");
        assert!(xml.contains("modelIdentifier=\"rubsim_plant_fmu\""), "{xml}");
        assert!(xml.contains("fixedInternalStepSize=\"0.00001\""), "{xml}");
        assert!(xml.contains("<DefaultExperiment startTime=\"0\" stopTime=\"8\" stepSize=\"0.0001\"/>"), "{xml}");
    }
}
