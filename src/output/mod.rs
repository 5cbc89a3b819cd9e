//! Writers of output files. Every file is written to `NAME.tmp` and renamed
//! into place, so a reader never sees a half-written file and a failed run
//! leaves the previous version (or nothing) behind.

mod network_files;
mod preview;
pub mod run_files;

pub use network_files::{write_fibers_vtk, write_nodes_csv, write_stats_json};
pub use preview::write_preview_png;

use crate::error::{Error, Result};
use crate::network::Network;
use std::io::Write;
use std::path::Path;

/// Writes `path` atomically: `fill` writes into a buffered temporary file
/// beside it, which is then renamed to `path`.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = tmp_path(path);
    let res = (|| {
        let f = std::fs::File::create(&tmp)?;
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

/// The temporary name used while `path` is written.
pub fn tmp_path(path: &Path) -> std::path::PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Creates the output directory (and its parents).
pub fn create_out_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// Writes everything `perinet generate` produces into `dir`: `nodes.csv`,
/// `fibers.vtk`, `stats.json`, `preview.png`.
pub fn write_network(dir: &Path, net: &Network) -> Result<()> {
    create_out_dir(dir)?;
    write_nodes_csv(&dir.join("nodes.csv"), net)?;
    write_fibers_vtk(&dir.join("fibers.vtk"), net)?;
    write_stats_json(&dir.join("stats.json"), net)?;
    write_preview_png(&dir.join("preview.png"), net)?;
    Ok(())
}
