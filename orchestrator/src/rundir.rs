//! A run directory, claimed for one run (docs/protocol.md "Run directories"): locked so that a
//! second run into it is refused and names the holder; an existing run is replaced only when
//! asked (`--force`), and its entries are removed without following a link out of it.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// The lock file inside a run directory; it stays there after the run.
pub const LOCK_FILE: &str = ".rubsim.lock";

/// Why a directory cannot take the run (bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// The path is there but is not a directory.
    #[error("--out {dir}: is not a directory")]
    NotADirectory {
        /// The path given.
        dir: String,
    },
    /// The directory or its lock file cannot be created or opened.
    #[error("--out {dir}: {message}")]
    Unusable {
        /// The path given.
        dir: String,
        /// What the file system said.
        message: String,
    },
    /// Another run holds the directory.
    #[error("--out {dir}: in use by the run of process {holder}; wait for it or choose another directory")]
    InUse {
        /// The path given.
        dir: String,
        /// The holder's process id, as it wrote it.
        holder: String,
    },
    /// The file system refuses the lock itself (flock(2) unsupported, no locks left): not a
    /// holder, so it is not reported as one.
    #[error(
        "--out {dir}: cannot be locked: {message}; a run directory is locked with flock(2): \
         choose a directory on a file system that supports it"
    )]
    Unlockable {
        /// The path given.
        dir: String,
        /// What the file system said.
        message: String,
    },
    /// The directory holds an earlier run and `--force` was not given.
    #[error("--out {dir}: holds an earlier run ({entry} …); give --force to replace it")]
    NotEmpty {
        /// The path given.
        dir: String,
        /// One of its entries.
        entry: String,
    },
}

/// A claimed run directory; the claim ends when it is dropped.
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    _lock: File,
}

impl RunDir {
    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Locks `dir` for this process, creating it if missing, and writes the process id into the lock
/// file; a directory another process holds is refused and names it. The lock ends when the
/// returned file is closed.
pub fn lock(dir: &Path) -> Result<File, RunDirError> {
    let name = || dir.display().to_string();
    let unusable = |e: std::io::Error| RunDirError::Unusable { dir: name(), message: e.to_string() };
    if dir.exists() && !dir.is_dir() {
        return Err(RunDirError::NotADirectory { dir: name() });
    }
    std::fs::create_dir_all(dir).map_err(unusable)?;
    let mut lock = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(libc::O_NOFOLLOW)
        .open(dir.join(LOCK_FILE))
        .map_err(unusable)?;
    if let Err(e) = lock.try_lock() {
        return Err(refusal(dir, e, &mut lock));
    }
    lock.set_len(0).and_then(|_| lock.rewind()).map_err(unusable)?;
    writeln!(lock, "{}", std::process::id()).map_err(unusable)?;
    inherit(&lock).map_err(unusable)?;
    Ok(lock)
}

/// Why `try_lock` failed: another process holds the lock (named from the lock file), or the
/// file system refused to lock at all.
fn refusal(dir: &Path, e: std::fs::TryLockError, lock: &mut File) -> RunDirError {
    let dir = dir.display().to_string();
    match e {
        std::fs::TryLockError::WouldBlock => {
            let mut holder = String::new();
            let _ = lock.read_to_string(&mut holder);
            let holder = holder.trim();
            RunDirError::InUse { dir, holder: if holder.is_empty() { "?".into() } else { holder.into() } }
        }
        std::fs::TryLockError::Error(e) => RunDirError::Unlockable { dir, message: e.to_string() },
    }
}

/// Lets the processes a run starts inherit its lock (no close-on-exec): the lock is on the open
/// file, so the directory stays locked until the last process of the run has ended, even if
/// the orchestrator was killed before them.
fn inherit(lock: &File) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    // SAFETY: fcntl(2) F_SETFD on a descriptor we own changes only its close-on-exec flag.
    if unsafe { libc::fcntl(lock.as_raw_fd(), libc::F_SETFD, 0) } == -1 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// Removes `path`, a link itself rather than what it points to.
pub fn remove(path: &Path) -> std::io::Result<()> {
    match path.symlink_metadata() {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(path),
        Ok(_) => std::fs::remove_file(path),
    }
}

/// The entries of `dir` but its lock file, sorted.
pub fn entries(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().is_some_and(|n| n != LOCK_FILE))
        .collect();
    entries.sort();
    Ok(entries)
}

/// Claims `dir` for a run: creates it if missing, locks it, and if it holds an earlier run either
/// refuses (`force` false) or empties it (`force` true), removing links rather than what they
/// point to.
pub fn claim(dir: &Path, force: bool) -> Result<RunDir, RunDirError> {
    let name = || dir.display().to_string();
    let unusable = |e: std::io::Error| RunDirError::Unusable { dir: name(), message: e.to_string() };
    let lock = lock(dir)?;
    let entries = entries(dir).map_err(unusable)?;
    if let Some(first) = entries.first() {
        if !force {
            let entry = first.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
            return Err(RunDirError::NotEmpty { dir: name(), entry });
        }
        for entry in &entries {
            remove(entry).map_err(unusable)?;
        }
    }
    Ok(RunDir { path: dir.to_path_buf(), _lock: lock })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lock the file system refuses (ENOLCK, as on an NFS mount without lockd) says so; only a
    /// lock another open file holds is "in use", and names its holder.
    #[test]
    fn only_a_held_lock_is_reported_in_use() {
        let dir = std::env::temp_dir().join(format!("rubsim-rundir-{}", std::process::id()));
        let held = lock(&dir).unwrap();
        let refused = lock(&dir).unwrap_err();
        assert!(
            matches!(&refused, RunDirError::InUse { holder, .. } if *holder == std::process::id().to_string()),
            "{refused}"
        );
        let mut file = OpenOptions::new().read(true).write(true).open(dir.join(LOCK_FILE)).unwrap();
        let enolck = std::fs::TryLockError::Error(std::io::Error::from_raw_os_error(libc::ENOLCK));
        let unlockable = refusal(&dir, enolck, &mut file).to_string();
        assert!(unlockable.contains("cannot be locked: No locks available"), "{unlockable}");
        assert!(!unlockable.contains("in use"), "{unlockable}");
        drop(held);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
