//! `STUDY.toml`: the study file read and checked, and its grid of
//! settings expanded (docs/cli.md, "perinet study").

use crate::base::error::{Error, Result};
use crate::input::scene::{BoundaryKind, Scene};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The study file as written (`deny_unknown_fields`: a misspelt key is
/// refused with its line).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    scene: String,
    seeds: toml::Value,
    fit_against: String,
    #[serde(default)]
    fit_label: Option<String>,
    #[serde(default)]
    fit_over: FitOver,
    #[serde(default)]
    axes: Vec<AxisFile>,
    measure: MeasureSpec,
}

/// One `[[axes]]` table as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    key: String,
    values: Vec<toml::Value>,
}

/// What the power-law fits are over.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FitOver {
    /// One point per setting: the mean over its seeds (the default).
    #[default]
    Means,
    /// One point per run.
    Runs,
}

/// The load axis of the measured quantities.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// The component index (x 0, y 1, z 2).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The column suffix letter (`x`, `y`, `z`).
    pub fn letter(self) -> char {
        ['x', 'y', 'z'][self.index()]
    }
}

/// `[measure]`: how a run's load–displacement record becomes the
/// measured quantities ([`super::measure`]).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeasureSpec {
    /// The velocity boundary whose displacement is read (and its
    /// reaction, unless `reaction_boundary`).
    pub boundary: String,
    /// The fixed or velocity boundary whose reaction is read (default:
    /// `boundary`). Another one than `boundary` (the opposite grip) holds
    /// the body against the motion, so its reaction is taken with the
    /// opposite sign.
    #[serde(default)]
    pub reaction_boundary: Option<String>,
    /// The load axis.
    pub axis: Axis,
    /// Cross-section area, nm²: stress = force / area (GPa); without it
    /// the quantities are forces (nN).
    #[serde(default)]
    pub area_nm2: Option<f64>,
    /// Gauge length, nm: strain = displacement / gauge length.
    pub gauge_length_nm: f64,
    /// The initial stiffness is the least-squares slope through row 0
    /// and the first this many points after it (at least 1).
    #[serde(default = "default_stiffness_points")]
    pub stiffness_points: usize,
    /// The work to failure is integrated up to the first point after
    /// the peak whose load is below this fraction of the peak (0: to the
    /// last point); in [0, 1).
    #[serde(default)]
    pub failure_fraction: f64,
}

/// The most runs (settings × seeds) a study may ask for.
pub const MAX_RUNS: usize = 100_000;

fn default_stiffness_points() -> usize {
    3
}

/// One axis of the grid: a scene key path and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct GridAxis {
    /// The dotted key path, as `--set` takes it.
    pub key: String,
    /// Its values (TOML values).
    pub values: Vec<toml::Value>,
}

/// One setting of the grid: its index and one value per axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// Index in [`Study::settings`] (from 0).
    pub index: usize,
    /// The value of each axis, in the axes' order.
    pub values: Vec<toml::Value>,
}

impl Setting {
    /// The `--set` overrides of this setting: `key=value` per axis.
    pub fn overrides(&self, axes: &[GridAxis]) -> Vec<String> {
        axes.iter()
            .zip(&self.values)
            .map(|(a, v)| format!("{}={v}", a.key))
            .collect()
    }
}

/// A study file, read and checked.
#[derive(Clone, Debug)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// The base scene (its path resolved against the study file's folder).
    pub scene: PathBuf,
    /// The seeds, in order.
    pub seeds: Vec<u64>,
    /// The grid's axes, in the file's order.
    pub axes: Vec<GridAxis>,
    /// The index in [`Study::axes`] of the axis the fits are against.
    pub fit_axis: usize,
    /// The plots' label of the fit parameter, with its unit (default:
    /// the key).
    pub fit_label: String,
    /// What the fits are over.
    pub fit_over: FitOver,
    /// How the quantities are measured.
    pub measure: MeasureSpec,
}

/// The error of the study file `path` at `field`.
fn bad(field: impl Into<String>, value: impl std::fmt::Display, why: &str) -> Error {
    Error::invalid(field, value, why)
}

impl Study {
    /// Reads and checks the study file at `path` (the scene it names is
    /// not read: [`Study::scene_of`] does).
    pub fn read(path: &Path) -> Result<Study> {
        let text = crate::input::scene::read_scene_text(path)?;
        Study::parse(path, &text)
    }

    /// Parses and checks the text of a study file (`path` for messages
    /// and the base scene's folder).
    pub fn parse(path: &Path, text: &str) -> Result<Study> {
        let f: StudyFile = toml::from_str(text).map_err(|e| Error::SceneParse {
            path: path.display().to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let axes = check_axes(&f.axes)?;
        let fit_axis = axes
            .iter()
            .position(|a| a.key == f.fit_against)
            .ok_or_else(|| {
                bad(
                    "fit_against",
                    &f.fit_against,
                    "is not the key of one of the [[axes]]",
                )
            })?;
        check_fit_values(&axes[fit_axis], fit_axis)?;
        check_measure(&f.measure)?;
        let seeds = seeds_of(&f.seeds)?;
        let runs = axes
            .iter()
            .try_fold(seeds.len(), |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= MAX_RUNS);
        if runs.is_none() {
            let sizes: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
            return Err(bad(
                "axes",
                format!("{sizes:?} values × {} seeds", seeds.len()),
                &format!("a study runs at most {MAX_RUNS} runs (settings × seeds)"),
            ));
        }
        Ok(Study {
            path: path.to_path_buf(),
            scene: dir.join(&f.scene),
            seeds,
            axes,
            fit_axis,
            fit_label: f.fit_label.unwrap_or(f.fit_against),
            fit_over: f.fit_over,
            measure: f.measure,
        })
    }

    /// Every setting of the grid: the Cartesian product of the axes'
    /// values, the first axis slowest and the last fastest (as nested
    /// loops in the file's order), numbered from 0.
    pub fn settings(&self) -> Vec<Setting> {
        let total: usize = self.axes.iter().map(|a| a.values.len()).product();
        (0..total)
            .map(|index| {
                let mut rest = index;
                let mut values = vec![toml::Value::Boolean(false); self.axes.len()];
                for (k, a) in self.axes.iter().enumerate().rev() {
                    values[k] = a.values[rest % a.values.len()].clone();
                    rest /= a.values.len();
                }
                Setting { index, values }
            })
            .collect()
    }

    /// The scene of `setting` with `seed`: the base scene with the
    /// setting's overrides (as `perinet run --set`) and the seed (as
    /// `--seed`), checked, with the error naming the setting.
    pub fn scene_of(&self, setting: &Setting, seed: u64) -> Result<Scene> {
        let sets = setting.overrides(&self.axes);
        let at = || {
            format!(
                "{}: setting {} ({})",
                self.path.display(),
                setting.index,
                sets.join(", ")
            )
        };
        let mut scene = Scene::from_file(&self.scene, &sets).map_err(|e| Error::Invalid {
            field: at(),
            value: format!("seed {seed}"),
            reason: e.to_string(),
        })?;
        scene.seed = seed;
        scene.validate()?;
        self.check_scene(&scene).map_err(|e| Error::Invalid {
            field: at(),
            value: format!("seed {seed}"),
            reason: e.to_string(),
        })?;
        Ok(scene)
    }

    /// Checks that `scene` has the measured boundary as a velocity
    /// boundary that moves along the load axis, and the reaction
    /// boundary as a fixed or velocity one.
    fn check_scene(&self, scene: &Scene) -> Result<()> {
        let m = &self.measure;
        let b = scene
            .boundary
            .iter()
            .find(|b| b.name == m.boundary)
            .ok_or_else(|| {
                let names: Vec<&str> = scene.boundary.iter().map(|b| b.name.as_str()).collect();
                bad(
                    "measure.boundary",
                    format!("{:?}", m.boundary),
                    &format!("the scene has no boundary of that name (it has {names:?})"),
                )
            })?;
        if let Some(r) = &m.reaction_boundary {
            let kind = scene.boundary.iter().find(|b| &b.name == r).map(|b| b.kind);
            if !matches!(kind, Some(BoundaryKind::Fixed | BoundaryKind::Velocity)) {
                return Err(bad(
                    "measure.reaction_boundary",
                    format!("{r:?}"),
                    "is not a fixed or velocity boundary of the scene (only those record a reaction)",
                ));
            }
        }
        let v = b.velocity_nm_per_ns.unwrap_or([0.0; 3])[m.axis.index()];
        if b.kind != BoundaryKind::Velocity || v == 0.0 {
            return Err(bad(
                "measure.boundary",
                format!("{:?}", m.boundary),
                &format!(
                    "is not a velocity boundary moving along {} (the strain is its displacement)",
                    m.axis.letter()
                ),
            ));
        }
        Ok(())
    }
}

/// The axes checked: at least one, each key once and not `seed`, each
/// with at least one value.
fn check_axes(axes: &[AxisFile]) -> Result<Vec<GridAxis>> {
    if axes.is_empty() {
        return Err(bad(
            "axes",
            "[]",
            "a study needs at least one [[axes]] table (key, values)",
        ));
    }
    let mut out: Vec<GridAxis> = Vec::new();
    for (k, a) in axes.iter().enumerate() {
        if a.key.trim().is_empty() || a.key.contains('=') {
            return Err(bad(
                format!("axes[{k}].key"),
                format!("{:?}", a.key),
                "must be a dotted scene key path (families.0.count)",
            ));
        }
        if a.key == "seed" {
            return Err(bad(
                format!("axes[{k}].key"),
                "\"seed\"",
                "the seeds are the study's `seeds`, not an axis",
            ));
        }
        if out.iter().any(|o| o.key == a.key) {
            return Err(bad(
                format!("axes[{k}].key"),
                format!("{:?}", a.key),
                "names the key of an earlier axis",
            ));
        }
        if a.values.is_empty() {
            return Err(bad(
                format!("axes[{k}].values"),
                "[]",
                "an axis needs at least one value",
            ));
        }
        out.push(GridAxis {
            key: a.key.clone(),
            values: a.values.clone(),
        });
    }
    Ok(out)
}

/// The fit axis's values must be finite numbers above zero (log–log fits).
fn check_fit_values(a: &GridAxis, k: usize) -> Result<()> {
    for (i, v) in a.values.iter().enumerate() {
        match number(v) {
            Some(x) if x.is_finite() && x > 0.0 => {}
            _ => {
                return Err(bad(
                    format!("axes[{k}].values[{i}]"),
                    v,
                    "the fit_against axis needs numbers above zero (the fits are on log–log axes)",
                ))
            }
        }
    }
    Ok(())
}

/// The number a TOML value holds (an integer or a float).
pub fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// `seeds`: a count N ≥ 1 (seeds 1..=N) or a non-empty list of distinct
/// seeds ≥ 0.
fn seeds_of(v: &toml::Value) -> Result<Vec<u64>> {
    let why = "must be a count N of at least 1 and at most 100000 (seeds 1..=N) or a non-empty list of distinct seeds, integers of 0 or more";
    match v {
        toml::Value::Integer(n) if *n >= 1 && *n as u64 <= MAX_RUNS as u64 => {
            Ok((1..=*n as u64).collect())
        }
        toml::Value::Array(a) if !a.is_empty() => {
            let mut out = Vec::new();
            for (i, s) in a.iter().enumerate() {
                match s {
                    toml::Value::Integer(x) if *x >= 0 && !out.contains(&(*x as u64)) => {
                        out.push(*x as u64)
                    }
                    _ => return Err(bad(format!("seeds[{i}]"), s, why)),
                }
            }
            Ok(out)
        }
        _ => Err(bad("seeds", v, why)),
    }
}

/// `[measure]` checked: finite positive lengths and area, at least two
/// stiffness points, a failure fraction in [0, 1).
fn check_measure(m: &MeasureSpec) -> Result<()> {
    if !(m.gauge_length_nm.is_finite() && m.gauge_length_nm > 0.0) {
        return Err(bad(
            "measure.gauge_length_nm",
            m.gauge_length_nm,
            "must be a finite length above zero, nm",
        ));
    }
    if let Some(a) = m.area_nm2 {
        if !(a.is_finite() && a > 0.0) {
            return Err(bad(
                "measure.area_nm2",
                a,
                "must be a finite area above zero, nm²",
            ));
        }
    }
    if m.stiffness_points < 1 {
        return Err(bad(
            "measure.stiffness_points",
            m.stiffness_points,
            "must be at least 1 (a line through row 0 and the first points after it)",
        ));
    }
    if !(0.0..1.0).contains(&m.failure_fraction) {
        return Err(bad(
            "measure.failure_fraction",
            m.failure_fraction,
            "must be in [0, 1) (0: integrate to the last point)",
        ));
    }
    Ok(())
}
