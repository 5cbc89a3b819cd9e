//! What the deck writes: `compute ID all damage/atom`, `dump ID G custom
//! N FILE columns...` and its `dump_modify`, kept so that perinet's run
//! writes the same dump (file name, interval, columns).

use super::{int, Deck, Step};

/// The first `dump ... custom` of a deck.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpSpec {
    /// Dump id.
    pub id: String,
    /// Steps between frames.
    pub every: u64,
    /// File name, as written (a plain name).
    pub file: String,
    /// Columns, in the deck's order.
    pub columns: Vec<String>,
    /// Line of the dump.
    pub line: usize,
    /// `dump_modify ID units yes`: the first frame names the unit system
    /// (`run.dump_units_header`).
    pub units_header: bool,
}

/// Per-atom columns of `dump custom` that perinet writes (LAMMPS
/// src/dump_custom.cpp names them so); a `c_ID` column must name a
/// `compute ID all damage/atom`.
pub const DUMP_COLUMNS: [&str; 12] = [
    "id", "type", "mol", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz",
];

impl Deck {
    /// `compute ID all damage/atom` is kept (its id names the damage
    /// column); other computes change nothing perinet runs and are noted.
    pub(super) fn compute(&mut self, w: &[String]) -> Step {
        if w.len() < 4 {
            return Err("expected `compute ID GROUP style ...`".into());
        }
        if w[3] == "damage/atom" {
            if w[2] != "all" || w.len() != 4 {
                return Err("only `compute ID all damage/atom` is imported".into());
            }
            self.damage_computes.push(w[1].clone());
            return Ok(());
        }
        self.notes.push(format!(
            "`{}` ignored: a compute (perinet's outputs give damage and energies)",
            w.join(" ")
        ));
        Ok(())
    }

    /// `dump ID GROUP custom N FILE columns...`: the first sets perinet's
    /// dump; a later one is noted.
    pub(super) fn dump(&mut self, w: &[String], line: usize) -> Step {
        if w.len() < 6 {
            return Err("expected `dump ID GROUP style N FILE ...`".into());
        }
        if w[3] != "custom" {
            return Err(format!(
                "dump style `{}`: perinet writes `custom` dumps (id, type, x, v, f, damage)",
                w[3]
            )
            .into());
        }
        if w[2] != "all" {
            return Err("a dump of a group other than all is not imported".into());
        }
        let every = int(w, 4, "the dump interval")?;
        let file = w[5].clone();
        if file.is_empty() || file.contains(['/', '\\', '*', '%']) || file == "." || file == ".." {
            return Err(format!(
                "dump file `{file}`: a plain file name is imported (no directory, no `*` or `%` of a file per frame or rank)"
            )
            .into());
        }
        let columns = w[6..].to_vec();
        if columns.is_empty() {
            return Err("a custom dump without columns".into());
        }
        for c in &columns {
            if !DUMP_COLUMNS.contains(&c.as_str()) && !c.starts_with("c_") {
                return Err(format!(
                    "dump column `{c}`: perinet writes {} and c_ID of a compute damage/atom",
                    DUMP_COLUMNS.join(" ")
                )
                .into());
            }
        }
        if self.dump.is_some() {
            self.notes.push(format!(
                "dump `{}` (line {line}): only the first dump is written by perinet",
                w[1]
            ));
            return Ok(());
        }
        self.dump_every = Some(every);
        self.dump = Some(DumpSpec {
            id: w[1].clone(),
            every,
            file,
            columns,
            line,
            units_header: false,
        });
        Ok(())
    }

    /// `dump_modify ID` with `sort id`, `format float F` (perinet writes
    /// shortest round-trip numbers), `format line|int|N F`, `time yes|no`,
    /// `units yes|no`; anything else is refused.
    pub(super) fn dump_modify(&mut self, w: &[String]) -> Step {
        let id = w.get(1).ok_or("the dump id is missing")?;
        if self.dump.as_ref().is_some_and(|d| &d.id != id) {
            self.notes
                .push(format!("`{}` ignored: not perinet's dump", w.join(" ")));
            return Ok(());
        }
        let mut k = 2;
        while k < w.len() {
            let arg = |n: usize| w.get(k + n).map(String::as_str);
            k += match (w[k].as_str(), arg(1)) {
                ("sort", Some("id")) => 2,
                ("format", Some("float" | "int" | "line")) if arg(2).is_some() => 3,
                ("format", Some("none")) => 2,
                ("units", Some(yn @ ("yes" | "no"))) => {
                    if let Some(d) = self.dump.as_mut() {
                        d.units_header = yn == "yes";
                    }
                    2
                }
                ("time", Some("yes" | "no")) => 2,
                (kw, v) => {
                    return Err(format!(
                        "dump_modify `{kw} {}`: sort id, format, time yes|no and units yes|no are imported",
                        v.unwrap_or("")
                    )
                    .into())
                }
            };
        }
        self.notes.push(format!(
            "`{}`: perinet's dump is sorted by id with shortest round-trip numbers",
            w.join(" ")
        ));
        Ok(())
    }
}
