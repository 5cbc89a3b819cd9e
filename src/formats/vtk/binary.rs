//! The reader of a frame in legacy VTK BINARY (`run.frame_format =
//! "binary"`, [`super::write_binary`]): the ASCII
//! frame's header lines, with each block of numbers as big-endian f64 (i32
//! for the lines and integer scalars) followed by a newline. Every count
//! is checked against the bytes left before anything is allocated.

use super::frame::{check_fields, check_time, parse_title, Frame};
use crate::base::error::{Error, Result};
use std::path::Path;

fn bad(path: &Path, at: usize, reason: impl Into<String>) -> Error {
    Error::invalid(format!("{}: byte {at}", path.display()), "frame", reason)
}

/// A cursor over the bytes of a binary frame.
struct Cursor<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    /// The next non-empty text line (without its newline).
    fn line(&mut self, what: &str) -> Result<&'a str> {
        loop {
            let rest = &self.bytes[self.at..];
            if rest.is_empty() {
                return Err(bad(self.path, self.at, format!("file ends before {what}")));
            }
            let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let start = self.at;
            self.at += (len + 1).min(rest.len());
            let l = std::str::from_utf8(&rest[..len])
                .map_err(|_| bad(self.path, start, format!("{what}: not a text line")))?
                .trim();
            if !l.is_empty() {
                return Ok(l);
            }
        }
    }

    /// The next `count` values of `width` bytes, then the block's newline.
    fn block(&mut self, count: usize, width: usize, what: &str) -> Result<&'a [u8]> {
        let len = count
            .checked_mul(width)
            .filter(|&l| l <= self.bytes.len() - self.at)
            .ok_or_else(|| {
                bad(
                    self.path,
                    self.at,
                    format!("{what}: {count} values exceed the file"),
                )
            })?;
        let b = &self.bytes[self.at..self.at + len];
        self.at += len;
        if self.bytes.get(self.at) == Some(&b'\n') {
            self.at += 1;
        }
        Ok(b)
    }

    /// `count` big-endian f64.
    fn f64s(&mut self, count: usize, what: &str) -> Result<Vec<f64>> {
        let b = self.block(count, 8, what)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_be_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }

    /// `count` big-endian i32.
    fn i32s(&mut self, count: usize, what: &str) -> Result<Vec<i32>> {
        let b = self.block(count, 4, what)?;
        Ok(b.chunks_exact(4)
            .map(|c| i32::from_be_bytes(c.try_into().unwrap_or([0; 4])))
            .collect())
    }
}

/// Whether the bytes are a legacy VTK file in BINARY (its third line).
pub(super) fn is_binary(bytes: &[u8]) -> bool {
    bytes
        .split(|&b| b == b'\n')
        .nth(2)
        .is_some_and(|l| l.trim_ascii() == b"BINARY")
}

/// The count in word `k` of a header line.
fn count(c: &Cursor<'_>, w: &[&str], k: usize, l: &str) -> Result<usize> {
    w.get(k)
        .and_then(|s| s.parse::<usize>().ok())
        .ok_or_else(|| {
            bad(
                c.path,
                c.at,
                format!("`{}`: no count", crate::base::error::echo(l)),
            )
        })
}

/// Parses a binary frame (`path` is for messages).
pub(super) fn parse(path: &Path, bytes: &[u8]) -> Result<Frame> {
    let mut c = Cursor { path, bytes, at: 0 };
    if !c.line("the header")?.starts_with("# vtk DataFile") {
        return Err(bad(path, 0, "not a VTK file"));
    }
    let (step, time_ns) = parse_title(path, 2, c.line("the title")?)?;
    let mut f = Frame {
        path: path.to_path_buf(),
        step,
        time_ns,
        ..Frame::default()
    };
    let mut n = None;
    while c.at < bytes.len() {
        let l = match c.line("a section") {
            Ok(l) => l,
            Err(_) if c.at >= bytes.len() => break,
            Err(e) => return Err(e),
        };
        section(&mut c, &mut f, &mut n, l)?;
    }
    check_fields(path, f)
}

/// One section of a binary frame, from its header line `l`.
fn section(c: &mut Cursor<'_>, f: &mut Frame, n: &mut Option<usize>, l: &str) -> Result<()> {
    let w: Vec<&str> = l.split_whitespace().collect();
    let points = |c: &Cursor<'_>| {
        n.ok_or_else(|| {
            bad(
                c.path,
                c.at,
                format!("`{}` before POINTS", crate::base::error::echo(l)),
            )
        })
    };
    match w[0] {
        "BINARY" | "DATASET" | "LOOKUP_TABLE" => {}
        "POINTS" => {
            let k = count(c, &w, 1, l)?;
            f.pos = points_section(c, k)?;
            *n = Some(k);
        }
        "LINES" => {
            let k = count(c, &w, 1, l)?;
            let np = points(c)? as i64;
            lines_section(c, f, k, np)?;
        }
        "POINT_DATA" => {
            if Some(count(c, &w, 1, l)?) != *n {
                return Err(bad(c.path, c.at, "POINT_DATA count differs from POINTS"));
            }
        }
        "VECTORS" => {
            let k = points(c)?;
            c.f64s(k.saturating_mul(3), "VECTORS")?;
        }
        "SCALARS" => scalars(c, f, points(c)?, &w, l)?,
        "FIELD" => {
            for _ in 0..count(c, &w, 2, l)? {
                field_array(c, f)?;
            }
        }
        _ => {
            return Err(bad(
                c.path,
                c.at,
                format!("unexpected `{}`", crate::base::error::echo(l)),
            ))
        }
    }
    Ok(())
}

/// The `k` points of a POINTS section, every coordinate finite.
fn points_section(c: &mut Cursor<'_>, k: usize) -> Result<Vec<[f64; 3]>> {
    let v = c.f64s(k.saturating_mul(3), "POINTS")?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad(c.path, c.at, "POINTS: a coordinate is not finite"));
    }
    Ok(v.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect())
}

/// The `k` lines of a LINES section into `f`, each `2 i j` with `i` and
/// `j` below `np`.
fn lines_section(c: &mut Cursor<'_>, f: &mut Frame, k: usize, np: i64) -> Result<()> {
    let v = c.i32s(k.saturating_mul(3), "LINES")?;
    for t in v.chunks_exact(3) {
        let ok = |x: i32| (0..np).contains(&(x as i64));
        if t[0] != 2 || !ok(t[1]) || !ok(t[2]) {
            return Err(bad(
                c.path,
                c.at,
                "LINES: expected `2 i j` with node indices in range",
            ));
        }
        f.lines.push((t[1] as u32, t[2] as u32));
    }
    Ok(())
}

/// One array of a FIELD block (`NAME components tuples type`, then its
/// values; VTK's legacy format): a `TIME` array must hold the title's
/// time, others are read past.
fn field_array(c: &mut Cursor<'_>, f: &Frame) -> Result<()> {
    let l = c.line("a field data array")?;
    let w: Vec<&str> = l.split_whitespace().collect();
    let values = count(c, &w, 1, l)?.saturating_mul(count(c, &w, 2, l)?);
    let v = match w.get(3).copied() {
        Some("double") => c.f64s(values, "field data")?,
        Some("int") => c
            .i32s(values, "field data")?
            .into_iter()
            .map(f64::from)
            .collect(),
        _ => {
            return Err(bad(
                c.path,
                c.at,
                format!(
                    "field data `{}`: expected double or int",
                    crate::base::error::echo(l)
                ),
            ))
        }
    };
    check_time(c.path, 0, w.first().copied(), &v, f.time_ns)
}

/// A SCALARS section of `np` values (its LOOKUP_TABLE line first).
fn scalars(c: &mut Cursor<'_>, f: &mut Frame, np: usize, w: &[&str], l: &str) -> Result<()> {
    let lookup = c.line("LOOKUP_TABLE")?;
    if !lookup.starts_with("LOOKUP_TABLE") {
        return Err(bad(
            c.path,
            c.at,
            format!("`{}` without LOOKUP_TABLE", crate::base::error::echo(l)),
        ));
    }
    let name = w.get(1).copied().unwrap_or("");
    match w.get(2).copied() {
        Some("double") => {
            let v = c.f64s(np, name)?;
            if v.iter().any(|x| x.is_nan()) {
                return Err(bad(c.path, c.at, format!("{name}: a value is NaN")));
            }
            match name {
                "damage" => f.damage = v,
                "log10_strain_energy_density" => f.log_sed = v,
                _ => {}
            }
        }
        Some("int") => {
            let v: Vec<i64> = c.i32s(np, name)?.into_iter().map(i64::from).collect();
            match name {
                "fiber" => f.body = v,
                "material" => f.material = v,
                _ => {}
            }
        }
        _ => {
            return Err(bad(
                c.path,
                c.at,
                format!("`{}`: expected double or int", crate::base::error::echo(l)),
            ))
        }
    }
    Ok(())
}
