//! `perinet run DECK`: a LAMMPS input deck as the scene argument,
//! imported in memory (`perinet::interop::lammps::import::import_text`)
//! into a scene whose data file is written into the run directory.

use perinet::input::scene::Scene;
use perinet::interop::lammps::import::{self, DATA_MARK};
use std::path::{Path, PathBuf};

/// The name of the imported data file in the run directory; the stored
/// `scene.toml` reads it, and the checkpoint records its digest.
pub(crate) const DECK_DATA: &str = "scene.data";

/// The first words of LAMMPS commands that open a peridynamics deck (and
/// any LAMMPS deck's set-up): a file whose first command is one of them
/// is a deck.
const DECK_OPENERS: [&str; 16] = [
    "units",
    "dimension",
    "boundary",
    "atom_style",
    "atom_modify",
    "lattice",
    "region",
    "variable",
    "include",
    "read_data",
    "read_restart",
    "newton",
    "processors",
    "echo",
    "log",
    "clear",
];

/// Whether the scene argument `path` is a LAMMPS deck: by name first (a
/// name ending `.toml` is a scene; `in.*`, `*.in`, `*.lmp`, `*.lammps` a
/// deck), else by content: its first line that is not blank or a `#`
/// comment begins with a LAMMPS command ([`DECK_OPENERS`]) followed by a
/// blank or the end of the line. Unreadable files are scenes (the scene
/// loader then names the error).
pub(crate) fn is_deck(path: &Path) -> bool {
    let name = path
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    if name.ends_with(".toml") {
        return false;
    }
    if name.starts_with("in.") || [".in", ".lmp", ".lammps"].iter().any(|e| name.ends_with(e)) {
        return true;
    }
    let Ok(text) = perinet::base::bounded::read_text(path, "a scene file or LAMMPS deck", 1 << 20)
    else {
        return false;
    };
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'));
    first.is_some_and(|l| {
        let word = l.split_whitespace().next().unwrap_or("");
        DECK_OPENERS.contains(&word) && !l[word.len()..].trim_start().starts_with('=')
    })
}

/// The deck `deck` imported for a run into `out`, `set` and `seed`
/// applied, and its data file written as `out/scene.data` ([`DECK_DATA`]):
/// the scene (its data file read from `out`). Refused before anything is
/// written: a deck the importer refuses (printed as `perinet
/// import-lammps` prints it), `out` equal to the deck's directory, `out`
/// holding another run's outputs without `force`, and an existing
/// `out/scene.data` that differs and is not perinet's (even with `force`)
/// or is, without `force`.
pub(crate) fn import_deck(
    deck: &Path,
    out: &Path,
    skip_unsupported: bool,
    force: bool,
    overrides: &crate::SceneOverrides,
) -> anyhow::Result<Scene> {
    let text = perinet::base::bounded::read_text(
        deck,
        "a LAMMPS input deck",
        perinet::base::bounded::MAX_SCENE_BYTES,
    )?;
    let dir = deck.parent().filter(|p| !p.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    let name = import::scene_name(deck);
    let mut imp = import::import_text(&text, dir, &name, DECK_DATA, skip_unsupported);
    let mapped = import::imported(deck, &mut imp)?;
    for n in &mapped.notes {
        eprintln!("note: {n}");
    }
    for u in &imp.unsupported {
        eprintln!("note: skipped: {u}");
    }
    let origin = format!("{} (imported)", deck.display());
    let mut sc = Scene::from_toml_str(&mapped.scene, &origin, &overrides.set)?;
    sc.base_dir = out.to_path_buf();
    overrides.apply(&mut sc)?;
    check_out(deck, out, force)?;
    let data_path = out.join(DECK_DATA);
    let reads_it = imp.inputs.iter().any(|i| same_file(i, &data_path));
    if reads_it {
        anyhow::bail!(
            "invalid value for `--out` = {}: {} is a data file the deck reads (read_data); give another --out",
            out.display(),
            data_path.display()
        );
    }
    std::fs::create_dir_all(out).map_err(|e| {
        anyhow::anyhow!(
            "invalid value for `--out` = {}: cannot create the directory: {e}",
            out.display()
        )
    })?;
    write_data(&data_path, &mapped.data, force)?;
    Ok(sc)
}

/// Whether `a` and `b` are one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Refuses `out` when it is the deck's directory, or holds another run's
/// outputs ([`perinet::io::run::RUN_FILES`]) without `force` (the run
/// checks the rest once it owns the directory).
fn check_out(deck: &Path, out: &Path, force: bool) -> anyhow::Result<()> {
    let dir = deck.parent().filter(|p| !p.as_os_str().is_empty());
    if same_file(dir.unwrap_or(Path::new(".")), out) {
        anyhow::bail!(
            "invalid value for `--out` = {}: is the directory of the deck {}, which a run's files would mix with: give another directory",
            out.display(),
            deck.display()
        );
    }
    let found: Vec<&str> = perinet::io::run::RUN_FILES
        .iter()
        .copied()
        .filter(|f| std::fs::symlink_metadata(out.join(f)).is_ok())
        .collect();
    if !found.is_empty() && !force {
        anyhow::bail!(
            "invalid value for `--out` = {}: holds the outputs of another run ({}): `--resume {}` continues it, `--force` replaces them",
            out.display(),
            found.join(", "),
            out.display()
        );
    }
    Ok(())
}

/// Writes the imported data file `path` (atomically): kept when it holds
/// these bytes already; replaced only with `force` and when it is
/// perinet's imported data file ([`DATA_MARK`]).
fn write_data(path: &Path, data: &str, force: bool) -> anyhow::Result<()> {
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        let old = meta
            .is_file()
            .then(|| std::fs::read(path).ok())
            .flatten()
            .unwrap_or_default();
        if old == data.as_bytes() {
            return Ok(());
        }
        let ours = old.starts_with(DATA_MARK.as_bytes());
        if !ours || !force {
            anyhow::bail!(
                "invalid value for `--out`: {} exists and {}",
                path.display(),
                if ours {
                    "holds another import's data: --force replaces it"
                } else {
                    "is not a data file perinet imported: not replacing it (move it away or give another --out)"
                }
            );
        }
    }
    let dir: PathBuf = path.parent().map_or(PathBuf::from("."), Path::to_path_buf);
    perinet::io::output::create_out_dir(&dir)?;
    perinet::io::output::write_atomic(path, |w| w.write_all(data.as_bytes()))?;
    Ok(())
}
