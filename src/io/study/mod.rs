//! A parameter study (`perinet study STUDY.toml --out DIR`): one base
//! scene run over a grid of `--set` overrides and a list of seeds, each
//! run into its own directory `DIR/runs/sNNN_seedS` (reused when it has
//! finished with the same scene), its load–displacement record measured
//! ([`measure`]), and the tables and power-law fits ([`fit`]) written:
//! `study.csv`, `summary.csv`, `fits.json`, `fits.csv` and, with the
//! `plot` feature, `plots/QUANTITY.png`. docs/cli.md, "perinet study",
//! has the file format, the definitions and the outputs.

pub mod fit;
pub mod measure;
#[cfg(feature = "plot")]
mod plot;
pub mod spec;
mod tables;

pub use spec::{FitOver, Setting, Study};

use crate::base::error::{Error, Result};
use crate::input::scene::{Scene, Solver};
use crate::io::output::create_out_dir;
use crate::io::output::lock::DirLock;
use crate::io::run::{self, RunOptions};
use crate::io::run_dir::RunDir;
use measure::Quantities;
use std::path::{Path, PathBuf};

/// The files a study writes into its directory (besides `plots/` and
/// `runs/`), all atomically once every run is measured.
pub const STUDY_FILES: [&str; 4] = ["study.csv", "summary.csv", "fits.json", "fits.csv"];

/// Options of a study.
#[derive(Clone, Debug, Default)]
pub struct StudyOptions {
    /// The study's directory.
    pub out: PathBuf,
    /// Rerun a finished run whose recorded scene differs from the one
    /// the study would run (refused otherwise).
    pub force: bool,
}

/// What happened to one run of a study, for its reporter.
#[derive(Clone, Debug, PartialEq)]
pub enum RunEvent {
    /// A finished run of the same scene was found and reused.
    Reused {
        /// Setting index.
        setting: usize,
        /// Seed.
        seed: u64,
        /// The run directory, relative to the study's.
        dir: String,
    },
    /// The run ran (fresh, or over a partial or, with `--force`,
    /// different one).
    Ran {
        /// Setting index.
        setting: usize,
        /// Seed.
        seed: u64,
        /// The run directory, relative to the study's.
        dir: String,
        /// Its wall time, s.
        wall_seconds: f64,
    },
}

/// One run of the study, measured: a row of `study.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Setting index.
    pub setting: usize,
    /// Seed.
    pub seed: u64,
    /// The run directory, relative to the study's (`runs/sNNN_seedS`).
    pub dir: String,
    /// Its measured quantities.
    pub quantities: Quantities,
}

/// One (setting, seed) to run: its run directory (relative to the
/// study's) and its checked scene.
struct Planned {
    setting: usize,
    seed: u64,
    dir: String,
    scene: Scene,
}

/// What a run directory holds, against the scene the study would run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Found {
    /// No run's files.
    Nothing,
    /// A finished run (`summary.json` status completed) of the same scene.
    Same,
    /// A run that did not finish (no summary, or another status).
    Partial,
    /// A finished run of another scene.
    Different,
}

/// The run directory of `setting` and `seed`, relative to the study's:
/// `runs/sNNN_seedS` (NNN the setting index, at least three digits).
pub fn run_dir_name(setting: usize, seed: u64) -> String {
    format!("runs/s{setting:03}_seed{seed}")
}

/// Runs the study into `opts.out`: every setting's scene is built and
/// checked before anything runs or is written; each run is reused or run
/// (one at a time, on the global thread pool), measured, and the tables,
/// fits and plots written at the end. A run that fails stops the study
/// with its error (naming the setting, the seed and its directory), and
/// leaves no study tables (earlier ones are removed at the start).
pub fn run_study(
    study: &Study,
    opts: &StudyOptions,
    report: &mut dyn FnMut(&RunEvent),
) -> Result<Vec<RunRow>> {
    let plan = plan(study)?;
    create_out_dir(&opts.out)?;
    let _lock = DirLock::acquire(&opts.out, "perinet study")?;
    let found = plan
        .iter()
        .map(|p| classify(&opts.out.join(&p.dir), &p.scene))
        .collect::<Result<Vec<Found>>>()?;
    if let Some((p, _)) = plan
        .iter()
        .zip(&found)
        .find(|(_, f)| **f == Found::Different)
    {
        if !opts.force {
            return Err(Error::invalid(
                "--out",
                opts.out.join(&p.dir).display(),
                "holds a finished run of another scene than this study's (the study file or its scene changed): --force reruns it, or give another --out",
            ));
        }
    }
    tables::remove_outputs(&opts.out, &study.measure)?;
    let mut rows = Vec::new();
    for (p, f) in plan.iter().zip(found) {
        rows.push(run_one(study, opts, p, f, report)?);
    }
    tables::write_all(study, &opts.out, &rows)?;
    #[cfg(feature = "plot")]
    plot::write_plots(study, &opts.out, &rows)?;
    Ok(rows)
}

/// Every (setting, seed) of the study with its checked scene.
fn plan(study: &Study) -> Result<Vec<Planned>> {
    let mut out = Vec::new();
    for s in study.settings() {
        for &seed in &study.seeds {
            out.push(Planned {
                setting: s.index,
                seed,
                dir: run_dir_name(s.index, seed),
                scene: study.scene_of(&s, seed)?,
            });
        }
    }
    Ok(out)
}

/// What `dir` holds against `scene` ([`Found`]).
fn classify(dir: &Path, scene: &Scene) -> Result<Found> {
    let summary = dir.join("summary.json");
    let recorded = dir.join("scene.toml");
    if !summary.exists() {
        return Ok(
            if recorded.exists() || dir.join(run::relax::LOAD_STEPS_CSV).exists() {
                Found::Partial
            } else {
                Found::Nothing
            },
        );
    }
    let completed = RunDir::open(dir)
        .and_then(|r| r.summary())
        .is_ok_and(|s| s.value.get("status").and_then(|v| v.as_str()) == Some("completed"));
    if !completed {
        return Ok(Found::Partial);
    }
    let text = std::fs::read_to_string(&recorded).unwrap_or_default();
    Ok(if text == run::recorded_scene_text(scene)? {
        Found::Same
    } else {
        Found::Different
    })
}

/// Reuses or runs one planned run, and measures it.
fn run_one(
    study: &Study,
    opts: &StudyOptions,
    p: &Planned,
    found: Found,
    report: &mut dyn FnMut(&RunEvent),
) -> Result<RunRow> {
    let dir = opts.out.join(&p.dir);
    let at = |e: Error| Error::Invalid {
        field: format!("setting {} seed {}", p.setting, p.seed),
        value: dir.display().to_string(),
        reason: e.to_string(),
    };
    if found == Found::Same {
        report(&RunEvent::Reused {
            setting: p.setting,
            seed: p.seed,
            dir: p.dir.clone(),
        });
    } else {
        let ro = RunOptions {
            out: dir.clone(),
            force: found != Found::Nothing,
            scene_file: Some(study.scene.clone()),
            ..RunOptions::default()
        };
        let s = run::run_scene(&p.scene, &ro).map_err(at)?;
        if s.status != "completed" {
            let why = s.error.unwrap_or_default();
            return Err(at(Error::Output(format!(
                "the run ended with status {}: {why}",
                s.status
            ))));
        }
        report(&RunEvent::Ran {
            setting: p.setting,
            seed: p.seed,
            dir: p.dir.clone(),
            wall_seconds: s.wall_seconds,
        });
    }
    let quantities = measure_run(study, &dir, &p.scene).map_err(at)?;
    Ok(RunRow {
        setting: p.setting,
        seed: p.seed,
        dir: p.dir.clone(),
        quantities,
    })
}

/// The measured quantities of the finished run in `dir` of `scene`.
pub fn measure_run(study: &Study, dir: &Path, scene: &Scene) -> Result<Quantities> {
    let m = &study.measure;
    let bonds = RunDir::open(dir)?.summary()?.num("bonds")?;
    let read = |name: &str| {
        let p = dir.join(name);
        let text =
            crate::base::bounded::read_text(&p, name, crate::base::bounded::MAX_LAMMPS_BYTES)?;
        Ok::<_, Error>((p, text))
    };
    let curve = match scene.run.solver {
        Solver::Relaxation => {
            let (p, text) = read(run::relax::LOAD_STEPS_CSV)?;
            measure::curve_of_load_steps(&p, &text, m, bonds)?
        }
        Solver::Explicit => {
            let v = scene
                .boundary
                .iter()
                .find(|b| b.name == m.boundary)
                .and_then(|b| b.velocity_nm_per_ns)
                .map_or(0.0, |v| v[m.axis.index()]);
            let (p, text) = read("energy.csv")?;
            measure::curve_of_energy(&p, &text, m, v, bonds)?
        }
    };
    measure::measure(&curve, m, &dir.display().to_string())
}
