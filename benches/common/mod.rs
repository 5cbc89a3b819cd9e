//! Helpers shared by the benches (each bench that needs them declares
//! `mod common;`).

use perinet::sim::Simulation;
use std::time::{Duration, Instant};

/// Times `iters` steps, rebuilding the simulation (untimed) every `reset`.
pub fn timed_steps(make: &dyn Fn() -> Simulation, iters: u64, reset: u64) -> Duration {
    let mut s = make();
    let mut total = Duration::ZERO;
    for _ in 0..iters {
        if s.state().step >= reset {
            s = make();
        }
        let t = Instant::now();
        s.step(false).expect("stable");
        total += t.elapsed();
    }
    total
}
