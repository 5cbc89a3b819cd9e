//! What a run changes in the bonds ([`BondStates`], owned by the run):
//! which entries are broken (a flag byte per entry), each family's break
//! log of the last bond evaluation and the separation history of its
//! broken entries. An entry's current parameter index is its own (the
//! family's, [`BondFamily::own_params`]) while its flag is clear and
//! [`BROKEN`] once it is set, so a bond entry holds one parameter index,
//! not two. The flags, logs and histories are cut into chunks of
//! consecutive rows so that a parallel pass hands each chunk `&mut` its
//! own rows' state ([`ChunkMut`]): its [`ChunkState`] and, per family, its
//! own entries' broken flags ([`ChunkParams`]). A chunk reads and sets
//! only its own flags, so the flags of a run are the same on any number of
//! threads, and nothing in the model is shared mutably.
//!
//! Every current index of a family is inside its parameter table: its
//! own indices are ([`BondFamily`] is built only by its builder, which
//! indexes its own table), and so is [`BROKEN`] (0). The vectorised bond
//! loop, which loads parameters by index unchecked, asserts once per
//! evaluation that the states have the family's entry count.
//!
//! A separation history is kept only for the entries that have one: an
//! entry's history starts when its bond breaks, so an unbroken network
//! holds none, and a fractured one holds its broken entries' (about 24
//! bytes each), not 8 bytes for every entry. An entry without a history
//! reads as 0.0, as in a dense array of every entry's history.

use super::family::{BondFamily, BreakEvent, BROKEN};
use crate::base::error::{Error, Result};
use std::collections::HashMap;

/// One family's state within one chunk of rows.
#[derive(Clone, Debug, Default)]
pub struct ChunkFamily {
    /// The breaks the chunk's rows logged in the last bond evaluation, in
    /// row order and, within a row, entry order.
    breaks: Vec<BreakEvent>,
    /// The separation histories of the chunk's entries (entry number to
    /// f64 bits, nm), None when the family keeps none.
    separation: Option<HashMap<u32, u64>>,
}

impl ChunkFamily {
    /// Logs a break.
    #[inline]
    pub fn log_break(&mut self, ev: BreakEvent) {
        self.breaks.push(ev);
    }
    /// Whether the separation history is kept.
    #[inline]
    pub fn tracks_separation(&self) -> bool {
        self.separation.is_some()
    }
    /// The history of entry b (a row of this chunk) as f64 bits (0: none);
    /// None when not kept.
    #[inline]
    pub fn separation_bits(&self, b: usize) -> Option<u64> {
        let s = self.separation.as_ref()?;
        Some(s.get(&(b as u32)).copied().unwrap_or(0))
    }
    /// The history of entry b (nm; 0.0: none), if kept.
    #[inline]
    pub fn separation(&self, b: usize) -> Option<f64> {
        self.separation_bits(b).map(f64::from_bits)
    }
    /// Sets the history of entry b to the f64 bits `v` (0 removes it), if
    /// kept.
    pub fn set_separation_bits(&mut self, b: usize, v: u64) {
        if let Some(s) = &mut self.separation {
            if v == 0 {
                s.remove(&(b as u32));
            } else {
                s.insert(b as u32, v);
            }
        }
    }
    /// Raises the history of entry b to `r` (nm) if `r` is larger (not
    /// for a NaN) and returns the history it then has (nm; what
    /// [`ChunkFamily::separation`] would read), if kept.
    #[inline]
    pub fn raise_separation(&mut self, b: usize, r: f64) -> Option<f64> {
        let s = self.separation.as_mut()?;
        let h = f64::from_bits(s.get(&(b as u32)).copied().unwrap_or(0));
        if r > h {
            s.insert(b as u32, r.to_bits());
            Some(r)
        } else {
            Some(h)
        }
    }
}

/// The state of one chunk of rows: per family, its [`ChunkFamily`].
#[derive(Clone, Debug, Default)]
pub struct ChunkState {
    fams: Vec<ChunkFamily>,
}

impl ChunkState {
    /// Family f's state in this chunk.
    #[inline]
    pub fn family(&mut self, f: usize) -> &mut ChunkFamily {
        &mut self.fams[f]
    }
    /// Family f's state in this chunk, to read.
    #[inline]
    pub fn family_ref(&self, f: usize) -> &ChunkFamily {
        &self.fams[f]
    }
    /// Every family's state in this chunk, in the model's family order.
    #[inline]
    pub fn families(&mut self) -> &mut [ChunkFamily] {
        &mut self.fams
    }
    /// Empties the chunk's break logs (the start of a bond evaluation).
    pub fn clear_breaks(&mut self) {
        self.fams.iter_mut().for_each(|f| f.breaks.clear());
    }
}

/// The bonds' broken flags, break logs and separation histories of a run,
/// in chunks of `rows` consecutive rows (the force loops' parallel items).
#[derive(Clone, Debug)]
pub struct BondStates {
    /// Rows per chunk.
    rows: usize,
    /// Per family, the first entry of each chunk and the family's entry
    /// count after them (length chunks + 1).
    starts: Vec<Vec<usize>>,
    chunks: Vec<ChunkState>,
    /// Per family, the broken flag of every entry, a byte each (1:
    /// broken): a chunk's entries are its own bytes, so each chunk writes
    /// its flags through `&mut` ([`BondStates::chunks_mut`]).
    broken: Vec<Vec<u8>>,
}

impl BondStates {
    /// No bond broken, no break logged and no history, for the families
    /// `fams` of a model of `nodes` nodes in chunks of `rows` rows (at
    /// least 1); the families named by `track` keep separation histories.
    pub fn new(
        fams: &[BondFamily],
        nodes: usize,
        rows: usize,
        track: impl Fn(usize) -> bool,
    ) -> BondStates {
        let rows = rows.max(1);
        let count = nodes.div_ceil(rows);
        let starts = fams
            .iter()
            .map(|f| {
                let o = f.offsets();
                (0..=count)
                    .map(|c| o[(c * rows).min(o.len() - 1)] as usize)
                    .collect()
            })
            .collect();
        let chunk = ChunkState {
            fams: (0..fams.len())
                .map(|f| ChunkFamily {
                    breaks: Vec::new(),
                    separation: track(f).then(HashMap::new),
                })
                .collect(),
        };
        BondStates {
            rows,
            starts,
            chunks: vec![chunk; count],
            broken: fams.iter().map(|f| vec![0; f.entries()]).collect(),
        }
    }
    /// Rows per chunk.
    pub fn rows_per_chunk(&self) -> usize {
        self.rows
    }
    /// The number of chunks.
    pub fn chunks_len(&self) -> usize {
        self.chunks.len()
    }
    /// The chunks, in row order, each `&mut` its own rows' state: its
    /// [`ChunkState`] and, per family, its entries' broken flags.
    pub fn chunks_mut(&mut self) -> Vec<ChunkMut<'_>> {
        let starts = &self.starts;
        // Per family, its flags cut at the chunks' first entries: each
        // chunk's own bytes.
        let mut cut: Vec<std::vec::IntoIter<ChunkParams<'_>>> = starts
            .iter()
            .zip(self.broken.iter_mut())
            .map(|(s, flags)| {
                let mut rest = flags.as_mut_slice();
                let mut parts = Vec::with_capacity(s.len().saturating_sub(1));
                for w in s.windows(2) {
                    let (head, tail) = std::mem::take(&mut rest).split_at_mut(w[1] - w[0]);
                    parts.push(ChunkParams {
                        first: w[0],
                        flags: head,
                    });
                    rest = tail;
                }
                parts.into_iter()
            })
            .collect();
        self.chunks
            .iter_mut()
            .map(|state| ChunkMut {
                state,
                params: cut.iter_mut().filter_map(Iterator::next).collect(),
            })
            .collect()
    }
    /// The chunk that holds row i.
    #[inline]
    pub fn chunk_of(&self, i: usize) -> &ChunkState {
        &self.chunks[i / self.rows]
    }
    /// The chunk that holds row i, to change.
    #[inline]
    pub fn chunk_of_mut(&mut self, i: usize) -> &mut ChunkState {
        &mut self.chunks[i / self.rows]
    }
    /// The separation history of family f's entry b of row i (nm; 0.0:
    /// none), if kept.
    #[inline]
    pub fn separation(&self, f: usize, i: usize, b: usize) -> Option<f64> {
        self.chunk_of(i).fams[f].separation(b)
    }
    /// Family f's break log of the last bond evaluation: the chunks' logs
    /// in chunk order, so in (i, j) order.
    pub fn breaks(&self, f: usize) -> impl Iterator<Item = &BreakEvent> + '_ {
        self.chunks
            .iter()
            .flat_map(move |c| c.fams[f].breaks.iter())
    }
    /// Every family's break log, family after family.
    pub fn all_breaks(&self) -> impl Iterator<Item = &BreakEvent> + '_ {
        (0..self.starts.len()).flat_map(move |f| self.breaks(f))
    }
    /// Whether family f keeps separation histories.
    pub fn tracks_separation(&self, f: usize) -> bool {
        self.chunks
            .first()
            .is_some_and(|c| c.fams[f].tracks_separation())
    }
    /// Family f's histories of every entry in entry order, as f64 bits (0
    /// for none), chunk by chunk.
    pub fn separation_bits_of(&self, f: usize) -> impl Iterator<Item = u64> + '_ {
        let s = &self.starts[f];
        self.chunks.iter().enumerate().flat_map(move |(c, ch)| {
            (s[c]..s[c + 1]).map(move |b| ch.fams[f].separation_bits(b).unwrap_or(0))
        })
    }
    /// Sets family f's histories of every entry in entry order from the
    /// f64 bits `next` gives (0: none), if kept.
    pub fn set_separation_bits_of(
        &mut self,
        f: usize,
        mut next: impl FnMut() -> crate::base::error::Result<u64>,
    ) -> crate::base::error::Result<()> {
        let s = &self.starts[f];
        for (c, ch) in self.chunks.iter_mut().enumerate() {
            for b in s[c]..s[c + 1] {
                ch.fams[f].set_separation_bits(b, next()?);
            }
        }
        Ok(())
    }
    /// The number of families.
    pub fn families(&self) -> usize {
        self.starts.len()
    }
    /// Family f's entry count.
    pub fn entries(&self, f: usize) -> usize {
        self.starts[f].last().copied().unwrap_or(0)
    }
    /// Family f's current parameter index of entry b of `fam` (family f
    /// of the model the states were made for): its own, or [`BROKEN`]
    /// once broken.
    #[inline]
    pub fn current(&self, f: usize, fam: &BondFamily, b: usize) -> u32 {
        if self.is_broken(f, b) {
            BROKEN
        } else {
            fam.own_params()[b]
        }
    }
    /// The number of family f's broken flags (its entries).
    pub fn flags(&self, f: usize) -> usize {
        self.broken[f].len()
    }
    /// Whether family f's entry b is broken.
    #[inline]
    pub fn is_broken(&self, f: usize, b: usize) -> bool {
        self.broken[f][b] != 0
    }
    /// Marks family f's entry b broken (a bond is two entries, one in
    /// each of its rows; the bond loop breaks both in one evaluation).
    pub fn mark_broken(&mut self, f: usize, b: usize) {
        self.broken[f][b] = 1;
    }
    /// Family f's broken entries.
    pub fn broken_entries(&self, f: usize) -> usize {
        self.broken[f].iter().map(|&v| usize::from(v)).sum()
    }
    /// Broken bonds over every family (each counted once, not per entry).
    pub fn broken_count(&self) -> usize {
        (0..self.families())
            .map(|f| self.broken_entries(f))
            .sum::<usize>()
            / 2
    }
    /// Family f's broken flags, a byte per entry in entry order (1:
    /// broken), as checkpoints hold them.
    pub fn broken_bytes(&self, f: usize) -> Vec<u8> {
        (0..self.entries(f))
            .map(|b| u8::from(self.is_broken(f, b)))
            .collect()
    }
    /// Sets family f's broken flags from `bytes` (a byte per entry, non-zero:
    /// broken), `fam` the family f of the model the states were made for.
    /// Refuses a family or a byte count that does not fit.
    pub fn set_broken_bytes(&mut self, f: usize, fam: &BondFamily, bytes: &[u8]) -> Result<()> {
        let n = self.entries(f);
        if fam.entries() != n || bytes.len() != n {
            return Err(Error::Internal(format!(
                "broken flags of bond family {f}: {} bytes for a family of {} entries, states of {n}",
                bytes.len(),
                fam.entries()
            )));
        }
        self.broken[f] = bytes.iter().map(|&v| u8::from(v != 0)).collect();
        Ok(())
    }
}

/// One chunk of rows, `&mut` its own state: its [`ChunkState`] (through
/// `Deref`) and, per family, its view of its entries' broken flags.
#[derive(Debug)]
pub struct ChunkMut<'a> {
    state: &'a mut ChunkState,
    params: Vec<ChunkParams<'a>>,
}

impl<'a> ChunkMut<'a> {
    /// Whether family f's entry b (of a row of this chunk) is broken.
    #[inline]
    pub fn is_broken(&self, f: usize, b: usize) -> bool {
        self.params[f].is_broken(b)
    }
    /// Per family, the chunk's [`ChunkFamily`] and its view of the
    /// broken flags.
    #[inline]
    pub fn split(&mut self) -> (&mut [ChunkFamily], &mut [ChunkParams<'a>]) {
        (&mut self.state.fams, &mut self.params)
    }
}

impl std::ops::Deref for ChunkMut<'_> {
    type Target = ChunkState;
    fn deref(&self) -> &ChunkState {
        self.state
    }
}

impl std::ops::DerefMut for ChunkMut<'_> {
    fn deref_mut(&mut self) -> &mut ChunkState {
        self.state
    }
}

/// One family's broken flags as one chunk sees them: those of its
/// entries `first..first + flags.len()`, its own.
#[derive(Debug)]
pub struct ChunkParams<'a> {
    first: usize,
    flags: &'a mut [u8],
}

impl ChunkParams<'_> {
    /// Whether entry b (of a row of this chunk) is broken; panics for an
    /// entry of another chunk.
    #[inline]
    pub fn is_broken(&self, b: usize) -> bool {
        let k = b.checked_sub(self.first);
        match k.and_then(|k| self.flags.get(k)) {
            Some(&v) => v != 0,
            None => panic!("entry {b} of another chunk"),
        }
    }
    /// The entries `start..end` of `fam` (a row of this chunk, `fam` the
    /// family of these flags); panics for entries outside the chunk.
    #[inline(always)]
    pub fn row<'r>(&'r mut self, fam: &'r BondFamily, start: usize, end: usize) -> RowParams<'r> {
        let last = self.first + self.flags.len();
        assert!(
            self.first <= start && start <= end && end <= last,
            "entries {start}..{end} outside the chunk's {}..{last}",
            self.first,
        );
        RowParams {
            own: &fam.own_params()[start..end],
            flags: &mut self.flags[start - self.first..end - self.first],
        }
    }
}

/// One row's current parameter indices, as the bond loop reads and
/// breaks them: its entry k is the row's k-th, entry `start + k` of the
/// family.
#[derive(Debug)]
pub struct RowParams<'a> {
    own: &'a [u32],
    flags: &'a mut [u8],
}

impl RowParams<'_> {
    /// The current parameter index of the row's entry k: its own, or
    /// [`BROKEN`] (0) when its flag is set (a mask, no branch).
    #[inline(always)]
    pub fn current(&self, k: usize) -> u32 {
        let broken = u32::from(self.flags[k]);
        self.own[k] & broken.wrapping_sub(1)
    }
    /// Marks the row's entry k broken.
    #[inline(always)]
    pub fn mark_broken(&mut self, k: usize) {
        self.flags[k] = 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BondEntry, BondKind};

    /// A chain of `n` nodes, each joined to its neighbours.
    fn chain(n: usize) -> BondFamily {
        let e = |j: usize| BondEntry {
            partner: j as u32,
            r0: 1.0,
            len: 1.0,
            coef: 1.0,
            s0: 0.1,
        };
        let rows = (0..n)
            .map(|i| {
                let mut r = Vec::new();
                if i > 0 {
                    r.push(e(i - 1));
                }
                if i + 1 < n {
                    r.push(e(i + 1));
                }
                r
            })
            .collect();
        BondFamily::new(BondKind::Fiber, rows).unwrap()
    }

    /// The chunks' histories read and change as the dense array of f64
    /// bits of every entry, over sets and raises (NaN, ±0 and equal values
    /// included) across chunk edges, and read back in entry order.
    #[test]
    fn reads_and_raises_as_the_dense_array() {
        let fam = chain(23);
        let mut st = BondStates::new(std::slice::from_ref(&fam), 23, 4, |_| true);
        let n = fam.entries();
        let mut dense = vec![0u64; n];
        let values = [0.0, -0.0, f64::NAN, 1.5, 2.0, 0.25, 1e-300];
        let mut x = 0.377_f64;
        for k in 0..5_000usize {
            x = (x * 3.987_654_321 + 0.311).fract();
            let i = ((x * 23.0) as usize).min(22);
            let b = fam.row_range(i).start;
            let r = if k % 3 == 0 {
                values[k % values.len()]
            } else {
                x * 4.0
            };
            let ch = st.chunk_of_mut(i).family(0);
            if k % 5 == 0 {
                ch.set_separation_bits(b, r.to_bits());
                dense[b] = r.to_bits();
            } else {
                let after = ch.raise_separation(b, r).unwrap();
                if r > f64::from_bits(dense[b]) {
                    dense[b] = r.to_bits();
                }
                assert_eq!(after.to_bits(), dense[b], "step {k}: raise's answer");
            }
            let h = st.separation(0, i, b).unwrap();
            assert_eq!(h.to_bits(), dense[b], "step {k}, entry {b}");
        }
        assert_eq!(st.separation_bits_of(0).collect::<Vec<_>>(), dense);
        let mut back = BondStates::new(std::slice::from_ref(&fam), 23, 4, |_| true);
        let mut it = dense.iter().copied();
        back.set_separation_bits_of(0, || Ok(it.next().unwrap()))
            .unwrap();
        assert_eq!(back.separation_bits_of(0).collect::<Vec<_>>(), dense);
    }

    /// Each chunk's slice of the current indices holds exactly its rows'
    /// entries: a break through a chunk's row reads back at the entry's
    /// place in the family (and only there), from the chunk and from the
    /// states, and the broken flags round-trip through their bytes.
    #[test]
    fn chunks_break_their_own_entries() {
        let fam = chain(23);
        let mut st = BondStates::new(std::slice::from_ref(&fam), 23, 4, |_| false);
        let own_all = (0..fam.entries()).all(|b| st.current(0, &fam, b) == fam.own_params()[b]);
        assert!(own_all, "unbroken: own indices");
        let picks = [0usize, 3, 4, 11, 22];
        {
            let mut chunks = st.chunks_mut();
            assert_eq!(chunks.len(), 6);
            for &i in &picks {
                let r = fam.row_range(i);
                let c = &mut chunks[i / 4];
                assert!(!c.is_broken(0, r.end - 1));
                let (_, params) = c.split();
                let mut row = params[0].row(&fam, r.start, r.end);
                assert_eq!(row.current(r.len() - 1), fam.own_params()[r.end - 1]);
                row.mark_broken(r.len() - 1);
                assert!(c.is_broken(0, r.end - 1));
            }
        }
        let want: Vec<usize> = picks.iter().map(|&i| fam.row_range(i).end - 1).collect();
        let got: Vec<usize> = (0..fam.entries()).filter(|&b| st.is_broken(0, b)).collect();
        assert_eq!(got, want);
        let cur: Vec<u32> = (0..fam.entries()).map(|b| st.current(0, &fam, b)).collect();
        let want_cur: Vec<u32> = (0..fam.entries())
            .map(|b| {
                if want.contains(&b) {
                    BROKEN
                } else {
                    fam.own_params()[b]
                }
            })
            .collect();
        assert_eq!(
            cur, want_cur,
            "broken entries read BROKEN, the others their own"
        );
        assert_eq!(st.broken_entries(0), picks.len());
        let bytes = st.broken_bytes(0);
        let mut back = BondStates::new(std::slice::from_ref(&fam), 23, 4, |_| false);
        back.set_broken_bytes(0, &fam, &bytes).unwrap();
        assert_eq!(back.broken_bytes(0), bytes);
        let back_cur: Vec<u32> = (0..fam.entries())
            .map(|b| back.current(0, &fam, b))
            .collect();
        assert_eq!(back_cur, cur);
        back.set_broken_bytes(0, &fam, &vec![0; fam.entries()])
            .unwrap();
        assert_eq!(back.broken_entries(0), 0, "unbroken again");
        let err = back.set_broken_bytes(0, &fam, &bytes[1..]).unwrap_err();
        assert!(err.to_string().contains("bond family 0"), "{err}");
    }

    /// A family that keeps no history reads None and writes nothing.
    #[test]
    fn untracked_reads_none() {
        let fam = chain(5);
        let mut st = BondStates::new(std::slice::from_ref(&fam), 5, 2, |_| false);
        assert!(!st.tracks_separation(0));
        assert_eq!(st.chunk_of_mut(3).family(0).raise_separation(5, 1.0), None);
        assert_eq!(st.separation(0, 3, 5), None);
        assert_eq!(st.chunks_len(), 3);
    }
}
