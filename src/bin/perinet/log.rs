//! `perinet run --log FILE`: the run's energy rows in a text file, as
//! LAMMPS's log holds its thermo rows, in perinet's units or a deck's
//! ([`crate::progress::RowUnits`]).

use std::io::Write;
use std::path::{Path, PathBuf};

/// The first bytes of a `--log` file: `--force` replaces only a file that
/// opens with them (perinet's own earlier log).
pub(crate) const LOG_MARK: &str = "# perinet run log";

/// A `--log` file, checked before the run and created at its first row
/// (after the run's own checks passed: a refused run leaves no log).
pub(crate) struct RunLog {
    path: PathBuf,
    /// The title of its first line.
    title: String,
    /// Its column line, the units in the names
    /// ([`crate::progress::RowUnits::log_columns`]).
    columns: String,
    /// An earlier log of perinet's is there, to be replaced (`--force`).
    replace: bool,
    file: Option<std::fs::File>,
    /// The first error creating or writing it (the run goes on; the
    /// command then fails with it).
    error: Option<String>,
}

impl RunLog {
    /// The log `path` of a run writing into `out` and reading `inputs`,
    /// titled `title`: refused when it would be one of the run's outputs
    /// (a file of [`perinet::io::run::RUN_FILES`], a frame, the lock) or
    /// one of its inputs, or when it exists and is not an earlier log of
    /// perinet's ([`LOG_MARK`]) replaced by `force`.
    pub(crate) fn check(
        path: &Path,
        out: &Path,
        inputs: &[&Path],
        force: bool,
        title: &str,
    ) -> anyhow::Result<RunLog> {
        let bad =
            |why: String| anyhow::anyhow!("invalid value for `--log` = {}: {why}", path.display());
        let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            return Err(bad("names no file".into()));
        };
        let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
        let parent = parent.unwrap_or(Path::new("."));
        let same_dir = match (std::fs::canonicalize(parent), std::fs::canonicalize(out)) {
            (Ok(a), Ok(b)) => a == b,
            _ => parent.components().eq(out.components()),
        };
        let run_file = perinet::io::run::RUN_FILES.contains(&name.as_str())
            || name == ".perinet.lock"
            || name == crate::deck_run::DECK_DATA
            || name.starts_with("frame_");
        if same_dir && run_file {
            return Err(bad(format!(
                "is {name}, an output of the run in {}: give another file",
                out.display()
            )));
        }
        if let Ok(target) = std::fs::canonicalize(path) {
            for i in inputs {
                if std::fs::canonicalize(i).is_ok_and(|c| c == target) {
                    return Err(bad(format!("is an input of the run ({})", i.display())));
                }
            }
        }
        let replace = earlier_log(path, force).map_err(bad)?;
        Ok(RunLog {
            path: path.to_path_buf(),
            title: title.to_string(),
            columns: crate::progress::RowUnits::default().log_columns(),
            replace,
            file: None,
            error: None,
        })
    }

    /// Sets the column line (before the first row).
    pub(crate) fn set_columns(&mut self, columns: String) {
        self.columns = columns;
    }

    /// The error creating or writing the log, if one happened.
    pub(crate) fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Appends `text` (whole lines), creating the file with its two
    /// header lines first (`create_new`: no other writer's file is
    /// truncated); flushed, so that `tail -f` follows it.
    pub(crate) fn write(&mut self, text: &str) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.try_write(text) {
            self.error = Some(format!("writing the log {}: {e}", self.path.display()));
        }
    }

    fn try_write(&mut self, text: &str) -> std::io::Result<()> {
        if self.file.is_none() {
            if std::mem::take(&mut self.replace) {
                std::fs::remove_file(&self.path)?;
            }
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&self.path)?;
            f.write_all(format!("{LOG_MARK}: {}\n{}\n", self.title, self.columns).as_bytes())?;
            self.file = Some(f);
        }
        let f = self.file.as_mut().expect("opened above");
        f.write_all(text.as_bytes())?;
        f.flush()
    }
}

/// Whether the existing `--log` file `path` is perinet's own earlier log
/// to replace (`force`); `false` when there is none; an error for any
/// other existing file, and for an earlier log without `force`.
fn earlier_log(path: &Path, force: bool) -> Result<bool, String> {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(false);
    };
    let ours = meta.is_file() && {
        let mut head = vec![0u8; LOG_MARK.len()];
        std::fs::File::open(path)
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
            .is_ok()
            && head == LOG_MARK.as_bytes()
    };
    match (ours, force) {
        (true, true) => Ok(true),
        (true, false) => Err("exists (an earlier log): --force replaces it".into()),
        (false, _) => Err(
            "exists and is not a log perinet wrote: not replacing it (give another file)".into(),
        ),
    }
}
