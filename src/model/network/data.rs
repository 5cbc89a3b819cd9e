//! Bodies read from LAMMPS data files: one per molecule (or one per
//! file), each atom's material by its type and its density checked
//! against the material's.

use super::{solid_group, Body, BodyKind, Parts, DATA_DENSITY_TOL};
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::formats::lammps_data::PeriAtom;
use crate::input::scene::Scene;
use std::collections::HashMap;
use std::path::Path;

/// The bodies of a data file's atoms (sorted by id), as (first atom, atom
/// count): one per molecule when the file has molecule ids, else one. A
/// body's nodes are contiguous, so a molecule's atoms must be contiguous in
/// id order (as `perinet export-lammps` writes them); refused otherwise,
/// naming the file, the molecule and two of its atoms apart.
fn molecule_runs(atoms: &[PeriAtom], di: usize, path: &Path) -> Result<Vec<(usize, usize)>> {
    if atoms.iter().all(|a| a.molecule.is_none()) {
        return Ok(vec![(0, atoms.len())]);
    }
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut seen: HashMap<u64, usize> = HashMap::new();
    for (k, a) in atoms.iter().enumerate() {
        if k > 0 && atoms[k - 1].molecule == a.molecule {
            runs.last_mut().expect("a run").1 += 1;
            continue;
        }
        let mol = a.molecule.expect("the reader gives every atom a molecule");
        if let Some(&first) = seen.get(&mol) {
            return Err(Error::invalid(
                format!("lammps_data[{di}].path"),
                path.display(),
                format!(
                    "molecule {mol} is split: atoms {} and {} are in it with other molecules' atoms between them (a body's atoms must be contiguous in atom-id order)",
                    atoms[first].id, a.id
                ),
            ));
        }
        seen.insert(mol, k);
        runs.push((k, 1));
    }
    Ok(runs)
}

/// Places the bodies of every LAMMPS data file (one group each; one body
/// per molecule, or one body when the file has no molecule ids).
pub(super) fn place_lammps_data(scene: &Scene, parts: &mut Parts) -> Result<()> {
    for (di, d) in scene.lammps_data.iter().enumerate() {
        let path = scene.base_dir.join(&d.path);
        let atoms = crate::formats::lammps_data::read_peri_data(&path)?;
        if atoms.is_empty() {
            return Err(Error::invalid(
                format!("lammps_data[{di}].path"),
                path.display(),
                "the data file has no atoms (`0 atoms`): a lammps_data body needs at least one",
            ));
        }
        let (group, first_body) = (parts.next_group(), parts.next_body());
        let start = parts.nodes.len();
        // One body per molecule (run of atoms): each node in its own.
        let runs = molecule_runs(&atoms, di, &path)?;
        let body_of: Vec<u32> = runs
            .iter()
            .enumerate()
            .flat_map(|(k, &(_, len))| std::iter::repeat_n(first_body + k as u32, len))
            .collect();
        for (a, &body) in atoms.iter().zip(&body_of) {
            let (material, rho) = atom_material(scene, di, &path, a)?;
            parts
                .nodes
                .push(a.position, body, group, material, a.volume, rho);
        }
        check_distinct_atoms(&parts.nodes.position[start..], &atoms, di, &path)?;
        for (from, len) in runs {
            parts.bodies.push(Body {
                kind: BodyKind::Solid,
                group,
                start: start + from,
                len,
                cut_short: false,
            });
        }
        parts.groups.push(solid_group(&d.name, 0, d.spacing_nm));
    }
    Ok(())
}

/// The material index of atom `a` of data file `di` (at `path`), its atom
/// type's among the body's `materials`, and its density in perinet's unit
/// (fg/nm³); an atom type without a material, or a density that differs
/// from its material's by more than [`DATA_DENSITY_TOL`], is an error
/// naming the atom.
fn atom_material(scene: &Scene, di: usize, path: &Path, a: &PeriAtom) -> Result<(u32, f64)> {
    let d = &scene.lammps_data[di];
    let m = d.materials.get(a.atom_type - 1).ok_or_else(|| {
        Error::invalid(
            format!("lammps_data[{di}].materials"),
            format!("{:?}", d.materials),
            format!(
                "{} has atom type {} but only {} materials are listed",
                path.display(),
                a.atom_type,
                d.materials.len()
            ),
        )
    })?;
    let material = scene.material_index(m).expect("validated") as u32;
    // The file is LAMMPS units nano (ag/nm³); perinet's unit is fg/nm³.
    let rho = crate::base::units::from_nano(crate::base::units::Quantity::Density, a.density);
    let mat = &scene.materials[material as usize];
    let want = mat.density_fg_per_nm3();
    if rho.is_nan() || (rho - want).abs() > DATA_DENSITY_TOL * want.abs() {
        return Err(Error::invalid(
            format!("lammps_data[{di}].path"),
            path.display(),
            format!(
                "atom {} has density {} ag/nm³ (= {} kg/m³), but its material `{}` has density_kg_per_m3 = {}: they differ by more than {DATA_DENSITY_TOL:e} relative",
                a.id,
                a.density,
                // 12 significant digits: 1.3e-3 ag/nm³ reads as 1300.
                format!("{:.11e}", rho * crate::base::units::KG_PER_M3_PER_FG_PER_NM3)
                    .parse::<f64>()
                    .unwrap_or(rho),
                mat.name,
                mat.density_kg_per_m3
            ),
        ));
    }
    Ok((material, rho))
}

/// Two atoms of one data body at the same position would be joined by a
/// bond of zero length: infinite stiffness, a stable time step of 0 and a
/// 0/0 stretch. Rejected, naming the file and the two atom ids.
fn check_distinct_atoms(pos: &[Vec3], atoms: &[PeriAtom], di: usize, path: &Path) -> Result<()> {
    let key = |i: usize| [pos[i].x, pos[i].y, pos[i].z];
    let mut order: Vec<usize> = (0..pos.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (key(a), key(b));
        ka[0]
            .total_cmp(&kb[0])
            .then(ka[1].total_cmp(&kb[1]))
            .then(ka[2].total_cmp(&kb[2]))
    });
    for w in order.windows(2) {
        if pos[w[0]] == pos[w[1]] {
            let (a, b) = (
                atoms[w[0]].id.min(atoms[w[1]].id),
                atoms[w[0]].id.max(atoms[w[1]].id),
            );
            return Err(Error::invalid(
                format!("lammps_data[{di}].path"),
                path.display(),
                format!(
                    "atoms {a} and {b} are both at {:?} nm (a bond between them would have zero length)",
                    pos[w[0]].as_slice()
                ),
            ));
        }
    }
    Ok(())
}
