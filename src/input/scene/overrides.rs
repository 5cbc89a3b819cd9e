//! `--set key.path=value` overrides on a parsed scene table.
//!
//! The path is dotted; array elements are addressed by index
//! (`families.0.sigma=0.3`). The value is parsed as a TOML value (so
//! `0.3`, `[1, 0, 0]`, `"text"`, `true` and inline tables work); a bare word
//! that is not valid TOML is taken as a string. A value must be one value
//! on one line: a line break (after which TOML would read a second key,
//! `name="a"` then `seed=99`) is refused naming the override, and so is
//! any text that reads as more than one key. The parent of the last key
//! must exist, except for the optional tables [`OPTIONAL_TABLES`], which a
//! path into them creates (empty: the schema fills their defaults); the
//! last key may be new (an optional field), and a misspelt one is then
//! rejected by the schema. `extends` cannot be overridden (the base is read
//! before any override applies).

use crate::base::error::{Error, Result};
use toml::{Table, Value};

/// Top-level tables a scene may leave out, which `--set TABLE.key=value`
/// creates when absent.
pub const OPTIONAL_TABLES: [&str; 5] = ["contact", "vdw", "initial_velocity", "run", "bonds"];

/// Applies one `key.path=value` override to `table`; a failed override
/// leaves the table as it was.
pub fn apply(table: &mut Table, spec: &str) -> Result<()> {
    let before = table.clone();
    let mut root = Value::Table(std::mem::take(table));
    let r = apply_value(&mut root, spec);
    match (r.is_ok(), root) {
        (true, Value::Table(t)) => *table = t,
        _ => *table = before,
    }
    r
}

fn apply_value(root: &mut Value, spec: &str) -> Result<()> {
    let (path, value) = parse_override(spec)?;
    let keys: Vec<&str> = path.split('.').collect();
    if keys.len() > 1 && OPTIONAL_TABLES.contains(&keys[0]) {
        if let Value::Table(t) = &mut *root {
            t.entry(keys[0])
                .or_insert_with(|| Value::Table(Table::new()));
        }
    }
    set_path(root, &keys, value, spec)
}

/// The dotted key path and the value of `key.path=value`, refusing a
/// malformed path, an integer literal beyond 64 bits and `extends`.
fn parse_override(spec: &str) -> Result<(String, Value)> {
    let (path, raw) = spec
        .split_once('=')
        .ok_or_else(|| Error::override_of(spec, "expected key.path=value"))?;
    // `families[1].count` is `families.1.count`.
    let path = dotted(path.trim())
        .ok_or_else(|| Error::override_of(spec, format!("bad key path `{}`", path.trim())))?;
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(Error::override_of(spec, format!("bad key path `{path}`")));
    }
    if raw.contains(['\n', '\r']) {
        return Err(Error::override_of(
            spec,
            "the value holds a line break: an override sets one value of one key (give one --set per key)",
        ));
    }
    let value = parse_value(raw.trim()).ok_or_else(|| {
        Error::override_of(
            spec,
            format!(
                "`{}` reads as more than one TOML value: an override sets one value of one key (give one --set per key)",
                crate::base::error::echo(raw.trim())
            ),
        )
    })?;
    if let Value::String(v) = &value {
        if is_integer_literal(v) {
            return Err(Error::invalid(
                spec.split_once('=').map_or(path.as_str(), |p| p.0.trim()),
                v,
                super::INTEGER_RANGE,
            ));
        }
    }
    if path.split('.').next() == Some("extends") {
        return Err(Error::override_of(
            spec,
            "`extends` cannot be overridden (the base scene is read before any --set applies): edit the scene file",
        ));
    }
    Ok((path, value))
}

/// Walks `keys` from `root` through tables and array indices and sets the
/// last one to `value` (a table key may be new; an index must exist).
fn set_path(root: &mut Value, keys: &[&str], value: Value, spec: &str) -> Result<()> {
    let mut cur = root;
    for (depth, key) in keys.iter().enumerate() {
        let last = depth + 1 == keys.len();
        let here = display_path(&keys[..depth].join("."));
        cur = match cur {
            Value::Table(t) => {
                if last {
                    t.insert((*key).to_string(), value);
                    return Ok(());
                }
                t.get_mut(*key).ok_or_else(|| {
                    Error::override_of(spec, format!("no key `{key}` under `{here}`"))
                })?
            }
            Value::Array(a) => {
                let slot = element(a, key, &here, spec)?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(Error::override_of(
                    spec,
                    format!("`{here}` is a value, not a table or array"),
                ))
            }
        };
    }
    Ok(())
}

/// The element of array `a` (at path `here`) that `key` indexes.
fn element<'a>(a: &'a mut [Value], key: &str, here: &str, spec: &str) -> Result<&'a mut Value> {
    let len = a.len();
    let i: usize = key.parse().map_err(|_| {
        Error::override_of(
            spec,
            format!("`{here}` is an array: `{key}` is not an index"),
        )
    })?;
    a.get_mut(i).ok_or_else(|| {
        Error::override_of(
            spec,
            format!("index {i} out of range for `{here}` (length {len})"),
        )
    })
}

fn display_path(p: &str) -> String {
    if p.is_empty() {
        "<top level>".into()
    } else {
        p.into()
    }
}

/// A key path with `[N]` indices written as `.N` (`families[1].count` →
/// `families.1.count`); `None` for a bracket that is not `[digits]` after
/// a key.
fn dotted(path: &str) -> Option<String> {
    let mut out = String::with_capacity(path.len());
    let mut rest = path;
    while let Some(open) = rest.find(['[', ']']) {
        let (head, tail) = rest.split_at(open);
        let inner = tail.strip_prefix('[')?;
        let close = inner.find(']')?;
        let index = &inner[..close];
        let ok = !index.is_empty()
            && index.bytes().all(|b| b.is_ascii_digit())
            && !(head.is_empty() && out.is_empty());
        if !ok {
            return None;
        }
        out.push_str(head);
        out.push('.');
        out.push_str(index);
        rest = &inner[close + 1..];
    }
    out.push_str(rest);
    Some(out)
}

/// Whether `s` is a decimal integer beyond TOML's 64-bit signed range
/// (which [`parse_value`] would otherwise take as a string).
fn is_integer_literal(s: &str) -> bool {
    let (neg, d) = match s.strip_prefix('-') {
        Some(d) => (true, d),
        None => (false, s.strip_prefix('+').unwrap_or(s)),
    };
    let digits: String = d.chars().filter(|&c| c != '_').collect();
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return false;
    }
    if digits.len() > 1 && digits.starts_with('0') {
        return false; // not a TOML integer at all (`007` is a word)
    }
    let limit = if neg { 1u128 << 63 } else { (1u128 << 63) - 1 };
    digits.len() > 38 || digits.parse::<u128>().is_ok_and(|v| v > limit)
}

/// The TOML value of `raw` (a bare word that is not TOML: the string);
/// `None` if `raw` reads as more than one key (the value's own and
/// others after it).
fn parse_value(raw: &str) -> Option<Value> {
    let doc = format!("v = {raw}");
    match doc.parse::<Table>() {
        Ok(mut t) if t.len() == 1 => Some(t.remove("v").unwrap_or(Value::String(raw.to_string()))),
        Ok(_) => None,
        Err(_) => Some(Value::String(raw.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        "a = 1\n[b]\nc = 2.0\n[[f]]\ns = 0.1\n[[f]]\ns = 0.2\n"
            .parse()
            .unwrap()
    }

    #[test]
    fn sets_nested_and_indexed_values() {
        let mut t = table();
        apply(&mut t, "b.c=3.5").unwrap();
        apply(&mut t, "f.1.s=0.3").unwrap();
        apply(&mut t, "b.new=[1, 0, 0]").unwrap();
        apply(&mut t, "name=membrane").unwrap();
        assert_eq!(t["b"]["c"].as_float(), Some(3.5));
        assert_eq!(t["f"][1]["s"].as_float(), Some(0.3));
        assert_eq!(t["b"]["new"].as_array().map(|a| a.len()), Some(3));
        assert_eq!(t["name"].as_str(), Some("membrane"));
    }

    #[test]
    fn rejects_bad_paths() {
        let mut t = table();
        for bad in [
            "nokey", "x.y=1", "f.7.s=1", "f.s=1", "a.b=1", "=1", "b..c=1",
        ] {
            let e = apply(&mut t, bad).unwrap_err().to_string();
            assert!(e.contains(bad), "{e}");
        }
        // A failed override leaves the table as it was.
        assert_eq!(t, table());
    }

    #[test]
    fn refuses_values_that_are_more_than_one() {
        let mut t = table();
        for bad in ["name=\"a\"\nseed=99", "name=a\r\nseed=99", "a=[1,\n2]"] {
            let e = apply(&mut t, bad).unwrap_err().to_string();
            assert!(e.contains("line break"), "{e}");
        }
        assert_eq!(t, table());
        apply(&mut t, "name=\"a\" # a comment").unwrap();
        assert_eq!(t["name"].as_str(), Some("a"));
    }

    #[test]
    fn creates_optional_tables_and_refuses_extends() {
        let mut t = table();
        apply(&mut t, "contact.enabled=true").unwrap();
        assert_eq!(t["contact"]["enabled"].as_bool(), Some(true));
        // A failed path into an absent optional table creates nothing.
        let e = apply(&mut t, "vdw.x.y=1").unwrap_err().to_string();
        assert!(e.contains("no key `x` under `vdw`"), "{e}");
        assert!(!t.contains_key("vdw"));
        for bad in ["extends=other.toml", "extends.x=1"] {
            let e = apply(&mut t, bad).unwrap_err().to_string();
            assert!(
                e.contains(bad) && e.contains("`extends` cannot be overridden"),
                "{e}"
            );
        }
        // Other tables still need to exist.
        assert!(apply(&mut t, "nothere.x=1").is_err());
    }
}
