//! Errors of the library. Every error that comes from user input names the
//! field (or file) and the offending value.

use std::path::PathBuf;

/// The error type of perinet's library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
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
    /// A directory is owned by another process (its lock,
    /// [`crate::io::output::lock::DirLock`]).
    #[error("{path} is in use by {holder} (lock {lock}): two processes writing one directory would mix their files; wait for it to end or give another directory")]
    Busy {
        /// The directory.
        path: PathBuf,
        /// Who holds it, as its lock file says ("pid N (perinet run)").
        holder: String,
        /// The lock file.
        lock: PathBuf,
    },
    /// Output could not be produced.
    #[error("output: {0}")]
    Output(String),
    /// The scene uses features the target cannot express (a LAMMPS
    /// export); the message lists them.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A quasi-static relaxation did not reach its tolerance within its
    /// iterations (`run.solver = "relaxation"`).
    #[error("load step {load_step}: the relaxation did not converge in {iterations} iterations: residual {residual:e} > run.tolerance {tolerance:e} (raise run.max_iterations or run.load_steps)")]
    NotConverged {
        /// The load step (1-based).
        load_step: u64,
        /// Iterations of the relaxation that failed.
        iterations: u64,
        /// Out-of-balance over external force norm at its end.
        residual: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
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
    ///
    /// The value is echoed as [`echo`] cuts it (a decimal number of more
    /// than [`MAX_PLAIN_NUMBER_CHARS`] characters, the `{}` of a huge or
    /// tiny f64, as [`fmt_num`] writes it); the field and the reason are
    /// cut at [`MAX_MESSAGE_LINE_CHARS`] characters a line.
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        let value = value.to_string();
        // Only the `{}` of an f64 itself is rewritten: a long integer the
        // user typed is echoed as typed.
        let value = match value.parse::<f64>() {
            Ok(x) if value.len() > MAX_PLAIN_NUMBER_CHARS && x.to_string() == value => fmt_num(x),
            _ => echo(&value),
        };
        Error::Invalid {
            field: echo_within(&field.into(), MAX_MESSAGE_LINE_CHARS),
            value,
            reason: echo_within(&reason.into(), MAX_MESSAGE_LINE_CHARS),
        }
    }

    /// [`Error::DataParse`] of the text from `origin` (a file): `line
    /// {line}: {what}`, `what` cut at [`MAX_MESSAGE_LINE_CHARS`]
    /// characters a line (the echoed input in it should be cut with
    /// [`echo`] where it is written).
    pub fn data_line(origin: impl std::fmt::Display, line: usize, what: impl Into<String>) -> Self {
        Error::DataParse {
            path: origin.to_string(),
            message: format!(
                "line {line}: {}",
                echo_within(&what.into(), MAX_MESSAGE_LINE_CHARS)
            ),
        }
    }

    /// [`Error::Override`] of the override `spec` (as given, its line
    /// breaks written `\n`, cut with [`echo`]): `message` (cut at [`MAX_MESSAGE_LINE_CHARS`] characters
    /// a line).
    pub fn override_of(spec: &str, message: impl Into<String>) -> Self {
        // A line break in the override is shown as `\n`: the override is
        // one word of the command line.
        let spec = spec.replace('\n', "\\n").replace('\r', "\\r");
        Error::Override(
            echo(&spec),
            echo_within(&message.into(), MAX_MESSAGE_LINE_CHARS),
        )
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }
}

/// Most characters of one line of echoed input (a value, a line of a file,
/// an override) an error message keeps: a longer line is cut in its middle
/// ([`echo`]).
pub const MAX_ECHO_CHARS: usize = 200;

/// Most characters of one line of an error message built around echoed
/// input (a reason, a parser's message) before it is cut ([`echo_within`]).
pub const MAX_MESSAGE_LINE_CHARS: usize = 500;

/// Most lines of echoed text an error message keeps: the first
/// `MAX_ECHO_LINES - 3` and the last 2, with a line between them saying
/// how many were left out.
pub const MAX_ECHO_LINES: usize = 10;

/// Longest decimal number (`{}` of an f64) an error message shows as it
/// is; a longer one (1e300 written out) is written as [`fmt_num`] writes
/// it.
pub const MAX_PLAIN_NUMBER_CHARS: usize = 24;

/// An f64 for a message: its `{}` form where that has at most
/// [`MAX_PLAIN_NUMBER_CHARS`] characters (`0.3`, `1000000`, `-1`), else
/// the shortest round-trip exponent form (`1e300`, `1.5e-300`); either
/// reads back as the same f64.
pub fn fmt_num(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() <= MAX_PLAIN_NUMBER_CHARS {
        plain
    } else {
        format!("{x:e}")
    }
}

/// `text` as an error message may echo it, with [`MAX_ECHO_CHARS`] a
/// line ([`echo_within`]).
pub fn echo(text: &str) -> String {
    echo_within(text, MAX_ECHO_CHARS)
}

/// `text` with every line of more than `max` characters cut in its middle
/// to its first and last characters around `… (N bytes) …` (N the line's
/// length), at most [`MAX_ECHO_LINES`] lines (`… (N lines) …` for those
/// left out), and control characters other than tab and newline written
/// as escapes (`\0`, `\u{1b}`), so that a 63 MB line of NULs or a file
/// of terminal escapes is echoed in a few hundred characters of plain
/// text. Text within the bounds and without control characters is
/// returned as it is.
pub fn echo_within(text: &str, max: usize) -> String {
    let plain = |l: &str| l.len() <= max && !l.chars().any(is_escaped);
    if text.len() <= max && plain(text) {
        return text.to_string();
    }
    let total = text.split('\n').count();
    let head = MAX_ECHO_LINES - 3;
    let keep = |k: usize| total <= MAX_ECHO_LINES || k < head || k + 2 >= total;
    let mut out: Vec<String> = Vec::new();
    for (k, line) in text.split('\n').enumerate() {
        if keep(k) {
            out.push(if plain(line) {
                line.to_string()
            } else {
                cut_line(line, max)
            });
        } else if k == head {
            out.push(format!("… ({} lines) …", total - head - 2));
        }
    }
    out.join("\n")
}

/// Characters [`echo_within`] writes as escapes.
fn is_escaped(c: char) -> bool {
    c.is_control() && c != '\t' && c != '\n'
}

/// One line (no newline in it) cut to about `max` characters: its first
/// two thirds of them and its last third around `… (N bytes) …`, control
/// characters escaped.
fn cut_line(line: &str, max: usize) -> String {
    let esc = |c: char| -> String {
        if is_escaped(c) {
            c.escape_debug().collect()
        } else {
            c.to_string()
        }
    };
    let (head_max, tail_max) = (max * 2 / 3, max / 3);
    let (mut head, mut head_end) = (String::new(), 0);
    for (i, c) in line.char_indices() {
        if head.chars().count() >= head_max {
            break;
        }
        head.push_str(&esc(c));
        head_end = i + c.len_utf8();
    }
    let (mut tail, mut tail_start) = (Vec::new(), line.len());
    let mut tail_chars = 0;
    for (i, c) in line.char_indices().rev() {
        if tail_chars >= tail_max || i < head_end {
            break;
        }
        let e = esc(c);
        tail_chars += e.chars().count();
        tail.push(e);
        tail_start = i;
    }
    tail.reverse();
    let tail: String = tail.concat();
    if tail_start <= head_end {
        format!("{head}{tail}")
    } else {
        format!("{head} … ({} bytes) … {tail}", line.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn echo_keeps_short_text_and_cuts_long_lines() {
        assert_eq!(echo("a = 1\nb"), "a = 1\nb");
        let long = format!("x{}y", "\0".repeat(10_000_000));
        let e = echo(&long);
        assert!(e.len() < 2 * MAX_ECHO_CHARS, "{}", e.len());
        assert!(e.starts_with("x\\0\\0") && e.ends_with("\\0y"), "{e}");
        assert!(e.contains("(10000002 bytes)"), "{e}");
        let many = vec!["line"; 100_000].join("\n");
        let e = echo(&many);
        assert_eq!(e.lines().count(), MAX_ECHO_LINES, "{e}");
        assert!(e.contains("(99991 lines)"), "{e}");
        assert_eq!(echo("\u{1b}[31m"), "\\u{1b}[31m");
        // Multi-byte characters are cut at their boundaries.
        let e = echo(&"é".repeat(1000));
        assert!(e.contains("(2000 bytes)"), "{e}");
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(fmt_num(0.3), "0.3");
        assert_eq!(fmt_num(1e6), "1000000");
        assert_eq!(fmt_num(1e300), "1e300");
        assert_eq!(fmt_num(-1.5e-300), "-1.5e-300");
        assert_eq!(fmt_num(1e300).parse::<f64>(), Ok(1e300));
        let e = Error::invalid("run.safety_factor", 1e300, "must be in (0, 1]").to_string();
        assert_eq!(
            e,
            "invalid value for `run.safety_factor` = 1e300: must be in (0, 1]"
        );
    }
}
