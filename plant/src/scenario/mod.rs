//! Scenario files: TOML, SI units, one section per part of the model. Every field has a
//! default (the reference rig of docs/rig.md) so `--print` can show the fully resolved scenario.
//!
//! Loading goes file → TOML table → `--set` overrides → typed structs (unknown keys and wrong
//! types rejected with the dotted key) → physical validation (key, value and rule).

mod defaults;
mod overrides;
mod validate;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use overrides::apply_override;

/// Why a scenario was rejected. Every variant is a user error (exit code 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file cannot be read.
    #[error("cannot read scenario `{path}`: {message}")]
    Io {
        /// The file's path.
        path: String,
        /// The I/O error's message.
        message: String,
    },
    /// The scenario text is not valid TOML.
    #[error("scenario `{path}` is not valid TOML: {message}")]
    Syntax {
        /// Where the text came from: the file's path or the caller's `origin`.
        path: String,
        /// The TOML parser's message.
        message: String,
    },
    /// The typed parse rejected a key: unknown, or its value of the wrong type.
    #[error("`{key}`: {message}")]
    Field {
        /// Dotted path of the key, or `(top level)`.
        key: String,
        /// The deserialiser's message (its first line).
        message: String,
    },
    /// A value breaks a rule of the physical validation.
    #[error("`{key}` = {value}: {rule}")]
    Invalid {
        /// Dotted key of the value.
        key: String,
        /// The rejected value as text: a number in the key's SI unit, or a quoted name or a list.
        value: String,
        /// The rule it breaks, e.g. `must be a finite number > 0`.
        rule: String,
    },
    /// A `--set KEY=VALUE` argument is malformed or indexes a list wrongly.
    #[error("--set `{argument}`: {rule}")]
    Override {
        /// The argument as given.
        argument: String,
        /// What is wrong with it.
        rule: String,
    },
}

/// Which ring the experiment runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The ring is held fixed and concentric by its stiff mount.
    Passive,
    /// The ring moves on its actuators under the controller.
    Active,
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Mode::Passive => "passive",
            Mode::Active => "active",
        })
    }
}

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name reported in the summary.
    pub name: String,
    /// Passive (ring fixed) or active (ring controlled).
    pub mode: Mode,
    /// The elastic shaft.
    pub shaft: Shaft,
    /// Rotor structural damping.
    pub damping: Damping,
    /// Rigid discs.
    pub discs: Vec<DiscSpec>,
    /// Ball bearings.
    pub bearings: Vec<BearingSpec>,
    /// Drive speed.
    pub spin: Spin,
    /// The sudden unbalance.
    pub unbalance: Unbalance,
    /// The auxiliary-bearing ring and its mount.
    pub ring: Ring,
    /// Rotor–ring contact laws.
    pub contact: Contact,
    /// The ring's actuators (active mode).
    pub actuator: Actuator,
    /// The controller's parameters, kept as a table here and read by the controller (which the
    /// plant does not depend on); validated by the orchestrator.
    #[serde(skip_serializing_if = "toml::Table::is_empty")]
    pub controller: toml::Table,
    /// Steps and duration.
    pub timing: Timing,
    /// Prox solver and time-stepping settings.
    pub solver: Solver,
    /// Model reduction of the rotor.
    pub reduction: ReductionSpec,
    /// Windows and thresholds of the reported metrics.
    pub metrics: Metrics,
}

/// The shaft (docs/rig.md "Rotor").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Shaft {
    /// Young's modulus E [Pa] (default 211e9).
    pub youngs_modulus: f64,
    /// Density ρ [kg/m³] (default 7810).
    pub density: f64,
    /// Diameter d [m] (default 0.012).
    pub diameter: f64,
    /// Length L [m] along z from 0 (default 0.8).
    pub length: f64,
    /// Number of equal Euler–Bernoulli elements (default 16).
    pub elements: usize,
    /// Include shaft rotary inertia (default false).
    pub rotary_inertia: bool,
    /// Include shaft gyroscopics (default false).
    pub gyroscopics: bool,
}

/// Kind of structural damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DampingKind {
    /// ζ on every undamped mode.
    Modal,
    /// C = αM + βK.
    Rayleigh,
}

/// Rotor structural damping (added to the bearings' dampers).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Damping {
    /// "modal" or "rayleigh" (default modal).
    pub kind: DampingKind,
    /// Modal damping ratio ζ [-] (default 0.01).
    pub ratio: f64,
    /// Rayleigh mass factor α [1/s] (default 0).
    pub alpha: f64,
    /// Rayleigh stiffness factor β [s] (default 0).
    pub beta: f64,
}

/// A rigid disc given by its geometry; the shaft's volume inside it is subtracted (docs/rig.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// Name ("mb", "big", "aux").
    pub name: String,
    /// Axial position z [m]; must be a node.
    pub z: f64,
    /// Outer diameter [m].
    pub outer_diameter: f64,
    /// Axial width [m].
    pub width: f64,
    /// Density [kg/m³] (default: the shaft's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
}

/// A ball bearing as isotropic spring–damper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingSpec {
    /// Axial position z [m]; must be a node.
    pub z: f64,
    /// Stiffness k_b [N/m].
    pub stiffness: f64,
    /// Damping c_b [N s/m].
    pub damping: f64,
}

/// The prescribed drive speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Spin {
    /// Constant speed [rpm], counter-clockwise about +z (default 500). Ignored with a profile.
    pub speed_rpm: f64,
    /// Optional speed profile: [t [s], speed [rpm]] points, piecewise linear, held beyond.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub profile: Vec<[f64; 2]>,
}

/// What the unbalance is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnbalanceKind {
    /// A rotating force of constant magnitude F_u, as the magnetic bearing applies it.
    Force,
    /// An eccentric mass m·e: m e Ω² outward and m e Ω̇ along the spin (run-up, coast-down).
    Mass,
}

/// The unbalance from t_on at angle φ + β with the shaft: by default the sudden unbalance of the
/// magnetic bearing, F_u (cos(φ + β), sin(φ + β)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Unbalance {
    /// Disc the force acts on (default "mb").
    pub disc: String,
    /// "force" or "mass" (default force).
    pub kind: UnbalanceKind,
    /// F_u [N], for kind = "force" (default 30).
    pub force: f64,
    /// m·e [kg m], for kind = "mass" (default 0).
    pub mass_eccentricity: f64,
    /// β [rad] (default 0).
    pub phase: f64,
    /// Onset t_on [s] (default 1.0).
    pub t_on: f64,
}

/// The auxiliary-bearing ring and its passive mount.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ring {
    /// Disc that runs in the ring; its outer radius is the contact radius R (default "aux").
    pub disc: String,
    /// Radial clearance δ0 [m] (default 3e-4).
    pub clearance: f64,
    /// Ring mass m_a [kg] (default 0.5).
    pub mass: f64,
    /// Passive mount stiffness k_fix per axis [N/m] (default 1e7).
    pub mount_stiffness: f64,
    /// Passive mount damping c_fix per axis [N s/m] (default 200).
    pub mount_damping: f64,
    /// Coulomb friction of a passive ring's guidance per axis [N] (default 0: an idealised mount;
    /// the active ring's is `actuator.guidance_friction`).
    pub guidance_friction: f64,
}

/// Rotor–ring contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Contact {
    /// Coulomb coefficient μ [-] (default 0.3).
    pub mu: f64,
    /// Newton restitution ε [-] (default 0, as the paper).
    pub restitution: f64,
}

/// One actuator per axis, x and y (docs/rig.md "Actuators"); used in active mode, where the ring sits
/// on its return springs instead of the passive mount.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Actuator {
    /// Nominal air gap s0 [m] (default 2e-3).
    pub air_gap: f64,
    /// Bias current i0 [A]; control current limited to |i| ≤ i0 (default 1.0).
    pub bias_current: f64,
    /// Force constant k_m [N m²/A²] (default 1e-3).
    pub force_constant: f64,
    /// Current amplifier time constant τ_i [s] (default 2e-4).
    pub amplifier_time_constant: f64,
    /// Largest rate of change of a coil current, the supply voltage over the coil inductance
    /// [A/s] (default 1570.8 = 2π · 250 Hz · 1 A: the full bias current at 250 Hz, the paper's
    /// actuator bandwidth).
    pub slew_rate: f64,
    /// Return spring k_c per axis [N/m] (default 6e5).
    pub return_stiffness: f64,
    /// Coulomb guidance friction per axis [N] (default 2).
    pub guidance_friction: f64,
    /// End stops at ±stroke per axis [m] (default 1e-3).
    pub stroke: f64,
    /// Newton restitution of the end stops [-] (default 0).
    pub stop_restitution: f64,
}

/// Steps and duration (docs/protocol.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Timing {
    /// Plant step ΔtS [s] (default 1e-5).
    pub dt_plant: f64,
    /// Controller (communication, sampling) step ΔtC = N·ΔtS [s] (default 1e-4).
    pub dt_controller: f64,
    /// End time [s] (default 8: the reference runs are steady by then, docs/metrics.md).
    pub t_end: f64,
}

/// Prox solver and time-stepping settings (MBSim's names in brackets).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Solver {
    /// Gap below which a contact is closed [m] (gTol, default 1e-8).
    pub gap_tolerance: f64,
    /// Tolerance on relative velocities [m/s] (gdTol, default 1e-10).
    pub velocity_tolerance: f64,
    /// Tolerance on impulses [N s] (LaTol, default 1e-10).
    pub impulse_tolerance: f64,
    /// Iterations before a step fails (maxIter, default 10000).
    pub max_iterations: usize,
    /// α in r = α/G_ii, in (0, 2) (default 1).
    pub r_factor: f64,
    /// Project positions onto g_N ≥ 0 after each step (default true).
    pub projection: bool,
    /// With a speed profile, the step operators are rebuilt when Ω has moved by more than this
    /// [rad/s] (default 1e-2; 0 rebuilds at every change).
    pub spin_tolerance: f64,
    /// The free-flight map: `"modal"` (default; O(n) per step at a constant spin) or `"dense"`
    /// (the reference; docs/numerics.md, "Free flight in modal coordinates").
    pub free_flight: crate::timestepping::FreeFlight,
}

/// Kind of rotor model reduction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReductionKind {
    /// All FE DOFs.
    Full,
    /// Craig–Bampton with the aux node physical.
    CraigBampton,
}

/// Rotor model reduction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReductionSpec {
    /// "full" or "craig-bampton" (default craig-bampton).
    pub kind: ReductionKind,
    /// Highest fixed-interface mode kept [Hz] (default 5000).
    pub cutoff_hz: f64,
}

/// Windows and thresholds of the metrics (docs/metrics.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Metrics {
    /// Length of the "steady" part at the end of the run [s] (default 2: a Hann resolution of
    /// 1 Hz, so the synchronous whirl at 8.33 Hz is told from the rotor's 11.5 Hz mode).
    pub steady_window: f64,
    /// The first contact after the onset is the first period whose F_k exceeds this [N]
    /// (default 1e-3).
    pub contact_threshold: f64,
    /// Below this RMS orbit amplitude the whirl is "none" [m] (default 1e-8).
    pub whirl_noise_floor: f64,
    /// A steady figure whose relative drift between the two halves of the steady part exceeds
    /// this is flagged as transient [-] (default 0.01).
    pub drift_limit: f64,
    /// The sustained peak contact force is the peak of F_k averaged over the controller periods
    /// that cover this, one at least [s] (default 1e-3: ten periods, longer than an impact,
    /// shorter than a spin period).
    pub sustained_window: f64,
    /// The whirl along the run is taken over consecutive windows of the controller periods that
    /// cover this, 16 at least, from the onset [s] (default 0.5: a Hann resolution of 4 Hz; the
    /// speed of a 10 s run-up moves 1.5 Hz in it).
    pub whirl_window: f64,
}

/// The TOML table of scenario text; a syntax error names its line, column and the text there.
fn parse(text: &str, origin: &str) -> Result<toml::Table, ScenarioError> {
    text.parse().map_err(|e: toml::de::Error| {
        let mut message = e.message().to_string();
        if let Some(span) = e.span() {
            let line = text[..span.start].matches('\n').count() + 1;
            let column = span.start - text[..span.start].rfind('\n').map_or(0, |i| i + 1) + 1;
            let at: String = text[span.clone()].chars().take(40).collect();
            message = format!("{message} at line {line}, column {column}: `{}`", at.trim());
        }
        ScenarioError::Syntax { path: origin.into(), message }
    })
}

/// The typed scenario of a TOML table; unknown keys and wrong types name their dotted key.
fn typed(table: toml::Table) -> Result<Scenario, ScenarioError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let key = e.path().to_string();
        // toml appends "in `key`" on a second line; the key is already in front.
        let message = e.into_inner().to_string().lines().next().unwrap_or_default().to_string();
        ScenarioError::Field { key: if key == "." { "(top level)".into() } else { key }, message }
    })
}

impl Scenario {
    /// Reads, overrides (`KEY=VALUE` each) and validates a scenario file. A file must say at
    /// least which experiment it is (`mode`): an empty file is a mistake, not the reference rig.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let origin = path.display().to_string();
        let text = crate::files::read_text(path)
            .map_err(|e| ScenarioError::Io { path: origin.clone(), message: e.to_string() })?;
        Self::from_file_text(&text, &origin, overrides)
    }

    /// [`Self::load`] of a scenario file's text, read by the caller: a file must say its mode.
    pub fn from_file_text(text: &str, origin: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let scenario = Self::from_toml(text, origin, overrides)?;
        if !parse(text, origin)?.contains_key("mode") {
            return Err(ScenarioError::Field {
                key: "mode".into(),
                message: format!(
                    "scenario `{origin}` does not say its mode: add `mode = \"passive\"` or `mode = \"active\"`"
                ),
            });
        }
        Ok(scenario)
    }

    /// Parses, overrides and validates scenario text; `origin` names it in errors.
    ///
    /// The overrides apply to the resolved scenario (file plus defaults), so a key that only
    /// exists as a default (`bearings.0.damping` in a file without bearings) can be set too.
    pub fn from_toml(text: &str, origin: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let mut scenario = typed(parse(text, origin)?)?;
        if !overrides.is_empty() {
            let mut resolved = toml::Table::try_from(&scenario).expect("a scenario always serialises");
            for o in overrides {
                apply_override(&mut resolved, o)?;
            }
            scenario = typed(resolved)?;
        }
        scenario.validate()?;
        Ok(scenario)
    }

    /// The fully resolved scenario as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }

    /// The disc with this name.
    pub fn disc(&self, name: &str) -> Option<&DiscSpec> {
        self.discs.iter().find(|d| d.name == name)
    }

    /// Controller periods per run, K = round((t_end)/ΔtC).
    pub fn periods(&self) -> u64 {
        (self.timing.t_end / self.timing.dt_controller).round() as u64
    }

    /// Plant steps per controller period, N = ΔtC/ΔtS (validated to be an integer).
    pub fn steps_per_period(&self) -> u64 {
        (self.timing.dt_controller / self.timing.dt_plant).round() as u64
    }
}
