//! `perinet import-lammps`: a LAMMPS peridynamics deck (the common
//! `pair_style peri/pmb` subset, in any unit system but lj) as a perinet scene and the
//! data file it reads. Reading is kept apart from mapping: [`parse`] splits
//! the text into commands, [`deck`] runs them as LAMMPS would set things up
//! (lattice, regions, atoms, groups, `set`, velocities, pair coefficients,
//! fixes, the run), [`map`] writes the scene. Whatever is outside the
//! subset is listed by line and text; the import then fails unless those
//! commands are skipped (`--skip-unsupported`). Invalid values (a time
//! step, volume or density of zero or below, an inverted region) and
//! counts above the limits ([`MAX_ATOMS`] atoms, estimated before a
//! lattice is filled; [`MAX_ATOM_TYPES`] types; [`MAX_WORK`] atom visits)
//! are refused whatever is skipped, naming the command and its line, and
//! so is a scene perinet's run would refuse.
//!
//! Imported (docs/lammps.md, "The supported subset"): `units` si, cgs,
//! micro, nano, metal, real (lj refused; the deck runs in its units and
//! [`map`] converts every value once), `dimension 3`, `boundary` f/s/m,
//! `atom_style peri`, the geometry as LAMMPS builds it (`lattice`,
//! `region`, `create_box`, `create_atoms`: docs/lammps.md, "Geometry"),
//! `read_data` (with `fix ID NULL Molecules`), `pair_style peri/pmb`
//! (peri/lps, peri/ves, peri/eps refused by name), `pair_coeff`, `set`
//! volume/density, `group` region/type/id, `velocity` set/ramp (`sum`,
//! `units`), `fix` nve/setforce 0 0 0/indent/property/atom mol, `compute
//! ID all damage/atom`, `variable` equal/index/string, `timestep`,
//! `thermo`, `dump custom` (interval, file, columns) and `dump_modify`,
//! `neigh_modify`, `include` ([`mod@include`]), `run` (a `run 0` first and one
//! run). Noted and ignored: `atom_modify`, `comm_modify`, `neighbor`,
//! `newton`, `processors`, other computes, atom-style variables,
//! `thermo_style`, `thermo_modify`, `echo`, `log`, `print`.

pub mod deck;
pub mod expr;
pub mod include;
pub mod map;
pub mod parse;

pub use deck::{MAX_ATOMS, MAX_ATOM_TYPES, MAX_WORK};
pub use map::{Mapped, DATA_MARK, IMPORT_MARK};

use crate::base::error::{Error, Result};
use crate::interop::lammps::replace;
use std::path::{Path, PathBuf};

/// An import: the mapped scene (when nothing stood in its way, or the
/// commands outside the subset were skipped), the commands outside the
/// subset and what no skipping imports.
#[derive(Clone, Debug)]
pub struct Import {
    /// The scene, its data file and notes.
    pub mapped: Option<Mapped>,
    /// Commands outside the subset, "line N: `command`: why":
    /// `skip_unsupported` skips them.
    pub unsupported: Vec<String>,
    /// What stands in the way whatever is skipped: invalid values and
    /// counts above the limits ("line N: `command`: why"), whole-deck
    /// problems (units, no atoms, a mapping perinet has not), a scene or
    /// data file the run would refuse.
    pub refused: Vec<String>,
    /// Files the deck reads (`read_data`).
    pub inputs: Vec<PathBuf>,
}

/// Options of [`import_file`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImportOptions {
    /// Import the subset, listing the commands outside it as skipped
    /// (`--skip-unsupported`).
    pub skip_unsupported: bool,
    /// Replace perinet's own earlier import at the outputs (`--force`);
    /// a user's file or an input of the deck is never replaced.
    pub force: bool,
}

/// Imports deck text; `dir` resolves `read_data` files, `name` names the
/// scene and `data_file` is the path (relative to the scene) its data file
/// will have. With `skip_unsupported`, commands outside the subset are
/// skipped and the rest mapped if it can be. The scene is mapped only if
/// perinet's run would accept it (its checks, and the size limits of a
/// scene and a data file).
pub fn import_text(
    text: &str,
    dir: &Path,
    name: &str,
    data_file: &str,
    skip_unsupported: bool,
) -> Import {
    let mut included = Vec::new();
    let commands = match parse::commands(text)
        .map_err(|(line, why)| format!("line {line}: {why}"))
        .and_then(|c| include::expand(c, dir, 0, &mut included))
    {
        Ok(c) => c,
        Err(why) => {
            return Import {
                mapped: None,
                unsupported: Vec::new(),
                refused: vec![why],
                inputs: included,
            }
        }
    };
    let mut deck = deck::run_deck(&commands, dir);
    let unsupported = std::mem::take(&mut deck.unsupported);
    let mut refused = std::mem::take(&mut deck.invalid);
    let mut inputs = std::mem::take(&mut deck.inputs);
    inputs.extend(included);
    if !refused.is_empty() {
        return Import {
            mapped: None,
            unsupported,
            refused,
            inputs,
        };
    }
    let (mut mapped, mut problems) = map::map(&deck, name, data_file);
    refused.append(&mut problems);
    // The deck's opening comment (what it checks) heads the scene too.
    let head: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    if let (Some(m), false) = (&mut mapped, head.is_empty()) {
        let at = m.scene.find('\n').map_or(m.scene.len(), |k| k + 1);
        m.scene.insert_str(at, &format!("{}\n", head.join("\n")));
    }
    if let Some(m) = &mapped {
        refused.extend(runnable(m, name));
    }
    let mapped =
        mapped.filter(|_| refused.is_empty() && (skip_unsupported || unsupported.is_empty()));
    Import {
        mapped,
        unsupported,
        refused,
        inputs,
    }
}

/// Why perinet's run would refuse the mapped scene or its data file, if
/// it would: a scene above [`crate::base::bounded::MAX_SCENE_BYTES`], a data file
/// above [`crate::base::bounded::MAX_LAMMPS_BYTES`], a scene its checks refuse.
fn runnable(m: &Mapped, name: &str) -> Option<String> {
    let (scene, data) = (m.scene.len() as u64, m.data.len() as u64);
    if scene > crate::base::bounded::MAX_SCENE_BYTES {
        return Some(format!(
            "the scene would be {scene} bytes, above the {} bytes a run reads",
            crate::base::bounded::MAX_SCENE_BYTES
        ));
    }
    if data > crate::base::bounded::MAX_LAMMPS_BYTES {
        return Some(format!(
            "the data file would be {data} bytes, above the {} bytes a run reads",
            crate::base::bounded::MAX_LAMMPS_BYTES
        ));
    }
    crate::input::scene::Scene::from_toml_str(&m.scene, name, &[])
        .err()
        .map(|e| format!("the run would refuse the imported scene: {e}"))
}

/// Imports the deck at `deck` into the scene file `out` and its data file
/// (`out` with extension `data`), written atomically; returns the notes,
/// and with [`ImportOptions::skip_unsupported`] the skipped commands too.
///
/// Refused before anything is written, naming each file: an output that
/// is the deck or a file it reads (even with `force`), an existing output
/// without `force`, an existing output that is not perinet's import
/// (even with `force`). A deck with commands outside the subset is an
/// [`Error::Unsupported`] listing them (unless skipped); one with values
/// or counts no import takes, or that maps to nothing perinet runs, an
/// [`Error::DataParse`] of the deck listing everything.
pub fn import_file(deck: &Path, out: &Path, opts: ImportOptions) -> Result<Vec<String>> {
    if out.file_name().is_none() || out.extension().is_some_and(|e| e == "data") {
        return Err(Error::invalid(
            "--out",
            out.display(),
            "must name the scene file (e.g. scene.toml): its data file is OUT with extension .data",
        ));
    }
    let text = crate::base::bounded::read_text(
        deck,
        "a LAMMPS input deck",
        crate::base::bounded::MAX_SCENE_BYTES,
    )?;
    let dir = deck.parent().unwrap_or(Path::new("."));
    let data_path = out.with_extension("data");
    let data_name = data_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene.data".into());
    let name = scene_name(deck);
    let mut imp = import_text(&text, dir, &name, &data_name, opts.skip_unsupported);
    let mapped = imported(deck, &mut imp)?;
    check_outputs(deck, out, &data_path, &imp.inputs, opts.force)?;
    let file = deck
        .file_name()
        .map_or(String::new(), |f| f.to_string_lossy().into_owned());
    let scene = mapped
        .scene
        .replacen(IMPORT_MARK, &format!("{IMPORT_MARK} {file}"), 1);
    for (path, text) in [(&data_path, &mapped.data), (&out.to_path_buf(), &scene)] {
        crate::io::output::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    let mut notes = mapped.notes;
    notes.extend(imp.unsupported.into_iter().map(|u| format!("skipped: {u}")));
    Ok(notes)
}

/// The mapped scene of an import, or the error listing what the deck has
/// that no import takes ([`Error::DataParse`]) or what is outside the
/// subset ([`Error::Unsupported`]).
pub fn imported(deck: &Path, imp: &mut Import) -> Result<Mapped> {
    if !imp.refused.is_empty() {
        let mut all = std::mem::take(&mut imp.refused);
        all.append(&mut imp.unsupported);
        return Err(Error::DataParse {
            path: deck.display().to_string(),
            message: format!("not imported:\n  - {}", all.join("\n  - ")),
        });
    }
    imp.mapped.take().ok_or_else(|| {
        Error::Unsupported(format!(
            "{}: outside what perinet imports:\n  - {}\n(pass --skip-unsupported to import the rest, skipping these)",
            deck.display(),
            imp.unsupported.join("\n  - ")
        ))
    })
}

/// Refuses, naming the file, outputs (the scene `out`, its data file
/// `data_path`) that are the deck or a file it reads (`inputs`), or that
/// exist and may not be replaced ([`replace::check`]); creates `out`'s
/// directory first.
fn check_outputs(
    deck: &Path,
    out: &Path,
    data_path: &Path,
    read: &[PathBuf],
    force: bool,
) -> Result<()> {
    let mut inputs = vec![replace::Input {
        path: deck.to_path_buf(),
        what: "the deck".into(),
    }];
    inputs.extend(read.iter().map(|p| replace::Input {
        path: p.clone(),
        what: "a data file the deck reads (read_data)".into(),
    }));
    let outputs = [
        replace::Output {
            path: out.to_path_buf(),
            marks: vec![IMPORT_MARK],
        },
        replace::Output {
            path: data_path.to_path_buf(),
            marks: vec![DATA_MARK],
        },
    ];
    // The directory first, so that the check sees through a `..` after a
    // directory that did not exist yet (`new/../deck.data`).
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    replace::check(&outputs, &inputs, force, ("--out", out))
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
pub fn case_scene(dir: &Path, work: &Path) -> Result<crate::input::scene::Scene> {
    if !is_import_case(dir) {
        return crate::input::scene::Scene::from_file(&dir.join("scene.toml"), &[]);
    }
    std::fs::create_dir_all(work).map_err(|e| Error::io(work, e))?;
    let out = work.join("scene.toml");
    let opts = ImportOptions {
        force: true,
        ..Default::default()
    };
    import_file(&dir.join("in.lammps"), &out, opts)?;
    crate::input::scene::Scene::from_file(&out, &[])
}

/// Writes an import case's `scene.toml` and `scene.data` again from its
/// `in.lammps` (`perinet validate --update-references`).
pub fn reimport_case(dir: &Path) -> Result<()> {
    let opts = ImportOptions {
        force: true,
        ..Default::default()
    };
    import_file(&dir.join("in.lammps"), &dir.join("scene.toml"), opts).map(|_| ())
}
