//! The study's plots: `plots/QUANTITY.png`, each quantity against the
//! fit parameter on log–log axes, per group the settings' means with
//! error bars (± one standard error over the seeds), every run as a
//! hollow circle, and the power-law fit's line.

use super::measure::quantity_names;
use super::spec::number;
use super::tables::{fits, groups, mean_se, per_setting};
use super::{RunRow, Study};
use crate::base::error::{Error, Result};
use crate::io::viz::chart::{write_png, Chart, Mark, Series, PALETTE};
use std::path::Path;

/// The axis label of a quantity, with its unit.
fn label(q: &str) -> String {
    let unit = if q.ends_with("_gpa") {
        "GPa"
    } else if q.ends_with("_nn") {
        "nN"
    } else if q.ends_with("_aj") {
        "aJ"
    } else {
        "1"
    };
    let name = q
        .trim_end_matches("_gpa")
        .trim_end_matches("_nn")
        .trim_end_matches("_aj");
    format!("{} ({unit})", name.replace('_', " "))
}

/// Writes `plots/QUANTITY.png` for every quantity.
pub(super) fn write_plots(study: &Study, out: &Path, rows: &[RunRow]) -> Result<()> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let fits = fits(study, rows);
    let names = quantity_names(&study.measure);
    for (q, name) in names.iter().enumerate() {
        let chart = chart_of(study, rows, q, name, &fits);
        write_png(&dir.join(format!("{name}.png")), &[chart], 1, (900, 640))?;
    }
    Ok(())
}

/// The chart of quantity `q` (column `name`).
fn chart_of(
    study: &Study,
    rows: &[RunRow],
    q: usize,
    name: &str,
    fits: &[super::tables::FitRecord],
) -> Chart {
    let settings = study.settings();
    let runs = per_setting(rows, settings.len());
    let key = &study.axes[study.fit_axis].key;
    let x_of = |s: usize| number(&settings[s].values[study.fit_axis]).unwrap_or(f64::NAN);
    let mut chart = Chart::new(
        format!("{} against {key}", label(name)),
        study.fit_label.clone(),
        label(name),
    )
    .log_x()
    .log_y();
    for (g, (group, members)) in groups(study).into_iter().enumerate() {
        let col = PALETTE[g % PALETTE.len()];
        let tag = if group == "all" {
            String::new()
        } else {
            format!(" ({group})")
        };
        let mut means = Vec::new();
        let mut each = Vec::new();
        for &s in &members {
            let ys: Vec<f64> = runs[s].iter().map(|r| r[q]).collect();
            each.extend(ys.iter().map(|&y| (x_of(s), y)));
            let (m, se) = mean_se(&ys);
            means.push((x_of(s), m));
            if let Some(se) = se {
                // The error bar: mean ± one standard error.
                chart = chart
                    .with(Series::line("", vec![(x_of(s), m - se), (x_of(s), m + se)]).color(col));
            }
        }
        chart = chart
            .with(
                Series::line(format!("runs{tag}"), each)
                    .mark(Mark::Hollow)
                    .color(col),
            )
            .with(
                Series::line(format!("mean ± s.e.{tag}"), means)
                    .mark(Mark::Points)
                    .color(col),
            );
        if let Some(f) = fits.iter().find(|f| f.quantity == name && f.group == group) {
            chart = with_fit(chart, f, col, &tag);
        }
    }
    chart
}

/// Adds the fit's line across its points' x range, its legend giving
/// the exponent and its 95 % interval.
fn with_fit(
    chart: Chart,
    f: &super::tables::FitRecord,
    col: plotters::style::RGBColor,
    tag: &str,
) -> Chart {
    let Some(p) = &f.fit else {
        return chart;
    };
    let (lo, hi) = f
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
            (a.min(q.0), b.max(q.0))
        });
    let line: Vec<(f64, f64)> = (0..=24)
        .map(|k| {
            let x = lo * (hi / lo).powf(k as f64 / 24.0);
            (x, p.prefactor * x.powf(p.exponent))
        })
        .collect();
    let ci = match (p.exponent_ci_low, p.exponent_ci_high) {
        (Some(a), Some(b)) => format!(", 95% CI [{a:.3}, {b:.3}]"),
        _ => String::new(),
    };
    chart.with(
        Series::line(
            format!("fit y = {:.3e} x^{:.3}{ci}{tag}", p.prefactor, p.exponent),
            line,
        )
        .color(col),
    )
}
