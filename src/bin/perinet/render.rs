//! `perinet render`: the PNGs of a run's frames and its time series.

use crate::load_scene;
use anyhow::Context;
use perinet::io::viz::style::{ColorBy, View};
use std::path::PathBuf;

/// The arguments of `perinet render`.
#[derive(clap::Args)]
pub(crate) struct RenderArgs {
    /// Run directory (holds scene.toml, energy.csv and frame_NNNN.vtk), or
    /// the directory of a `--bonds bpm --dump-bonds` export after LAMMPS
    /// ran in it (data.bpm, dump.lammpstrj, bonds.local).
    run_dir: PathBuf,
    /// For a LAMMPS run: the exported scene, for bodies, materials and the
    /// CNT defaults (default: RUN_DIR/scene.toml if present).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output directory (default: RUN_DIR/render).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Frames: all, last, or frame numbers such as 0,2.
    #[arg(long, default_value = "all")]
    frames: String,
    /// View (default: side for scenes with CNTs, else top).
    #[arg(long, value_enum)]
    view: Option<View>,
    /// Colour.
    #[arg(long, value_enum, default_value_t = ColorBy::LogStrainEnergy)]
    color: ColorBy,
    /// Half-system cut: half or none (default: half for scenes with CNTs,
    /// which stay whole).
    #[arg(long)]
    cut: Option<String>,
    /// Only the frames, not the time-series plots.
    #[arg(long)]
    no_plots: bool,
    /// Picture size in pixels, WxH.
    #[arg(long, default_value = "1000x760")]
    size: String,
}

/// The library's request of the arguments, drawing into `out`.
fn render_request(a: &RenderArgs, out: PathBuf) -> anyhow::Result<perinet::io::viz::RenderRequest> {
    let size = a
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|(w, h)| (320..=8000).contains(w) && (240..=8000).contains(h))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "invalid value for `--size` = {}: expected WxH with 320 ≤ W ≤ 8000 and 240 ≤ H ≤ 8000",
                a.size
            )
        })?;
    let cut = match a.cut.as_deref() {
        None => None,
        Some("half") => Some(true),
        Some("none") => Some(false),
        Some(o) => anyhow::bail!("invalid value for `--cut` = {o}: expected half or none"),
    };
    Ok(perinet::io::viz::RenderRequest {
        out,
        frames: a.frames.parse()?,
        view: a.view,
        color: a.color,
        cut,
        plots: !a.no_plots,
        size,
    })
}

pub(crate) fn render_cmd(a: RenderArgs) -> anyhow::Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.run_dir.join("render"));
    let req = render_request(&a, out)?;
    let files = if perinet::interop::lammps::frames::is_lammps_run(&a.run_dir) {
        let path = a.scene.clone().or_else(|| {
            let p = a.run_dir.join("scene.toml");
            p.is_file().then_some(p)
        });
        let scene = path.map(|p| load_scene(&p, &Default::default())).transpose()?;
        perinet::interop::lammps::frames::render_run(&a.run_dir, scene.as_ref(), &req)
    } else if a.scene.is_some() {
        anyhow::bail!(
            "invalid value for `--scene`: {} is not a LAMMPS run (data.bpm and dump.lammpstrj, no frame_*.vtk); a perinet run uses its own scene.toml",
            a.run_dir.display()
        )
    } else {
        perinet::io::viz::render_run(&a.run_dir, &req)
    }
    .with_context(|| format!("rendering {}", a.run_dir.display()))?;
    for f in &files {
        outln!("{}", f.display());
    }
    Ok(())
}

/// `perinet render`'s arguments alone, to parse a command line of them.
#[derive(clap::Parser)]
struct RenderLine {
    #[command(flatten)]
    args: RenderArgs,
}

impl RenderArgs {
    /// The render of `perinet run --render`: `perinet render DIR` with
    /// its defaults, as clap gives them to the command line `render DIR`.
    pub(crate) fn of_run(run_dir: PathBuf) -> anyhow::Result<RenderArgs> {
        use clap::Parser;
        use std::ffi::OsString;
        // `--` first: a directory whose name starts with `-` is the directory.
        let line: [OsString; 3] = ["render".into(), "--".into(), run_dir.into_os_string()];
        Ok(RenderLine::try_parse_from(line)?.args)
    }
}
