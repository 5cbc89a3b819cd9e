//! The study's tables: `study.csv` (a row per run), `summary.csv` (a row
//! per setting: n, mean and standard error of each quantity), and the
//! power-law fits `fits.json` and `fits.csv`; each written atomically.

use super::fit::{power_fit, PowerFit};
use super::measure::quantity_names;
use super::spec::{number, FitOver, MeasureSpec, Study};
use super::{RunRow, STUDY_FILES};
use crate::base::error::{Error, Result};
use crate::io::output::write_atomic;
use serde::Serialize;
use std::path::Path;

/// A value of an axis as a table cell: a string as it is, a number in
/// its shortest round-trip form, anything else as TOML writes it.
pub(super) fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}

/// A number in its shortest round-trip form.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Removes the study files an earlier study left in `out` (and its
/// plots), so that a study that fails leaves none. Only a directory with
/// a study's `runs/` is a study's: a file of those names in another is
/// the user's, and is refused, not removed.
pub(super) fn remove_outputs(out: &Path, m: &MeasureSpec) -> Result<()> {
    let plots: Vec<String> = quantity_names(m)
        .iter()
        .map(|q| format!("plots/{q}.png"))
        .collect();
    let names: Vec<String> = STUDY_FILES
        .iter()
        .map(|s| s.to_string())
        .chain(plots)
        .collect();
    if !out.join("runs").is_dir() {
        if let Some(n) = names.iter().find(|n| out.join(n).exists()) {
            return Err(Error::invalid(
                "--out",
                out.display(),
                format!("holds a {n} but no runs/ of a study: not a study's directory, and the file is not removed; give another --out"),
            ));
        }
    }
    for name in names {
        let p = out.join(name);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::io(&p, e)),
        }
    }
    Ok(())
}

/// Writes the rows `rows` of CSV (`head` first) to `path` atomically.
fn write_csv(path: &Path, head: Vec<String>, rows: Vec<Vec<String>>) -> Result<()> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    for r in std::iter::once(head).chain(rows) {
        w.write_record(&r)
            .map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
    write_atomic(path, |f| f.write_all(&bytes))
}

/// Writes every table of the study.
pub(super) fn write_all(study: &Study, out: &Path, rows: &[RunRow]) -> Result<()> {
    write_study_csv(study, out, rows)?;
    write_summary_csv(study, out, rows)?;
    let fits = fits(study, rows);
    let json = serde_json::to_string_pretty(&fits)
        .map_err(|e| Error::Output(format!("fits.json: {e}")))?;
    write_atomic(&out.join("fits.json"), |w| {
        w.write_all(format!("{json}\n").as_bytes())
    })?;
    write_fits_csv(out, &fits)
}

/// `study.csv`: setting, each axis value, seed, run_dir, the quantities.
fn write_study_csv(study: &Study, out: &Path, rows: &[RunRow]) -> Result<()> {
    let settings = study.settings();
    let mut head = vec!["setting".to_string()];
    head.extend(study.axes.iter().map(|a| a.key.clone()));
    head.extend(["seed".into(), "run_dir".into()]);
    head.extend(quantity_names(&study.measure).iter().map(|s| s.to_string()));
    let body = rows
        .iter()
        .map(|r| {
            let mut c = vec![r.setting.to_string()];
            c.extend(settings[r.setting].values.iter().map(cell));
            c.extend([r.seed.to_string(), r.dir.clone()]);
            c.extend(r.quantities.values().iter().map(|x| num(*x)));
            c
        })
        .collect();
    write_csv(&out.join("study.csv"), head, body)
}

/// Mean and standard error (sample standard deviation over √n; `None`
/// for one value) of `v`.
pub fn mean_se(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let se = (v.len() > 1).then(|| {
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (var / n).sqrt()
    });
    (mean, se)
}

/// The runs of each setting: (setting index, its rows' quantities).
pub(super) fn per_setting(rows: &[RunRow], settings: usize) -> Vec<Vec<[f64; 5]>> {
    let mut out = vec![Vec::new(); settings];
    for r in rows {
        out[r.setting].push(r.quantities.values());
    }
    out
}

/// `summary.csv`: per setting its axis values, n, and `Q_mean`, `Q_se`
/// per quantity (`Q_se` empty for one run).
fn write_summary_csv(study: &Study, out: &Path, rows: &[RunRow]) -> Result<()> {
    let settings = study.settings();
    let names = quantity_names(&study.measure);
    let mut head = vec!["setting".to_string()];
    head.extend(study.axes.iter().map(|a| a.key.clone()));
    head.push("n".into());
    for q in names {
        head.extend([format!("{q}_mean"), format!("{q}_se")]);
    }
    let groups = per_setting(rows, settings.len());
    let body = settings
        .iter()
        .zip(&groups)
        .map(|(s, g)| {
            let mut c = vec![s.index.to_string()];
            c.extend(s.values.iter().map(cell));
            c.push(g.len().to_string());
            for q in 0..names.len() {
                let v: Vec<f64> = g.iter().map(|r| r[q]).collect();
                let (m, se) = mean_se(&v);
                c.extend([num(m), se.map_or(String::new(), num)]);
            }
            c
        })
        .collect();
    write_csv(&out.join("summary.csv"), head, body)
}

/// One power-law fit of the study: a quantity in one group of settings
/// (those sharing the values of every axis but the fit's).
#[derive(Clone, Debug, Serialize)]
pub struct FitRecord {
    /// The quantity's column name.
    pub quantity: String,
    /// The fit parameter (the `fit_against` key).
    pub against: String,
    /// The group: `key=value` of every other axis of more than one
    /// value, joined by `; ` (`all` when there is none).
    pub group: String,
    /// `means` or `runs`.
    pub over: String,
    /// The fit's points (x, y).
    pub points: Vec<(f64, f64)>,
    /// The fit, or `None` with [`FitRecord::skipped`].
    pub fit: Option<PowerFit>,
    /// Why there is no fit.
    pub skipped: Option<String>,
}

/// The groups of settings for the fits: (label, setting indices), in the
/// order of their first setting. A group shares the values of every axis
/// but the fit's; an axis of one value (an override of every run) does
/// not label it.
pub(super) fn groups(study: &Study) -> Vec<(String, Vec<usize>)> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    for s in study.settings() {
        let label: Vec<String> = study
            .axes
            .iter()
            .zip(&s.values)
            .enumerate()
            .filter(|(k, (a, _))| *k != study.fit_axis && a.values.len() > 1)
            .map(|(_, (a, v))| format!("{}={}", a.key, cell(v)))
            .collect();
        let label = if label.is_empty() {
            "all".to_string()
        } else {
            label.join("; ")
        };
        match out.iter_mut().find(|g| g.0 == label) {
            Some(g) => g.1.push(s.index),
            None => out.push((label, vec![s.index])),
        }
    }
    out
}

/// Every fit of the study: per quantity and group, over the settings'
/// means or over every run ([`FitOver`]).
pub fn fits(study: &Study, rows: &[RunRow]) -> Vec<FitRecord> {
    let settings = study.settings();
    let runs = per_setting(rows, settings.len());
    let x_of = |s: usize| number(&settings[s].values[study.fit_axis]).unwrap_or(f64::NAN);
    let mut out = Vec::new();
    for (q, name) in quantity_names(&study.measure).iter().enumerate() {
        for (label, members) in groups(study) {
            let points: Vec<(f64, f64)> = members
                .iter()
                .flat_map(|&s| {
                    let ys: Vec<f64> = runs[s].iter().map(|r| r[q]).collect();
                    match study.fit_over {
                        FitOver::Means => vec![(x_of(s), mean_se(&ys).0)],
                        FitOver::Runs => ys.into_iter().map(|y| (x_of(s), y)).collect(),
                    }
                })
                .collect();
            let r = power_fit(&points);
            out.push(FitRecord {
                quantity: name.to_string(),
                against: study.axes[study.fit_axis].key.clone(),
                group: label,
                over: match study.fit_over {
                    FitOver::Means => "means".into(),
                    FitOver::Runs => "runs".into(),
                },
                points,
                skipped: r.as_ref().err().cloned(),
                fit: r.ok(),
            });
        }
    }
    out
}

/// `fits.csv`: a row per fit (its number fields empty when skipped).
fn write_fits_csv(out: &Path, fits: &[FitRecord]) -> Result<()> {
    let head = [
        "quantity",
        "against",
        "group",
        "over",
        "n",
        "exponent",
        "exponent_ci_low",
        "exponent_ci_high",
        "prefactor",
        "r2",
        "skipped",
    ]
    .map(String::from)
    .to_vec();
    let opt = |x: Option<f64>| x.map_or(String::new(), num);
    let body = fits
        .iter()
        .map(|f| {
            let mut c = vec![
                f.quantity.clone(),
                f.against.clone(),
                f.group.clone(),
                f.over.clone(),
                f.points.len().to_string(),
            ];
            match &f.fit {
                Some(p) => c.extend([
                    num(p.exponent),
                    opt(p.exponent_ci_low),
                    opt(p.exponent_ci_high),
                    num(p.prefactor),
                    opt(p.r2),
                    String::new(),
                ]),
                None => c.extend([
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    f.skipped.clone().unwrap_or_default(),
                ]),
            }
            c
        })
        .collect();
    write_csv(&out.join("fits.csv"), head, body)
}
