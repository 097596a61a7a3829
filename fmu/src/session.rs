//! The plant behind the FMU's C API, free of FMI types: the scenario resolved from the structural
//! parameter and the numeric parameters, the rig built from it, and one communication step as a
//! whole number of plant steps ΔtS with the commanded currents held (docs/fmu.md "Timing").

use std::path::{Path, PathBuf};

use plant::rig::Rig;
use plant::scenario::{Mode, Scenario, ScenarioError};
use plant::timestepping::whole_steps;
use protocol::ActuatorCommand;

/// Relative tolerance on the master's communication point matching the FMU's own time.
const TIME_TOLERANCE: f64 = 1e-9;

/// The scenario file inside the archive's `resources/`, used while the `scenario` parameter is
/// empty.
pub const RESOURCE_SCENARIO: &str = "scenario.toml";

/// Why the FMU refused a call. Each message names the value and the rule it breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmuError {
    /// The scenario (text, file or overrides) is not valid; the plant's message names the key.
    #[error("scenario {origin}: {source}")]
    Scenario {
        /// Where the scenario came from.
        origin: String,
        /// The plant's validation error.
        source: ScenarioError,
    },
    /// The rig cannot be assembled from the valid scenario.
    #[error("scenario {origin}: cannot build the rig: {message}")]
    Rig {
        /// Where the scenario came from.
        origin: String,
        /// The rig's error.
        message: String,
    },
    /// A value given through the FMI interface breaks its rule.
    #[error("{name} = {value}: {rule}")]
    Invalid {
        /// The FMI variable or argument.
        name: &'static str,
        /// The rejected value as text.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// The integrator failed inside the step (the rig's state is lost).
    #[error("plant step failed at t = {t} s: {message}")]
    Step {
        /// Plant time of the failed step [s].
        t: f64,
        /// The integrator's error.
        message: String,
    },
    /// The plant code panicked; the panic was caught at the FMU's boundary.
    #[error("internal error in the plant (a panic, caught at the FMU boundary): {0}")]
    Panic(String),
    /// A step was asked of an instance whose initialisation failed or whose plant failed.
    #[error("no plant: the initialisation failed or an earlier step failed (reset or free the instance)")]
    NoPlant,
}

/// The numeric parameters the FMU exposes, each overriding one scenario key when it is a number;
/// NaN keeps the scenario's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overrides {
    /// `unbalance.force` [N].
    pub unbalance_force: f64,
    /// `unbalance.t_on` [s].
    pub unbalance_t_on: f64,
    /// `contact.mu` [-].
    pub contact_mu: f64,
    /// `ring.clearance` [m].
    pub ring_clearance: f64,
    /// `spin.speed_rpm` [rpm].
    pub speed_rpm: f64,
}

impl Overrides {
    /// The scenario keys and the values given, in the FMU's variable order.
    pub fn entries(&self) -> [(&'static str, f64); 5] {
        [
            ("unbalance.force", self.unbalance_force),
            ("unbalance.t_on", self.unbalance_t_on),
            ("contact.mu", self.contact_mu),
            ("ring.clearance", self.ring_clearance),
            ("spin.speed_rpm", self.speed_rpm),
        ]
    }

    /// `KEY=VALUE` overrides (the syntax of `rubsim --set`) for every value that is not NaN.
    /// A value is written in Rust's shortest round-trip form, so the scenario gets its exact bits.
    fn as_set_arguments(&self) -> Vec<String> {
        self.entries().iter().filter(|(_, v)| !v.is_nan()).map(|(key, v)| format!("{key}={}", toml_float(*v))).collect()
    }

    /// Whether two sets of values are the same, NaN equal to NaN.
    fn same_as(&self, other: &Overrides) -> bool {
        self.entries().iter().zip(other.entries()).all(|((_, a), (_, b))| a.to_bits() == b.to_bits())
    }
}

/// A float as a TOML literal: `inf`/`-inf` spelled as TOML has them, a decimal point or exponent
/// always present (so `30` stays a float).
fn toml_float(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    format!("{v:?}")
}

/// Where the structural `scenario` parameter points: empty is the archive's
/// `resources/scenario.toml`, one line ending in `.toml` is a file, anything else is TOML text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScenarioSource {
    /// A file (the resource, or a path the master gave).
    File(PathBuf),
    /// The scenario itself as TOML text.
    Text(String),
}

impl ScenarioSource {
    /// Reads the structural parameter; `resources` is the unpacked archive's resources folder,
    /// empty when the importer gave no resourcePath (FMI 3.0 allows NULL): then the parameter
    /// must name the scenario, since a relative `scenario.toml` would be the working
    /// directory's.
    pub fn of(parameter: &str, resources: &Path) -> Result<Self, FmuError> {
        let trimmed = parameter.trim();
        if trimmed.is_empty() && resources.as_os_str().is_empty() {
            Err(FmuError::Invalid {
                name: "resourcePath",
                value: "NULL".into(),
                rule: format!(
                    "without it resources/{RESOURCE_SCENARIO} cannot be found: give the importer's \
                     resourcePath, or set the `scenario` parameter to a scenario file or its TOML text"
                ),
            })
        } else if trimmed.is_empty() {
            Ok(ScenarioSource::File(resources.join(RESOURCE_SCENARIO)))
        } else if !trimmed.contains('\n') && trimmed.ends_with(".toml") {
            Ok(ScenarioSource::File(PathBuf::from(trimmed)))
        } else {
            Ok(ScenarioSource::Text(parameter.to_string()))
        }
    }

    /// The validated scenario with the overrides applied.
    fn load(&self, overrides: &[String]) -> Result<(Scenario, String), FmuError> {
        match self {
            ScenarioSource::File(path) => {
                let origin = format!("`{}`", path.display());
                Scenario::load(path, overrides)
                    .map(|s| (s, origin.clone()))
                    .map_err(|source| FmuError::Scenario { origin, source })
            }
            ScenarioSource::Text(text) => {
                let origin = "(the `scenario` parameter's text)".to_string();
                Scenario::from_toml(text, "scenario parameter", overrides)
                    .map(|s| (s, origin.clone()))
                    .map_err(|source| FmuError::Scenario { origin, source })
            }
        }
    }
}

/// What the outputs read after initialisation and after each communication step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Rotor centre at the auxiliary-bearing disc, x [m].
    pub rotor_x: f64,
    /// Rotor centre at the auxiliary-bearing disc, y [m].
    pub rotor_y: f64,
    /// Ring centre, x [m].
    pub ring_x: f64,
    /// Ring centre, y [m].
    pub ring_y: f64,
    /// Encoder angle of the shaft [rad].
    pub encoder_angle: f64,
    /// Mean rotor–ring contact force over the last communication step, Σ normal impulses / h [N];
    /// 0 at initialisation.
    pub contact_force: f64,
    /// Largest lateral shaft deflection over the nodes at the communication point [m].
    pub largest_deflection: f64,
}

/// The most plant steps one communication step may take: 100 s of the plant at ΔtS = 1e-5 s,
/// minutes of computing. A larger step is a mistake of the master (a step of 1e300 s counted
/// 2⁶⁴ − 1 steps and never returned), refused before the plant is touched.
pub const MAX_STEPS: u64 = 10_000_000;

/// A running plant: the rig, its clock in whole plant steps, and the command rule of its mode.
#[derive(Debug)]
pub struct Session {
    rig: Rig,
    /// ΔtS [s].
    dt_plant: f64,
    /// Plant steps N per controller period.
    steps_per_period: u64,
    /// Plant steps taken since the start time.
    steps: u64,
    /// Start time of the simulation [s].
    start_time: f64,
    /// |i| ≤ this in an active scenario [A]; `None`: passive, the commands are ignored.
    current_limit: Option<f64>,
    /// The parameters the session was built with (fixed: later changes are refused).
    overrides: Overrides,
    /// F_k of the last step that took plant steps [N]: what a step of none reports.
    last_contact_force: f64,
}

impl Session {
    /// Resolves the scenario and builds the rig at `start_time` [s] (the scenario starts at 0:
    /// the FMU's time is shifted by it).
    pub fn start(source: &ScenarioSource, overrides: Overrides, start_time: f64) -> Result<Session, FmuError> {
        if !start_time.is_finite() {
            return Err(FmuError::Invalid {
                name: "startTime",
                value: start_time.to_string(),
                rule: "must be a finite number".into(),
            });
        }
        let (s, origin) = source.load(&overrides.as_set_arguments())?;
        let rig = Rig::from_scenario(&s).map_err(|e| FmuError::Rig { origin, message: e.to_string() })?;
        let current_limit = match s.mode {
            Mode::Active => Some(s.actuator.bias_current),
            Mode::Passive => None,
        };
        Ok(Session {
            steps_per_period: rig.steps_per_period(),
            rig,
            dt_plant: s.timing.dt_plant,
            steps: 0,
            start_time,
            current_limit,
            overrides,
            last_contact_force: 0.0,
        })
    }

    /// The outputs at the current state, with `contact_force` [N] as given.
    pub fn outputs(&mut self, contact_force: f64) -> Outputs {
        let frame = self.rig.sensor_frame(self.steps / self.steps_per_period);
        Outputs {
            rotor_x: frame.rotor_x,
            rotor_y: frame.rotor_y,
            ring_x: frame.ring_x,
            ring_y: frame.ring_y,
            encoder_angle: frame.encoder_angle,
            contact_force,
            largest_deflection: self.rig.largest_deflection(),
        }
    }

    /// The FMU's own time: start time + steps·ΔtS, never accumulated [s].
    pub fn time(&self) -> f64 {
        self.start_time + self.steps as f64 * self.dt_plant
    }

    /// One communication step from `t` [s] over `h` [s] with the currents [A] held from its
    /// start (zero-order hold, `rig.apply` then the plant steps, as `run_closed_loop` does per
    /// controller period). Fails before touching the plant if `t`, `h`, the parameters or the
    /// currents break their rules.
    ///
    /// A step shorter than half a plant step (a master's last step to its stop time, 5.3e-12 s
    /// in OMSimulator) takes no plant step: the state, the time and F_k stay as they were.
    pub fn step(&mut self, t: f64, h: f64, current: [f64; 2], now: Overrides) -> Result<Outputs, FmuError> {
        let n = if h > 0.0 && h < 0.5 * self.dt_plant { 0 } else { self.whole_steps(h)? };
        let own = self.time();
        if !(t - own).abs().le(&(TIME_TOLERANCE * own.abs().max(h))) {
            return Err(FmuError::Invalid {
                name: "currentCommunicationPoint",
                value: t.to_string(),
                rule: format!("must be the FMU's time {own} s (the end of the last step)"),
            });
        }
        if !self.overrides.same_as(&now) {
            let (name, value) = self
                .overrides
                .entries()
                .iter()
                .zip(now.entries())
                .find(|((_, a), (_, b))| a.to_bits() != b.to_bits())
                .map(|(_, (name, b))| (name, b))
                .expect("the values differ somewhere");
            return Err(FmuError::Invalid {
                name,
                value: value.to_string(),
                rule: "a fixed parameter: set it before exitInitializationMode (the rig is built from it there)".into(),
            });
        }
        if let Some(limit) = self.current_limit {
            for (name, value) in [("current_x", current[0]), ("current_y", current[1])] {
                if !(value.is_finite() && value.abs() <= limit) {
                    return Err(FmuError::Invalid {
                        name,
                        value: value.to_string(),
                        rule: format!("must be finite with |i| ≤ {limit} A (actuator.bias_current)"),
                    });
                }
            }
        }
        if n == 0 {
            return Ok(self.outputs(self.last_contact_force));
        }
        let k = self.steps / self.steps_per_period;
        self.rig.apply(&ActuatorCommand { k, current_x: current[0], current_y: current[1], phase: 0 });
        let step = self.rig.step_many(n).map_err(|e| FmuError::Step {
            t: self.start_time + self.rig.integrator().time(),
            message: e.to_string(),
        })?;
        self.steps += n;
        // The mean force over the steps taken, not over the h the master passed (which may be
        // a period off by rounding): over a controller period it is `rubsim run`'s F_k.
        let span = if n == self.steps_per_period { self.rig.dt_controller() } else { n as f64 * self.dt_plant };
        self.last_contact_force = step.contact_impulse / span;
        Ok(self.outputs(self.last_contact_force))
    }

    /// The number of plant steps in `h`, which must be a whole multiple of ΔtS and at most
    /// [`MAX_STEPS`] of them.
    fn whole_steps(&self, h: f64) -> Result<u64, FmuError> {
        if h.is_finite() && h / self.dt_plant > MAX_STEPS as f64 {
            return Err(FmuError::Invalid {
                name: "communicationStepSize",
                value: h.to_string(),
                rule: format!(
                    "must be at most {MAX_STEPS} plant steps ({} s at timing.dt_plant = {} s)",
                    MAX_STEPS as f64 * self.dt_plant,
                    self.dt_plant
                ),
            });
        }
        whole_steps(h, self.dt_plant).ok_or_else(|| FmuError::Invalid {
            name: "communicationStepSize",
            value: h.to_string(),
            rule: format!(
                "must be a whole multiple (≥ 1) of the plant step timing.dt_plant = {} s (h/ΔtS = {})",
                self.dt_plant,
                h / self.dt_plant
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NO_OVERRIDES: Overrides = Overrides {
        unbalance_force: f64::NAN,
        unbalance_t_on: f64::NAN,
        contact_mu: f64::NAN,
        ring_clearance: f64::NAN,
        speed_rpm: f64::NAN,
    };

    fn active() -> ScenarioSource {
        ScenarioSource::File(PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml")))
    }

    #[test]
    fn the_parameter_names_a_resource_a_file_or_is_text() {
        let res = Path::new("/r");
        assert_eq!(ScenarioSource::of("", res).unwrap(), ScenarioSource::File("/r/scenario.toml".into()));
        assert_eq!(ScenarioSource::of(" a/b.toml ", res).unwrap(), ScenarioSource::File("a/b.toml".into()));
        let text = ScenarioSource::of("mode = \"active\"", res).unwrap();
        assert_eq!(text, ScenarioSource::Text("mode = \"active\"".into()));
        // No resourcePath (NULL): the working directory's scenario.toml is not taken for it.
        let none = ScenarioSource::of("", Path::new("")).unwrap_err().to_string();
        assert!(none.starts_with("resourcePath = NULL: without it resources/scenario.toml"), "{none}");
        assert_eq!(ScenarioSource::of("a/b.toml", Path::new("")).unwrap(), ScenarioSource::File("a/b.toml".into()));
    }

    /// The active reference with the unbalance from t = 0: its rig, a session of it, the
    /// session's overrides and ΔtC [s].
    fn from_the_onset() -> (Rig, Session, Overrides, f64) {
        let ScenarioSource::File(path) = active() else { unreachable!("a file") };
        let s = Scenario::load(&path, &["unbalance.t_on=0.0".into()]).unwrap();
        let overrides = Overrides { unbalance_t_on: 0.0, ..NO_OVERRIDES };
        let session = Session::start(&active(), overrides, 0.0).unwrap();
        (Rig::from_scenario(&s).unwrap(), session, overrides, s.timing.dt_controller)
    }

    #[test]
    fn a_step_is_the_runs_periods_bit_for_bit() {
        // Two communication steps of one controller period each against rig.step_period.
        let (mut rig, mut session, overrides, dt) = from_the_onset();
        for (k, current) in [[0.0, 0.0], [0.5, -0.25]].into_iter().enumerate() {
            rig.apply(&ActuatorCommand { k: k as u64, current_x: current[0], current_y: current[1], phase: 0 });
            let period = rig.step_period().unwrap();
            let out = session.step(k as f64 * dt, dt, current, overrides).unwrap();
            let frame = rig.sensor_frame(k as u64 + 1);
            assert_eq!(out.rotor_x.to_bits(), frame.rotor_x.to_bits());
            assert_eq!(out.ring_y.to_bits(), frame.ring_y.to_bits());
            assert_eq!(out.encoder_angle.to_bits(), frame.encoder_angle.to_bits());
            assert_eq!(out.contact_force.to_bits(), (period.contact_impulse / dt).to_bits());
            assert_eq!(out.largest_deflection.to_bits(), rig.largest_deflection().to_bits());
        }
    }

    /// A master's h a rounding off ΔtC (FMPy's `next − time`) gives `rubsim run`'s F_k to the
    /// bit, and a last step shorter than ΔtS takes no plant step (issue 32, item 6).
    #[test]
    fn the_contact_force_is_over_the_steps_taken_and_a_short_last_step_takes_none() {
        let (mut rig, mut session, overrides, dt) = from_the_onset();
        let mut t = 0.0;
        let (mut forces, mut previous) = (0, 0.0);
        for k in 0..300u64 {
            rig.apply(&ActuatorCommand { k, ..Default::default() });
            let period = rig.step_period().unwrap();
            let next = (k + 1) as f64 * dt;
            let out = session.step(t, next - t, [0.0; 2], overrides).unwrap();
            assert_eq!(out.contact_force.to_bits(), (period.contact_impulse / dt).to_bits(), "k = {k}");
            forces += usize::from(out.contact_force > 0.0);
            (t, previous) = (next, out.contact_force);
        }
        assert!(forces > 0, "the rotor touched the ring in 30 ms");
        let before = session.time();
        let last = session.step(t, 5.3e-12, [0.0; 2], overrides).unwrap();
        assert_eq!(session.time().to_bits(), before.to_bits());
        assert_eq!(last.contact_force.to_bits(), previous.to_bits(), "F_k held over a step of no plant step");
    }

    #[test]
    fn bad_steps_currents_and_times_name_the_value_and_the_rule() {
        let mut session = Session::start(&active(), NO_OVERRIDES, 0.0).unwrap();
        let e = session.step(0.0, 1.5e-5, [0.0; 2], NO_OVERRIDES).unwrap_err().to_string();
        assert!(e.starts_with("communicationStepSize = 0.000015: must be a whole multiple"), "{e}");
        // A step of 1e300 s counted 2⁶⁴ − 1 plant steps and never returned (issue 31, item 9).
        let e = session.step(0.0, 1e300, [0.0; 2], NO_OVERRIDES).unwrap_err().to_string();
        assert!(e.contains("communicationStepSize = ") && e.contains("must be at most 10000000 plant steps"), "{e}");
        let e = session.step(0.0, 1e-4, [1.5, 0.0], NO_OVERRIDES).unwrap_err().to_string();
        assert_eq!(e, "current_x = 1.5: must be finite with |i| ≤ 1 A (actuator.bias_current)");
        let e = session.step(1e-4, 1e-4, [0.0; 2], NO_OVERRIDES).unwrap_err().to_string();
        assert!(e.starts_with("currentCommunicationPoint = 0.0001: must be the FMU's time 0 s"), "{e}");
        let changed = Overrides { contact_mu: 0.1, ..NO_OVERRIDES };
        let e = session.step(0.0, 1e-4, [0.0; 2], changed).unwrap_err().to_string();
        assert!(e.starts_with("contact.mu = 0.1: a fixed parameter"), "{e}");
        // A step of one ΔtS is allowed, and time is counted in plant steps.
        session.step(0.0, 1e-5, [0.0; 2], NO_OVERRIDES).unwrap();
        assert_eq!(session.time(), 1e-5);
    }

    #[test]
    fn a_bad_override_or_scenario_names_the_key() {
        let e = Session::start(&active(), Overrides { contact_mu: -1.0, ..NO_OVERRIDES }, 0.0).unwrap_err();
        assert!(e.to_string().contains("`contact.mu` = -1"), "{e}");
        let text = ScenarioSource::Text("mode = \"active\"\n[ring]\nclearance = -1.0\n".into());
        let e = Session::start(&text, NO_OVERRIDES, 0.0).unwrap_err();
        assert!(e.to_string().contains("`ring.clearance` = -1"), "{e}");
        let missing = ScenarioSource::File("/nonexistent/x.toml".into());
        let e = Session::start(&missing, NO_OVERRIDES, 0.0).unwrap_err();
        assert!(e.to_string().contains("cannot read scenario `/nonexistent/x.toml`"), "{e}");
    }
}
