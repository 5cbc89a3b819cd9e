//! A run's VTK frames and their series file: each frame is written as
//! `frame_NNNN.EXT` (`run.frame_format`) and listed, with its step and
//! time (ns), in `frames.EXT.series` ([`crate::formats::vtk::write_series`]),
//! which is rewritten whole (atomically) after each frame. A resumed run
//! rebuilds the list from its frames' titles, so that its series is the
//! bytes of an uninterrupted run's.

use super::run_files::write_frame_vtk;
use super::write_atomic;
use crate::base::error::{Error, Result};
use crate::formats::vtk::{read_title, write_series, SeriesEntry};
use crate::input::scene::FrameFormat;
use crate::sim::Simulation;
use std::path::{Path, PathBuf};

/// The frames a run has written and the format of the next.
pub struct FrameSeries {
    format: FrameFormat,
    files: Vec<SeriesEntry>,
}

/// The name of frame `k` in `format` (`None`: the format writes none).
pub fn frame_name(format: FrameFormat, k: usize) -> Option<String> {
    format.extension().map(|e| format!("frame_{k:04}.{e}"))
}

/// The name of the series file of `format` (`frames.EXT.series`).
pub fn series_name(format: FrameFormat) -> Option<String> {
    format.extension().map(|e| format!("frames.{e}.series"))
}

impl FrameSeries {
    /// No frames yet, in `format`.
    pub fn new(format: FrameFormat) -> FrameSeries {
        FrameSeries {
            format,
            files: Vec::new(),
        }
    }

    /// The first `written` frames of the run directory `dir`, each one's
    /// step and time read from its title; an error names a frame that is
    /// missing or has no perinet title. Writes nothing
    /// ([`FrameSeries::rewrite`] does).
    pub fn resume(dir: &Path, format: FrameFormat, written: usize) -> Result<FrameSeries> {
        let mut s = FrameSeries::new(format);
        for k in 0..written {
            let Some(name) = frame_name(format, k) else {
                break;
            };
            let (step, time_ns) = read_title(&dir.join(&name))?;
            s.files.push(SeriesEntry {
                name,
                step,
                time_ns,
            });
        }
        Ok(s)
    }

    /// Frames listed.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// Whether none is listed.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// The frames listed, in order.
    pub fn files(&self) -> &[SeriesEntry] {
        &self.files
    }

    /// Writes the state of `sim` as frame `k` in `dir` (its `damage` per
    /// node), then the series listing it; nothing without VTK frames.
    pub fn write_frame(
        &mut self,
        dir: &Path,
        k: usize,
        sim: &Simulation,
        damage: &[f64],
    ) -> Result<()> {
        let Some(name) = frame_name(self.format, k) else {
            return Ok(());
        };
        if k != self.files.len() {
            return Err(Error::invalid(
                "frame",
                &name,
                format!("is frame {k}, and the series lists {}", self.files.len()),
            ));
        }
        write_frame_vtk(&dir.join(&name), sim, damage, self.format)?;
        self.files.push(SeriesEntry {
            name,
            step: sim.state().step,
            time_ns: sim.time(),
        });
        self.rewrite(dir)
    }

    /// Writes the series file in `dir` (atomically), when the format
    /// writes frames.
    pub fn rewrite(&self, dir: &Path) -> Result<()> {
        match self.path(dir) {
            Some(p) => write_atomic(&p, |w| write_series(w, &self.files)),
            None => Ok(()),
        }
    }

    /// The series file's path in `dir`.
    pub fn path(&self, dir: &Path) -> Option<PathBuf> {
        series_name(self.format).map(|n| dir.join(n))
    }
}
