//! Running a scene to files: the driver behind `perinet run`, with
//! periodic checkpoints and `--resume`.
//!
//! `DIR/` receives `scene.toml` (the scene as run, overrides applied),
//! `energy.csv`, `frame_NNNN.vtk` and `dump.lammpstrj` at the scene's frame
//! times and at the end, `checkpoint.bin`, `summary.json`, `network.data`
//! (the initial network with its bonds) and `units.json` (every column's
//! unit and index base).
//!
//! The driver prints nothing: progress and warnings go to a [`Reporter`],
//! which `perinet run` shows on stderr.

mod dir;
pub mod relax;
mod resume;
mod steps;
mod summary;

pub use crate::sim::Stop;
pub use resume::{resume, resume_with};
pub use summary::{pair_limit_warning, peak_resident_bytes, Summary, LEDGER_WARN};

use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use crate::io::checkpoint;
use crate::io::output::lock::DirLock;
use crate::io::output::run_files::{dump_layout, energy_header, AppendFile};
use crate::io::output::{create_out_dir, write_atomic};
use crate::sim::Simulation;
use std::path::PathBuf;
use steps::{drive, Outputs};

/// Options of a run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Steps (overrides the scene).
    pub steps: Option<u64>,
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
    /// ([`crate::sim::Energies::blow_up`]) to the end, warning
    /// ([`Warning::BlowUpAccepted`]) instead of stopping as unstable
    /// (`--accept-untrusted`). A
    /// non-finite value or a runaway node still stops the run.
    pub accept_untrusted: bool,
    /// A request to stop, set from outside the run (by `perinet run`'s
    /// SIGINT and SIGTERM handlers): when it holds a value other than 0
    /// before a step, the run stops there as it would at its end (its
    /// checkpoint, the files' ends, `summary.json` with status
    /// `interrupted`); the caller, who set it, knows why. `--resume` goes
    /// on from there, bit for bit.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicUsize>>,
}

/// The files a run writes into its directory (besides `frame_NNNN.vtk`):
/// a fresh run refuses a directory holding any of them (or a frame) unless
/// [`RunOptions::force`], which removes these and the frames only.
pub const RUN_FILES: [&str; 7] = [
    "scene.toml",
    "energy.csv",
    "dump.lammpstrj",
    "checkpoint.bin",
    "summary.json",
    "network.data",
    "units.json",
];

/// A warning of a run, for its [`Reporter`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// The fixed time step is above the stable step with the pair terms
    /// at step 0 ([`pair_limit_warning`]'s text): the run is likely to
    /// lose energy.
    FixedStepAbovePairs(String),
    /// The ledger's blow-up detector saw the instability given and the run
    /// goes on through it ([`RunOptions::accept_untrusted`]).
    BlowUpAccepted(String),
    /// The run ended and is not to be trusted: [`Summary::error`] (of a
    /// run that did not go unstable, whose error is returned instead).
    Untrusted(String),
}

/// What a run tells while it goes: its progress and its warnings. The
/// library prints nothing; `perinet run` implements this on stderr. Every
/// method does nothing by default, and `()` is the reporter that tells
/// nothing.
pub trait Reporter {
    /// Before the first step of this invocation, with where it stops.
    fn start(&mut self, _stop: Stop, _sim: &Simulation) {}
    /// After each step.
    fn step(&mut self, _stop: Stop, _sim: &Simulation) {}
    /// Each row written to `energy.csv` (the row of step 0 of a fresh
    /// run before [`Reporter::start`]), as LAMMPS's thermo prints its
    /// rows.
    fn row(&mut self, _energies: &crate::sim::Energies) {}
    /// After the last step of this invocation (also when it went
    /// unstable), before the summary.
    fn finish(&mut self) {}
    /// A warning.
    fn warning(&mut self, _warning: &Warning) {}
}

impl Reporter for () {}

/// Runs a scene from the start, writing into `opts.out`, telling nothing.
pub fn run_scene(scene: &Scene, opts: &RunOptions) -> Result<Summary> {
    run_scene_with(scene, opts, &mut ())
}

/// Runs a scene from the start, writing into `opts.out`, its progress and
/// warnings told to `reporter`.
pub fn run_scene_with(
    scene: &Scene,
    opts: &RunOptions,
    reporter: &mut dyn Reporter,
) -> Result<Summary> {
    if scene.run.solver == crate::input::scene::Solver::Relaxation {
        return relax::run_relaxation(scene, opts);
    }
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
    dir::prepare_out_dir(opts, &scene.run.dump_file)?;
    let text = stored_scene_text(scene, stop, data)?;
    let fingerprint = checkpoint::fnv1a64(text.as_bytes());
    write_atomic(&opts.out.join("scene.toml"), |w| {
        w.write_all(text.as_bytes())
    })?;
    crate::io::output::run_units::write_run_descriptions(&opts.out, scene, &sim, false)?;
    let mut outs = Outputs {
        energy: AppendFile::create(&opts.out.join("energy.csv"))?,
        dump: scene
            .run
            .dump
            .then(|| AppendFile::create(&opts.out.join(&scene.run.dump_file)))
            .transpose()?,
        dump_layout: dump_layout(scene)?,
        series: crate::io::output::series::FrameSeries::new(scene.run.frame_format),
        frames_written: 0,
        max_abs_residual: 0.0,
        max_kinetic: 0.0,
        violation_step: None,
        fingerprint,
        inputs,
    };
    outs.energy.append(energy_header(&sim).as_bytes())?;
    outs.energy_row(&e0)?;
    reporter.row(&e0);
    drive(scene, &mut sim, &mut outs, stop, opts, reporter)
}

/// The text of the `scene.toml` an explicit run of `scene` to `stop`
/// writes: the scene with its data files `data` (as [`input_files`] gives
/// them) and, for a stop by steps, those steps in place of the duration.
fn stored_scene_text(
    scene: &Scene,
    stop: Stop,
    data: Vec<crate::input::scene::LammpsDataSpec>,
) -> Result<String> {
    let mut stored = scene.clone();
    stored.lammps_data = data;
    if stop.duration_ns.is_none() {
        // The steps replace the duration (a scene may not give both).
        stored.run.steps = Some(stop.steps);
        stored.run.duration_ns = None;
    }
    toml::to_string(&stored).map_err(|e| Error::Output(format!("scene.toml: {e}")))
}

/// The text of the `scene.toml` a fresh run of `scene` (no `--steps`)
/// writes into its directory, for telling whether a finished run is of
/// this scene (`perinet study` reuses it then): the scene itself for the
/// relaxation solver; for the explicit one, as [`run_scene_with`] stores
/// it (its data files' paths made absolute, the steps in place of a
/// duration for a fixed time step), which builds the simulation to know
/// its time step.
pub fn recorded_scene_text(scene: &Scene) -> Result<String> {
    if scene.run.solver == crate::input::scene::Solver::Relaxation {
        return toml::to_string(scene).map_err(|e| Error::Output(format!("scene.toml: {e}")));
    }
    let sim = Simulation::from_scene(scene)?;
    let stop = Stop::of(scene, &sim, None)?;
    let (data, _) = input_files(scene)?;
    stored_scene_text(scene, stop, data)
}

/// The `[[lammps_data]]` of the scene as its stored `scene.toml` names
/// them (each path absolute, canonical), and the digests of their
/// content, which the checkpoints record. A path that is not valid UTF-8
/// is refused: TOML text cannot hold it, and the run could not be resumed.
fn input_files(
    scene: &Scene,
) -> Result<(
    Vec<crate::input::scene::LammpsDataSpec>,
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
