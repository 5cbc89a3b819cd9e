//! Pictures: charts with labelled axes ([`chart`]), time-series plots of a
//! run ([`series`]) and renders of its frames ([`render`]), all in the
//! bundled font ([`font`]). [`render_run`] is `perinet render`.

pub mod chart;
pub mod font;
pub mod render;
pub mod series;
pub mod style;

use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use std::path::{Path, PathBuf};

/// What a drawing closure returns (plotters' errors are boxed).
pub type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// A drawing area of a PNG being drawn (the whole picture or a panel).
pub(crate) type Area<'a> =
    plotters::prelude::DrawingArea<plotters::prelude::BitMapBackend<'a>, plotters::coord::Shift>;

/// The bounding box of points, `((x0, x1), (y0, y1))`; with no points
/// (or only NaN coordinates) x0 and y0 are +∞, x1 and y1 −∞.
pub(crate) fn bounds(pts: impl IntoIterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    ((x0, x1), (y0, y1))
}

/// Writes a PNG atomically: `draw` renders into a temporary file of a name
/// no other writer uses (`.NAME.PID-N.tmp.png`, created new first, so that
/// no planted file or symlink is written through), which is renamed to
/// `path` on success and removed on failure (an [`Error::Output`] naming
/// `path`).
pub fn write_png_atomic(path: &Path, draw: impl FnOnce(&Path) -> DrawResult) -> Result<()> {
    let tmp = crate::base::files::temporary_beside(path, "tmp.png");
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| Error::io(&tmp, e))?;
    if let Err(e) = draw(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::Output(format!("{}: {e}", path.display())));
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Which frames of a run to draw.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FrameSelection {
    /// Every frame.
    All,
    /// The last frame.
    Last,
    /// These frame numbers (the NNNN of `frame_NNNN.vtk`).
    Numbers(Vec<usize>),
}

impl std::str::FromStr for FrameSelection {
    type Err = Error;
    fn from_str(s: &str) -> Result<FrameSelection> {
        match s {
            "all" => Ok(FrameSelection::All),
            "last" => Ok(FrameSelection::Last),
            _ => s
                .split(',')
                .map(|x| x.trim().parse::<usize>())
                .collect::<std::result::Result<Vec<_>, _>>()
                .map(FrameSelection::Numbers)
                .map_err(|_| {
                    Error::invalid(
                        "--frames",
                        s,
                        "expected all, last or frame numbers such as 0,2",
                    )
                }),
        }
    }
}

/// What `perinet render` draws.
#[derive(Clone, Debug)]
pub struct RenderRequest {
    /// Output directory (created).
    pub out: PathBuf,
    /// Frames to draw.
    pub frames: FrameSelection,
    /// View (`None`: side for scenes with CNTs, top otherwise).
    pub view: Option<render::View>,
    /// Colouring.
    pub color: render::ColorBy,
    /// Half cut (`None`: on for scenes with CNTs, keeping the CNTs whole).
    pub cut: Option<bool>,
    /// Also the time-series plots of `energy.csv`.
    pub plots: bool,
    /// Picture size, pixels.
    pub size: (u32, u32),
}

/// The style of a render: `req`'s choices, with the defaults that depend
/// on the scene (side view and the half cut, keeping the CNTs whole, for
/// scenes with CNTs; top view and no cut otherwise or without a scene).
pub fn style_for(scene: Option<&Scene>, req: &RenderRequest, title: String) -> render::Style {
    let has_cnt = scene.is_some_and(|s| !s.cnts.is_empty());
    render::Style {
        view: req.view.unwrap_or(if has_cnt {
            render::View::Side
        } else {
            render::View::Top
        }),
        color: req.color,
        cut: req.cut.unwrap_or(has_cnt),
        whole: scene.map(|s| s.cnt_materials()).unwrap_or_default(),
        size: req.size,
        title,
        ..render::Style::default()
    }
}

/// The frame files of `run_dir` that `frames` selects, in order; a
/// numbered frame the run does not have is refused.
fn chosen_frames(run_dir: &Path, frames: &FrameSelection) -> Result<Vec<PathBuf>> {
    let files = render::frame_files(run_dir)?;
    Ok(match frames {
        FrameSelection::All => files,
        FrameSelection::Last => files.last().cloned().into_iter().collect(),
        FrameSelection::Numbers(v) => {
            let mut out = Vec::new();
            for n in v {
                let p = run_dir.join(format!("frame_{n:04}.vtk"));
                if !files.contains(&p) {
                    return Err(Error::invalid(
                        "--frames",
                        n,
                        format!(
                            "{} has no frame_{n:04}.vtk ({} frames)",
                            run_dir.display(),
                            files.len()
                        ),
                    ));
                }
                out.push(p);
            }
            out
        }
    })
}

/// Renders a run directory: its frames (`frame_NNNN.png`) and, with
/// `plots`, `energies.png`, `damage.png` and `forces.png`. The scene is
/// the run's own `scene.toml`. Returns the files written.
pub fn render_run(run_dir: &Path, req: &RenderRequest) -> Result<Vec<PathBuf>> {
    let scene = Scene::from_file(&run_dir.join("scene.toml"), &[])?;
    let chosen = chosen_frames(run_dir, &req.frames)?;
    if chosen.is_empty() && !req.plots {
        return Err(Error::invalid(
            "RUN_DIR",
            run_dir.display(),
            "holds no frame_NNNN.vtk to render",
        ));
    }
    let frames: Vec<render::Frame> = chosen
        .iter()
        .map(|p| render::Frame::read(p))
        .collect::<Result<_>>()?;
    if !frames.is_empty() {
        let nodes = crate::model::network::generate(&scene)?.nodes.len();
        render::check_node_counts(&frames, nodes, &run_dir.join("scene.toml"))?;
    }
    let title = if scene.description.is_empty() {
        scene.name.clone()
    } else {
        scene.description.clone()
    };
    let style = style_for(Some(&scene), req, title);
    std::fs::create_dir_all(&req.out).map_err(|e| Error::io(&req.out, e))?;
    let mut written = render::render_frames(&frames, &style, &req.out)?;
    if req.plots {
        let velocities: Vec<(String, [f64; 3])> = scene
            .boundary
            .iter()
            .filter_map(|b| Some((b.name.clone(), b.velocity_nm_per_ns?)))
            .collect();
        written.extend(series::plot_run(
            run_dir,
            &req.out,
            &scene.name,
            &velocities,
        )?);
    }
    Ok(written)
}
