//! The pair terms' neighbour list ([`PairLists`]) and what the
//! simulation tells of it.

use super::Simulation;
use crate::base::geometry::Vec3;
use crate::base::neighbors::{ListSpec, VerletList};
use crate::physics::forces::ForceTerm;

/// The neighbour list of a simulation's pair terms: one list, covering
/// the largest cutoff and skin any pair term asks for
/// ([`ForceTerm::pair_list`]), shared by every pair term (contact and van
/// der Waals filter its pairs by their own cutoffs, so their forces are
/// those of separate lists), and updated once per force evaluation, before
/// the terms run. Follows the terms: if they are replaced by hand, the
/// next evaluation makes the list theirs.
#[derive(Clone, Debug, Default)]
pub(super) struct PairLists {
    list: Option<VerletList>,
    /// The node count of the positions the list is for.
    nodes: usize,
}

impl PairLists {
    /// The list the terms need, if any.
    fn spec(terms: &[Box<dyn ForceTerm>]) -> Option<ListSpec> {
        terms
            .iter()
            .filter_map(|t| t.pair_list())
            .reduce(ListSpec::cover)
    }

    /// The list of `terms` over `nodes` nodes, not built yet.
    pub(super) fn for_terms(terms: &[Box<dyn ForceTerm>], nodes: usize) -> PairLists {
        PairLists {
            list: PairLists::spec(terms).map(VerletList::of),
            nodes,
        }
    }

    /// Makes the list the one `terms` need (a fresh one if they changed)
    /// and brings it up to date for `pos`.
    pub(super) fn update(&mut self, terms: &[Box<dyn ForceTerm>], pos: &[Vec3]) {
        let spec = PairLists::spec(terms);
        let have = self.list.as_ref().map(|l| ListSpec {
            cutoff: l.cutoff,
            skin: l.skin,
        });
        if spec != have {
            *self = PairLists::for_terms(terms, pos.len());
        }
        if let Some(l) = &mut self.list {
            l.update(pos);
        }
    }

    /// The list of `term`, if it is a pair term.
    pub(super) fn of(&self, term: &dyn ForceTerm) -> Option<&VerletList> {
        term.pair_list().and(self.list.as_ref())
    }

    /// Builds of the list so far (0 without one).
    pub(super) fn builds(&self) -> u64 {
        self.list.as_ref().map_or(0, |l| l.builds)
    }

    /// The lists, in the order the checkpoint stores them.
    pub(super) fn lists(&self) -> &[VerletList] {
        self.list.as_slice()
    }

    /// The node count of the positions the lists are for.
    pub(super) fn nodes(&self) -> usize {
        self.nodes
    }

    /// Restores the lists as built at `at` with their build counts, one
    /// (positions, builds) per list of [`PairLists::lists`].
    pub(super) fn restore(&mut self, lists: Vec<(Vec<Vec3>, u64)>) {
        for (l, (at, builds)) in self.list.iter_mut().zip(lists) {
            l.restore(at, builds);
        }
    }
}

impl Simulation {
    /// Neighbour-list builds of each term's list so far, in term order (0
    /// for a term without a list; terms sharing a list report its builds
    /// each).
    pub fn list_builds_per_term(&self) -> Vec<u64> {
        self.terms
            .iter()
            .map(|t| self.run.pairs.of(t.as_ref()).map_or(0, |l| l.builds))
            .collect()
    }

    /// The neighbour lists, in the order the checkpoint stores them.
    pub fn pair_lists(&self) -> &[VerletList] {
        self.run.pairs.lists()
    }
}
