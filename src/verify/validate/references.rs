//! Regenerating the committed LAMMPS references ([`update_references`]):
//! each case's deck exported or imported afresh and run by LAMMPS, its new
//! dump and log checked, then every committed file replaced at once.

use super::{bpm, case_names, lammps_version, process, read_thermo, run_lammps_in};
use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use crate::interop::lammps::read_dump;
use crate::io::output::write_atomic;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A committed file that [`update_references`] replaces: its new version
/// (in the work directory) and the committed path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Replacement {
    /// The new version, already checked.
    pub new: PathBuf,
    /// The committed file it replaces.
    pub committed: PathBuf,
}

/// Regenerates what is committed for every LAMMPS case under `root`, each
/// external process limited to `timeout`: the decks written by the
/// exporter (`in.lammps` whose first line is the exporter's, and its
/// `data.peri`) are exported again from `scene.toml` and the import cases
/// imported again from their deck, then LAMMPS (`lmp`) runs each deck in
/// `work/<case>/`, and its `dump.lammpstrj` and `log.lammps` replace
/// `validation/reference/<case>/` (the bpm cases: [`bpm::stage_references`]).
/// Hand-written decks are run as they are.
///
/// Nothing committed changes until every case has run and its new files
/// passed [`check_reference`] and [`check_log`]; then every file is copied
/// to a temporary beside the one it replaces and the temporaries are
/// renamed into place ([`replace_all`]). Returns the names of the cases
/// regenerated.
pub fn update_references(
    root: &Path,
    work: &Path,
    lmp: &Path,
    timeout: Duration,
) -> Result<Vec<String>> {
    let mut names = case_names(root)?;
    let mut staged = Vec::new();
    for name in &names {
        staged.extend(stage_case(root, work, lmp, name, timeout)?);
    }
    let (bpm_names, bpm_staged) = bpm::stage_references(root, work, lmp, timeout)?;
    names.extend(bpm_names);
    staged.extend(bpm_staged);
    replace_all(&staged)?;
    Ok(names)
}

/// Runs the LAMMPS case `name` for [`update_references`] in `work/<name>`
/// (its deck exported or imported afresh there first) and checks what it
/// wrote; returns the files to replace.
fn stage_case(
    root: &Path,
    work: &Path,
    lmp: &Path,
    name: &str,
    timeout: Duration,
) -> Result<Vec<Replacement>> {
    let dir = root.join("lammps_inputs").join(name);
    let case_work = work.join(name);
    std::fs::create_dir_all(&case_work).map_err(|e| Error::io(&case_work, e))?;
    let mut staged = Vec::new();
    let mut scene = case_scene(&dir, &case_work, &mut staged)?;
    super::deck::CaseSettings::of(&dir)?.apply(&mut scene);
    let sim = crate::sim::Simulation::from_scene(&scene)?;
    stage_deck(&dir, &case_work, &scene, &sim, &mut staged)?;
    let dump = run_lammps_in(lmp, &case_work, &scene, timeout)?;
    check_reference(&dump, &sim, &scene)?;
    let log = case_work.join("log.lammps");
    check_log(&log)?;
    let reference = root.join("validation/reference").join(name);
    staged.push(Replacement {
        new: dump,
        committed: reference.join("dump.lammpstrj"),
    });
    staged.push(Replacement {
        new: log,
        committed: reference.join("log.lammps"),
    });
    Ok(staged)
}

/// The scene of the LAMMPS case in `dir`: for an imported case its deck
/// imported afresh in `case_work/import` (the scene and data file staged),
/// else its `scene.toml`.
fn case_scene(dir: &Path, case_work: &Path, staged: &mut Vec<Replacement>) -> Result<Scene> {
    if !crate::interop::lammps::import::is_import_case(dir) {
        return Scene::from_file(&dir.join("scene.toml"), &[]);
    }
    let import = case_work.join("import");
    std::fs::create_dir_all(&import).map_err(|e| Error::io(&import, e))?;
    // An earlier update's import is this run's to replace.
    process::clear_outputs(&import, &["scene.toml", "scene.data"])?;
    crate::interop::lammps::import::import_file(
        &dir.join("in.lammps"),
        &import.join("scene.toml"),
        crate::interop::lammps::import::ImportOptions::default(),
    )?;
    for f in ["scene.toml", "scene.data"] {
        if import.join(f).exists() {
            staged.push(Replacement {
                new: import.join(f),
                committed: dir.join(f),
            });
        }
    }
    Scene::from_file(&import.join("scene.toml"), &[])
}

/// The deck and data file of the case in `dir`, in `case_work`: exported
/// afresh (and staged) when the committed deck is perinet's export, else
/// copied.
fn stage_deck(
    dir: &Path,
    case_work: &Path,
    scene: &Scene,
    sim: &crate::sim::Simulation,
    staged: &mut Vec<Replacement>,
) -> Result<()> {
    let deck_path = dir.join("in.lammps");
    let deck = std::fs::read_to_string(&deck_path).map_err(|e| Error::io(&deck_path, e))?;
    if deck.starts_with(crate::interop::lammps::export::EXPORT_MARK) {
        let ex = crate::interop::lammps::export(scene, sim, false)?;
        for (file, text) in [("in.lammps", &ex.deck), ("data.peri", &ex.data)] {
            write_atomic(&case_work.join(file), |w| {
                std::io::Write::write_all(w, text.as_bytes())
            })?;
            staged.push(Replacement {
                new: case_work.join(file),
                committed: dir.join(file),
            });
        }
    } else {
        for f in ["in.lammps", "data.peri"] {
            let src = dir.join(f);
            if src.exists() {
                std::fs::copy(&src, case_work.join(f)).map_err(|e| Error::io(&src, e))?;
            }
        }
    }
    Ok(())
}

/// Checks a new reference dump before it replaces the committed one: it
/// parses, every frame holds the scene's atoms (ids 1 to the node count),
/// and it has every step perinet's run of the scene dumps (its frames and
/// every `run.dump_every` steps: validation compares those). An error
/// names the dump and what is wrong.
pub fn check_reference(dump: &Path, sim: &crate::sim::Simulation, scene: &Scene) -> Result<()> {
    let bad = |message: String| Error::DataParse {
        path: dump.display().to_string(),
        message: format!("not a reference dump: {message}"),
    };
    let frames = read_dump(dump)?;
    let n = sim.model().len();
    for (step, f) in &frames {
        let id = f
            .column("id")
            .ok_or_else(|| bad(format!("step {step} has no `id` column")))?;
        let ids_ok = f.rows.len() == n
            && f.rows
                .iter()
                .enumerate()
                .all(|(i, r)| r[id] == (i + 1) as f64);
        if !ids_ok {
            return Err(bad(format!(
                "step {step} holds {} atoms, not the scene's {n} nodes with ids 1 to {n}",
                f.rows.len()
            )));
        }
    }
    if sim.adaptive() {
        return Err(bad(
            "the scene's run has an adaptive step: its dump steps cannot be checked".into(),
        ));
    }
    let total = crate::sim::schedule::total_steps(scene, sim.dt(), None)?;
    let mut expected = crate::sim::schedule::frame_steps(scene, sim.dt(), total);
    let every = scene.run.dump_every;
    if let Some(n) = total.checked_div(every) {
        // More steps than the dump has frames: some are missing (and they
        // are not listed, which could be more than memory holds).
        if n > frames.len() as u64 {
            return Err(bad(format!(
                "perinet dumps {n} steps (every {every} of {total}), the dump has {} frames",
                frames.len()
            )));
        }
        expected.extend((1..=n).map(|k| k * every));
    }
    let missing: Vec<u64> = expected
        .into_iter()
        .filter(|s| !frames.contains_key(s))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "{} of the steps perinet dumps are missing (first {:?})",
            missing.len(),
            &missing[..missing.len().min(5)]
        )));
    }
    Ok(())
}

/// Checks a new reference log before it replaces the committed one: it
/// names its LAMMPS version (a `LAMMPS (` line) and holds a thermo table.
pub fn check_log(log: &Path) -> Result<()> {
    let bad = |message: &str| Error::DataParse {
        path: log.display().to_string(),
        message: format!("not a LAMMPS log: {message}"),
    };
    if lammps_version(log) == "unknown" {
        return Err(bad("no `LAMMPS (version)` line"));
    }
    if read_thermo(log)?.is_empty() {
        return Err(bad("no thermo table (`Step ...` and its rows)"));
    }
    Ok(())
}

/// Replaces every committed file of `all` by its new version, or none:
/// each new version is first copied to a temporary beside the file it
/// replaces (created new), and only when every copy is written are they
/// renamed into place. A failed copy removes the temporaries; the error
/// names the file.
pub fn replace_all(all: &[Replacement]) -> Result<()> {
    let mut tmps: Vec<PathBuf> = Vec::new();
    let copied = (|| -> Result<()> {
        for r in all {
            if let Some(dir) = r.committed.parent() {
                std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            }
            let tmp = crate::io::output::tmp_path(&r.committed);
            let mut to = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
                .map_err(|e| Error::io(&tmp, e))?;
            tmps.push(tmp.clone());
            let mut from = std::fs::File::open(&r.new).map_err(|e| Error::io(&r.new, e))?;
            std::io::copy(&mut from, &mut to).map_err(|e| Error::io(&tmp, e))?;
            to.sync_all().map_err(|e| Error::io(&tmp, e))?;
        }
        Ok(())
    })();
    if let Err(e) = copied {
        for t in &tmps {
            let _ = std::fs::remove_file(t);
        }
        return Err(e);
    }
    for (k, (r, tmp)) in all.iter().zip(&tmps).enumerate() {
        if let Err(e) = std::fs::rename(tmp, &r.committed) {
            for t in &tmps[k..] {
                let _ = std::fs::remove_file(t);
            }
            return Err(Error::Output(format!(
                "{}: {e}; {k} of {} files were replaced (git diff shows which)",
                r.committed.display(),
                all.len()
            )));
        }
    }
    Ok(())
}
