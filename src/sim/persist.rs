//! The run's state written out and read back: each piece that changes
//! during a run implements [`Persist`], and [`Simulation`]'s impl lists
//! the pieces in their order in the file, so that a new stateful piece is
//! one impl and one line there. The checkpoint ([`crate::io::checkpoint`])
//! wraps these bytes in its magic, version, header and checksum.
//!
//! Every value is little endian: a vector as three f64, an f64 history as
//! its u64 bits, a broken flag as one byte.

use super::pairs::PairLists;
use super::state::State;
use super::Simulation;
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::model::{BondFamily, BondStates};
use crate::physics::forces::ForceTerm;
use std::io::Write;
use std::path::Path;

/// A piece of a run's state that writes itself out and reads itself back.
pub trait Persist {
    /// Writes the piece's bytes.
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()>;
    /// Reads the piece back, sized as `self` is (the same scene's
    /// simulation), refusing bytes that do not fit.
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()>;
}

/// Reads a checkpoint's fields from its bytes, checking every length
/// against the bytes left before it uses it, so that a damaged file is
/// refused with a message, never read half or in a panic.
pub struct Reader<'a> {
    data: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `data`, the bytes of the file `path`.
    pub fn new(data: &'a [u8], path: &'a Path) -> Reader<'a> {
        Reader { data, at: 0, path }
    }

    /// An [`Error::Checkpoint`] of the file with `message`.
    pub fn bad(&self, message: String) -> Error {
        Error::Checkpoint {
            path: self.path.into(),
            message,
        }
    }

    /// Ends the fields at byte `end` (the bytes after it, a checksum, are
    /// not read as fields).
    pub fn end_at(&mut self, end: usize) {
        self.data = &self.data[..end.min(self.data.len())];
    }

    /// Bytes left to read.
    pub fn left(&self) -> usize {
        self.data.len() - self.at
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let left = self.left();
        if n > left {
            return Err(self.bad(format!(
                "truncated: a field of {n} bytes at offset {}, {left} bytes left",
                self.at
            )));
        }
        let s = &self.data[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    /// The next u32.
    pub fn u32(&mut self) -> Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// The next u64.
    pub fn u64(&mut self) -> Result<u64> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    /// A length read from the file, as usize (`what` names it).
    pub fn len(&mut self, what: &str) -> Result<usize> {
        let at = self.at;
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| {
            self.bad(format!(
                "{what} at offset {at}: length {v} does not fit in memory"
            ))
        })
    }

    /// The next `n` vectors.
    pub fn vecs(&mut self, n: usize) -> Result<Vec<Vec3>> {
        let bytes = n
            .checked_mul(24)
            .ok_or_else(|| self.bad(format!("{n} vectors do not fit in memory")))?;
        let raw = self.take(bytes)?;
        let f = |c: &[u8]| {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            f64::from_le_bytes(a)
        };
        Ok(raw
            .chunks_exact(24)
            .map(|c| Vec3::new(f(&c[..8]), f(&c[8..16]), f(&c[16..])))
            .collect())
    }
}

/// Writes vectors as three f64 each.
pub fn put_vecs(w: &mut dyn Write, v: &[Vec3]) -> std::io::Result<()> {
    for p in v {
        for c in p.iter() {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    Ok(())
}

/// Positions, velocities and forces, one vector a node each.
impl Persist for State {
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()> {
        put_vecs(w, &self.pos)?;
        put_vecs(w, &self.vel)?;
        put_vecs(w, &self.force)
    }
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()> {
        let n = self.pos.len();
        self.pos = r.vecs(n)?;
        self.vel = r.vecs(n)?;
        self.force = r.vecs(n)?;
        Ok(())
    }
}

/// Vectors, as many as `self` holds (the reactions, one per constraint).
impl Persist for Vec<Vec3> {
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()> {
        put_vecs(w, self)
    }
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()> {
        *self = r.vecs(self.len())?;
        Ok(())
    }
}

/// The bonds' broken flags: per family a byte per entry (1: broken), in
/// entry order.
fn save_broken(states: &BondStates, w: &mut dyn Write) -> std::io::Result<()> {
    for f in 0..states.families() {
        w.write_all(&states.broken_bytes(f))?;
    }
    Ok(())
}

/// Reads back [`save_broken`]'s bytes into `states`, the unbroken entries
/// given their own parameters in `fams` (the model's families).
fn load_broken(states: &mut BondStates, fams: &[BondFamily], r: &mut Reader<'_>) -> Result<()> {
    for (f, fam) in fams.iter().enumerate() {
        states.set_broken_bytes(f, fam, r.take(fam.entries())?)?;
    }
    Ok(())
}

/// The bonds' separation histories: per family that keeps them, an f64
/// per entry (0 for none), in entry order.
impl Persist for BondStates {
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()> {
        for f in (0..self.families()).filter(|&f| self.tracks_separation(f)) {
            for v in self.separation_bits_of(f) {
                w.write_all(&v.to_le_bytes())?;
            }
        }
        Ok(())
    }
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()> {
        for f in 0..self.families() {
            if self.tracks_separation(f) {
                self.set_separation_bits_of(f, || r.u64())?;
            }
        }
        Ok(())
    }
}

/// Per list its build count, the number of positions it was built at
/// (0 before its first build) and those positions, so that a resumed run
/// rebuilds the lists (and changes an adaptive step) at the same steps.
impl Persist for PairLists {
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()> {
        for l in self.lists() {
            w.write_all(&l.builds.to_le_bytes())?;
            w.write_all(&(l.built_at().len() as u64).to_le_bytes())?;
            put_vecs(w, l.built_at())?;
        }
        Ok(())
    }
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()> {
        let n = self.nodes();
        let mut restored = Vec::new();
        for _ in self.lists() {
            let builds = r.u64()?;
            let len = r.len("neighbour list")?;
            if len != 0 && len != n {
                return Err(r.bad(format!(
                    "a neighbour list was built for {len} nodes, the scene has {n}"
                )));
            }
            restored.push((r.vecs(len)?, builds));
        }
        self.restore(restored);
        Ok(())
    }
}

/// The force terms' per-node states ([`ForceTerm::node_state`], the α
/// rule's stretch limits), term after term, an f64 per value.
impl Persist for Vec<Box<dyn ForceTerm>> {
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()> {
        for t in self {
            for v in t.node_state() {
                w.write_all(&v.to_bits().to_le_bytes())?;
            }
        }
        Ok(())
    }
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()> {
        for t in self.iter_mut() {
            let mut values = Vec::with_capacity(t.node_state().len());
            for _ in 0..t.node_state().len() {
                values.push(f64::from_bits(r.u64()?));
            }
            t.set_node_state(values);
        }
        Ok(())
    }
}

/// The run's state in file order: the nodes' vectors, the reactions, the
/// bonds' broken flags, their separation histories, the terms' states,
/// the pair lists.
impl Persist for Simulation {
    fn save(&self, w: &mut dyn Write) -> std::io::Result<()> {
        self.run.state.save(w)?;
        self.run.reactions.save(w)?;
        save_broken(&self.run.bonds, w)?;
        self.run.bonds.save(w)?;
        self.terms.save(w)?;
        self.run.pairs.save(w)
    }
    fn load(&mut self, r: &mut Reader<'_>) -> Result<()> {
        self.run.state.load(r)?;
        self.run.reactions.load(r)?;
        load_broken(&mut self.run.bonds, &self.model.bonds, r)?;
        self.run.bonds.load(r)?;
        self.terms.load(r)?;
        self.run.pairs.load(r)
    }
}
