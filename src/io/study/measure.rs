//! The measured quantities of one run from its load–displacement record
//! (docs/cli.md, "perinet study", has the formulas): `load_steps.csv` of
//! a quasi-static run, or `energy.csv` of an explicit one with the
//! boundary's displacement velocity × time.

use super::spec::MeasureSpec;
use crate::base::error::{Error, Result};
use std::path::Path;

/// A run's load–displacement record along the load axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// The boundary's displacement along the axis per row, nm.
    pub displacement_nm: Vec<f64>,
    /// The reaction along the axis per row, nN: of the moving boundary
    /// (the force it exerts on the body), or the opposite of the
    /// reaction boundary's (`measure.reaction_boundary`).
    pub reaction_nn: Vec<f64>,
    /// Broken bonds at the last row.
    pub broken_bonds: f64,
    /// Bonds of the initial network (`summary.json` `bonds`).
    pub initial_bonds: f64,
}

/// The measured quantities of one run (units as [`quantity_names`] says:
/// GPa with an area, nN without).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantities {
    /// Least-squares slope of stress (or force) against strain over row
    /// 0 and the first `stiffness_points` rows after it.
    pub initial_stiffness: f64,
    /// The largest stress (or force).
    pub peak: f64,
    /// The strain of the first row at the peak.
    pub strain_at_peak: f64,
    /// Trapezoidal ∫ F du to the failure point, aJ.
    pub work_to_failure_aj: f64,
    /// Broken bonds at the end over initial bonds.
    pub broken_fraction: f64,
}

impl Quantities {
    /// The quantities in [`quantity_names`]' order.
    pub fn values(&self) -> [f64; 5] {
        [
            self.initial_stiffness,
            self.peak,
            self.strain_at_peak,
            self.work_to_failure_aj,
            self.broken_fraction,
        ]
    }
}

/// The column names of the quantities, with their units: stress in GPa
/// (nN/nm²) with an area, force in nN without.
pub fn quantity_names(m: &MeasureSpec) -> [&'static str; 5] {
    if m.area_nm2.is_some() {
        [
            "initial_stiffness_gpa",
            "peak_stress_gpa",
            "strain_at_peak",
            "work_to_failure_aj",
            "broken_fraction",
        ]
    } else {
        [
            "initial_stiffness_nn",
            "peak_force_nn",
            "strain_at_peak",
            "work_to_failure_aj",
            "broken_fraction",
        ]
    }
}

/// The quantities of `c` by `m`'s definitions, refusing a record that
/// cannot give them (too few rows, a value not finite, a boundary that
/// does not move, no bonds), naming `origin`.
pub fn measure(c: &Curve, m: &MeasureSpec, origin: &str) -> Result<Quantities> {
    let s = check_curve(c, m, origin)?;
    let n = c.displacement_nm.len();
    let area = m.area_nm2.unwrap_or(1.0);
    let strain: Vec<f64> = c
        .displacement_nm
        .iter()
        .map(|u| s * u / m.gauge_length_nm)
        .collect();
    let stress: Vec<f64> = c.reaction_nn.iter().map(|f| s * f / area).collect();
    let k = m.stiffness_points;
    let initial_stiffness = slope(&strain[..=k], &stress[..=k]).ok_or_else(|| {
        Error::invalid(
            origin,
            format!("{:?}", &strain[..=k]),
            "the strains of row 0 and the first rows after it are all equal: no initial slope",
        )
    })?;
    let p = (0..n).fold(0, |b, i| if stress[i] > stress[b] { i } else { b });
    let end = if m.failure_fraction > 0.0 {
        (p + 1..n)
            .find(|&i| stress[i] < m.failure_fraction * stress[p])
            .unwrap_or(n - 1)
    } else {
        n - 1
    };
    // Trapezoidal rule: W = Σ ½ (F_{i−1} + F_i)(u_i − u_{i−1}), aJ = nN·nm.
    let work: f64 = (1..=end)
        .map(|i| {
            let f = s * 0.5 * (c.reaction_nn[i - 1] + c.reaction_nn[i]);
            f * s * (c.displacement_nm[i] - c.displacement_nm[i - 1])
        })
        .sum();
    Ok(Quantities {
        initial_stiffness,
        peak: stress[p],
        strain_at_peak: strain[p],
        work_to_failure_aj: work,
        broken_fraction: c.broken_bonds / c.initial_bonds,
    })
}

/// Checks that `c` can be measured (rows enough, every value finite,
/// bonds, a boundary that moved) and returns s, the sign of the last
/// displacement: tension is the direction the boundary moves in.
fn check_curve(c: &Curve, m: &MeasureSpec, origin: &str) -> Result<f64> {
    let n = c.displacement_nm.len();
    let need = m.stiffness_points + 1;
    if n < need || c.reaction_nn.len() != n {
        return Err(Error::invalid(
            origin,
            format!("{n} rows"),
            format!("the measured quantities need at least {need} rows (row 0 and measure.stiffness_points = {} after it)", m.stiffness_points),
        ));
    }
    let all = c.displacement_nm.iter().chain(&c.reaction_nn);
    if let Some(v) = all
        .chain([&c.broken_bonds, &c.initial_bonds])
        .find(|v| !v.is_finite())
    {
        return Err(Error::invalid(
            origin,
            v,
            "a displacement, reaction or bond count is not a finite number",
        ));
    }
    if c.initial_bonds <= 0.0 {
        return Err(Error::invalid(
            origin,
            c.initial_bonds,
            "the initial network has no bonds",
        ));
    }
    let last = c.displacement_nm[n - 1];
    if last == 0.0 {
        return Err(Error::invalid(
            origin,
            0,
            format!(
                "the boundary `{}` has not moved along {} at the last row",
                m.boundary,
                m.axis.letter()
            ),
        ));
    }
    Ok(last.signum())
}

/// The least-squares slope of y on x (with an intercept):
/// Σ (x − x̄)(y − ȳ) / Σ (x − x̄)²; `None` when every x is the same.
pub fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A CSV table of numbers read back: its header and rows, every value a
/// finite number, every row as long as the header, at least one row.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn parse(path: &Path, text: &str) -> Result<Table> {
        let at = |line: usize| format!("{}: line {line}", path.display());
        let mut lines = text.lines();
        let head = lines
            .next()
            .ok_or_else(|| Error::invalid(path.display().to_string(), "", "empty file"))?;
        let names: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (k, l) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let row = l
                .split(',')
                .map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| {
                    Error::invalid(
                        at(k + 2),
                        crate::base::error::echo(l),
                        "a value is not a finite number",
                    )
                })?;
            if row.len() != names.len() {
                return Err(Error::invalid(
                    at(k + 2),
                    row.len(),
                    format!("values; the header has {}", names.len()),
                ));
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(Error::invalid(
                path.display().to_string(),
                "no rows",
                "a run's table needs its rows",
            ));
        }
        Ok(Table { names, rows })
    }

    fn column(&self, path: &Path, name: &str) -> Result<Vec<f64>> {
        let k =
            self.names.iter().position(|n| n == name).ok_or_else(|| {
                Error::invalid(path.display().to_string(), name, "no such column")
            })?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// The curve of a run's table text (read from `path`): the displacement
/// from `displacement` (given the table), the reaction column
/// `BOUNDARY_f{axis}` (of `measure.reaction_boundary`, its sign turned,
/// when that is another boundary), the last `broken_bonds`.
fn curve_of(
    path: &Path,
    text: &str,
    m: &MeasureSpec,
    initial_bonds: f64,
    displacement: impl FnOnce(&Table) -> Result<Vec<f64>>,
) -> Result<Curve> {
    let t = Table::parse(path, text)?;
    let broken = t.column(path, "broken_bonds")?;
    let (name, sign) = match &m.reaction_boundary {
        Some(r) if *r != m.boundary => (r, -1.0),
        _ => (&m.boundary, 1.0),
    };
    let reaction = t.column(path, &format!("{name}_f{}", m.axis.letter()))?;
    Ok(Curve {
        displacement_nm: displacement(&t)?,
        reaction_nn: reaction.iter().map(|f| sign * f).collect(),
        broken_bonds: broken[broken.len() - 1],
        initial_bonds,
    })
}

/// The curve of a quasi-static run's `load_steps.csv` text (read from
/// `path`): the columns `BOUNDARY_u{axis}`, `BOUNDARY_f{axis}` and the
/// last `broken_bonds`; `initial_bonds` from its summary.
pub fn curve_of_load_steps(
    path: &Path,
    text: &str,
    m: &MeasureSpec,
    initial_bonds: f64,
) -> Result<Curve> {
    let u = format!("{}_u{}", m.boundary, m.axis.letter());
    curve_of(path, text, m, initial_bonds, |t| t.column(path, &u))
}

/// The curve of an explicit run's `energy.csv` text (read from `path`):
/// displacement = `velocity_nm_per_ns` × `time`, the reaction column
/// `BOUNDARY_f{axis}`, the last `broken_bonds`.
pub fn curve_of_energy(
    path: &Path,
    text: &str,
    m: &MeasureSpec,
    velocity_nm_per_ns: f64,
    initial_bonds: f64,
) -> Result<Curve> {
    curve_of(path, text, m, initial_bonds, |t| {
        let time = t.column(path, "time")?;
        Ok(time.iter().map(|t| velocity_nm_per_ns * t).collect())
    })
}
