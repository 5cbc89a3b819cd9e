//! The steps of a run and what they write: `energy.csv` rows, frames,
//! dump frames and checkpoints, through [`Simulation::run_until`].

use super::summary::{fixed_dt_above_pairs, summarize};
use super::{pair_limit_warning, Reporter, RunOptions, Stop, Summary, Warning, LEDGER_WARN};
use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use crate::io::checkpoint::{self, CheckpointMeta};
use crate::io::output::run_files::{append_dump_frame, energy_row, AppendFile};
use crate::io::output::write_atomic;
use crate::sim::schedule::frame_steps;
use crate::sim::{Energies, Finish, Simulation, StepObserver};
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Instant;

/// A run's output files and the ledger's extremes over its rows.
pub(super) struct Outputs {
    pub(super) energy: AppendFile,
    /// The dump (`run.dump_file`), unless the scene sets `run.dump = false`.
    pub(super) dump: Option<AppendFile>,
    /// The dump's columns and units.
    pub(super) dump_layout: crate::formats::dump::DumpLayout,
    /// The VTK frames written (`run.frame_format`) and their series file.
    pub(super) series: crate::io::output::series::FrameSeries,
    pub(super) frames_written: usize,
    pub(super) max_abs_residual: f64,
    pub(super) max_kinetic: f64,
    /// Step of the first row over the ledger's bound (see
    /// [`Summary::energy_violation_step`]).
    pub(super) violation_step: Option<u64>,
    /// FNV-1a 64 of the run's `scene.toml` text.
    pub(super) fingerprint: u64,
    /// The input files the run read (its `[[lammps_data]]`), by content.
    pub(super) inputs: Vec<checkpoint::InputDigest>,
}

impl Outputs {
    /// Appends a row of `energy.csv` and follows the ledger's extremes.
    pub(super) fn energy_row(&mut self, e: &Energies) -> Result<()> {
        self.max_abs_residual = self.max_abs_residual.max(e.residual.abs());
        self.max_kinetic = self.max_kinetic.max(e.kinetic);
        if self.violation_step.is_none() && e.residual.abs() > LEDGER_WARN * self.max_kinetic {
            self.violation_step = Some(e.step);
        }
        self.energy.append(energy_row(e).as_bytes())
    }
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
pub(super) fn drive(
    scene: &Scene,
    sim: &mut Simulation,
    outs: &mut Outputs,
    stop: Stop,
    opts: &RunOptions,
    reporter: &mut dyn Reporter,
) -> Result<Summary> {
    let frames = FramePlan::of(scene, sim, stop);
    if let Some(w) = pair_limit_warning(sim).filter(|_| fixed_dt_above_pairs(sim)) {
        reporter.warning(&Warning::FixedStepAbovePairs(w));
    }
    let start = Instant::now();
    let first = sim.state().step;
    reporter.start(stop, sim);
    // A resume from a checkpoint of step 0 (a run interrupted before its
    // first step) has written the frame of step 0 already.
    if first == 0 && outs.frames_written == 0 && frames.at_zero() {
        write_frame(sim, outs, &opts.out)?;
    }
    let mut steps = Steps {
        scene,
        opts,
        stop,
        frames,
        outs,
        reporter,
        first,
        due: Due::default(),
        blow_up: None,
        unstable: None,
        failed: None,
        interrupted: false,
    };
    let ending = steps.run(sim)?;
    let blow_up = steps.blow_up.take();
    reporter.finish();
    end_files(sim, outs, &opts.out, stop, &ending, first)?;
    let wall = start.elapsed().as_secs_f64();
    let done = (sim.state().step - first) as f64;
    let summary = summarize(scene, sim, outs, &ending, blow_up.as_deref(), wall, done);
    // An unstable run's error is the caller's to report.
    if let (false, Some(why)) = (matches!(ending, Ending::Unstable(_)), &summary.error) {
        reporter.warning(&Warning::Untrusted(why.clone()));
    }
    write_summary(&opts.out, &summary)?;
    match ending {
        Ending::Unstable(e) => Err(e),
        _ => Ok(summary),
    }
}

/// The files of a run's end in `out`: the end frame of a run of zero
/// steps, and the last checkpoint unless the run is unstable.
fn end_files(
    sim: &Simulation,
    outs: &mut Outputs,
    out: &Path,
    stop: Stop,
    ending: &Ending,
    first: u64,
) -> Result<()> {
    if matches!(ending, Ending::Completed) && first == 0 && sim.state().step == 0 {
        // A run of zero steps ends where it starts: its end frame is the
        // state of step 0, written once (a fixed step's plan wrote it).
        if outs.frames_written == 0 {
            write_frame(sim, outs, out)?;
        }
    }
    if !matches!(ending, Ending::Unstable(_)) {
        write_checkpoint(out, sim, outs, stop)?;
    }
    Ok(())
}

/// Writes `summary.json` into `out`.
fn write_summary(out: &Path, summary: &Summary) -> Result<()> {
    let json = crate::formats::summary::to_text(summary)?;
    write_atomic(&out.join("summary.json"), |w| w.write_all(json.as_bytes()))
}

/// When a run writes its frames: at step 0 (t = 0), then for a fixed time
/// step at steps (each of `run.frames_ns` rounded to a step, and the last
/// step); with an adaptive step by time: at the first step within half a
/// step of each frame time after 0,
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
        // The frame at t = 0 first; a frame time of 0 or less is that one.
        let mut times: Vec<f64> = scene
            .run
            .frames_ns
            .iter()
            .copied()
            .filter(|t| by_time && *t > 0.0 && stop.duration_ns.is_none_or(|d| *t < d))
            .collect();
        times.sort_by(f64::total_cmp);
        if by_time {
            times.insert(0, 0.0);
        }
        FramePlan {
            by_time,
            steps,
            times,
        }
    }
    /// Whether a frame is due at step 0: always (t = 0, as LAMMPS dumps
    /// step 0; [`frame_steps`] and the plan's times start there).
    fn at_zero(&self) -> bool {
        self.steps.first() == Some(&0) || self.times.first() == Some(&0.0)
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
pub(super) enum Ending {
    /// At the run's stop.
    Completed,
    /// After [`RunOptions::stop_after`] steps of this invocation.
    Stopped,
    /// Before a step, by [`RunOptions::interrupt`].
    Interrupted,
    /// Unstable, with the failure.
    Unstable(Error),
}

impl Ending {
    /// The summary's `status` of a run that ended so, its ledger
    /// `conserved` or not.
    pub(super) fn status(&self, conserved: bool) -> &'static str {
        match self {
            Ending::Completed if conserved => "completed",
            Ending::Completed => "energy_not_conserved",
            Ending::Stopped => "stopped",
            Ending::Interrupted => "interrupted",
            Ending::Unstable(_) => "unstable",
        }
    }
}

/// What the coming step writes, decided before it.
#[derive(Clone, Copy, Default)]
struct Due {
    /// Its `energy.csv` row.
    row: bool,
    /// A frame (VTK and dump).
    frame: bool,
    /// A dump frame only.
    dump: bool,
}

/// What a run's steps follow, as the observer of
/// [`Simulation::run_until`]: the scene's output settings, the options,
/// where it stops and when it writes frames, and its outputs.
struct Steps<'a> {
    scene: &'a Scene,
    opts: &'a RunOptions,
    stop: Stop,
    frames: FramePlan,
    outs: &'a mut Outputs,
    reporter: &'a mut dyn Reporter,
    /// The step this invocation started from.
    first: u64,
    /// What the coming step writes.
    due: Due,
    /// The first blow-up the ledger's detector saw, at its step, when
    /// [`RunOptions::accept_untrusted`] runs through it.
    blow_up: Option<String>,
    /// The instability a step's energies showed, which ended the run.
    unstable: Option<Error>,
    /// The error writing an output, which ended the run.
    failed: Option<Error>,
    /// [`RunOptions::interrupt`] was seen set before a step.
    interrupted: bool,
}

impl Steps<'_> {
    /// Steps until the stop (or `opts.stop_after` steps of this
    /// invocation, or an instability), each with its outputs, a checkpoint
    /// every `run.checkpoint_every` steps and the progress.
    fn run(&mut self, sim: &mut Simulation) -> Result<Ending> {
        let stop = self.stop;
        match sim.run_until(stop, self) {
            Err(e) => Ok(Ending::Unstable(e)),
            Ok(Finish::Reached) => Ok(Ending::Completed),
            Ok(Finish::Observer) => match (self.failed.take(), self.unstable.take()) {
                (Some(e), _) => Err(e),
                (None, Some(e)) => Ok(Ending::Unstable(e)),
                (None, None) if self.interrupted => Ok(Ending::Interrupted),
                (None, None) => Ok(Ending::Stopped),
            },
        }
    }

    /// What a step writes (its `energy.csv` row every `run.energy_every`
    /// steps and at the last, a frame, or a dump frame every
    /// `run.dump_every` steps), then the checkpoint due and the progress;
    /// returns the error that makes the run unstable: a row with a value
    /// that is not finite (not written, naming the column), or energies
    /// that show a blow-up ([`crate::sim::Energies::blow_up`], checked at
    /// every step that computes them; the step's outputs are not
    /// written), unless [`RunOptions::accept_untrusted`].
    fn after(&mut self, sim: &Simulation, e: Option<&Energies>) -> Result<Option<Error>> {
        if let Some(e) = e {
            if let Some(err) = self.instability(sim, e) {
                return Ok(Some(err));
            }
            if self.due.row {
                self.outs.energy_row(e)?;
                self.reporter.row(e);
            }
            if self.due.frame {
                write_frame(sim, self.outs, &self.opts.out)?;
            } else if self.due.dump {
                append_dump(sim, self.outs, &sim.damage())?;
            }
        }
        let ck_every = self.scene.run.checkpoint_every;
        if ck_every > 0 && sim.state().step.is_multiple_of(ck_every) {
            write_checkpoint(&self.opts.out, sim, self.outs, self.stop)?;
        }
        self.reporter.step(self.stop, sim);
        Ok(None)
    }

    /// The instability the step's energies `e` show, `None` when there is
    /// none or the run goes through a blow-up (told once to the reporter).
    fn instability(&mut self, sim: &Simulation, e: &Energies) -> Option<Error> {
        if let Some((col, v)) = e.non_finite() {
            return Some(sim.unstable(format!(
                "the energy.csv row of step {} would hold {col} = {v} (not written)",
                e.step
            )));
        }
        let why = e.blow_up(self.outs.max_kinetic)?;
        let err = sim.unstable(format!("{why} (the step's outputs are not written)"));
        if !self.opts.accept_untrusted {
            return Some(err);
        }
        if self.blow_up.is_none() {
            self.reporter
                .warning(&Warning::BlowUpAccepted(err.to_string()));
            self.blow_up = Some(err.to_string());
        }
        None
    }
}

impl StepObserver for Steps<'_> {
    fn before_step(&mut self, sim: &Simulation) -> ControlFlow<()> {
        let done = sim.state().step - self.first;
        let asked = self.opts.interrupt.as_ref();
        if asked.is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst) != 0) {
            self.interrupted = true;
            return ControlFlow::Break(());
        }
        if self.opts.stop_after.is_some_and(|k| done >= k) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn wants_energies(&mut self, sim: &Simulation, last: bool) -> bool {
        let run = &self.scene.run;
        let next = sim.state().step + 1;
        let frame = self.frames.due(next, last, sim, self.outs.frames_written);
        let dump = !frame && run.dump_every > 0 && next.is_multiple_of(run.dump_every);
        let row = next.is_multiple_of(run.energy_every) || last;
        self.due = Due { row, frame, dump };
        row || frame || dump
    }

    fn after_step(&mut self, sim: &Simulation, e: Option<&Energies>) -> ControlFlow<()> {
        match self.after(sim, e) {
            Ok(None) => return ControlFlow::Continue(()),
            Ok(Some(u)) => self.unstable = Some(u),
            Err(e) => self.failed = Some(e),
        }
        ControlFlow::Break(())
    }
}

fn write_frame(sim: &Simulation, outs: &mut Outputs, dir: &Path) -> Result<()> {
    let damage = sim.damage();
    outs.series
        .write_frame(dir, outs.frames_written, sim, &damage)?;
    append_dump(sim, outs, &damage)?;
    outs.frames_written += 1;
    Ok(())
}

/// Appends the current state to the dump (when the run writes one).
fn append_dump(sim: &Simulation, outs: &mut Outputs, damage: &[f64]) -> Result<()> {
    match &mut outs.dump {
        Some(d) => append_dump_frame(d, &outs.dump_layout, sim, damage),
        None => Ok(()),
    }
}
