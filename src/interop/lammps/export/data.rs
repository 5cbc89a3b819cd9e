//! The data file of an export (`data.peri`), written by
//! [`crate::formats::lammps_data`].

use super::has_fibers;
use crate::base::geometry::Vec3;
use crate::base::units::{LammpsUnits, Quantity};
use crate::formats::lammps_data::{self, PeriAtom, PeriData};
use crate::input::scene::Scene;
use crate::sim::Simulation;

/// A volume, nm³, in units `u` (length³; one in nano, exactly).
fn volume(u: LammpsUnits, v: f64) -> f64 {
    v * u.per_perinet(Quantity::Length).powi(3)
}

/// The data file (`data.peri`): box, `Atoms # peri` (id, type, volume,
/// density, position), `Velocities` and, with fibers, `Molecules` (one
/// molecule per body, for the fibers' bond exclusions); every value in the
/// scene's `[lammps] units`.
pub(super) fn data_file(scene: &Scene, sim: &Simulation) -> String {
    let m = sim.model();
    let u = scene.lammps.units;
    let len = |x: f64| u.to_deck(Quantity::Length, x);
    let fibers = has_fibers(m);
    let atoms: Vec<PeriAtom> = (0..m.len())
        .map(|i| PeriAtom {
            id: i as u64 + 1,
            atom_type: m.nodes.material[i] as usize + 1,
            volume: volume(u, m.nodes.volume[i]),
            density: u.to_deck(Quantity::Density, m.nodes.density[i]),
            position: m.nodes.position[i].map(len),
            molecule: fibers.then(|| u64::from(m.nodes.body[i]) + 1),
        })
        .collect();
    let velocities: Vec<Vec3> = sim
        .state()
        .vel
        .iter()
        .map(|v| v.map(|x| u.to_deck(Quantity::Velocity, x)))
        .collect();
    let (lo, hi) = padded_box(m);
    let (lo, hi) = (lo.map(len), hi.map(len));
    lammps_data::write_peri_data(&PeriData {
        title: &format!(
            "LAMMPS data file written by perinet {} for scene {}",
            env!("CARGO_PKG_VERSION"),
            scene.name
        ),
        atom_types: m.materials.len(),
        lo,
        hi,
        atoms: &atoms,
        velocities: &velocities,
    })
}

/// The data file's box: the nodes' bounding box padded by four times the
/// largest horizon (at least 4 nm), the minimum of the deck's
/// shrink-wrapped boundaries.
fn padded_box(m: &crate::model::Model) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.nodes.position {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = m.body_horizon.iter().copied().fold(1.0, f64::max) * 4.0;
    (lo.map(|x| x - pad), hi.map(|x| x + pad))
}

/// The data file's box lines ([`padded_box`]).
pub(super) fn box_lines(m: &crate::model::Model) -> String {
    let (lo, hi) = padded_box(m);
    lammps_data::box_lines(lo, hi)
}
