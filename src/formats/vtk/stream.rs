//! The streaming of a frame's numbers: a section is cut into blocks of a
//! fixed size, a batch of blocks is formatted in parallel (rayon), each
//! into its own buffer, and the buffers are written in block order. A
//! block's bytes depend on its index alone, so the file is the same bit
//! for bit on any number of threads; the buffers are reused from batch to
//! batch, so a frame never holds more than a batch of blocks in memory and
//! formats its numbers without an allocation per line.

use rayon::prelude::*;
use std::io::Write;
use std::ops::Range;

/// Nodes a block of a point section holds.
pub(super) const NODES: usize = 8192;

/// Blocks formatted at once, per thread of the pool.
const BATCH_PER_THREAD: usize = 4;

/// Reusable buffers for [`Stream::blocks`], one per block of a batch.
pub(super) struct Stream {
    bufs: Vec<Vec<u8>>,
}

impl Stream {
    /// Buffers for a batch of the current rayon pool's size.
    pub(super) fn new() -> Stream {
        let batch = BATCH_PER_THREAD * rayon::current_num_threads().max(1);
        Stream {
            bufs: vec![Vec::new(); batch],
        }
    }

    /// Writes blocks `0..count` to `w` in order, block `k` formatted by
    /// `fill(k, buffer)` into an empty buffer, a batch at a time in
    /// parallel.
    pub(super) fn blocks(
        &mut self,
        w: &mut dyn Write,
        count: usize,
        fill: impl Fn(usize, &mut Vec<u8>) + Sync,
    ) -> std::io::Result<()> {
        let batch = self.bufs.len();
        let mut start = 0;
        while start < count {
            let end = (start + batch).min(count);
            let bufs = &mut self.bufs[..end - start];
            bufs.par_iter_mut().enumerate().for_each(|(k, b)| {
                b.clear();
                fill(start + k, b);
            });
            for b in bufs.iter() {
                w.write_all(b)?;
            }
            start = end;
        }
        Ok(())
    }

    /// Writes nodes `0..n` in blocks of [`NODES`], `fill(range, buffer)`
    /// formatting the nodes of a range.
    pub(super) fn nodes(
        &mut self,
        w: &mut dyn Write,
        n: usize,
        fill: impl Fn(Range<usize>, &mut Vec<u8>) + Sync,
    ) -> std::io::Result<()> {
        self.blocks(w, n.div_ceil(NODES), |k, b| {
            fill(k * NODES..((k + 1) * NODES).min(n), b)
        })
    }
}

/// Appends `x` in its shortest round-trip form (Rust's `Display` of f64)
/// to `b`, without allocating beyond `b`'s growth.
pub(super) fn push_f64(b: &mut Vec<u8>, x: f64) {
    // Writing into a Vec<u8> cannot fail.
    let _ = write!(b, "{x}");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes do not depend on the pool's size or the batch's.
    #[test]
    fn blocks_are_written_in_order_on_any_thread_count() {
        let write = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut out = Vec::new();
                Stream::new()
                    .nodes(&mut out, 3 * NODES + 17, |r, b| {
                        for i in r {
                            let _ = writeln!(b, "{i}");
                        }
                    })
                    .unwrap();
                out
            })
        };
        let one = write(1);
        let want: String = (0..3 * NODES + 17).map(|i| format!("{i}\n")).collect();
        assert_eq!(one, want.as_bytes());
        assert_eq!(write(3), one);
    }
}
