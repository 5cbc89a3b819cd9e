//! The text of a LAMMPS input deck as commands (LAMMPS manual, "Parsing
//! rules"): `#` starts a comment outside quotes, a line ending in `&`
//! continues on the next, words are split on whitespace with "double",
//! 'single' and """triple""" quotes grouping; `$x` and `${name}` are
//! substituted when the command runs (the deck's variables are defined
//! along the way), by [`substitute`].

use std::collections::BTreeMap;

/// One command of a deck.
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// Line of its first word (from 1).
    pub line: usize,
    /// The command as written (continuations joined, comment removed).
    pub text: String,
    /// Its words, quotes removed.
    pub words: Vec<String>,
}

/// Splits a deck into commands (blank lines and comments dropped). An
/// unterminated quote is reported as (line, message).
pub fn commands(text: &str) -> std::result::Result<Vec<Command>, (usize, String)> {
    let mut out = Vec::new();
    let mut pending = String::new();
    let mut first = 0;
    for (k, raw) in text.lines().enumerate() {
        if pending.is_empty() {
            first = k + 1;
        }
        let line = strip_comment(raw);
        match line.trim_end().strip_suffix('&') {
            Some(head) => {
                pending.push_str(head);
                pending.push(' ');
                continue;
            }
            None => pending.push_str(&line),
        }
        let joined = std::mem::take(&mut pending);
        let words = split_words(&joined).map_err(|m| (first, m))?;
        if !words.is_empty() {
            out.push(Command {
                line: first,
                text: joined.trim().to_string(),
                words,
            });
        }
    }
    if !pending.trim().is_empty() {
        return Err((first, "the deck ends in a continued line (`&`)".into()));
    }
    Ok(out)
}

/// The line without its comment (`#` outside quotes).
fn strip_comment(line: &str) -> String {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return line[..i].to_string(),
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            _ => {}
        }
    }
    line.to_string()
}

/// Words of a command, quotes removed (`"a b"` is one word).
fn split_words(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut rest = line.trim_start();
    while !rest.is_empty() {
        let (word, after) = if let Some(r) = rest.strip_prefix("\"\"\"") {
            let end = r.find("\"\"\"").ok_or("an unterminated \"\"\" quote")?;
            (r[..end].to_string(), &r[end + 3..])
        } else if let Some(q) = rest.chars().next().filter(|c| *c == '"' || *c == '\'') {
            let r = &rest[1..];
            let end = r.find(q).ok_or(format!("an unterminated {q} quote"))?;
            (r[..end].to_string(), &r[end + 1..])
        } else {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            (rest[..end].to_string(), &rest[end..])
        };
        words.push(word);
        rest = after.trim_start();
    }
    Ok(words)
}

/// Replaces `$x` (one-letter name) and `${name}` in `word` by the value of
/// the variable; an unknown name is an error naming it.
pub fn substitute(
    word: &str,
    vars: &BTreeMap<String, String>,
) -> std::result::Result<String, String> {
    let mut out = String::new();
    let mut rest = word;
    while let Some(at) = rest.find('$') {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let (name, tail) = match after.strip_prefix('{') {
            Some(r) => {
                let end = r
                    .find('}')
                    .ok_or(format!("`{word}`: an unterminated ${{"))?;
                (&r[..end], &r[end + 1..])
            }
            None => {
                let n = after.chars().next().map_or(0, char::len_utf8);
                (&after[..n], &after[n..])
            }
        };
        let v = vars
            .get(name)
            .ok_or(format!("`{word}`: no variable `{name}` to substitute"))?;
        out.push_str(v);
        rest = tail;
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_quotes_and_continuations() {
        let c = commands("units nano # comment\n\nvariable z equal \"10 - 5*step\" # c\nregion b block 0 1 &\n  0 1 0 1\n").unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c[0].words, ["units", "nano"]);
        assert_eq!(c[1].words, ["variable", "z", "equal", "10 - 5*step"]);
        assert_eq!(c[2].line, 4);
        assert_eq!(c[2].words.len(), 9);
        assert!(commands("print \"open\n").is_err());
    }

    #[test]
    fn substitution() {
        let vars = BTreeMap::from([
            ("a".to_string(), "2".to_string()),
            ("len".to_string(), "10".to_string()),
        ]);
        assert_eq!(substitute("${len}x$a", &vars).unwrap(), "10x2");
        assert!(substitute("$b", &vars)
            .unwrap_err()
            .contains("no variable `b`"));
    }
}
