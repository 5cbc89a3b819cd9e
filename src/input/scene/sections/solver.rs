//! The solver of a run (`run.solver`) and the settings of the
//! quasi-static one: load steps, the displacement of each, the tolerance
//! on the out-of-balance force and the iterations allowed per relaxation
//! (docs/physics.md, Quasi-static loading).

use crate::base::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How a run advances (`run.solver`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Explicit dynamics, velocity Verlet (the default).
    #[default]
    Explicit,
    /// Quasi-static loading by adaptive dynamic relaxation (Kilic &
    /// Madenci 2010): load steps, each relaxed to equilibrium.
    Relaxation,
}

impl Solver {
    /// Whether it is the default (so that a scene without the key
    /// serializes as before).
    pub fn is_explicit(&self) -> bool {
        *self == Solver::Explicit
    }
}

/// The default `run.tolerance`: out-of-balance force norm over the
/// external force norm.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// The default `run.max_iterations` per relaxation.
pub const DEFAULT_MAX_ITERATIONS: u64 = 100_000;

/// The relaxation settings of a `[run]` table, checked (see
/// [`relaxation_settings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relaxation {
    /// Load steps.
    pub load_steps: u64,
    /// Time each load step stands for, ns: a velocity boundary moves by
    /// velocity × `load_step_ns` per load step.
    pub load_step_ns: f64,
    /// Out-of-balance force norm over the external force norm at which a
    /// relaxation has converged.
    pub tolerance: f64,
    /// Iterations allowed per relaxation.
    pub max_iterations: u64,
}

/// The relaxation settings of `run` (`run.solver = "relaxation"`):
/// `load_steps` (≥ 1, required), `load_step_ns` (> 0; default
/// `duration_ns / load_steps`), `tolerance` (in (0, 1)), `max_iterations`
/// (≥ 1); `steps` and `dt_ns` belong to the explicit solver and are
/// refused. Each bad value is an error naming its field and value.
pub fn relaxation_settings(run: &super::RunSpec) -> Result<Relaxation> {
    let why = "is a setting of the explicit solver; the relaxation solver counts load_steps";
    if let Some(s) = run.steps {
        return Err(Error::invalid("run.steps", s, why));
    }
    if let Some(dt) = run.dt_ns {
        return Err(Error::invalid("run.dt_ns", dt, why));
    }
    let load_steps = match run.load_steps {
        Some(0) => return Err(Error::invalid("run.load_steps", 0, "must be at least 1")),
        Some(n) => n,
        None => {
            return Err(Error::invalid(
                "run.load_steps",
                "(missing)",
                "the relaxation solver needs the number of load steps",
            ))
        }
    };
    let load_step_ns = match (run.load_step_ns, run.duration_ns) {
        (Some(t), _) => t,
        (None, Some(d)) => d / load_steps as f64,
        (None, None) => {
            return Err(Error::invalid("run.load_step_ns", "(missing)", "give load_step_ns (a velocity boundary moves by velocity × load_step_ns per load step) or duration_ns"))
        }
    };
    if !(load_step_ns.is_finite() && load_step_ns > 0.0) {
        return Err(Error::invalid(
            "run.load_step_ns",
            load_step_ns,
            "must be a finite time above zero, ns",
        ));
    }
    let tolerance = run.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(Error::invalid(
            "run.tolerance",
            tolerance,
            "must be above 0 and below 1 (out-of-balance force over external force)",
        ));
    }
    let max_iterations = run.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS);
    if max_iterations == 0 {
        return Err(Error::invalid(
            "run.max_iterations",
            0,
            "must be at least 1",
        ));
    }
    Ok(Relaxation {
        load_steps,
        load_step_ns,
        tolerance,
        max_iterations,
    })
}

/// Refuses the explicit solver's scene carrying relaxation settings (a
/// `load_steps` without `solver = "relaxation"` would be ignored).
pub fn check_solver(run: &super::RunSpec) -> Result<()> {
    if run.solver == Solver::Relaxation {
        return relaxation_settings(run).map(|_| ());
    }
    let given = [
        ("run.load_steps", run.load_steps.map(|v| v as f64)),
        ("run.load_step_ns", run.load_step_ns),
        ("run.tolerance", run.tolerance),
        ("run.max_iterations", run.max_iterations.map(|v| v as f64)),
    ];
    for (field, v) in given {
        if let Some(v) = v {
            return Err(Error::invalid(
                field,
                v,
                "is a setting of run.solver = \"relaxation\"; this run's solver is \"explicit\"",
            ));
        }
    }
    Ok(())
}
