//! The external processes `perinet validate` starts (LAMMPS, `mpirun`):
//! each runs with a time limit, after which it is killed with every
//! process it started, and its outputs are cleared before it runs and
//! required after, so that a program that writes nothing cannot pass on
//! an earlier run's files.

use crate::base::error::{Error, Result};
use std::path::Path;
use std::process::{Command, ExitStatus};
use std::time::{Duration, Instant};

/// Default of `perinet validate --timeout-s`: how long, in seconds, one
/// external process (a LAMMPS run, `mpirun`) may run before it is killed
/// (30 minutes; the longest case takes about a minute on an idle 2-core
/// machine).
pub const DEFAULT_TIMEOUT_S: u64 = 1800;

/// How often, in milliseconds, a running process is checked for its end.
const POLL_MS: u64 = 50;

/// Runs `cmd` to its end and returns its exit status, or, after `timeout`,
/// kills it and every process it started (found through `/proc`) and
/// fails naming `program` (what it is, for example `LAMMPS` or `mpirun`),
/// its executable `exe` and the timeout. A program that cannot be started
/// is an error naming both.
pub fn run_with_timeout(
    cmd: &mut Command,
    program: &str,
    exe: &Path,
    timeout: Duration,
) -> Result<ExitStatus> {
    let err = |message: String| Error::External {
        program: program.to_string(),
        message,
    };
    let mut child = cmd
        .spawn()
        .map_err(|e| err(format!("cannot start `{}`: {e}", exe.display())))?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Ok(status),
            Ok(None) => {}
            Err(e) => {
                kill_tree(child.id());
                let _ = child.wait();
                return Err(err(format!("waiting for `{}`: {e}", exe.display())));
            }
        }
        let elapsed = start.elapsed();
        if elapsed >= timeout {
            kill_tree(child.id());
            let _ = child.wait();
            return Err(err(format!(
                "`{}` did not finish within the timeout of {} s (--timeout-s): killed it and the processes it started",
                exe.display(),
                timeout.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(POLL_MS).min(timeout - elapsed));
    }
}

/// Removes the files `names` of `dir` that an earlier run left (a missing
/// one is fine), so that only the next run can provide them.
pub fn clear_outputs(dir: &Path, names: &[&str]) -> Result<()> {
    for n in names {
        let p = dir.join(n);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(&p, e)),
        }
    }
    Ok(())
}

/// Fails, naming the program, its executable and the file, when a run
/// that exited successfully did not write each of `names` in `dir` (as a
/// regular file).
pub fn expect_outputs(dir: &Path, names: &[&str], program: &str, exe: &Path) -> Result<()> {
    for n in names {
        let p = dir.join(n);
        if !std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
            return Err(Error::External {
                program: program.to_string(),
                message: format!(
                    "`{}` exited successfully but did not write {}",
                    exe.display(),
                    p.display()
                ),
            });
        }
    }
    Ok(())
}

/// `kill(2)`.
mod sys {
    extern "C" {
        fn kill(pid: i32, sig: i32) -> i32;
    }

    /// `SIGKILL`.
    pub const SIGKILL: i32 = 9;
    /// `SIGSTOP` (19 on every Linux architecture perinet builds on).
    pub const SIGSTOP: i32 = 19;

    /// Sends `sig` to the process `pid` (not to a group: `pid` > 0).
    pub fn signal(pid: u32, sig: i32) {
        if let Ok(p) = i32::try_from(pid) {
            if p > 0 {
                // SAFETY: kill(2) takes two integers and touches no memory
                // of this process.
                unsafe {
                    kill(p, sig);
                }
            }
        }
    }
}

/// `root` and its descendants, from the parent pids of `/proc/*/stat`.
fn process_tree(root: u32) -> Vec<u32> {
    let mut parents: Vec<(u32, u32)> = Vec::new();
    if let Ok(rd) = std::fs::read_dir("/proc") {
        for e in rd.flatten() {
            let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
                continue;
            };
            // `pid (comm) state ppid ...`: comm may hold spaces and `)`.
            let ppid = stat
                .rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok());
            if let Some(pp) = ppid {
                parents.push((pid, pp));
            }
        }
    }
    let mut tree = vec![root];
    let mut i = 0;
    while i < tree.len() {
        let p = tree[i];
        for &(c, pp) in &parents {
            if pp == p && !tree.contains(&c) {
                tree.push(c);
            }
        }
        i += 1;
    }
    tree
}

/// Kills `root` and every process it started: each is stopped first (a
/// stopped process starts no other), the tree looked up again until it
/// holds no new one, then all are killed.
fn kill_tree(root: u32) {
    let mut stopped: Vec<u32> = Vec::new();
    for _ in 0..16 {
        let new: Vec<u32> = process_tree(root)
            .into_iter()
            .filter(|p| !stopped.contains(p))
            .collect();
        if new.is_empty() {
            break;
        }
        for &p in &new {
            sys::signal(p, sys::SIGSTOP);
        }
        stopped.extend(new);
    }
    for &p in &stopped {
        sys::signal(p, sys::SIGKILL);
    }
}
