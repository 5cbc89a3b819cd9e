//! The data file of an export (`data.peri`).

use super::has_fibers;
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::units::{to_nano, Quantity};
use std::fmt::Write as _;

/// The data file (`data.peri`): box, `Atoms # peri` (id, type, volume,
/// density in `units nano`, position), `Velocities` and, with fibers,
/// `Molecules` (one molecule per body, for the fibers' bond exclusions).
pub(super) fn data_file(scene: &Scene, sim: &Simulation) -> String {
    let m = sim.model();
    let nmat = m.materials.len();
    let n = m.len();
    let mut data = String::new();
    let _ = writeln!(
        data,
        "LAMMPS data file written by perinet {} for scene {}\n",
        env!("CARGO_PKG_VERSION"),
        scene.name
    );
    let _ = writeln!(data, "{n} atoms\n{nmat} atom types\n");
    data.push_str(&box_lines(m));
    let _ = writeln!(data, "\nAtoms # peri\n");
    for i in 0..n {
        let p = m.nodes.position[i];
        let _ = writeln!(
            data,
            "{} {} {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            m.nodes.material[i] + 1,
            m.nodes.volume[i],
            to_nano(Quantity::Density, m.nodes.density[i]),
            p.x,
            p.y,
            p.z
        );
    }
    let _ = writeln!(data, "\nVelocities\n");
    for (i, v) in sim.state().vel.iter().enumerate() {
        let _ = writeln!(data, "{} {:e} {:e} {:e}", i + 1, v.x, v.y, v.z);
    }
    if has_fibers(m) {
        let _ = writeln!(data, "\nMolecules\n");
        for i in 0..n {
            let _ = writeln!(data, "{} {}", i + 1, m.nodes.body[i] + 1);
        }
    }
    data
}

/// The data file's box lines: the nodes' bounding box padded by four
/// times the largest horizon (at least 4 nm), the minimum of the deck's
/// shrink-wrapped boundaries.
pub(super) fn box_lines(m: &crate::model::Model) -> String {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.nodes.position {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = m.body_horizon.iter().copied().fold(1.0, f64::max) * 4.0;
    let mut data = String::new();
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(data, "{} {} {ax}lo {ax}hi", lo[k] - pad, hi[k] + pad);
    }
    data
}
