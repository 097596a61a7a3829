//! Reading a text input, and writing a file of a run or a study: an input must be a regular file
//! of bounded size; an output is created or truncated, never through a symbolic link (a link
//! planted in an output directory cannot redirect what is written out of it), and never in the
//! place of an input, a record or a device (`check_output_file`, `check_output_dir`).

use std::fs::File;
use std::io::Write;
use std::path::Path;

use serde::Serialize;

/// Creates (or truncates) `path` for writing, refusing to follow a symbolic link; the error
/// names the path.
pub fn create_file(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(path)
        .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

/// Writes `bytes` to a new or truncated file, never through a symbolic link.
pub fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    create_file(path)?.write_all(bytes)
}

/// Writes `value` as pretty JSON with a final newline, never through a symbolic link.
pub fn write_json(path: &Path, value: &impl Serialize) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    write_file(path, (text + "\n").as_bytes())
}

/// The largest text input read: a scenario, a study file [bytes] (16 MiB).
pub const MAX_TEXT_INPUT: u64 = 16 << 20;

/// Opens a file to read that must be a regular file: opening a FIFO blocks (signals included)
/// until a writer comes, and a device such as /dev/zero never ends. The error does not name
/// the path: its caller does.
pub fn open_regular(path: &Path) -> std::io::Result<File> {
    let metadata = std::fs::metadata(path)?;
    if !metadata.is_file() {
        let what = if metadata.is_dir() { "a directory" } else { "not a regular file (a device, a FIFO or a socket)" };
        return Err(std::io::Error::other(format!("is {what}; give a file")));
    }
    File::open(path)
}

/// Reads a record of a run or a study whole (a summary, `study.json`, which grows with the
/// study): a regular file ([`open_regular`]) of any size.
pub fn read_regular(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    open_regular(path)?.read_to_string(&mut text)?;
    Ok(text)
}

/// Reads a text input whole: a regular file ([`open_regular`]) of at most [`MAX_TEXT_INPUT`]
/// bytes.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let named = |message: String| std::io::Error::other(message);
    let mut text = String::new();
    open_regular(path)?.take(MAX_TEXT_INPUT + 1).read_to_string(&mut text)?;
    if text.len() as u64 > MAX_TEXT_INPUT {
        return Err(named(format!("is larger than {} MiB; a text input is at most that", MAX_TEXT_INPUT >> 20)));
    }
    Ok(text)
}

/// The files a run or a study records (docs/protocol.md "Run directories"): no output of
/// another command may take their place.
pub const RECORDS: [&str; 13] = [
    "sync.log",
    "timeseries.csv",
    "summary.json",
    "scenario.toml",
    "controller.toml",
    "plant.log",
    "controller.log",
    "realtime.csv",
    "outcome.json",
    "point.json",
    "study.json",
    "study.csv",
    "plan.json",
];

/// Why an output path is refused (bad input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the command's inputs.
    #[error("{flag} {path}: is an input of this command ({input}); write elsewhere")]
    Input {
        /// The flag that names it.
        flag: String,
        /// The path given.
        path: String,
        /// The input it is, or lies in.
        input: String,
    },
    /// The output would replace a record of a run or a study.
    #[error("{flag} {path}: is the `{name}` of a run or a study; write elsewhere")]
    Record {
        /// The flag that names it.
        flag: String,
        /// The path given.
        path: String,
        /// The record's name.
        name: String,
    },
    /// The output is a symbolic link (outputs are never written through one).
    #[error("{flag} {path}: is a symbolic link; an output is never written through one")]
    Link {
        /// The flag that names it.
        flag: String,
        /// The path given.
        path: String,
    },
    /// The output exists and is not a regular file.
    #[error("{flag} {path}: is not a regular file (a directory, a device, a FIFO or a socket)")]
    NotAFile {
        /// The flag that names it.
        flag: String,
        /// The path given.
        path: String,
    },
}

/// Whether `a` and `b` name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// `path` made absolute and resolved as far as it exists (a new file's directory exists).
fn resolved(path: &Path) -> std::path::PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    match (path.parent().filter(|p| !p.as_os_str().is_empty()), path.file_name()) {
        (Some(dir), Some(name)) => resolved(dir).join(name),
        (None, Some(name)) => std::env::current_dir().unwrap_or_default().join(name),
        _ => path.to_path_buf(),
    }
}

/// The one rule for an output file named by `flag`: a new file, or an existing regular file
/// that is neither one of the command's `inputs` (files, or directories it reads) nor a record
/// of a run or a study ([`RECORDS`]) beside one.
pub fn check_output_file(flag: &str, path: &Path, inputs: &[&Path]) -> Result<(), OutputError> {
    let (flag, shown) = (flag.to_string(), path.display().to_string());
    if let Ok(m) = std::fs::symlink_metadata(path) {
        if m.file_type().is_symlink() {
            return Err(OutputError::Link { flag, path: shown });
        }
        if !m.is_file() {
            return Err(OutputError::NotAFile { flag, path: shown });
        }
    }
    let target = resolved(path);
    for input in inputs {
        if same_file(path, input) || target == resolved(input) {
            return Err(OutputError::Input { flag, path: shown, input: input.display().to_string() });
        }
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let beside_a_run = || {
        ["summary.json", "sync.log", "study.json"].iter().any(|r| target.parent().is_some_and(|d| d.join(r).is_file()))
    };
    if RECORDS.contains(&name) && (path.exists() || beside_a_run()) {
        return Err(OutputError::Record { flag, path: shown, name: name.into() });
    }
    Ok(())
}

/// The one rule for an output directory named by `flag`: not one of the `inputs` directories,
/// inside one, or holding one.
pub fn check_output_dir(flag: &str, path: &Path, inputs: &[&Path]) -> Result<(), OutputError> {
    let target = resolved(path);
    for input in inputs {
        let input_dir = resolved(input);
        if target.starts_with(&input_dir) || input_dir.starts_with(&target) {
            return Err(OutputError::Input {
                flag: flag.into(),
                path: path.display().to_string(),
                input: input.display().to_string(),
            });
        }
    }
    Ok(())
}
