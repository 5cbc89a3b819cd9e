//! What `import-lammps` and `export-lammps` may write over. Before either
//! writes anything, every file it would write is checked:
//! - a file the command reads (the deck and its data files, the scene and
//!   its `[[lammps_data]]` files) is never written over, even with
//!   `--force`;
//! - an existing file is replaced only with `--force`, and only when it is
//!   perinet's own earlier output (its first line starts with one of the
//!   output's marks); a user's file, a symbolic link or anything but a
//!   regular file is never replaced.
//!
//! All problems are listed in one error naming each file.

use crate::base::error::{Error, Result};
use std::io::Read;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// A file a command would write.
#[derive(Clone, Debug)]
pub struct Output {
    /// Where it would be written.
    pub path: PathBuf,
    /// How perinet's own earlier version of it starts (any of these).
    pub marks: Vec<&'static str>,
}

/// A file a command reads.
#[derive(Clone, Debug)]
pub struct Input {
    /// Its path.
    pub path: PathBuf,
    /// What it is, e.g. "the deck".
    pub what: String,
}

/// Bytes of a file's start read to find its mark.
const MARK_BYTES: u64 = 512;

/// Whether two paths are one file (same device and inode, after symbolic
/// links); false when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// Whether the regular file at `path` starts with one of `marks`.
fn has_mark(path: &Path, marks: &[&str]) -> bool {
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut head = Vec::new();
    if f.take(MARK_BYTES).read_to_end(&mut head).is_err() {
        return false;
    }
    marks.iter().any(|m| head.starts_with(m.as_bytes()))
}

/// Checks that `outputs` may be written: none is one of `inputs`, and
/// each existing one is perinet's own and `force` is given. `flag` names
/// the option the outputs come from (`--out`) and `given` its value. The
/// error lists every file in the way.
pub fn check(
    outputs: &[Output],
    inputs: &[Input],
    force: bool,
    (flag, given): (&str, &Path),
) -> Result<()> {
    let mut hard = Vec::new();
    let mut soft = Vec::new();
    for o in outputs {
        let p = o.path.display();
        if let Some(i) = inputs.iter().find(|i| same_file(&o.path, &i.path)) {
            hard.push(format!(
                "{p} is {} ({}), which this command reads: it is never written over, even with --force; give another {flag}",
                i.what,
                i.path.display()
            ));
            continue;
        }
        let meta = match std::fs::symlink_metadata(&o.path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&o.path, e)),
        };
        if meta.file_type().is_symlink() {
            hard.push(format!(
                "{p} is a symbolic link: not replaced, even with --force; remove it or give another {flag}"
            ));
        } else if !meta.is_file() {
            hard.push(format!(
                "{p} exists and is not a regular file: give another {flag}"
            ));
        } else if !has_mark(&o.path, &o.marks) {
            hard.push(format!(
                "{p} exists and is not perinet's output (it does not start with `{}`): not replaced, even with --force; move it away or give another {flag}",
                o.marks.first().copied().unwrap_or("")
            ));
        } else if !force {
            soft.push(format!("{p} holds perinet's earlier output"));
        }
    }
    if hard.is_empty() && soft.is_empty() {
        return Ok(());
    }
    let tail = if hard.is_empty() {
        "\n(pass --force to replace perinet's own earlier outputs)"
    } else {
        ""
    };
    hard.append(&mut soft);
    Err(Error::invalid(
        flag,
        given.display(),
        format!("nothing was written:\n  - {}{tail}", hard.join("\n  - ")),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("perinet_replace_{tag}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn inputs_users_files_and_links_are_refused_own_files_need_force() {
        let d = dir("all");
        let out = |n: &str| Output {
            path: d.join(n),
            marks: vec!["# mine"],
        };
        std::fs::write(d.join("own"), "# mine\n").unwrap();
        std::fs::write(d.join("user"), "hand-written\n").unwrap();
        std::fs::write(d.join("deck"), "# mine too\n").unwrap();
        std::os::unix::fs::symlink(d.join("own"), d.join("link")).unwrap();
        let input = Input {
            path: d.join("deck"),
            what: "the deck".into(),
        };
        assert!(check(
            &[out("new")],
            std::slice::from_ref(&input),
            false,
            ("--out", &d)
        )
        .is_ok());
        let e = check(&[out("own")], &[], false, ("--out", &d))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("own holds perinet's") && e.contains("pass --force"),
            "{e}"
        );
        assert!(check(&[out("own")], &[], true, ("--out", &d)).is_ok());
        for name in ["user", "link", "deck"] {
            let e = check(
                &[out(name)],
                std::slice::from_ref(&input),
                true,
                ("--out", &d),
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains(name) && e.contains("even with --force"), "{e}");
            assert!(!e.contains("pass --force"), "{e}");
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}
