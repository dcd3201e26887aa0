//! A run owns its output folder: [`lock_out_dir`] takes an exclusive OS file lock on
//! `DIR/.fluidbed.lock` (holding the owner's process id) before anything in the folder is
//! touched, and a second run, report or benchmark pointed at the same folder is refused in one
//! line naming the owner, `--force` or not. Two writers in one folder otherwise mix their files
//! (issue 30: a summary from one run beside the probes of another, both exiting 0).
//!
//! The lock is the OS's (`flock` on Unix, `LockFileEx` on Windows, through `std::fs::File`):
//! it dies with its process, so a lock file left by a killed run (SIGKILL, a crash, a power
//! cut) holds nothing and the next run takes it over. The file is removed when the owner lets
//! go; a taker checks after locking that the path still names the file it locked, so a file
//! removed between its open and its lock is never mistaken for the live lock.

use crate::{Error, Result};
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The lock file's name inside an output folder (hidden; not an output, so `check_out_dir`
/// does not count it and `--force` leaves it to its owner).
pub const LOCK_FILE: &str = ".fluidbed.lock";

/// A held lock on an output folder; dropping it releases the lock and removes the lock file
/// (and the folder, when taking the lock created it and nothing else was written there).
#[derive(Debug)]
pub struct OutDirLock {
    file: Option<File>,
    path: PathBuf,
    dir: PathBuf,
    created_dir: bool,
}

impl OutDirLock {
    /// The folder this lock owns.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for OutDirLock {
    fn drop(&mut self) {
        // Removed while still locked, so no other process can be holding this same file: a
        // taker that opened it before the removal finds, after locking, that the path no longer
        // names its file and starts again.
        let _ = fs::remove_file(&self.path);
        drop(self.file.take());
        if self.created_dir {
            // A folder this lock created goes again when nothing was written there (a run
            // refused before its first output): empty, or holding only an empty snapshots/.
            let names: Vec<_> = fs::read_dir(&self.dir)
                .map(|d| d.flatten().map(|e| e.file_name()).collect())
                .unwrap_or_default();
            let snapshots = self.dir.join(super::SNAPSHOT_DIR);
            if names.is_empty()
                || (names.len() == 1
                    && names[0] == super::SNAPSHOT_DIR
                    && fs::remove_dir(&snapshots).is_ok())
            {
                let _ = fs::remove_dir(&self.dir);
            }
        }
    }
}

/// The process id written in a lock file, if it has one yet.
fn owner_of(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.seek(SeekFrom::Start(0)).ok()?;
    file.read_to_string(&mut text).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("pid = "))
        .and_then(|p| p.trim().parse().ok())
}

/// Whether `a` and `b` are the same file (the lock file still in place).
#[cfg(unix)]
fn same_file(a: &fs::Metadata, b: &fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(_: &fs::Metadata, _: &fs::Metadata) -> bool {
    true
}

/// Take the exclusive lock of output folder `dir` (created if missing) for `what` (a command
/// name, written in the lock file). Refused in one line naming the owner's pid when another
/// process holds it.
pub fn lock_out_dir(dir: &Path, what: &str) -> Result<OutDirLock> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Output(format!(
            "output path '{}' exists and is not a folder",
            dir.display()
        )));
    }
    let created_dir = !dir.exists();
    fs::create_dir_all(dir).map_err(|e| {
        Error::Output(format!(
            "cannot create output folder '{}': {e}",
            dir.display()
        ))
    })?;
    let path = dir.join(LOCK_FILE);
    let fail = |e: std::io::Error| Error::Output(format!("cannot lock '{}': {e}", path.display()));
    // A few tries: each lost race (the owner removed the file between our open and our lock)
    // starts over on the new file; more than a handful in a row means something else is wrong.
    for _ in 0..16 {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(fail)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                // The owner writes its pid right after locking: give it a moment.
                let mut owner = owner_of(&mut file);
                for _ in 0..20 {
                    if owner.is_some() {
                        break;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(10));
                    owner = owner_of(&mut file);
                }
                let owner = owner.map_or("an unknown process".to_string(), |p| format!("pid {p}"));
                return Err(Error::Output(format!(
                    "output folder '{}' is in use by another fluidbed process ({owner}, lock file {}): wait for it to end or choose another folder (--force does not take over a folder in use)",
                    dir.display(),
                    path.display()
                )));
            }
            Err(fs::TryLockError::Error(e)) => return Err(fail(e)),
        }
        let held = file.metadata().map_err(fail)?;
        match fs::metadata(&path) {
            Ok(now) if same_file(&held, &now) => {}
            // Removed (or replaced) by the owner we raced with: try the new one.
            _ => continue,
        }
        // A stale file from a dead owner holds its pid: replace it with ours.
        file.set_len(0).map_err(fail)?;
        file.seek(SeekFrom::Start(0)).map_err(fail)?;
        file.write_all(format!("pid = {}\ncommand = {what}\n", std::process::id()).as_bytes())
            .and_then(|()| file.flush())
            .map_err(fail)?;
        return Ok(OutDirLock {
            file: Some(file),
            path,
            dir: dir.to_path_buf(),
            created_dir,
        });
    }
    Err(Error::Output(format!(
        "cannot lock '{}': it kept being replaced while being locked",
        path.display()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_owner_and_a_released_one_is_taken() {
        let dir = super::super::temp_dir("lock");
        let first = lock_out_dir(&dir, "run").expect("a fresh folder locks");
        let text = fs::read_to_string(dir.join(LOCK_FILE)).unwrap();
        assert!(
            text.contains(&format!("pid = {}", std::process::id())),
            "{text}"
        );
        // The OS lock is per open file, so a second open in this process conflicts like
        // another process would.
        let e = lock_out_dir(&dir, "run").unwrap_err().to_string();
        assert!(
            e.contains(&format!("pid {}", std::process::id())) && e.contains("in use"),
            "{e}"
        );
        assert!(!e.contains('\n'));
        drop(first);
        assert!(
            !dir.exists(),
            "the folder the lock created and nothing else used"
        );
        // A stale lock file (its owner killed: the file stays, the OS lock went with it).
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join(LOCK_FILE), "pid = 999999999\n").unwrap();
        let taken = lock_out_dir(&dir, "run").expect("a stale lock is taken over");
        let text = fs::read_to_string(dir.join(LOCK_FILE)).unwrap();
        assert!(!text.contains("999999999"), "{text}");
        drop(taken);
        assert!(dir.is_dir(), "a folder that existed before stays");
        assert!(!dir.join(LOCK_FILE).exists());
        fs::remove_dir_all(&dir).unwrap();
    }
}
