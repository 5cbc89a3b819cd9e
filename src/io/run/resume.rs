//! `--resume`: a run continued from its last checkpoint, after every
//! check that the directory holds what the run wrote.

use super::dir::clear_after_checkpoint;
use super::steps::{drive, Outputs};
use super::{Reporter, RunOptions, Stop, Summary, LEDGER_WARN};
use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use crate::io::checkpoint::{self, CheckpointMeta};
use crate::io::output::lock::DirLock;
use crate::io::output::run_files::{energy_header, AppendFile, Prefix, RecordLayout, Verified};
use crate::sim::Simulation;
use std::path::Path;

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
/// A directory without a checkpoint is told so. Tells nothing
/// ([`resume_with`] tells a [`Reporter`]).
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<Summary> {
    resume_with(dir, opts, &mut ())
}

/// [`resume`], its progress and warnings told to `reporter`.
pub fn resume_with(dir: &Path, opts: &RunOptions, reporter: &mut dyn Reporter) -> Result<Summary> {
    let scene_path = dir.join("scene.toml");
    let ck_path = dir.join("checkpoint.bin");
    let _lock = lock_run_dir(dir, &scene_path, &ck_path)?;
    let (scene, mut sim, meta, fingerprint) = load_checked(&scene_path, &ck_path)?;
    let (energy, dump) = open_records(dir, &scene, &sim, &meta)?;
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
    let series = crate::io::output::series::FrameSeries::resume(
        dir,
        scene.run.frame_format,
        meta.frames_written,
    )?;
    // Every check has passed: from here on the directory is changed.
    let mut outs = Outputs {
        energy: energy.cut()?,
        dump: dump.map(|d| d.cut()).transpose()?,
        dump_layout: crate::io::output::run_files::dump_layout(&scene)?,
        series,
        frames_written: meta.frames_written,
        max_abs_residual: meta.max_abs_residual,
        max_kinetic: meta.max_kinetic,
        violation_step: ledger.violation_step,
        fingerprint,
        inputs: meta.inputs.clone(),
    };
    clear_after_checkpoint(dir, meta.frames_written)?;
    outs.series.rewrite(dir)?;
    crate::io::output::run_units::write_run_descriptions(dir, &scene, &sim, true)?;
    let opts = RunOptions {
        out: dir.to_path_buf(),
        ..opts.clone()
    };
    let stop = stop_of(&meta, opts.steps);
    drive(&scene, &mut sim, &mut outs, stop, &opts, reporter)
}

/// Locks the run directory `dir` of a resume: a directory holding a run's
/// `scene.toml` or `checkpoint.bin` (refused before a lock file is made in
/// it otherwise), with a checkpoint, both regular files.
fn lock_run_dir(dir: &Path, scene_path: &Path, ck_path: &Path) -> Result<DirLock> {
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
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::invalid(
                "--resume",
                dir.display(),
                "does not exist: give the --out directory of a run",
            ))
        }
        Err(e) => return Err(Error::io(dir, e)),
    }
    // Nothing of a run there: refused before a lock file is made in it.
    if !present(scene_path) && !present(ck_path) {
        return Err(Error::invalid(
            "--resume",
            dir.display(),
            "is not a run directory: it holds no scene.toml and no checkpoint.bin (give the --out directory of a run)",
        ));
    }
    let lock = DirLock::acquire(dir, "perinet run --resume")?;
    if !present(ck_path) {
        return Err(no_checkpoint(dir, scene_path));
    }
    for p in [scene_path, ck_path] {
        let m = std::fs::symlink_metadata(p).map_err(|e| Error::io(p, e))?;
        if !m.is_file() {
            return Err(Error::Checkpoint {
                path: p.to_path_buf(),
                message: "is a symlink or not a regular file: a resume reads only the regular files its run wrote".into(),
            });
        }
    }
    Ok(lock)
}

/// The run's scene, its simulation at the checkpoint, the checkpoint's
/// header and the scene's fingerprint, after the checks that the
/// checkpoint belongs to this scene and its inputs and did not change
/// while it was read.
fn load_checked(
    scene_path: &Path,
    ck_path: &Path,
) -> Result<(Scene, Simulation, CheckpointMeta, u64)> {
    let text = crate::input::scene::read_scene_text(scene_path)?;
    let fingerprint = checkpoint::fnv1a64(text.as_bytes());
    let meta = checkpoint::read_meta(ck_path)?;
    let recorded = meta.scene_fingerprint;
    if recorded != fingerprint {
        return Err(Error::Checkpoint {
            path: ck_path.to_path_buf(),
            message: format!(
                "the scene changed: {} (fingerprint {fingerprint:016x}) is not the scene this checkpoint was written for ({recorded:016x}); it was edited since the run, or the checkpoint comes from another run",
                scene_path.display()
            ),
        });
    }
    let scene = Scene::from_file(scene_path, &[])?;
    meta.check_bounds(ck_path)?;
    check_inputs(&scene, &meta, ck_path)?;
    let mut sim = Simulation::from_scene(&scene)?;
    let read = checkpoint::read(ck_path, &mut sim)?;
    if read != meta {
        return Err(Error::Checkpoint {
            path: ck_path.to_path_buf(),
            message: "changed while it was read (another writer?): refusing to resume".into(),
        });
    }
    Ok((scene, sim, meta, fingerprint))
}

/// `energy.csv` and the dump (when the scene writes one), verified up to
/// the checkpoint's lengths and hashes, not modified.
fn open_records(
    dir: &Path,
    scene: &Scene,
    sim: &Simulation,
    meta: &CheckpointMeta,
) -> Result<(Verified, Option<Verified>)> {
    let header = energy_header(sim);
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
                &dir.join(&scene.run.dump_file),
                meta.dump_len,
                meta.dump_fnv,
                RecordLayout::Dump { atoms },
            )
        })
        .transpose()?;
    Ok((energy, dump))
}

/// Where a resumed run stops: `--steps`, else where the checkpoint's run
/// was to stop.
fn stop_of(meta: &CheckpointMeta, steps: Option<u64>) -> Stop {
    match steps {
        Some(s) => Stop::after_steps(s),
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
    if let Some(m) = dump_misfit(scene, meta, dump) {
        return Err(bad(m));
    }
    if let Some(ext) = scene.run.frame_format.extension() {
        for k in 0..meta.frames_written {
            let name = format!("frame_{k:04}.{ext}");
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

/// What in the checkpoint's header does not fit the dump's first
/// `dump_len` bytes (`dump`, verified; `None` without a dump): its last
/// frame must be the one due at the checkpoint's step (every
/// `run.dump_every` steps), and it holds a frame for each VTK frame.
fn dump_misfit(scene: &Scene, meta: &CheckpointMeta, dump: Option<&Prefix>) -> Option<String> {
    let step = meta.step;
    match dump {
        Some(d) => {
            let every = scene.run.dump_every;
            let late = match d.last_step {
                Some(l) => l > step || (every > 0 && step - l >= every),
                None => every > 0 && step >= every,
            };
            if late {
                return Some(format!(
                    "{}'s first {} bytes (dump_len) end with the frame of step {}, and the checkpoint is of step {step} (dump frames every {every} steps)",
                    scene.run.dump_file,
                    meta.dump_len,
                    d.last_step.map_or("(none)".into(), |l| l.to_string())
                ));
            }
            if meta.frames_written as u64 > d.records {
                return Some(format!(
                    "frames_written is {}, and {}'s first {} bytes hold {} frames (each frame writes one)",
                    meta.frames_written, scene.run.dump_file, meta.dump_len, d.records
                ));
            }
        }
        None if meta.dump_len != 0 => {
            return Some(format!(
                "dump_len is {}, and the scene writes no dump (run.dump = false)",
                meta.dump_len
            ))
        }
        None => {}
    }
    None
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
