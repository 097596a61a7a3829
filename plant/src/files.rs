//! Writing a file of a run or a study: created or truncated, never through a symbolic link, so
//! that a link planted in an output directory cannot redirect what is written out of it.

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
