//! perinet's frames (`run.frame_format`): legacy VTK polydata
//! (`frame_NNNN.vtk`), ASCII or BINARY ([`write_ascii`], [`write_binary`]),
//! and VTK XML PolyData (`.vtp`) or UnstructuredGrid (`.vtu`)
//! ([`write_xml`]), each from a [`FrameSource`] and streamed in blocks
//! formatted in parallel (the same bytes on any thread count); every frame
//! holds its time as field data `TIME` (ns). A run's frames are listed
//! with their steps and times in a ParaView series file ([`write_series`]).
//! The reader ([`Frame::read`]) of the legacy frames (with or without
//! `TIME`) keeps points, intact bonds as lines, and point data `damage`,
//! `log10_strain_energy_density`, `fiber` and `material` (the vectors and
//! `strain_energy_density` are checked, not kept).

mod ascii;
mod binary;
mod frame;
mod series;
mod stream;
mod write;
mod xml;

pub use frame::{check_node_counts, Frame};
pub use series::{read_title, write_series, SeriesEntry};
pub use write::{write_ascii, write_binary, FrameSource};
pub use xml::{write_xml, XmlKind};

use crate::base::error::Result;
use std::path::Path;

impl Frame {
    /// Reads a frame file, ASCII or BINARY (its third line says which),
    /// with an error naming the file and line (or byte) on anything it
    /// does not expect.
    pub fn read(path: &Path) -> Result<Frame> {
        let bytes = crate::base::bounded::read_bytes(
            path,
            "frame",
            crate::base::bounded::MAX_LAMMPS_BYTES,
        )?;
        Frame::from_bytes(path, bytes)
    }

    /// Parses the bytes of a frame file, ASCII or BINARY (`path` is for
    /// messages).
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Frame> {
        if binary::is_binary(&bytes) {
            return binary::parse(path, &bytes);
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| frame::bad(path, 0, "neither UTF-8 text nor a BINARY frame"))?;
        Frame::parse(path, &text)
    }

    /// Parses the text of an ASCII frame file (`path` is for messages).
    pub fn parse(path: &Path, text: &str) -> Result<Frame> {
        ascii::parse(path, text)
    }
}

/// A frame of three nodes and one line, as `write_ascii` writes one (the
/// readers' tests, and the renderer's).
#[cfg(test)]
pub(crate) const TINY: &str = "# vtk DataFile Version 3.0\nperinet frame step 5 t = 0.25 ns\nASCII\nDATASET POLYDATA\nPOINTS 3 double\n0 0 0\n1 0 0\n2 0 0\nLINES 1 3\n2 0 1\nPOINT_DATA 3\nVECTORS displacement double\n0 0 0\n0 0 0\n0 0 0\nSCALARS damage double 1\nLOOKUP_TABLE default\n0\n0.5\n1\nSCALARS log10_strain_energy_density double 1\nLOOKUP_TABLE default\n-3\n-2\n-30\nSCALARS fiber int 1\nLOOKUP_TABLE default\n0\n0\n0\nSCALARS material int 1\nLOOKUP_TABLE default\n0\n0\n0\n";
