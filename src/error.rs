//! Errors of the library. Every error that comes from user input names the
//! field (or file) and the offending value.

use std::path::PathBuf;

/// The error type of perinet's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// A scene file is not valid TOML or does not match the schema
    /// (the message carries line and column).
    #[error("{path}: {message}")]
    SceneParse {
        /// The scene file.
        path: String,
        /// What the parser said, with line and column.
        message: String,
    },
    /// A scene value is out of range or inconsistent.
    #[error("invalid value for `{field}` = {value}: {reason}")]
    Invalid {
        /// Dotted path of the field, for example `families[0].sigma`.
        field: String,
        /// The value as given.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A LAMMPS data or dump file is malformed (the message carries the
    /// line).
    #[error("{path}: {message}")]
    DataParse {
        /// The file (or the origin of the text).
        path: String,
        /// What is wrong, with the line.
        message: String,
    },
    /// A table perinet reads back (an `energy.csv`) is malformed.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What the reader said.
        message: String,
    },
    /// An internal invariant does not hold (a bug, not an input error).
    #[error("internal: {0}")]
    Internal(String),
    /// A `--set key.path=value` override cannot be applied.
    #[error("override `{0}`: {1}")]
    Override(String, String),
    /// Generation failed for a reason that depends on the drawn geometry.
    #[error("generation: {0}")]
    Generation(String),
    /// The run went unstable.
    #[error("unstable at step {step} (t = {time_ns:.6e} ns): {detail}; dt = {dt_ns:.6e} ns, stable dt = {stable_dt_ns:.6e} ns")]
    Unstable {
        /// Step at which it was detected.
        step: u64,
        /// Simulated time, ns.
        time_ns: f64,
        /// What was seen, and where (node id, position).
        detail: String,
        /// The run's time step, ns.
        dt_ns: f64,
        /// The stable time step, ns.
        stable_dt_ns: f64,
    },
    /// A checkpoint cannot be read or does not fit the scene.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Output could not be produced.
    #[error("output: {0}")]
    Output(String),
    /// The scene uses features the target cannot express (a LAMMPS
    /// export); the message lists them.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// An external program (LAMMPS) could not be started or failed.
    #[error("{program}: {message}")]
    External {
        /// The program, for example `LAMMPS`.
        program: String,
        /// What went wrong, naming the executable or the log.
        message: String,
    },
}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// [`Error::DataParse`] of the text from `origin` (a file): `line
    /// {line}: {what}`.
    pub fn data_line(origin: impl std::fmt::Display, line: usize, what: impl Into<String>) -> Self {
        Error::DataParse {
            path: origin.to_string(),
            message: format!("line {line}: {}", what.into()),
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }
}
