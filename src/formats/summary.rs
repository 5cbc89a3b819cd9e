//! `summary.json`, a run's summary: one JSON object, pretty-printed, then
//! a newline ([`to_text`]); read back as JSON, numbers by key
//! ([`SummaryJson`]). Floats are written in shortest round-trip form and
//! read exactly (serde_json's `float_roundtrip`), so a reader gets the
//! writer's values bit for bit. What the object holds is the run's
//! (`crate::io::run::Summary`).

use crate::base::error::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The text of `summary.json` for `summary`: pretty JSON and a newline.
pub fn to_text<T: Serialize>(summary: &T) -> Result<String> {
    let json = serde_json::to_string_pretty(summary).map_err(|e| Error::Output(e.to_string()))?;
    Ok(format!("{json}\n"))
}

/// A `summary.json` read as JSON.
#[derive(Clone, Debug)]
pub struct SummaryJson {
    /// The object.
    pub value: serde_json::Value,
    /// The file it was read from (for messages).
    pub path: PathBuf,
}

impl SummaryJson {
    /// Reads the file at `path`.
    pub fn read(path: &Path) -> Result<SummaryJson> {
        let text = crate::base::bounded::read_text(
            path,
            "summary",
            crate::base::bounded::MAX_SCENE_BYTES,
        )?;
        SummaryJson::parse(path, &text)
    }

    /// Parses the text of a summary (`path` is for messages).
    pub fn parse(path: &Path, text: &str) -> Result<SummaryJson> {
        let value = serde_json::from_str(text)
            .map_err(|e| Error::invalid(path.display().to_string(), "summary", e.to_string()))?;
        Ok(SummaryJson {
            value,
            path: path.to_path_buf(),
        })
    }

    /// The number `key`, or an error naming the file and the key.
    pub fn num(&self, key: &str) -> Result<f64> {
        self.value.get(key).and_then(|x| x.as_f64()).ok_or_else(|| {
            Error::invalid(
                format!("{}: {key}", self.path.display()),
                "missing",
                "not a number",
            )
        })
    }
}
