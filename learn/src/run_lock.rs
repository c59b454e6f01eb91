//! [`RunLock`]: one training process per run directory. Two processes resuming the same
//! checkpoint would interleave their curves and overwrite each other's checkpoints.

use std::fs::{self, OpenOptions};
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

use crate::error::{Fallible, FileOp, LearnError};

/// The lock file in a run directory, holding the training process's id.
pub const LOCK_FILE: &str = "train.lock";

/// The held lock of a run directory; dropping it releases the directory.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
}

impl RunLock {
    /// Takes `dir`'s lock. Refuses while a live process holds it; takes over a lock left by
    /// a process that has ended (killed runs leave theirs behind).
    pub fn take(dir: &Path) -> Fallible<Self> {
        let path = dir.join(LOCK_FILE);
        loop {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut file) => {
                    write!(file, "{}", std::process::id())
                        .map_err(LearnError::io(FileOp::Write, &path))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => {
                    let holder = fs::read_to_string(&path)
                        .ok()
                        .and_then(|t| t.trim().parse::<u32>().ok());
                    if let Some(pid) = holder.filter(|pid| alive(*pid)) {
                        return Err(LearnError::RunInUse {
                            dir: dir.to_path_buf(),
                            pid,
                        });
                    }
                    match fs::remove_file(&path) {
                        Ok(()) => {}
                        Err(e) if e.kind() == ErrorKind::NotFound => {}
                        Err(e) => return Err(LearnError::io(FileOp::Remove, &path)(e)),
                    }
                }
                Err(e) => return Err(LearnError::io(FileOp::Write, &path)(e)),
            }
        }
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // Nothing to do if it is already gone; a leftover is taken over by the next run.
        let _ = fs::remove_file(&self.path);
    }
}

/// Whether process `pid` is running (Linux: it has a `/proc` entry; elsewhere every lock
/// counts as left over).
fn alive(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_directory_has_one_trainer_at_a_time() {
        let dir = std::env::temp_dir().join(format!("pirate-run-lock-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let held = RunLock::take(&dir).unwrap();
        let err = RunLock::take(&dir).unwrap_err().to_string();
        assert!(
            err.contains("in use by training process") && err.contains(LOCK_FILE),
            "{err}"
        );
        drop(held);
        assert!(!dir.join(LOCK_FILE).exists(), "released");
        // A lock left by a process that has ended (no such pid) is taken over.
        fs::write(dir.join(LOCK_FILE), format!("{}", u32::MAX)).unwrap();
        let again = RunLock::take(&dir).unwrap();
        drop(again);
        fs::write(dir.join(LOCK_FILE), "garbage").unwrap();
        assert!(
            RunLock::take(&dir).is_ok(),
            "an unreadable lock is left over too"
        );
        fs::remove_dir_all(&dir).unwrap();
    }
}
