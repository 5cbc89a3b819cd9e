//! One process owns a run directory: [`DirLock`], an advisory lock
//! (`flock(2)` through [`std::fs::File::try_lock`]) on `DIR/.perinet.lock`,
//! taken by `run`, `--resume`, `export-lammps` and `validate` before they
//! look at or write anything in the directory. A second process is refused
//! at once, naming the holder the lock file records (pid and command).
//!
//! The lock file is never removed: removing it would let a process that
//! opened the old file and one that creates a new one both hold "the"
//! lock. The kernel releases the lock when its holder exits, killed or not,
//! so a lock is never stale.

use crate::base::error::{Error, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// Name of the lock file in a locked directory.
pub const LOCK_FILE: &str = ".perinet.lock";

/// `O_NOFOLLOW` (Linux, every architecture perinet builds on): opening a
/// symlink fails with `ELOOP` instead of following it.
pub(crate) const O_NOFOLLOW: i32 = 0o400000;

/// An exclusive lock on a directory, held until dropped (or the process
/// ends).
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock on `dir` (which must exist) for `what` (the command,
    /// as the refusal of a second process will name it), or refuses,
    /// naming the process that holds it. A symlink planted as the lock file
    /// is refused, not followed.
    pub fn acquire(dir: &Path, what: &str) -> Result<DirLock> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(O_NOFOLLOW)
            .open(&path)
            .map_err(|e| {
                // ELOOP: O_NOFOLLOW met a symlink.
                if e.raw_os_error() == Some(40) {
                    Error::Read {
                        path: path.clone(),
                        message: "is a symlink: perinet's lock file is never followed to another file (remove it)".into(),
                    }
                } else {
                    Error::io(&path, e)
                }
            })?;
        if !file.metadata().map_err(|e| Error::io(&path, e))?.is_file() {
            return Err(Error::Output(format!(
                "{}: the lock file is not a regular file",
                path.display()
            )));
        }
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let holder = holder_note(&file);
                let holder = if holder.is_empty() {
                    "another process (which has not recorded its pid)"
                } else {
                    holder.as_str()
                };
                return Err(Error::Busy {
                    path: dir.to_path_buf(),
                    holder: holder.to_string(),
                    lock: path,
                });
            }
            Err(TryLockError::Error(e)) => return Err(Error::io(&path, e)),
        }
        let note = format!("pid {} ({what})\n", std::process::id());
        let res = file
            .set_len(0)
            .and_then(|_| file.seek(SeekFrom::Start(0)))
            .and_then(|_| file.write_all(note.as_bytes()));
        res.map_err(|e| Error::io(&path, e))?;
        let lock = DirLock { file, path };
        lock.remove_stale_temporaries(dir)?;
        Ok(lock)
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Removes the temporary files ([`super::is_temporary`]) that writers
    /// killed before their rename left in `dir`: under the lock no other
    /// perinet process writes there. A symlink of that name is removed
    /// itself, never its target.
    fn remove_stale_temporaries(&self, dir: &Path) -> Result<()> {
        let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
        for e in entries {
            let e = e.map_err(|e| Error::io(dir, e))?;
            if super::is_temporary(&e.file_name().to_string_lossy()) {
                let p = e.path();
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        Ok(())
    }
}

/// The note of the process holding the lock `file` (`pid N (command)`):
/// the holder writes it just after taking the lock, so a note still empty
/// is read again for up to half a second.
fn holder_note(file: &File) -> String {
    let start = std::time::Instant::now();
    loop {
        let mut note = String::new();
        let mut f = file;
        let read = f
            .seek(SeekFrom::Start(0))
            .and_then(|_| f.take(512).read_to_string(&mut note));
        let note = note.trim().to_string();
        if !note.is_empty() || read.is_err() || start.elapsed().as_millis() >= 500 {
            return note;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Left empty: a directory's files do not depend on which process
        // last held it.
        let _ = self.file.set_len(0);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("perinet_lock_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_second_holder_is_refused_naming_the_first_until_it_drops() {
        let d = dir("second");
        let a = DirLock::acquire(&d, "first run").unwrap();
        let e = DirLock::acquire(&d, "second run").unwrap_err().to_string();
        assert!(
            e.contains("in use by pid") && e.contains("first run"),
            "{e}"
        );
        drop(a);
        let b = DirLock::acquire(&d, "second run").unwrap();
        assert!(b.path().ends_with(LOCK_FILE));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_symlinked_lock_file_is_refused_and_its_target_untouched() {
        let d = dir("symlink");
        let victim = d.join("victim");
        std::fs::write(&victim, "keep").unwrap();
        let sub = d.join("run");
        std::fs::create_dir(&sub).unwrap();
        std::os::unix::fs::symlink(&victim, sub.join(LOCK_FILE)).unwrap();
        let e = DirLock::acquire(&sub, "run").unwrap_err().to_string();
        assert!(e.contains("is a symlink"), "{e}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn taking_the_lock_removes_temporaries_only() {
        let d = dir("temporaries");
        std::fs::write(d.join(".checkpoint.bin.123-0.tmp"), "x").unwrap();
        std::fs::write(d.join(".frame_0001.png.9-2.tmp.png"), "x").unwrap();
        std::fs::write(d.join("checkpoint.bin.tmp"), "user").unwrap();
        std::fs::write(d.join(".notes.tmp"), "user").unwrap();
        let _l = DirLock::acquire(&d, "run").unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, [".notes.tmp", LOCK_FILE, "checkpoint.bin.tmp"]);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
