//! Why a study cannot run or be read: every case names the file, key, point or value.

/// Why a study cannot run or be read; every case names the file, key, point or value.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// An input (the study file, a shard's study.json) cannot be read: bad input.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the file system said.
        message: String,
    },
    /// A study's output cannot be written (a run failure, not bad input).
    #[error("cannot write {path}: {message}")]
    Write {
        /// The file or directory.
        path: String,
        /// What the file system said.
        message: String,
    },
    /// The study file is not valid TOML, or a key is unknown or of the wrong type.
    #[error("study `{path}`: `{key}`: {message}")]
    Spec {
        /// The study file.
        path: String,
        /// Dotted key, or `(syntax)`.
        key: String,
        /// The parser's message.
        message: String,
    },
    /// A value of the study file breaks a rule.
    #[error("study: `{key}` = {value}: {rule}")]
    Invalid {
        /// Dotted key in the study file.
        key: String,
        /// The value as text.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A point's scenario is refused.
    #[error("point {index} (base `{base}`{values}): {message}")]
    Point {
        /// The point's index.
        index: usize,
        /// Its base's label.
        base: String,
        /// Its varied values, `, key=value` each.
        values: String,
        /// The scenario's error.
        message: String,
    },
    /// The output directory holds something else, or is in use.
    #[error("--out {dir}: {message}")]
    OutDir {
        /// The directory.
        dir: String,
        /// What is wrong.
        message: String,
    },
    /// The output directory cannot be locked: not a directory, unusable, or another run's.
    #[error(transparent)]
    Locked(#[from] crate::rundir::RunDirError),
    /// A signal stopped the study; the interrupted points are rerun on a restart.
    #[error("the study was interrupted ({0}); run the same command again to resume")]
    Interrupted(String),
    /// Shards that do not form one study.
    #[error("merge: {0}")]
    Merge(String),
}

impl StudyError {
    /// The value `value` of `key` breaks `rule`.
    pub fn invalid(key: String, value: impl std::fmt::Display, rule: &str) -> Self {
        StudyError::Invalid { key, value: value.to_string(), rule: rule.into() }
    }
}
