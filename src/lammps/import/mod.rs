//! `perinet import-lammps`: a LAMMPS peridynamics deck (the common
//! `pair_style peri/pmb` subset, `units nano`) as a perinet scene and the
//! data file it reads. Reading is kept apart from mapping: [`parse`] splits
//! the text into commands, [`deck`] runs them as LAMMPS would set things up
//! (lattice, regions, atoms, groups, `set`, velocities, pair coefficients,
//! fixes, the run), [`map`] writes the scene. Whatever is outside the
//! subset is listed by line and text; the import then fails unless forced.
//!
//! Imported: `units nano` (others refused: perinet's units are nm, ns and
//! fg; convert the deck), `dimension 3`, `boundary` f/s/m, `atom_style
//! peri`, `lattice none|sc`, `region` block/cylinder/sphere (units lattice
//! or box, INF, EDGE), `create_box`, `create_atoms` single/box/region,
//! `read_data` (with `fix ID NULL Molecules`), `pair_style peri/pmb`,
//! `pair_coeff`, `set` volume/density, `group` region/type/id,
//! `velocity` set/ramp, `fix` nve/setforce 0 0 0/indent/property/atom mol,
//! `variable` equal/index/string, `timestep`, `thermo`, `dump` (its
//! interval), `neigh_modify exclude` (molecules), `run` (a `run 0` first
//! and one run). Ignored with a note: `atom_modify`, `comm_modify`,
//! `neighbor`, `newton`, `processors`, `compute`, atom-style variables,
//! `thermo_style`, `thermo_modify`, `dump_modify`, `echo`, `log`, `print`.

pub mod deck;
pub mod expr;
pub mod map;
pub mod parse;

pub use map::{Mapped, IMPORT_MARK};

use crate::error::{Error, Result};
use std::path::Path;

/// An import: the mapped scene (when nothing stood in its way, or
/// forced), and the commands outside the subset.
#[derive(Clone, Debug)]
pub struct Import {
    /// The scene, its data file and notes.
    pub mapped: Option<Mapped>,
    /// Outside the subset: "line N: `command`: why", and whole-deck
    /// problems.
    pub unsupported: Vec<String>,
}

/// Imports deck text; `dir` resolves `read_data` files, `name` names the
/// scene and `data_file` is the path (relative to the scene) its data file
/// will have. With `force`, commands outside the subset are skipped and
/// the rest mapped if it can be.
pub fn import_text(text: &str, dir: &Path, name: &str, data_file: &str, force: bool) -> Import {
    let commands = match parse::commands(text) {
        Ok(c) => c,
        Err((line, why)) => {
            return Import {
                mapped: None,
                unsupported: vec![format!("line {line}: {why}")],
            }
        }
    };
    let mut deck = deck::run_deck(&commands, dir);
    let skipped = std::mem::take(&mut deck.unsupported);
    if !skipped.is_empty() && !force {
        return Import {
            mapped: None,
            unsupported: skipped,
        };
    }
    let (mut mapped, mut problems) = map::map(&deck, name, data_file);
    // The deck's opening comment (what it checks) heads the scene too.
    let head: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    if let (Some(m), false) = (&mut mapped, head.is_empty()) {
        let at = m.scene.find('\n').map_or(m.scene.len(), |k| k + 1);
        m.scene.insert_str(at, &format!("{}\n", head.join("\n")));
    }
    let mut unsupported = skipped;
    unsupported.append(&mut problems);
    Import {
        mapped,
        unsupported,
    }
}

/// Imports the deck at `deck` into the scene file `out` and its data file
/// (`out` with extension `data`), written atomically; returns the notes,
/// and with `force` the skipped commands too. Without `force` anything
/// outside the subset is an error listing all of it.
pub fn import_file(deck: &Path, out: &Path, force: bool) -> Result<Vec<String>> {
    let text = crate::input::read_text(deck, "a LAMMPS input deck", crate::input::MAX_SCENE_BYTES)?;
    let dir = deck.parent().unwrap_or(Path::new("."));
    let data_path = out.with_extension("data");
    let data_name = data_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene.data".into());
    let name = scene_name(deck);
    let mut imp = import_text(&text, dir, &name, &data_name, force);
    let Some(mapped) = imp
        .mapped
        .take()
        .filter(|_| force || imp.unsupported.is_empty())
    else {
        return Err(Error::Output(format!(
            "{}: outside what perinet imports:\n  - {}\n(pass --force to import the rest)",
            deck.display(),
            imp.unsupported.join("\n  - ")
        )));
    };
    let file = deck
        .file_name()
        .map_or(String::new(), |f| f.to_string_lossy().into_owned());
    let scene = mapped
        .scene
        .replacen(IMPORT_MARK, &format!("{IMPORT_MARK} {file}"), 1);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    for (path, text) in [(&data_path, &mapped.data), (&out.to_path_buf(), &scene)] {
        crate::output::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    let mut notes = mapped.notes;
    notes.extend(imp.unsupported.into_iter().map(|u| format!("skipped: {u}")));
    Ok(notes)
}

/// The scene name of a deck: `in.NAME` gives NAME, `NAME.in` or
/// `NAME.lammps` NAME; `in.lammps` its directory's name.
pub fn scene_name(deck: &Path) -> String {
    let file = deck
        .file_name()
        .map_or(String::new(), |f| f.to_string_lossy().into_owned());
    let stem = match file.strip_prefix("in.") {
        Some(rest) => rest.to_string(),
        None => file
            .rsplit_once('.')
            .map_or(file.clone(), |(a, _)| a.to_string()),
    };
    if stem.is_empty() || stem == "lammps" {
        let dir = deck.parent().and_then(|p| p.file_name());
        return dir.map_or("imported".into(), |d| d.to_string_lossy().into_owned());
    }
    stem
}

/// Whether a validation case folder's committed `scene.toml` is the import
/// of its `in.lammps` (it opens with [`IMPORT_MARK`]).
pub fn is_import_case(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("scene.toml")).is_ok_and(|t| t.starts_with(IMPORT_MARK))
}

/// The scene a validation case runs: for an import case, the import of its
/// `in.lammps` made afresh into `work` (so the case runs what the importer
/// writes today); else the committed `scene.toml`.
pub fn case_scene(dir: &Path, work: &Path) -> Result<crate::scene::Scene> {
    if !is_import_case(dir) {
        return crate::scene::Scene::from_file(&dir.join("scene.toml"), &[]);
    }
    std::fs::create_dir_all(work).map_err(|e| Error::io(work, e))?;
    let out = work.join("scene.toml");
    import_file(&dir.join("in.lammps"), &out, false)?;
    crate::scene::Scene::from_file(&out, &[])
}

/// Writes an import case's `scene.toml` and `scene.data` again from its
/// `in.lammps` (`perinet validate --update-references`).
pub fn reimport_case(dir: &Path) -> Result<()> {
    import_file(&dir.join("in.lammps"), &dir.join("scene.toml"), false).map(|_| ())
}
