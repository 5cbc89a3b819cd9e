//! The step schedule of a run: how many steps a scene runs at a time step,
//! and at which steps its frames fall. The run driver ([`crate::io::run`])
//! follows it and the LAMMPS export ([`crate::interop::lammps::export()`]) writes it
//! into the deck, so both see the same steps.

use crate::base::error::{Error, Result};
use crate::input::scene::Scene;

/// Total steps of a run: `--steps`, else `run.steps`, else
/// round(duration / dt).
pub fn total_steps(scene: &Scene, dt: f64, over: Option<u64>) -> Result<u64> {
    if let Some(s) = over.or(scene.run.steps) {
        return Ok(s);
    }
    match scene.run.duration_ns {
        Some(d) => Ok((d / dt).round() as u64),
        None => Err(Error::invalid(
            "run.duration_ns",
            "(missing)",
            "give run.duration_ns, run.steps or --steps",
        )),
    }
}

/// The steps at which frames are written: step 0 (t = 0, as LAMMPS dumps
/// step 0), each of `run.frames_ns` rounded to a step, and the last step.
pub fn frame_steps(scene: &Scene, dt: f64, total: u64) -> Vec<u64> {
    let mut v: Vec<u64> = scene
        .run
        .frames_ns
        .iter()
        .map(|t| ((t / dt).round() as u64).min(total))
        .collect();
    v.push(0);
    v.push(total);
    v.sort_unstable();
    v.dedup();
    v
}
