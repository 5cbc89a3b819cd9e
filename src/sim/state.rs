//! What a run changes. [`State`] holds the nodes' motion, the step and the
//! energy ledger's counters; `RunState` holds it beside the clock, the
//! reactions, the indenters' last forces, the pair lists and the per-node
//! energies of the last evaluation and the bonds' current parameter
//! indices (broken or not), break logs and separation histories
//! ([`BondStates`]). The α rule's stretch limits are kept by its term
//! ([`crate::model::StretchLimits`]); the model does not change.

use super::pairs::PairLists;
use super::timestep::Clock;
use crate::base::geometry::Vec3;
use crate::model::BondStates;

/// The dynamic state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Current positions, nm.
    pub pos: Vec<Vec3>,
    /// Velocities, nm/ns.
    pub vel: Vec<Vec3>,
    /// Force densities of the last evaluation (after constraints),
    /// fg/(nm²·ns²) = nN/nm³.
    pub force: Vec<Vec3>,
    /// Steps taken.
    pub step: u64,
    /// Work done on the model by constraints and body forces, aJ.
    pub external_work: f64,
    /// External power at the last step, aJ/ns (trapezoidal work).
    pub power: f64,
    /// Energy carried off by broken bonds so far, aJ (each bond's strain
    /// energy at the evaluation in which it broke).
    pub broken_energy: f64,
    /// Energy carried off by bonds that broke in the last evaluation under
    /// the LAMMPS rule: they still acted in it, so their energy leaves the
    /// strain sum, and enters `broken_energy`, with the next evaluation.
    pub pending_broken_energy: f64,
    /// Energy pair potentials gained when they switched on for pairs whose
    /// bond broke, aJ.
    pub switched_energy: f64,
    /// Energy the broken bonds would have carried off breaking exactly at
    /// their critical stretch, ½ c ν s0² L V_i V_j each, aJ.
    pub critical_energy: f64,
}

impl State {
    /// The state at step 0: at `pos` with velocities `vel`, no force yet,
    /// no work done, no bond broken.
    pub(super) fn initial(pos: Vec<Vec3>, vel: Vec<Vec3>) -> State {
        State {
            force: vec![Vec3::zeros(); pos.len()],
            pos,
            vel,
            step: 0,
            external_work: 0.0,
            power: 0.0,
            broken_energy: 0.0,
            pending_broken_energy: 0.0,
            switched_energy: 0.0,
            critical_energy: 0.0,
        }
    }
}

/// Everything of a simulation's own that changes during a run; the
/// simulation's other fields are fixed once it is set up.
#[derive(Clone, Debug)]
pub(super) struct RunState {
    /// Positions, velocities, forces, step, ledger counters.
    pub(super) state: State,
    /// The time step in force and its history.
    pub(super) clock: Clock,
    /// Reaction force on each constraint in the last evaluation, nN.
    pub(super) reactions: Vec<Vec3>,
    /// Per indenter, the force density on each of its nodes in the last
    /// evaluation (nN/nm³), for the external power.
    pub(super) indenter_forces: Vec<Vec<Vec3>>,
    /// The pair terms' neighbour list.
    pub(super) pairs: PairLists,
    /// Per-node energy of the last energy evaluation (aJ), per term.
    pub(super) node_energy: Vec<Vec<f64>>,
    /// The ledger H at step 0, aJ.
    pub(super) ledger0: f64,
    /// The bonds' current parameter indices, break logs and separation
    /// histories.
    pub(super) bonds: BondStates,
}
