//! A frame as perinet's legacy VTK files hold it ([`Frame`]), what both
//! readers check of it, and its title line.

use crate::base::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One frame as [`super::write_ascii`] and [`super::write_binary`] write it.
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

pub(super) fn bad(path: &Path, line: usize, reason: impl Into<String>) -> Error {
    Error::invalid(format!("{}: line {line}", path.display()), "frame", reason)
}

/// The step and time of a frame's title line, "perinet frame step N t = T ns".
pub(super) fn parse_title(path: &Path, ln: usize, title: &str) -> Result<(u64, f64)> {
    let w: Vec<&str> = title.split_whitespace().collect();
    match w.as_slice() {
        ["perinet", "frame", "step", s, "t", "=", t, "ns"] => {
            let step = s.parse().map_err(|_| {
                bad(
                    path,
                    ln,
                    format!("step `{}` is not a count", crate::base::error::echo(s)),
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
                        format!("time `{}` is not a number", crate::base::error::echo(t)),
                    )
                })?;
            Ok((step, time_ns))
        }
        _ => Err(bad(
            path,
            ln,
            format!(
                "`{}` is not a perinet frame title",
                crate::base::error::echo(title)
            ),
        )),
    }
}

/// Refuses a field-data array `TIME` (`name`, of `values`) that does not
/// hold the title's time `title_ns` alone; other arrays pass.
pub(super) fn check_time(
    path: &Path,
    ln: usize,
    name: Option<&str>,
    values: &[f64],
    title_ns: f64,
) -> Result<()> {
    if name == Some("TIME") && (values.len() != 1 || values[0] != title_ns) {
        return Err(bad(
            path,
            ln,
            format!("field data TIME {values:?} is not the title's time {title_ns} ns"),
        ));
    }
    Ok(())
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
