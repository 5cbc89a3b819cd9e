//! How a frame picture is drawn ([`Style`]): the view, the colouring and
//! its range, the half cut and the drawn extent.

use crate::formats::vtk::Frame;
use plotters::prelude::RGBColor;

/// The direction a picture looks from (`perinet render --view`: top,
/// side or iso).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum View {
    /// Looking down −z: (x, y).
    Top,
    /// Looking along +y: (x, z).
    Side,
    /// Oblique: rotated 35° about z, tilted 60° from the z axis (as the
    /// network preview).
    Iso,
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
    pub(super) fn depth(self, p: &[f64; 3]) -> f64 {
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

/// What colours the lines (`perinet render --color`: log-strain-energy,
/// damage or body).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ColorBy {
    /// log10 of the strain-energy density (GPa), the paper's colouring.
    LogStrainEnergy,
    /// Damage, 0 to 1.
    Damage,
    /// Body (fiber or CNT), a cycle of colours.
    Body,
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
pub(super) fn viridis(t: f64) -> RGBColor {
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
pub(super) fn value(f: &Frame, by: ColorBy, i: usize) -> f64 {
    match by {
        ColorBy::LogStrainEnergy => f.log_sed[i],
        ColorBy::Damage => f.damage[i],
        ColorBy::Body => f.body[i] as f64,
    }
}

/// The nodes kept by the style's cut (all when it has none).
pub(super) fn kept(f: &Frame, s: &Style) -> Vec<bool> {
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
