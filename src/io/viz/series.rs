//! Time-series plots of a run from its `energy.csv`: energies and the
//! ledger residual, broken bonds and damage, and the boundary forces
//! against time and (for velocity boundaries) against the grip's
//! displacement.

use super::chart::{write_png, Chart, Series};
use crate::base::error::Result;
pub use crate::formats::energy_csv::EnergyTable;
use std::path::{Path, PathBuf};

/// The energies' chart and the ledger's.
fn energy_charts(t: &EnergyTable, title: &str) -> [Chart; 2] {
    let e = time_chart(
        t,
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
        t,
        format!("{title}: energy ledger"),
        "energy (aJ)",
        &[
            ("residual", "residual H − H(0)"),
            ("switched_energy", "pair terms switched on at breaks"),
        ],
    );
    [e, l]
}

/// The broken bonds' chart and the damage's.
fn damage_charts(t: &EnergyTable, title: &str) -> [Chart; 2] {
    let b = time_chart(
        t,
        format!("{title}: broken bonds"),
        "bonds broken",
        &[("broken_bonds", "broken bonds")],
    );
    let d = time_chart(
        t,
        format!("{title}: damage"),
        "damage (broken fraction)",
        &[
            ("damage_mean", "mean over nodes"),
            ("damage_max", "largest"),
        ],
    );
    [b, d]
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
    let p = out.join("energies.png");
    write_png(&p, &energy_charts(&t, title), 1, (1000, 440))?;
    written.push(p);
    let p = out.join("damage.png");
    write_png(&p, &damage_charts(&t, title), 1, (1000, 400))?;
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
    fn moving_average_is_centred() {
        let p = vec![(0.0, 0.0), (1.0, 3.0), (2.0, 0.0)];
        let m = moving_average(&p, 1);
        assert_eq!(m, vec![(0.0, 1.5), (1.0, 1.0), (2.0, 1.5)]);
    }
}
