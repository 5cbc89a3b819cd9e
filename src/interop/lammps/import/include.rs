//! `include FILE`: the commands of another deck file in place of the
//! command (LAMMPS manual, `include`), resolved against the deck's
//! directory, nested at most [`MAX_INCLUDE_DEPTH`] deep.

use super::parse::{self, Command};
use std::path::{Path, PathBuf};

/// Deepest nesting of `include` (a file including itself is refused at
/// this depth instead of looping).
pub const MAX_INCLUDE_DEPTH: usize = 8;

/// Most commands a deck has with its includes (a file included many
/// times at every level grows as a power).
pub const MAX_COMMANDS: usize = 1 << 20;

/// The commands with every `include FILE` replaced by FILE's commands
/// (read against `dir`; a file name with `$` is refused, the variables
/// are not known before the deck runs). An included command keeps the
/// line of its `include` and its text reads `FILE line K: text`. The
/// files read are added to `read`.
pub fn expand(
    commands: Vec<Command>,
    dir: &Path,
    depth: usize,
    read: &mut Vec<PathBuf>,
) -> std::result::Result<Vec<Command>, String> {
    let mut out = Vec::new();
    for c in commands {
        if c.words[0] != "include" {
            out.push(c);
            continue;
        }
        let at = |why: String| format!("line {}: `{}`: {why}", c.line, c.text);
        let name = match c.words.as_slice() {
            [_, f] if !f.contains('$') => f,
            [_, _] => return Err(at("a file name with a variable is not imported".into())),
            _ => return Err(at("expected `include FILE`".into())),
        };
        if depth >= MAX_INCLUDE_DEPTH {
            return Err(at(format!(
                "includes nested more than {MAX_INCLUDE_DEPTH} deep"
            )));
        }
        let path = dir.join(name);
        let text = crate::base::bounded::read_text(
            &path,
            "an included LAMMPS deck",
            crate::base::bounded::MAX_SCENE_BYTES,
        )
        .map_err(|e| at(e.to_string()))?;
        read.push(path);
        let inner = parse::commands(&text)
            .map_err(|(line, why)| at(format!("{name} line {line}: {why}")))?;
        let inner = inner
            .into_iter()
            .map(|k| Command {
                line: c.line,
                text: format!("{name} line {}: {}", k.line, k.text),
                words: k.words,
            })
            .collect();
        out.extend(expand(inner, dir, depth + 1, read)?);
        if out.len() > MAX_COMMANDS {
            return Err(at(format!(
                "the deck with its includes has more than {MAX_COMMANDS} commands"
            )));
        }
    }
    Ok(out)
}
