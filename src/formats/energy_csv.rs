//! `energy.csv`, a run's energy ledger: a header line of column names
//! ([`header`]), then one row a line ([`row`]), comma-separated, floats in
//! shortest round-trip form (so that a reader gets the writer's values bit
//! for bit). Read as a table by name ([`EnergyTable`]) or, for the
//! ledger's extremes on resume, row by row ([`ledger_rows`]).

use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use std::path::Path;

/// The header line of `energy.csv` (with its newline): `step,time,kinetic,
/// strain`, a column for each pair term (`terms`), the ledger's columns,
/// the damage counters, then `<name>_fx,_fy,_fz` for each boundary.
pub fn header<'a>(
    terms: impl IntoIterator<Item = &'a str>,
    boundaries: impl IntoIterator<Item = &'a str>,
) -> String {
    let mut h = String::from("step,time,kinetic,strain");
    for t in terms {
        h.push(',');
        h.push_str(t);
    }
    h.push_str(",total,external_work,broken_energy,critical_energy,switched_energy,residual,dt");
    h.push_str(",broken_bonds,damage_max,damage_mean,damaged_nodes");
    for c in boundaries {
        for ax in ["x", "y", "z"] {
            h.push_str(&format!(",{c}_f{ax}"));
        }
    }
    h.push('\n');
    h
}

/// The values of one row, in [`header`]'s column order (energies aJ, time
/// ns, forces nN).
#[derive(Clone, Copy, Debug)]
pub struct EnergyRow<'a> {
    /// Step.
    pub step: u64,
    /// Time, ns.
    pub time: f64,
    /// Kinetic energy.
    pub kinetic: f64,
    /// Bond strain energy.
    pub strain: f64,
    /// The pair terms' energies (name, value), one a term column.
    pub terms: &'a [(&'a str, f64)],
    /// Total energy.
    pub total: f64,
    /// External work.
    pub external_work: f64,
    /// Energy carried off by broken bonds.
    pub broken_energy: f64,
    /// Energy the broken bonds would carry off breaking exactly at s0.
    pub critical_energy: f64,
    /// Energy pair terms gained when they switched on.
    pub switched_energy: f64,
    /// The ledger's drift.
    pub residual: f64,
    /// Time step, ns.
    pub dt: f64,
    /// Broken bonds.
    pub broken_bonds: usize,
    /// Largest node damage.
    pub damage_max: f64,
    /// Mean node damage.
    pub damage_mean: f64,
    /// Nodes with damage above zero.
    pub damaged_nodes: usize,
    /// Reaction force on each boundary, one a boundary column triple.
    pub reactions: &'a [Vec3],
}

/// One row of `energy.csv` (with its newline; shortest round-trip floats).
pub fn row(e: &EnergyRow) -> String {
    let mut r = format!("{},{},{},{}", e.step, e.time, e.kinetic, e.strain);
    for (_, v) in e.terms {
        r.push_str(&format!(",{v}"));
    }
    r.push_str(&format!(
        ",{},{},{},{},{},{},{}",
        e.total,
        e.external_work,
        e.broken_energy,
        e.critical_energy,
        e.switched_energy,
        e.residual,
        e.dt
    ));
    r.push_str(&format!(
        ",{},{},{},{}",
        e.broken_bonds, e.damage_max, e.damage_mean, e.damaged_nodes
    ));
    for f in e.reactions {
        r.push_str(&format!(",{},{},{}", f.x, f.y, f.z));
    }
    r.push('\n');
    r
}

/// The columns of an `energy.csv`, by name.
#[derive(Clone, Debug, Default)]
pub struct EnergyTable {
    /// Column names in file order.
    pub names: Vec<String>,
    /// Rows of values (one per energy row of the run).
    pub rows: Vec<Vec<f64>>,
}

impl EnergyTable {
    /// Reads `energy.csv`: every value must be a finite number.
    pub fn read(path: &Path) -> Result<EnergyTable> {
        let text = crate::base::bounded::read_text(
            path,
            "energy table",
            crate::base::bounded::MAX_LAMMPS_BYTES,
        )?;
        EnergyTable::parse(path, &text)
    }

    /// Parses the text of an `energy.csv` (`path` is for messages).
    pub fn parse(path: &Path, text: &str) -> Result<EnergyTable> {
        let mut lines = text.lines();
        let head = lines
            .next()
            .ok_or_else(|| Error::invalid(path.display().to_string(), "", "empty energy table"))?;
        let names: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        if !names.iter().any(|n| n == "time") {
            return Err(Error::invalid(
                format!("{}: line 1", path.display()),
                head,
                "no `time` column",
            ));
        }
        let mut rows = Vec::new();
        for (k, l) in lines.enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            let row: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| {
                    Error::invalid(
                        format!("{}: line {}", path.display(), k + 2),
                        l,
                        "a value is not a finite number",
                    )
                })?;
            if row.len() != names.len() {
                return Err(Error::invalid(
                    format!("{}: line {}", path.display(), k + 2),
                    row.len(),
                    format!("{} columns, the header has {}", row.len(), names.len()),
                ));
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(Error::invalid(path.display().to_string(), "", "no rows"));
        }
        Ok(EnergyTable { names, rows })
    }

    /// The column called `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// (time, column) points of `name`.
    pub fn against_time(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let t = self.column("time")?;
        Some(t.into_iter().zip(self.column(name)?).collect())
    }

    /// The boundaries with force columns (`<name>_fx`, `_fy`, `_fz`).
    pub fn boundaries(&self) -> Vec<String> {
        self.names
            .iter()
            .filter_map(|n| n.strip_suffix("_fx"))
            .filter(|b| {
                self.names.iter().any(|n| *n == format!("{b}_fy"))
                    && self.names.iter().any(|n| *n == format!("{b}_fz"))
            })
            .map(str::to_string)
            .collect()
    }
}

/// Visits the rows in the first `len` bytes of the `energy.csv` at `path`
/// (the rows a checkpoint vouches for): `each(step, kinetic, residual)`
/// in file order. Refuses a header without those columns, or a row
/// without their values, naming the file.
pub fn ledger_rows(path: &Path, len: u64, mut each: impl FnMut(u64, f64, f64)) -> Result<()> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let upto = usize::try_from(len).unwrap_or(usize::MAX).min(bytes.len());
    let text = String::from_utf8_lossy(&bytes[..upto]);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(ks), Some(kk), Some(kr)) = (col("step"), col("kinetic"), col("residual")) else {
        return Err(Error::Read {
            path: path.to_path_buf(),
            message: "no step, kinetic and residual columns in its header".into(),
        });
    };
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok());
        let (Some(step), Some(kin), Some(res)) = (
            f.get(ks).and_then(|v| v.parse::<u64>().ok()),
            num(kk),
            num(kr),
        ) else {
            return Err(Error::Read {
                path: path.to_path_buf(),
                message: format!("row {} has no step, kinetic or residual value", k + 1),
            });
        };
        each(step, kin, res);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn parses_and_refuses() {
        let ok = "step,time,kinetic,grip_fx,grip_fy,grip_fz\n0,0,0,0,0,0\n1,0.1,2,1,0,3\n";
        let t = EnergyTable::parse(Path::new("e.csv"), ok).unwrap();
        assert_eq!(t.column("kinetic").unwrap(), vec![0.0, 2.0]);
        assert_eq!(t.boundaries(), vec!["grip".to_string()]);
        for bad in [
            "",
            "step,kinetic\n0,1\n",
            "step,time\n0,nan\n",
            "step,time\n0\n",
            "step,time\n",
        ] {
            assert!(
                EnergyTable::parse(Path::new("e.csv"), bad).is_err(),
                "{bad:?}"
            );
        }
    }
}
