//! `perinet compare`: two dumps node by node.

use crate::stdout::Stdout;
use perinet::input::scene::{Scene, DEFAULT_DUMP_FILE};
use perinet::interop::lammps::{one_sided, CompareOptions, Comparison, Damage, Partial};
use perinet::io::output;
use std::path::{Path, PathBuf};

/// The arguments of `perinet compare`.
#[derive(clap::Args)]
pub(crate) struct CompareArgs {
    /// perinet run directory (its dump, `run.dump_file` of its scene.toml)
    /// or a dump file (a run's when its directory's scene.toml names it).
    perinet: PathBuf,
    /// LAMMPS `dump custom` file (id x y z vx vy vz fx fy fz, optionally damage).
    lammps: PathBuf,
    /// Largest allowed max-norm relative difference (max_i |a_i − b_i| / max_i |a_i|).
    #[arg(long, default_value_t = 1e-9)]
    tolerance: f64,
    /// Also write the comparison as JSON to this file: never one of the two
    /// dumps, nor an existing file that is not a comparison report; an
    /// earlier comparison report only with --force.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Replace perinet's own earlier output: an earlier comparison report
    /// at --json (never another file).
    #[arg(long)]
    force: bool,
    /// Compare only these fields (comma-separated, of x,y,z,vx,vy,vz,fx,fy,fz);
    /// default: all of them, each of which both dumps must have.
    #[arg(long, value_name = "LIST")]
    fields: Option<String>,
    /// The damage column, in each dump that has it (default: the run's
    /// `run.damage_column` when the perinet dump is a run's, else the one of
    /// c_damage, c_dmg, c_d, damage a dump has; names are matched whole,
    /// never by a prefix; two of them in one dump are refused). A damage
    /// column one dump lacks fails.
    #[arg(long, value_name = "NAME")]
    damage_column: Option<String>,
    /// Do not compare damage.
    #[arg(long, conflicts_with = "damage_column")]
    no_damage: bool,
    /// Compare the steps both dumps have, listing the others, instead of
    /// failing on steps one dump lacks.
    #[arg(long)]
    allow_partial: bool,
    /// Compare only the frames of steps up to STEP (in both dumps): the
    /// range in which the two runs are not yet chaotic (a case's
    /// `compare_until`). A STEP below every shared step compares nothing,
    /// which fails.
    #[arg(long, value_name = "STEP")]
    until: Option<u64>,
}

/// Refuses a `compare --json` path that is one of the dumps (the same
/// file by path or inode: a symlink or a hard link), an existing file
/// that is not a comparison report (a JSON object with the keys of
/// [`perinet::interop::lammps::Comparison`]), and an earlier report
/// unless `force`.
fn check_json_out(
    json: &std::path::Path,
    inputs: [&std::path::Path; 2],
    force: bool,
) -> anyhow::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let meta = match std::fs::metadata(json) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => anyhow::bail!("invalid value for `--json` = {}: {e}", json.display()),
    };
    for input in inputs {
        let same =
            std::fs::metadata(input).is_ok_and(|m| m.dev() == meta.dev() && m.ino() == meta.ino());
        if same {
            anyhow::bail!(
                "invalid value for `--json` = {}: it is the input dump {} (the report would overwrite it)",
                json.display(),
                input.display()
            );
        }
    }
    // A report is small: a larger file is not one (and is not read whole).
    const MAX_REPORT_BYTES: u64 = 256 << 20;
    let is_report = meta.is_file()
        && meta.len() <= MAX_REPORT_BYTES
        && std::fs::read(json)
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .and_then(|v| {
                let o = v.as_object()?;
                Some(
                    ["steps", "fields", "damage_mismatch", "worst", "errors"]
                        .iter()
                        .all(|k| o.contains_key(*k)),
                )
            })
            .unwrap_or(false);
    if !is_report {
        anyhow::bail!(
            "invalid value for `--json` = {}: the file exists and is not a comparison report: not replacing it (give another file)",
            json.display()
        );
    }
    if !force {
        anyhow::bail!(
            "invalid value for `--json` = {}: an earlier comparison report is there: --force replaces it",
            json.display()
        );
    }
    Ok(())
}

/// `perinet compare`: two dumps node by node, the table, the exit status.
pub(crate) fn compare_cmd(a: CompareArgs) -> anyhow::Result<()> {
    let tolerance = a.tolerance;
    if tolerance.is_nan() || tolerance < 0.0 {
        anyhow::bail!("invalid value for `--tolerance` = {tolerance}: must be zero or positive");
    }
    let fields = match &a.fields {
        None => None,
        Some(list) => Some(
            perinet::interop::lammps::parse_fields(list)
                .map_err(|e| anyhow::anyhow!("invalid value for `--fields` = {list:?}: {e}"))?,
        ),
    };
    let (ours, scene) = run_dump(&a.perinet)?;
    let damage = damage_of(&a, scene.as_ref())?;
    let lammps = &a.lammps;
    if let Some(j) = &a.json {
        check_json_out(j, [&ours, lammps], a.force)?;
    }
    let da = perinet::interop::lammps::read_dump(&ours)?;
    let db = perinet::interop::lammps::read_dump(lammps)?;
    let names = [
        format!("LAMMPS dump {}", lammps.display()),
        format!("perinet dump {}", ours.display()),
    ];
    let opts = CompareOptions {
        fields: fields.as_deref(),
        damage: damage.clone(),
        units: [None, scene.as_ref().map(|s| s.lammps.units.name())],
        until: a.until,
        partial: if a.allow_partial {
            Partial::Allow
        } else {
            Partial::Refuse
        },
    };
    let c = perinet::interop::lammps::compare_with(&db, &da, &opts, [&names[0], &names[1]]);
    let mut out = Stdout::new();
    print_table(&mut out, &c, &names, &damage, a.allow_partial)?;
    if let Some(j) = &a.json {
        let text = serde_json::to_string_pretty(&c)?;
        output::write_atomic(j, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    let ok = c.errors.is_empty() && c.damage_mismatch.is_empty() && c.worst <= tolerance;
    out.line(format_args!(
        "{} steps compared; largest max-norm relative difference {:.3e} (tolerance {:.1e}): {}",
        c.steps.len(),
        c.worst,
        tolerance,
        if ok { "PASS" } else { "FAIL" }
    ))?;
    if !ok {
        std::process::exit(crate::EXIT_CHECK_FAILED);
    }
    Ok(())
}

/// The perinet dump of `path` and the scene of its run: a run directory's
/// `run.dump_file` (`dump.lammpstrj` in a directory without scene.toml),
/// or a file with the scene of its directory when that scene names it as
/// its dump.
fn run_dump(path: &Path) -> anyhow::Result<(PathBuf, Option<Scene>)> {
    let read = |p: &Path| Scene::from_file(p, &[]);
    if path.is_dir() {
        let sp = path.join("scene.toml");
        if !sp.is_file() {
            return Ok((path.join(DEFAULT_DUMP_FILE), None));
        }
        let scene = read(&sp)?;
        return Ok((path.join(&scene.run.dump_file), Some(scene)));
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let sp = dir.unwrap_or(Path::new(".")).join("scene.toml");
    let name = path.file_name().and_then(|n| n.to_str());
    let scene = sp
        .is_file()
        .then(|| read(&sp).ok())
        .flatten()
        .filter(|s| Some(s.run.dump_file.as_str()) == name);
    Ok((path.to_path_buf(), scene))
}

/// How the damage is compared: `--no-damage`, `--damage-column NAME` (one
/// word), the run scene's `run.damage_column`, or the known column names.
fn damage_of(a: &CompareArgs, scene: Option<&Scene>) -> anyhow::Result<Damage> {
    Ok(match (&a.damage_column, a.no_damage) {
        (_, true) => Damage::Skip,
        (Some(n), _) if n.is_empty() || n.chars().any(char::is_whitespace) => {
            anyhow::bail!("invalid value for `--damage-column` = {n:?}: a column name is one word")
        }
        (Some(n), _) => Damage::Column(n.clone()),
        (None, _) => match scene {
            Some(s) => Damage::Column(s.run.damage_column.clone()),
            None => Damage::Known,
        },
    })
}

/// The comparison's table on stdout: a line per step and field, the
/// damage columns compared, the damage mismatches, the steps one dump
/// lacks (with `--allow-partial`) and the errors.
fn print_table(
    out: &mut Stdout,
    c: &Comparison,
    names: &[String; 2],
    damage: &Damage,
    allow_partial: bool,
) -> anyhow::Result<()> {
    out.line(format_args!(
        "{:>8} {:>6} {:>12} {:>12} {:>12}",
        "step", "field", "max_abs", "rms", "max_rel"
    ))?;
    for f in &c.fields {
        out.line(format_args!(
            "{:>8} {:>6} {:>12.4e} {:>12.4e} {:>12.4e}",
            f.step, f.field, f.max_abs, f.rms, f.max_rel
        ))?;
    }
    match (&c.damage_columns, damage) {
        (Some([x, y]), _) => out.line(format_args!(
            "damage: `{x}` of the {} against `{y}` of the {}",
            names[0], names[1]
        ))?,
        (None, Damage::Skip) => out.line("damage: not compared (--no-damage)")?,
        (None, _) => out.line("damage: not compared (neither dump has a damage column)")?,
    }
    for (step, ids) in &c.damage_mismatch {
        out.line(format_args!(
            "step {step}: {} nodes damaged in one dump only (ids {:?}{})",
            ids.len(),
            &ids[..ids.len().min(10)],
            if ids.len() > 10 { ", ..." } else { "" }
        ))?;
    }
    if allow_partial {
        for (steps, name) in [(&c.only_first, &names[0]), (&c.only_second, &names[1])] {
            if !steps.is_empty() {
                out.line(format_args!(
                    "note: {} (not compared: --allow-partial)",
                    one_sided(steps, name)
                ))?;
            }
        }
    }
    for e in &c.errors {
        out.line(format_args!("error: {e}"))?;
    }
    Ok(())
}
