//! Reader of LAMMPS `dump custom` text files (and perinet's
//! `dump.lammpstrj`, which has the same form).

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// One frame: the step, the column names, and one row of values per atom,
/// sorted by the `id` column.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpFrame {
    /// Timestep.
    pub step: u64,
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
    Error::DataParse {
        path: origin.to_string(),
        message: format!("line {line}: {}", what.into()),
    }
}

/// Reads every frame of a dump file, keyed by step.
pub fn read_dump(path: &Path) -> Result<BTreeMap<u64, DumpFrame>> {
    let text = crate::input::read_text(path, "a dump", crate::input::MAX_LAMMPS_BYTES)?;
    parse_dump(&text, &path.display().to_string())
}

/// Parses the text of a dump file (see [`read_dump`]). A text without any
/// frame (empty, or blank lines only) is an error naming `origin`.
pub fn parse_dump(text: &str, origin: &str) -> Result<BTreeMap<u64, DumpFrame>> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = BTreeMap::new();
    let mut k = 0;
    while k < lines.len() {
        if lines[k].trim().is_empty() {
            k += 1;
            continue;
        }
        let (frame, next) = parse_frame(&lines, k, origin)?;
        // A step written twice (LAMMPS at the end of one `run` and the start
        // of the next) must be the same frame: else which one is compared?
        if out.get(&frame.step).is_some_and(|f| *f != frame) {
            return Err(bad(
                origin,
                k + 1,
                format!(
                    "timestep {} appears twice with different values",
                    frame.step
                ),
            ));
        }
        out.insert(frame.step, frame);
        k = next;
    }
    if out.is_empty() {
        return Err(Error::DataParse {
            path: origin.to_string(),
            message: "no frame: the dump is empty (no `ITEM: TIMESTEP`)".into(),
        });
    }
    Ok(out)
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
    line(lines, i, origin)?
        .trim()
        .parse()
        .map_err(|_| bad(origin, i + 1, format!("{what} is not an integer")))
}

/// The header of the frame whose `ITEM: TIMESTEP` is line `k` (from 0):
/// step, number of atoms, column names and the index of the `id` column.
fn frame_header(
    lines: &[&str],
    k: usize,
    origin: &str,
) -> Result<(u64, usize, Vec<String>, usize)> {
    if lines[k].trim() != "ITEM: TIMESTEP" {
        return Err(bad(
            origin,
            k + 1,
            format!("expected `ITEM: TIMESTEP`, found `{}`", lines[k]),
        ));
    }
    let step: u64 = integer(lines, k + 1, origin, "timestep")?;
    if !line(lines, k + 2, origin)?.starts_with("ITEM: NUMBER OF ATOMS") {
        return Err(bad(origin, k + 3, "expected `ITEM: NUMBER OF ATOMS`"));
    }
    let n: usize = integer(lines, k + 3, origin, "atom count")?;
    if !line(lines, k + 4, origin)?.starts_with("ITEM: BOX BOUNDS") {
        return Err(bad(origin, k + 5, "expected `ITEM: BOX BOUNDS`"));
    }
    let columns: Vec<String> = line(lines, k + 8, origin)?
        .strip_prefix("ITEM: ATOMS")
        .ok_or_else(|| bad(origin, k + 9, "expected `ITEM: ATOMS ...`"))?
        .split_whitespace()
        .map(String::from)
        .collect();
    let id_col = columns
        .iter()
        .position(|c| c == "id")
        .ok_or_else(|| bad(origin, k + 9, "no `id` column"))?;
    Ok((step, n, columns, id_col))
}

/// The frame whose `ITEM: TIMESTEP` is line `k` (from 0), its rows sorted
/// by id, and the index of the line after it.
fn parse_frame(lines: &[&str], k: usize, origin: &str) -> Result<(DumpFrame, usize)> {
    let (step, n, columns, id_col) = frame_header(lines, k, origin)?;
    // One line per atom: a count beyond the lines left is refused
    // before anything is allocated for it.
    let left = lines.len().saturating_sub(k + 9);
    if n > left {
        return Err(bad(
            origin,
            k + 4,
            format!("NUMBER OF ATOMS = {n}, but the file has only {left} lines left in this frame"),
        ));
    }
    let mut rows = Vec::with_capacity(n);
    for ln in k + 9..k + 9 + n {
        let vals: Vec<f64> = line(lines, ln, origin)?
            .split_whitespace()
            .map(|v| v.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(origin, ln + 1, "a value is not a number"))?;
        if vals.len() != columns.len() {
            return Err(bad(
                origin,
                ln + 1,
                format!("{} values for {} columns", vals.len(), columns.len()),
            ));
        }
        rows.push(vals);
    }
    rows.sort_by(|a, b| a[id_col].total_cmp(&b[id_col]));
    if let Some(w) = rows.windows(2).find(|w| w[0][id_col] == w[1][id_col]) {
        return Err(bad(
            origin,
            k + 1,
            format!("timestep {step}: atom id {} appears twice", w[0][id_col]),
        ));
    }
    let frame = DumpFrame {
        step,
        columns,
        rows,
    };
    Ok((frame, k + 9 + n))
}
