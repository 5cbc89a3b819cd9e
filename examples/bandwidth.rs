//! The machine's memory bandwidth, for the bound of the bond loop
//! (validation/PERF.md, "Where the time goes"): a STREAM-like triad
//! a[i] = b[i] + s·c[i] (McCalpin's STREAM benchmark) over three arrays of
//! 2²² f64 (32 MiB each, far beyond the caches), best of 20 passes, on one
//! thread and on every thread of the pool (fixed chunks). Counts 24 bytes
//! per element (two reads and a write; the write-allocate read is not
//! counted, as in STREAM).
//!
//! `cargo run --release --example bandwidth`

use rayon::prelude::*;
use std::time::Instant;

const N: usize = 1 << 22;
const PASSES: usize = 20;

/// Best GB/s of the triad over `PASSES` passes; `par` splits it in chunks.
fn triad(a: &mut [f64], b: &[f64], c: &[f64], par: bool) -> f64 {
    let s = 1.000_001;
    let mut best = f64::INFINITY;
    for _ in 0..PASSES {
        let t = Instant::now();
        if par {
            a.par_chunks_mut(1 << 16)
                .zip(b.par_chunks(1 << 16))
                .zip(c.par_chunks(1 << 16))
                .for_each(|((a, b), c)| {
                    for ((x, y), z) in a.iter_mut().zip(b).zip(c) {
                        *x = y + s * z;
                    }
                });
        } else {
            for ((x, y), z) in a.iter_mut().zip(b).zip(c) {
                *x = y + s * z;
            }
        }
        best = best.min(t.elapsed().as_secs_f64());
        std::hint::black_box(&a[N / 2]);
    }
    (24 * N) as f64 / best / 1e9
}

fn main() {
    let mut a = vec![0.0f64; N];
    let b = vec![1.0f64; N];
    let c = vec![2.0f64; N];
    let one = triad(&mut a, &b, &c, false);
    let all = triad(&mut a, &b, &c, true);
    println!(
        "triad, 3 x {} MiB: {one:.1} GB/s on 1 thread, {all:.1} GB/s on {} threads",
        (N * 8) >> 20,
        rayon::current_num_threads()
    );
}
