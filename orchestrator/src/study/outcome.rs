//! How a study's point ended (`outcome.json` beside its run, gathered into `study.json`), and
//! the cells of a study's table.

use std::path::PathBuf;

use plant::metrics::RunMetrics;
use serde::{Deserialize, Serialize};

/// How a point ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Every period ran.
    Complete,
    /// The run stopped with an error.
    Failed,
}

/// A finished point as recorded beside its run (`outcome.json`) and gathered into `study.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The point's index in the study.
    pub index: usize,
    /// Complete or failed.
    pub status: Status,
    /// Why it failed.
    pub error: Option<String>,
    /// Its run's wall time [s] (not in the table: it differs between runs).
    pub wall_s: f64,
    /// The ring's travel per axis [m] (the paper's travel criterion).
    pub travel: f64,
    /// Its run directory.
    pub dir: PathBuf,
    /// The run's metrics (none for a failed run: a partial run is not comparable).
    pub metrics: Option<RunMetrics>,
}

/// One cell of the table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Not applicable, or unknown.
    Empty,
    /// A number.
    Number(f64),
    /// A flag.
    Bool(bool),
    /// Text.
    Text(String),
}

impl Cell {
    /// The number, if it is one.
    pub fn number(&self) -> Option<f64> {
        match self {
            Cell::Number(x) => Some(*x),
            _ => None,
        }
    }

    pub(super) fn csv(&self) -> String {
        match self {
            Cell::Empty => String::new(),
            Cell::Number(x) => x.to_string(),
            Cell::Bool(b) => b.to_string(),
            Cell::Text(t) if t.contains([',', '"', '\n']) => format!("\"{}\"", t.replace('"', "\"\"")),
            Cell::Text(t) => t.clone(),
        }
    }
}
