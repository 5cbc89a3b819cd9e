//! A pair term's own view of the shared Verlet list: the listed pairs the
//! term can act on before the next rebuild, each with its bond (if the
//! pair is bonded, broken or not), resolved once per list build instead of
//! a search of the bond rows per pair per evaluation.
//!
//! A pair is left out of the view only when the term would skip it in
//! every evaluation until the next rebuild, with no side effect: the sums
//! over the remaining pairs, taken in the list's order, have the same bits
//! as the sums over the whole list.

use super::CHUNK;
use crate::base::geometry::Vec3;
use crate::base::neighbors::{max_move2, BuildPositions, VerletList};
use crate::model::Model;
use rayon::prelude::*;

/// A listed pair's bond: none.
const NO_BOND: u32 = u32::MAX;
/// A listed pair's bond: to be searched for (the model's bond entries do
/// not fit 32-bit indices).
const LOOK_UP: u32 = u32::MAX - 1;

/// One pair of a [`PairView`] row.
#[derive(Clone, Copy, Debug)]
pub struct Listed {
    /// The partner node.
    pub j: u32,
    /// The bond entry i→j, numbered across the model's families in order.
    bond: u32,
}

/// Force evaluations a view aims to last between refreshes: its skin
/// follows the nodes' measured speed so that the fastest node crosses half
/// of it in about this many evaluations.
const TARGET_EVALS: f64 = 20.0;

/// The smallest view skin, as a fraction of the list's skin.
const MIN_SKIN_FRACTION: f64 = 1.0 / 16.0;

/// The pairs of a Verlet list a term keeps, row by row in the list's
/// order, with a skin of its own (at most the list's): refreshed from the
/// list when the list is rebuilt or a node has moved more than half the
/// view's skin since the view was made, or when the nodes move slowly
/// enough for a view of less than half its skin.
#[derive(Debug, Default)]
pub struct PairView {
    /// The [`VerletList::id`] the view was made from (0: none).
    id: u64,
    /// The rows of each [`CHUNK`] nodes, as they were made.
    blocks: Vec<Block>,
    /// The first global entry number of each family.
    fam_base: Vec<usize>,
    /// The positions the view was made at (nm); empty when they are the
    /// positions of the list build it was made from (`shared`), which the
    /// list keeps (a view made at a list build keeps no copy: 24 B a node).
    at: Vec<Vec3>,
    /// Whether the view was made at the positions of list build `id`.
    shared: bool,
    /// Tests: always keep a copy (the reference the shared positions are
    /// checked against).
    #[cfg(test)]
    own_copy: bool,
    /// The view's skin (nm; 0: not chosen yet).
    skin: f64,
    /// Evaluations since the view was made.
    evals: u32,
}

/// The rows of [`CHUNK`] consecutive nodes: row k is
/// `entries[offsets[k]..offsets[k + 1]]`.
#[derive(Debug, Default)]
struct Block {
    offsets: Vec<usize>,
    entries: Vec<Listed>,
}

impl PairView {
    /// Brings the view up to date for `list` and positions `pos`: made
    /// anew, when the list was rebuilt or a node moved more than half the
    /// view's skin s since, with the pairs (i, j) of the list for which
    /// `keep(i, j, r2, s)` holds, r2 the squared distance (nm²) at `pos`.
    /// Parallel in fixed blocks: the same view on any number of threads.
    pub fn refresh(
        &mut self,
        list: &VerletList,
        model: &Model,
        pos: &[Vec3],
        keep: impl Fn(usize, usize, f64, f64) -> bool + Sync,
    ) {
        self.evals = self.evals.saturating_add(1);
        // Whether `pos` are the list's build positions: compared once,
        // when first asked.
        let at_list = std::cell::OnceCell::new();
        let is_at_list = || *at_list.get_or_init(|| same_bits(list.built_at(), pos));
        let moved = self.max_moved(list, pos, &is_at_list);
        let next = self.next_skin(list.skin, moved);
        // Made anew when it no longer holds every pair that can interact,
        // or, after TARGET_EVALS evaluations, when the measured speeds ask
        // for less than half its skin (fewer pairs to scan).
        let shrink = f64::from(self.evals) >= TARGET_EVALS && next < 0.5 * self.skin;
        if self.id != 0 && self.id == list.id() && moved <= 0.5 * self.skin && !shrink {
            return;
        }
        self.skin = next;
        self.evals = 0;
        self.shared = is_at_list();
        #[cfg(test)]
        {
            self.shared &= !self.own_copy;
        }
        self.at.clear();
        if self.shared {
            self.at.shrink_to_fit();
        } else {
            self.at.extend_from_slice(pos);
        }
        self.make(list, model, pos, &keep);
        self.id = list.id();
    }

    /// The largest distance a node has moved since the view was made (nm;
    /// infinite when there is no view of these positions); `is_at_list`
    /// tells whether `pos` are the list's build positions. A NaN distance
    /// counts as 0 ([`max_move2`]).
    fn max_moved(&self, list: &VerletList, pos: &[Vec3], is_at_list: &dyn Fn() -> bool) -> f64 {
        if self.id == 0 {
            return f64::INFINITY;
        }
        let at = if self.shared {
            match list.positions_of(self.id) {
                Some(BuildPositions::Current(at)) => at,
                // The list was rebuilt at `pos` (in this evaluation): its
                // measure of the move from the view's positions is the one
                // made here from a copy of them.
                Some(BuildPositions::Replaced(m2)) if is_at_list() => return m2.sqrt(),
                _ => return f64::INFINITY,
            }
        } else {
            &self.at
        };
        if at.len() != pos.len() {
            return f64::INFINITY;
        }
        max_move2(pos, at).sqrt()
    }

    /// The skin of the next view (nm): the list's at first; then
    /// 2 × (the fastest node's distance per evaluation) × TARGET_EVALS,
    /// between 1/16 of the list's skin and the list's skin.
    fn next_skin(&self, list_skin: f64, moved: f64) -> f64 {
        if self.skin <= 0.0 || !moved.is_finite() || self.evals == 0 {
            return list_skin;
        }
        let rate = moved / f64::from(self.evals);
        let s = 2.0 * rate * TARGET_EVALS;
        if s.is_finite() {
            s.clamp(MIN_SKIN_FRACTION * list_skin, list_skin)
        } else {
            list_skin
        }
    }

    /// Fills the rows from `list` at positions `pos` with the view's skin.
    fn make(
        &mut self,
        list: &VerletList,
        model: &Model,
        pos: &[Vec3],
        keep: &(impl Fn(usize, usize, f64, f64) -> bool + Sync),
    ) {
        let csr = &list.list;
        let mut base = 0;
        self.fam_base = model
            .bonds
            .iter()
            .map(|f| {
                let b = base;
                base += f.entries();
                b
            })
            .collect();
        let fits = base < LOOK_UP as usize;
        let (fam_base, skin) = (&self.fam_base, self.skin);
        let n = csr.rows().min(pos.len());
        // The old rows are freed before the new ones are made, and the
        // rows stay in the blocks they are made in (no copy into one
        // array: at a refresh only the old rows and the new ones would
        // coexist, and the old ones are gone).
        self.blocks = Vec::new();
        self.blocks = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|blk| {
                let mut offsets = Vec::with_capacity(CHUNK + 1);
                offsets.push(0);
                let mut entries = Vec::new();
                for i in blk * CHUNK..((blk + 1) * CHUNK).min(n) {
                    let kept = |j: u32| {
                        keep(
                            i,
                            j as usize,
                            (pos[j as usize] - pos[i]).norm_squared(),
                            skin,
                        )
                    };
                    row_pairs(model, i, csr.row(i), fam_base, fits, kept, |j, bond| {
                        entries.push(Listed { j, bond });
                    });
                    offsets.push(entries.len());
                }
                entries.shrink_to_fit();
                Block { offsets, entries }
            })
            .collect();
    }

    /// The kept pairs of node i (none beyond the list's rows).
    #[inline]
    pub fn row(&self, i: usize) -> &[Listed] {
        match self.blocks.get(i / CHUNK) {
            Some(b) => {
                let k = i % CHUNK;
                match (b.offsets.get(k), b.offsets.get(k + 1)) {
                    (Some(&s), Some(&e)) => &b.entries[s..e],
                    _ => &[],
                }
            }
            None => &[],
        }
    }

    /// The number of kept pairs.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.blocks.iter().map(|b| b.entries.len()).sum()
    }

    /// Tests: a view that always keeps a copy of its positions (the
    /// reference a view on the list's positions is checked against).
    #[cfg(test)]
    pub(crate) fn owning_copy() -> PairView {
        PairView {
            own_copy: true,
            ..PairView::default()
        }
    }

    /// Tests: (skin bits, evaluations since made, made at the list's
    /// positions, positions kept).
    #[cfg(test)]
    pub(crate) fn probe(&self) -> (u64, u32, bool, usize) {
        (self.skin.to_bits(), self.evals, self.shared, self.at.len())
    }

    /// The (family, entry) of the bond i→j of a pair of row i, if there is
    /// one: the same as [`Model::bond_entry`].
    #[inline]
    pub fn bond(&self, model: &Model, i: usize, e: &Listed) -> Option<(usize, usize)> {
        match e.bond {
            NO_BOND => None,
            LOOK_UP => model.bond_entry(i, e.j as usize),
            g => {
                let g = g as usize;
                let f = self.fam_base.partition_point(|&b| b <= g) - 1;
                Some((f, g - self.fam_base[f]))
            }
        }
    }
}

/// Calls `f(j, bond)` for every partner j of the sorted list row of node i
/// that passes `kept(j)`, with the global number of the bond entry i→j
/// (the first family holding one, as [`Model::bond_entry`]), [`NO_BOND`],
/// or [`LOOK_UP`] when the numbers do not fit. Walks each family's sorted
/// row along the list row.
fn row_pairs(
    model: &Model,
    i: usize,
    row: &[u32],
    fam_base: &[usize],
    fits: bool,
    kept: impl Fn(u32) -> bool,
    mut f: impl FnMut(u32, u32),
) {
    let mut cursor: [usize; 8] = [0; 8];
    let walk = fits && model.bonds.len() <= cursor.len();
    for &j in row {
        if !kept(j) {
            continue;
        }
        if !walk {
            let bond = if model.bond_entry(i, j as usize).is_some() {
                LOOK_UP
            } else {
                NO_BOND
            };
            f(j, bond);
            continue;
        }
        let mut bond = NO_BOND;
        for (fi, fam) in model.bonds.iter().enumerate() {
            let r = fam.row_range(i);
            let p = &fam.partners()[r.clone()];
            let c = &mut cursor[fi];
            while *c < p.len() && p[*c] < j {
                *c += 1;
            }
            if bond == NO_BOND && *c < p.len() && p[*c] == j {
                bond = (fam_base[fi] + r.start + *c) as u32;
            }
        }
        f(j, bond);
    }
}

/// Whether a pair `r2_build` (nm², squared distance when a view is made)
/// apart can come closer than `reach` (nm) while each node moves at most
/// half of `skin` (nm): r_build < reach + skin, with a margin for rounding.
#[inline]
pub fn can_reach(r2_build: f64, reach: f64, skin: f64) -> bool {
    let r = reach + skin * (1.0 + 1e-9) + 1e-9 * reach;
    let lim = r * r * (1.0 + 1e-12);
    // A NaN keeps the pair.
    !matches!(
        r2_build.partial_cmp(&lim),
        Some(std::cmp::Ordering::Greater | std::cmp::Ordering::Equal)
    )
}

/// Whether a pair at squared distance `r2` (nm²) is certainly at least
/// `d` (nm) apart, i.e. `r2.sqrt() >= d` holds: r2 ≥ d²(1 + 10⁻¹²) (the
/// margin covers the rounding of d² and of the root, so the exact test
/// is left only for pairs within a hair of d). False for a NaN.
#[inline]
pub fn surely_beyond(r2: f64, d: f64) -> bool {
    r2 >= d * d * (1.0 + 1e-12)
}

/// Whether two position arrays hold the same bits.
fn same_bits(a: &[Vec3], b: &[Vec3]) -> bool {
    a.len() == b.len()
        && a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)).all(|(p, q)| {
            p.iter()
                .zip(q)
                .all(|(p, q)| (0..3).all(|k| p[k].to_bits() == q[k].to_bits()))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surely_beyond_implies_the_root_test_and_nan_keeps_pairs() {
        let mut x = 0.123_456_789_f64;
        for _ in 0..100_000 {
            // A deterministic spread of distances and squared distances
            // around them, within a few ulps and beyond.
            x = (x * 3.987_654_321 + 0.311).fract();
            let d = 0.1 + 3.0 * x;
            for k in [-3.0, -1.0, 0.0, 1e-16, 1e-13, 1e-12, 2e-12, 1e-9] {
                let r2 = d * d * (1.0 + k);
                if surely_beyond(r2, d) {
                    assert!(r2.sqrt() >= d, "r2 {r2} d {d}");
                }
            }
        }
        assert!(!surely_beyond(f64::NAN, 1.0) && !surely_beyond(1.0, f64::NAN));
        assert!(can_reach(f64::NAN, 1.0, 0.5) && can_reach(4.0, f64::NAN, 0.5));
        assert!(can_reach(2.24, 1.0, 0.5) && !can_reach(2.26, 1.0, 0.5));
    }
}
