//! Running a scene to files: the driver behind `perinet run`, with
//! periodic checkpoints and `--resume`.
//!
//! `DIR/` receives `scene.toml` (the scene as run, overrides applied),
//! `energy.csv`, `frame_NNNN.vtk` and `dump.lammpstrj` at the scene's frame
//! times and at the end, `checkpoint.bin`, and `summary.json`.

use crate::checkpoint::{self, CheckpointMeta};
use crate::error::{Error, Result};
use crate::output::run_files::{
    dump_frame, energy_header, energy_row, write_frame_vtk, AppendFile, Prefix, RecordLayout,
};

use crate::output::lock::DirLock;
use crate::output::{create_out_dir, write_atomic};
use crate::scene::Scene;
use crate::schedule::{frame_steps, total_steps};
use crate::sim::Simulation;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of a run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Steps (overrides the scene).
    pub steps: Option<u64>,
    /// No progress output.
    pub quiet: bool,
    /// Stop after this many steps of this invocation (tests of resume).
    pub stop_after: Option<u64>,
    /// A fresh run into a directory holding a run's outputs
    /// ([`RUN_FILES`]) removes those files first instead of refusing
    /// (`--force`); no other file is touched.
    pub force: bool,
    /// The user's scene file: a run refuses `out` equal to its directory,
    /// so that the file is never overwritten.
    pub scene_file: Option<PathBuf>,
    /// Run through the ledger's blow-up detector
    /// ([`crate::sim::Energies::blow_up`]) to the end, warning (unless
    /// quiet) instead of stopping as unstable (`--accept-untrusted`). A
    /// non-finite value or a runaway node still stops the run.
    pub accept_untrusted: bool,
}

/// The files a run writes into its directory (besides `frame_NNNN.vtk`):
/// a fresh run refuses a directory holding any of them (or a frame) unless
/// [`RunOptions::force`], which removes these and the frames only.
pub const RUN_FILES: [&str; 5] = [
    "scene.toml",
    "energy.csv",
    "dump.lammpstrj",
    "checkpoint.bin",
    "summary.json",
];

/// Whether `name` is one of the frames a run writes (`frame_NNNN.vtk`).
fn is_frame_file(name: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|r| r.strip_suffix(".vtk"))
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// The run outputs present in `dir` (names, sorted).
fn run_outputs(dir: &Path) -> Result<Vec<String>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if RUN_FILES.contains(&name.as_str()) || is_frame_file(&name) {
            out.push(name);
        }
    }
    out.sort();
    Ok(out)
}

/// Checks `opts.out` for a fresh run before anything is written: not the
/// directory of the user's scene file, and no earlier run's outputs unless
/// `force` (which removes them, and only them).
fn prepare_out_dir(opts: &RunOptions) -> Result<()> {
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
    let found = run_outputs(out)?;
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
    let Ok(text) = crate::scene::read_scene_text(path) else {
        return false;
    };
    Scene::from_toml_str(&text, &path.display().to_string(), &[])
        .ok()
        .and_then(|s| toml::to_string(&s).ok())
        .is_some_and(|t| t == text)
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// `completed`, `stopped` (by `stop_after`), `unstable` (stopped by an
    /// instability: a non-finite value, a runaway node or the ledger's
    /// blow-up detector, [`crate::sim::Energies::blow_up`]) or
    /// `energy_not_conserved` (ran to its end, and the energy ledger
    /// failed: `energy_conserved` is false). `perinet run` exits 0 only for
    /// `completed` (3 for `unstable`, 1 for `energy_not_conserved`).
    pub status: String,
    /// Why the run is not to be trusted, `None` (`null`) when it is: the
    /// error of an unstable run; the ledger's verdict of a run whose
    /// ledger failed (with the blow-up the detector saw, when
    /// [`RunOptions::accept_untrusted`] ran through it). The one line
    /// `perinet run` prints.
    pub error: Option<String>,
    /// Nodes.
    pub nodes: usize,
    /// Bonds (each counted once).
    pub bonds: usize,
    /// Memory per bond entry, bytes.
    pub bytes_per_bond_entry: f64,
    /// Peak resident memory of this invocation's process up to the
    /// summary (`VmHWM` of /proc/self/status), bytes; `None` (`null`)
    /// where the system does not report it.
    pub peak_rss_bytes: Option<u64>,
    /// `peak_rss_bytes` per node, bytes.
    pub peak_rss_bytes_per_node: Option<f64>,
    /// `peak_rss_bytes` per directed bond entry (a bond is two entries,
    /// one in each node's row), bytes.
    pub peak_rss_bytes_per_bond_entry: Option<f64>,
    /// Steps reached.
    pub steps: u64,
    /// Time step at step 0, ns.
    pub dt: f64,
    /// Whether the time step followed the pairs (`run.adaptive_dt`).
    pub adaptive_dt: bool,
    /// Smallest and largest time step of the run, ns.
    pub dt_min: f64,
    /// Largest time step of the run, ns.
    pub dt_max: f64,
    /// Times the adaptive time step changed.
    pub dt_updates: u64,
    /// What set the time step at its last update.
    pub dt_limit: crate::sim::StepLimit,
    /// Stable time step of the bonds, ns.
    pub stable_dt: f64,
    /// Stable time step with the pair terms' stiffness at step 0, ns
    /// ([`crate::sim::Simulation::stable_dt_pairs`]); `null` without pair
    /// terms.
    pub stable_dt_pairs: Option<f64>,
    /// Whether a fixed step (not adaptive) exceeded `stable_dt_pairs`:
    /// such a run is likely to lose energy, and was warned of.
    pub dt_above_pair_limit: bool,
    /// Simulated time, ns.
    pub time_ns: f64,
    /// Wall time of this invocation, s.
    pub wall_seconds: f64,
    /// Node updates per second.
    pub node_steps_per_second: f64,
    /// Bond entries evaluated per second (each bond twice).
    pub bond_updates_per_second: f64,
    /// Broken bonds.
    pub broken_bonds: usize,
    /// Energy carried off by broken bonds, aJ.
    pub broken_energy: f64,
    /// Largest |ledger residual| over the rows of `energy.csv`, aJ.
    pub max_abs_residual: f64,
    /// Largest kinetic energy over the rows of `energy.csv`, aJ.
    pub max_kinetic: f64,
    /// `max_abs_residual / max_kinetic`: the energy ledger's verdict on
    /// the run (see [`LEDGER_WARN`]).
    pub residual_ratio: f64,
    /// Whether `residual_ratio` stayed within [`LEDGER_WARN`] and the run
    /// did not go unstable (an unstable run is never energy-conserving,
    /// even when only the row of step 0, residual 0, was written).
    pub energy_conserved: bool,
    /// Step of the first `energy.csv` row whose |residual| exceeded
    /// [`LEDGER_WARN`] × the largest kinetic energy up to that row, or
    /// `None` (`null`) when `residual_ratio` is within it (an early excursion while
    /// the kinetic energy is still small does not mark a run the ledger
    /// passes). Named by the run's warning.
    pub energy_violation_step: Option<u64>,
    /// Neighbor-list builds per force term (terms without lists: 0).
    pub neighbor_builds: Vec<(String, u64)>,
    /// Rayon threads.
    pub threads: usize,
    /// perinet version.
    pub perinet_version: String,
}

/// Largest ledger residual, relative to the largest kinetic energy, of a
/// run the summary calls energy-conserving: 1 %. Velocity Verlet's error
/// at the safety factors the presets use is orders of magnitude below it
/// (`validation/TRADEOFF.md`); a run above it has lost or gained energy
/// that no term accounts for, and is not to be trusted.
pub const LEDGER_WARN: f64 = 0.01;

struct Outputs {
    energy: AppendFile,
    /// `dump.lammpstrj`, unless the scene sets `run.dump = false`.
    dump: Option<AppendFile>,
    /// Encoding of the VTK frames (`run.frame_format`).
    frame_format: crate::scene::FrameFormat,
    frames_written: usize,
    max_abs_residual: f64,
    max_kinetic: f64,
    /// Step of the first row over the ledger's bound (see
    /// [`Summary::energy_violation_step`]).
    violation_step: Option<u64>,
    /// FNV-1a 64 of the run's `scene.toml` text.
    fingerprint: u64,
    /// The input files the run read (its `[[lammps_data]]`), by content.
    inputs: Vec<checkpoint::InputDigest>,
}

impl Outputs {
    /// Appends a row of `energy.csv` and follows the ledger's extremes.
    fn energy_row(&mut self, e: &crate::sim::Energies) -> Result<()> {
        self.max_abs_residual = self.max_abs_residual.max(e.residual.abs());
        self.max_kinetic = self.max_kinetic.max(e.kinetic);
        if self.violation_step.is_none() && e.residual.abs() > LEDGER_WARN * self.max_kinetic {
            self.violation_step = Some(e.step);
        }
        self.energy.append(energy_row(e).as_bytes())
    }
}

/// Where a run stops: after a number of steps, or (an adaptive time step
/// with a duration) once the simulated time reaches the duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// Last step (u64::MAX when the run is bounded by time).
    pub steps: u64,
    /// Duration, ns, when the run is bounded by time.
    pub duration_ns: Option<f64>,
}

impl Stop {
    /// The stop of a scene's run: `--steps` or `run.steps` as steps; with
    /// an adaptive step, `run.duration_ns` as time; otherwise
    /// round(duration / dt) steps.
    pub fn of(scene: &Scene, sim: &Simulation, over: Option<u64>) -> Result<Stop> {
        if sim.adaptive() && over.or(scene.run.steps).is_none() {
            if let Some(d) = scene.run.duration_ns {
                return Ok(Stop {
                    steps: u64::MAX,
                    duration_ns: Some(d),
                });
            }
        }
        Ok(Stop {
            steps: total_steps(scene, sim.dt(), over)?,
            duration_ns: None,
        })
    }
    /// Whether the step after the current one is the last: its step is
    /// `steps`, or its time is within half a step of the duration.
    fn next_is_last(&self, sim: &Simulation) -> bool {
        let next = sim.state().step + 1;
        next >= self.steps
            || self
                .duration_ns
                .is_some_and(|d| sim.time() + 1.5 * sim.dt() >= d)
    }
    /// Whether the run has reached its end.
    fn reached(&self, sim: &Simulation) -> bool {
        sim.state().step >= self.steps
            || self
                .duration_ns
                .is_some_and(|d| sim.time() + 0.5 * sim.dt() >= d)
    }
}

/// Runs a scene from the start, writing into `opts.out`.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary> {
    let mut sim = Simulation::from_scene(scene)?;
    let stop = Stop::of(scene, &sim, opts.steps)?;
    // The set-up evaluation computed the energies of step 0: a state whose
    // energy is not finite is refused before anything is written.
    let e0 = sim.energies();
    if let Some((col, v)) = e0.non_finite() {
        return Err(initial_state_error(scene, &col, v));
    }
    let (data, inputs) = input_files(scene)?;
    // Everything that can fail on input has been checked: take the
    // directory (one process owns it), then look at and create the files.
    create_out_dir(&opts.out)?;
    let _lock = DirLock::acquire(&opts.out, "perinet run")?;
    prepare_out_dir(opts)?;
    let mut stored = scene.clone();
    stored.lammps_data = data;
    if stop.duration_ns.is_none() {
        // The steps replace the duration (a scene may not give both).
        stored.run.steps = Some(stop.steps);
        stored.run.duration_ns = None;
    }
    let text = toml::to_string(&stored).map_err(|e| Error::Output(format!("scene.toml: {e}")))?;
    let fingerprint = checkpoint::fnv1a64(text.as_bytes());
    write_atomic(&opts.out.join("scene.toml"), |w| {
        w.write_all(text.as_bytes())
    })?;
    let mut outs = Outputs {
        energy: AppendFile::create(&opts.out.join("energy.csv"))?,
        dump: scene
            .run
            .dump
            .then(|| AppendFile::create(&opts.out.join("dump.lammpstrj")))
            .transpose()?,
        frame_format: scene.run.frame_format,
        frames_written: 0,
        max_abs_residual: 0.0,
        max_kinetic: 0.0,
        violation_step: None,
        fingerprint,
        inputs,
    };
    outs.energy.append(energy_header(&sim).as_bytes())?;
    outs.energy_row(&e0)?;
    drive(scene, &mut sim, &mut outs, stop, opts)
}

/// The `[[lammps_data]]` of the scene as its stored `scene.toml` names
/// them (each path absolute, canonical), and the digests of their
/// content, which the checkpoints record. A path that is not valid UTF-8
/// is refused: TOML text cannot hold it, and the run could not be resumed.
fn input_files(
    scene: &Scene,
) -> Result<(
    Vec<crate::scene::LammpsDataSpec>,
    Vec<checkpoint::InputDigest>,
)> {
    let mut data = scene.lammps_data.clone();
    let mut inputs = Vec::new();
    for (k, d) in data.iter_mut().enumerate() {
        let field = format!("lammps_data[{k}].path");
        let p = scene.base_dir.join(&d.path);
        let canon = std::fs::canonicalize(&p).map_err(|e| Error::io(&p, e))?;
        let Some(name) = canon.to_str() else {
            return Err(Error::invalid(
                field,
                canon.display(),
                "is not valid UTF-8 (shown here with U+FFFD for its bytes): a run's scene.toml, TOML text, cannot record it, so the run could not be resumed; move the data file to a path of UTF-8 names",
            ));
        };
        d.path = name.to_string();
        inputs.push(checkpoint::InputDigest::of(&canon, name)?);
    }
    Ok((data, inputs))
}

/// The refusal of an initial state whose energy (column `col` of
/// `energy.csv`, value `v`) is not finite: when it is the kinetic energy,
/// it names the largest velocity the scene gives (an initial velocity or a
/// velocity boundary), which overflowed it.
fn initial_state_error(scene: &Scene, col: &str, v: f64) -> Error {
    let big = |a: &[f64; 3]| a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut given: Vec<(String, [f64; 3])> = Vec::new();
    if let Some(iv) = &scene.initial_velocity {
        given.push(("initial_velocity.velocity_from".into(), iv.velocity_from));
        given.push(("initial_velocity.velocity_to".into(), iv.velocity_to));
    }
    for (k, b) in scene.boundary.iter().enumerate() {
        if let Some(u) = b.velocity_nm_per_ns {
            given.push((format!("boundary[{k}].velocity_nm_per_ns"), u));
        }
    }
    let fastest = given
        .into_iter()
        .max_by(|a, b| big(&a.1).total_cmp(&big(&b.1)));
    match fastest {
        Some((field, u)) if matches!(col, "kinetic" | "total" | "residual") => Error::invalid(
            field,
            format!("{u:?}"),
            format!("the {col} energy at step 0 is {v}: the velocity is too large for the energy to be a finite number (no energy.csv row may hold it)"),
        ),
        _ => Error::invalid(
            format!("energy.csv column `{col}` at step 0"),
            v,
            "the initial state's energy is not finite (an input overflowed it): refused before writing anything",
        ),
    }
}

/// Resumes the run in `dir` from its last checkpoint; the result is bit
/// for bit the one an uninterrupted run gives. Trusts only what it can
/// verify, and modifies nothing before every check has passed: it refuses
/// a `dir/scene.toml` edited since the run wrote it or a checkpoint of
/// another run (their scene fingerprints differ), an input file
/// (`[[lammps_data]]`) whose content changed, an `energy.csv` or dump
/// whose bytes up to the checkpoint's length are not the ones the run
/// wrote (or that is a symlink, not a regular file, or a hard link), a
/// checkpoint header that does not fit the files and the scene (a row,
/// frame or step count off), and a checkpoint of another perinet version.
/// A directory without a checkpoint is told so.
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<Summary> {
    let scene_path = dir.join("scene.toml");
    let ck_path = dir.join("checkpoint.bin");
    let present = |p: &Path| std::fs::symlink_metadata(p).is_ok();
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(Error::invalid(
                "--resume",
                dir.display(),
                "is not a directory: give the --out directory of a run",
            ))
        }
        Err(e) => return Err(Error::io(dir, e)),
    }
    // Nothing of a run there: refused before a lock file is made in it.
    if !present(&scene_path) && !present(&ck_path) {
        return Err(Error::invalid(
            "--resume",
            dir.display(),
            "is not a run directory: it holds no scene.toml and no checkpoint.bin (give the --out directory of a run)",
        ));
    }
    let _lock = DirLock::acquire(dir, "perinet run --resume")?;
    if !present(&ck_path) {
        return Err(no_checkpoint(dir, &scene_path));
    }
    for p in [&scene_path, &ck_path] {
        let m = std::fs::symlink_metadata(p).map_err(|e| Error::io(p, e))?;
        if !m.is_file() {
            return Err(Error::Checkpoint {
                path: p.clone(),
                message: "is a symlink or not a regular file: a resume reads only the regular files its run wrote".into(),
            });
        }
    }
    let text = crate::scene::read_scene_text(&scene_path)?;
    let fingerprint = checkpoint::fnv1a64(text.as_bytes());
    let meta = checkpoint::read_meta(&ck_path)?;
    let recorded = meta.scene_fingerprint;
    if recorded != fingerprint {
        return Err(Error::Checkpoint {
            path: ck_path,
            message: format!(
                "the scene changed: {} (fingerprint {fingerprint:016x}) is not the scene this checkpoint was written for ({recorded:016x}); it was edited since the run, or the checkpoint comes from another run",
                scene_path.display()
            ),
        });
    }
    let scene = Scene::from_file(&scene_path, &[])?;
    meta.check_bounds(&ck_path)?;
    check_inputs(&scene, &meta, &ck_path)?;
    let mut sim = Simulation::from_scene(&scene)?;
    let read = checkpoint::read(&ck_path, &mut sim)?;
    if read != meta {
        return Err(Error::Checkpoint {
            path: ck_path,
            message: "changed while it was read (another writer?): refusing to resume".into(),
        });
    }
    let header = energy_header(&sim);
    let energy = AppendFile::open_verified(
        &dir.join("energy.csv"),
        meta.energy_csv_len,
        meta.energy_csv_fnv,
        RecordLayout::EnergyCsv {
            header: header.trim_end_matches('\n'),
        },
    )?;
    let atoms = sim.model().len() as u64;
    let dump = scene
        .run
        .dump
        .then(|| {
            AppendFile::open_verified(
                &dir.join("dump.lammpstrj"),
                meta.dump_len,
                meta.dump_fnv,
                RecordLayout::Dump { atoms },
            )
        })
        .transpose()?;
    check_records(
        dir,
        &scene,
        &meta,
        &energy.prefix,
        dump.as_ref().map(|d| &d.prefix),
        &ck_path,
    )?;
    let ledger = ledger_of_csv(&dir.join("energy.csv"), meta.energy_csv_len)?;
    check_ledger(&meta, &ledger, &ck_path)?;
    if let Some(n) = opts.steps.filter(|n| *n < meta.step) {
        return Err(Error::invalid(
            "--steps",
            n,
            format!(
                "is before step {} of the checkpoint {}: the run is past it (give --steps {} or more)",
                meta.step,
                ck_path.display(),
                meta.step
            ),
        ));
    }
    // Every check has passed: from here on the directory is changed.
    let mut outs = Outputs {
        energy: energy.cut()?,
        dump: dump.map(|d| d.cut()).transpose()?,
        frame_format: scene.run.frame_format,
        frames_written: meta.frames_written,
        max_abs_residual: meta.max_abs_residual,
        max_kinetic: meta.max_kinetic,
        violation_step: ledger.violation_step,
        fingerprint,
        inputs: meta.inputs.clone(),
    };
    clear_after_checkpoint(dir, meta.frames_written)?;
    let opts = RunOptions {
        out: dir.to_path_buf(),
        ..opts.clone()
    };
    drive(
        &scene,
        &mut sim,
        &mut outs,
        stop_of(&meta, opts.steps),
        &opts,
    )
}

/// Where a resumed run stops: `--steps`, else where the checkpoint's run
/// was to stop.
fn stop_of(meta: &CheckpointMeta, steps: Option<u64>) -> Stop {
    match steps {
        Some(s) => Stop {
            steps: s,
            duration_ns: None,
        },
        None => Stop {
            steps: meta.total_steps,
            duration_ns: meta.duration_ns,
        },
    }
}

/// The refusal of `--resume dir` where no checkpoint was written yet,
/// naming the step of the first one (from `scene`, the run's scene.toml).
fn no_checkpoint(dir: &Path, scene: &Path) -> Error {
    let first = match Scene::from_file(scene, &[]).map(|s| s.run.checkpoint_every) {
        Ok(0) => " (its first checkpoint is at its end: run.checkpoint_every = 0)".to_string(),
        Ok(n) => format!(" (its first checkpoint is at step {n}, run.checkpoint_every)"),
        Err(_) => String::new(),
    };
    Error::invalid(
        "--resume",
        dir.display(),
        format!(
            "has no checkpoint.bin yet: the run was stopped before its first checkpoint{first}, or the directory is not a run directory; there is nothing to resume from: start it again with `perinet run SCENE --out {} --force`",
            dir.display()
        ),
    )
}

/// Checks that the input files the checkpoint recorded are the ones the
/// scene reads, with the content the run read; refuses, naming the file
/// that changed.
fn check_inputs(scene: &Scene, meta: &CheckpointMeta, ck: &Path) -> Result<()> {
    let named: Vec<&str> = scene.lammps_data.iter().map(|d| d.path.as_str()).collect();
    let recorded: Vec<&str> = meta.inputs.iter().map(|d| d.path.as_str()).collect();
    if named != recorded {
        return Err(Error::Checkpoint {
            path: ck.into(),
            message: format!(
                "records the input files {recorded:?}, the scene reads {named:?}: it belongs to another run"
            ),
        });
    }
    for (k, (d, digest)) in scene.lammps_data.iter().zip(&meta.inputs).enumerate() {
        digest.verify(
            &scene.base_dir.join(&d.path),
            &format!("lammps_data[{k}].path"),
        )?;
    }
    Ok(())
}

/// Checks the checkpoint's header against what `energy.csv` and the dump
/// hold up to its lengths (`energy` and `dump`, verified) and against the
/// frame files in `dir`: the last row is the one of the checkpoint's step
/// (rows come every `run.energy_every` steps), the dump's last frame the
/// one due at it (every `run.dump_every` steps), and each of the
/// `frames_written` frames is there.
fn check_records(
    dir: &Path,
    scene: &Scene,
    meta: &CheckpointMeta,
    energy: &Prefix,
    dump: Option<&Prefix>,
    ck: &Path,
) -> Result<()> {
    let bad = |m: String| Error::Checkpoint {
        path: ck.into(),
        message: format!("{m}: the header does not fit the run's files; refusing to resume"),
    };
    let step = meta.step;
    let every = scene.run.energy_every;
    let last = energy.last_step.unwrap_or(0);
    if last > step || (every > 0 && step - last >= every) {
        return Err(bad(format!(
            "energy.csv's first {} bytes (energy_csv_len) end with the row of step {last}, and the checkpoint is of step {step} (rows every {every} steps)",
            meta.energy_csv_len
        )));
    }
    match dump {
        Some(d) => {
            let every = scene.run.dump_every;
            let late = match d.last_step {
                Some(l) => l > step || (every > 0 && step - l >= every),
                None => every > 0 && step >= every,
            };
            if late {
                return Err(bad(format!(
                    "dump.lammpstrj's first {} bytes (dump_len) end with the frame of step {}, and the checkpoint is of step {step} (dump frames every {every} steps)",
                    meta.dump_len,
                    d.last_step.map_or("(none)".into(), |l| l.to_string())
                )));
            }
            if meta.frames_written as u64 > d.records {
                return Err(bad(format!(
                    "frames_written is {}, and dump.lammpstrj's first {} bytes hold {} frames (each frame writes one)",
                    meta.frames_written, meta.dump_len, d.records
                )));
            }
        }
        None if meta.dump_len != 0 => {
            return Err(bad(format!(
                "dump_len is {}, and the scene writes no dump (run.dump = false)",
                meta.dump_len
            )))
        }
        None => {}
    }
    if scene.run.frame_format != crate::scene::FrameFormat::None {
        for k in 0..meta.frames_written {
            let name = format!("frame_{k:04}.vtk");
            let p = dir.join(&name);
            if !std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
                return Err(bad(format!(
                    "frames_written is {}, and {name} is missing (or not a regular file)",
                    meta.frames_written
                )));
            }
        }
    }
    Ok(())
}

/// Before a resumed run goes on, removes what belongs to a later state than
/// the checkpoint's: `summary.json` (of an earlier invocation; a resumed run
/// killed before its end must not leave a "completed" beside it) and the
/// frames numbered from `frames_written` on (of a killed invocation past
/// the checkpoint), as `energy.csv` and the dump are truncated to it.
fn clear_after_checkpoint(dir: &Path, frames_written: usize) -> Result<()> {
    for name in run_outputs(dir)? {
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

/// The ledger's running extremes over the rows of an `energy.csv`: what
/// [`Outputs`] tracked while it wrote them.
#[derive(Debug, PartialEq)]
struct CsvLedger {
    max_abs_residual: f64,
    max_kinetic: f64,
    /// The step of the first row whose |residual| exceeds [`LEDGER_WARN`]
    /// × the largest kinetic energy up to it.
    violation_step: Option<u64>,
}

/// The ledger of the first `len` bytes of `energy.csv` (the rows a
/// checkpoint vouches for; their hash is checked before). Rows hold
/// shortest round-trip floats, so the extremes are the writer's bit for
/// bit.
fn ledger_of_csv(path: &Path, len: u64) -> Result<CsvLedger> {
    let mut l = CsvLedger {
        max_abs_residual: 0.0,
        max_kinetic: 0.0,
        violation_step: None,
    };
    crate::formats::energy_csv::ledger_rows(path, len, |step, kin, res| {
        // The same updates as `Outputs::energy_row`.
        l.max_abs_residual = l.max_abs_residual.max(res.abs());
        l.max_kinetic = l.max_kinetic.max(kin);
        if l.violation_step.is_none() && res.abs() > LEDGER_WARN * l.max_kinetic {
            l.violation_step = Some(step);
        }
    })?;
    Ok(l)
}

/// The checkpoint's ledger extremes must be those of the rows it vouches
/// for: a header edited with its checksum recomputed could otherwise turn
/// a failed ledger into a passed one.
fn check_ledger(meta: &CheckpointMeta, rows: &CsvLedger, ck_path: &Path) -> Result<()> {
    for (field, header, csv) in [
        (
            "max_abs_residual",
            meta.max_abs_residual,
            rows.max_abs_residual,
        ),
        ("max_kinetic", meta.max_kinetic, rows.max_kinetic),
    ] {
        if header.to_bits() != csv.to_bits() {
            return Err(Error::Checkpoint {
                path: ck_path.to_path_buf(),
                message: format!(
                    "its {field} ({header:e} aJ) is not that of the energy.csv rows it was written with ({csv:e} aJ): the header was edited"
                ),
            });
        }
    }
    Ok(())
}

fn write_checkpoint(dir: &Path, sim: &Simulation, outs: &Outputs, stop: Stop) -> Result<()> {
    outs.energy.sync()?;
    if let Some(d) = &outs.dump {
        d.sync()?;
    }
    let meta = CheckpointMeta {
        total_steps: stop.steps,
        duration_ns: stop.duration_ns,
        max_abs_residual: outs.max_abs_residual,
        max_kinetic: outs.max_kinetic,
        energy_csv_len: outs.energy.len(),
        dump_len: outs.dump.as_ref().map_or(0, AppendFile::len),
        energy_csv_fnv: outs.energy.hash(),
        dump_fnv: outs
            .dump
            .as_ref()
            .map_or(checkpoint::FNV_OFFSET, AppendFile::hash),
        inputs: outs.inputs.clone(),
        frames_written: outs.frames_written,
        scene_fingerprint: outs.fingerprint,
        ..CheckpointMeta::of(sim)
    };
    checkpoint::write(&dir.join("checkpoint.bin"), sim, &meta)
}

/// The steps of a run from the current state to `stop`, with its outputs
/// (energy rows, frames, dump frames, checkpoints, progress) and, at the
/// end, the last checkpoint and `summary.json`. An unstable run writes no
/// checkpoint and returns its error after the summary.
fn drive(
    scene: &Scene,
    sim: &mut Simulation,
    outs: &mut Outputs,
    stop: Stop,
    opts: &RunOptions,
) -> Result<Summary> {
    let mut steps = Steps {
        scene,
        opts,
        stop,
        frames: FramePlan::of(scene, sim, stop),
        blow_up: None,
    };
    if let Some(w) = pair_limit_warning(sim).filter(|_| fixed_dt_above_pairs(sim)) {
        // Printed quiet or not: the run is likely to be wrong.
        eprintln!("warning: {w}");
    }
    let start = Instant::now();
    let first = sim.state().step;
    let mut progress = Progress::new(opts.quiet, stop, sim, start);
    if first == 0 && steps.frames.at_zero(sim) {
        write_frame(sim, outs, &opts.out)?;
    }
    let ending = steps.run(sim, outs, &mut progress)?;
    progress.finish();
    if matches!(ending, Ending::Completed) && first == 0 && sim.state().step == 0 {
        // A run of zero steps ends where it starts: its end frame is the
        // state of step 0, written once (a fixed step's plan wrote it).
        if outs.frames_written == 0 {
            write_frame(sim, outs, &opts.out)?;
        }
    }
    if !matches!(ending, Ending::Unstable(_)) {
        write_checkpoint(&opts.out, sim, outs, stop)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let done = (sim.state().step - first) as f64;
    let blow_up = steps.blow_up.take();
    let summary = summarize(scene, sim, outs, &ending, blow_up.as_deref(), wall, done);
    // An unstable run's error is the caller's to report.
    let unstable = matches!(ending, Ending::Unstable(_));
    if let (false, false, Some(why)) = (unstable, opts.quiet, &summary.error) {
        eprintln!("warning: {why}");
    }
    let json = crate::formats::summary::to_text(&summary)?;
    write_atomic(&opts.out.join("summary.json"), |w| {
        w.write_all(json.as_bytes())
    })?;
    match ending {
        Ending::Unstable(e) => Err(e),
        _ => Ok(summary),
    }
}

/// When a run writes its frames. For a fixed time step at steps (each of
/// `run.frames_ns` rounded to a step, and the last step); with an adaptive
/// step by time: at the first step within half a step of each frame time,
/// and at the end (a step count from the step-0 dt would not be the
/// frame's time, nor the same after a resume).
struct FramePlan {
    /// Frames go by time (an adaptive step).
    by_time: bool,
    /// Frame steps, sorted (a fixed step).
    steps: Vec<u64>,
    /// Frame times before the duration, ns, sorted (an adaptive step).
    times: Vec<f64>,
}

impl FramePlan {
    fn of(scene: &Scene, sim: &Simulation, stop: Stop) -> FramePlan {
        let by_time = sim.adaptive();
        let steps = if by_time {
            Vec::new()
        } else {
            frame_steps(scene, sim.dt(), stop.steps)
        };
        let mut times: Vec<f64> = scene
            .run
            .frames_ns
            .iter()
            .copied()
            .filter(|t| by_time && stop.duration_ns.is_none_or(|d| *t < d))
            .collect();
        times.sort_by(f64::total_cmp);
        FramePlan {
            by_time,
            steps,
            times,
        }
    }
    /// Whether a frame is due at step 0.
    fn at_zero(&self, sim: &Simulation) -> bool {
        self.steps.first() == Some(&0) || self.times.first().is_some_and(|t| *t <= 0.5 * sim.dt())
    }
    /// Whether step `next` (the `last` of the run or not) writes a frame,
    /// `written` frames having been written.
    fn due(&self, next: u64, last: bool, sim: &Simulation, written: usize) -> bool {
        if !self.by_time {
            self.steps.binary_search(&next).is_ok()
        } else {
            // The frame due next (frames already written, the one at t = 0
            // included, are behind), or the end.
            let due = self
                .times
                .get(written)
                .is_some_and(|t| sim.time() + 1.5 * sim.dt() >= *t);
            due || last
        }
    }
}

/// How the step loop ended.
enum Ending {
    /// At the run's stop.
    Completed,
    /// After [`RunOptions::stop_after`] steps of this invocation.
    Stopped,
    /// Unstable, with the failure.
    Unstable(Error),
}

impl Ending {
    /// The summary's `status` of a run that ended so, its ledger
    /// `conserved` or not.
    fn status(&self, conserved: bool) -> &'static str {
        match self {
            Ending::Completed if conserved => "completed",
            Ending::Completed => "energy_not_conserved",
            Ending::Stopped => "stopped",
            Ending::Unstable(_) => "unstable",
        }
    }
}

/// What a run's steps follow: the scene's output settings, the options,
/// where it stops and when it writes frames.
struct Steps<'a> {
    scene: &'a Scene,
    opts: &'a RunOptions,
    stop: Stop,
    frames: FramePlan,
    /// The first blow-up the ledger's detector saw, at its step, when
    /// [`RunOptions::accept_untrusted`] runs through it.
    blow_up: Option<String>,
}

impl Steps<'_> {
    /// Steps until the stop (or `opts.stop_after` steps of this
    /// invocation, or an instability), each with its outputs, a checkpoint
    /// every `run.checkpoint_every` steps and the progress.
    fn run(
        &mut self,
        sim: &mut Simulation,
        outs: &mut Outputs,
        progress: &mut Progress,
    ) -> Result<Ending> {
        let first = sim.state().step;
        let ck_every = self.scene.run.checkpoint_every;
        while !self.stop.reached(sim) {
            if self
                .opts
                .stop_after
                .is_some_and(|k| sim.state().step - first >= k)
            {
                return Ok(Ending::Stopped);
            }
            if let Some(e) = self.advance(sim, outs)? {
                return Ok(Ending::Unstable(e));
            }
            if ck_every > 0 && sim.state().step.is_multiple_of(ck_every) {
                write_checkpoint(&self.opts.out, sim, outs, self.stop)?;
            }
            progress.update(self.stop, sim);
        }
        Ok(Ending::Completed)
    }

    /// One step and what it writes (its `energy.csv` row every
    /// `run.energy_every` steps and at the last, a frame, or a dump frame
    /// every `run.dump_every` steps); returns the error that makes the run
    /// unstable: the step's own, a row with a value that is not finite
    /// (not written, naming the column), or energies that show a blow-up
    /// ([`crate::sim::Energies::blow_up`], checked at every step that
    /// computes them; the step's outputs are not written), unless
    /// [`RunOptions::accept_untrusted`].
    fn advance(&mut self, sim: &mut Simulation, outs: &mut Outputs) -> Result<Option<Error>> {
        let every = self.scene.run.energy_every;
        let dump_every = self.scene.run.dump_every;
        let next = sim.state().step + 1;
        let last = self.stop.next_is_last(sim);
        let is_frame = self.frames.due(next, last, sim, outs.frames_written);
        let is_dump = !is_frame && dump_every > 0 && next.is_multiple_of(dump_every);
        let is_row = next.is_multiple_of(every) || last;
        let e = match sim.step(is_row || is_frame || is_dump) {
            Ok(Some(e)) => e,
            Ok(None) => return Ok(None),
            Err(e) => return Ok(Some(e)),
        };
        if let Some((col, v)) = e.non_finite() {
            return Ok(Some(sim.unstable(format!(
                "the energy.csv row of step {} would hold {col} = {v} (not written)",
                e.step
            ))));
        }
        if let Some(why) = e.blow_up(outs.max_kinetic) {
            let err = sim.unstable(format!("{why} (the step's outputs are not written)"));
            if !self.opts.accept_untrusted {
                return Ok(Some(err));
            }
            if self.blow_up.is_none() {
                if !self.opts.quiet {
                    eprintln!("warning: {err} (going on: --accept-untrusted)");
                }
                self.blow_up = Some(err.to_string());
            }
        }
        if is_row {
            outs.energy_row(&e)?;
        }
        if is_frame {
            write_frame(sim, outs, &self.opts.out)?;
        } else if is_dump {
            append_dump(sim, outs, &sim.model().damage())?;
        }
        Ok(None)
    }
}

/// The progress a run shows: a bar on a terminal, else (unless quiet) a
/// line every 5 s.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
    start: Instant,
    last_line: Instant,
}

impl Progress {
    fn new(quiet: bool, stop: Stop, sim: &Simulation, start: Instant) -> Progress {
        Progress {
            bar: progress_bar(quiet, stop, sim),
            quiet,
            start,
            last_line: Instant::now(),
        }
    }
    /// Shows the state after a step: the bar every 16 steps and at the end,
    /// or a line when 5 s have passed since the last.
    fn update(&mut self, stop: Stop, sim: &Simulation) {
        if let Some(b) = &self.bar {
            if sim.state().step.is_multiple_of(16) || stop.reached(sim) {
                b.set_position(bar_position(stop, sim));
                b.set_message(format!(
                    "t = {:.4} ns, broken {}",
                    sim.time(),
                    sim.model().broken_count()
                ));
            }
        } else if !self.quiet && self.last_line.elapsed().as_secs_f64() > 5.0 {
            self.last_line = Instant::now();
            eprintln!(
                "step {} t = {:.4} ns dt = {:.3e} ns broken bonds {} elapsed {:.1} s",
                sim.state().step,
                sim.time(),
                sim.dt(),
                sim.model().broken_count(),
                self.start.elapsed().as_secs_f64()
            );
        }
    }
    fn finish(self) {
        if let Some(b) = self.bar {
            b.finish_and_clear();
        }
    }
}

/// Whether the run's step is fixed (not adaptive) and above the pairs'
/// stable step at step 0.
fn fixed_dt_above_pairs(sim: &Simulation) -> bool {
    !sim.adaptive() && pair_limit(sim).is_some()
}

/// The stable step with the pair terms (`sim.stable_dt_pairs()`, ns) when
/// the step-0 time step is above it, else `None` (also without pair
/// terms).
fn pair_limit(sim: &Simulation) -> Option<f64> {
    let limit = sim.stable_dt_pairs()?;
    (sim.dt0() > limit).then_some(limit)
}

/// The warning of a step-0 time step above the stable step with the pair
/// terms (`sim.stable_dt_pairs()`), or `None` when it is below (or there are
/// no pair terms): what `perinet run` (for a fixed step) and
/// `perinet export-lammps` (whose decks run one fixed step) print.
pub fn pair_limit_warning(sim: &Simulation) -> Option<String> {
    pair_limit(sim).map(|limit| {
        format!(
            "the fixed time step {:.4e} ns is {:.2} times the stable step with the pair terms at step 0, {:.4e} ns (the bonds alone allow {:.4e} ns): the run is likely to lose energy; use the adaptive step (run.adaptive_dt = true without run.dt_ns) or run.dt_ns below {:.4e}",
            sim.dt0(),
            sim.dt0() / limit,
            limit,
            sim.stable_dt(),
            limit
        )
    })
}

/// The verdict of a run whose ledger residual is `ratio` of its largest
/// kinetic energy, above [`LEDGER_WARN`] (one line: the summary's `error`,
/// and the run's warning).
fn warn_ledger(outs: &Outputs, ratio: f64) -> String {
    let at = outs
        .violation_step
        .map_or(String::new(), |s| format!(", first exceeded at step {s}"));
    format!(
        "the energy ledger drifted by {:.3e} aJ, {:.2} % of the largest kinetic energy ({:.3e} aJ), above the {} % a trustworthy run keeps{at}: reduce run.safety_factor or run.dt_ns (energy.csv, column residual)",
        outs.max_abs_residual,
        100.0 * ratio,
        outs.max_kinetic,
        100.0 * LEDGER_WARN
    )
}

/// The summary of a run that ended as `ending` after `done` steps of this
/// invocation in `wall` seconds, `blow_up` the blow-up it ran through
/// ([`RunOptions::accept_untrusted`]).
fn summarize(
    scene: &Scene,
    sim: &Simulation,
    outs: &Outputs,
    ending: &Ending,
    blow_up: Option<&str>,
    wall: f64,
    done: f64,
) -> Summary {
    let ratio = outs.max_abs_residual / outs.max_kinetic.max(f64::MIN_POSITIVE);
    let ledger_ok = ratio <= LEDGER_WARN;
    let conserved = ledger_ok && !matches!(ending, Ending::Unstable(_));
    let peak = peak_resident_bytes();
    let per = |count: usize| peak.map(|b| b as f64 / count.max(1) as f64);
    Summary {
        scene: scene.name.clone(),
        status: ending.status(conserved).into(),
        error: match ending {
            Ending::Unstable(e) => Some(e.to_string()),
            _ if conserved => None,
            _ => Some(match blow_up {
                Some(b) => format!("{}; the run went on through: {b}", warn_ledger(outs, ratio)),
                None => warn_ledger(outs, ratio),
            }),
        },
        nodes: sim.model().len(),
        bonds: sim.model().bond_count(),
        bytes_per_bond_entry: sim.model().bytes_per_bond_entry(),
        peak_rss_bytes: peak,
        peak_rss_bytes_per_node: per(sim.model().len()),
        peak_rss_bytes_per_bond_entry: per(sim.model().bond_entries()),
        steps: sim.state().step,
        dt: sim.dt0(),
        adaptive_dt: sim.adaptive(),
        dt_min: sim.dt_range().0,
        dt_max: sim.dt_range().1,
        dt_updates: sim.dt_updates(),
        dt_limit: sim.dt_limit(),
        stable_dt: sim.stable_dt(),
        stable_dt_pairs: sim.stable_dt_pairs(),
        dt_above_pair_limit: fixed_dt_above_pairs(sim),
        time_ns: sim.time(),
        wall_seconds: wall,
        node_steps_per_second: done * sim.model().len() as f64 / wall.max(1e-12),
        bond_updates_per_second: done * sim.model().bond_entries() as f64 / wall.max(1e-12),
        broken_bonds: sim.model().broken_count(),
        broken_energy: sim.state().broken_energy,
        max_abs_residual: outs.max_abs_residual,
        max_kinetic: outs.max_kinetic,
        residual_ratio: ratio,
        energy_conserved: conserved,
        energy_violation_step: outs.violation_step.filter(|_| !ledger_ok),
        neighbor_builds: sim
            .terms()
            .iter()
            .zip(sim.list_builds_per_term())
            .map(|(t, b)| (t.name().to_string(), b))
            .collect(),
        threads: rayon::current_num_threads(),
        perinet_version: env!("CARGO_PKG_VERSION").into(),
    }
}

/// Peak resident memory of this process, bytes: `VmHWM` of
/// /proc/self/status (kB there, 1024 bytes each), `None` where that file
/// or line is missing (not Linux) or unreadable.
pub fn peak_resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find_map(|l| l.strip_prefix("VmHWM:"))?;
    let kb = line.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()?;
    kb.checked_mul(1024)
}

fn write_frame(sim: &Simulation, outs: &mut Outputs, dir: &Path) -> Result<()> {
    let damage = sim.model().damage();
    write_frame_vtk(
        &dir.join(format!("frame_{:04}.vtk", outs.frames_written)),
        sim,
        &damage,
        outs.frame_format,
    )?;
    append_dump(sim, outs, &damage)?;
    outs.frames_written += 1;
    Ok(())
}

/// Appends the current state to `dump.lammpstrj` (when the run writes
/// one).
fn append_dump(sim: &Simulation, outs: &mut Outputs, damage: &[f64]) -> Result<()> {
    match &mut outs.dump {
        Some(d) => d.append(dump_frame(sim, damage).as_bytes()),
        None => Ok(()),
    }
}

/// Position of the progress bar: the step, or per mille of the duration.
fn bar_position(stop: Stop, sim: &Simulation) -> u64 {
    match stop.duration_ns {
        Some(d) => ((sim.time() / d) * 1000.0).clamp(0.0, 1000.0) as u64,
        None => sim.state().step,
    }
}

fn progress_bar(quiet: bool, stop: Stop, sim: &Simulation) -> Option<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let (len, template) = match stop.duration_ns {
        Some(_) => (
            1000,
            "{bar:40} {pos}/{len} of the duration, {msg} ETA {eta}",
        ),
        None => (stop.steps, "{bar:40} step {pos}/{len} {msg} ETA {eta}"),
    };
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b.set_position(bar_position(stop, sim));
    Some(b)
}
