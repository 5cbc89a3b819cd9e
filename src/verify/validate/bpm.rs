//! The bpm cases of `perinet validate`: the paper's scenes node by node
//! against LAMMPS `bond_style bpm/spring` (the `export-lammps --bonds bpm`
//! deck), and one of them on two MPI ranks.
//!
//! A bpm case is a folder `lammps_inputs/bpm_<name>/` with `scene.toml`
//! (a paper scene with `run.break_rule = "bpm"`, a fixed step and the
//! compared step range) and the exported `in.lammps` (committed: a test
//! checks it is what the exporter writes). The large files it reads (data,
//! bond coefficients, van der Waals table) are exported at validation
//! time. The committed reference is LAMMPS's `log.lammps` (its thermo
//! table: kinetic, potential and bond energy and the intact bonds summed
//! over atoms) in `validation/reference/<case>/`; the live run must
//! reproduce it (1e-12), and without LAMMPS perinet's `energy.csv` is
//! compared with it.
//!
//! Compared live, every dump frame: positions, velocities and force
//! densities (max-norm relative, the case's tolerance: `# Tolerance:` in
//! its scene, else [`super::TOLERANCE`]) and each node's intact bonds
//! (LAMMPS compute nbond/atom against perinet's `c_nbond` column, exactly);
//! every thermo step, the intact bonds. A scene line `# MPI: N` also runs
//! the deck on N ranks (`mpirun` beside `lmp`, or `$PERINET_MPIRUN`) and
//! compares that run with the one-rank run and with perinet. perinet's run
//! is also held to its own energy ledger ([`super::ledger_case`]).

use super::{case_tolerance, process, read_thermo, run_case, CaseResult, Replacement, SeriesAxes};
use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use crate::interop::lammps::bpm::{export_bpm, BPM_MARK};
use crate::interop::lammps::{compare_with, read_dump, CompareOptions, Damage, DumpFrame};
use crate::io::output::write_atomic;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The compared fields.
const FIELDS: [&str; 9] = ["x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz"];

/// The thermo columns the live run must reproduce from the committed log.
const THERMO: [&str; 4] = ["KinEng", "PotEng", "E_bond", "c_nbsum"];

/// The bpm case folders under `root/lammps_inputs` (a `scene.toml` and an
/// `in.lammps` written by the bpm exporter), sorted.
pub fn case_names(root: &Path) -> Result<Vec<String>> {
    super::case_dirs(root, |dir| {
        std::fs::read_to_string(dir.join("in.lammps")).is_ok_and(|d| d.starts_with(BPM_MARK))
    })
}

/// The MPI ranks a case asks for (`# MPI: N` in its scene), if any.
fn case_ranks(scene_text: &str) -> Option<usize> {
    scene_text
        .lines()
        .filter_map(|l| l.strip_prefix("# MPI:"))
        .find_map(|t| t.split_whitespace().next()?.parse().ok())
}

/// `mpirun`: `$PERINET_MPIRUN`, else the one beside `lmp`, else on PATH.
fn mpirun(lmp: &Path) -> PathBuf {
    if let Some(p) = std::env::var_os("PERINET_MPIRUN") {
        return PathBuf::from(p);
    }
    lmp.parent()
        .map(|d| d.join("mpirun"))
        .filter(|p| p.is_file())
        .unwrap_or_else(|| PathBuf::from("mpirun"))
}

/// Exports the case's large files into `work` beside the committed deck
/// and runs LAMMPS there (on `ranks` MPI ranks when above 1), killed after
/// [`super::DEFAULT_TIMEOUT_S`] (see [`run_lammps_with`]).
pub fn run_lammps(lmp: &Path, deck: &str, scene: &Scene, work: &Path, ranks: usize) -> Result<()> {
    let timeout = Duration::from_secs(super::DEFAULT_TIMEOUT_S);
    run_lammps_with(lmp, deck, scene, work, ranks, timeout)
}

/// Exports the case's large files into `work` beside the committed deck
/// and runs LAMMPS there (on `ranks` MPI ranks when above 1, through
/// `mpirun`: `$PERINET_MPIRUN`, else the one beside `lmp`, else on PATH),
/// killed with every process it started after `timeout`. The dump and log
/// an earlier run left are removed first, and a run that writes either not
/// is an error naming the file; a program that cannot be started is an
/// error naming it (`mpirun` or LAMMPS).
pub fn run_lammps_with(
    lmp: &Path,
    deck: &str,
    scene: &Scene,
    work: &Path,
    ranks: usize,
    timeout: Duration,
) -> Result<()> {
    std::fs::create_dir_all(work).map_err(|e| Error::io(work, e))?;
    process::clear_outputs(work, &super::LAMMPS_OUTPUTS)?;
    let sim = crate::sim::Simulation::from_scene(scene)?;
    export_bpm(scene, &sim, false)?.write_data(work)?;
    write_atomic(&work.join("in.lammps"), |w| {
        std::io::Write::write_all(w, deck.as_bytes())
    })?;
    let lmp = super::lmp_path(lmp)?;
    let args = ["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"];
    let (mut cmd, program, exe) = if ranks > 1 {
        let mpi = mpirun(&lmp);
        let mut c = std::process::Command::new(&mpi);
        c.arg("-np").arg(ranks.to_string()).arg(&lmp);
        (c, "mpirun", mpi)
    } else {
        (std::process::Command::new(&lmp), "LAMMPS", lmp.clone())
    };
    cmd.args(args).current_dir(work);
    let status = process::run_with_timeout(&mut cmd, program, &exe, timeout).map_err(|e| {
        match e {
            Error::External { program, message } if ranks > 1 => Error::External {
                program,
                message: format!(
                    "{message} (to run LAMMPS `{}` on {ranks} ranks; mpirun is $PERINET_MPIRUN, else the one beside LAMMPS, else on PATH)",
                    lmp.display()
                ),
            },
            e => e,
        }
    })?;
    if !status.success() {
        return Err(Error::External {
            program: program.into(),
            message: format!(
                "`{}` ({ranks} ranks) failed in {} ({status}); see its log.lammps",
                exe.display(),
                work.display()
            ),
        });
    }
    process::expect_outputs(work, &super::LAMMPS_OUTPUTS, program, &exe)
}

/// A node-by-node comparison of two bpm dumps.
#[derive(Clone, Debug)]
pub struct BpmComparison {
    /// Steps compared.
    pub steps: Vec<u64>,
    /// Worst max-norm relative difference of x, v, f per step.
    pub worst: Vec<(u64, f64)>,
    /// Nodes whose intact bonds differ, summed over frames.
    pub nbond_mismatch: usize,
    /// Problems that make the dumps incomparable.
    pub errors: Vec<String>,
}

impl BpmComparison {
    /// The worst difference over all steps (∞ when incomparable).
    pub fn value(&self) -> f64 {
        if self.errors.is_empty() && !self.steps.is_empty() {
            self.worst.iter().map(|w| w.1).fold(0.0, f64::max)
        } else {
            f64::INFINITY
        }
    }

    /// Whether the fields agree within `tolerance` and every node has the
    /// same intact bonds in every frame.
    pub fn passed(&self, tolerance: f64) -> bool {
        self.value() <= tolerance && self.nbond_mismatch == 0
    }
}

/// Nodes whose `c_nbond` differs between frames a and b (every node when
/// either lacks the column).
fn nbond_mismatch(a: &DumpFrame, b: &DumpFrame) -> usize {
    match (a.column("c_nbond"), b.column("c_nbond")) {
        (Some(ka), Some(kb)) => a
            .rows
            .iter()
            .zip(&b.rows)
            .filter(|(ra, rb)| ra[ka] != rb[kb])
            .count(),
        _ => a.rows.len().max(1),
    }
}

/// Compares two bpm dumps (LAMMPS's first) frame by frame.
pub fn compare_dumps(
    a: &BTreeMap<u64, DumpFrame>,
    b: &BTreeMap<u64, DumpFrame>,
    names: [&str; 2],
) -> BpmComparison {
    // Intact bonds are compared instead of damage (a bpm dump has none).
    let opts = CompareOptions {
        fields: Some(&FIELDS),
        damage: Damage::Skip,
        ..CompareOptions::default()
    };
    let c = compare_with(a, b, &opts, names);
    let mut worst: Vec<(u64, f64)> = Vec::new();
    for f in &c.fields {
        match worst.last_mut() {
            Some(last) if last.0 == f.step => last.1 = last.1.max(f.max_rel),
            _ => worst.push((f.step, f.max_rel)),
        }
    }
    let nbond = c.steps.iter().map(|s| nbond_mismatch(&a[s], &b[s])).sum();
    BpmComparison {
        steps: c.steps,
        worst,
        nbond_mismatch: nbond,
        errors: c.errors,
    }
}

/// The steps compared, as "steps A–B (N frames)".
fn range(steps: &[u64]) -> String {
    match (steps.first(), steps.last()) {
        (Some(a), Some(b)) => format!("steps {a}–{b} ({} frames)", steps.len()),
        _ => "no step".into(),
    }
}

/// The case results of one comparison: fields (with the per-frame series)
/// and intact bonds per node.
fn comparison_cases(name: &str, what: &str, c: &BpmComparison, tol: f64) -> Vec<CaseResult> {
    let mut first = CaseResult {
        name: name.to_string(),
        kind: "lammps".into(),
        metric: format!(
            "{what}: max-norm relative difference of x, v, f over {}",
            range(&c.steps)
        ),
        value: c.value(),
        tolerance: tol,
        passed: c.value() <= tol,
        series: c.worst.iter().map(|&(s, v)| (s as f64, v)).collect(),
        axes: SeriesAxes {
            label: what.to_string(),
            ..SeriesAxes::lammps()
        },
    };
    if !c.errors.is_empty() {
        first
            .metric
            .push_str(&format!(" ({})", c.errors.join("; ")));
    }
    let bonds = CaseResult {
        name: format!("{name}: intact bonds per node"),
        kind: "lammps".into(),
        metric: format!(
            "{what}: nodes whose intact bond count differs, summed over {}",
            range(&c.steps)
        ),
        value: c.nbond_mismatch as f64,
        tolerance: 0.0,
        passed: c.nbond_mismatch == 0 && !c.steps.is_empty(),
        series: Vec::new(),
        axes: SeriesAxes::default(),
    };
    vec![first, bonds]
}

/// Per thermo step of `log`: does LAMMPS's c_nbsum (twice the intact
/// bonds) equal 2 (bonds − broken) of perinet's energy.csv? Returns (steps
/// compared, steps differing, broken bonds at the last).
fn intact_per_step(log: &Path, energy_csv: &Path, bonds: usize) -> Result<(usize, usize, u64)> {
    let lmp = read_thermo(log)?;
    let mut rd = csv::Reader::from_path(energy_csv).map_err(|e| super::csv_error(energy_csv, e))?;
    let hdr = rd
        .headers()
        .map_err(|e| super::csv_error(energy_csv, e))?
        .clone();
    let col = |n: &str| hdr.iter().position(|h| h == n);
    let (Some(cs), Some(cb)) = (col("step"), col("broken_bonds")) else {
        return Ok((0, 0, 0));
    };
    let (mut compared, mut differ, mut broken) = (0, 0, 0);
    for r in rd.records() {
        let r = r.map_err(|e| super::csv_error(energy_csv, e))?;
        let num = |c: usize| r.get(c).and_then(|v| v.parse::<u64>().ok());
        let (Some(step), Some(b)) = (num(cs), num(cb)) else {
            continue;
        };
        let Some(row) = lmp.get(&step) else { continue };
        let Some(nb) = row.iter().find(|x| x.0 == "c_nbsum").map(|x| x.1) else {
            continue;
        };
        compared += 1;
        broken = b;
        if nb != 2.0 * (bonds as f64 - b as f64) {
            differ += 1;
        }
    }
    Ok((compared, differ, broken))
}

/// The largest relative difference of the [`THERMO`] columns between two
/// logs over the steps both have (∞ when they share none).
fn thermo_drift(a: &Path, b: &Path) -> Result<f64> {
    let (ta, tb) = (read_thermo(a)?, read_thermo(b)?);
    let mut worst: f64 = 0.0;
    let mut any = false;
    for (step, ra) in &ta {
        let Some(rb) = tb.get(step) else { continue };
        for name in THERMO {
            let get = |r: &Vec<(String, f64)>| r.iter().find(|x| x.0 == name).map(|x| x.1);
            if let (Some(x), Some(y)) = (get(ra), get(rb)) {
                any = true;
                worst = worst.max((x - y).abs() / x.abs().max(1e-300));
            }
        }
    }
    Ok(if any { worst } else { f64::INFINITY })
}

/// A pass/fail case with a count as its value.
fn count_case(name: String, metric: String, value: usize, compared: bool) -> CaseResult {
    CaseResult {
        name,
        kind: "lammps".into(),
        metric,
        value: value as f64,
        tolerance: 0.0,
        passed: compared && value == 0,
        series: Vec::new(),
        axes: SeriesAxes::default(),
    }
}

/// Runs every bpm case under `root` into `out` (LAMMPS live when `lmp`
/// is given, each process killed after `timeout`).
pub fn cases(
    root: &Path,
    out: &Path,
    lmp: Option<&Path>,
    timeout: Duration,
) -> Result<Vec<CaseResult>> {
    let mut results = Vec::new();
    for name in case_names(root)? {
        results.extend(one_case(root, out, lmp, &name, timeout)?);
    }
    Ok(results)
}

/// One bpm case: perinet's run, then LAMMPS (live) or its committed log;
/// last, perinet's energy ledger ([`super::ledger_case`]).
fn one_case(
    root: &Path,
    out: &Path,
    lmp: Option<&Path>,
    name: &str,
    timeout: Duration,
) -> Result<Vec<CaseResult>> {
    let dir = root.join("lammps_inputs").join(name);
    let scene_path = dir.join("scene.toml");
    let text = std::fs::read_to_string(&scene_path).map_err(|e| Error::io(&scene_path, e))?;
    let scene = Scene::from_file(&scene_path, &[])?;
    let tol = case_tolerance(&text);
    let pout = out.join(name).join("perinet");
    let summary = run_case(&scene, &pout)?;
    let bonds = summary.bonds;
    let committed = root
        .join("validation/reference")
        .join(name)
        .join("log.lammps");
    let mut res = Vec::new();
    let log = match lmp {
        Some(l) => {
            let deck_path = dir.join("in.lammps");
            let deck = std::fs::read_to_string(&deck_path).map_err(|e| Error::io(&deck_path, e))?;
            let work = out.join(name).join("lammps");
            run_lammps_with(l, &deck, &scene, &work, 1, timeout)?;
            res.push(live_vs_committed(
                name,
                &committed,
                &work.join("log.lammps"),
            ));
            let theirs = read_dump(&work.join("dump.lammpstrj"))?;
            let ours = read_dump(&pout.join("dump.lammpstrj"))?;
            let c = compare_dumps(&theirs, &ours, ["LAMMPS dump", "perinet dump"]);
            res.extend(comparison_cases(name, "perinet vs LAMMPS", &c, tol));
            if let Some(n) = case_ranks(&text) {
                let lammps = Lammps { lmp: l, timeout };
                res.extend(mpi_cases(
                    lammps, &deck, &scene, out, name, n, &theirs, &ours, tol,
                )?);
            }
            work.join("log.lammps")
        }
        None => committed,
    };
    let (compared, differ, broken) = intact_per_step(&log, &pout.join("energy.csv"), bonds)?;
    res.push(count_case(
        format!("{name}: intact bonds per step"),
        format!("thermo steps (of {compared}) where LAMMPS's intact bonds differ from perinet's; {broken} of {bonds} bonds broken at the end"),
        differ,
        compared > 0,
    ));
    res.push(super::ledger_case(name, &summary));
    Ok(res)
}

/// The live LAMMPS thermo (`live` log) against the committed one: their
/// largest relative difference of ke, pe, ebond and the intact bonds
/// within 1e-12. A missing or unreadable committed log fails the case.
fn live_vs_committed(name: &str, committed: &Path, live: &Path) -> CaseResult {
    let drift = thermo_drift(committed, live).unwrap_or(f64::INFINITY);
    CaseResult {
        name: format!("{name}: live LAMMPS vs committed reference"),
        kind: "lammps".into(),
        metric: "largest relative difference of ke, pe, ebond and the intact bonds, live vs committed LAMMPS thermo".into(),
        value: drift,
        tolerance: 1e-12,
        passed: drift <= 1e-12,
        series: Vec::new(),
        axes: SeriesAxes::default(),
    }
}

/// The LAMMPS executable and the time limit of each of its runs.
#[derive(Clone, Copy)]
struct Lammps<'a> {
    /// The executable.
    lmp: &'a Path,
    /// The time limit of one run.
    timeout: Duration,
}

/// The MPI run of a case on `ranks` ranks against the one-rank LAMMPS
/// dump and against perinet's.
#[allow(clippy::too_many_arguments)]
fn mpi_cases(
    lammps: Lammps,
    deck: &str,
    scene: &Scene,
    out: &Path,
    name: &str,
    ranks: usize,
    one_rank: &BTreeMap<u64, DumpFrame>,
    ours: &BTreeMap<u64, DumpFrame>,
    tol: f64,
) -> Result<Vec<CaseResult>> {
    let work = out.join(name).join(format!("lammps_np{ranks}"));
    run_lammps_with(lammps.lmp, deck, scene, &work, ranks, lammps.timeout)?;
    let mpi = read_dump(&work.join("dump.lammpstrj"))?;
    let mut res = Vec::new();
    let what = format!("LAMMPS on {ranks} MPI ranks vs 1 rank");
    // The same arithmetic in another order: the plain tolerance, whatever
    // the case's (a table interpolates alike on every rank).
    let c = compare_dumps(one_rank, &mpi, ["1-rank LAMMPS dump", "MPI LAMMPS dump"]);
    let name_mpi = format!("{name}: MPI {ranks} ranks vs 1 rank");
    res.extend(comparison_cases(&name_mpi, &what, &c, super::TOLERANCE));
    let what = format!("perinet vs LAMMPS on {ranks} MPI ranks");
    let c = compare_dumps(&mpi, ours, ["MPI LAMMPS dump", "perinet dump"]);
    res.extend(comparison_cases(
        &format!("{name}: MPI {ranks} ranks vs perinet"),
        &what,
        &c,
        tol,
    ));
    Ok(res)
}

/// Runs every bpm case for [`super::update_references`]: its deck,
/// exported again from `scene.toml` into `work/<case>/`, run there by
/// LAMMPS (`lmp`, killed after `timeout`), and the new `log.lammps`
/// checked ([`super::check_log`], and its thermo table has the columns the
/// validation compares). Nothing committed is written; returns the cases
/// and the files to replace (the deck, and
/// `validation/reference/<case>/log.lammps`).
pub fn stage_references(
    root: &Path,
    work: &Path,
    lmp: &Path,
    timeout: Duration,
) -> Result<(Vec<String>, Vec<Replacement>)> {
    let names = case_names(root)?;
    let mut staged = Vec::new();
    for name in &names {
        let dir = root.join("lammps_inputs").join(name);
        let scene = Scene::from_file(&dir.join("scene.toml"), &[])?;
        let sim = crate::sim::Simulation::from_scene(&scene)?;
        let deck = export_bpm(&scene, &sim, false)?.deck;
        let case_work = work.join(name);
        run_lammps_with(lmp, &deck, &scene, &case_work, 1, timeout)?;
        let log = case_work.join("log.lammps");
        super::check_log(&log)?;
        let thermo = read_thermo(&log)?;
        let has_all = thermo
            .values()
            .next()
            .is_some_and(|row| THERMO.iter().all(|c| row.iter().any(|x| x.0 == *c)));
        if !has_all {
            return Err(Error::DataParse {
                path: log.display().to_string(),
                message: format!(
                    "not a bpm reference log: its thermo table lacks one of {}",
                    THERMO.join(", ")
                ),
            });
        }
        staged.push(Replacement {
            new: case_work.join("in.lammps"),
            committed: dir.join("in.lammps"),
        });
        staged.push(Replacement {
            new: log,
            committed: root
                .join("validation/reference")
                .join(name)
                .join("log.lammps"),
        });
    }
    Ok((names, staged))
}
