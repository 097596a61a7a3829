//! The parameter file the orchestrator writes for a controller process (`--params FILE`): the
//! periods to answer and the controller's configuration, as TOML.

use serde::{Deserialize, Serialize};

use crate::two_phase::ControllerConfig;

/// The parameter file `--params FILE` (TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Periods to answer, k = 0..periods.
    pub periods: u64,
    /// The controller's configuration (ΔtC, δ0, tuning, actuator model).
    pub config: ControllerConfig,
    /// The scenario's `[controller.custom]` table as it is: a user's controller's own
    /// parameters (ours ignore it). Absent when empty.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub custom: toml::Table,
}

impl ControllerFile {
    /// Reads and checks a parameter file.
    pub fn read(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let file: Self = toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))?;
        file.config.parameters.validate().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(file)
    }

    /// The file's text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a controller file always serialises")
    }
}
