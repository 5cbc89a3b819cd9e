//! One pair term for every pair potential: [`PairTerm`] owns the term's
//! view of the shared Verlet list (`PairView`), decides which pairs
//! count (pairs the potential couples; pairs joined by an intact bond
//! interact through the bond only, unless the potential acts on bonded
//! pairs too), keeps the separation history of broken pairs and books
//! the energy that switches on when a bond breaks. A [`PairPotential`]
//! says only what a pair feels: its constants, its force and energy, its
//! stiffness bound, its length scale and its cutoff.
//!
//! Each pair is evaluated once, from the row of its lower node in the
//! term's half view, in two passes: pass 1 runs over fixed chunks of
//! [`CHUNK`] rows in parallel, each chunk raising the separation
//! histories of its own rows only (the entry i→j, i < j, is the pair's
//! history), summing the forces on its rows and handing the opposite
//! forces and energy shares to the second nodes' buckets in row order;
//! pass 2 runs over fixed buckets of whole chunks in parallel, adding
//! what each bucket's nodes were handed, chunk by chunk in order, then
//! dividing each node's force by its volume. The order of every sum is
//! fixed by the node numbering: the same bits on any number of threads.

use super::pair_view::{can_reach, surely_beyond, Listed, PairView};
use super::{add_over_pairs, separation_direction, EvalCtx, ForceTerm, CHUNK};
use crate::base::geometry::Vec3;
use crate::base::neighbors::{ListSpec, VerletList};
use crate::model::{BondStates, ChunkFamily, ChunkMut, Model};

/// How a potential treats a pair joined by a bond.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bonded {
    /// Bonded pairs interact like any other (LAMMPS pair_peri_pmb's
    /// contact): no history, nothing switches on.
    Interact,
    /// A pair joined by an intact bond interacts through the bond only; a
    /// pair whose bond broke interacts through the potential, with its
    /// separation history ([`PairPotential::history`]).
    Exclude,
}

/// What a pair whose bond broke switches on: its energy (aJ) and, if it
/// feels a force, the force's magnitude (nN, positive repulsive).
pub type Switched = (f64, Option<f64>);

/// What a pair feels. Distances are nm, energies aJ, forces nN, volumes
/// nm³; `Pair` holds a pair's constants.
pub trait PairPotential: Send + Sync {
    /// The constants of one node pair.
    type Pair: Copy;
    /// Short name (energy column).
    fn name(&self) -> &'static str;
    /// How pairs joined by a bond count.
    fn bonded(&self) -> Bonded;
    /// The neighbour list the potential needs: the largest cutoff of any
    /// pair, and the skin.
    fn list(&self) -> ListSpec;
    /// The shortest length over which the force changes.
    fn length_scale(&self) -> f64;
    /// Whether nodes i and j interact at all (default: every pair).
    fn couples(&self, _model: &Model, _i: usize, _j: usize) -> bool {
        true
    }
    /// The constants of the pair of nodes i and j.
    fn pair(&self, model: &Model, i: usize, j: usize) -> Self::Pair;
    /// The distance from which the pair has no force and no energy.
    fn cutoff(&self, p: &Self::Pair) -> f64;
    /// A bound on the squared cutoff of every pair of node i: pairs at
    /// least this far apart are skipped before their constants are read
    /// (default: none).
    fn row_cutoff2(&self, _i: usize) -> f64 {
        f64::INFINITY
    }
    /// The distance r of a pair at squared distance `r2`, if the pair acts
    /// there.
    fn acts(&self, p: &Self::Pair, r2: f64) -> Option<f64>;
    /// The root-free path of a pair joined by no bond, at squared
    /// distance `r2`: `Some((g, share))` where the force on node i is
    /// −g (x_j − x_i) (g in nN/nm, positive repulsive; the term divides
    /// by V_i once per node) and `share` is each node's share of the
    /// pair's energy (aJ); None: take the general path ([`Self::acts`],
    /// [`Self::force`]). Default: always None.
    #[inline]
    fn plain(&self, _p: &Self::Pair, _r2: f64) -> Option<(f64, f64)> {
        None
    }
    /// For a pair whose bond broke, at distance r: reads or raises its
    /// separation history `h` and returns the distance its energy is taken
    /// at, or None when it does not act; may change the pair's constants.
    fn history(&self, p: &mut Self::Pair, r: f64, h: &mut History) -> Option<f64>;
    /// The force (nN) on node i along ê_ji (positive: repulsive; on j the
    /// opposite) and each node's share of the pair's energy (aJ), at
    /// distance r with the energy taken at `r_eff`; None: nothing.
    fn force(&self, p: &Self::Pair, r: f64, r_eff: f64, vi: f64, vj: f64) -> Option<(f64, f64)>;
    /// The length below which two nodes count as coincident
    /// ([`separation_direction`]).
    fn scale(&self, p: &Self::Pair) -> f64;
    /// A pair whose bond broke in the last bond evaluation, at distance r
    /// with history `h`: the energy and force it has now.
    fn switched(
        &self,
        p: &mut Self::Pair,
        r: f64,
        h: Option<f64>,
        vi: f64,
        vj: f64,
    ) -> Option<Switched>;
    /// The largest force density on i per nm of relative displacement the
    /// pair can reach while its distance changes by less than `skin`.
    fn stiffness(&self, p: &Self::Pair, r: f64, skin: f64, vi: f64, vj: f64) -> f64;
}

/// The separation history of a broken pair: the largest distance the
/// pair has had since its bond broke (None when not tracked). The one
/// place the pair term reads and writes the run's bond state: the entry
/// of the pair's row, in the row's chunk's state.
pub struct History<'a> {
    sep: &'a mut ChunkFamily,
    b: usize,
}

impl History<'_> {
    /// The history, nm.
    #[inline]
    pub fn get(&self) -> Option<f64> {
        self.sep.separation(self.b)
    }
    /// Raises the history to at least `r` (nm) and returns it.
    #[inline]
    pub fn raise(&mut self, r: f64) -> Option<f64> {
        self.sep.raise_separation(self.b, r)
    }
}

/// The history of bond entry `b` of family `f` (of a row of the chunk
/// `st`), or None when the bond is intact.
#[inline]
fn broken<'a>(st: &'a mut ChunkMut<'_>, (f, b): (usize, usize)) -> Option<History<'a>> {
    st.is_broken(f, b).then(|| History {
        sep: st.family(f),
        b,
    })
}

/// The pairs (i < j) whose bonds broke in the last bond evaluation, in
/// the families' order and each family's log order.
fn broken_pairs(states: &BondStates) -> Vec<(u32, u32)> {
    states
        .all_breaks()
        .filter(|e| e.i <= e.j)
        .map(|e| (e.i, e.j))
        .collect()
}

/// Pass 2 of [`PairTerm::gather`]: per bucket of `per_bucket` nodes in
/// parallel, adds to each node's sums in `acc` what the chunks of rows
/// `given` handed it, chunk by chunk in order, then adds the sums into
/// `force` as densities (force / V_i) and, when `want_energy`, into
/// `node_energy`.
fn hand_over(
    (acc, given, per_bucket): (&mut [(Vec3, f64)], &[Buckets], usize),
    model: &Model,
    (force, node_energy): (&mut [Vec3], &mut [f64]),
    want_energy: bool,
) {
    use rayon::prelude::*;
    let vol = &model.nodes.volume;
    acc.par_chunks_mut(per_bucket)
        .zip(force.par_chunks_mut(per_bucket))
        .zip(node_energy.par_chunks_mut(per_bucket))
        .enumerate()
        .for_each(|(b, ((ach, fch), ech))| {
            let base = b * per_bucket;
            // Only rows below the bucket's end hand it anything (j > i).
            let sources = (base + per_bucket).div_ceil(CHUNK).min(given.len());
            for x in given[..sources].iter().flat_map(|g| &g[b]) {
                let a = &mut ach[x.j as usize - base];
                a.0 += x.f;
                a.1 += x.share;
            }
            for (k, ((a, f), e)) in ach.iter().zip(fch).zip(ech).enumerate() {
                if a.0 != Vec3::zeros() {
                    *f += a.0 / vol[base + k];
                }
                if want_energy {
                    *e += a.1;
                }
            }
        });
}

/// Each item's class (an index into the returned table) and the table of
/// the distinct items in order of first appearance, told apart by `key`
/// (the bits of their values, so a class holds exactly its items' values).
pub(crate) fn classes_of<T: Copy, K: Eq + std::hash::Hash>(
    items: impl Iterator<Item = T>,
    key: impl Fn(&T) -> K,
) -> (Vec<u32>, Vec<T>) {
    let mut index = std::collections::HashMap::new();
    let mut table = Vec::new();
    let class = items
        .map(|t| {
            *index.entry(key(&t)).or_insert_with(|| {
                table.push(t);
                (table.len() - 1) as u32
            })
        })
        .collect();
    (class, table)
}

/// A pair term: a potential on the pairs of a Verlet list.
#[derive(Debug)]
pub struct PairTerm<P> {
    pot: P,
    /// The listed pairs that can come within their cutoff before the next
    /// rebuild, with their bonds.
    view: PairView,
    /// The forces of the pairs switched on in the last evaluation
    /// ([`ForceTerm::switched_forces`]).
    switched: Vec<(u32, Vec3)>,
    /// Scratch of [`Self::gather`]: per chunk of rows, per bucket of
    /// nodes, what the chunk's pairs give their second nodes.
    given: Vec<Buckets>,
    /// Scratch of [`Self::gather`]: per node, its force (nN) and energy
    /// share sums (aJ).
    acc: Vec<(Vec3, f64)>,
}

/// What pass 1 gives the second node j of an acting pair (i, j), i < j:
/// the force on j (nN) and j's share of the pair's energy (aJ).
#[derive(Clone, Copy, Debug)]
struct Given {
    j: u32,
    f: Vec3,
    share: f64,
}

/// What one chunk of rows hands on in pass 1: per bucket of nodes, in
/// row order.
type Buckets = Vec<Vec<Given>>;

/// The most buckets of nodes pass 2 gathers in (each of whole chunks).
const MAX_BUCKETS: usize = 64;

impl<P: PairPotential> PairTerm<P> {
    /// The term of a potential.
    pub fn of(pot: P) -> PairTerm<P> {
        PairTerm {
            pot,
            view: PairView::default(),
            switched: Vec::new(),
            given: Vec::new(),
            acc: Vec::new(),
        }
    }

    /// The potential.
    pub fn potential(&self) -> &P {
        &self.pot
    }

    /// The energy (aJ) this term switched on in this evaluation: for each
    /// pair in the break log whose (first) bond is broken and which the
    /// potential couples, its energy now ([`PairPotential::switched`]).
    /// With the separation history the bond term logged the break in this
    /// evaluation at this distance. Under the bpm rule no history is kept
    /// and the pair terms run before the bonds ([`crate::sim`]'s term
    /// order): the log holds the last evaluation's breaks, whose pairs
    /// feel the plain potential from this evaluation on. Their forces,
    /// on i and the opposite on j, go to [`ForceTerm::switched_forces`].
    fn switched_on(&mut self, (model, states): (&Model, &BondStates), pos: &[Vec3]) -> f64 {
        self.switched.clear();
        if self.pot.bonded() == Bonded::Interact {
            return 0.0;
        }
        let (x0, vol) = (&model.nodes.position, &model.nodes.volume);
        let mut sum = 0.0;
        for (a, b) in broken_pairs(states) {
            let (i, j) = (a as usize, b as usize);
            if !self.pot.couples(model, i, j) {
                continue;
            }
            let Some((f, e)) = model
                .bond_entry(i, j)
                .filter(|&(f, e)| states.is_broken(f, e))
            else {
                continue;
            };
            let h = states.separation(f, i, e);
            let d = pos[j] - pos[i];
            let r = d.norm();
            let mut p = self.pot.pair(model, i, j);
            let Some((u, f)) = self.pot.switched(&mut p, r, h, vol[i], vol[j]) else {
                continue;
            };
            sum += u;
            if let Some(f) = f {
                let fi = separation_direction(i, j, &d, r, self.pot.scale(&p), x0) * -f;
                self.switched.push((a, fi));
                self.switched.push((b, -fi));
            }
        }
        sum
    }

    /// The force on node i (nN) of the pair of view entry `e` of row i
    /// and each node's share of the pair's energy (aJ), `st` the bond
    /// state of i's chunk (which holds the authoritative separation
    /// history, that of the entry i→j with i < j); None: the pair does
    /// not act. The force on j is the opposite.
    #[inline]
    fn pair_force(
        &self,
        (model, st): (&Model, &mut ChunkMut<'_>),
        pos: &[Vec3],
        (i, e, row_cut2): (usize, &Listed, f64),
    ) -> Option<(Vec3, f64)> {
        let (x0, vol) = (&model.nodes.position, &model.nodes.volume);
        let pot = &self.pot;
        let j = e.j as usize;
        let d = pos[j] - pos[i];
        let r2 = d.norm_squared();
        if r2 >= row_cut2 {
            return None;
        }
        let mut p = pot.pair(model, i, j);
        let bond = (pot.bonded() == Bonded::Exclude)
            .then(|| self.view.bond(model, i, e))
            .flatten();
        if bond.is_none() {
            if let Some((g, share)) = pot.plain(&p, r2) {
                return Some((d * -g, share));
            }
        }
        let r = pot.acts(&p, r2)?;
        let mut r_eff = r;
        if let Some(bond) = bond {
            let mut h = broken(st, bond)?;
            r_eff = pot.history(&mut p, r, &mut h)?;
        }
        let (mag, share) = pot.force(&p, r, r_eff, vol[i], vol[j])?;
        Some((
            separation_direction(i, j, &d, r, pot.scale(&p), x0) * -mag,
            share,
        ))
    }

    /// Pass 1 for node i: the sum over its half row (pairs j > i) of the
    /// forces on i (nN) and of i's energy shares (aJ); the opposite force
    /// and the share of each acting pair go to j's bucket of `given`
    /// (buckets of `per_bucket` nodes), in row order.
    fn half_row(
        &self,
        (model, st): (&Model, &mut ChunkMut<'_>),
        pos: &[Vec3],
        i: usize,
        (given, per_bucket): (&mut [Vec<Given>], usize),
    ) -> (Vec3, f64) {
        let row_cut2 = self.pot.row_cutoff2(i);
        let (mut f, mut w) = (Vec3::zeros(), 0.0);
        for e in self.view.row(i) {
            if let Some((fi, share)) = self.pair_force((model, st), pos, (i, e, row_cut2)) {
                f += fi;
                w += share;
                given[e.j as usize / per_bucket].push(Given {
                    j: e.j,
                    f: -fi,
                    share,
                });
            }
        }
        (f, w)
    }

    /// Every pair of the half view once, both nodes' forces and energy
    /// shares accumulated in a fixed order (module doc), added into
    /// `force` as densities (force / V_i) and, when `want_energy`, into
    /// `node_energy`: the same bits on any number of threads.
    fn gather(
        &mut self,
        (model, states): (&Model, &mut BondStates),
        pos: &[Vec3],
        (force, node_energy): (&mut [Vec3], &mut [f64]),
        want_energy: bool,
    ) {
        use rayon::prelude::*;
        let n = force.len();
        assert!(
            states.rows_per_chunk() == CHUNK && states.chunks_len() == n.div_ceil(CHUNK),
            "bond states in {} chunks of {} rows, {} nodes",
            states.chunks_len(),
            states.rows_per_chunk(),
            n
        );
        let chunks = n.div_ceil(CHUNK);
        let per_bucket = CHUNK * chunks.div_ceil(MAX_BUCKETS).max(1);
        let buckets = n.div_ceil(per_bucket);
        let (mut given, mut acc) = (
            std::mem::take(&mut self.given),
            std::mem::take(&mut self.acc),
        );
        given.resize_with(chunks, Vec::new);
        acc.clear();
        acc.resize(n, (Vec3::zeros(), 0.0));
        let this = &*self;
        // Pass 1: the half rows, in fixed chunks of rows.
        acc.par_chunks_mut(CHUNK)
            .zip(given.par_iter_mut())
            .zip(states.chunks_mut().into_par_iter())
            .enumerate()
            .for_each(|(ci, ((ach, g), mut st))| {
                g.resize_with(buckets, Vec::new);
                g.iter_mut().for_each(Vec::clear);
                for (k, a) in ach.iter_mut().enumerate() {
                    *a = this.half_row((model, &mut st), pos, ci * CHUNK + k, (g, per_bucket));
                }
            });
        hand_over(
            (&mut acc, &given, per_bucket),
            model,
            (force, node_energy),
            want_energy,
        );
        (self.given, self.acc) = (given, acc);
    }
}

impl<P: PairPotential> ForceTerm for PairTerm<P> {
    fn name(&self) -> &'static str {
        self.pot.name()
    }

    fn pair_list(&self) -> Option<ListSpec> {
        Some(self.pot.list())
    }

    /// [`PairPotential::stiffness`] of every listed pair the potential
    /// couples that can come within its cutoff before the next rebuild.
    fn add_pair_stiffness(
        &self,
        model: &Model,
        pos: &[Vec3],
        (pairs, margin): (&VerletList, f64),
        k: &mut [f64],
    ) {
        let (skin, pot, vol) = (margin.min(pairs.skin), &self.pot, &model.nodes.volume);
        // Every cutoff is at most the list's: a pair surely beyond it and
        // the margin is skipped before its constants and root.
        let far = pot.list().cutoff + skin;
        add_over_pairs(pairs, pos, k, |i, j| {
            if !pot.couples(model, i, j) {
                return 0.0;
            }
            let r2 = (pos[j] - pos[i]).norm_squared();
            if surely_beyond(r2, far) {
                return 0.0;
            }
            let p = pot.pair(model, i, j);
            pot.stiffness(&p, r2.sqrt(), skin, vol[i], vol[j])
        });
    }

    fn length_scale(&self) -> f64 {
        self.pot.length_scale()
    }

    fn switched_forces(&self) -> &[(u32, Vec3)] {
        &self.switched
    }

    fn add_forces(
        &mut self,
        (model, states): (&Model, &mut BondStates),
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        let Some(pairs) = ctx.pairs else {
            self.switched.clear();
            return 0.0;
        };
        let mut view = std::mem::take(&mut self.view);
        let pot = &self.pot;
        // The half view: each pair once, in the row of its lower node.
        view.refresh(pairs, model, pos, |i, j, r2, skin| {
            j > i
                && pot.couples(model, i, j)
                && can_reach(r2, pot.cutoff(&pot.pair(model, i, j)), skin)
        });
        self.view = view;
        self.gather((model, states), pos, (force, node_energy), ctx.want_energy);
        self.switched_on((model, states), pos)
    }
}
