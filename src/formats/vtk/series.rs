//! A run's frame index in ParaView's file-series format
//! (`frames.vtk.series`, `frames.vtp.series`, `frames.vtu.series`: JSON
//! `{"file-series-version": "1.0", "files": [{"name", "time", "step"}]}`,
//! as ParaView's vtkFileSeriesReader reads it), time in ns; and the
//! title of a frame file, which holds the step and time a series lists.

use super::frame::parse_title;
use crate::base::error::{Error, Result};
use std::io::{Read, Write};
use std::path::Path;

/// One frame of a series.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesEntry {
    /// The frame's file name, beside the series file.
    pub name: String,
    /// Step of the frame.
    pub step: u64,
    /// Simulated time, ns.
    pub time_ns: f64,
}

/// Writes the series of `files`, one frame a line, times in shortest
/// round-trip form (so that the same frames give the same bytes).
pub fn write_series(w: &mut dyn Write, files: &[SeriesEntry]) -> std::io::Result<()> {
    writeln!(w, "{{\n  \"file-series-version\": \"1.0\",\n  \"files\": [")?;
    for (k, e) in files.iter().enumerate() {
        let name = serde_json::to_string(&e.name).map_err(std::io::Error::other)?;
        let comma = if k + 1 < files.len() { "," } else { "" };
        writeln!(
            w,
            "    {{\"name\": {name}, \"time\": {}, \"step\": {}}}{comma}",
            e.time_ns, e.step
        )?;
    }
    writeln!(w, "  ]\n}}")
}

/// The step and time of a frame file, from its title (the second line:
/// "perinet frame step N t = T ns", in a legacy frame as its title, in an
/// XML frame as a comment), reading its first bytes only.
pub fn read_title(path: &Path) -> Result<(u64, f64)> {
    let mut head = Vec::with_capacity(512);
    std::fs::File::open(path)
        .and_then(|f| f.take(512).read_to_end(&mut head))
        .map_err(|e| Error::io(path, e))?;
    let title = head
        .split(|&b| b == b'\n')
        .nth(1)
        .and_then(|l| std::str::from_utf8(l).ok())
        .map(|l| l.trim())
        .map(|l| {
            l.strip_prefix("<!--")
                .and_then(|l| l.strip_suffix("-->"))
                .unwrap_or(l)
        })
        .unwrap_or("");
    parse_title(path, 2, title)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_is_json_that_lists_each_frame() {
        let files = [
            SeriesEntry {
                name: "frame_0000.vtk".into(),
                step: 0,
                time_ns: 0.0,
            },
            SeriesEntry {
                name: "frame_0001.vtk".into(),
                step: 120,
                time_ns: 0.1 + 0.2,
            },
        ];
        let mut out = Vec::new();
        write_series(&mut out, &files).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(v["file-series-version"], "1.0");
        let f = v["files"].as_array().unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f[1]["name"], "frame_0001.vtk");
        assert_eq!(f[1]["step"], 120);
        assert_eq!(
            f[1]["time"].as_f64().unwrap().to_bits(),
            (0.1f64 + 0.2).to_bits()
        );
        let mut none = Vec::new();
        write_series(&mut none, &[]).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&none).unwrap();
        assert_eq!(v["files"].as_array().unwrap().len(), 0);
    }
}
