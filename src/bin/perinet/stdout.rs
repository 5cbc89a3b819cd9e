//! Lines to stdout that outlive a closed pipe.

use anyhow::Context;

/// Lines to stdout that outlive a closed pipe (`perinet compare a b |
/// head -1`): once stdout is a broken pipe nothing more is printed, and the
/// command goes on to its files and exit status; any other write error is
/// an error.
pub(crate) struct Stdout {
    /// Stdout was closed by its reader.
    closed: bool,
}

impl Stdout {
    /// A stdout that is open.
    pub(crate) fn new() -> Stdout {
        Stdout { closed: false }
    }

    /// Prints `line` and a newline.
    pub(crate) fn line(&mut self, line: impl std::fmt::Display) -> anyhow::Result<()> {
        use std::io::Write;
        if self.closed {
            return Ok(());
        }
        let mut out = std::io::stdout().lock();
        match writeln!(out, "{line}").and_then(|()| out.flush()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            r => r.context("writing to stdout"),
        }
    }
}
