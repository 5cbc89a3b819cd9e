//! Atoms: `create_atoms` (single, and a lattice filling the box or a
//! region, id for id in LAMMPS's order) and `read_data` (a peri data
//! file, its header and velocities), both counted against the import's
//! limits.

use super::{
    axis_of, extent, int, invalid, num, show, Atom, Deck, FixKind, Refusal, Region, Step,
    MAX_ATOMS, MAX_ATOM_TYPES, MAX_WORK,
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

    /// `create_atoms TYPE box|region ID|single x y z [basis M T] [units
    /// box|lattice]` (LAMMPS src/create_atoms.cpp); the other styles and
    /// keywords are refused by name.
    pub(super) fn create_atoms(&mut self, w: &[String]) -> Step {
        if self.sim_box.is_none() {
            return Err("create_atoms before the box exists (create_box or read_data)".into());
        }
        let t = self.atom_type(w, 1)?;
        let (region, rest) = match w.get(2).map(String::as_str) {
            Some("single") => (None, 6),
            Some("box") => (None, 3),
            Some("region") => {
                let id = w.get(3).ok_or("the region id is missing")?;
                let r = self
                    .regions
                    .get(id)
                    .ok_or_else(|| Refusal::Invalid(format!("no region `{id}`")))?;
                (Some(r.clone()), 4)
            }
            Some(s @ ("random" | "mesh")) => {
                return Err(format!("create_atoms {s}: box, region and single are imported").into())
            }
            s => return invalid(format!("create_atoms style `{}`", s.unwrap_or(""))),
        };
        if w.len() < rest {
            return invalid("create_atoms single needs x y z".into());
        }
        let (types, lattice_units) = self.create_keywords(w, rest, t)?;
        if w[2] == "single" {
            let s = if lattice_units {
                self.lattice_spec.spacing
            } else {
                [1.0; 3]
            };
            let x = [
                num(w, 3, "x")? * s[0],
                num(w, 4, "y")? * s[1],
                num(w, 5, "z")? * s[2],
            ];
            if !self.in_box(x) {
                return invalid(format!("{x:?} is outside the box"));
            }
            return self.add_atom(t, x);
        }
        if types.is_empty() {
            return invalid(
                "create_atoms box/region with lattice none (LAMMPS refuses it too: no basis atoms)"
                    .into(),
            );
        }
        self.fill_lattice(&types, region.as_ref())
    }

    /// The keywords of create_atoms from word `rest`: the type of each
    /// basis atom (`basis M T`, else `t`) and whether numbers are in
    /// lattice units (`units lattice`, the default).
    fn create_keywords(
        &self,
        w: &[String],
        rest: usize,
        t: usize,
    ) -> std::result::Result<(Vec<usize>, bool), Refusal> {
        let mut types = vec![t; self.lattice_spec.basis.len()];
        let mut lattice_units = true;
        let mut k = rest;
        while k < w.len() {
            match (w[k].as_str(), w.get(k + 1).map(String::as_str)) {
                ("units", Some("box")) => lattice_units = false,
                ("units", Some("lattice")) => lattice_units = true,
                ("basis", Some(m)) => {
                    let m: usize = m
                        .parse()
                        .map_err(|_| Refusal::Invalid(format!("basis atom `{m}`")))?;
                    if m == 0 || m > types.len() {
                        return invalid(format!(
                            "basis atom {m} is not one of the lattice's 1..{}",
                            types.len()
                        ));
                    }
                    types[m - 1] = self.atom_type(w, k + 2)?;
                    k += 1;
                }
                (key, _) => {
                    return Err(format!(
                        "create_atoms keyword `{key}` is not imported (units and basis are)"
                    )
                    .into())
                }
            }
            k += 2;
        }
        Ok((types, lattice_units))
    }

    /// Word `k` as an atom type of the box.
    fn atom_type(&self, w: &[String], k: usize) -> std::result::Result<usize, Refusal> {
        let t = int(w, k, "the atom type").map_err(Refusal::Invalid)? as usize;
        if t == 0 || t > self.ntypes {
            return invalid(format!(
                "atom type {t} is not one of the box's 1..{}",
                self.ntypes
            ));
        }
        Ok(t)
    }

    /// The lattice index bounds create_atoms loops over (src/create_atoms.cpp
    /// add_lattice): the box narrowed to the region's extent, its 8
    /// corners in lattice coordinates, truncated, one cell more each side
    /// (two below a negative minimum).
    /// Returns the index bounds and the narrowed box.
    fn loop_bounds(&self, blo: [f64; 3], bhi: [f64; 3], region: Option<&Region>) -> [[f64; 3]; 4] {
        let (mut lo, mut hi) = (blo, bhi);
        if let Some((rl, rh)) = region.and_then(Region::extent) {
            for k in 0..3 {
                if rl[k] > lo[k] {
                    lo[k] = rl[k].min(hi[k]);
                }
                if rh[k] < hi[k] {
                    hi[k] = rh[k].max(lo[k]);
                }
            }
        }
        let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for c in 0..8 {
            let p = [
                if c & 1 == 0 { lo[0] } else { hi[0] },
                if c & 2 == 0 { lo[1] } else { hi[1] },
                if c & 4 == 0 { lo[2] } else { hi[2] },
            ];
            let q = self.lattice_spec.box2lattice(p);
            for k in 0..3 {
                min[k] = min[k].min(q[k]);
                max[k] = max[k].max(q[k]);
            }
        }
        let mut ilo = [0.0; 3];
        let mut ihi = [0.0; 3];
        for k in 0..3 {
            ilo[k] = min[k].trunc() - 1.0 - if min[k] < 0.0 { 1.0 } else { 0.0 };
            ihi[k] = max[k].trunc() + 1.0;
        }
        [ilo, ihi, lo, hi]
    }

    /// The lattice points inside the box (lo ≤ x < hi, src/create_atoms.cpp)
    /// and the region, in LAMMPS's order: k, then j, then i, then the
    /// basis atoms, each of its type in `types`. The points to try
    /// (index ranges × basis atoms) are counted first and refused above
    /// [`MAX_ATOMS`], naming the count.
    pub(super) fn fill_lattice(&mut self, types: &[usize], region: Option<&Region>) -> Step {
        let Some((blo, bhi)) = self.sim_box else {
            return invalid("create_atoms before the box exists (create_box or read_data)".into());
        };
        let [ilo, ihi, lo, hi] = self.loop_bounds(blo, bhi, region);
        let span = |k: usize| (ihi[k] - ilo[k] + 1.0).max(0.0);
        let points = span(0) * span(1) * span(2) * types.len() as f64;
        // Lattice indices are i64 and i + basis exact: within ±2^53.
        let indexable = (0..3).all(|k| ilo[k].abs() < 9.0e15 && ihi[k].abs() < 9.0e15);
        if !indexable || points.is_nan() || points > MAX_ATOMS as f64 {
            let l = &self.lattice_spec;
            let spacing = if l.isotropic() {
                format!("spacing {}", show(l.spacing[0]))
            } else {
                format!("spacings {}", l.spacing.map(show).join(" "))
            };
            return invalid(format!(
                "about {points:.3e} lattice points to try ({spacing} over {}): above the import's limit of {MAX_ATOMS} atoms",
                extent(lo, hi)
            ));
        }
        self.spend(points as u64)?;
        let basis = self.lattice_spec.basis.clone();
        let range = |k: usize| (ilo[k] as i64)..=(ihi[k] as i64);
        for k in range(2) {
            for j in range(1) {
                for i in range(0) {
                    for (m, b) in basis.iter().enumerate() {
                        let p = [i as f64 + b[0], j as f64 + b[1], k as f64 + b[2]];
                        let x = self.lattice_spec.lattice2box(p);
                        if region.is_none_or(|r| r.inside(x)) && self.in_box(x) {
                            self.add_atom(types[m], x)?;
                        }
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
