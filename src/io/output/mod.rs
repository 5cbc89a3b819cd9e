//! Writers of output files. Every file is written to a temporary file of a
//! name no other writer uses (`.NAME.PID-N.tmp`, created new: never an
//! existing file or a symlink) and renamed into place, so a reader never
//! sees a half-written file, a failed run leaves the previous version (or
//! nothing) behind, and nothing is written through a planted symlink.

pub mod lock;
mod network_files;
#[cfg(feature = "plot")]
mod preview;
pub mod run_files;
pub mod run_units;
pub mod series;

pub use network_files::{
    bond_type, write_fibers_vtk, write_network_data, write_nodes_csv, write_stats_json,
    BOND_TYPE_NAMES,
};
#[cfg(feature = "plot")]
pub use preview::write_preview_png;

use crate::base::error::{Error, Result};
use crate::model::network::Network;
use std::io::Write;
use std::path::Path;

/// Writes `path` atomically: `fill` writes into a buffered temporary file
/// beside it ([`tmp_path`], created new), which is then renamed to `path`
/// (replacing a symlink there, never writing through it).
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = tmp_path(path);
    let res = (|| {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        let mut w = std::io::BufWriter::new(f);
        fill(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// A temporary name for writing `path` that no other writer uses:
/// `.NAME.PID-N.tmp` beside it ([`crate::base::files::temporary_beside`]).
pub fn tmp_path(path: &Path) -> std::path::PathBuf {
    crate::base::files::temporary_beside(path, "tmp")
}

pub use crate::base::files::is_temporary;

/// FNV-1a 64 of `data`: the checksum closing a checkpoint, and the hash
/// of the appended outputs and input files it records.
pub fn fnv1a64(data: &[u8]) -> u64 {
    fnv1a64_more(FNV_OFFSET, data)
}

/// FNV-1a 64's offset basis (the hash of no bytes).
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a 64 of the bytes hashed to `h` followed by `data` (a running
/// hash: hashing `a` then `b` gives the hash of `a` and `b` together).
pub fn fnv1a64_more(mut h: u64, data: &[u8]) -> u64 {
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Creates the output directory (and its parents).
/// A path that exists and is not a directory (a regular file, a dangling
/// symlink) is refused naming what it is.
pub fn create_out_dir(dir: &Path) -> Result<()> {
    if let Ok(m) = std::fs::symlink_metadata(dir) {
        let what = if m.file_type().is_symlink() {
            match std::fs::metadata(dir) {
                Ok(t) if t.is_dir() => None,
                Ok(_) => Some("a symlink to something that is not a directory"),
                Err(_) => Some("a dangling symlink"),
            }
        } else if !m.is_dir() {
            Some("not a directory")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(Error::invalid(
                "--out",
                dir.display(),
                format!("is {what}: give a directory (it is created if missing)"),
            ));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// Writes everything `perinet generate` produces into `dir`: `nodes.csv`,
/// `fibers.vtk`, `stats.json`, `units.json` (of `nodes.csv`), `preview.png`
/// (the picture with the `plot` feature only).
pub fn write_network(dir: &Path, net: &Network) -> Result<()> {
    create_out_dir(dir)?;
    write_nodes_csv(&dir.join("nodes.csv"), net)?;
    write_fibers_vtk(&dir.join("fibers.vtk"), net)?;
    write_stats_json(&dir.join("stats.json"), net)?;
    run_units::write_network_units_json(dir)?;
    #[cfg(feature = "plot")]
    write_preview_png(&dir.join("preview.png"), net)?;
    Ok(())
}
