//! Names of the temporary files perinet writes beside an output before
//! renaming it into place: `.NAME.PID-N.EXT`, unique to a process and a
//! write, so that no other writer (another run, a planted file) shares it.
//! [`crate::io::output::write_atomic`] and [`crate::io::viz::write_png_atomic`]
//! make them; [`is_temporary`] tells them apart from a user's files.

use std::path::{Path, PathBuf};

/// A temporary name for writing `path` that no other writer uses:
/// `.NAME.PID-N.EXT` beside it (EXT `tmp`, or `tmp.png` for a PNG whose
/// encoder picks the format by extension), N counting this process's
/// temporaries.
pub fn temporary_beside(path: &Path, ext: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".{}-{n}.{ext}", std::process::id()));
    path.with_file_name(name)
}

/// Whether `name` is a name [`temporary_beside`] makes (EXT `tmp` or
/// `tmp.png`).
pub fn is_temporary(name: &str) -> bool {
    let rest = name.strip_prefix('.').and_then(|r| {
        r.strip_suffix(".tmp.png")
            .or_else(|| r.strip_suffix(".tmp"))
    });
    let Some(rest) = rest else {
        return false;
    };
    let Some((_, tag)) = rest.rsplit_once('.') else {
        return false;
    };
    let Some((pid, n)) = tag.split_once('-') else {
        return false;
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    digits(pid) && digits(n)
}
