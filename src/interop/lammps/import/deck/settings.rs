//! The interaction and the run: `pair_coeff`, `fix`, `variable`, `dump`,
//! `neigh_modify` and `run`.

use super::super::expr;
use super::groups::type_range;
use super::{
    int, invalid, num, show, units_scale, value, Deck, Fix, FixKind, IndentFix, PairCoeff, Refusal,
    Step,
};

impl Deck {
    pub(super) fn pair_coeff(&mut self, w: &[String], line: usize) -> Step {
        if !self.pair_pmb {
            return Err("pair_coeff before pair_style peri/pmb".into());
        }
        if w.len() != 7 {
            return Err("peri/pmb takes `pair_coeff I J c delta s00 alpha`".into());
        }
        let pc = PairCoeff {
            c: value(w, 3, "c")?,
            delta: value(w, 4, "delta")?,
            s00: value(w, 5, "s00")?,
            alpha: value(w, 6, "alpha")?,
            line,
        };
        if !(pc.c > 0.0 && pc.delta > 0.0 && pc.s00 >= 0.0) {
            return invalid(format!(
                "c = {} {} and delta = {} {} must be positive, s00 = {} zero or positive",
                show(pc.c),
                self.unit_name(3),
                show(pc.delta),
                self.unit_name(0),
                show(pc.s00)
            ));
        }
        let (ilo, ihi) = type_range(&w[1], self.ntypes)?;
        let (jlo, jhi) = type_range(&w[2], self.ntypes)?;
        self.spend(((ihi - ilo + 1) * (jhi - jlo + 1)) as u64)?;
        let mut count = 0;
        for i in ilo..=ihi {
            for j in jlo.max(i)..=jhi {
                self.coeffs.insert((i, j), pc);
                count += 1;
            }
        }
        if count == 0 {
            return Err("sets no type pair".into());
        }
        Ok(())
    }

    pub(super) fn fix(&mut self, w: &[String], line: usize) -> Step {
        if w.len() < 4 {
            return Err("expected `fix ID GROUP style ...`".into());
        }
        self.visit_all()?;
        self.group_atoms(&w[2])?;
        let kind = match w[3].as_str() {
            "nve" if w.len() == 4 && w[2] == "all" => FixKind::Nve,
            "nve" => return Err("fix nve on a group other than all is not imported".into()),
            "setforce" => {
                let zero = w.len() == 7 && w[4..7].iter().all(|v| v.parse::<f64>() == Ok(0.0));
                if !zero {
                    return Err("only `setforce 0 0 0` is imported (a held group)".into());
                }
                FixKind::SetForce
            }
            "indent" => FixKind::Indent(self.indent(w)?),
            "property/atom" if w[2] == "all" && w.get(4).map(String::as_str) == Some("mol") => {
                FixKind::MoleculeIds
            }
            s => return Err(format!("fix style `{s}` is not imported (nve, setforce 0 0 0, indent, property/atom mol are)").into()),
        };
        self.fixes.push(Fix {
            line,
            id: w[1].clone(),
            group: w[2].clone(),
            kind,
        });
        Ok(())
    }

    pub(super) fn indent(&self, w: &[String]) -> std::result::Result<IndentFix, String> {
        let k = num(w, 4, "K")?;
        let style = w.get(5).ok_or("the indenter style is missing")?.clone();
        let n = match style.as_str() {
            "sphere" | "cylinder" => 4,
            "plane" => 3,
            s => {
                return Err(format!(
                    "indenter `{s}`: sphere, cylinder and plane are imported"
                ))
            }
        };
        let args: Vec<String> = w.get(6..6 + n).ok_or("too few indenter values")?.to_vec();
        let kw = &w[6 + n..];
        let scale = units_scale(self, kw, &["side"])?;
        let inside = kw.windows(2).any(|p| p[0] == "side" && p[1] == "in");
        Ok(IndentFix {
            k,
            style,
            args,
            inside,
            scale,
        })
    }

    pub(super) fn variable(&mut self, w: &[String]) -> Step {
        let name = w.get(1).ok_or("the variable name is missing")?.clone();
        match w.get(2).map(String::as_str) {
            Some("equal") => {
                let f = w[3..].join(" ");
                let constant = expr::eval(&f, expr::At { step: 0.0, dt: 0.0 }, &self.equal_vars);
                if let Ok(v) = expr::eval(&f, expr::At { step: 1.0, dt: 1.0 }, &self.equal_vars) {
                    if constant == Ok(v) {
                        self.text_vars.insert(name.clone(), format!("{v}"));
                    }
                }
                self.equal_vars.insert(name, f);
                Ok(())
            }
            Some("index") | Some("string") if w.len() >= 4 => {
                self.text_vars.entry(name).or_insert_with(|| w[3].clone());
                Ok(())
            }
            Some("atom") => {
                self.notes.push(format!(
                    "atom-style variable `{name}` ignored (used by computes only)"
                ));
                Ok(())
            }
            _ => {
                Err("variable styles equal, index, string (and atom, ignored) are imported".into())
            }
        }
    }

    pub(super) fn neigh_modify(&mut self, w: &[String]) -> Step {
        let mut k = 1;
        while k < w.len() {
            match (w[k].as_str(), w.get(k + 1).map(String::as_str), w.get(k + 2).map(String::as_str)) {
                ("exclude", Some("none"), _) => {
                    (self.exclude_inter, self.exclude_intra) = (false, false);
                    k += 2;
                }
                ("exclude", Some("molecule/inter"), Some("all")) => {
                    self.exclude_inter = true;
                    k += 3;
                }
                ("exclude", Some("molecule/intra"), Some("all")) => {
                    self.exclude_intra = true;
                    k += 3;
                }
                ("exclude", _, _) => return Err("neigh_modify exclude: none, molecule/inter all and molecule/intra all are imported".into()),
                ("every" | "delay" | "check" | "one" | "page" | "binsize", Some(_), _) => k += 2,
                (o, _, _) => return Err(format!("neigh_modify `{o}` is not imported").into()),
            }
        }
        Ok(())
    }

    pub(super) fn run_cmd(&mut self, w: &[String], line: usize) -> Step {
        if w.len() != 2 {
            return Err("run keywords are not imported".into());
        }
        let n = int(w, 1, "the number of steps").map_err(Refusal::Invalid)?;
        if n > i64::MAX as u64 {
            return invalid(format!(
                "{n} steps: LAMMPS runs at most {} (a 64-bit signed step)",
                i64::MAX
            ));
        }
        if self.bonds_within_molecules.is_none() {
            self.bonds_within_molecules = Some(self.exclude_inter);
        }
        if n > 0 {
            self.run = Some((n, line));
        }
        Ok(())
    }
}
