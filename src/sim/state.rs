//! What a run changes. [`State`] holds the nodes' motion, the step and the
//! energy ledger's counters; `RunState` holds it beside the clock, the
//! reactions, the indenters' last forces, the pair lists, the energies of
//! the last evaluation (the strain term's per node, every term's total)
//! and the bonds' broken bits, break logs and separation histories
//! ([`BondStates`]). The α rule's stretch limits are kept by its term
//! ([`crate::model::StretchLimits`]); the model does not change.

use super::pairs::PairLists;
use super::timestep::Clock;
use crate::base::geometry::Vec3;
use crate::model::BondStates;
use crate::physics::forces::{EnergySlot, ForceTerm};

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
    /// The energies of the last evaluation with energies on.
    pub(super) energy: NodeEnergies,
    /// The ledger H at step 0, aJ.
    pub(super) ledger0: f64,
    /// The bonds' broken bits, break logs and separation histories.
    pub(super) bonds: BondStates,
}

/// The energies of the last evaluation with energies on: the strain
/// term's per node (frames write its density), every term's total, and
/// one per-node array the other terms share, each summed into its total
/// as soon as it is evaluated.
#[derive(Clone, Debug)]
pub(super) struct NodeEnergies {
    /// The strain term's energy of every node, aJ (zeros without one).
    pub(super) strain: Vec<f64>,
    /// The per-node energy (aJ) of the term evaluated last other than
    /// the strain term; empty when there is none.
    pub(super) scratch: Vec<f64>,
    /// Each term's energy, Σ over its nodes, aJ, in term order.
    pub(super) totals: Vec<f64>,
}

impl NodeEnergies {
    /// Zero energies of `terms` on `n` nodes.
    pub(super) fn for_terms(terms: &[Box<dyn ForceTerm>], n: usize) -> NodeEnergies {
        let others = terms.len() > usize::from(strain_index(terms).is_some());
        NodeEnergies {
            strain: vec![0.0; n],
            scratch: if others { vec![0.0; n] } else { Vec::new() },
            totals: vec![0.0; terms.len()],
        }
    }
}

/// The index of the strain term among `terms`: the first of the strain
/// slot.
pub(super) fn strain_index(terms: &[Box<dyn ForceTerm>]) -> Option<usize> {
    terms.iter().position(|t| t.slot() == EnergySlot::Strain)
}
