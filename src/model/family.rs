//! Bond families: the CSR arrays of a family's entries and their
//! parameter table ([`BondFamily`]), fixed once built, and the builder
//! that makes one a row at a time. Which entries are broken is the run's
//! ([`super::BondStates`]).

use crate::base::error::{Error, Result};

/// What a family of bonds joins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BondKind {
    /// Along a fiber, up to m nodes apart.
    Fiber,
    /// Within a CNT, within its horizon.
    Cnt,
    /// Within a 3-D solid, within its horizon.
    Solid,
    /// Between fibers (or distant parts of one fiber) at crossovers.
    Crossover,
    /// Fiber–CNT and CNT–CNT.
    Interface,
}

/// The parameters of a bond entry, shared by all entries with the same
/// bits (a lattice block has a handful; a wavy fiber about one per bond).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct BondParams {
    /// Reference length |ξ|, nm.
    pub r0: f64,
    /// 1/L with L the length the stretch is measured against: |ξ|, except
    /// for crossover bonds shorter than the crossover distance d, where
    /// L = d (two fibers generated within hundredths of a nm of each other
    /// would otherwise be joined by a bond that breaks, and limits the time
    /// step, on a hundredth of a nm), 1/nm.
    pub inv_len: f64,
    /// c·ν·V_j: force density per unit stretch, fg/(nm²·ns²) = nN/nm³.
    pub coef: f64,
    /// Critical stretch.
    pub s0: f64,
}

/// One family of bonds as CSR: the entries of node i are
/// `offsets[i]..offsets[i + 1]`, sorted by partner. Per entry: the partner
/// (u32) and the index of the bond's own parameters in `table` (u32). The
/// run keeps a broken bit per entry ([`super::BondStates`]): an entry's
/// current index is its own, or [`BROKEN`] once broken, a parameter set
/// that exerts no force and never breaks, so the force loop needs no
/// broken branch; partner and own index are the 8 bytes the force loop
/// streams, with a bit per entry.
#[derive(Clone, Debug)]
pub struct BondFamily {
    /// Kind of the family.
    pub kind: BondKind,
    /// Row starts, length n + 1 (u32: a family's entries are below
    /// 2²⁹, [`crate::model::MAX_BOND_ENTRIES`]; [`FamilyBuilder`]
    /// refuses more than u32 counts).
    offsets: Vec<u32>,
    /// Partner node of each entry, each below n (checked by
    /// [`BondFamily::new`]; the vectorised loop gathers with them).
    partner: Vec<u32>,
    /// The entry's own parameter index (never changes), inside `table`.
    own: Vec<u32>,
    /// Distinct parameter sets; `table[BROKEN]` is the broken bond's.
    table: Vec<BondParams>,
}

/// A bond entry that broke: its row's node, its partner, the distance at
/// the break (nm) and the entry's half of the pair energy it carried off,
/// V_i · ¼ c ν V_j s² L (aJ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BreakEvent {
    /// Row node (0-based).
    pub i: u32,
    /// Partner node (0-based).
    pub j: u32,
    /// Distance at the break, nm.
    pub r: f64,
    /// This entry's half of the bond energy at the break, aJ.
    pub energy: f64,
    /// The bond's force on node i at the break, nN (V_i c ν V_j s ê_ij).
    pub force: [f64; 3],
    /// This entry's half of the bond energy at the critical stretch,
    /// V_i · ¼ c ν V_j s0² L, aJ.
    pub critical: f64,
}

/// Index of the broken bond's parameters in every family's table: zero
/// coefficient, 1/L = 0 (so zero stretch) and infinite critical stretch.
pub const BROKEN: u32 = 0;

const BROKEN_PARAMS: BondParams = BondParams {
    r0: 1.0,
    inv_len: 0.0,
    coef: 0.0,
    s0: f64::INFINITY,
};

impl BondFamily {
    /// Number of nodes the family's rows cover (every partner is below it).
    #[inline]
    pub fn node_count(&self) -> usize {
        self.offsets.len() - 1
    }
    /// Number of directed entries (each bond appears in both rows).
    #[inline]
    pub fn entries(&self) -> usize {
        self.partner.len()
    }
    /// Row starts, length [`BondFamily::node_count`] + 1.
    #[inline]
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }
    /// Partner node of every entry, row by row.
    #[inline]
    pub fn partners(&self) -> &[u32] {
        &self.partner
    }
    /// Partner node of entry b.
    #[inline]
    pub fn partner(&self, b: usize) -> u32 {
        self.partner[b]
    }
    /// The own parameter index of every entry, each inside
    /// [`BondFamily::table`] (an entry's current index while unbroken).
    #[inline]
    pub fn own_params(&self) -> &[u32] {
        &self.own
    }
    /// The distinct parameter sets; index [`BROKEN`] is the broken bond's.
    #[inline]
    pub fn table(&self) -> &[BondParams] {
        &self.table
    }
    /// The bond's own parameters (also once it is broken).
    #[inline]
    pub fn params(&self, b: usize) -> &BondParams {
        &self.table[self.own[b] as usize]
    }
    /// Reference length of entry b, nm.
    #[inline]
    pub fn r0(&self, b: usize) -> f64 {
        self.params(b).r0
    }
    /// c·ν·V_j of entry b.
    #[inline]
    pub fn coef(&self, b: usize) -> f64 {
        self.params(b).coef
    }
    /// Entries of node i.
    #[inline]
    pub fn row_range(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }
    /// The event of entry b of row i breaking at distance `r` (nm),
    /// carrying off `energy` (aJ, the entry's half) with `force` on node i
    /// (nN), node i of volume `vol_i` (nm³): its critical energy is
    /// V_i · ¼ c ν V_j s0² L (the PMB micropotential, Silling 2000, at
    /// s = s0, halved per entry).
    #[cold]
    pub fn break_event(
        &self,
        (i, b): (usize, usize),
        r: f64,
        energy: f64,
        force: [f64; 3],
        vol_i: f64,
    ) -> BreakEvent {
        let p = self.params(b);
        let critical = 0.25 * p.coef * p.s0 * p.s0 / p.inv_len * vol_i;
        BreakEvent {
            i: i as u32,
            j: self.partner[b],
            r,
            energy,
            force,
            critical,
        }
    }
    /// A family from its rows: `rows[i]` holds node i's entries (in any
    /// order; they are sorted by partner). Refuses, naming the value,
    /// what the vectorised force loop could not index safely: a partner
    /// not below `rows.len()`, more nodes than its 32-bit gathers reach
    /// (n × 3 ≥ 2³¹), more distinct parameter sets than they reach
    /// (≥ 2²⁹).
    pub fn new(kind: BondKind, rows: Vec<Vec<BondEntry>>) -> Result<BondFamily> {
        let n = rows.len();
        let mut b = FamilyBuilder::new(kind, n)?;
        if let Some((i, e)) = rows
            .iter()
            .enumerate()
            .find_map(|(i, r)| r.iter().find(|e| e.partner as usize >= n).map(|e| (i, e)))
        {
            return Err(partner_outside(i, e.partner, n));
        }
        b.reserve(rows.iter().map(Vec::len).sum());
        for (i, mut row) in rows.into_iter().enumerate() {
            b.push_row(i, &mut row)?;
        }
        Ok(b.finish())
    }
}

/// The refusal of entry partner `p` in node i's row of a family of `n`
/// nodes.
fn partner_outside(i: usize, p: u32, n: usize) -> Error {
    Error::invalid(
        format!("bonds of node {i}: partner"),
        p,
        format!("a partner must be a node of the family's {n} nodes"),
    )
}

/// A [`BondFamily`] built a row at a time, node after node, so that bond
/// formation never holds every row's [`BondEntry`]s (40 bytes an entry)
/// at once: each row is sorted by partner and appended as partners and
/// parameter indices (8 bytes an entry), its parameter sets looked up in
/// an index of the table (4 bytes a slot, `ParamIndex`). The result is
/// the family [`BondFamily::new`] gives for the same rows.
pub(super) struct FamilyBuilder {
    kind: BondKind,
    /// The family's node count (every partner is below it).
    n: usize,
    offsets: Vec<u32>,
    partner: Vec<u32>,
    own: Vec<u32>,
    table: Vec<BondParams>,
    index: ParamIndex,
}

impl FamilyBuilder {
    /// An empty family of `n` nodes; refuses more nodes than the
    /// vectorised loop's 32-bit gathers reach (n × 3 ≥ 2³¹).
    pub fn new(kind: BondKind, n: usize) -> Result<FamilyBuilder> {
        if n.saturating_mul(3) >= i32::MAX as usize {
            return Err(Error::invalid(
                "nodes",
                n,
                "more than 715 million nodes are not supported",
            ));
        }
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        Ok(FamilyBuilder {
            kind,
            n,
            offsets,
            partner: Vec::new(),
            own: Vec::new(),
            table: vec![BROKEN_PARAMS],
            index: ParamIndex::new(),
        })
    }

    /// Room for `entries` more entries.
    pub fn reserve(&mut self, entries: usize) {
        self.partner.reserve_exact(entries);
        self.own.reserve_exact(entries);
    }

    /// Appends node i's entries (in any order; sorted here, and `row` left
    /// empty), after empty rows for the nodes since the last row. Refuses
    /// a node not after the last row's, a partner not below the node
    /// count, and more distinct parameter sets than the loop indexes.
    pub fn push_row(&mut self, i: usize, row: &mut Vec<BondEntry>) -> Result<()> {
        self.pad_to(i)?;
        if i >= self.n {
            return Err(Error::Internal(format!(
                "bond row of node {i} in a family of {} nodes",
                self.n
            )));
        }
        if let Some(e) = row.iter().find(|e| e.partner as usize >= self.n) {
            return Err(partner_outside(i, e.partner, self.n));
        }
        row.sort_by_key(|e| e.partner);
        for e in row.drain(..) {
            let p = BondParams {
                r0: e.r0,
                inv_len: 1.0 / e.len,
                coef: e.coef,
                s0: e.s0,
            };
            let idx = self.index.find_or_insert(&mut self.table, p)?;
            self.partner.push(e.partner);
            self.own.push(idx);
        }
        self.offsets.push(entry_count(self.partner.len())?);
        Ok(())
    }

    /// Empty rows up to (not including) node i.
    fn pad_to(&mut self, i: usize) -> Result<()> {
        let have = self.offsets.len() - 1;
        if i < have {
            return Err(Error::Internal(format!(
                "bond row of node {i} after the row of node {}",
                have - 1
            )));
        }
        let end = entry_count(self.partner.len())?;
        self.offsets.resize(i + 1, end);
        Ok(())
    }

    /// The family, its remaining rows empty, its storage cut to its length.
    pub fn finish(mut self) -> BondFamily {
        // Below u32::MAX: push_row refused a row that would end beyond.
        let end = self.offsets.last().copied().unwrap_or(0);
        self.offsets.resize(self.n + 1, end);
        self.partner.shrink_to_fit();
        self.table.shrink_to_fit();
        self.own.shrink_to_fit();
        BondFamily {
            kind: self.kind,
            offsets: self.offsets,
            partner: self.partner,
            own: self.own,
            table: self.table,
        }
    }
}

/// A family's entry count as a row start (u32), or the refusal of more
/// entries than a family's row starts hold.
fn entry_count(entries: usize) -> Result<u32> {
    u32::try_from(entries).map_err(|_| {
        Error::invalid(
            "bonds",
            entries,
            "more bond entries in one family than its 32-bit row starts hold (2^32)",
        )
    })
}

/// An open-addressing index of a parameter table: slots hold table indices
/// (`EMPTY` when free), found by the hash of a set's bits, at most half
/// full. Sets are equal when their four f64 are equal bit for bit, as the
/// keys of a hash map of the bits would be; a set is added to the table at
/// its first sight, so the table's order is the order of first use.
struct ParamIndex {
    slots: Vec<u32>,
}

const EMPTY: u32 = u32::MAX;

impl ParamIndex {
    fn new() -> ParamIndex {
        ParamIndex {
            slots: vec![EMPTY; 16],
        }
    }

    /// The four f64 of a set, as bits.
    fn bits(p: &BondParams) -> [u64; 4] {
        [
            p.r0.to_bits(),
            p.inv_len.to_bits(),
            p.coef.to_bits(),
            p.s0.to_bits(),
        ]
    }

    /// The first slot of a set: a multiply-rotate mix of its bits (as
    /// FxHash), the high bits taken.
    fn home(&self, key: &[u64; 4]) -> usize {
        let mut h: u64 = 0;
        for w in key {
            h = (h.rotate_left(5) ^ w).wrapping_mul(0x517c_c1b7_2722_0a95);
        }
        let bits = self.slots.len().trailing_zeros();
        (h >> (64 - bits)) as usize
    }

    /// The index of `p` in `table`, appending it first if new; refuses a
    /// table beyond the loop's 32-bit gathers ([`MAX_TABLE`]).
    fn find_or_insert(&mut self, table: &mut Vec<BondParams>, p: BondParams) -> Result<u32> {
        let key = Self::bits(&p);
        let mask = self.slots.len() - 1;
        let mut s = self.home(&key);
        loop {
            match self.slots[s] {
                EMPTY => break,
                t if Self::bits(&table[t as usize]) == key => return Ok(t),
                _ => s = (s + 1) & mask,
            }
        }
        if table.len() >= MAX_TABLE {
            return Err(Error::invalid(
                "bonds",
                table.len(),
                "more distinct bond parameter sets than the force loop indexes (2^29)",
            ));
        }
        let t = table.len() as u32;
        table.push(p);
        self.slots[s] = t;
        if 2 * table.len() > self.slots.len() {
            self.grow(table);
        }
        Ok(t)
    }

    /// Twice the slots, every set of the table (but the broken one, which
    /// no entry names) placed again.
    fn grow(&mut self, table: &[BondParams]) {
        self.slots = vec![EMPTY; 2 * self.slots.len()];
        let mask = self.slots.len() - 1;
        for (t, p) in table.iter().enumerate().skip(1) {
            let mut s = self.home(&Self::bits(p));
            while self.slots[s] != EMPTY {
                s = (s + 1) & mask;
            }
            self.slots[s] = t as u32;
        }
    }
}

/// Largest parameter table the force loop indexes: its 32-bit gathers
/// address `table` as f64 at 4 × index.
const MAX_TABLE: usize = (i32::MAX / 4) as usize;

/// One bond entry of a row, as given to [`BondFamily::new`].
#[derive(Clone, Copy, Debug)]
pub struct BondEntry {
    /// Partner node (below the family's node count).
    pub partner: u32,
    /// Reference length |ξ|, nm.
    pub r0: f64,
    /// Length the stretch is measured against (r0, or the crossover
    /// distance for a shorter crossover bond), nm.
    pub len: f64,
    /// c·ν·V_j, nN/nm³ per unit stretch.
    pub coef: f64,
    /// Critical stretch.
    pub s0: f64,
}
