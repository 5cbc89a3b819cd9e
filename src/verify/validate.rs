//! `perinet validate`: runs every validation case (the LAMMPS cases
//! below, then the analytical ones of [`crate::verify::analytic`]) and writes
//! `report.json` and `REPORT.md` with a PNG plot per case.
//!
//! A LAMMPS case is a folder `lammps_inputs/<case>/` with `scene.toml` and
//! `in.lammps` (and `data.peri` when the deck reads one) whose LAMMPS dump
//! is committed as `validation/reference/<case>/dump.lammpstrj`. perinet
//! runs the scene (for a case whose `scene.toml` is `perinet
//! import-lammps` of its deck, the deck imported afresh); the comparison is against LAMMPS run live when an `lmp`
//! is given (and the live dump is also checked against the committed one,
//! so references cannot go stale), else against the committed dump.
//! [`update_references`] regenerates the committed decks and references.
//! Every case's perinet run is also held to its own energy ledger
//! ([`ledger_case`]): agreeing with LAMMPS does not make a run right.
//!
//! Units: perinet's own dump is LAMMPS `units nano` numbers (perinet
//! writes its force densities ×1000, [`crate::base::units`]); a LAMMPS
//! dump of a deck in another system (`[lammps] units`) is converted to
//! them first ([`deck::frames_in_nano`]), and every
//! comparison here is relative or of dimensionless damage, so no tolerance
//! depends on the unit of a field.

pub mod bpm;
pub mod deck;
pub mod process;
mod references;
mod report;

pub use references::{check_log, check_reference, replace_all, update_references, Replacement};

use crate::base::error::{Error, Result};
use crate::formats::dump::DumpFrame;
use crate::input::scene::Scene;
use crate::interop::lammps::{compare_with, read_dump, CompareOptions, Comparison, Partial};
use crate::io::run::{self, RunOptions};
pub use process::DEFAULT_TIMEOUT_S;
use report::write_report;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The files a LAMMPS run of a case writes and validate reads: cleared
/// before it runs, required after.
const LAMMPS_OUTPUTS: [&str; 2] = ["dump.lammpstrj", "log.lammps"];

/// Tolerance of the LAMMPS comparisons: max-norm relative difference of
/// positions, velocities and force densities.
pub const TOLERANCE: f64 = 1e-9;

pub use crate::verify::case::{CaseResult, SeriesAxes};

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Every case.
    pub cases: Vec<CaseResult>,
    /// LAMMPS version of the dumps compared against.
    pub lammps_version: String,
}

fn lammps_version(log: &Path) -> String {
    std::fs::read_to_string(log)
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("LAMMPS ("))
                .map(|l| l.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The compared fields ([`crate::interop::lammps::compare::FIELDS`]) that a deck's
/// `dump ID group custom N file columns...` line asks LAMMPS to write: what
/// the case compares (a 1-D deck dumps `id x vx fx` only). Empty when the
/// deck has no such line, which makes the comparison fail.
pub fn deck_fields(deck: &str) -> Vec<&'static str> {
    let Some(cols) = deck.lines().find_map(|l| {
        let t: Vec<&str> = l.split_whitespace().collect();
        (t.len() > 5 && t[0] == "dump" && t[3] == "custom").then(|| t[6..].to_vec())
    }) else {
        return Vec::new();
    };
    crate::interop::lammps::compare::FIELDS
        .iter()
        .map(|(f, _)| *f)
        .filter(|f| cols.contains(f))
        .collect()
}

/// The tolerance of a case: a `# Tolerance: X (why)` line in its scene
/// file, else [`TOLERANCE`].
pub fn case_tolerance(scene_text: &str) -> f64 {
    scene_text
        .lines()
        .filter_map(|l| l.strip_prefix("# Tolerance:"))
        .filter_map(|t| t.split_whitespace().next()?.parse::<f64>().ok())
        .next()
        .unwrap_or(TOLERANCE)
}

/// perinet's run of a case's scene into `out`, quiet; its summary.
/// `out` is the case's own directory under the validation's: a new
/// validation replaces the last one's run.
fn run_case(scene: &Scene, out: &Path) -> Result<run::Summary> {
    let opts = RunOptions {
        out: out.to_path_buf(),
        force: true,
        ..Default::default()
    };
    run::run_scene(scene, &opts)
}

/// The result "`name`: perinet energy ledger" of a case's perinet run:
/// its `residual_ratio` (the largest |ledger residual| over the largest
/// kinetic energy, [`run::Summary`]) against [`run::LEDGER_WARN`]. A run
/// that violates its own ledger is wrong however well it agrees with
/// LAMMPS (both codes can integrate the same unstable dynamics), so it
/// fails the case; passed only when the ratio is finite and within the
/// tolerance (NaN fails).
pub fn ledger_case(name: &str, s: &run::Summary) -> CaseResult {
    let r = s.residual_ratio;
    lammps_result(
        format!("{name}: perinet energy ledger"),
        format!(
            "largest absolute energy ledger residual over the largest kinetic energy of perinet's run (summary.json residual_ratio; {} steps, {} bonds broken)",
            s.steps, s.broken_bonds
        ),
        r,
        run::LEDGER_WARN,
        r.is_finite() && r <= run::LEDGER_WARN,
    )
}

/// The rows of the last thermo table of a LAMMPS log (`thermo_style
/// custom step ...`): step → the other columns, by name.
pub fn read_thermo(log: &Path) -> Result<std::collections::BTreeMap<u64, Vec<(String, f64)>>> {
    let text = std::fs::read_to_string(log).map_err(|e| Error::io(log, e))?;
    let mut rows = std::collections::BTreeMap::new();
    let mut names: Option<Vec<String>> = None;
    // LAMMPS prints warnings between thermo rows (the bpm decks' ghost
    // cutoff warning at every neighbour-list build): they end no table.
    for l in text.lines().filter(|l| !l.starts_with("WARNING")) {
        let p: Vec<&str> = l.split_whitespace().collect();
        if p.first() == Some(&"Step") {
            names = Some(p[1..].iter().map(|s| s.to_string()).collect());
            rows.clear();
            continue;
        }
        let Some(n) = &names else { continue };
        let vals: Option<Vec<f64>> = p.iter().map(|v| v.parse::<f64>().ok()).collect();
        match (p.first().and_then(|s| s.parse::<u64>().ok()), vals) {
            (Some(step), Some(v)) if v.len() == n.len() + 1 => {
                rows.insert(
                    step,
                    n.iter().cloned().zip(v[1..].iter().copied()).collect(),
                );
            }
            _ => names = None,
        }
    }
    Ok(rows)
}

/// A malformed `energy.csv`, naming it.
fn csv_error(path: &Path, e: csv::Error) -> Error {
    Error::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Steps where LAMMPS's summed damage (`c_dsum`, relative 1e-12) or count
/// of damaged nodes (`c_dcount`) differs from perinet's `energy.csv`
/// (damage_mean × nodes, damaged_nodes); (steps compared, steps differing,
/// last broken-bond count of perinet). None when the log has no such
/// columns or nothing is damaged.
fn damage_per_step(
    log: &Path,
    energy_csv: &Path,
    nodes: usize,
) -> Result<Option<(usize, usize, u64)>> {
    let lmp = read_thermo(log)?;
    let mut rd = csv::Reader::from_path(energy_csv).map_err(|e| csv_error(energy_csv, e))?;
    let hdr = rd.headers().map_err(|e| csv_error(energy_csv, e))?.clone();
    let col = |n: &str| hdr.iter().position(|h| h == n);
    let (Some(cs), Some(cm), Some(cn), Some(cb)) = (
        col("step"),
        col("damage_mean"),
        col("damaged_nodes"),
        col("broken_bonds"),
    ) else {
        return Ok(None);
    };
    let (mut compared, mut differ, mut broken, mut any) = (0, 0, 0u64, false);
    for r in rd.records() {
        let r = r.map_err(|e| csv_error(energy_csv, e))?;
        let num = |c: usize| {
            r.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let step = num(cs) as u64;
        let Some(l) = lmp.get(&step) else { continue };
        let get = |n: &str| l.iter().find(|x| x.0 == n).map(|x| x.1);
        let (Some(ds), Some(dc)) = (get("c_dsum"), get("c_dcount")) else {
            return Ok(None);
        };
        let ours = num(cm) * nodes as f64;
        any |= ds > 0.0 || ours > 0.0;
        compared += 1;
        broken = num(cb) as u64;
        if (ours - ds).abs() > 1e-12 * ds.abs().max(1.0) || num(cn) != dc {
            differ += 1;
        }
    }
    Ok(any.then_some((compared, differ, broken)))
}

/// Runs LAMMPS on a case folder inside `work` (its deck and data file
/// copied there, see [`run_lammps_in`]); returns the dump path.
fn run_lammps(
    lmp: &Path,
    case_dir: &Path,
    work: &Path,
    scene: &Scene,
    timeout: Duration,
) -> Result<PathBuf> {
    std::fs::create_dir_all(work).map_err(|e| Error::io(work, e))?;
    for f in ["in.lammps", "data.peri"] {
        let src = case_dir.join(f);
        if src.exists() {
            std::fs::copy(&src, work.join(f)).map_err(|e| Error::io(&src, e))?;
        }
    }
    run_lammps_in(lmp, work, scene, timeout)
}

/// Runs LAMMPS (`lmp`, at most `timeout`) on the `in.lammps` in `work`;
/// returns the dump path. The dump and log an earlier run left are
/// removed first, and a run that writes either not is an error naming the
/// file. A deck that reads `vdw.table` gets it written by the exporter
/// (tables are large and not committed).
fn run_lammps_in(lmp: &Path, work: &Path, scene: &Scene, timeout: Duration) -> Result<PathBuf> {
    process::clear_outputs(work, &LAMMPS_OUTPUTS)?;
    let deck = deck::lammps_copy(&work.join("in.lammps"), scene.run.dump_every)?;
    if deck.contains("vdw.table") {
        let sim = crate::sim::Simulation::from_scene(scene)?;
        crate::interop::lammps::export(scene, &sim, false)?.write_table(work)?;
    }
    let lmp = lmp_path(lmp)?;
    let mut cmd = std::process::Command::new(&lmp);
    cmd.args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .current_dir(work);
    let status = process::run_with_timeout(&mut cmd, "LAMMPS", &lmp, timeout)?;
    if !status.success() {
        return Err(Error::External {
            program: "LAMMPS".into(),
            message: format!(
                "`{}` failed in {} ({status}); see {}",
                lmp.display(),
                work.display(),
                work.join("log.lammps").display()
            ),
        });
    }
    process::expect_outputs(work, &LAMMPS_OUTPUTS, "LAMMPS", &lmp)?;
    Ok(work.join("dump.lammpstrj"))
}

/// The LAMMPS executable to run in another directory: a relative path
/// made absolute (it must survive the change of directory); a bare name
/// is looked up on PATH.
fn lmp_path(lmp: &Path) -> Result<PathBuf> {
    if lmp.components().count() > 1 {
        std::fs::canonicalize(lmp).map_err(|e| Error::io(lmp, e))
    } else {
        Ok(lmp.to_path_buf())
    }
}

/// The LAMMPS cases under `root`: folders of `lammps_inputs/` with a
/// `scene.toml` and a committed `validation/reference/<case>/dump.lammpstrj`,
/// sorted.
pub fn case_names(root: &Path) -> Result<Vec<String>> {
    case_dirs(root, |dir| {
        let name = dir.file_name().unwrap_or_default();
        root.join("validation/reference")
            .join(name)
            .join("dump.lammpstrj")
            .exists()
    })
}

/// The folders of `root/lammps_inputs` with a `scene.toml` for which
/// `keep(folder)` holds, by name, sorted.
pub(crate) fn case_dirs(root: &Path, keep: impl Fn(&Path) -> bool) -> Result<Vec<String>> {
    let inputs = root.join("lammps_inputs");
    let mut names: Vec<String> = std::fs::read_dir(&inputs)
        .map_err(|e| Error::io(&inputs, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("scene.toml").exists() && keep(&e.path()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    Ok(names)
}

/// Removes the `report.json` and `REPORT.md` an earlier validation left
/// in `out`, so that a validation that fails with an error leaves none.
pub fn clear_report(out: &Path) -> Result<()> {
    process::clear_outputs(out, &["report.json", "REPORT.md"])
}

/// Runs every case under `root` (the repository) into `out`
/// ([`validate_with`] with the timeout [`DEFAULT_TIMEOUT_S`]).
pub fn validate(root: &Path, out: &Path, lmp: Option<&Path>) -> Result<Report> {
    validate_with(root, out, lmp, Duration::from_secs(DEFAULT_TIMEOUT_S))
}

/// Runs every case under `root` (the repository) into `out`, LAMMPS live
/// when `lmp` is given, each external process killed after `timeout`. The
/// report an earlier validation left in `out` is removed first: a
/// validation that fails with an error leaves none.
pub fn validate_with(
    root: &Path,
    out: &Path,
    lmp: Option<&Path>,
    timeout: Duration,
) -> Result<Report> {
    let names = case_names(root)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    clear_report(out)?;
    let mut cases = Vec::new();
    let mut version = String::from("unknown");
    for name in &names {
        version = lammps_case(root, out, name, lmp, timeout, &mut cases)?;
    }
    // The bpm cases (the paper's scenes, and MPI), then the analytical
    // ones (wave speeds, fracture stretch, energy drift).
    cases.extend(bpm::cases(root, out, lmp, timeout)?);
    cases.extend(crate::verify::analytic::cases()?);
    let report = Report {
        cases,
        lammps_version: version,
    };
    write_report(out, &report)?;
    Ok(report)
}

/// Runs the LAMMPS case `name` (perinet into `out/<name>/perinet`, LAMMPS
/// live into `out/<name>/lammps` when `lmp` is given) and adds its
/// results to `cases`: live against committed (live only), the dumps,
/// the damage per step (when the log has it), the damaged nodes, perinet's
/// energy ledger ([`ledger_case`]). perinet's dump must hold no step
/// LAMMPS's lacks (LAMMPS may dump more: step 0, a finer interval), the
/// live dump exactly the committed one's steps. Returns the LAMMPS
/// version of the log compared against.
fn lammps_case(
    root: &Path,
    out: &Path,
    name: &str,
    lmp: Option<&Path>,
    timeout: Duration,
    cases: &mut Vec<CaseResult>,
) -> Result<String> {
    let dir = root.join("lammps_inputs").join(name);
    let committed_dir = root.join("validation/reference").join(name);
    let committed = committed_dir.join("dump.lammpstrj");
    // An imported case runs the import of its deck made now.
    let settings = deck::CaseSettings::of(&dir)?;
    let mut scene =
        crate::interop::lammps::import::case_scene(&dir, &out.join(name).join("import"))?;
    settings.apply(&mut scene);
    let units = scene.lammps.units;
    let tolerance = settings.tolerance_of(&dir)?;
    let (deck_text, fields) = read_deck(&dir, &scene)?;
    let pout = out.join(name).join("perinet");
    let summary = run_case(&scene, &pout)?;
    let (reference, log) = match lmp {
        Some(l) => {
            let live = run_lammps(l, &dir, &out.join(name).join("lammps"), &scene, timeout)?;
            cases.push(live_case(name, &committed, &live, &fields)?);
            (live, out.join(name).join("lammps/log.lammps"))
        }
        None => (committed, committed_dir.join("log.lammps")),
    };
    let version = lammps_version(&log);
    let [theirs, ours] = case_frames(&reference, &scene, &pout, units, &deck_text)?;
    let damage = deck::unknown_damage_column(&deck_text);
    let c = deck::compare_until(
        [&theirs, &ours],
        &fields,
        damage.clone(),
        settings.compare_until,
    );
    cases.push(dump_case(name, &c, tolerance));
    if let Some(tol) = settings.mean_damage_tolerance {
        cases.push(deck::mean_damage_case(
            name,
            [&theirs, &ours],
            damage.as_deref(),
            tol,
        ));
    }
    let nodes = theirs.values().next().map(|f| f.rows.len()).unwrap_or(0);
    damage_cases(name, &log, &pout, nodes, &c, cases)?;
    cases.push(ledger_case(name, &summary));
    Ok(version)
}

/// The text of a case's deck in `dir` and the fields its dump (or the
/// dump validate adds to it) holds.
fn read_deck(dir: &Path, scene: &Scene) -> Result<(String, Vec<&'static str>)> {
    let deck_path = dir.join("in.lammps");
    let deck_text = std::fs::read_to_string(&deck_path).map_err(|e| Error::io(&deck_path, e))?;
    let lammps_deck = deck::added_dump(&deck_path, &deck_text, scene.run.dump_every)?;
    let fields = deck_fields(lammps_deck.as_deref().unwrap_or(&deck_text));
    Ok((deck_text, fields))
}

/// LAMMPS's frames (the dump `reference`) and perinet's (its run in
/// `pout`) of a case, in nano units, without the step 0 of a deck's
/// set-up run.
fn case_frames(
    reference: &Path,
    scene: &Scene,
    pout: &Path,
    units: crate::base::units::LammpsUnits,
    deck_text: &str,
) -> Result<[BTreeMap<u64, DumpFrame>; 2]> {
    let mut theirs = deck::frames_in_nano(read_dump(reference)?, units);
    let mut ours = deck::perinet_frames(&deck::perinet_dump(scene, pout), units)?;
    if deck::setup_frame(deck_text) {
        // LAMMPS's step 0 is its set-up run's, not the run's state.
        theirs.remove(&0);
        ours.remove(&0);
    }
    Ok([theirs, ours])
}

/// The damage results of a LAMMPS case: per step (when the LAMMPS `log`
/// has it, against perinet's `energy.csv` in `pout`; `nodes` atoms), and
/// the nodes damaged in one dump and not the other (`c`).
fn damage_cases(
    name: &str,
    log: &Path,
    pout: &Path,
    nodes: usize,
    c: &Comparison,
    cases: &mut Vec<CaseResult>,
) -> Result<()> {
    if let Some((compared, differ, broken)) = damage_per_step(log, &pout.join("energy.csv"), nodes)?
    {
        cases.push(lammps_result(
            format!("{name}: damage per step"),
            format!("steps (of {compared}) where the summed damage (relative 1e-12) or the number of damaged nodes differs; {broken} bonds broken at the end"),
            differ as f64,
            0.0,
            compared > 0 && differ == 0,
        ));
    }
    let mismatched: usize = c.damage_mismatch.iter().map(|(_, ids)| ids.len()).sum();
    cases.push(lammps_result(
        format!("{name}: damage"),
        "nodes damaged in one code and not the other, summed over frames".into(),
        mismatched as f64,
        0.0,
        dumps_compared(c) && mismatched == 0,
    ));
    Ok(())
}

/// A LAMMPS case without a series.
fn lammps_result(
    name: String,
    metric: String,
    value: f64,
    tolerance: f64,
    passed: bool,
) -> CaseResult {
    CaseResult {
        name,
        kind: "lammps".into(),
        metric,
        value,
        tolerance,
        passed,
        series: Vec::new(),
        axes: SeriesAxes::default(),
    }
}

/// Whether a comparison of two dumps compared anything without error.
fn dumps_compared(c: &Comparison) -> bool {
    c.errors.is_empty() && !c.steps.is_empty()
}

/// The live LAMMPS dump must reproduce the committed reference (1e-12).
fn live_case(name: &str, committed: &Path, live: &Path, fields: &[&str]) -> Result<CaseResult> {
    let opts = CompareOptions {
        fields: Some(fields),
        partial: Partial::Refuse,
        ..CompareOptions::default()
    };
    let drift = compare_with(
        &read_dump(committed)?,
        &read_dump(live)?,
        &opts,
        ["committed LAMMPS dump", "live LAMMPS dump"],
    );
    let agree = drift.errors.is_empty() && drift.damage_mismatch.is_empty();
    Ok(lammps_result(
        format!("{name}: live LAMMPS vs committed reference"),
        "max-norm relative difference, live vs committed LAMMPS dump".into(),
        if agree { drift.worst } else { f64::INFINITY },
        1e-12,
        agree && drift.worst <= 1e-12,
    ))
}

/// perinet's dump against LAMMPS's: the worst max-norm relative
/// difference, and per step the worst over fields as the series.
fn dump_case(name: &str, c: &Comparison, tolerance: f64) -> CaseResult {
    let ok = dumps_compared(c);
    let mut series: Vec<(u64, f64)> = Vec::new();
    for f in &c.fields {
        match series.last_mut() {
            Some(last) if last.0 == f.step => last.1 = last.1.max(f.max_rel),
            _ => series.push((f.step, f.max_rel)),
        }
    }
    CaseResult {
        name: name.to_string(),
        kind: "lammps".into(),
        metric: format!(
            "max-norm relative difference of x, v, f over {} frames",
            c.steps.len()
        ),
        value: if ok { c.worst } else { f64::INFINITY },
        tolerance,
        passed: ok && c.worst <= tolerance,
        series: series.into_iter().map(|(s, v)| (s as f64, v)).collect(),
        axes: SeriesAxes::lammps(),
    }
}
