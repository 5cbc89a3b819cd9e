//! `summary.json`: the numbers and the verdict of a run, and the
//! warnings of its time step and its energy ledger.

use super::steps::{Ending, Outputs};
use crate::sim::Simulation;
use serde::Serialize;

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// `completed`, `stopped` (by `stop_after`), `interrupted` (by
    /// [`super::RunOptions::interrupt`]: SIGINT or SIGTERM; resumable
    /// from its checkpoint), `unstable` (stopped by an
    /// instability: a non-finite value, a runaway node or the ledger's
    /// blow-up detector, [`crate::sim::Energies::blow_up`]) or
    /// `energy_not_conserved` (ran to its end, and the energy ledger
    /// failed: `energy_conserved` is false). `perinet run` exits 0 only for
    /// `completed` (3 for `unstable` and `energy_not_conserved`, 130 or
    /// 143 for `interrupted`).
    pub status: String,
    /// Why the run is not to be trusted, `None` (`null`) when it is: the
    /// error of an unstable run; the ledger's verdict of a run whose
    /// ledger failed (with the blow-up the detector saw, when
    /// [`super::RunOptions::accept_untrusted`] ran through it). The one line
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
    /// A quasi-static run's relaxation iterations over all its load steps
    /// (`steps` then counts load steps); `null` for an explicit run.
    pub relaxation_iterations: Option<u64>,
}

/// Largest ledger residual, relative to the largest kinetic energy, of a
/// run the summary calls energy-conserving: 1 %. Velocity Verlet's error
/// at the safety factors the presets use is orders of magnitude below it
/// (`validation/TRADEOFF.md`); a run above it has lost or gained energy
/// that no term accounts for, and is not to be trusted.
pub const LEDGER_WARN: f64 = 0.01;

/// Whether the run's step is fixed (not adaptive) and above the pairs'
/// stable step at step 0.
pub(super) fn fixed_dt_above_pairs(sim: &Simulation) -> bool {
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
/// ([`super::RunOptions::accept_untrusted`]).
pub(super) fn summarize(
    scene: &crate::input::scene::Scene,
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
        error: summary_error(ending, conserved, blow_up, outs, ratio),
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
        broken_bonds: sim.broken_count(),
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
        relaxation_iterations: None,
    }
}

/// The summary's `error` of a run that ended as `ending`, its ledger
/// `conserved` or not at the residual ratio `ratio`, through the blow-up
/// `blow_up` or not.
fn summary_error(
    ending: &Ending,
    conserved: bool,
    blow_up: Option<&str>,
    outs: &Outputs,
    ratio: f64,
) -> Option<String> {
    match ending {
        Ending::Unstable(e) => Some(e.to_string()),
        _ if conserved => None,
        _ => Some(match blow_up {
            Some(b) => format!("{}; the run went on through: {b}", warn_ledger(outs, ratio)),
            None => warn_ledger(outs, ratio),
        }),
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
