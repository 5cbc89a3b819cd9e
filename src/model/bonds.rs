//! Bond families and their formation from the reference configuration.

use super::calibrate::{micromodulus_3d, micromodulus_chain, micromodulus_tube};
use super::separation::Separations;
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::neighbors;
use crate::network::{BodyKind, Network};
use crate::scene::{BondsSpec, Crossover, MaterialSpec};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;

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
/// (u32) and the index of its current parameters in `table` (u32) — the
/// 8 bytes the force loop streams — plus the bond's own parameter index.
/// A broken bond's current index is [`BROKEN`], a parameter set that exerts
/// no force and never breaks, so the force loop needs no broken flag.
#[derive(Debug)]
pub struct BondFamily {
    /// Kind of the family.
    pub kind: BondKind,
    /// Row starts, length n + 1.
    offsets: Vec<usize>,
    /// Partner node of each entry, each below n (checked by
    /// [`BondFamily::new`]; the vectorised loop gathers with them).
    partner: Vec<u32>,
    /// Current parameter index of each entry ([`BROKEN`] once broken);
    /// written only by the row's owner, only ever `own[b]` or [`BROKEN`].
    param: Vec<AtomicU32>,
    /// The entry's own parameter index (never changes), inside `table`.
    own: Vec<u32>,
    /// Distinct parameter sets; `table[BROKEN]` is the broken bond's.
    table: Vec<BondParams>,
    /// Per entry, once the bond is broken: the largest distance (nm, f64
    /// bits) its two nodes have had since it broke, starting with the
    /// distance at the break (kept for the entries that have one:
    /// [`Separations`]). None unless a pair term asked for it
    /// ([`BondFamily::track_separation`]); contact and van der Waals use it
    /// so that a pair that was bonded feels no potential that appears at
    /// finite energy when the bond breaks.
    separation: Option<Separations>,
    /// The bonds that broke in the last bond evaluation, sorted.
    breaks: Mutex<Vec<BreakEvent>>,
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

impl Clone for BondFamily {
    fn clone(&self) -> Self {
        BondFamily {
            kind: self.kind,
            offsets: self.offsets.clone(),
            partner: self.partner.clone(),
            param: self
                .param
                .iter()
                .map(|p| AtomicU32::new(p.load(Ordering::Relaxed)))
                .collect(),
            own: self.own.clone(),
            table: self.table.clone(),
            separation: self.separation.clone(),
            breaks: Mutex::new(self.take_breaks_copy()),
        }
    }
}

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
    pub fn offsets(&self) -> &[usize] {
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
    /// Current parameter index of every entry ([`BROKEN`] once broken),
    /// read by the force loop (crate-internal: a store of another index
    /// would break the family's invariant).
    #[inline]
    pub(crate) fn current_params(&self) -> &[AtomicU32] {
        &self.param
    }
    /// The distinct parameter sets; index [`BROKEN`] is the broken bond's.
    #[inline]
    pub fn table(&self) -> &[BondParams] {
        &self.table
    }
    /// The separation history, for checkpoints: one f64 bit pattern per
    /// entry (0 for none) when tracked (any value is safe: it is a
    /// distance, no index).
    #[inline]
    pub fn separations(&self) -> Option<&Separations> {
        self.separation.as_ref()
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
        self.offsets[i]..self.offsets[i + 1]
    }
    /// Whether entry b is broken.
    #[inline]
    pub fn is_broken(&self, b: usize) -> bool {
        self.param[b].load(Ordering::Relaxed) == BROKEN
    }
    /// Marks entry b broken (only the owner of its row may call this).
    #[inline]
    pub fn mark_broken(&self, b: usize) {
        self.param[b].store(BROKEN, Ordering::Relaxed)
    }
    /// Breaks entry b of row i at distance `r` (nm), carrying off `energy`
    /// (aJ, the entry's half): marks it broken, starts its separation
    /// history at `r` and logs the event (only the row's owner calls this).
    #[cold]
    pub fn break_entry(
        &self,
        i: usize,
        b: usize,
        r: f64,
        energy: f64,
        force: [f64; 3],
        vol_i: f64,
    ) {
        let p = self.params(b);
        let critical = 0.25 * p.coef * p.s0 * p.s0 / p.inv_len * vol_i;
        self.mark_broken(b);
        if let Some(s) = &self.separation {
            s.set_bits(b, r.to_bits());
        }
        let ev = BreakEvent {
            i: i as u32,
            j: self.partner[b],
            r,
            energy,
            force,
            critical,
        };
        self.breaks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(ev);
    }
    /// Empties the break log (the start of a bond evaluation).
    pub fn clear_breaks(&self) {
        self.breaks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }
    /// Sorts the break log by (i, j), so that whatever order the threads
    /// logged in, what is read from it is the same (the end of a bond
    /// evaluation).
    pub fn sort_breaks(&self) {
        self.breaks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .sort_by_key(|e| (e.i, e.j));
    }
    /// A copy of the break log of the last evaluation (sorted).
    pub fn take_breaks_copy(&self) -> Vec<BreakEvent> {
        self.breaks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
    /// Allocates the separation history (idempotent); entries already
    /// broken start at 0 until a pair term sees them.
    pub fn track_separation(&mut self) {
        if self.separation.as_ref().map(Separations::entries) != Some(self.param.len()) {
            self.separation = Some(Separations::new(self.param.len()));
        }
    }
    /// The separation history of entry b (nm), if tracked.
    #[inline]
    pub fn separation(&self, b: usize) -> Option<f64> {
        self.separation.as_ref().map(|s| s.get(b))
    }
    /// Raises the separation history of entry b to at least `r` (only the
    /// row's owner calls this), and returns the history it then has (nm;
    /// what [`BondFamily::separation`] would read), if tracked.
    #[inline]
    pub fn raise_separation(&self, b: usize, r: f64) -> Option<f64> {
        self.separation.as_ref().map(|s| s.raise(b, r))
    }
    /// Broken entries.
    pub fn broken_entries(&self) -> usize {
        (0..self.param.len()).filter(|&b| self.is_broken(b)).count()
    }
    /// The broken flags as bytes (checkpoints).
    pub fn broken_bytes(&self) -> Vec<u8> {
        (0..self.param.len())
            .map(|b| self.is_broken(b) as u8)
            .collect()
    }
    /// Restores broken flags from bytes.
    pub fn set_broken_bytes(&self, bytes: &[u8]) {
        for (b, &v) in bytes.iter().enumerate().take(self.param.len()) {
            let p = if v != 0 { BROKEN } else { self.own[b] };
            self.param[b].store(p, Ordering::Relaxed);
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
struct FamilyBuilder {
    kind: BondKind,
    /// The family's node count (every partner is below it).
    n: usize,
    offsets: Vec<usize>,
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
        self.offsets.push(self.partner.len());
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
        let end = self.partner.len();
        self.offsets.resize(i + 1, end);
        Ok(())
    }

    /// The family, its remaining rows empty, its storage cut to its length.
    pub fn finish(mut self) -> BondFamily {
        let end = self.partner.len();
        self.offsets.resize(self.n + 1, end);
        self.partner.shrink_to_fit();
        self.table.shrink_to_fit();
        let param = self.own.iter().map(|&p| AtomicU32::new(p)).collect();
        self.own.shrink_to_fit();
        BondFamily {
            kind: self.kind,
            offsets: self.offsets,
            partner: self.partner,
            param,
            own: self.own,
            table: self.table,
            separation: None,
            breaks: Mutex::new(Vec::new()),
        }
    }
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

/// The result of bond formation.
pub struct Formed {
    /// Non-empty families.
    pub families: Vec<BondFamily>,
    /// Micromodulus of each body's own bonds.
    pub body_micromodulus: Vec<f64>,
    /// Horizon of each body, nm.
    pub body_horizon: Vec<f64>,
}

/// Bytes a bond entry takes while the bonds are formed (an estimate of the
/// peak: the row entry, 40, the neighbour search's partner, 4, the
/// family's partner and two parameter indices, 12, and for a wavy fiber a
/// parameter set of its own with its hash entry, about 44).
pub const BUILD_BYTES_PER_ENTRY: u64 = 100;

/// Most bond entries a model may have whatever the memory: i32::MAX / 4 − 2
/// (the AVX2 loop gathers a family's parameter table at 4 × an i32 index,
/// a wavy fiber has about one parameter set per entry plus the broken
/// bond's, and the model's check wants the table below i32::MAX / 4).
pub const MAX_BOND_ENTRIES: u64 = (i32::MAX / 4 - 2) as u64;

pub use crate::input::total_memory;

/// The bond entries (two per bond) bond formation may allocate here: the
/// smaller of [`MAX_BOND_ENTRIES`] and half the machine's memory at
/// [`BUILD_BYTES_PER_ENTRY`] each; and why that bound.
pub fn max_bond_entries() -> (u64, String) {
    let by_mem = total_memory().map(|m| (m / 2 / BUILD_BYTES_PER_ENTRY, m));
    match by_mem {
        Some((e, m)) if e < MAX_BOND_ENTRIES => (
            e,
            format!(
                "half of this machine's {:.1} GiB of memory at {BUILD_BYTES_PER_ENTRY} bytes per entry",
                m as f64 / (1u64 << 30) as f64
            ),
        ),
        _ => (
            MAX_BOND_ENTRIES,
            "the bond loop's 32-bit parameter indices".into(),
        ),
    }
}

/// Bond entries of a chain of `len` nodes bonded to `m` nodes on each side:
/// 2 Σ_{k=1..m'} (len − k) with m' = min(m, len − 1).
fn chain_entries(len: usize, m: usize) -> u128 {
    let (l, k) = (len as u128, m.min(len.saturating_sub(1)) as u128);
    2 * (k * l - k * (k + 1) / 2)
}

/// The search for crossover and interface bonds: the fiber and CNT
/// positions, the cutoff, the pair filter, and the field (and value) that
/// sets the cutoff.
type CrossSearch<'a> = (
    &'a [Vec3],
    f64,
    &'a (dyn Fn(usize, usize) -> bool + Sync),
    (&'a str, String),
);

/// Refuses, before anything is allocated, a bond formation whose entries
/// would exceed [`max_bond_entries`]: a cheap bound first
/// ([`entry_bound`]), and only when it is above the limit an exact count
/// (the fibers' in closed form, the rest with [`neighbors::count_within`],
/// stopping at the limit). The error names `bonds.horizon_factor` (a
/// body's own bonds) or the crossover or interface distance (the search
/// between bodies), with the estimated entries and memory.
fn check_bond_count(
    net: &Network,
    spec: &BondsSpec,
    m: usize,
    cross: Option<CrossSearch<'_>>,
) -> Result<()> {
    let (limit, why) = max_bond_entries();
    if entry_bound(net, m, cross.as_ref()) <= limit as u128 {
        return Ok(());
    }
    let refusal = Refusal { limit, why: &why };
    let total = count_own_entries(net, spec, m, &refusal)?;
    match cross {
        Some(search) => count_cross_entries(total, search, &refusal),
        None => Ok(()),
    }
}

/// The cheap bound on the entries: n_b(n_b − 1) per body (a fiber's in
/// closed form) and for the crossover search.
fn entry_bound(net: &Network, m: usize, cross: Option<&CrossSearch<'_>>) -> u128 {
    let pairs = |n: usize| (n as u128) * (n as u128).saturating_sub(1);
    let own = |b: &crate::network::Body| match b.kind {
        BodyKind::Fiber => chain_entries(b.len, m),
        _ => pairs(b.len),
    };
    net.bodies.iter().map(own).sum::<u128>() + cross.map_or(0, |c| pairs(c.0.len()))
}

/// The limit of [`check_bond_count`] and why it is that, for its refusals.
struct Refusal<'a> {
    limit: u64,
    why: &'a str,
}

impl Refusal<'_> {
    /// The error naming `field` = `value`: the bonds would need `entries`
    /// entries, `how.0` "at least" (an exact count stopped at the limit) or
    /// "about" (extrapolated), `how.1` what was counted.
    fn error(&self, field: &str, value: String, entries: u128, how: (&str, String)) -> Error {
        let (limit, why) = (self.limit, self.why);
        let gib = entries as f64 * BUILD_BYTES_PER_ENTRY as f64 / (1u64 << 30) as f64;
        Error::invalid(
            field,
            value,
            format!(
                "the bonds would need {} {entries} entries (two per bond{}), about {gib:.1} GiB while they are formed, above the {limit} entries allowed ({why}): lower it",
                how.0, how.1
            ),
        )
    }
}

/// Counts the bodies' own entries exactly (a lattice body's with
/// [`neighbors::count_within`], stopping at what the limit leaves),
/// refusing once they pass the limit; returns their total.
fn count_own_entries(
    net: &Network,
    spec: &BondsSpec,
    m: usize,
    refusal: &Refusal<'_>,
) -> Result<u128> {
    let limit = refusal.limit;
    let horizon = || format!("{:?}", spec.horizon_factor);
    let mut total: u128 = 0;
    for b in &net.bodies {
        total += match b.kind {
            BodyKind::Fiber => chain_entries(b.len, m),
            _ => {
                let g = &net.groups[b.group as usize];
                let left = (limit as u128).saturating_sub(total) as u64;
                let pos = &net.nodes.position[b.range()];
                let delta = spec.horizon_factor * g.spacing_nm;
                match neighbors::count_within(pos, delta, |_, _| true, left) {
                    Ok(c) => c as u128,
                    Err((counted, scanned)) => {
                        let est = total + counted as u128 * b.len as u128 / scanned as u128;
                        return Err(refusal.error(
                            "bonds.horizon_factor",
                            horizon(),
                            est,
                            (
                                "about",
                                format!(
                                    "; counted on {scanned} of the {} nodes of `{}`",
                                    b.len, g.name
                                ),
                            ),
                        ));
                    }
                }
            }
        };
        if total > limit as u128 {
            return Err(refusal.error(
                "bonds.horizon_factor",
                horizon(),
                total,
                ("at least", String::new()),
            ));
        }
    }
    Ok(total)
}

/// Counts the entries of the search between bodies on top of the bodies'
/// own `total`, refusing them (naming the search's field) when they would
/// pass the limit.
fn count_cross_entries(
    total: u128,
    (sub, cut, keep, (field, value)): CrossSearch<'_>,
    refusal: &Refusal<'_>,
) -> Result<()> {
    let left = (refusal.limit as u128).saturating_sub(total) as u64;
    if let Err((counted, scanned)) = neighbors::count_within(sub, cut, keep, left) {
        let est = total + counted as u128 * sub.len() as u128 / scanned as u128;
        return Err(refusal.error(
            field,
            value,
            est,
            (
                "about",
                format!(
                    "; counted on {scanned} of the {} fiber and CNT nodes searched",
                    sub.len()
                ),
            ),
        ));
    }
    Ok(())
}

/// Refuses, before a pair term's neighbour list is allocated, a list whose
/// entries (two per pair of nodes within `reach_nm` of each other at
/// `pos`) would exceed [`max_bond_entries`]: the cheap bound n(n − 1)
/// first, then [`neighbors::count_within`] stopping at the limit. The
/// error names `field` = `value` (the knob that sets the reach: the
/// contact range, the van der Waals cutoff, a skin) with the estimated
/// entries.
pub fn check_pair_count(pos: &[Vec3], reach_nm: f64, field: &str, value: String) -> Result<()> {
    let (limit, why) = max_bond_entries();
    let n = pos.len() as u128;
    if n * n.saturating_sub(1) <= limit as u128 {
        return Ok(());
    }
    match neighbors::count_within(pos, reach_nm, |_, _| true, limit) {
        Ok(_) => Ok(()),
        Err((counted, scanned)) => {
            let est = counted as u128 * n / scanned.max(1) as u128;
            Err(Error::invalid(
                field,
                value,
                format!(
                    "a pair list of the nodes within {} nm of each other would need about {est} entries (two per pair; counted on {scanned} of the {n} nodes), above the {limit} entries allowed ({why}): lower it",
                    crate::error::fmt_num(reach_nm)
                ),
            ))
        }
    }
}

/// Partners of an index-distance chain: m = floor(horizon_factor) nodes on
/// each side (1e-9 tolerance so that m = 3.0 gives 3).
pub fn chain_reach(horizon_factor: f64) -> usize {
    (horizon_factor + 1e-9).floor() as usize
}

/// Forms every bond of the network.
///
/// - Fibers: node a bonds to nodes a ± 1..m of the same fiber (m =
///   floor(horizon_factor)); c from [`micromodulus_chain`] at the family's
///   spacing and cross-section with min(m, nodes − 1) partners (those that
///   exist), so a straight chain has modulus E.
/// - CNTs: all pairs of the tube within δ = m × ring spacing; c from
///   [`micromodulus_tube`] on a node of the middle ring (the partners that
///   exist), so that the tube's Young's modulus under axial stress, its
///   radius free to contract, is E (axial stiffness E·πDt).
/// - Solids: all pairs within δ = m × spacing (≤ δ, as LAMMPS forms
///   partners); c = 12E/(πδ⁴), with the LAMMPS partial-volume factor if
///   asked. Within a solid the pair's E is the mean of both materials'.
/// - Crossovers: fiber nodes of different fibers, or of one fiber more than
///   m nodes apart, closer than the crossover distance d; c and s0 are the
///   smaller of the two bodies' times the crossover factors, and the
///   stretch is (r − r0)/max(r0, d) (a perinet choice; see
///   [`BondParams::inv_len`]).
/// - Interfaces: fiber–CNT and CNT–CNT pairs closer than the interface
///   distance; c and s0 likewise with the interface factors.
///
/// A horizon below the spacing gives no bonds of that kind (a defined
/// result, not an error; a scene's `bonds.horizon_factor` below 1 is
/// rejected by [`crate::scene::Scene::validate`]). Bonds beyond
/// [`max_bond_entries`] are refused before they are allocated, naming the
/// horizon factor or the crossover or interface distance (an error).
pub fn form_bonds(net: &Network, materials: &[MaterialSpec], spec: &BondsSpec) -> Result<Formed> {
    let m = chain_reach(spec.horizon_factor);
    let between = Between::plan(net, spec);
    let keep = |a: usize, b: usize| between.keep(net, m, a, b);
    check_bond_count(
        net,
        spec,
        m,
        (between.cut > 0.0).then(|| {
            (
                &between.sub[..],
                between.cut,
                &keep as _,
                between.field(spec),
            )
        }),
    )?;
    let mats = NodeMaterials { net, materials };
    let own = own_bonds(net, &mats, spec, m)?;
    let between_families = between.form(net, &mats, spec, &own.micromodulus, keep)?;
    // The non-empty families: the bodies' own bonds by body kind (fiber,
    // CNT, solid), then the crossovers and the interfaces.
    let families = own
        .families
        .into_iter()
        .chain(between_families)
        .filter(|f| f.entries() > 0)
        .collect();
    Ok(Formed {
        families,
        body_micromodulus: own.micromodulus,
        body_horizon: own.horizon,
    })
}

/// The body kind of node i.
fn kind_of(net: &Network, i: usize) -> BodyKind {
    net.bodies[net.nodes.body[i] as usize].kind
}

/// The material constants of the nodes, by node.
struct NodeMaterials<'a> {
    net: &'a Network,
    materials: &'a [MaterialSpec],
}

impl NodeMaterials<'_> {
    fn of(&self, i: usize) -> &MaterialSpec {
        &self.materials[self.net.nodes.material[i] as usize]
    }
    /// Young's modulus of node i's material, GPa.
    fn youngs(&self, i: usize) -> f64 {
        self.of(i).youngs_modulus_gpa
    }
    /// Critical stretch of a bond i–j: the smaller of both materials'.
    fn pair_s0(&self, i: usize, j: usize) -> f64 {
        self.of(i).critical_stretch.min(self.of(j).critical_stretch)
    }
}

/// Every body's own bonds as one family per body kind (fiber, CNT,
/// solid; empty where no body is of the kind), with each body's
/// micromodulus (0 if it has no bonds) and horizon.
struct OwnBonds {
    families: Vec<BondFamily>,
    micromodulus: Vec<f64>,
    horizon: Vec<f64>,
}

/// The slot of a body kind among the own families.
fn kind_slot(k: BodyKind) -> usize {
    match k {
        BodyKind::Fiber => 0,
        BodyKind::Cnt => 1,
        BodyKind::Solid => 2,
    }
}

/// The bonds within each body: along a fiber ([`fiber_bonds`]), within the
/// horizon of a CNT or a solid ([`horizon_bonds`]), formed body by body in
/// node order (a body's nodes are contiguous) straight into its kind's
/// family.
fn own_bonds(
    net: &Network,
    mats: &NodeMaterials<'_>,
    spec: &BondsSpec,
    m: usize,
) -> Result<OwnBonds> {
    let n = net.nodes.len();
    let mut fams = [BondKind::Fiber, BondKind::Cnt, BondKind::Solid]
        .map(|k| FamilyBuilder::new(k, n))
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let fiber_entries: u128 = net
        .bodies
        .iter()
        .filter(|b| b.kind == BodyKind::Fiber)
        .map(|b| chain_entries(b.len, m))
        .sum();
    fams[0].reserve(fiber_entries as usize);
    let mut micromodulus = vec![0.0; net.bodies.len()];
    let mut horizon = vec![0.0; net.bodies.len()];
    let mut order: Vec<usize> = (0..net.bodies.len()).collect();
    order.sort_by_key(|&bi| net.bodies[bi].start);
    for bi in order {
        let b = &net.bodies[bi];
        let g = &net.groups[b.group as usize];
        let delta = spec.horizon_factor * g.spacing_nm;
        horizon[bi] = delta;
        let fam = &mut fams[kind_slot(b.kind)];
        micromodulus[bi] = match b.kind {
            BodyKind::Fiber => fiber_bonds(net, mats, b, g, m, fam)?,
            BodyKind::Cnt | BodyKind::Solid => horizon_bonds(net, mats, spec, b, g, delta, fam)?,
        };
    }
    Ok(OwnBonds {
        families: fams.into_iter().map(FamilyBuilder::finish).collect(),
        micromodulus,
        horizon,
    })
}

/// A fiber's bonds: node a to nodes a ± 1..m, into `fam`; returns their
/// micromodulus (0 without bonds).
fn fiber_bonds(
    net: &Network,
    mats: &NodeMaterials<'_>,
    b: &crate::network::Body,
    g: &crate::network::Group,
    m: usize,
    fam: &mut FamilyBuilder,
) -> Result<f64> {
    if m == 0 || b.len < 2 {
        return Ok(0.0);
    }
    // The partners that exist: a horizon factor of 1e9 (m = 1e9) or 1e300
    // (m = usize::MAX) on a fiber of 30 nodes gives each node at most 29.
    let m = m.min(b.len - 1);
    let mut row = Vec::with_capacity(2 * m);
    let (pos, vol) = (&net.nodes.position, &net.nodes.volume);
    let area = std::f64::consts::PI * g.diameter_nm * g.diameter_nm / 4.0;
    let e = mats.youngs(b.start);
    // Calibrated on the partners that exist: a horizon beyond
    // the fiber's length adds none.
    let c = micromodulus_chain(e, area, g.spacing_nm, m);
    for a in 0..b.len {
        let i = b.start + a;
        let lo = a.saturating_sub(m);
        let hi = (a + m).min(b.len - 1);
        for bb in lo..=hi {
            if bb == a {
                continue;
            }
            let j = b.start + bb;
            let r0 = (pos[j] - pos[i]).norm();
            row.push(BondEntry {
                partner: j as u32,
                r0,
                len: r0,
                coef: c * vol[j],
                s0: mats.pair_s0(i, j),
            });
        }
        fam.push_row(i, &mut row)?;
    }
    Ok(c)
}

/// A CNT's or a solid's bonds: every pair within the horizon `delta`, into
/// `fam`; returns the body's micromodulus (0 without bonds).
fn horizon_bonds(
    net: &Network,
    mats: &NodeMaterials<'_>,
    spec: &BondsSpec,
    b: &crate::network::Body,
    g: &crate::network::Group,
    delta: f64,
    fam: &mut FamilyBuilder,
) -> Result<f64> {
    let stiff = |c: f64| -> Result<f64> {
        if c > 0.0 && c.is_finite() {
            return Ok(c);
        }
        Err(Error::invalid(
            "bonds.horizon_factor",
            crate::error::fmt_num(spec.horizon_factor),
            format!(
                "the horizon of `{}`, δ = horizon_factor × spacing = {} nm, gives its bonds a micromodulus of {} GPa/nm² (12E/(πδ⁴) for a solid), not a positive finite stiffness: change the horizon factor or the body's spacing",
                g.name,
                crate::error::fmt_num(delta),
                crate::error::fmt_num(c)
            ),
        ))
    };
    if b.kind == BodyKind::Solid {
        stiff(micromodulus_3d(mats.youngs(b.start), delta))?;
    }
    let (pos, vol) = (&net.nodes.position, &net.nodes.volume);
    let sub: Vec<Vec3> = pos[b.range()].to_vec();
    let csr = neighbors::within(&sub, delta, |_, _| true);
    if csr.partner.is_empty() {
        return Ok(0.0);
    }
    fam.reserve(csr.partner.len());
    let c_body = if b.kind == BodyKind::Cnt {
        let ring = g.nodes_per_ring.unwrap_or(1).max(1);
        let mid = (b.len / ring / 2) * ring; // first node of the middle ring
        let partners: Vec<(Vec3, f64)> = csr
            .row(mid)
            .iter()
            .map(|&j| (sub[j as usize] - sub[mid], vol[b.start + j as usize]))
            .collect();
        micromodulus_tube(
            mats.youngs(b.start),
            &partners,
            &g.direction.unwrap_or(Vec3::z()),
        )
    } else {
        micromodulus_3d(mats.youngs(b.start), delta)
    };
    let c_body = stiff(c_body)?;
    let lc = g.spacing_nm;
    let mut row = Vec::new();
    for a in 0..b.len {
        let i = b.start + a;
        for &jj in csr.row(a) {
            let j = b.start + jj as usize;
            let r0 = (pos[j] - pos[i]).norm();
            let c = if b.kind == BodyKind::Solid {
                micromodulus_3d(0.5 * (mats.youngs(i) + mats.youngs(j)), delta)
            } else {
                c_body
            };
            let nu = if spec.partial_volume && b.kind == BodyKind::Solid {
                partial_volume(r0, delta, lc)
            } else {
                1.0
            };
            row.push(BondEntry {
                partner: j as u32,
                r0,
                len: r0,
                coef: c * vol[j] * nu,
                s0: mats.pair_s0(i, j),
            });
        }
        fam.push_row(i, &mut row)?;
    }
    Ok(c_body)
}

/// The partial-volume factor ν of a solid's bond of length r0, horizon
/// `delta` and lattice spacing `lc`. LAMMPS pair_peri_pmb: ν = (δ + lc/2 −
/// r0)/lc within lc/2 of δ, 1 inside.
fn partial_volume(r0: f64, delta: f64, lc: f64) -> f64 {
    if (r0 - delta).abs() <= 0.5 * lc {
        (-1.0 / (2.0 * (0.5 * lc))) * r0 + (1.0 + (delta - 0.5 * lc) / (2.0 * (0.5 * lc)))
    } else {
        1.0
    }
}

/// The one neighbour search for crossover and interface bonds, over the
/// fiber and CNT nodes (solids bond only within themselves).
struct Between {
    /// Whether crossovers are bonded.
    cross_on: bool,
    /// Crossover cutoff, nm (0 when crossovers are not bonded).
    cross_cut: f64,
    /// Interface cutoff, nm (0 without CNTs).
    iface_cut: f64,
    /// The search's cutoff, the larger of the two (no search at 0).
    cut: f64,
    /// Largest fiber diameter, nm (the default crossover distance).
    max_diam: f64,
    /// Node index of each searched node.
    idx: Vec<usize>,
    /// Position of each searched node, nm.
    sub: Vec<Vec3>,
}

impl Between {
    /// The cutoffs and the searched nodes of a network's bonds.
    fn plan(net: &Network, spec: &BondsSpec) -> Between {
        let cross_on = spec.crossover == Crossover::Bonded;
        let max_diam = net
            .groups
            .iter()
            .filter(|g| g.kind == BodyKind::Fiber)
            .map(|g| g.diameter_nm)
            .fold(0.0, f64::max);
        let cross_cut = if cross_on {
            spec.crossover_distance_nm.unwrap_or(max_diam)
        } else {
            0.0
        };
        let has_cnt = net.bodies.iter().any(|b| b.kind == BodyKind::Cnt);
        let iface_cut = if has_cnt {
            spec.interface_distance_nm
        } else {
            0.0
        };
        let cut = cross_cut.max(iface_cut);
        let idx: Vec<usize> = if cut > 0.0 {
            (0..net.nodes.len())
                .filter(|&i| kind_of(net, i) != BodyKind::Solid)
                .collect()
        } else {
            Vec::new()
        };
        let sub = idx.iter().map(|&i| net.nodes.position[i]).collect();
        Between {
            cross_on,
            cross_cut,
            iface_cut,
            cut,
            max_diam,
            idx,
            sub,
        }
    }

    /// Whether searched nodes a and b may bond: of two bodies (two fibers
    /// only if crossovers are bonded), or of one fiber more than m nodes
    /// apart.
    fn keep(&self, net: &Network, m: usize, a: usize, b: usize) -> bool {
        let (i, j) = (self.idx[a], self.idx[b]);
        let (bi, bj) = (net.nodes.body[i], net.nodes.body[j]);
        let (ki, kj) = (kind_of(net, i), kind_of(net, j));
        if bi == bj {
            // Only a fiber far along its own length can cross itself.
            ki == BodyKind::Fiber && i.abs_diff(j) > m
        } else {
            !(ki == BodyKind::Fiber && kj == BodyKind::Fiber) || self.cross_on
        }
    }

    /// The field (and its value) that sets the search's cutoff.
    fn field(&self, spec: &BondsSpec) -> (&'static str, String) {
        if self.cross_cut >= self.iface_cut {
            (
                "bonds.crossover_distance_nm",
                match spec.crossover_distance_nm {
                    Some(d) => format!("{d:?}"),
                    None => format!(
                        "(default: the largest fiber diameter, {:?} nm)",
                        self.max_diam
                    ),
                },
            )
        } else {
            (
                "bonds.interface_distance_nm",
                format!("{:?}", spec.interface_distance_nm),
            )
        }
    }

    /// The crossover and the interface families (empty without a
    /// search), formed node by node from the search's pairs; `body_c` is
    /// each body's own micromodulus.
    fn form(
        &self,
        net: &Network,
        mats: &NodeMaterials<'_>,
        spec: &BondsSpec,
        body_c: &[f64],
        keep: impl Fn(usize, usize) -> bool + Sync,
    ) -> Result<[BondFamily; 2]> {
        let n = net.nodes.len();
        let mut fams = [
            FamilyBuilder::new(BondKind::Crossover, n)?,
            FamilyBuilder::new(BondKind::Interface, n)?,
        ];
        if self.cut > 0.0 {
            let csr = neighbors::within(&self.sub, self.cut, keep);
            if self.iface_cut == 0.0 {
                // Fibers only: nearly every pair found is a crossover.
                fams[0].reserve(csr.partner.len());
            }
            let mut rows = [Vec::new(), Vec::new()];
            for (a, &i) in self.idx.iter().enumerate() {
                for &bj in csr.row(a) {
                    let j = self.idx[bj as usize];
                    if let Some((slot, e)) = self.entry(net, mats, spec, body_c, i, j) {
                        rows[slot].push(e);
                    }
                }
                for (f, row) in fams.iter_mut().zip(&mut rows) {
                    f.push_row(i, row)?;
                }
            }
        }
        Ok(fams.map(FamilyBuilder::finish))
    }

    /// The bond i–j of a found pair: a crossover (slot 0) between two
    /// fiber nodes closer than the crossover distance d, an interface
    /// (slot 1) otherwise when closer than the interface distance; c and s0
    /// the smaller of both bodies' times the kind's factors.
    fn entry(
        &self,
        net: &Network,
        mats: &NodeMaterials<'_>,
        spec: &BondsSpec,
        body_c: &[f64],
        i: usize,
        j: usize,
    ) -> Option<(usize, BondEntry)> {
        let pos = &net.nodes.position;
        let vol = &net.nodes.volume;
        let r0 = (pos[j] - pos[i]).norm();
        let (bi, bj) = (net.nodes.body[i] as usize, net.nodes.body[j] as usize);
        let both_fiber = kind_of(net, i) == BodyKind::Fiber && kind_of(net, j) == BodyKind::Fiber;
        let cmin = body_c[bi].min(body_c[bj]);
        let s0 = mats.pair_s0(i, j);
        if both_fiber {
            let d = spec.crossover_distance_nm.unwrap_or_else(|| {
                0.5 * (net.groups[net.bodies[bi].group as usize].diameter_nm
                    + net.groups[net.bodies[bj].group as usize].diameter_nm)
            });
            (r0 < d).then(|| {
                let e = BondEntry {
                    partner: j as u32,
                    r0,
                    len: r0.max(d),
                    coef: spec.crossover_stiffness_factor * cmin * vol[j],
                    s0: spec.crossover_stretch_factor * s0,
                };
                (0, e)
            })
        } else {
            (r0 < self.iface_cut).then(|| {
                let e = BondEntry {
                    partner: j as u32,
                    r0,
                    len: r0,
                    coef: spec.interface_stiffness_factor * cmin * vol[j],
                    s0: spec.interface_stretch_factor * s0,
                };
                (1, e)
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form the bond-count guard uses is the count of the
    /// chain's partner loop.
    #[test]
    fn chain_entries_is_the_partner_loop_count() {
        for len in 0..40usize {
            for m in 0..45usize {
                let mut n = 0u128;
                for a in 0..len {
                    let (lo, hi) = (a.saturating_sub(m), (a + m).min(len - 1));
                    n += (hi - lo) as u128;
                }
                assert_eq!(chain_entries(len, m), n, "len {len}, m {m}");
            }
        }
    }
}
