//! LAMMPS `dump custom` text files: the writer of perinet's dump
//! ([`write_frame`], in `write`), the reader of it and of LAMMPS's own
//! ([`read_dump`]), and the framing of a dump's frames that `dump local`
//! files share (`frames`, read by `crate::interop::lammps::frames` for
//! bond dumps).

use crate::base::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

mod number;
mod write;
pub use number::{write_g16, write_shortest};
pub use write::{
    write_frame, Column, DumpAtoms, DumpLayout, CHUNK_ROWS, DEFAULT_COLUMNS, DEFAULT_DAMAGE_COLUMN,
    NBOND_COLUMN,
};

/// One frame: the step, its time and units when the file gives them, the
/// column names, and one row of values per atom, sorted by the `id`
/// column.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpFrame {
    /// Timestep.
    pub step: u64,
    /// The frame's `ITEM: TIME` (LAMMPS `dump_modify time yes`), in the
    /// dump's time unit; `None` when the frame has none.
    pub time: Option<f64>,
    /// The dump's `ITEM: UNITS` (LAMMPS `dump_modify units yes`, written
    /// in its first frame only and given here to every frame after it);
    /// `None` when the file has none.
    pub units: Option<String>,
    /// Column names (`id type x y z ...`).
    pub columns: Vec<String>,
    /// Rows sorted by id.
    pub rows: Vec<Vec<f64>>,
}

impl DumpFrame {
    /// Index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

fn bad(origin: &str, line: usize, what: impl Into<String>) -> Error {
    Error::data_line(origin, line, what)
}

/// Reads every frame of a dump file, keyed by step.
pub fn read_dump(path: &Path) -> Result<BTreeMap<u64, DumpFrame>> {
    let text =
        crate::base::bounded::read_text(path, "a dump", crate::base::bounded::MAX_LAMMPS_BYTES)?;
    parse_dump(&text, &path.display().to_string())
}

/// Parses the text of a dump file (see [`read_dump`]). A text without any
/// frame (empty, or blank lines only) is an error naming `origin`.
pub fn parse_dump(text: &str, origin: &str) -> Result<BTreeMap<u64, DumpFrame>> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = BTreeMap::new();
    let mut units: Option<String> = None;
    for framed in frames(&lines, origin, ATOMS) {
        let mut framed = framed?;
        let start = framed.start;
        match (&units, &framed.units) {
            (Some(u), Some(v)) if u != v => {
                return Err(bad(
                    origin,
                    start + 2,
                    format!("ITEM: UNITS `{v}` after `{u}` in an earlier frame: one dump, one unit system"),
                ))
            }
            (None, Some(v)) if !out.is_empty() => {
                return Err(bad(
                    origin,
                    start + 2,
                    format!("ITEM: UNITS `{v}` after frames without units: LAMMPS writes it in the first frame only"),
                ))
            }
            (_, Some(v)) => units = Some(v.clone()),
            (_, None) => framed.units = units.clone(),
        }
        let frame = atom_frame(framed, origin)?;
        // A step written twice (LAMMPS at the end of one `run` and the start
        // of the next) must be the same frame: else which one is compared?
        if out.get(&frame.step).is_some_and(|f| *f != frame) {
            return Err(bad(
                origin,
                start + 1,
                format!(
                    "timestep {} appears twice with different values",
                    frame.step
                ),
            ));
        }
        out.insert(frame.step, frame);
    }
    if out.is_empty() {
        return Err(Error::DataParse {
            path: origin.to_string(),
            message: "no frame: the dump is empty (no `ITEM: TIMESTEP`)".into(),
        });
    }
    Ok(out)
}

/// What a kind of dump calls its rows: the word of its `ITEM: NUMBER OF
/// ...` and `ITEM: ... columns` lines, and how its errors name the count.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowKind {
    /// `ATOMS` or `ENTRIES`.
    item: &'static str,
    /// `atom count` or `entry count`.
    count: &'static str,
}

/// The rows of a `dump custom` (or `dump atom`): one per atom.
pub(crate) const ATOMS: RowKind = RowKind {
    item: "ATOMS",
    count: "atom count",
};

/// The rows of a `dump local`: one per entry (a bond, a pair); read by
/// the renders of LAMMPS runs (`plot`).
#[cfg_attr(not(feature = "plot"), allow(dead_code))]
pub(crate) const ENTRIES: RowKind = RowKind {
    item: "ENTRIES",
    count: "entry count",
};

/// One frame of a dump as LAMMPS frames it: `ITEM: UNITS` and the
/// system's name (optional, LAMMPS `dump_modify units yes`), `ITEM: TIME`
/// and the time (optional, `dump_modify time yes`), `ITEM: TIMESTEP`, the
/// step, `ITEM: NUMBER OF <item>`, the count, `ITEM: BOX BOUNDS` and its
/// three lines, `ITEM: <item> <columns>`, then the count's rows (LAMMPS
/// src/dump_custom.cpp, header_item).
#[derive(Clone, Debug)]
pub(crate) struct Framed<'a> {
    /// Index (from 0) of the frame's first line.
    pub start: usize,
    /// Index (from 0) of the frame's first row.
    pub rows_at: usize,
    /// Timestep.
    pub step: u64,
    /// The value of `ITEM: TIME`, if the frame has it.
    pub time: Option<f64>,
    /// The value of `ITEM: UNITS`, if the frame has it.
    pub units: Option<String>,
    /// The column names of the `ITEM: <item>` line.
    pub columns: Vec<String>,
    /// The rows' lines, as in the file.
    pub rows: &'a [&'a str],
}

impl Framed<'_> {
    /// The line number (from 1) of row `r` (from 0).
    pub fn row_line(&self, r: usize) -> usize {
        self.rows_at + 1 + r
    }
}

/// The frames of a dump's `lines` in file order (blank lines between
/// frames skipped), each framed or an error naming `origin` and the line;
/// after an error, no more.
pub(crate) fn frames<'a>(
    lines: &'a [&'a str],
    origin: &'a str,
    kind: RowKind,
) -> impl Iterator<Item = Result<Framed<'a>>> + 'a {
    let mut k = 0;
    std::iter::from_fn(move || {
        while lines.get(k)?.trim().is_empty() {
            k += 1;
        }
        let framed = frame_at(lines, k, origin, kind);
        k = match &framed {
            Ok(f) => f.rows_at + f.rows.len(),
            Err(_) => lines.len(),
        };
        Some(framed)
    })
}

/// Line `i` (from 0) of the text, or an error: the file ends inside a
/// frame.
fn line<'a>(lines: &[&'a str], i: usize, origin: &str) -> Result<&'a str> {
    lines
        .get(i)
        .copied()
        .ok_or_else(|| bad(origin, i + 1, "file ends inside a frame"))
}

/// Line `i` (from 0) as an integer, or an error saying that `what` is not
/// one.
fn integer<T: std::str::FromStr>(lines: &[&str], i: usize, origin: &str, what: &str) -> Result<T> {
    let l = line(lines, i, origin)?.trim();
    l.parse()
        .map_err(|_| bad(origin, i + 1, format!("{what} is not an integer: `{l}`")))
}

/// Line `i` (from 0) if it starts with `item`, or an error naming what
/// it is instead.
fn item_line<'a>(lines: &[&'a str], i: usize, origin: &str, item: &str) -> Result<&'a str> {
    let l = line(lines, i, origin)?;
    if !l.starts_with(item) {
        return Err(bad(
            origin,
            i + 1,
            format!("expected `{item}`, found `{l}`"),
        ));
    }
    Ok(l)
}

/// The `ITEM: UNITS` and `ITEM: TIME` items that start the frame at line
/// `k` (from 0), in either order, each at most once: the units, the time
/// and the line of `ITEM: TIMESTEP`.
fn leading_items(
    lines: &[&str],
    mut k: usize,
    origin: &str,
) -> Result<(Option<String>, Option<f64>, usize)> {
    let (mut units, mut time) = (None, None);
    loop {
        match lines.get(k).map(|l| l.trim()) {
            Some("ITEM: UNITS") if units.is_none() => {
                let u = line(lines, k + 1, origin)?.trim();
                if u.is_empty() || u.contains(char::is_whitespace) {
                    return Err(bad(origin, k + 2, format!("units is not one word: `{u}`")));
                }
                units = Some(u.to_string());
            }
            Some("ITEM: TIME") if time.is_none() => {
                let t = line(lines, k + 1, origin)?.trim();
                let v: f64 = t
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        bad(origin, k + 2, format!("time is not a finite number: `{t}`"))
                    })?;
                time = Some(v);
            }
            _ => return Ok((units, time, k)),
        }
        k += 2;
    }
}

/// The column names of the `header` line (`ITEM: ATOMS ...`, line
/// `k + 8` of the frame whose `ITEM: TIMESTEP` is line `k`), each once.
fn columns(lines: &[&str], k: usize, origin: &str, header: &str) -> Result<Vec<String>> {
    let columns: Vec<String> = item_line(lines, k + 8, origin, header)?[header.len()..]
        .split_whitespace()
        .map(String::from)
        .collect();
    // A column named twice: which one is compared would be the reader's
    // choice, not the file's.
    let mut seen = std::collections::HashMap::with_capacity(columns.len());
    for (i, c) in columns.iter().enumerate() {
        if let Some(first) = seen.insert(c.as_str(), i) {
            return Err(bad(
                origin,
                k + 9,
                format!(
                    "column `{c}` appears twice in `{header}` (columns {} and {})",
                    first + 1,
                    i + 1
                ),
            ));
        }
    }
    Ok(columns)
}

/// The frame whose first line is line `k0` (from 0).
fn frame_at<'a>(
    lines: &'a [&'a str],
    k0: usize,
    origin: &str,
    kind: RowKind,
) -> Result<Framed<'a>> {
    let item = kind.item;
    let (units, time, k) = leading_items(lines, k0, origin)?;
    if lines.get(k).map(|l| l.trim()) != Some("ITEM: TIMESTEP") {
        let found = lines.get(k).copied().unwrap_or("the end of the file");
        return Err(bad(
            origin,
            k + 1,
            format!("expected `ITEM: TIMESTEP`, found `{found}`"),
        ));
    }
    let step: u64 = integer(lines, k + 1, origin, "timestep")?;
    item_line(lines, k + 2, origin, &format!("ITEM: NUMBER OF {item}"))?;
    let n: usize = integer(lines, k + 3, origin, kind.count)?;
    item_line(lines, k + 4, origin, "ITEM: BOX BOUNDS")?;
    let header = format!("ITEM: {item}");
    let columns = columns(lines, k, origin, &header)?;
    // One line per row: a count beyond the lines left is refused before
    // anything is allocated for it.
    let left = lines.len().saturating_sub(k + 9);
    if n > left {
        return Err(bad(
            origin,
            k + 4,
            format!(
                "NUMBER OF {item} = {n}, but the file has only {left} lines left in this frame"
            ),
        ));
    }
    Ok(Framed {
        start: k0,
        rows_at: k + 9,
        step,
        time,
        units,
        columns,
        rows: &lines[k + 9..k + 9 + n],
    })
}

/// The atom frame of a framed `dump custom` frame: its rows as numbers,
/// one per column, sorted by the `id` column (each id once).
fn atom_frame(mut framed: Framed, origin: &str) -> Result<DumpFrame> {
    let (step, columns) = (framed.step, std::mem::take(&mut framed.columns));
    let (time, units) = (framed.time, framed.units.take());
    let id_col = columns
        .iter()
        .position(|c| c == "id")
        .ok_or_else(|| bad(origin, framed.rows_at, "no `id` column"))?;
    let mut rows = Vec::with_capacity(framed.rows.len());
    for (r, l) in framed.rows.iter().enumerate() {
        let ln = framed.row_line(r);
        let vals: Vec<f64> = l
            .split_whitespace()
            .map(|v| v.parse::<f64>().map_err(|_| v))
            .collect::<std::result::Result<_, _>>()
            .map_err(|v| bad(origin, ln, format!("value `{v}` is not a number")))?;
        if vals.len() != columns.len() {
            return Err(bad(
                origin,
                ln,
                format!("{} values for {} columns", vals.len(), columns.len()),
            ));
        }
        rows.push(vals);
    }
    rows.sort_by(|a, b| a[id_col].total_cmp(&b[id_col]));
    if let Some(w) = rows.windows(2).find(|w| w[0][id_col] == w[1][id_col]) {
        return Err(bad(
            origin,
            framed.start + 1,
            format!("timestep {step}: atom id {} appears twice", w[0][id_col]),
        ));
    }
    Ok(DumpFrame {
        step,
        time,
        units,
        columns,
        rows,
    })
}
