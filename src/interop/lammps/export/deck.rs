//! The sections of an exported deck that do not depend on the pair or
//! bond style: preamble, boundary conditions, integration and thermo
//! output, dump. A style's deck writer (`peri.rs`) calls them in order
//! around its own sections.

use super::{EXPORT_MARK, UNITS_COMMENT};
use crate::base::units::{LammpsUnits, Quantity};
use crate::input::scene::Scene;
use crate::sim::Simulation;
use std::fmt::Write as _;

/// The first lines: the export mark with the scene's name and node count,
/// the units comment, units (the scene's `[lammps] units`), dimension,
/// shrink-wrapped boundaries, the atom style.
pub(super) fn preamble(d: &mut String, scene: &Scene, nodes: usize, atom_style: &str) {
    let u = scene.lammps.units;
    let _ = writeln!(
        d,
        "{EXPORT_MARK} `{}` ({} nodes); run: lmp -in in.lammps",
        scene.name, nodes
    );
    if u == LammpsUnits::Nano {
        let _ = writeln!(d, "{UNITS_COMMENT}");
    } else {
        let _ = writeln!(
            d,
            "# units {u}: every value is perinet's (nm, ns, fg) in LAMMPS units {u} (src/base/units.rs, LammpsUnits); force density is LAMMPS's force per volume"
        );
    }
    let _ = writeln!(
        d,
        "units {u}\ndimension 3\nboundary m m m\natom_style {atom_style}\natom_modify map array"
    );
}

/// `group NAME id ...` lines of the given nodes (ids from 1), 500 a line.
pub(super) fn group_ids(d: &mut String, name: &str, nodes: &[u32]) {
    for ch in nodes.chunks(500) {
        let ids: Vec<String> = ch.iter().map(|i| (i + 1).to_string()).collect();
        let _ = writeln!(d, "group {name} id {}", ids.join(" "));
    }
}

/// Fixed and velocity boundaries (`velocity set` and `fix setforce 0 0
/// 0`) and body forces (`fix addforce`, a force density), in units `u`.
pub(super) fn boundary_conditions(d: &mut String, sim: &Simulation, u: LammpsUnits) {
    constraints(d, sim, u);
    for (k, bf) in sim.bcs().body_forces.iter().enumerate() {
        group_ids(d, &format!("bf{k}"), &bf.nodes);
        let b = bf.density.map(|x| u.to_deck(Quantity::ForceDensity, x));
        let _ = writeln!(
            d,
            "fix push{k} bf{k} addforce {:e} {:e} {:e}",
            b.x, b.y, b.z
        );
    }
}

/// Fixed and velocity boundaries: per constraint a group `bcK`, its
/// velocity set and its forces zeroed (`fix holdK bcK setforce 0 0 0`),
/// as perinet zeroes a constrained node's force after the terms; in units
/// `u`.
pub(super) fn constraints(d: &mut String, sim: &Simulation, u: LammpsUnits) {
    for (k, c) in sim.bcs().constraints.iter().enumerate() {
        group_ids(d, &format!("bc{k}"), &c.nodes);
        let v = c.velocity.map(|x| u.to_deck(Quantity::Velocity, x));
        let _ = writeln!(
            d,
            "velocity bc{k} set {:e} {:e} {:e} units box",
            v.x, v.y, v.z
        );
        let _ = writeln!(d, "fix hold{k} bc{k} setforce 0.0 0.0 0.0");
    }
}

/// The time step, velocity Verlet (`fix nve`) and a thermo row every
/// `run.energy_every` steps: step, temp, pe, ke and the style's
/// `columns`, at full precision; the time step in the scene's units.
pub(super) fn integration(d: &mut String, scene: &Scene, sim: &Simulation, columns: &str) {
    let dt = scene.lammps.units.to_deck(Quantity::Time, sim.dt());
    let _ = writeln!(d, "timestep {dt:e}");
    let _ = writeln!(d, "fix nve all nve");
    let _ = writeln!(
        d,
        "thermo {}\nthermo_style custom step temp pe ke {columns}\nthermo_modify format float %.17g",
        scene.run.energy_every
    );
}

/// The dump interval of a run of `steps` steps: perinet dumps at its
/// frames (and the last step) and every `run.dump_every` steps, so LAMMPS
/// dumps at their greatest common divisor, or with the thermo when
/// neither is set.
pub(super) fn dump_interval(scene: &Scene, dt: f64, steps: u64) -> u64 {
    if scene.run.dump_every == 0 && scene.run.frames_ns.is_empty() {
        scene.run.energy_every
    } else {
        crate::sim::schedule::frame_steps(scene, dt, steps)
            .into_iter()
            .fold(scene.run.dump_every, gcd)
            .max(1)
    }
}

/// The dump perinet's `dump.lammpstrj` is compared with: id, type,
/// position, velocity, force density and the style's `columns`, sorted by
/// id, at full precision.
pub(super) fn dump(d: &mut String, scene: &Scene, sim: &Simulation, steps: u64, columns: &str) {
    let every = dump_interval(scene, sim.dt(), steps);
    let _ = writeln!(
        d,
        "dump out all custom {every} dump.lammpstrj id type x y z vx vy vz fx fy fz {columns}"
    );
    let _ = writeln!(d, "dump_modify out format float %.17g sort id");
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
