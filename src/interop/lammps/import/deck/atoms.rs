//! Atoms: `create_atoms` (single, and the sc lattice filling the box or a
//! region) and `read_data` (a peri data file, its header and velocities),
//! both counted against the import's limits.

use super::{
    axis_of, extent, int, invalid, num, show, units_scale, Atom, Deck, FixKind, Refusal, Region,
    Step, MAX_ATOMS, MAX_ATOM_TYPES, MAX_WORK,
};
use std::collections::BTreeMap;

impl Deck {
    /// Whether a point is inside the box as create_atoms inserts
    /// (non-periodic: lo ≤ x < hi, create_atoms.cpp).
    pub(super) fn in_box(&self, x: [f64; 3]) -> bool {
        self.sim_box
            .is_some_and(|(lo, hi)| (0..3).all(|k| x[k] >= lo[k] && x[k] < hi[k]))
    }

    /// Adds an atom with the next id, or refuses above [`MAX_ATOMS`].
    pub(super) fn add_atom(&mut self, atom_type: usize, pos: [f64; 3]) -> Step {
        if self.atoms.len() as u64 >= MAX_ATOMS {
            return invalid(format!("more than {MAX_ATOMS} atoms, the import's limit"));
        }
        self.max_id += 1;
        let id = self.max_id;
        self.atoms.push(Atom {
            id,
            atom_type,
            pos,
            volume: 1.0,
            density: 1.0,
            vel: [0.0; 3],
            molecule: None,
        });
        Ok(())
    }

    /// Counts `n` atom visits against [`MAX_WORK`], refusing above it.
    pub(super) fn spend(&mut self, n: u64) -> Step {
        let total = self.work.saturating_add(n);
        if total > MAX_WORK {
            return invalid(format!(
                "{n} atom visits, {total} with the deck's earlier commands: above the import's limit of {MAX_WORK}"
            ));
        }
        self.work = total;
        Ok(())
    }

    /// [`Self::spend`] of one visit per atom.
    pub(super) fn visit_all(&mut self) -> Step {
        self.spend(self.atoms.len() as u64)
    }

    pub(super) fn create_atoms(&mut self, w: &[String]) -> Step {
        let t = int(w, 1, "the atom type")? as usize;
        if t == 0 || t > self.ntypes {
            return Err(format!("atom type {t} is not one of the box's 1..{}", self.ntypes).into());
        }
        match w.get(2).map(String::as_str) {
            Some("single") => {
                let scale = units_scale(self, w.get(6..).unwrap_or(&[]), &[])?;
                let x = [
                    num(w, 3, "x")? * scale,
                    num(w, 4, "y")? * scale,
                    num(w, 5, "z")? * scale,
                ];
                if !self.in_box(x) {
                    return Err(format!("{x:?} is outside the box").into());
                }
                self.add_atom(t, x)
            }
            Some(style @ ("box" | "region")) => {
                let (region, rest) = if style == "region" {
                    let id = w.get(3).ok_or("the region id is missing")?;
                    let r = self
                        .regions
                        .get(id)
                        .ok_or(format!("no region `{id}`"))?
                        .clone();
                    (Some(r), 4)
                } else {
                    (None, 3)
                };
                if w.len() > rest {
                    return Err("create_atoms keywords are not imported".into());
                }
                if !self.lattice_sc {
                    return Err(
                        "create_atoms box/region needs `lattice sc` (the only lattice imported)"
                            .into(),
                    );
                }
                self.fill_lattice(t, region.as_ref())
            }
            _ => Err("create_atoms single, box and region are imported".into()),
        }
    }

    /// The sc lattice points (i, j, k)·a inside the box and the region,
    /// k slowest and i fastest, as create_atoms.cpp loops.
    /// The lattice points tried are counted first (the box ∩ region's
    /// bounding box, three more per axis), and refused above
    /// [`MAX_ATOMS`], naming the count.
    pub(super) fn fill_lattice(&mut self, t: usize, region: Option<&Region>) -> Step {
        let Some((blo, bhi)) = self.sim_box else {
            return invalid("create_atoms before the box exists (create_box or read_data)".into());
        };
        let a = self.lattice;
        let (mut lo, mut hi) = (blo, bhi);
        if let Some(r) = region {
            let (rl, rh) = r.bounds();
            for k in 0..3 {
                lo[k] = lo[k].max(rl[k]);
                hi[k] = hi[k].min(rh[k]);
            }
        }
        // NaN (an infinite index range) is refused with the rest.
        let span = |k: usize| {
            let s = (hi[k] / a).ceil() - (lo[k] / a).floor() + 3.0;
            if s < 0.0 {
                0.0
            } else {
                s
            }
        };
        let points = span(0) * span(1) * span(2);
        // Lattice indices are i64 and positions i·a exact: within ±2^53.
        let indexable = (0..3).all(|k| (lo[k] / a).abs() < 9.0e15 && (hi[k] / a).abs() < 9.0e15);
        if !indexable && points > 0.0 {
            return invalid(format!(
                "lattice indices beyond 9e15 (spacing {} nm over {})",
                show(a),
                extent(lo, hi)
            ));
        }
        if points.is_nan() || points > MAX_ATOMS as f64 {
            return invalid(format!(
                "about {points:.3e} lattice points to try (spacing {} nm over {}): above the import's limit of {MAX_ATOMS} atoms",
                show(a),
                extent(lo, hi)
            ));
        }
        if points == 0.0 {
            return Ok(());
        }
        self.spend(points as u64)?;
        let range = |k: usize| ((lo[k] / a).floor() as i64 - 1)..=((hi[k] / a).ceil() as i64 + 1);
        for k in range(2) {
            for j in range(1) {
                for i in range(0) {
                    let x = [i as f64 * a, j as f64 * a, k as f64 * a];
                    if self.in_box(x) && region.is_none_or(|r| r.inside(x)) {
                        self.add_atom(t, x)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// `read_data FILE [fix ID NULL Molecules]`: the box, types and atoms
    /// of a peri data file, before any box exists.
    pub(super) fn read_data(&mut self, w: &[String]) -> Step {
        if self.sim_box.is_some() || !self.atoms.is_empty() {
            return Err("read_data after the box exists (add/merge) is not imported".into());
        }
        let file = w.get(1).ok_or("the data file is missing")?;
        let molecules = self.reads_molecules(&w[2..])?;
        let path = self.dir.join(file);
        self.inputs.push(path.clone());
        let text = crate::base::bounded::read_text(
            &path,
            "a LAMMPS data file",
            crate::base::bounded::MAX_LAMMPS_BYTES,
        )
        .map_err(|e| e.to_string())?;
        let atoms =
            crate::formats::lammps_data::parse_peri_data(&text, &path.display().to_string())
                .map_err(|e| e.to_string())?;
        let header = data_header(&text)?;
        if atoms.iter().any(|a| a.molecule.is_some()) && !molecules {
            return Err("the data file has a Molecules section but read_data does not read it (fix ID NULL Molecules)".into());
        }
        check_counts(&path, header.0, atoms.len())?;
        self.spend(atoms.len() as u64)?;
        self.ntypes = header.0;
        self.sim_box = Some((header.1, header.2));
        self.max_id = atoms.iter().map(|a| a.id).max().unwrap_or(0);
        let vel = velocities(&text)?;
        for a in atoms {
            self.atoms.push(Atom {
                id: a.id,
                atom_type: a.atom_type,
                pos: [a.position.x, a.position.y, a.position.z],
                volume: a.volume,
                density: a.density,
                vel: vel.get(&a.id).copied().unwrap_or([0.0; 3]),
                molecule: a.molecule,
            });
        }
        Ok(())
    }

    /// Whether read_data's keywords `kw` read molecule ids (`fix ID NULL
    /// Molecules` of a `property/atom mol` fix); other keywords are not
    /// imported.
    fn reads_molecules(&self, kw: &[String]) -> Result<bool, Refusal> {
        match kw {
            [] => Ok(false),
            [f, id, n, s] if f == "fix" && n == "NULL" && s == "Molecules" => {
                let known = self
                    .fixes
                    .iter()
                    .any(|x| &x.id == id && x.kind == FixKind::MoleculeIds);
                if !known {
                    return Err(format!("fix `{id}` is not a `property/atom mol` fix").into());
                }
                Ok(true)
            }
            _ => {
                Err("read_data keywords other than `fix ID NULL Molecules` are not imported".into())
            }
        }
    }
}

/// A data file's counts within the import's limits: 1 to
/// [`MAX_ATOM_TYPES`] atom types, at most [`MAX_ATOMS`] atoms.
fn check_counts(path: &std::path::Path, types: usize, atoms: usize) -> Step {
    if types == 0 || types > MAX_ATOM_TYPES {
        return invalid(format!(
            "{}: {types} atom types: the import takes 1 to {MAX_ATOM_TYPES}",
            path.display()
        ));
    }
    if atoms as u64 > MAX_ATOMS {
        return invalid(format!(
            "{}: {atoms} atoms: above the import's limit of {MAX_ATOMS}",
            path.display()
        ));
    }
    Ok(())
}

/// The header of a data file: (atom types, box lo, box hi).
pub(super) fn data_header(text: &str) -> std::result::Result<(usize, [f64; 3], [f64; 3]), String> {
    let (mut types, mut lo, mut hi) = (None, [0.0; 3], [0.0; 3]);
    for l in text.lines().skip(1) {
        let l = l.split('#').next().unwrap_or("").trim();
        let w: Vec<&str> = l.split_whitespace().collect();
        if l == "Atoms" || l == "Molecules" || l == "Velocities" {
            break;
        }
        match w.as_slice() {
            [n, "atom", "types"] => types = n.parse().ok(),
            [a, b, lo_name, _] if lo_name.len() == 3 && lo_name.ends_with("lo") => {
                let k = axis_of(&lo_name[..1])?;
                lo[k] = a.parse().map_err(|_| format!("box bound `{a}`"))?;
                hi[k] = b.parse().map_err(|_| format!("box bound `{b}`"))?;
            }
            _ => {}
        }
    }
    Ok((
        types.ok_or("the data file has no `N atom types` line")?,
        lo,
        hi,
    ))
}

/// The `Velocities` section of a data file (`id vx vy vz`), by atom id.
pub(super) fn velocities(text: &str) -> std::result::Result<BTreeMap<u64, [f64; 3]>, String> {
    let mut out = BTreeMap::new();
    let mut inside = false;
    for (k, l) in text.lines().enumerate().skip(1) {
        let l = l.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        if l.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
            inside = l == "Velocities";
            continue;
        }
        if !inside {
            continue;
        }
        let w: Vec<&str> = l.split_whitespace().collect();
        let v: Option<Vec<f64>> = w.iter().skip(1).map(|x| x.parse().ok()).collect();
        match (w.first().and_then(|i| i.parse::<u64>().ok()), v) {
            (Some(id), Some(v)) if v.len() == 3 => {
                out.insert(id, [v[0], v[1], v[2]]);
            }
            _ => {
                return Err(format!(
                    "data file line {}: a Velocities row is `id vx vy vz`",
                    k + 1
                ))
            }
        }
    }
    Ok(out)
}
