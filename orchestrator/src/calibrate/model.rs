//! The model being calibrated: a scenario file, its fixed overrides and the fitted keys
//! (docs/calibration.md "Fitted keys"). One evaluation is one in-process run of the scenario with
//! the candidate's values, kept in memory up to the last sample the discrepancy needs.

use std::path::PathBuf;

use controller::ControllerState;
use plant::closed_loop::run_closed_loop;
use plant::link::{passive, Computed};
use plant::rig::{Rig, RigParameters};
use plant::scenario::Scenario;
use plant::timestepping::Decompositions;

/// The fitted key that is no scenario key: a delay of every measured channel behind the plant,
/// y_measured(t) = y(t − delay) [s].
pub const DELAY_KEY: &str = "sensor.delay";

/// One fitted key and its search range.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Fit {
    /// A `--set` key of the scenario, or [`DELAY_KEY`].
    pub key: String,
    /// Lower end of the range.
    pub low: f64,
    /// Upper end of the range.
    pub high: f64,
    /// Searched in the logarithm (the range spans a decade or more, or `:log` was given).
    pub log: bool,
}

impl Fit {
    /// `KEY=LO..HI`, optionally followed by `:log` or `:lin`; without either, a positive range
    /// spanning a decade or more is searched in the logarithm.
    pub fn parse(arg: &str) -> Result<Self, String> {
        let rule = "must be KEY=LO..HI[:log|:lin] with finite LO < HI";
        let invalid = |why: &str| format!("--fit {arg:?}: {why}");
        let (key, range) = arg.split_once('=').ok_or_else(|| invalid(rule))?;
        let (range, scale) = match range.rsplit_once(':') {
            Some((r, s)) => (r, Some(s)),
            None => (range, None),
        };
        let (low, high) = range.split_once("..").ok_or_else(|| invalid(rule))?;
        let number = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        let (Some(low), Some(high)) = (number(low), number(high)) else { return Err(invalid(rule)) };
        let key = key.trim();
        if key.is_empty() || low >= high {
            return Err(invalid(rule));
        }
        if key.starts_with("timing.") {
            return Err(invalid("the time grid (timing.*) is the measured run's and the model's, not a fitted key"));
        }
        let log = match scale {
            Some("log") if low > 0.0 => true,
            Some("log") => return Err(invalid("a :log range must have LO > 0")),
            Some("lin") => false,
            Some(other) => return Err(invalid(&format!("the scale {other:?} must be log or lin"))),
            None => low > 0.0 && high / low >= 10.0,
        };
        if key == DELAY_KEY && low < 0.0 {
            return Err(invalid("a sensor delay must be ≥ 0 s"));
        }
        Ok(Self { key: key.into(), low, high, log })
    }

    /// The value at coordinate `u` ∈ [0, 1] of the range.
    pub fn value(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            self.low * (self.high / self.low).powf(u)
        } else {
            self.low + (self.high - self.low) * u
        }
    }

    /// The coordinate of `value` in the range.
    pub fn coordinate(&self, value: f64) -> f64 {
        if self.log {
            (value / self.low).ln() / (self.high / self.low).ln()
        } else {
            (value - self.low) / (self.high - self.low)
        }
    }

    /// d value / d u at `u`: turns a standard deviation of the coordinate into one of the value.
    pub fn slope(&self, u: f64) -> f64 {
        if self.log {
            self.value(u) * (self.high / self.low).ln()
        } else {
            self.high - self.low
        }
    }
}

/// What the discrepancy needs of a simulated run: per period k, the rotor and ring positions,
/// the encoder angle and F_k.
#[derive(Debug, Clone, Default)]
pub struct Simulated {
    /// [rotor x, rotor y, ring x, ring y, encoder, F_k] at each t_k, k = 0, 1, …
    pub samples: Vec<[f64; 6]>,
}

/// The scenario and its fitted keys.
#[derive(Debug)]
pub struct Model {
    /// The scenario file.
    pub scenario: PathBuf,
    /// `--set` overrides applied before the fitted values.
    pub overrides: Vec<String>,
    /// The fitted keys, in the order given.
    pub fits: Vec<Fit>,
    /// ΔtC of the scenario [s].
    pub dt_controller: f64,
    /// The scenario file's text, read once.
    text: String,
    decompositions: Decompositions,
}

impl Model {
    /// The model of `scenario` with `overrides`; checks that every fitted key is one the
    /// scenario takes at both ends of its range.
    pub fn new(scenario: PathBuf, overrides: Vec<String>, fits: Vec<Fit>) -> Result<Self, String> {
        for (i, f) in fits.iter().enumerate() {
            if fits[..i].iter().any(|g| g.key == f.key) {
                return Err(format!("--fit {}: the key is fitted twice", f.key));
            }
        }
        let text = plant::files::read_text(&scenario).map_err(|e| format!("{}: {e}", scenario.display()))?;
        let model =
            Self { scenario, overrides, fits, dt_controller: 0.0, text, decompositions: Decompositions::default() };
        let s = model.scenario_at(&vec![0.5; model.fits.len()]).map_err(|e| e.to_string())?;
        for (i, f) in model.fits.iter().enumerate() {
            for end in [0.0, 1.0] {
                let mut u = vec![0.5; model.fits.len()];
                u[i] = end;
                model.scenario_at(&u).map_err(|e| format!("--fit {}: at {}: {e}", f.key, f.value(end)))?;
            }
        }
        Ok(Self { dt_controller: s.timing.dt_controller, ..model })
    }

    /// The `--set` arguments at coordinates `u`: the fixed overrides, then each fitted scenario
    /// key at its value (every bit kept).
    pub fn overrides_at(&self, u: &[f64]) -> Vec<String> {
        let mut all = self.overrides.clone();
        all.extend(
            self.fits
                .iter()
                .zip(u)
                .filter(|(f, _)| f.key != DELAY_KEY)
                .map(|(f, &u)| format!("{}={:?}", f.key, f.value(u))),
        );
        all
    }

    /// The scenario at coordinates `u`, loaded and checked.
    pub fn scenario_at(&self, u: &[f64]) -> Result<Scenario, crate::setup::LoadError> {
        crate::setup::load_text(&self.text, &self.scenario.display().to_string(), &self.overrides_at(u))
    }

    /// CRC-32 of the scenario file's text, as read for every run.
    pub fn scenario_crc(&self) -> String {
        format!("{:08x}", crc32fast::hash(self.text.as_bytes()))
    }

    /// The sensor delay at `u` [s] (0 unless fitted).
    pub fn delay_at(&self, u: &[f64]) -> f64 {
        self.fits.iter().zip(u).find(|(f, _)| f.key == DELAY_KEY).map_or(0.0, |(f, &u)| f.value(u))
    }

    /// Runs the scenario at `u` in process for `periods` periods (at most the scenario's).
    pub fn simulate(&self, u: &[f64], periods: u64) -> Result<Simulated, String> {
        let s = self.scenario_at(u).map_err(|e| e.to_string())?;
        let periods = periods.min(s.periods());
        let mut rig =
            Rig::with_decompositions(&RigParameters::of(&s), &self.decompositions).map_err(|e| e.to_string())?;
        let mut out = Simulated { samples: Vec::with_capacity(periods as usize) };
        let mut keep = |x: &plant::closed_loop::Sample| {
            let f = &x.frame;
            out.samples.push([f.rotor_x, f.rotor_y, f.ring_x, f.ring_y, f.encoder_angle, x.contact_force]);
            Ok(())
        };
        match crate::setup::controller_config(&s).map_err(|e| e.to_string())? {
            Some(config) => {
                let mut state = ControllerState::default();
                let mut law = Computed::new(move |frame: &protocol::SensorFrame| {
                    let (next, command, _) = config.step(&state, frame);
                    state = next;
                    command
                });
                run_closed_loop(&mut rig, periods, &mut law, &mut keep).map_err(|e| e.to_string())?;
            }
            None => run_closed_loop(&mut rig, periods, &mut passive(), &mut keep).map_err(|e| e.to_string())?,
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_is_parsed_with_its_scale_and_maps_its_range() {
        let f = Fit::parse("damping.ratio=0.001..0.1").unwrap();
        assert!(f.log, "two decades: logarithmic");
        assert!((f.value(0.5) - 0.01).abs() < 1e-15);
        assert!((f.coordinate(f.value(0.3)) - 0.3).abs() < 1e-12);
        let f = Fit::parse("contact.mu=0.1..0.5").unwrap();
        assert!(!f.log);
        assert_eq!(f.value(0.25), 0.2);
        assert!(Fit::parse("unbalance.phase=-1..1:log").unwrap_err().contains("LO > 0"));
        assert!(Fit::parse("contact.mu=0.5..0.1").unwrap_err().contains("LO < HI"));
        assert!(Fit::parse("contact.mu=0.1").unwrap_err().contains("KEY=LO..HI"));
        assert!(Fit::parse("contact.mu=0.1..inf").is_err());
        assert!(Fit::parse("sensor.delay=-1e-4..1e-4").unwrap_err().contains("≥ 0"));
        assert!(Fit::parse(" sensor.delay=-1e-4..1e-4").unwrap_err().contains("≥ 0"));
        assert!(Fit::parse("timing.t_end=1..2").unwrap_err().contains("timing.*"));
    }
}
