//! The typed result of a verification case (a LAMMPS comparison or an
//! analytical check), shared by [`crate::verify::analytic`], which computes the
//! analytical cases, and [`crate::verify::validate`], which runs all of them and
//! writes the report: a leaf, so that neither imports the other's results.

use serde::Serialize;

/// One line of the report.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// `lammps` or `analytic`.
    pub kind: String,
    /// What is measured.
    pub metric: String,
    /// The measured value.
    pub value: f64,
    /// The largest value that passes.
    pub tolerance: f64,
    /// value ≤ tolerance.
    pub passed: bool,
    /// (x, y) over the run, for the plot (x is usually the step).
    #[serde(skip)]
    pub series: Vec<(f64, f64)>,
    /// The plot's axes.
    #[serde(skip)]
    pub axes: SeriesAxes,
}

/// The axes of a case's plot: labels with units, and which are in decades;
/// and the legend of its series.
#[derive(Clone, Debug, Default)]
pub struct SeriesAxes {
    /// What the series compares, for the legend (empty: by the case's
    /// kind, "perinet vs LAMMPS" or "perinet").
    pub label: String,
    /// Horizontal label.
    pub x: String,
    /// Vertical label.
    pub y: String,
    /// Horizontal axis in decades.
    pub x_log: bool,
    /// Vertical axis in decades.
    pub y_log: bool,
}

impl SeriesAxes {
    /// Linear axes with these labels.
    pub fn new(x: &str, y: &str) -> SeriesAxes {
        SeriesAxes {
            x: x.into(),
            y: y.into(),
            ..SeriesAxes::default()
        }
    }

    /// The axes of the LAMMPS cases: the worst relative difference, in
    /// decades, against the step.
    pub fn lammps() -> SeriesAxes {
        SeriesAxes {
            y_log: true,
            ..SeriesAxes::new("step", "worst relative difference (max over fields)")
        }
    }
}
