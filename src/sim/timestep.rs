//! The time step: the step at step 0 (`initial_dt`), the adaptive rule
//! that follows the pairs (`TimeStep`, which owns the safety factor, and
//! `Simulation::update_dt`), and the clock that turns steps into time
//! (`Clock`).

use super::Simulation;
use crate::base::error::{Error, Result};
use crate::model::Model;
use crate::physics::forces::ForceTerm;

/// The adaptive time step lets the fastest node cover at most
/// `safety_factor × MOVE_FRACTION` of the shortest pair length scale
/// (contact distance, σ) per step: 0.1 of it at the default safety factor
/// 0.7, and half that when the safety factor halves, so that halving the
/// safety factor halves every limit of the step.
pub const MOVE_FRACTION: f64 = 1.0 / 7.0;

/// The adaptive step counts the stiffness of every listed pair that can
/// reach its stiff range while its distance changes by the margin, and is
/// updated whenever the nodes may have used half the margin since its
/// last update (each node of a pair covers half), as well as at every
/// rebuild of the list. The margin is this fraction of the list's skin,
/// widened (up to the skin) so that the fastest node takes at least
/// [`UPDATE_STEPS`] steps to use it. A margin thinner than the skin counts
/// fewer pairs as stiff, for a longer step, at the price of updates
/// between rebuilds.
pub const STIFFNESS_MARGIN: f64 = 0.25;

/// The fewest steps between two updates of the adaptive step that the
/// margin allows at the last step's drift ([`STIFFNESS_MARGIN`]): each
/// update costs about one pass over the pair list.
pub const UPDATE_STEPS: f64 = 8.0;

/// What set the time step at its last update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StepLimit {
    /// `run.dt_ns`.
    Given,
    /// The bonds' stiffness (Silling & Askari).
    Bonds,
    /// Bonds plus the stiffness of the listed pairs.
    Pairs,
    /// The displacement limit ([`MOVE_FRACTION`]).
    Displacement,
}

/// The time-step rule of a simulation, fixed once it is set up.
#[derive(Clone, Debug)]
pub(super) struct TimeStep {
    /// Whether the time step follows the pairs (`run.adaptive_dt`).
    pub(super) adaptive: bool,
    /// `run.safety_factor`: the step's fraction of every limit.
    pub(super) safety: f64,
    /// Per node, the bonds' stiffness (empty unless adaptive).
    pub(super) bond_k: Vec<f64>,
    /// The shortest pair length scale, nm ([`MOVE_FRACTION`]).
    pub(super) length_scale: f64,
    /// Stable time step of the model, ns.
    pub(super) stable_dt: f64,
    /// The stable step with the pair terms' stiffness at step 0, ns;
    /// `None` without pair lists.
    pub(super) stable_dt_pairs: Option<f64>,
}

/// Per node, the bonds' stiffness Σ_j c ν V_j/L ([`Model::bond_stiffness`])
/// plus the terms' fixed stiffness
/// ([`ForceTerm::add_node_stiffness`]: fiber bending's).
pub(super) fn node_stiffness(model: &Model, terms: &[Box<dyn ForceTerm>]) -> Vec<f64> {
    let mut k: Vec<f64> = (0..model.len()).map(|i| model.bond_stiffness(i)).collect();
    for t in terms {
        t.add_node_stiffness(model, &mut k);
    }
    k
}

/// The stable step with the terms' fixed stiffness added to the bonds'
/// (Silling & Askari 2005, eq. 6.4: min_i sqrt(2ρ_i / K_i)) and the node
/// that sets it; `stable` and `node` (the bonds' alone) unchanged when
/// no term adds any.
pub(super) fn with_node_stiffness(
    model: &Model,
    terms: &[Box<dyn ForceTerm>],
    stable: f64,
    node: Option<usize>,
) -> (f64, Option<usize>) {
    let bonds: Vec<f64> = (0..model.len()).map(|i| model.bond_stiffness(i)).collect();
    let k = node_stiffness(model, terms);
    if k == bonds {
        return (stable, node);
    }
    let mut best = (f64::INFINITY, None);
    for (i, &ki) in k.iter().enumerate() {
        if ki > 0.0 {
            let dt = (2.0 * model.nodes.density[i] / ki).sqrt();
            if dt < best.0 {
                best = (dt, Some(i));
            }
        }
    }
    best
}

/// The time step in force and its history: time = t_anchor + (step −
/// step_anchor) dt, the anchor being the last change of the step (a fixed
/// step keeps (0, 0), so its time is step × dt).
#[derive(Clone, Debug)]
pub(super) struct Clock {
    /// Time step, ns.
    pub(super) dt: f64,
    /// Time of the last change of the step, ns.
    pub(super) t_anchor: f64,
    /// Step of the last change of the step.
    pub(super) step_anchor: u64,
    /// The time step at step 0, ns.
    pub(super) dt0: f64,
    /// Smallest and largest time step of the run so far, ns.
    pub(super) dt_range: (f64, f64),
    /// Times the adaptive time step changed.
    pub(super) dt_updates: u64,
    /// What set the time step at its last update.
    pub(super) dt_limit: StepLimit,
    /// Pair-list builds the step last followed.
    pub(super) builds_seen: u64,
    /// The sum over the steps since the last update of the step of the
    /// fastest node's drift, nm: no node has moved further since.
    pub(super) travel: f64,
    /// The margin the step in force counted the pairs' stiffness within,
    /// nm ([`STIFFNESS_MARGIN`]; 0 before the first update).
    pub(super) margin: f64,
}

impl Clock {
    /// A clock at step 0 with step `dt`, set by `limit`.
    pub(super) fn start(dt: f64, limit: StepLimit) -> Clock {
        Clock {
            dt,
            t_anchor: 0.0,
            step_anchor: 0,
            dt0: dt,
            dt_range: (dt, dt),
            dt_updates: 0,
            dt_limit: limit,
            builds_seen: 0,
            travel: 0.0,
            margin: 0.0,
        }
    }

    /// The time of `step`, ns.
    pub(super) fn time_at(&self, step: u64) -> f64 {
        self.t_anchor + (step - self.step_anchor) as f64 * self.dt
    }
}

/// The time step at step 0: `run.dt_ns` (refused above the stable step
/// unless `run.force_dt`), else the safety factor times the stable step
/// (refused when the model has no bonds); positive and finite.
pub(super) fn initial_dt(
    run: &crate::input::scene::RunSpec,
    stable: f64,
    stable_node: Option<usize>,
) -> Result<f64> {
    let dt = match run.dt_ns {
        Some(dt) => {
            if dt > stable && !run.force_dt {
                return Err(Error::invalid(
                    "run.dt_ns",
                    dt,
                    format!("exceeds the stable time step {stable:.6e} ns (set run.force_dt = true to run anyway)"),
                ));
            }
            dt
        }
        None => {
            if !stable.is_finite() {
                return Err(Error::invalid(
                    "run.dt_ns",
                    "(missing)",
                    "the model has no bonds, so no stable time step exists: give run.dt_ns",
                ));
            }
            run.safety_factor * stable
        }
    };
    // A zero step (from a zero-length bond, say) would never reach a
    // run's duration.
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::invalid(
            "run.dt_ns",
            dt,
            format!(
                "the time step must be positive and finite; the stable time step is {stable:e} ns (set by node {})",
                stable_node.map_or("none".into(), |n| n.to_string())
            ),
        ));
    }
    Ok(dt)
}

impl Simulation {
    /// Simulated time, ns.
    pub fn time(&self) -> f64 {
        self.run.clock.time_at(self.run.state.step)
    }

    /// Time step in force, ns.
    pub fn dt(&self) -> f64 {
        self.run.clock.dt
    }

    /// Sets the time step (ns) from the current step on, the time axis
    /// continuing from the current time. Refuses a step that is not
    /// positive and finite, or that exceeds the model's stable step
    /// ([`Simulation::stable_dt`]), and any step of an adaptive run (its
    /// step follows the pairs).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        if self.steps.adaptive {
            return Err(Error::invalid(
                "dt",
                dt,
                "the run's time step is adaptive (run.adaptive_dt): it follows the pairs",
            ));
        }
        let stable = self.steps.stable_dt;
        if !(dt > 0.0 && dt.is_finite()) || dt > stable {
            return Err(Error::invalid(
                "dt",
                dt,
                format!("a time step must be positive, finite and at most the stable time step {stable:.6e} ns"),
            ));
        }
        self.change_dt(dt);
        Ok(())
    }

    /// The time step at step 0, ns.
    pub fn dt0(&self) -> f64 {
        self.run.clock.dt0
    }

    /// Smallest and largest time step of the run so far, ns.
    pub fn dt_range(&self) -> (f64, f64) {
        self.run.clock.dt_range
    }

    /// Times the adaptive time step changed.
    pub fn dt_updates(&self) -> u64 {
        self.run.clock.dt_updates
    }

    /// What set the time step at its last update.
    pub fn dt_limit(&self) -> StepLimit {
        self.run.clock.dt_limit
    }

    /// Whether the time step follows the pairs (`run.adaptive_dt`).
    pub fn adaptive(&self) -> bool {
        self.steps.adaptive
    }

    /// Stable time step of the model, ns.
    pub fn stable_dt(&self) -> f64 {
        self.steps.stable_dt
    }

    /// The stable step with the pair terms' stiffness at step 0 (the
    /// adaptive step's bound before its safety factor), ns; `None` without
    /// pair lists. A fixed step above it is warned of by `perinet run`.
    pub fn stable_dt_pairs(&self) -> Option<f64> {
        self.steps.stable_dt_pairs
    }

    /// The anchor of the time axis: (time, step) of the last change of the
    /// time step (checkpoints).
    pub fn time_anchor(&self) -> (f64, u64) {
        (self.run.clock.t_anchor, self.run.clock.step_anchor)
    }

    /// Restores the time step, its anchor and its history (checkpoints):
    /// the step `dt`, its anchor (time, step), its updates so far, its
    /// smallest and largest value, and the drift since its last update
    /// and the margin it counted the pairs within (nm,
    /// [`Simulation::dt_travel`]).
    pub(crate) fn set_time_step(
        &mut self,
        dt: f64,
        (t_anchor, step_anchor): (f64, u64),
        (updates, range): (u64, (f64, f64)),
        (travel, margin): (f64, f64),
    ) {
        let c = &mut self.run.clock;
        c.travel = travel;
        c.margin = margin;
        c.dt = dt;
        c.t_anchor = t_anchor;
        c.step_anchor = step_anchor;
        c.dt_updates = updates;
        c.dt_range = range;
        c.builds_seen = self.run.pairs.builds();
    }

    /// The drift of the fastest node summed over the steps since the
    /// adaptive step's last update, and the margin that update counted the
    /// pairs' stiffness within, nm ((0, 0) for a fixed step).
    pub fn dt_travel(&self) -> (f64, f64) {
        (self.run.clock.travel, self.run.clock.margin)
    }

    /// The distance (nm) by which a listed pair's separation may change
    /// before the adaptive step is next updated, after a step whose
    /// fastest node drifted `drift` nm: [`STIFFNESS_MARGIN`] × the pair
    /// list's skin, or 2 × [`UPDATE_STEPS`] × `drift` if more, at most the
    /// skin (infinite without a list).
    fn stiffness_margin(&self, drift: f64) -> f64 {
        self.run.pairs.lists().first().map_or(f64::INFINITY, |l| {
            (STIFFNESS_MARGIN * l.skin)
                .max(2.0 * UPDATE_STEPS * drift)
                .min(l.skin)
        })
    }

    /// With an adaptive step, after a step whose fastest node drifted
    /// `drift` nm: updates the step if the pair lists were rebuilt since
    /// it last looked, or if the next step could take a node beyond half
    /// the margin ([`STIFFNESS_MARGIN`]) from where it was at the last
    /// update (the drift so far plus this step's, taken as the next one's).
    pub(super) fn follow_pairs(&mut self, drift: f64) {
        if self.steps.adaptive {
            let builds = self.run.pairs.builds();
            self.run.clock.travel += drift;
            let c = &self.run.clock;
            if builds != c.builds_seen || c.travel + drift >= 0.5 * c.margin {
                self.run.clock.builds_seen = builds;
                self.update_dt(drift);
            }
        }
    }

    /// The set-up's part of the time step: the stable step with the pairs,
    /// and with an adaptive step the step of the initial pairs, which
    /// becomes the step at step 0.
    pub(super) fn settle_initial_dt(&mut self) {
        self.steps.stable_dt_pairs = self.stable_dt_with_pairs();
        if self.steps.adaptive {
            self.run.clock.builds_seen = self.run.pairs.builds();
            self.update_dt(0.0);
            let c = &mut self.run.clock;
            c.dt_range = (c.dt, c.dt);
            c.dt_updates = 0;
            c.dt0 = c.dt;
        }
    }

    /// The adaptive time step at the current state: safety × min_i
    /// sqrt(2ρ_i / K_i) with K_i the bonds' stiffness plus that of every
    /// listed pair that can reach its stiff range within the margin
    /// ([`STIFFNESS_MARGIN`]; Silling & Askari 2005, eq. 6.4, with the
    /// pairs added), and at most [`MOVE_FRACTION`] × the shortest pair
    /// length scale / the largest node speed. Called at every rebuild of
    /// the pair lists and whenever the nodes may have used half the margin
    /// (deterministically: the same state gives the same step on any
    /// number of threads and after a resume); restarts the drift count.
    /// `drift`: the last step's drift of the fastest node, nm (the margin
    /// follows it, [`Simulation::stiffness_margin`]).
    fn update_dt(&mut self, drift: f64) {
        let margin = self.stiffness_margin(drift);
        self.run.clock.travel = 0.0;
        self.run.clock.margin = margin;
        let safety = self.steps.safety;
        let k = self.pair_stiffness(self.steps.bond_k.clone(), margin);
        let mut best = (f64::INFINITY, StepLimit::Bonds);
        for (i, &ki) in k.iter().enumerate() {
            if ki > 0.0 {
                // Silling & Askari 2005, eq. 6.4.
                let dt = safety * (2.0 * self.model.nodes.density[i] / ki).sqrt();
                if dt < best.0 {
                    let why = if ki > self.steps.bond_k[i] {
                        StepLimit::Pairs
                    } else {
                        StepLimit::Bonds
                    };
                    best = (dt, why);
                }
            }
        }
        let vmax = self
            .run
            .state
            .vel
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        let scale = self.steps.length_scale;
        if vmax > 0.0 && scale.is_finite() {
            let dm = safety * MOVE_FRACTION * scale / vmax;
            if dm < best.0 {
                best = (dm, StepLimit::Displacement);
            }
        }
        let (dt, why) = best;
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        self.run.clock.dt_limit = why;
        if dt != self.run.clock.dt {
            self.change_dt(dt);
            self.run.clock.dt_updates += 1;
        }
    }

    /// Makes `dt` the step from the current step on, anchoring the time
    /// axis at the current time, and widens the step's range to it.
    fn change_dt(&mut self, dt: f64) {
        let t = self.time();
        let c = &mut self.run.clock;
        c.t_anchor = t;
        c.step_anchor = self.run.state.step;
        c.dt = dt;
        c.dt_range = (c.dt_range.0.min(dt), c.dt_range.1.max(dt));
    }

    /// Per node, `k` (the bonds' stiffness, nN/nm per nm³) plus that of
    /// every listed pair that can reach its stiff range within the margin
    /// ([`crate::physics::forces::ForceTerm::add_pair_stiffness`]).
    fn pair_stiffness(&self, mut k: Vec<f64>, margin: f64) -> Vec<f64> {
        for t in &self.terms {
            if let Some(l) = self.run.pairs.of(t.as_ref()) {
                t.add_pair_stiffness(&self.model, &self.run.state.pos, (l, margin), &mut k);
            }
        }
        k
    }

    /// The stable step with the pair terms at the current state, ns:
    /// min_i sqrt(2ρ_i / K_i) over the nodes, K_i the bonds' and the
    /// listed pairs' stiffness (Silling & Askari 2005, eq. 6.4, with the
    /// pairs added, as `Simulation::update_dt` uses it, before its
    /// safety factor); `None` without pair lists.
    fn stable_dt_with_pairs(&self) -> Option<f64> {
        if self
            .terms
            .iter()
            .all(|t| self.run.pairs.of(t.as_ref()).is_none())
        {
            return None;
        }
        let k = self.pair_stiffness(
            node_stiffness(&self.model, &self.terms),
            self.stiffness_margin(0.0),
        );
        let dt = k
            .iter()
            .zip(&self.model.nodes.density)
            .filter(|(&ki, _)| ki > 0.0)
            .map(|(&ki, &rho)| (2.0 * rho / ki).sqrt())
            .fold(f64::INFINITY, f64::min);
        dt.is_finite().then_some(dt)
    }
}
