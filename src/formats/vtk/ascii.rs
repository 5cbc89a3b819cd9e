//! The reader of a frame in legacy VTK ASCII (`run.frame_format =
//! "ascii"`, [`super::write_ascii`]): line by line, every count checked
//! against the text's length before anything is reserved for it.

use super::frame::{bad, check_fields, check_time, parse_title, Frame};
use crate::base::error::Result;
use std::path::Path;

/// Parses the text of an ASCII frame (`path` is for messages).
pub(super) fn parse(path: &Path, text: &str) -> Result<Frame> {
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l));
    let mut next = |what: &str| -> Result<(usize, &str)> {
        lines
            .next()
            .ok_or_else(|| bad(path, 0, format!("file ends before {what}")))
    };
    let (_, magic) = next("the header")?;
    if !magic.starts_with("# vtk DataFile") {
        return Err(bad(path, 1, "not a VTK file"));
    }
    let (ln, title) = next("the title")?;
    let (step, time_ns) = parse_title(path, ln, title)?;
    let mut r = FrameReader {
        path,
        text_len: text.len(),
        f: Frame {
            path: path.to_path_buf(),
            step,
            time_ns,
            ..Frame::default()
        },
        n: None,
        field: None,
        want: 0,
        scal: Vec::new(),
        sec: Sec::None,
        fields_left: 0,
    };
    for (ln, l) in lines {
        let l = l.trim();
        if l.is_empty() {
            continue;
        }
        if r.want == 0 {
            r.header(ln, l)?;
        } else {
            r.row(ln, l)?;
        }
    }
    r.finish()
}

/// The section of a frame file being read: points, lines, or a named
/// scalar.
#[derive(PartialEq)]
enum Sec {
    None,
    Points,
    Lines,
    Vectors,
    Scalars,
    /// The header line of a field-data array.
    FieldArray,
    /// The values of a field-data array.
    FieldValues,
}

/// [`parse`] between lines: the frame so far, the section being
/// read and how many of its rows are still to come.
struct FrameReader<'a> {
    /// The file, for messages.
    path: &'a Path,
    /// The text's length: no count may exceed it.
    text_len: usize,
    /// The frame read so far.
    f: Frame,
    /// The POINTS count, once read.
    n: Option<usize>,
    /// The name of the scalar being read.
    field: Option<String>,
    /// Rows of the current section still to come.
    want: usize,
    /// The values of the scalar being read.
    scal: Vec<f64>,
    /// The section being read.
    sec: Sec,
    /// Field-data arrays still to come after the current one.
    fields_left: usize,
}

impl FrameReader<'_> {
    /// Stores the scalar just read under its name (unknown names are
    /// dropped).
    fn finish_scalar(&mut self, name: &str) {
        let v = std::mem::take(&mut self.scal);
        let f = &mut self.f;
        match name {
            "damage" => f.damage = v,
            "log10_strain_energy_density" => f.log_sed = v,
            "fiber" => f.body = v.iter().map(|x| *x as i64).collect(),
            "material" => f.material = v.iter().map(|x| *x as i64).collect(),
            _ => {}
        }
    }

    /// The count `word` of header line `l` (number `ln`): a number no
    /// larger than the text's length (a larger one is corrupt).
    fn count(&self, ln: usize, l: &str, word: Option<&str>) -> Result<usize> {
        let path = self.path;
        let v = word.and_then(|s| s.parse::<usize>().ok()).ok_or_else(|| {
            bad(
                path,
                ln,
                format!("`{}`: no count", crate::base::error::echo(l)),
            )
        })?;
        if v > self.text_len {
            return Err(bad(path, ln, format!("count {v} exceeds the file")));
        }
        Ok(v)
    }

    /// A line where no section wants rows: ends a scalar being read and
    /// starts the section the line names.
    fn header(&mut self, ln: usize, l: &str) -> Result<()> {
        if self.sec == Sec::Scalars {
            if let Some(name) = self.field.take() {
                self.finish_scalar(&name);
            }
        }
        self.sec = Sec::None;
        let path = self.path;
        let w: Vec<&str> = l.split_whitespace().collect();
        let count = |k: usize| self.count(ln, l, w.get(k).copied());
        match w[0] {
            "ASCII" | "DATASET" => {}
            "POINTS" | "LINES" => self.geometry_header(ln, l, &w)?,
            "POINT_DATA" | "VECTORS" | "SCALARS" => self.point_data_header(ln, l, &w)?,
            "LOOKUP_TABLE" => {}
            "FIELD" => {
                self.fields_left = count(2)?;
                if self.fields_left > 0 {
                    self.fields_left -= 1;
                    self.sec = Sec::FieldArray;
                    self.want = 1;
                }
            }
            _ => {
                return Err(bad(
                    path,
                    ln,
                    format!("unexpected `{}`", crate::base::error::echo(l)),
                ))
            }
        }
        Ok(())
    }

    /// A `POINTS` or `LINES` header line `l` (words `w`): the section
    /// and its count of rows.
    fn geometry_header(&mut self, ln: usize, l: &str, w: &[&str]) -> Result<()> {
        let c = self.count(ln, l, w.get(1).copied())?;
        if w[0] == "POINTS" {
            self.n = Some(c);
            self.want = c;
            self.sec = Sec::Points;
            self.f.pos.reserve(c);
        } else {
            self.want = c;
            self.sec = Sec::Lines;
            self.f.lines.reserve(self.want);
        }
        Ok(())
    }

    /// A `POINT_DATA`, `VECTORS` or `SCALARS` header line `l` (words
    /// `w`): point data, one row a node.
    fn point_data_header(&mut self, ln: usize, l: &str, w: &[&str]) -> Result<()> {
        let path = self.path;
        match w[0] {
            "POINT_DATA" => {
                if Some(self.count(ln, l, w.get(1).copied())?) != self.n {
                    return Err(bad(path, ln, "POINT_DATA count differs from POINTS"));
                }
            }
            "VECTORS" => {
                self.want = self
                    .n
                    .ok_or_else(|| bad(path, ln, "VECTORS before POINTS"))?;
                self.sec = Sec::Vectors;
            }
            _ => {
                self.want = self
                    .n
                    .ok_or_else(|| bad(path, ln, "SCALARS before POINTS"))?;
                self.field = w.get(1).map(|s| s.to_string());
                self.sec = Sec::Scalars;
                self.scal.clear();
            }
        }
        Ok(())
    }

    /// A line of field data (`FIELD FieldData N`, VTK's legacy format):
    /// an array's header `NAME components tuples type`, or some of its
    /// values. A `TIME` array must hold the title's time.
    fn field_row(&mut self, ln: usize, l: &str) -> Result<()> {
        let path = self.path;
        let w: Vec<&str> = l.split_whitespace().collect();
        if self.sec == Sec::FieldArray {
            let comps = self.count(ln, l, w.get(1).copied())?;
            let tuples = self.count(ln, l, w.get(2).copied())?;
            self.field = w.first().map(|s| s.to_string());
            self.want = comps.saturating_mul(tuples);
            if self.want > self.text_len {
                return Err(bad(path, ln, "field data count exceeds the file"));
            }
            self.sec = Sec::FieldValues;
            self.scal.clear();
        } else {
            for s in &w {
                let v = s.parse::<f64>().map_err(|_| {
                    bad(
                        path,
                        ln,
                        format!("`{}` is not a number", crate::base::error::echo(s)),
                    )
                })?;
                self.scal.push(v);
            }
            self.want = self
                .want
                .checked_sub(w.len())
                .ok_or_else(|| bad(path, ln, "more field data values than its header counts"))?;
        }
        if self.want == 0 {
            check_time(path, ln, self.field.as_deref(), &self.scal, self.f.time_ns)?;
            self.field = None;
            self.scal.clear();
            self.sec = Sec::None;
            if self.fields_left > 0 {
                self.fields_left -= 1;
                self.sec = Sec::FieldArray;
                self.want = 1;
            }
        }
        Ok(())
    }

    /// A row of the current section (vectors are checked, not kept).
    fn row(&mut self, ln: usize, l: &str) -> Result<()> {
        if self.sec == Sec::Scalars && l.starts_with("LOOKUP_TABLE") {
            return Ok(());
        }
        if matches!(self.sec, Sec::FieldArray | Sec::FieldValues) {
            return self.field_row(ln, l);
        }
        let path = self.path;
        let nums = || numbers(path, ln, l);
        match self.sec {
            Sec::Points | Sec::Vectors => {
                let v = nums()?;
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(bad(path, ln, "expected three finite numbers"));
                }
                if self.sec == Sec::Points {
                    self.f.pos.push([v[0], v[1], v[2]]);
                }
            }
            Sec::Lines => {
                let v = nums()?;
                let np = self.f.pos.len() as f64;
                if v.len() != 3
                    || v[0] != 2.0
                    || !(0.0..np).contains(&v[1])
                    || !(0.0..np).contains(&v[2])
                {
                    return Err(bad(path, ln, "expected `2 i j` with node indices in range"));
                }
                self.f.lines.push((v[1] as u32, v[2] as u32));
            }
            Sec::Scalars => {
                let v = nums()?;
                if v.len() != 1 || v[0].is_nan() {
                    return Err(bad(path, ln, "expected one number"));
                }
                self.scal.push(v[0]);
            }
            Sec::None | Sec::FieldArray | Sec::FieldValues => {
                return Err(bad(
                    path,
                    ln,
                    format!("unexpected `{}`", crate::base::error::echo(l)),
                ))
            }
        }
        self.want -= 1;
        Ok(())
    }

    /// The frame, once the text has ended: every section complete and
    /// every point-data field there, one value a node.
    fn finish(mut self) -> Result<Frame> {
        let path = self.path;
        if self.want != 0 {
            return Err(bad(path, 0, format!("file ends {} rows short", self.want)));
        }
        if let Some(name) = self.field.take() {
            self.finish_scalar(&name);
        }
        check_fields(path, self.f)
    }
}

/// The numbers of row `l` (number `ln` of `path`).
fn numbers(path: &Path, ln: usize, l: &str) -> Result<Vec<f64>> {
    l.split_whitespace()
        .map(|s| {
            s.parse::<f64>().map_err(|_| {
                bad(
                    path,
                    ln,
                    format!("`{}` is not a number", crate::base::error::echo(s)),
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::TINY;
    use super::*;

    #[test]
    fn parses_a_frame() {
        let f = parse(Path::new("t.vtk"), TINY).unwrap();
        assert_eq!((f.step, f.time_ns), (5, 0.25));
        assert_eq!(f.pos.len(), 3);
        assert_eq!(f.lines, vec![(0, 1)]);
        assert_eq!(f.damage, vec![0.0, 0.5, 1.0]);
        assert_eq!(f.log_sed, vec![-3.0, -2.0, -30.0]);
    }

    /// A frame with the time as field data (as the writers write it) and
    /// one of two arrays, the other not TIME, reads as the frame without.
    #[test]
    fn parses_field_data_and_checks_its_time() {
        let with = |field: &str| TINY.replacen("POINTS", &format!("{field}POINTS"), 1);
        for field in [
            "FIELD FieldData 1\nTIME 1 1 double\n0.25\n",
            "FIELD FieldData 2\nCYCLE 1 1 int\n5\nTIME 1 1 double\n0.25\n",
        ] {
            let f = parse(Path::new("t.vtk"), &with(field)).unwrap();
            assert_eq!((f.step, f.time_ns, f.pos.len()), (5, 0.25, 3), "{field}");
            assert_eq!(f.damage, vec![0.0, 0.5, 1.0]);
        }
        let e = parse(
            Path::new("t.vtk"),
            &with("FIELD FieldData 1\nTIME 1 1 double\n0.5\n"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("TIME") && e.contains("0.25"), "{e}");
        let e = parse(
            Path::new("t.vtk"),
            &with("FIELD FieldData 1\nTIME 1 2 double\n0.25\n"),
        );
        assert!(e.is_err());
    }

    #[test]
    fn refuses_broken_frames() {
        for (from, to, needle) in [
            ("2 0 1", "2 0 7", "node indices"),
            ("POINTS 3", "POINTS 4", "`LINES` is not a number"),
            ("step 5", "step x", "not a count"),
            ("-2\n", "abc\n", "not a number"),
            ("SCALARS damage", "SCALARS other", "`damage` missing"),
        ] {
            let t = TINY.replacen(from, to, 1);
            let e = parse(Path::new("t.vtk"), &t).unwrap_err().to_string();
            assert!(e.contains(needle), "{from} -> {to}: {e}");
        }
        let short = &TINY[..TINY.len() - 2];
        let e = parse(Path::new("t.vtk"), short).unwrap_err().to_string();
        assert!(e.contains("1 rows short"), "{e}");
        let cut = &TINY[..TINY.len() / 2];
        assert!(parse(Path::new("t.vtk"), cut).is_err());
    }
}
