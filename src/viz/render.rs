//! Pictures of a run's frames in the style of the paper's figures 3–5:
//! the intact bonds as lines at the nodes' current positions, coloured by
//! log10 of the strain-energy density (or damage, or body), with a colour
//! bar, a length scale and a time stamp. Broken bonds are not drawn, so
//! cracks and fragments show as gaps.
//!
//! The input is the run's own `frame_NNNN.vtk` files
//! ([`crate::output::run_files::write_frame_vtk`]): points, intact bonds
//! as lines, and point data `damage`, `log10_strain_energy_density`,
//! `fiber` and `material`.

use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One frame as `write_frame_vtk` writes it.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// The file it was read from.
    pub path: PathBuf,
    /// Step of the frame.
    pub step: u64,
    /// Simulated time, ns.
    pub time_ns: f64,
    /// Current positions, nm.
    pub pos: Vec<[f64; 3]>,
    /// Intact bonds (0-based node indices, i < j).
    pub lines: Vec<(u32, u32)>,
    /// Damage per node (broken fraction of its bonds).
    pub damage: Vec<f64>,
    /// log10 of the strain-energy density per node, aJ/nm³ = GPa
    /// (floored at 1e-30).
    pub log_sed: Vec<f64>,
    /// Body (fiber or CNT) index per node.
    pub body: Vec<i64>,
    /// Material index per node.
    pub material: Vec<i64>,
}

fn bad(path: &Path, line: usize, reason: impl Into<String>) -> Error {
    Error::invalid(format!("{}: line {line}", path.display()), "frame", reason)
}

impl Frame {
    /// Reads a frame file, with an error naming the file and line on
    /// anything it does not expect.
    /// ASCII or BINARY (legacy VTK, as `run.frame_format` writes it).
    pub fn read(path: &Path) -> Result<Frame> {
        let bytes = crate::input::read_bytes(path, "frame", crate::input::MAX_LAMMPS_BYTES)?;
        if super::frame_binary::is_binary(&bytes) {
            return super::frame_binary::parse(path, &bytes, |t| parse_title(path, 2, t));
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| bad(path, 0, "neither UTF-8 text nor a BINARY frame"))?;
        Frame::parse(path, &text)
    }

    /// Parses the text of a frame file (`path` is for messages).
    pub fn parse(path: &Path, text: &str) -> Result<Frame> {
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
}

/// The step and time of a frame's title line, "perinet frame step N t = T ns".
fn parse_title(path: &Path, ln: usize, title: &str) -> Result<(u64, f64)> {
    let w: Vec<&str> = title.split_whitespace().collect();
    match w.as_slice() {
        ["perinet", "frame", "step", s, "t", "=", t, "ns"] => {
            let step = s.parse().map_err(|_| {
                bad(
                    path,
                    ln,
                    format!("step `{}` is not a count", crate::error::echo(s)),
                )
            })?;
            let time_ns = t
                .parse::<f64>()
                .ok()
                .filter(|t| t.is_finite())
                .ok_or_else(|| {
                    bad(
                        path,
                        ln,
                        format!("time `{}` is not a number", crate::error::echo(t)),
                    )
                })?;
            Ok((step, time_ns))
        }
        _ => Err(bad(
            path,
            ln,
            format!(
                "`{}` is not a perinet frame title",
                crate::error::echo(title)
            ),
        )),
    }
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
}

/// [`Frame::parse`] between lines: the frame so far, the section being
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

    /// A line where no section wants rows: ends a scalar being read and
    /// starts the section the line names.
    fn header(&mut self, ln: usize, l: &str) -> Result<()> {
        if self.sec == Sec::Scalars {
            if let Some(name) = self.field.take() {
                self.finish_scalar(&name);
            }
        }
        self.sec = Sec::None;
        let (path, text_len) = (self.path, self.text_len);
        let w: Vec<&str> = l.split_whitespace().collect();
        let count = |k: usize| -> Result<usize> {
            let v = w
                .get(k)
                .and_then(|s| s.parse::<usize>().ok())
                .ok_or_else(|| bad(path, ln, format!("`{}`: no count", crate::error::echo(l))))?;
            // A count beyond the file's own length is corrupt.
            if v > text_len {
                return Err(bad(path, ln, format!("count {v} exceeds the file")));
            }
            Ok(v)
        };
        match w[0] {
            "ASCII" | "DATASET" => {}
            "POINTS" => {
                let c = count(1)?;
                self.n = Some(c);
                self.want = c;
                self.sec = Sec::Points;
                self.f.pos.reserve(c);
            }
            "LINES" => {
                self.want = count(1)?;
                self.sec = Sec::Lines;
                self.f.lines.reserve(self.want);
            }
            "POINT_DATA" => {
                if Some(count(1)?) != self.n {
                    return Err(bad(path, ln, "POINT_DATA count differs from POINTS"));
                }
            }
            "VECTORS" => {
                self.want = self
                    .n
                    .ok_or_else(|| bad(path, ln, "VECTORS before POINTS"))?;
                self.sec = Sec::Vectors;
            }
            "SCALARS" => {
                self.want = self
                    .n
                    .ok_or_else(|| bad(path, ln, "SCALARS before POINTS"))?;
                self.field = w.get(1).map(|s| s.to_string());
                self.sec = Sec::Scalars;
                self.scal.clear();
            }
            "LOOKUP_TABLE" => {}
            _ => {
                return Err(bad(
                    path,
                    ln,
                    format!("unexpected `{}`", crate::error::echo(l)),
                ))
            }
        }
        Ok(())
    }

    /// A row of the current section (vectors are checked, not kept).
    fn row(&mut self, ln: usize, l: &str) -> Result<()> {
        if self.sec == Sec::Scalars && l.starts_with("LOOKUP_TABLE") {
            return Ok(());
        }
        let path = self.path;
        let nums = || -> Result<Vec<f64>> {
            l.split_whitespace()
                .map(|s| {
                    s.parse::<f64>().map_err(|_| {
                        bad(
                            path,
                            ln,
                            format!("`{}` is not a number", crate::error::echo(s)),
                        )
                    })
                })
                .collect()
        };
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
            Sec::None => {
                return Err(bad(
                    path,
                    ln,
                    format!("unexpected `{}`", crate::error::echo(l)),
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

/// The frame if it has nodes and every point-data field is there, one
/// value a node (an error naming the first that is not). A frame of no
/// nodes (its header alone, or `POINTS 0`) is refused: perinet writes
/// every node of its run.
pub(super) fn check_fields(path: &Path, f: Frame) -> Result<Frame> {
    let np = f.pos.len();
    if np == 0 {
        return Err(bad(
            path,
            0,
            "no nodes (no POINTS section, or POINTS 0): a truncated frame",
        ));
    }
    for (name, len) in [
        ("damage", f.damage.len()),
        ("log10_strain_energy_density", f.log_sed.len()),
        ("fiber", f.body.len()),
        ("material", f.material.len()),
    ] {
        if len != np {
            return Err(bad(
                path,
                0,
                format!("point data `{name}` missing or of length {len}, not {np}"),
            ));
        }
    }
    Ok(f)
}

/// Refuses a frame whose node count is not `nodes`, the node count of the
/// run's scene (`scene` names it), naming the frame and both counts.
pub fn check_node_counts(frames: &[Frame], nodes: usize, scene: &Path) -> Result<()> {
    match frames.iter().find(|f| f.pos.len() != nodes) {
        Some(f) => Err(bad(
            &f.path,
            0,
            format!(
                "{} nodes, but the run's scene {} has {nodes}: not a frame of this run (or a truncated one)",
                f.pos.len(),
                scene.display()
            ),
        )),
        None => Ok(()),
    }
}

/// The direction a picture looks from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Looking down −z: (x, y).
    Top,
    /// Looking along +y: (x, z).
    Side,
    /// Oblique: rotated 35° about z, tilted 60° from the z axis (as the
    /// network preview).
    Iso,
}

impl std::str::FromStr for View {
    type Err = Error;
    fn from_str(s: &str) -> Result<View> {
        match s {
            "top" => Ok(View::Top),
            "side" => Ok(View::Side),
            "iso" => Ok(View::Iso),
            _ => Err(Error::invalid("--view", s, "expected top, side or iso")),
        }
    }
}

impl View {
    /// Projects a point to (right, up), nm.
    pub fn project(self, p: &[f64; 3]) -> (f64, f64) {
        match self {
            View::Top => (p[0], p[1]),
            View::Side => (p[0], p[2]),
            View::Iso => {
                let (s, c) = 35f64.to_radians().sin_cos();
                let (x, y) = (c * p[0] - s * p[1], s * p[0] + c * p[1]);
                let (ts, tc) = 60f64.to_radians().sin_cos();
                (x, y * tc + p[2] * ts)
            }
        }
    }

    /// The depth coordinate (larger is nearer the viewer), for draw order
    /// and the half cut.
    fn depth(self, p: &[f64; 3]) -> f64 {
        match self {
            View::Top => p[2],
            View::Side => -p[1],
            View::Iso => {
                let (s, c) = 35f64.to_radians().sin_cos();
                let y = s * p[0] + c * p[1];
                let (ts, tc) = 60f64.to_radians().sin_cos();
                -y * ts + p[2] * tc
            }
        }
    }
}

/// What colours the lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorBy {
    /// log10 of the strain-energy density (GPa), the paper's colouring.
    LogStrainEnergy,
    /// Damage, 0 to 1.
    Damage,
    /// Body (fiber or CNT), a cycle of colours.
    Body,
}

impl std::str::FromStr for ColorBy {
    type Err = Error;
    fn from_str(s: &str) -> Result<ColorBy> {
        match s {
            "log-strain-energy" => Ok(ColorBy::LogStrainEnergy),
            "damage" => Ok(ColorBy::Damage),
            "body" => Ok(ColorBy::Body),
            _ => Err(Error::invalid(
                "--color",
                s,
                "expected log-strain-energy, damage or body",
            )),
        }
    }
}

/// How to draw.
#[derive(Clone, Debug)]
pub struct Style {
    /// View direction.
    pub view: View,
    /// Colouring.
    pub color: ColorBy,
    /// Keep only the far half (depth below the middle of the frame's
    /// extent), except nodes whose material is in `whole`: the paper's
    /// half-system cut of Test 3.
    pub cut: bool,
    /// Materials never cut (the CNTs).
    pub whole: Vec<i64>,
    /// Picture size, pixels.
    pub size: (u32, u32),
    /// Colour range (log10 GPa for the strain energy); `None`: from the
    /// frames drawn together (2nd to 99.5th percentile).
    pub range: Option<(f64, f64)>,
    /// Drawn extent in projected coordinates, nm ((x0, x1), (y0, y1));
    /// `None`: the frames' own.
    pub extent: Option<((f64, f64), (f64, f64))>,
    /// Title (the time stamp is added).
    pub title: String,
}

impl Default for Style {
    fn default() -> Style {
        Style {
            view: View::Iso,
            color: ColorBy::LogStrainEnergy,
            cut: false,
            whole: Vec::new(),
            size: (1000, 760),
            range: None,
            extent: None,
            title: String::new(),
        }
    }
}

/// Viridis, sampled at nine stops (matplotlib's table), interpolated.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let u = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |p: u8, q: u8| (p as f64 + u * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The value a node is coloured by.
fn value(f: &Frame, by: ColorBy, i: usize) -> f64 {
    match by {
        ColorBy::LogStrainEnergy => f.log_sed[i],
        ColorBy::Damage => f.damage[i],
        ColorBy::Body => f.body[i] as f64,
    }
}

/// The nodes kept by the style's cut (all when it has none).
fn kept(f: &Frame, s: &Style) -> Vec<bool> {
    if !s.cut || f.pos.is_empty() {
        return vec![true; f.pos.len()];
    }
    let d: Vec<f64> = f.pos.iter().map(|p| s.view.depth(p)).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let mid = 0.5 * (lo + hi);
    (0..f.pos.len())
        .map(|i| d[i] <= mid || s.whole.contains(&f.material[i]))
        .collect()
}

/// Decades of strain-energy density the default colour bar spans at most.
pub const SED_DECADES: f64 = 6.0;

/// The colour range for `frames` drawn together: the style's, or the 2nd
/// to 99.5th percentile of the drawn nodes' values (log strain energy
/// above the 1e-30 floor only); damage is always 0 to 1.
pub fn color_range(frames: &[&Frame], s: &Style) -> (f64, f64) {
    if let Some(r) = s.range {
        return r;
    }
    match s.color {
        ColorBy::Damage => (0.0, 1.0),
        ColorBy::Body => (0.0, 1.0),
        ColorBy::LogStrainEnergy => {
            let mut v: Vec<f64> = frames
                .iter()
                .flat_map(|f| f.log_sed.iter().copied())
                .filter(|x| x.is_finite() && *x > -29.0)
                .collect();
            if v.is_empty() {
                return (-6.0, 0.0);
            }
            v.sort_by(f64::total_cmp);
            let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
            // At most SED_DECADES decades below the top: unloaded nodes
            // (held grips, free fragments) would otherwise stretch the bar.
            let b = q(0.995).ceil();
            let a = q(0.02).floor().max(b - SED_DECADES);
            (a, if b > a { b } else { a + 1.0 })
        }
    }
}

/// The projected extent of `frames` drawn together (nm): the 0.5th to
/// 99.5th percentile of every frame's nodes in each direction (so a few
/// fragments flying off do not shrink the picture; what falls outside is
/// clipped), padded 5 %.
pub fn extent(frames: &[&Frame], s: &Style) -> ((f64, f64), (f64, f64)) {
    if let Some(e) = s.extent {
        return e;
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for f in frames {
        let keep = kept(f, s);
        let (mut xs, mut ys): (Vec<f64>, Vec<f64>) = f
            .pos
            .iter()
            .zip(keep)
            .filter(|(_, k)| *k)
            .map(|(p, _)| s.view.project(p))
            .unzip();
        if xs.is_empty() {
            continue;
        }
        xs.sort_by(f64::total_cmp);
        ys.sort_by(f64::total_cmp);
        let q = |v: &[f64], p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        let (lo, hi) = (0.005, 0.995);
        x0 = x0.min(q(&xs, lo));
        x1 = x1.max(q(&xs, hi));
        y0 = y0.min(q(&ys, lo));
        y1 = y1.max(q(&ys, hi));
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = 0.05 * (x1 - x0).max(y1 - y0).max(1e-9);
    ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
}

/// A round length for the scale bar: 1, 2 or 5 × 10^k nm, about a fifth of
/// `span`.
pub(crate) fn scale_length(span: f64) -> f64 {
    let target = span / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|l| *l <= target)
        .unwrap_or(p)
}

/// Draws a length scale: a bar of `len` nm (`scale` pixels a nm) from
/// `(bx, by)` rightwards, labelled above in `font_size`; returns the bar's
/// length in pixels.
pub(crate) fn draw_scale_bar(
    area: &super::Area,
    len: f64,
    scale: f64,
    (bx, by): (i32, i32),
    font_size: u32,
) -> std::result::Result<i32, Box<dyn std::error::Error>> {
    let lp = (len * scale).round() as i32;
    area.draw(&PathElement::new(
        vec![(bx, by), (bx + lp, by)],
        BLACK.stroke_width(3),
    ))?;
    area.draw(&Text::new(
        format!("{} nm", super::chart::short(len)),
        (bx, by - 22),
        (super::font::FAMILY, font_size).into_font().color(&BLACK),
    ))?;
    Ok(lp)
}

/// The layout of a frame picture (title band on top, colour bar on the
/// right) and the map from projected nm to its pixels.
struct Canvas {
    /// Picture size, pixels.
    w: i32,
    h: i32,
    /// Title band height, colour-bar band width, margin, pixels.
    top: i32,
    right: i32,
    margin: i32,
    /// Plot box size, pixels.
    pw: i32,
    ph: i32,
    /// Pixels a nm.
    scale: f64,
    /// Centre of the extent, nm, and its pixel.
    cx: f64,
    cy: f64,
    ox: i32,
    oy: i32,
}

impl Canvas {
    fn new((w, h): (u32, u32), ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64))) -> Canvas {
        let (top, right, margin) = (56i32, 130i32, 20i32);
        let (pw, ph) = (w as i32 - right - 2 * margin, h as i32 - top - 2 * margin);
        Canvas {
            w: w as i32,
            h: h as i32,
            top,
            right,
            margin,
            pw,
            ph,
            scale: (pw as f64 / (x1 - x0)).min(ph as f64 / (y1 - y0)),
            cx: 0.5 * (x0 + x1),
            cy: 0.5 * (y0 + y1),
            ox: margin + pw / 2,
            oy: top + margin + ph / 2,
        }
    }

    /// The pixel of a projected point.
    fn px(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (
            self.ox + ((x - self.cx) * self.scale).round() as i32,
            self.oy - ((y - self.cy) * self.scale).round() as i32,
        )
    }

    /// Whether a pixel lies in the plot box.
    fn inside(&self, (x, y): (i32, i32)) -> bool {
        let (m, t) = (self.margin, self.top);
        (m..=m + self.pw).contains(&x) && (t + m..=t + m + self.ph).contains(&y)
    }
}

/// One frame being drawn: the picture, its layout, the frame and style,
/// the nodes the cut keeps and the colour range.
struct Painter<'a, 'b> {
    root: &'a super::Area<'b>,
    c: Canvas,
    f: &'a Frame,
    s: &'a Style,
    keep: Vec<bool>,
    range: (f64, f64),
}

impl Painter<'_, '_> {
    /// The colour of value `v` (or, coloured by body, of body `body`).
    fn colour(&self, v: f64, body: i64) -> RGBColor {
        let (lo, hi) = self.range;
        match self.s.color {
            ColorBy::Body => super::chart::PALETTE[(body.rem_euclid(8)) as usize],
            _ => viridis((v - lo) / (hi - lo)),
        }
    }

    /// Draws the intact bonds between kept nodes: with a cut (a volume
    /// seen through its cut face), far to near (painter's order), so that
    /// what lies in the cut plane is on top; otherwise by value, so the hot
    /// ones show.
    fn bonds(&self) -> super::DrawResult {
        let (f, s, c, keep) = (self.f, self.s, &self.c, &self.keep);
        let mut segs: Vec<(f64, f64, u32, u32)> = f
            .lines
            .iter()
            .filter(|(i, j)| keep[*i as usize] && keep[*j as usize])
            .map(|&(i, j)| {
                let (a, b) = (i as usize, j as usize);
                let v = 0.5 * (value(f, s.color, a) + value(f, s.color, b));
                let d = 0.5 * (s.view.depth(&f.pos[a]) + s.view.depth(&f.pos[b]));
                (v, d, i, j)
            })
            .collect();
        if s.cut {
            segs.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)));
        } else {
            segs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        }
        for (v, _, i, j) in &segs {
            let col = self.colour(*v, f.body[*i as usize]);
            let (a, b) = (
                c.px(s.view.project(&f.pos[*i as usize])),
                c.px(s.view.project(&f.pos[*j as usize])),
            );
            if c.inside(a) && c.inside(b) {
                self.root
                    .draw(&PathElement::new(vec![a, b], col.stroke_width(1)))?;
            }
        }
        Ok(())
    }

    /// Draws the kept nodes left with no intact bond (free fragments of
    /// one node) as dots.
    fn lone_nodes(&self) -> super::DrawResult {
        let f = self.f;
        let mut has = vec![false; f.pos.len()];
        for (i, j) in &f.lines {
            has[*i as usize] = true;
            has[*j as usize] = true;
        }
        for i in (0..f.pos.len()).filter(|&i| self.keep[i] && !has[i]) {
            let col = self.colour(value(f, self.s.color, i), f.body[i]);
            let p = self.c.px(self.s.view.project(&f.pos[i]));
            if self.c.inside(p) {
                self.root.draw(&Circle::new(p, 1, col.filled()))?;
            }
        }
        Ok(())
    }

    /// Draws the title, the time stamp line, the length scale (bottom
    /// left, about a fifth of `x_span` nm) and the view's name.
    fn captions(&self, x_span: f64) -> super::DrawResult {
        let (root, c, f, s) = (self.root, &self.c, self.f, self.s);
        let font = super::font::FAMILY;
        let broken: usize = f.damage.iter().filter(|d| **d > 0.0).count();
        root.draw(&Text::new(
            s.title.clone(),
            (c.margin, 10),
            (font, 22).into_font().color(&BLACK),
        ))?;
        root.draw(&Text::new(
            format!(
                "t = {:.3} ns   step {}   {} nodes, {} intact bonds, {} damaged nodes",
                f.time_ns,
                f.step,
                f.pos.len(),
                f.lines.len(),
                broken
            ),
            (c.margin, 36),
            (font, 15).into_font().color(&RGBColor(60, 60, 60)),
        ))?;
        let (bx, by) = (c.margin + 10, c.h - c.margin - 6);
        let lp = draw_scale_bar(root, scale_length(x_span), c.scale, (bx, by), 15)?;
        let view = match s.view {
            View::Top => "view: top (x right, y up)",
            View::Side => "view: side (x right, z up)",
            View::Iso => "view: oblique",
        };
        root.draw(&Text::new(
            format!("{view}{}", if s.cut { ", half cut" } else { "" }),
            (bx + lp + 16, by - 8),
            (font, 13).into_font().color(&RGBColor(90, 90, 90)),
        ))?;
        Ok(())
    }

    /// Draws the colour bar on the right, with its ticks and name (or,
    /// coloured by body, the legend's heading).
    fn colour_bar(&self) -> super::DrawResult {
        let (root, c, s, (lo, hi)) = (self.root, &self.c, self.s, self.range);
        let font = super::font::FAMILY;
        let (bx0, bx1) = (c.w - c.right + 10, c.w - c.right + 34);
        let (bt, bb) = (c.top + c.margin + 20, c.h - c.margin - 40);
        if s.color == ColorBy::Body {
            root.draw(&Text::new(
                "colour: body".to_string(),
                (bx0, c.top + c.margin),
                (font, 14).into_font().color(&BLACK),
            ))?;
            return Ok(());
        }
        for y in bt..=bb {
            let t = (bb - y) as f64 / (bb - bt) as f64;
            root.draw(&PathElement::new(vec![(bx0, y), (bx1, y)], viridis(t)))?;
        }
        root.draw(&Rectangle::new(
            [(bx0, bt), (bx1, bb)],
            BLACK.stroke_width(1),
        ))?;
        // One tick a decade when the range is whole decades, else 5.
        let span = hi - lo;
        let ticks = if (span - span.round()).abs() < 1e-9 && (2.0..=10.0).contains(&span) {
            span.round() as i32
        } else {
            5
        };
        for k in 0..=ticks {
            let v = lo + (hi - lo) * k as f64 / ticks as f64;
            let y = bb - (bb - bt) * k / ticks;
            root.draw(&PathElement::new(vec![(bx1, y), (bx1 + 5, y)], BLACK))?;
            let label = match s.color {
                ColorBy::LogStrainEnergy if ticks as f64 == span => format!("{v:.0}"),
                ColorBy::LogStrainEnergy => format!("{v:.1}"),
                _ => format!("{v:.2}"),
            };
            root.draw(&Text::new(
                label,
                (bx1 + 8, y - 7),
                (font, 13).into_font().color(&BLACK),
            ))?;
        }
        let name = match s.color {
            ColorBy::LogStrainEnergy => "log10 strain energy\ndensity (GPa)",
            _ => "damage",
        };
        for (k, l) in name.lines().enumerate() {
            root.draw(&Text::new(
                l.to_string(),
                (bx0 - 12, c.top + c.margin - 22 + 16 * k as i32),
                (font, 13).into_font().color(&BLACK),
            ))?;
        }
        Ok(())
    }
}

/// Draws one frame to `path` (atomically), with colour range `range` and
/// projected extent `ext` (shared by frames that are to be compared).
pub fn draw_frame(
    path: &Path,
    f: &Frame,
    s: &Style,
    range: (f64, f64),
    ext: ((f64, f64), (f64, f64)),
) -> Result<()> {
    super::font::register();
    super::write_png_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, s.size).into_drawing_area();
        root.fill(&WHITE)?;
        let p = Painter {
            root: &root,
            c: Canvas::new(s.size, ext),
            f,
            s,
            keep: kept(f, s),
            range,
        };
        p.bonds()?;
        p.lone_nodes()?;
        let ((x0, x1), _) = ext;
        p.captions(x1 - x0)?;
        p.colour_bar()?;
        root.present()?;
        Ok(())
    })
}

/// The frames of a run directory (`frame_NNNN.vtk`), in order.
pub fn frame_files(run_dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(run_dir).map_err(|e| Error::io(run_dir, e))?;
    let mut v: Vec<PathBuf> = Vec::new();
    for e in rd {
        let e = e.map_err(|e| Error::io(run_dir, e))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with("frame_") && name.ends_with(".vtk") {
            v.push(e.path());
        }
    }
    v.sort();
    Ok(v)
}

/// Renders `frames` of a run with one colour range and extent (so that
/// they compare), each to `out/<frame stem>.png`; returns the files.
pub fn render_frames(frames: &[Frame], s: &Style, out: &Path) -> Result<Vec<PathBuf>> {
    let refs: Vec<&Frame> = frames.iter().collect();
    let range = color_range(&refs, s);
    let ext = extent(&refs, s);
    let mut written = Vec::new();
    for f in frames {
        let stem = f
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| format!("frame_step{}", f.step));
        let p = out.join(format!("{stem}.png"));
        draw_frame(&p, f, s, range, ext)?;
        written.push(p);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "# vtk DataFile Version 3.0\nperinet frame step 5 t = 0.25 ns\nASCII\nDATASET POLYDATA\nPOINTS 3 double\n0 0 0\n1 0 0\n2 0 0\nLINES 1 3\n2 0 1\nPOINT_DATA 3\nVECTORS displacement double\n0 0 0\n0 0 0\n0 0 0\nSCALARS damage double 1\nLOOKUP_TABLE default\n0\n0.5\n1\nSCALARS log10_strain_energy_density double 1\nLOOKUP_TABLE default\n-3\n-2\n-30\nSCALARS fiber int 1\nLOOKUP_TABLE default\n0\n0\n0\nSCALARS material int 1\nLOOKUP_TABLE default\n0\n0\n0\n";

    #[test]
    fn parses_a_frame() {
        let f = Frame::parse(Path::new("t.vtk"), TINY).unwrap();
        assert_eq!((f.step, f.time_ns), (5, 0.25));
        assert_eq!(f.pos.len(), 3);
        assert_eq!(f.lines, vec![(0, 1)]);
        assert_eq!(f.damage, vec![0.0, 0.5, 1.0]);
        assert_eq!(f.log_sed, vec![-3.0, -2.0, -30.0]);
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
            let e = Frame::parse(Path::new("t.vtk"), &t)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{from} -> {to}: {e}");
        }
        let short = &TINY[..TINY.len() - 2];
        let e = Frame::parse(Path::new("t.vtk"), short)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 rows short"), "{e}");
        let cut = &TINY[..TINY.len() / 2];
        assert!(Frame::parse(Path::new("t.vtk"), cut).is_err());
    }

    #[test]
    fn colour_range_and_scale() {
        let f = Frame::parse(Path::new("t.vtk"), TINY).unwrap();
        let s = Style::default();
        assert_eq!(color_range(&[&f], &s), (-3.0, -2.0));
        assert_eq!(scale_length(100.0), 20.0);
        assert_eq!(scale_length(9.0), 1.0);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }
}
