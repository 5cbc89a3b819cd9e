//! Velocity Verlet (as LAMMPS fix nve, with a = f/ρ): the half kick and
//! drift that open a step and the half kick that closes it, node by node
//! in parallel chunks: each node's update is its own, so the bits do not
//! depend on the threads.

use super::state::State;
use crate::physics::forces::CHUNK;
use rayon::prelude::*;

/// The step's opening half: v += ½Δt a; x += Δt v, a = f/ρ with
/// `inv_mass_density` holding 1/ρ per node. With `FASTEST` (an adaptive
/// step, which follows the drift), returns the largest |v|² of the drift
/// (nm²/ns²): the fastest node moved √ of it × Δt (the maximum of the
/// chunks' maxima, whose bits do not depend on the threads); else 0, and
/// the loop takes no norms.
pub(super) fn kick_and_drift<const FASTEST: bool>(
    st: &mut State,
    inv_mass_density: &[f64],
    dt: f64,
) -> f64 {
    let half = 0.5 * dt;
    st.pos
        .par_chunks_mut(CHUNK)
        .zip(st.vel.par_chunks_mut(CHUNK))
        .zip(
            st.force
                .par_chunks(CHUNK)
                .zip(inv_mass_density.par_chunks(CHUNK)),
        )
        .map(|((p, v), (f, m))| {
            let mut v2max = 0.0f64;
            for k in 0..p.len() {
                let a = f[k] * m[k];
                v[k] += a * half;
                p[k] += v[k] * dt;
                if FASTEST {
                    v2max = v2max.max(v[k].norm_squared());
                }
            }
            v2max
        })
        .reduce(|| 0.0, f64::max)
}

/// The step's closing half kick, v += ½Δt a, with the forces at the
/// drifted positions.
pub(super) fn kick(st: &mut State, inv_mass_density: &[f64], dt: f64) {
    let half = 0.5 * dt;
    st.vel
        .par_chunks_mut(CHUNK)
        .zip(
            st.force
                .par_chunks(CHUNK)
                .zip(inv_mass_density.par_chunks(CHUNK)),
        )
        .for_each(|(v, (f, m))| {
            for k in 0..v.len() {
                let a = f[k] * m[k];
                v[k] += a * half;
            }
        });
}
