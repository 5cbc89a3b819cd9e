//! The separation history of broken bond entries
//! ([`super::family::BondFamily::separation`]), kept only for the entries
//! that have one: an entry's history starts when its bond breaks, so an
//! unbroken network holds none, and a fractured one holds its broken
//! entries' (about 24 bytes each), not 8 bytes for every entry.
//!
//! An entry without a history reads as 0.0, as in a dense array of every
//! entry's history. Entries are kept in shards of consecutive entry numbers,
//! each behind its own lock: a row's entries are consecutive and only the
//! row's owner reads or writes them in a parallel pass, so two threads
//! meet on a shard only at the edges of their node chunks.

use std::collections::HashMap;
use std::sync::{Mutex, MutexGuard};

/// Entries per shard.
const SHARD: usize = 4096;

/// The histories of a family's entries (nm, as f64 bits).
#[derive(Debug, Default)]
pub struct Separations {
    entries: usize,
    shards: Vec<Mutex<HashMap<u32, u64>>>,
}

impl Clone for Separations {
    fn clone(&self) -> Self {
        Separations {
            entries: self.entries,
            shards: (0..self.shards.len())
                .map(|s| Mutex::new(self.shard(s).clone()))
                .collect(),
        }
    }
}

impl Separations {
    /// No histories, for `entries` entries.
    pub fn new(entries: usize) -> Separations {
        Separations {
            entries,
            shards: (0..entries.div_ceil(SHARD))
                .map(|_| Mutex::new(HashMap::new()))
                .collect(),
        }
    }

    /// The number of entries covered.
    pub fn entries(&self) -> usize {
        self.entries
    }

    fn shard(&self, s: usize) -> MutexGuard<'_, HashMap<u32, u64>> {
        self.shards[s].lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The history of entry b as f64 bits (0: none).
    #[inline]
    pub fn bits(&self, b: usize) -> u64 {
        self.shard(b / SHARD).get(&(b as u32)).copied().unwrap_or(0)
    }

    /// Sets the history of entry b to the f64 bits `v` (0 removes it).
    pub fn set_bits(&self, b: usize, v: u64) {
        let mut s = self.shard(b / SHARD);
        if v == 0 {
            s.remove(&(b as u32));
        } else {
            s.insert(b as u32, v);
        }
    }

    /// The history of entry b, nm (0.0: none).
    #[inline]
    pub fn get(&self, b: usize) -> f64 {
        f64::from_bits(self.bits(b))
    }

    /// Raises the history of entry b to `r` (nm) if `r` is larger (not for
    /// a NaN), and returns the history it then has (nm; what [`get`]
    /// would read, without a second look-up).
    ///
    /// [`get`]: Separations::get
    #[inline]
    pub fn raise(&self, b: usize, r: f64) -> f64 {
        let mut s = self.shard(b / SHARD);
        let h = f64::from_bits(s.get(&(b as u32)).copied().unwrap_or(0));
        if r > h {
            s.insert(b as u32, r.to_bits());
            r
        } else {
            h
        }
    }

    /// The number of entries with a history.
    pub fn len(&self) -> usize {
        (0..self.shards.len()).map(|s| self.shard(s).len()).sum()
    }

    /// Whether no entry has a history.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sparse histories read and change as the dense array of f64 bits
    /// of every entry, over a random sequence of sets and raises (NaN, ±0
    /// and equal values included), across shard edges.
    #[test]
    fn reads_and_raises_as_the_dense_array() {
        let n = 3 * SHARD + 17;
        let sep = Separations::new(n);
        let mut dense = vec![0u64; n];
        let mut x = 0.377_f64;
        let values = [0.0, -0.0, f64::NAN, 1.5, 2.0, 0.25, 1e-300];
        for k in 0..50_000usize {
            x = (x * 3.987_654_321 + 0.311).fract();
            let b = ((x * n as f64) as usize).min(n - 1);
            let r = if k % 3 == 0 {
                values[k % values.len()]
            } else {
                x * 4.0
            };
            if k % 5 == 0 {
                sep.set_bits(b, r.to_bits());
                dense[b] = r.to_bits();
            } else {
                let after = sep.raise(b, r);
                if r > f64::from_bits(dense[b]) {
                    dense[b] = r.to_bits();
                }
                assert_eq!(after.to_bits(), dense[b], "step {k}: raise's answer");
            }
            let c = (b + k) % n;
            assert_eq!(sep.bits(c), dense[c], "step {k}, entry {c}");
        }
        assert!((0..n).all(|b| sep.bits(b) == dense[b]));
        assert_eq!(sep.len(), dense.iter().filter(|&&v| v != 0).count());
        let copy = sep.clone();
        assert!((0..n).all(|b| copy.bits(b) == dense[b]));
    }
}
