//! Selections of atoms: `group`, `set` and `velocity` (set, ramp), and
//! the type and id ranges they name.

use super::{axis_of, invalid, num, show, units_scale, value, Atom, Deck, Step};

impl Deck {
    /// The atoms a `set`/`velocity`-style selection names: (style, id).
    pub(super) fn select(&self, style: &str, id: &str) -> std::result::Result<Vec<usize>, String> {
        match style {
            "group" => self.group_atoms(id),
            "type" => {
                let (lo, hi) = type_range(id, self.ntypes)?;
                Ok(self.indices(|a| (lo..=hi).contains(&a.atom_type)))
            }
            "atom" => self.of_ids(&[id.to_string()]),
            "region" => {
                let r = self.regions.get(id).ok_or(format!("no region `{id}`"))?;
                Ok(self.indices(|a| r.inside(a.pos)))
            }
            s => Err(format!(
                "set style `{s}`: atom, type, group and region are imported"
            )),
        }
    }

    /// The atoms of any of the types or type ranges `values`, in one pass.
    pub(super) fn of_types(&self, values: &[String]) -> std::result::Result<Vec<usize>, String> {
        let mut wanted = vec![false; self.ntypes + 1];
        let mut marks = vec![0i64; self.ntypes + 2];
        for v in values {
            let (lo, hi) = type_range(v, self.ntypes)?;
            marks[lo] += 1;
            marks[hi + 1] -= 1;
        }
        let mut run = 0;
        for (t, w) in wanted.iter_mut().enumerate() {
            run += marks[t];
            *w = run > 0;
        }
        Ok(self.indices(|a| wanted.get(a.atom_type).copied().unwrap_or(false)))
    }

    /// The atoms whose id is any of the ids or ranges `values`: the ranges
    /// merged, each found by bisection (atoms are in ascending id order:
    /// a data file's are sorted, created atoms take the next id).
    pub(super) fn of_ids(&self, values: &[String]) -> std::result::Result<Vec<usize>, String> {
        let mut ranges: Vec<(u64, u64)> = values
            .iter()
            .map(|v| id_range(v))
            .collect::<std::result::Result<_, _>>()?;
        ranges.sort_unstable();
        let mut out = Vec::new();
        let mut from = 0;
        for (lo, hi) in ranges {
            let a = from.max(self.atoms.partition_point(|x| x.id < lo));
            let b = self.atoms.partition_point(|x| x.id <= hi);
            if b > a {
                out.extend(a..b);
                from = b;
            }
        }
        Ok(out)
    }

    pub(super) fn indices(&self, keep: impl Fn(&Atom) -> bool) -> Vec<usize> {
        (0..self.atoms.len())
            .filter(|&i| keep(&self.atoms[i]))
            .collect()
    }

    /// The atoms of a group (`all` is every atom).
    pub fn group_atoms(&self, name: &str) -> std::result::Result<Vec<usize>, String> {
        if name == "all" {
            return Ok((0..self.atoms.len()).collect());
        }
        self.groups
            .get(name)
            .cloned()
            .ok_or(format!("no group `{name}`"))
    }

    pub(super) fn set(&mut self, w: &[String]) -> Step {
        if w.len() < 5 || !(w.len() - 3).is_multiple_of(2) {
            return Err("expected `set STYLE ID keyword value ...`".into());
        }
        self.visit_all()?;
        let sel = self.select(&w[1], &w[2])?;
        for kv in w[3..].chunks(2) {
            let v = value(kv, 1, &kv[0])?;
            if matches!(kv[0].as_str(), "volume" | "density") && v <= 0.0 {
                let unit = if kv[0] == "volume" {
                    format!("{}^3", self.unit_name(0))
                } else {
                    self.unit_name(2).to_string()
                };
                return invalid(format!("{} {} {unit} must be positive", kv[0], show(v)));
            }
            self.spend(sel.len() as u64)?;
            for &i in &sel {
                match kv[0].as_str() {
                    "volume" => self.atoms[i].volume = v,
                    "density" => self.atoms[i].density = v,
                    k => {
                        return Err(
                            format!("set keyword `{k}`: volume and density are imported").into(),
                        )
                    }
                }
            }
        }
        Ok(())
    }

    pub(super) fn group(&mut self, w: &[String]) -> Step {
        let name = w.get(1).ok_or("the group name is missing")?.clone();
        let style = w.get(2).map(String::as_str).unwrap_or("");
        self.visit_all()?;
        let mut sel: Vec<usize> = match style {
            "region" if w.len() == 4 => self.select("region", &w[3])?,
            "type" | "id" if w.len() > 3 => {
                self.spend(w.len() as u64)?;
                let values: Vec<String> = w[3..].iter().map(|v| v.replace(':', "*")).collect();
                if style == "type" {
                    self.of_types(&values)?
                } else {
                    self.of_ids(&values)?
                }
            }
            _ => {
                return Err(
                    "group STYLE: region, type and id (lists, ranges a:b) are imported".into(),
                )
            }
        };
        if let Some(old) = self.groups.get(&name) {
            sel.extend(old);
        }
        sel.sort_unstable();
        sel.dedup();
        self.groups.insert(name, sel);
        Ok(())
    }

    pub(super) fn velocity(&mut self, w: &[String]) -> Step {
        self.visit_all()?;
        let sel = self.group_atoms(w.get(1).ok_or("the group is missing")?)?;
        match w.get(2).map(String::as_str) {
            Some("set") => {
                let kw = w.get(6..).unwrap_or(&[]);
                let scale = units_scale(self, kw, &["sum"])?;
                let sum = sum_yes(kw)?;
                for k in 0..3 {
                    if w.get(3 + k).map(String::as_str) == Some("NULL") {
                        continue;
                    }
                    let v = num(w, 3 + k, "a velocity")? * scale;
                    for &i in &sel {
                        let old = if sum { self.atoms[i].vel[k] } else { 0.0 };
                        self.atoms[i].vel[k] = old + v;
                    }
                }
                Ok(())
            }
            Some("ramp") => self.ramp(w, &sel),
            _ => Err(
                "velocity set and ramp are imported (create draws LAMMPS's random numbers)".into(),
            ),
        }
    }

    /// `velocity G ramp vdim vlo vhi dim clo chi`: v = vlo + f (vhi − vlo),
    /// f = (x − clo)/(chi − clo) clamped to [0, 1], added to the old
    /// velocity with `sum yes` (LAMMPS src/velocity.cpp, ramp).
    pub(super) fn ramp(&mut self, w: &[String], sel: &[usize]) -> Step {
        if w.len() < 9 {
            return Err("expected `velocity G ramp vdim vlo vhi dim clo chi`".into());
        }
        let scale = units_scale(self, &w[9..], &["sum"])?;
        let sum = sum_yes(&w[9..])?;
        let vdim = match w[3].as_str() {
            "vx" => 0,
            "vy" => 1,
            "vz" => 2,
            s => return Err(format!("`{s}` is not vx, vy or vz").into()),
        };
        let (vlo, vhi) = (num(w, 4, "vlo")? * scale, num(w, 5, "vhi")? * scale);
        let dim = axis_of(&w[6])?;
        let (clo, chi) = (num(w, 7, "clo")? * scale, num(w, 8, "chi")? * scale);
        for &i in sel {
            let f = ((self.atoms[i].pos[dim] - clo) / (chi - clo)).clamp(0.0, 1.0);
            let old = if sum { self.atoms[i].vel[vdim] } else { 0.0 };
            self.atoms[i].vel[vdim] = old + (vlo + f * (vhi - vlo));
        }
        self.notes
            .push(format!("velocity ramp on {} atoms", sel.len()));
        Ok(())
    }
}

/// Whether `velocity`'s keywords say `sum yes` (LAMMPS's default is `no`:
/// the new velocity replaces the old).
fn sum_yes(kw: &[String]) -> std::result::Result<bool, String> {
    let mut sum = false;
    for p in kw.chunks(2).filter(|p| p[0] == "sum") {
        sum = match p.get(1).map(String::as_str) {
            Some("yes") => true,
            Some("no") => false,
            v => return Err(format!("`sum {}`: yes or no", v.unwrap_or(""))),
        };
    }
    Ok(sum)
}

/// `N`, `N*M`, `*`, `N*`, `*M` over 1..=n (LAMMPS's bounds()).
pub(super) fn type_range(s: &str, n: usize) -> std::result::Result<(usize, usize), String> {
    let bad = || format!("`{s}` is not a type or type range of 1..{n}");
    let p = |t: &str, d: usize| {
        if t.is_empty() {
            Ok(d)
        } else {
            t.parse::<usize>().map_err(|_| bad())
        }
    };
    let (lo, hi) = match s.split_once('*') {
        Some((a, b)) => (p(a, 1)?, p(b, n)?),
        None => {
            let v = p(s, 0)?;
            (v, v)
        }
    };
    if lo == 0 || hi > n || lo > hi {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// An atom id or range `a*b` (group id's `a:b` is passed as `a*b`).
pub(super) fn id_range(s: &str) -> std::result::Result<(u64, u64), String> {
    let bad = || format!("`{s}` is not an atom id or range");
    match s.split_once('*') {
        Some((a, b)) => Ok((a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?)),
        None => {
            let v = s.parse().map_err(|_| bad())?;
            Ok((v, v))
        }
    }
}
