//! The run directory: which files are a run's, the checks of a fresh
//! run's `--out`, and the clean-up before a resumed run goes on.

use super::{RunOptions, RUN_FILES};
use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use std::path::Path;

/// Whether `name` is one of the frames a run writes (`frame_NNNN.vtk`,
/// `.vtp` or `.vtu`).
fn is_frame_file(name: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|r| {
            [".vtk", ".vtp", ".vtu"]
                .iter()
                .find_map(|e| r.strip_suffix(e))
        })
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// Whether `name` is a run's frame series (`frames.vtk.series`, `.vtp`,
/// `.vtu`).
fn is_series_file(name: &str) -> bool {
    [
        "frames.vtk.series",
        "frames.vtp.series",
        "frames.vtu.series",
    ]
    .contains(&name)
}

/// The run outputs present in `dir` (names, sorted): [`RUN_FILES`], the
/// frames, their series and the scene's dump file `dump`.
fn run_outputs(dir: &Path, dump: &str) -> Result<Vec<String>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if RUN_FILES.contains(&name.as_str())
            || is_frame_file(&name)
            || is_series_file(&name)
            || name == dump
        {
            out.push(name);
        }
    }
    out.sort();
    Ok(out)
}

/// Checks `opts.out` for a fresh run before anything is written: not the
/// directory of the user's scene file, and no earlier run's outputs (its
/// dump named `dump`) unless `force` (which removes them, and only them).
pub(super) fn prepare_out_dir(opts: &RunOptions, dump: &str) -> Result<()> {
    let out = &opts.out;
    if let Some(file) = &opts.scene_file {
        let dir = file.parent().filter(|p| !p.as_os_str().is_empty());
        let dir = dir.unwrap_or(Path::new("."));
        if let (Ok(a), Ok(b)) = (std::fs::canonicalize(out), std::fs::canonicalize(dir)) {
            if a == b {
                return Err(Error::invalid(
                    "--out",
                    out.display(),
                    format!(
                        "is the directory of the scene file {}, which a run's scene.toml and outputs would overwrite or mix with: give another directory",
                        file.display()
                    ),
                ));
            }
        }
    }
    let found = run_outputs(out, dump)?;
    if found.is_empty() {
        return Ok(());
    }
    if !opts.force {
        return Err(Error::invalid(
            "--out",
            out.display(),
            format!(
                "holds the outputs of another run ({}): `--resume {}` continues it, `--force` replaces them (removing only these files)",
                found.join(", "),
                out.display()
            ),
        ));
    }
    // A scene.toml there may be the user's (an `extends` base, say): only
    // one that is perinet's own serialization of a scene is removed.
    let scene = out.join("scene.toml");
    if found.iter().any(|n| n == "scene.toml") && !is_run_scene(&scene) {
        return Err(Error::invalid(
            "--force",
            "true",
            format!(
                "{} is not a scene.toml a run wrote (perinet's serialization of a scene): not removing it; move it away or give another --out",
                scene.display()
            ),
        ));
    }
    for name in found {
        let p = out.join(name);
        std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
    }
    Ok(())
}

/// Whether the file is a `scene.toml` a run wrote: a valid scene whose text
/// is exactly what perinet serializes it to.
fn is_run_scene(path: &Path) -> bool {
    let Ok(text) = crate::input::scene::read_scene_text(path) else {
        return false;
    };
    Scene::from_toml_str(&text, &path.display().to_string(), &[])
        .ok()
        .and_then(|s| toml::to_string(&s).ok())
        .is_some_and(|t| t == text)
}

/// Before a resumed run goes on, removes what belongs to a later state than
/// the checkpoint's: `summary.json` (of an earlier invocation; a resumed run
/// killed before its end must not leave a "completed" beside it) and the
/// frames numbered from `frames_written` on (of a killed invocation past
/// the checkpoint), as `energy.csv` and the dump are truncated to it.
pub(super) fn clear_after_checkpoint(dir: &Path, frames_written: usize) -> Result<()> {
    // The dump is truncated, not removed: its name does not matter here.
    for name in run_outputs(dir, "")? {
        let stale = name == "summary.json"
            || (is_frame_file(&name)
                && name[6..name.len() - 4]
                    .parse::<usize>()
                    .map_or(true, |k| k >= frames_written));
        if stale {
            let p = dir.join(&name);
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    Ok(())
}
