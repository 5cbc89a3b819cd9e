//! Neighbor search: all pairs of points closer than a cutoff, on a uniform
//! cell grid (cells at least one cutoff wide). Output is a CSR list per
//! point, sorted by partner index, identical on any number of threads.
//! [`brute_force_within`] is the O(N²) oracle for tests.
//!
//! The file is one algorithm (about 390 lines) followed by its unit tests,
//! which reach its private cell-grid helpers: it stays whole.

use crate::base::geometry::Vec3;
use rayon::prelude::*;

/// Neighbors of every point as CSR: the partners of point i are
/// `partner[offsets[i]..offsets[i + 1]]`, in increasing order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Csr {
    /// Row starts, length n + 1.
    pub offsets: Vec<usize>,
    /// Partner indices.
    pub partner: Vec<u32>,
}

impl Csr {
    /// Partners of point `i`.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.partner[self.offsets[i]..self.offsets[i + 1]]
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// Builds a CSR from per-row lists.
    pub fn from_rows(rows: Vec<Vec<u32>>) -> Csr {
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        offsets.push(0);
        let total: usize = rows.iter().map(Vec::len).sum();
        let mut partner = Vec::with_capacity(total);
        for r in rows {
            partner.extend_from_slice(&r);
            offsets.push(partner.len());
        }
        Csr { offsets, partner }
    }
}

/// A uniform grid of cells over a set of points, with one layer of empty
/// cells around it (so that the 27 cells around any point's cell exist).
pub struct CellGrid {
    origin: Vec3,
    cell: f64,
    /// Cells per axis, the padding included.
    dims: [usize; 3],
    /// Points sorted by cell (a counting sort, stable: a cell's points in
    /// increasing index); `start[c]..start[c + 1]` index into `sorted`.
    start: Vec<u32>,
    /// The points in that order with their positions, `(pos[j], j)`: a
    /// scan of consecutive cells streams positions with no indirection.
    sorted: Vec<(Vec3, u32)>,
    /// Each point's cell (index into `start`), by point index.
    cell_of: Vec<u32>,
}

/// Largest number of cells a grid of n points uses: 4n + 1024 (cells grow
/// beyond the cutoff rather than exceed it, so that a few nodes flying far
/// from the rest cannot make a build allocate and clear millions of cells).
fn max_cells(n: usize) -> usize {
    4 * n + 1024
}

/// The grid's corner, cell width and cells per axis for `pos` and `cutoff`.
fn layout(pos: &[Vec3], cutoff: f64) -> (Vec3, f64, [usize; 3]) {
    let mut min = Vec3::repeat(f64::INFINITY);
    let mut max = Vec3::repeat(f64::NEG_INFINITY);
    for p in pos {
        min = min.inf(p);
        max = max.sup(p);
    }
    if pos.is_empty() {
        min = Vec3::zeros();
        max = Vec3::zeros();
    }
    // Cells a little wider than the cutoff: two points whose computed
    // distance rounds to the cutoff must never fall two cells apart.
    let mut cell = cutoff.max(1e-12) * (1.0 + 1e-9);
    let count = |lo: &Vec3, hi: &Vec3, cell: f64| {
        [0, 1, 2]
            .map(|k| (((hi[k] - lo[k]) / cell).floor() as usize).saturating_add(1))
            .iter()
            .fold(1usize, |a, &b| a.saturating_mul(b))
    };
    if count(&min, &max, cell) > max_cells(pos.len()) {
        // A few nodes far from the rest (fragments flying off) must not
        // coarsen the grid of the bulk: grid the 1st..99th percentile
        // box (plus one cutoff) and clamp outliers into its edge cells.
        // Clamping moves two points within a cutoff of each other at most
        // into adjacent cells, so no pair is lost.
        for k in 0..3 {
            let mut v: Vec<f64> = pos.iter().map(|p| p[k]).collect();
            let n = v.len();
            let lo_i = n / 100;
            let hi_i = n - 1 - n / 100;
            let lo = *v.select_nth_unstable_by(lo_i, f64::total_cmp).1;
            let hi = *v.select_nth_unstable_by(hi_i, f64::total_cmp).1;
            min[k] = (lo - cutoff).max(min[k]);
            max[k] = (hi + cutoff).min(max[k]);
        }
    }
    let ext = max - min;
    let dims = loop {
        let d = [0, 1, 2].map(|k| ((ext[k] / cell).floor() as usize).saturating_add(1));
        if d[0].saturating_mul(d[1]).saturating_mul(d[2]) <= max_cells(pos.len()) {
            break d;
        }
        cell *= 1.5;
    };
    // An axis two cells deep becomes one: every point's 27 cells cover
    // both layers anyway, so no pair changes and a scan visits a third of
    // the runs (a membrane thinner than two cells is one layer; binning
    // clamps to the last cell, so the layer holds every point).
    let dims = dims.map(|d| if d == 2 { 1 } else { d });
    (min, cell, dims)
}

impl CellGrid {
    /// Bins `pos` into cells at least `cutoff` wide.
    ///
    /// Panics if the points or the cells do not fit 32-bit indices (more
    /// than about 2²⁵ points).
    pub fn new(pos: &[Vec3], cutoff: f64) -> CellGrid {
        let (min, cell, inner) = layout(pos, cutoff);
        let dims = inner.map(|d| d + 2);
        let ncell = dims[0] * dims[1] * dims[2];
        assert!(
            pos.len() < u32::MAX as usize && ncell < u32::MAX as usize,
            "a cell grid of {} points in {ncell} cells does not fit 32-bit indices",
            pos.len()
        );
        // The cell of each point, one past the padding: coordinate
        // min(floor((p − min)/cell), d − 1) + 1 along each axis (outliers
        // below the box, and NaN, saturate to 0 before the shift).
        let mut cell_of = vec![0u32; pos.len()];
        cell_of
            .par_chunks_mut(4096)
            .zip(pos.par_chunks(4096))
            .for_each(|(cells, ps)| {
                for (c, p) in cells.iter_mut().zip(ps) {
                    let bin = |k: usize| {
                        (((p[k] - min[k]) / cell) as i64).clamp(0, inner[k] as i64 - 1) as usize + 1
                    };
                    *c = ((bin(2) * dims[1] + bin(1)) * dims[0] + bin(0)) as u32;
                }
            });
        let mut start = vec![0u32; ncell + 1];
        for &c in &cell_of {
            start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start[..ncell].to_vec();
        let mut sorted = vec![(Vec3::zeros(), 0u32); pos.len()];
        for (i, (&c, p)) in cell_of.iter().zip(pos).enumerate() {
            let f = &mut fill[c as usize];
            sorted[*f as usize] = (*p, i as u32);
            *f += 1;
        }
        CellGrid {
            origin: min,
            cell,
            dims,
            start,
            sorted,
            cell_of,
        }
    }

    /// The points of the cells x0..x1 (exclusive) of row (y, z), padded
    /// coordinates: consecutive in the cell order, so one contiguous run of
    /// `sorted`.
    fn run(&self, z: usize, y: usize, x0: usize, x1: usize) -> std::ops::Range<usize> {
        let row = (z * self.dims[1] + y) * self.dims[0];
        self.start[row + x0] as usize..self.start[row + x1] as usize
    }

    /// Calls `f(j)` for every point j in the 27 cells around `p`.
    pub fn for_each_near(&self, p: &Vec3, mut f: impl FnMut(u32)) {
        // Padded coordinates: 0 and d − 1 are the empty layer.
        let c = [0, 1, 2].map(|k| {
            let v = ((p[k] - self.origin[k]) / self.cell).floor();
            (v.clamp(-1.0, (self.dims[k] - 2) as f64) + 1.0) as usize
        });
        let lo = |k: usize| c[k].saturating_sub(1);
        let hi = |k: usize| (c[k] + 2).min(self.dims[k]);
        for z in lo(2)..hi(2) {
            for y in lo(1)..hi(1) {
                for &(_, j) in &self.sorted[self.run(z, y, lo(0), hi(0))] {
                    f(j);
                }
            }
        }
    }

    /// Calls `f(j)` for every point j ≠ i with |p_j − p_i|² ≤ `c2` (the
    /// oracle's test, `(p_j − p_i).norm_squared()`, on the same values),
    /// where `pi` is point i's position: the points of the 27 cells around
    /// i's own cell, nine runs of three cells along x. Two points within
    /// the cutoff are at most one cell apart along each axis (cells are
    /// wider than the cutoff, and the clamping of outliers into edge cells
    /// keeps neighbours adjacent), so none is missed.
    #[inline]
    fn for_each_within(&self, i: usize, pi: Vec3, c2: f64, mut f: impl FnMut(u32)) {
        let [d0, d1, d2] = self.dims;
        let plane = d0 * d1;
        // The cell at (−1, −1, −1) from i's: inside the padded grid. Along
        // an axis one cell deep (padded: three) only the middle layer
        // holds points.
        let corner = self.cell_of[i] as usize - 1 - d0 - plane;
        let (z0, z1) = if d2 == 3 { (1, 2) } else { (0, 3) };
        let (y0, y1) = if d1 == 3 { (1, 2) } else { (0, 3) };
        for dz in z0..z1 {
            for dy in y0..y1 {
                let row = corner + dz * plane + dy * d0;
                let r = self.start[row] as usize..self.start[row + 3] as usize;
                for &(q, j) in &self.sorted[r] {
                    if (q - pi).norm_squared() <= c2 && j as usize != i {
                        f(j);
                    }
                }
            }
        }
    }
}

/// For every point, the other points with |p_i − p_j| ≤ cutoff that pass
/// `keep(i, j)`, sorted by index (parallel over points, deterministic).
pub fn within(pos: &[Vec3], cutoff: f64, keep: impl Fn(usize, usize) -> bool + Sync) -> Csr {
    within_blocks(pos, cutoff, keep).to_csr()
}

/// Points per block of [`within_blocks`] (fixed: the result never depends
/// on the thread count); one allocation per block, not per point.
const BLOCK: usize = 1024;

/// [`within`], the rows left in the blocks of 1,024 points (`BLOCK`) they are
/// found in (no copy into one array: a Verlet list's rebuild holds the
/// blocks, not the blocks and their copy).
pub fn within_blocks(
    pos: &[Vec3],
    cutoff: f64,
    keep: impl Fn(usize, usize) -> bool + Sync,
) -> BlockCsr {
    let grid = CellGrid::new(pos, cutoff);
    let c2 = cutoff * cutoff;
    let n = pos.len();
    let blocks = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let range = b * BLOCK..((b + 1) * BLOCK).min(n);
            let mut offsets = Vec::with_capacity(range.len() + 1);
            offsets.push(0);
            let mut partner = Vec::with_capacity(range.len() * 16);
            for i in range {
                let start = partner.len();
                grid.for_each_within(i, pos[i], c2, |j| {
                    if keep(i, j as usize) {
                        partner.push(j);
                    }
                });
                insertion_sort(&mut partner[start..]);
                offsets.push(partner.len());
            }
            // The block at its length.
            partner.shrink_to_fit();
            Csr { offsets, partner }
        })
        .collect();
    BlockCsr { rows: n, blocks }
}

/// Neighbours of every point as CSR rows in blocks of 1,024 (`BLOCK`)
/// consecutive points: block b holds the rows of points b·BLOCK on, each
/// block a [`Csr`] of its own.
#[derive(Clone, Debug, Default)]
pub struct BlockCsr {
    rows: usize,
    blocks: Vec<Csr>,
}

impl BlockCsr {
    /// Partners of point `i`, in increasing order (none beyond the rows).
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        match self.blocks.get(i / BLOCK) {
            Some(b) if i % BLOCK < b.rows() => b.row(i % BLOCK),
            _ => &[],
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of partners over all rows.
    pub fn len(&self) -> usize {
        self.blocks.iter().map(|b| b.partner.len()).sum()
    }

    /// Whether there are no partners.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The same rows as one [`Csr`].
    pub fn to_csr(&self) -> Csr {
        let mut offsets = Vec::with_capacity(self.rows + 1);
        offsets.push(0);
        let mut partner = Vec::with_capacity(self.len());
        for b in &self.blocks {
            let base = partner.len();
            offsets.extend(b.offsets[1..].iter().map(|&o| base + o));
            partner.extend_from_slice(&b.partner);
        }
        Csr { offsets, partner }
    }
}

/// Sorts a short slice (a row of partners, mostly in order already).
fn insertion_sort(v: &mut [u32]) {
    for k in 1..v.len() {
        let x = v[k];
        let mut m = k;
        while m > 0 && v[m - 1] > x {
            v[m] = v[m - 1];
            m -= 1;
        }
        v[m] = x;
    }
}

/// How many partners [`within`] would list, counted without storing them:
/// `Ok(total)`, or once the running total exceeds `limit`, `Err((counted,
/// scanned))`, the partners of the first `scanned` points (rounds of a
/// fixed size, so the answer does not depend on the thread count). Lets a
/// caller refuse a search too large to allocate before allocating it.
pub fn count_within(
    pos: &[Vec3],
    cutoff: f64,
    keep: impl Fn(usize, usize) -> bool + Sync,
    limit: u64,
) -> std::result::Result<u64, (u64, usize)> {
    const BLOCK: usize = 256;
    const ROUND: usize = 8 * BLOCK;
    let grid = CellGrid::new(pos, cutoff);
    let c2 = cutoff * cutoff;
    let n = pos.len();
    let mut total = 0u64;
    for round in (0..n).step_by(ROUND) {
        let end = (round + ROUND).min(n);
        total += (round..end)
            .step_by(BLOCK)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|b| {
                let mut count = 0u64;
                for (i, &pi) in pos.iter().enumerate().take((b + BLOCK).min(end)).skip(b) {
                    grid.for_each_within(i, pi, c2, |j| {
                        count += u64::from(keep(i, j as usize));
                    });
                }
                count
            })
            .sum::<u64>();
        if total > limit {
            return Err((total, end));
        }
    }
    Ok(total)
}

/// The O(N²) reference of [`within`], for tests.
pub fn brute_force_within(pos: &[Vec3], cutoff: f64, keep: impl Fn(usize, usize) -> bool) -> Csr {
    let c2 = cutoff * cutoff;
    let rows = (0..pos.len())
        .map(|i| {
            (0..pos.len())
                .filter(|&j| j != i && (pos[j] - pos[i]).norm_squared() <= c2 && keep(i, j))
                .map(|j| j as u32)
                .collect()
        })
        .collect();
    Csr::from_rows(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_within_counts_what_within_lists_and_stops_at_the_limit() {
        let pos: Vec<Vec3> = (0..3000)
            .map(|k| Vec3::new((k % 20) as f64, ((k / 20) % 15) as f64, (k / 300) as f64))
            .collect();
        for cut in [0.5, 1.0, 1.8, 3.0, 100.0] {
            let keep = |i: usize, j: usize| !(i + j).is_multiple_of(3);
            let n = within(&pos, cut, keep).partner.len() as u64;
            assert_eq!(count_within(&pos, cut, keep, n), Ok(n), "cut {cut}");
            if n > 0 {
                let (counted, scanned) = count_within(&pos, cut, keep, n - 1).unwrap_err();
                assert!(counted > n - 1 && counted <= n && scanned <= pos.len());
            }
        }
    }

    #[test]
    fn grid_matches_brute_force_on_a_lattice() {
        let mut pos = Vec::new();
        for i in 0..6 {
            for j in 0..5 {
                for k in 0..4 {
                    pos.push(Vec3::new(i as f64, j as f64 * 1.1, k as f64 * 0.9));
                }
            }
        }
        for cut in [0.5, 1.0, 1.5, 2.2, 10.0] {
            assert_eq!(
                within(&pos, cut, |_, _| true),
                brute_force_within(&pos, cut, |_, _| true)
            );
        }
    }

    /// The rows in blocks are the rows of the one-array search, across
    /// several blocks and a partial last one; rows beyond the points are
    /// empty.
    #[test]
    fn blocks_hold_the_rows_of_the_one_array_search() {
        let n = 2 * BLOCK + 300;
        let mut x = 0.123_f64;
        let mut next = || {
            x = (x * 3.987_654_321 + 0.311).fract();
            x
        };
        let pos: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(30.0 * next(), 30.0 * next(), 5.0 * next()))
            .collect();
        let keep = |i: usize, j: usize| !(i + j).is_multiple_of(7);
        let blocks = within_blocks(&pos, 2.0, keep);
        let brute = brute_force_within(&pos, 2.0, keep);
        assert_eq!(blocks.rows(), n);
        assert_eq!(blocks.len(), brute.partner.len());
        assert!(blocks.len() > 5 * n, "{} pairs", blocks.len());
        for i in 0..n {
            assert_eq!(blocks.row(i), brute.row(i), "row {i}");
        }
        for i in [n, n + 1, 3 * BLOCK, 10 * BLOCK] {
            assert!(blocks.row(i).is_empty(), "row {i}");
        }
        assert_eq!(blocks.to_csr(), brute);
    }
}

/// What a pair term asks of its neighbour list: its interaction cutoff
/// and the skin beyond it, nm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ListSpec {
    /// Interaction cutoff, nm.
    pub cutoff: f64,
    /// Skin, nm.
    pub skin: f64,
}

impl ListSpec {
    /// One list serving both: the larger cutoff and the larger skin.
    pub fn cover(self, other: ListSpec) -> ListSpec {
        ListSpec {
            cutoff: self.cutoff.max(other.cutoff),
            skin: self.skin.max(other.skin),
        }
    }
}

/// A Verlet list: the pairs within `cutoff + skin` at the last build,
/// rebuilt when some node has moved more than half the skin since then
/// (so no pair within `cutoff` can be missing). Rows are sorted; the build
/// is parallel and gives the same list on any number of threads.
#[derive(Clone, Debug)]
pub struct VerletList {
    /// Interaction cutoff, nm.
    pub cutoff: f64,
    /// Skin, nm.
    pub skin: f64,
    /// The pairs (both directions).
    pub list: BlockCsr,
    built_at: Vec<Vec3>,
    /// The build before this one ([`VerletList::id`]; 0: none) and the
    /// largest squared distance (nm²) a node had moved from its positions
    /// when this build replaced it ([`max_move2`]): a view made at that
    /// build, which keeps no positions of its own, measures its nodes'
    /// speed from it.
    prev_id: u64,
    prev_move2: f64,
    /// Number of builds so far.
    pub builds: u64,
    /// Identifies this build of the list (unique in the process, new at
    /// every build and restore): a pair term keeps views derived from the
    /// list and refreshes them when the id changes.
    id: u64,
}

/// The next [`VerletList`] build id (0: never built).
static NEXT_LIST_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A fresh build id.
fn next_list_id() -> u64 {
    NEXT_LIST_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl VerletList {
    /// An empty list (built on first use).
    pub fn new(cutoff: f64, skin: f64) -> VerletList {
        VerletList {
            cutoff,
            skin,
            list: BlockCsr::default(),
            built_at: Vec::new(),
            prev_id: 0,
            prev_move2: f64::INFINITY,
            builds: 0,
            id: 0,
        }
    }

    /// An empty list for `spec`.
    pub fn of(spec: ListSpec) -> VerletList {
        VerletList::new(spec.cutoff, spec.skin)
    }

    /// Whether some node moved more than skin/2 since the last build.
    pub fn needs_rebuild(&self, pos: &[Vec3]) -> bool {
        self.rebuild_for(self.moved2(pos))
    }

    /// The largest squared distance (nm²) a node moved since the last
    /// build ([`max_move2`]); None when the node count differs from the
    /// build's.
    fn moved2(&self, pos: &[Vec3]) -> Option<f64> {
        (self.built_at.len() == pos.len()).then(|| max_move2(pos, &self.built_at))
    }

    /// Whether a move of [`VerletList::moved2`] asks for a rebuild: more
    /// than skin/2, or another node count.
    fn rebuild_for(&self, moved2: Option<f64>) -> bool {
        moved2.is_none_or(|m2| m2 > 0.25 * self.skin * self.skin)
    }

    /// The positions of the last build (empty before the first).
    pub fn built_at(&self) -> &[Vec3] {
        &self.built_at
    }

    /// The id of the current build: different after every build or
    /// restore (0 before the first).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// For the build `id`, if it is this one or the one before: its
    /// positions, or (the one before, whose positions are gone) the
    /// largest squared distance a node had moved from them when this build
    /// replaced it ([`max_move2`] of the positions of this build against
    /// them).
    pub fn positions_of(&self, id: u64) -> Option<BuildPositions<'_>> {
        if id == 0 {
            None
        } else if id == self.id {
            Some(BuildPositions::Current(&self.built_at))
        } else if id == self.prev_id {
            Some(BuildPositions::Replaced(self.prev_move2))
        } else {
            None
        }
    }

    /// Rebuilds the list as it was built at positions `at`, with the build
    /// count `builds` (checkpoints: the resumed run then rebuilds at the
    /// same steps as an uninterrupted one).
    pub fn restore(&mut self, at: Vec<Vec3>, builds: u64) {
        // The old list is freed before the new one is built.
        self.list = BlockCsr::default();
        (self.prev_id, self.prev_move2) = (0, f64::INFINITY);
        if !at.is_empty() {
            self.list = within_blocks(&at, self.cutoff + self.skin, |_, _| true);
        }
        self.built_at = at;
        self.builds = builds;
        self.id = next_list_id();
    }

    /// Rebuilds if needed.
    pub fn update(&mut self, pos: &[Vec3]) {
        let moved2 = self.moved2(pos);
        if self.rebuild_for(moved2) {
            // The old list is freed before the new one is built, and the
            // build positions are overwritten in place (peak memory).
            self.list = BlockCsr::default();
            self.list = within_blocks(pos, self.cutoff + self.skin, |_, _| true);
            self.prev_move2 = moved2.unwrap_or(f64::INFINITY);
            self.prev_id = self.id;
            self.built_at.clear();
            self.built_at.extend_from_slice(pos);
            self.builds += 1;
            self.id = next_list_id();
        }
    }
}

/// The positions a [`VerletList`] build was made at, as
/// [`VerletList::positions_of`] gives them.
#[derive(Clone, Copy, Debug)]
pub enum BuildPositions<'a> {
    /// The current build's positions (nm).
    Current(&'a [Vec3]),
    /// The build before: its positions are gone, and this is the largest
    /// squared distance (nm²) a node had moved from them at the current
    /// build.
    Replaced(f64),
}

/// The largest squared distance (nm²) between `pos` and `at`, node by
/// node, in fixed chunks (the same value on any number of threads; a NaN
/// distance counts as 0, as `f64::max` has it).
pub fn max_move2(pos: &[Vec3], at: &[Vec3]) -> f64 {
    pos.par_chunks(BLOCK)
        .zip(at.par_chunks(BLOCK))
        .map(|(p, q)| {
            p.iter()
                .zip(q)
                .map(|(p, q)| (p - q).norm_squared())
                .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}
