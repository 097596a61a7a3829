//! A command's failure with its exit code: 2 for bad input (the message names the key or flag,
//! the value and the rule), 1 for a run or I/O that failed (what it recorded is kept).

use plant::scenario::ScenarioError;
use std::process::ExitCode;

use crate::setup::LoadError;
use crate::study::StudyError;

/// A failure with its exit code.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// Bad input: exit code 2.
    #[error("{0}")]
    Input(String),
    /// A run or an output failed: exit code 1.
    #[error(transparent)]
    Run(#[from] anyhow::Error),
}

impl Failure {
    /// The process's exit code.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            Failure::Input(_) => ExitCode::from(2),
            Failure::Run(_) => ExitCode::from(1),
        }
    }

    /// The message for standard error, every cause of a run failure included.
    pub fn message(&self) -> String {
        match self {
            Failure::Input(m) => m.clone(),
            Failure::Run(e) => format!("{e:#}"),
        }
    }

    /// Bad input of any error kind, as text.
    pub fn input(e: impl std::fmt::Display) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<LoadError> for Failure {
    fn from(e: LoadError) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<controller::ParameterError> for Failure {
    fn from(e: controller::ParameterError) -> Self {
        Failure::Input(e.to_string())
    }
}

impl From<StudyError> for Failure {
    /// A study's output that could not be written, or a signal, fails the run (1); anything
    /// else is the study file's or the shards' fault (2).
    fn from(e: StudyError) -> Self {
        match e {
            StudyError::Write { .. } | StudyError::Interrupted(_) => Failure::Run(e.into()),
            e => Failure::Input(e.to_string()),
        }
    }
}
