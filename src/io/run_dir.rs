//! A run directory read back ([`RunDir`]): the scene as run, the energy
//! rows with their units, the frames and the dump frames with their steps
//! and times, the units of every column and the summary, without parsing
//! a file by hand.
//!
//! ```
//! # fn main() -> perinet::Result<()> {
//! use perinet::input::scene::{FamilySpec, MaterialSpec, RegionSpec, RunSpec};
//! use perinet::io::run::{run_scene, RunOptions};
//! use perinet::io::run_dir::RunDir;
//! use perinet::Scene;
//!
//! // A 20-node fiber run for 30 steps, with a frame at the end.
//! let fiber = FamilySpec::straight("f")
//!     .material("polymer")
//!     .count(1)
//!     .nodes_per_fiber(20)
//!     .spacing_nm(1.0)
//!     .diameter_nm(1.0)
//!     .direction([1.0, 0.0, 0.0])
//!     .seed_region(RegionSpec::box_nm([0.0; 3], [0.001; 3]));
//! let scene = Scene::builder("fiber")
//!     .domain(RegionSpec::box_nm([-1.0; 3], [25.0, 1.0, 1.0]))
//!     .material(MaterialSpec::new("polymer", 1.5, 1200.0))
//!     .family(fiber)
//!     .with_run(RunSpec { steps: Some(30), energy_every: 10, ..RunSpec::default() })
//!     .build()?;
//! let out = std::env::temp_dir().join(format!("perinet-run-dir-doc-{}", std::process::id()));
//! let _ = std::fs::remove_dir_all(&out);
//! run_scene(&scene, &RunOptions { out: out.clone(), ..RunOptions::default() })?;
//!
//! let run = RunDir::open(&out)?;
//! let energy = run.energy()?;
//! assert_eq!(energy.unit("kinetic"), Some("aJ"));
//! assert_eq!(energy.column("step").unwrap(), vec![0.0, 10.0, 20.0, 30.0]);
//! let last = run.frames()?.pop().expect("the final frame");
//! assert_eq!(last.step, 30);
//! let dump = run.dump_frames()?;
//! assert_eq!(dump.last().map(|d| (d.step, d.time_ns)), Some((30, Some(last.time_ns))));
//! assert_eq!(run.summary()?.num("time_ns")?, last.time_ns);
//! assert_eq!(run.units()?.base("dump.lammpstrj", "id"), Some(1));
//! assert_eq!(run.scene()?.name, "fiber");
//! std::fs::remove_dir_all(&out).ok();
//! # Ok(())
//! # }
//! ```

use crate::base::error::{echo, Error, Result};
use crate::base::units::{LammpsUnits, Quantity};
use crate::formats::energy_csv::EnergyTable;
use crate::formats::summary::SummaryJson;
use crate::input::scene::Scene;
use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// A run directory (`perinet run --out DIR`), opened for reading.
#[derive(Clone, Debug)]
pub struct RunDir {
    path: PathBuf,
}

/// The units of a directory's columns, as its `units.json` gives them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Units {
    /// For each file, each column's unit (`None`: not a quantity).
    pub files: BTreeMap<String, BTreeMap<String, Option<String>>>,
    /// For each file, the first value of each index column.
    pub index_base: BTreeMap<String, BTreeMap<String, u8>>,
    /// The LAMMPS system of `dump.lammpstrj` and `network.data`.
    pub lammps_units: LammpsUnits,
}

impl Units {
    /// The unit of `column` of `file`: `None` if the file or column has
    /// no entry or the column is not a quantity.
    pub fn unit(&self, file: &str, column: &str) -> Option<&str> {
        self.files.get(file)?.get(column)?.as_deref()
    }
    /// Whether `units.json` has an entry for `column` of `file`.
    pub fn has(&self, file: &str, column: &str) -> bool {
        self.files.get(file).is_some_and(|c| c.contains_key(column))
    }
    /// The first value (0 or 1) of index column `column` of `file`.
    pub fn base(&self, file: &str, column: &str) -> Option<u8> {
        self.index_base.get(file)?.get(column).copied()
    }
}

/// `energy.csv` with the unit of each column.
#[derive(Clone, Debug)]
pub struct Energy {
    /// The rows by column name.
    pub table: EnergyTable,
    /// The unit of each column, in the table's order (`units.json`).
    pub units: Vec<String>,
}

impl Energy {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        self.table.column(name)
    }
    /// The unit of column `name` (`"aJ"`, `"ns"`, `"nN"`, `"1"`).
    pub fn unit(&self, name: &str) -> Option<&str> {
        let k = self.table.names.iter().position(|n| n == name)?;
        Some(&self.units[k])
    }
}

/// A VTK frame of a run: its file, step and simulated time.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameInfo {
    /// The frame's file.
    pub file: PathBuf,
    /// Step.
    pub step: u64,
    /// Simulated time, ns.
    pub time_ns: f64,
}

/// A frame of `dump.lammpstrj`: its step, its time and its atoms.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpInfo {
    /// Step (`ITEM: TIMESTEP`).
    pub step: u64,
    /// Simulated time, ns: the frame's `ITEM: TIME` (converted from the
    /// dump's LAMMPS units), else the time of the VTK frame or of the
    /// `energy.csv` row of the same step, else `None`.
    pub time_ns: Option<f64>,
    /// Atoms (`ITEM: NUMBER OF ATOMS`).
    pub atoms: usize,
}

/// The name of the ParaView series file of a run's frames.
pub const SERIES_FILE: &str = "frames.vtk.series";

impl RunDir {
    /// Opens the run directory `path`: a directory holding a `scene.toml`
    /// (refused naming the path otherwise).
    pub fn open(path: impl AsRef<Path>) -> Result<RunDir> {
        let path = path.as_ref().to_path_buf();
        if !path.join("scene.toml").is_file() {
            return Err(Error::invalid(
                "run directory",
                path.display(),
                "holds no scene.toml: give the --out directory of a `perinet run`",
            ));
        }
        Ok(RunDir { path })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The scene as run (`scene.toml`, overrides applied).
    pub fn scene(&self) -> Result<Scene> {
        Scene::from_file(&self.path.join("scene.toml"), &[])
    }

    /// The summary (`summary.json`: present once the run has ended).
    pub fn summary(&self) -> Result<SummaryJson> {
        SummaryJson::read(&self.path.join("summary.json"))
    }

    /// The units of the directory's columns (`units.json`).
    pub fn units(&self) -> Result<Units> {
        let path = self.path.join("units.json");
        let text = crate::base::bounded::read_text(
            &path,
            "units.json",
            crate::base::bounded::MAX_SCENE_BYTES,
        )?;
        parse_units(&text, &path)
    }

    /// The rows of `energy.csv`, each column with its unit; a column
    /// `units.json` has no unit for is an error naming it.
    pub fn energy(&self) -> Result<Energy> {
        let path = self.path.join("energy.csv");
        let table = EnergyTable::read(&path)?;
        let units = self.units()?;
        let cols = table
            .names
            .iter()
            .map(|n| {
                units
                    .unit("energy.csv", n)
                    .map(str::to_string)
                    .ok_or_else(|| {
                        Error::invalid(
                            format!("{}: energy.csv", self.path.join("units.json").display()),
                            n,
                            "names no unit for this column of energy.csv",
                        )
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Energy { table, units: cols })
    }

    /// The VTK frames in step order: from `frames.vtk.series` when the
    /// directory has one (each entry's `name`, `time` in ns and `step`,
    /// or the step of the frame's title), else from the titles of the
    /// `frame_NNNN.vtk` files ("perinet frame step N t = T ns").
    pub fn frames(&self) -> Result<Vec<FrameInfo>> {
        let series = self.path.join(SERIES_FILE);
        let mut frames = if series.is_file() {
            self.series_frames(&series)?
        } else {
            let mut v = Vec::new();
            for file in frame_files(&self.path)? {
                let (step, time_ns) = frame_title(&file)?;
                v.push(FrameInfo {
                    file,
                    step,
                    time_ns,
                });
            }
            v
        };
        frames.sort_by_key(|f| f.step);
        Ok(frames)
    }

    /// The frames a series file lists.
    fn series_frames(&self, series: &Path) -> Result<Vec<FrameInfo>> {
        let text = crate::base::bounded::read_text(
            series,
            "a series file",
            crate::base::bounded::MAX_SCENE_BYTES,
        )?;
        let bad = |what: String| Error::invalid(series.display().to_string(), "series", what);
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        let files = v["files"]
            .as_array()
            .ok_or_else(|| bad("no `files` list".into()))?;
        let mut out = Vec::new();
        for (k, f) in files.iter().enumerate() {
            let name = f["name"]
                .as_str()
                .ok_or_else(|| bad(format!("files[{k}] has no name")))?;
            let time_ns = f["time"]
                .as_f64()
                .ok_or_else(|| bad(format!("files[{k}] has no time")))?;
            let file = self.path.join(name);
            let step = match f["step"].as_u64() {
                Some(s) => s,
                None => frame_title(&file)?.0,
            };
            out.push(FrameInfo {
                file,
                step,
                time_ns,
            });
        }
        Ok(out)
    }

    /// The frames of the run's dump (the scene's `run.dump_file`,
    /// `dump.lammpstrj` by default) in file order, with their steps, times
    /// ([`DumpInfo::time_ns`]) and atom counts; the atoms' rows are
    /// skipped, not parsed.
    pub fn dump_frames(&self) -> Result<Vec<DumpInfo>> {
        let scene = self.scene()?;
        let path = self.path.join(&scene.run.dump_file);
        let units = match self.path.join("units.json").is_file() {
            true => self.units()?.lammps_units,
            false => scene.lammps.units,
        };
        let mut frames = scan_dump(&path, units)?;
        if frames.iter().any(|f| f.time_ns.is_none()) {
            let mut known: BTreeMap<u64, f64> = BTreeMap::new();
            if let Ok(t) = EnergyTable::read(&self.path.join("energy.csv")) {
                if let (Some(s), Some(tm)) = (t.column("step"), t.column("time")) {
                    known.extend(s.iter().map(|&s| s as u64).zip(tm));
                }
            }
            known.extend(self.frames()?.into_iter().map(|f| (f.step, f.time_ns)));
            for f in frames.iter_mut().filter(|f| f.time_ns.is_none()) {
                f.time_ns = known.get(&f.step).copied();
            }
        }
        Ok(frames)
    }
}

/// Parses `units.json` (as [`crate::formats::units_table::units_json`]
/// writes it; `path` is for messages).
fn parse_units(text: &str, path: &Path) -> Result<Units> {
    let bad = |what: String| Error::invalid(path.display().to_string(), "units.json", what);
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    let obj = v
        .as_object()
        .ok_or_else(|| bad("is not an object".into()))?;
    let mut u = Units::default();
    for (file, cols) in obj {
        match file.as_str() {
            "lammps_units" => {
                let name = cols
                    .as_str()
                    .ok_or_else(|| bad("lammps_units is not text".into()))?;
                u.lammps_units = LammpsUnits::parse(name).map_err(bad)?;
            }
            "index_base" => {
                for (f, m) in cols.as_object().into_iter().flatten() {
                    let mut bases = BTreeMap::new();
                    for (c, b) in m.as_object().into_iter().flatten() {
                        let b = b.as_u64().filter(|b| *b <= 1);
                        let b =
                            b.ok_or_else(|| bad(format!("index_base of {f} {c} is not 0 or 1")))?;
                        bases.insert(c.clone(), b as u8);
                    }
                    u.index_base.insert(f.clone(), bases);
                }
            }
            _ => {
                let cols = cols
                    .as_object()
                    .ok_or_else(|| bad(format!("{file} is not an object")))?;
                let mut m = BTreeMap::new();
                for (c, unit) in cols {
                    let unit = match unit {
                        serde_json::Value::Null => None,
                        serde_json::Value::String(s) => Some(s.clone()),
                        _ => {
                            return Err(bad(format!("the unit of {file} {c} is not text or null")))
                        }
                    };
                    m.insert(c.clone(), unit);
                }
                u.files.insert(file.clone(), m);
            }
        }
    }
    Ok(u)
}

/// The `frame_NNNN.vtk` files of `dir`, by number.
fn frame_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<(u64, PathBuf)> = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let num = name
            .strip_prefix("frame_")
            .and_then(|r| r.strip_suffix(".vtk"));
        if let Some(k) = num.and_then(|n| n.parse().ok()) {
            v.push((k, e.path()));
        }
    }
    v.sort();
    Ok(v.into_iter().map(|(_, p)| p).collect())
}

/// The step and time of a legacy VTK frame of perinet's, from its title
/// (its second line, "perinet frame step N t = T ns"), reading only its
/// first bytes.
fn frame_title(path: &Path) -> Result<(u64, f64)> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut head = Vec::new();
    f.take(512)
        .read_to_end(&mut head)
        .map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8_lossy(&head);
    let title = text.lines().nth(1).unwrap_or("");
    let bad = |what: &str| Error::invalid(format!("{}: line 2", path.display()), echo(title), what);
    let w: Vec<&str> = title.split_whitespace().collect();
    match w.as_slice() {
        ["perinet", "frame", "step", s, "t", "=", t, "ns"] => {
            let step = s.parse().map_err(|_| bad("the step is not a count"))?;
            let time = t.parse::<f64>().ok().filter(|t| t.is_finite());
            Ok((step, time.ok_or_else(|| bad("the time is not a number"))?))
        }
        _ => Err(bad(
            "is not a perinet frame title (perinet frame step N t = T ns)",
        )),
    }
}

/// A dump read line by line, counting lines for messages.
struct Lines<'a> {
    r: std::io::BufReader<std::fs::File>,
    line: String,
    ln: usize,
    path: &'a Path,
}

impl Lines<'_> {
    /// The next line (trimmed), or `None` at the end.
    fn next(&mut self) -> Result<Option<&str>> {
        self.line.clear();
        self.ln += 1;
        let n = self
            .r
            .read_line(&mut self.line)
            .map_err(|e| Error::io(self.path, e))?;
        Ok((n > 0).then(|| self.line.trim()))
    }
    /// An error at the current line.
    fn bad(&self, what: String) -> Error {
        Error::data_line(self.path.display().to_string(), self.ln, what)
    }
    /// The value line after `item`, parsed, or an error naming `what`.
    fn value<T: std::str::FromStr>(&mut self, item: &str, what: &str) -> Result<T> {
        let Some(v) = self.next()? else {
            return Err(self.bad(format!("the dump ends after `{item}`: no {what}")));
        };
        let v = v.to_string();
        v.parse()
            .map_err(|_| self.bad(format!("{what} `{}` is not valid", echo(&v))))
    }
}

/// The frames of a dump: each `ITEM: TIMESTEP`, `ITEM: TIME` (in the
/// LAMMPS system `units`, converted to ns) and `ITEM: NUMBER OF ATOMS`,
/// skipping the atoms' rows. `ITEM: TIME` is written before `ITEM:
/// TIMESTEP` by LAMMPS (`dump_modify time yes`, src/dump_custom.cpp
/// header_item); one after it, inside the frame's header, is the frame's
/// too.
fn scan_dump(path: &Path, units: LammpsUnits) -> Result<Vec<DumpInfo>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let r = std::io::BufReader::with_capacity(1 << 16, f);
    let mut l = Lines {
        r,
        line: String::new(),
        ln: 0,
        path,
    };
    let mut out: Vec<DumpInfo> = Vec::new();
    let (mut time, mut in_header): (Option<f64>, bool) = (None, false);
    while let Some(item) = l.next()? {
        let item = item.to_string();
        match item.as_str() {
            "ITEM: TIME" => {
                let t: f64 = l.value(&item, "time")?;
                if !t.is_finite() {
                    return Err(l.bad(format!("time {t} is not finite")));
                }
                let t = units.from_deck(Quantity::Time, t);
                match out.last_mut() {
                    Some(f) if in_header && f.time_ns.is_none() => f.time_ns = Some(t),
                    _ => time = Some(t),
                }
            }
            "ITEM: TIMESTEP" => {
                let step = l.value(&item, "step")?;
                out.push(DumpInfo {
                    step,
                    time_ns: time.take(),
                    atoms: 0,
                });
                in_header = true;
            }
            "ITEM: NUMBER OF ATOMS" => {
                let n = l.value(&item, "atom count")?;
                let last = out
                    .last_mut()
                    .ok_or_else(|| l.bad("atoms before a TIMESTEP".into()))?;
                last.atoms = n;
            }
            s if s.starts_with("ITEM: ATOMS") => {
                in_header = false;
                let n = out.last().map_or(0, |f| f.atoms);
                for _ in 0..n {
                    if l.next()?.is_none() {
                        return Err(l.bad(format!("the dump ends inside a frame of {n} atoms")));
                    }
                }
            }
            _ => {}
        }
    }
    if out.is_empty() {
        return Err(l.bad("no frame (no `ITEM: TIMESTEP`)".into()));
    }
    Ok(out)
}
