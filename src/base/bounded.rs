//! Bounded reading of input files: a scene (and its `extends` bases) or a
//! LAMMPS text file (data file, dump) must be a regular file no larger
//! than a bound, so that `perinet run /dev/zero` or a mistaken path to a
//! huge file is refused with a message naming it instead of read without
//! end.

use crate::base::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Largest scene file (and `extends` base) read: 64 MiB.
pub const MAX_SCENE_BYTES: u64 = 64 << 20;

/// Largest LAMMPS data file or dump read: 2 GiB.
pub const MAX_LAMMPS_BYTES: u64 = 2 << 30;

fn refused(path: &Path, message: String) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        error: std::io::Error::new(std::io::ErrorKind::InvalidInput, message),
    }
}

/// Reads the bytes of `path` (what it is: `what`, e.g. "a scene file"),
/// refusing anything but a regular file (after symbolic links) and files
/// of more than `max` bytes, before reading and while reading (a file that
/// grows).
pub fn read_bytes(path: &Path, what: &str, max: u64) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a device, pipe or socket)"
        };
        return Err(refused(
            path,
            format!("{kind}: {what} must be a regular file"),
        ));
    }
    let too_big = |n: u64| {
        refused(
            path,
            format!(
                "{n} bytes or more: {what} may have at most {max} bytes ({} MiB)",
                max >> 20
            ),
        )
    };
    if meta.len() > max {
        return Err(too_big(meta.len()));
    }
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut text = Vec::new();
    f.take(max + 1)
        .read_to_end(&mut text)
        .map_err(|e| Error::io(path, e))?;
    if text.len() as u64 > max {
        return Err(too_big(text.len() as u64));
    }
    Ok(text)
}

/// Reads the text of `path` as [`read_bytes`] does (the same refusals),
/// refusing text that is not UTF-8.
pub fn read_text(path: &Path, what: &str, max: u64) -> Result<String> {
    String::from_utf8(read_bytes(path, what, max)?).map_err(|_| {
        Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "stream did not contain valid UTF-8",
            ),
        )
    })
}

/// Physical memory, bytes (`MemTotal` of /proc/meminfo), where known.
pub fn total_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: u64 = text
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))?
        .trim()
        .strip_suffix("kB")?
        .trim()
        .parse()
        .ok()?;
    kb.checked_mul(1024)
}
