//! Time-series plots of a run from its `energy.csv`: energies and the
//! ledger residual, broken bonds and damage, and the boundary forces
//! against time and (for velocity boundaries) against the grip's
//! displacement.

use super::chart::{write_png, Chart, Series};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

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
        let text = crate::input::read_text(path, "energy table", crate::input::MAX_LAMMPS_BYTES)?;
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

/// Writes `energies.png`, `damage.png` and (when the run has boundary
/// forces) `forces.png` for the run in `run_dir` into `out`; `velocities`
/// gives each velocity boundary's velocity (nm/ns), for the force against
/// displacement. Returns the files written.
pub fn plot_run(
    run_dir: &Path,
    out: &Path,
    title: &str,
    velocities: &[(String, [f64; 3])],
) -> Result<Vec<PathBuf>> {
    let t = EnergyTable::read(&run_dir.join("energy.csv"))?;
    let mut written = Vec::new();
    // Energies, and the ledger.
    let e = time_chart(
        &t,
        format!("{title}: energies"),
        "energy (aJ)",
        &[
            ("kinetic", "kinetic"),
            ("strain", "strain"),
            ("contact", "contact"),
            ("vdw", "van der Waals"),
            ("external_work", "external work"),
            ("broken_energy", "carried off by broken bonds"),
            ("total", "total (kinetic + potentials)"),
        ],
    );
    let l = time_chart(
        &t,
        format!("{title}: energy ledger"),
        "energy (aJ)",
        &[
            ("residual", "residual H − H(0)"),
            ("switched_energy", "pair terms switched on at breaks"),
        ],
    );
    let p = out.join("energies.png");
    write_png(&p, &[e, l], 1, (1000, 440))?;
    written.push(p);
    // Broken bonds and damage.
    let b = time_chart(
        &t,
        format!("{title}: broken bonds"),
        "bonds broken",
        &[("broken_bonds", "broken bonds")],
    );
    let d = time_chart(
        &t,
        format!("{title}: damage"),
        "damage (broken fraction)",
        &[
            ("damage_mean", "mean over nodes"),
            ("damage_max", "largest"),
        ],
    );
    let p = out.join("damage.png");
    write_png(&p, &[b, d], 1, (1000, 400))?;
    written.push(p);
    // Boundary forces.
    let bounds = t.boundaries();
    if !bounds.is_empty() {
        let mut charts = Vec::new();
        for name in &bounds {
            charts.extend(force_charts(&t, title, name, velocities));
        }
        let p = out.join("forces.png");
        write_png(&p, &charts, 1, (1000, 400))?;
        written.push(p);
    }
    Ok(written)
}

/// A chart against time of the columns of `t` that it has, each
/// `(column, legend label)` a line.
fn time_chart(t: &EnergyTable, title: String, y_label: &str, cols: &[(&str, &str)]) -> Chart {
    let mut c = Chart::new(title, "time (ns)", y_label);
    for (col, label) in cols {
        if let Some(p) = t.against_time(col) {
            c = c.with(Series::line(*label, p));
        }
    }
    c
}

/// The charts of boundary `name`: its force components against time and,
/// for a velocity boundary (velocity in `velocities`, nm/ns), the force
/// along its velocity against the grip's displacement.
fn force_charts(
    t: &EnergyTable,
    title: &str,
    name: &str,
    velocities: &[(String, [f64; 3])],
) -> Vec<Chart> {
    let time = t.column("time").unwrap_or_default();
    let mut c = Chart::new(
        format!("{title}: force on boundary `{name}`"),
        "time (ns)",
        "force to hold the group (nN)",
    );
    let mut comps = Vec::new();
    for k in ["fx", "fy", "fz"] {
        let v = t.column(&format!("{name}_{k}")).unwrap_or_default();
        c = c.with(Series::line(
            k,
            time.iter().copied().zip(v.iter().copied()).collect(),
        ));
        comps.push(v);
    }
    let mut charts = vec![c];
    let Some((_, vel)) = velocities.iter().find(|(n, _)| n == name) else {
        return charts;
    };
    let speed = (vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]).sqrt();
    if speed > 0.0 {
        // Force along the pull direction against the grip's
        // displacement |v| t (constant velocity).
        let u = [vel[0] / speed, vel[1] / speed, vel[2] / speed];
        let along: Vec<(f64, f64)> = (0..time.len())
            .map(|i| {
                (
                    speed * time[i],
                    u[0] * comps[0][i] + u[1] * comps[1][i] + u[2] * comps[2][i],
                )
            })
            .collect();
        charts.push(
            Chart::new(
                format!("{title}: `{name}` force along its velocity"),
                "grip displacement (nm)",
                "force (nN)",
            )
            .with(Series::line("raw", along.clone()))
            .with(Series::line(
                "moving average (±5 % of the rows)",
                moving_average(&along, (along.len() / 20).max(1)),
            )),
        );
    }
    charts
}

/// A centred moving average of the y values over `w` points each side.
pub fn moving_average(p: &[(f64, f64)], w: usize) -> Vec<(f64, f64)> {
    (0..p.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(w), (i + w + 1).min(p.len()));
            let m = p[a..b].iter().map(|q| q.1).sum::<f64>() / (b - a) as f64;
            (p[i].0, m)
        })
        .collect()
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

    #[test]
    fn moving_average_is_centred() {
        let p = vec![(0.0, 0.0), (1.0, 3.0), (2.0, 0.0)];
        let m = moving_average(&p, 1);
        assert_eq!(m, vec![(0.0, 1.5), (1.0, 1.0), (2.0, 1.5)]);
    }
}
