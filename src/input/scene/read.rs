//! Reading a scene's text: `extends` chains, data paths anchored to the
//! scene, the parse and schema errors located at their line and key, the
//! refused keys that name their replacement, and the deserialisation of
//! the table.

use super::{overrides, preset, Scene};
use crate::base::error::{Error, Result};
use std::path::Path;

/// Reads the text of a scene file: a regular file of at most
/// [`crate::base::bounded::MAX_SCENE_BYTES`].
pub fn read_scene_text(path: &Path) -> Result<String> {
    crate::base::bounded::read_text(path, "a scene file", crate::base::bounded::MAX_SCENE_BYTES)
}

pub(super) fn resolve_extends(
    path: &Path,
    mut table: toml::Table,
    depth: usize,
) -> Result<toml::Table> {
    let Some(base) = table.remove("extends") else {
        return Ok(table);
    };
    let origin = path.display().to_string();
    let base = base
        .as_str()
        .ok_or_else(|| Error::invalid("extends", &base, "must be a file name (string)"))?;
    if depth > 8 {
        return Err(Error::invalid(
            "extends",
            base,
            "more than 8 levels of `extends` (a cycle?)",
        ));
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    let text = read_scene_text(&base_path).map_err(|e| {
        Error::invalid(
            "extends",
            base,
            format!("{origin}: cannot read {}: {e}", base_path.display()),
        )
    })?;
    let base_table: toml::Table = toml::from_str(&text)
        .map_err(|e| text_error(&base_path.display().to_string(), &text, e))?;
    let mut base_table = base_table;
    anchor_data_paths(&mut base_table, &base_path);
    let mut merged = resolve_extends(&base_path, base_table, depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

/// Makes the relative `lammps_data[*].path` of a base scene's own table
/// absolute against the base's directory, so that they name the base's
/// files after the merge (the merged scene resolves paths against the
/// child's directory).
pub(super) fn anchor_data_paths(table: &mut toml::Table, base_path: &Path) {
    let dir = base_path.parent().unwrap_or(Path::new("."));
    let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let Some(items) = table.get_mut("lammps_data").and_then(|v| v.as_array_mut()) else {
        return;
    };
    for item in items {
        if let Some(p) = item.get_mut("path") {
            if let Some(rel) = p.as_str().filter(|s| Path::new(s).is_relative()) {
                *p = toml::Value::String(dir.join(rel).display().to_string());
            }
        }
    }
}

/// What an integer beyond TOML's range is told: scene integers are 64-bit
/// signed.
pub const INTEGER_RANGE: &str = "out of range: scene integers are 64-bit signed (TOML), from -9223372036854775808 to 9223372036854775807";

/// The error of a scene text that is not valid TOML (or does not match
/// the schema): the parser's message (with line and column), plus the
/// dotted key path of the line it points at (`in run.steps`), and for an
/// integer beyond 64 bits the range a scene integer has.
pub(crate) fn text_error(origin: &str, text: &str, e: toml::de::Error) -> Error {
    let mut message = e.to_string();
    if e.message().contains("value was too large") || e.message().contains("value was too small") {
        message = format!("{}: {INTEGER_RANGE}", message.trim_end());
    }
    if let Some(path) = e.span().and_then(|sp| key_path_at(text, sp.start)) {
        if !message.contains(&format!("in `{path}`")) {
            message = format!("{}\nin `{path}`", message.trim_end());
        }
    }
    Error::SceneParse {
        path: origin.to_string(),
        message: cut_parse_message(&message),
    }
}

/// A parser's message with the echoed input cut: the lines quoting the
/// scene (`1 | text`, `  |    ^`) at [`crate::base::error::MAX_ECHO_CHARS`]
/// characters, the others (which may hold a value) at
/// [`crate::base::error::MAX_MESSAGE_LINE_CHARS`] ([`crate::base::error::echo_within`]).
pub(super) fn cut_parse_message(message: &str) -> String {
    use crate::base::error::{echo, echo_within, MAX_MESSAGE_LINE_CHARS};
    if message.len() <= crate::base::error::MAX_ECHO_CHARS {
        return echo(message);
    }
    let quotes = |l: &str| {
        let t = l.trim_start_matches(|c: char| c.is_ascii_digit() || c == ' ');
        t.starts_with('|')
    };
    let lines: Vec<String> = message
        .split('\n')
        .map(|l| {
            if quotes(l) {
                echo(l)
            } else {
                echo_within(l, MAX_MESSAGE_LINE_CHARS)
            }
        })
        .collect();
    echo_within(&lines.join("\n"), MAX_MESSAGE_LINE_CHARS)
}

/// The dotted key path (`families[1].count`) of the `key = value` line of
/// `text` holding byte `offset`, from the table headers above it; `None`
/// where the line is no such line.
pub(super) fn key_path_at(text: &str, offset: usize) -> Option<String> {
    let upto = text.get(..offset.min(text.len()))?;
    let line_no = upto.matches('\n').count();
    let mut prefix = String::new();
    let mut arrays: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if k == line_no {
            let (key, _) = t.split_once('=')?;
            let key = key.trim().trim_matches('"');
            if key.is_empty() || key.starts_with('#') || key.starts_with('[') {
                return None;
            }
            return Some(if prefix.is_empty() {
                key.to_string()
            } else {
                format!("{prefix}.{key}")
            });
        }
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let n = arrays.entry(name.clone()).or_insert(0);
            prefix = format!("{name}[{n}]");
            *n += 1;
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            prefix = name.trim().to_string();
        }
    }
    None
}

/// For an `unknown field` error of a merged scene, adds the line of the
/// key in the file's own text (the merged text has no lines of its own).
pub(super) fn locate_unknown_key(e: Error, text: &str) -> Error {
    let Error::SceneParse { path, message } = e else {
        return e;
    };
    let key = message
        .split("unknown field `")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .map(str::to_string);
    let line = key.as_ref().and_then(|k| {
        text.lines().position(|l| {
            let t = l.trim_start();
            t.strip_prefix(k.as_str())
                .is_some_and(|rest| rest.trim_start().starts_with('=') || rest.starts_with('.'))
        })
    });
    let message = match (key, line) {
        (Some(k), Some(n)) => format!("line {}, column 1: `{k}`: {message}", n + 1),
        _ => message,
    };
    Error::SceneParse { path, message }
}

/// Keys the scene format refuses, each naming the key to use: (array of
/// tables, refused key, key to use, its unit, its value per refused value).
pub(super) const REMOVED_KEYS: &[(&str, &str, &str, &str, f64)] = &[(
    "materials",
    "density_ag_per_nm3",
    "density_kg_per_m3",
    "kg/m³",
    // A `density_ag_per_nm3` value is a number of fg/nm³: 1 fg/nm³ = 1e9 kg/m³.
    crate::base::units::KG_PER_M3_PER_FG_PER_NM3,
)];

/// A refused key is an error naming its field path, its value and the key
/// to use (with the value converted), before the schema would
/// call it only an unknown field.
pub(super) fn reject_removed_keys(table: &toml::Table) -> Result<()> {
    for &(array, old, new, unit, factor) in REMOVED_KEYS {
        let Some(items) = table.get(array).and_then(|v| v.as_array()) else {
            continue;
        };
        for (i, item) in items.iter().enumerate() {
            let Some(v) = item.get(old) else { continue };
            let num = v.as_float().or_else(|| v.as_integer().map(|n| n as f64));
            let (shown, converted) = match num {
                // 12 significant digits: 1.2e-6 · 1e9 reads as 1200.
                Some(x) => (
                    format!("{x:?}"),
                    format!(
                        "; this value is {} {unit}",
                        format!("{:.11e}", x * factor)
                            .parse::<f64>()
                            .unwrap_or(x * factor)
                    ),
                ),
                None => (v.to_string(), String::new()),
            };
            return Err(Error::invalid(
                format!("{array}[{i}].{old}"),
                shown,
                format!("removed; give {new} ({unit}{converted})"),
            ));
        }
    }
    Ok(())
}

/// Refuses a table of the schema given as an array (`run = [0.001]`,
/// `materials = [["m", 1.5, 1200]]`): serde reads a struct from a
/// sequence by position, so such a scene would load with its values in
/// whatever fields come first. Every table of the scene as it serializes
/// must be a table in `input` where `input` gives it.
pub(super) fn named_fields(scene: &Scene, input: &toml::Table) -> Result<()> {
    let out = toml::Value::try_from(scene)
        .map_err(|e| Error::Internal(format!("scene `{}` as TOML: {e}", scene.name)))?;
    match out {
        toml::Value::Table(o) => tables_of(&o, input, ""),
        _ => Ok(()),
    }
}

/// [`named_fields`] below the table at `path` (`""`: the top level).
pub(super) fn tables_of(out: &toml::Table, input: &toml::Table, path: &str) -> Result<()> {
    for (k, o) in out {
        if let Some(i) = input.get(k) {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            shape_of(o, i, &p)?;
        }
    }
    Ok(())
}

/// The value `i` the input gives at `path` has the shape of the schema's
/// `o` where `o` is a table (recursively, through arrays).
pub(super) fn shape_of(o: &toml::Value, i: &toml::Value, path: &str) -> Result<()> {
    use toml::Value as V;
    match (o, i) {
        (V::Table(o), V::Table(i)) => tables_of(o, i, path),
        (V::Table(_), other) => Err(Error::invalid(
            path,
            other.to_string(),
            "must be a table (`[table]` or `{ key = value, ... }`) naming its fields, not an array or a value",
        )),
        (V::Array(o), V::Array(i)) if o.len() == i.len() => {
            for (k, (o, i)) in o.iter().zip(i).enumerate() {
                shape_of(o, i, &format!("{path}[{k}]"))?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The scene of a table, or the schema error's message with the key path
/// (`families[1].count`: the table's own errors drop the indices) and the
/// echoed input cut.
pub(super) fn deserialize_table(table: toml::Table) -> std::result::Result<Scene, String> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        cut_parse_message(&format!(
            "{}\nin `{path}`",
            e.into_inner().message().trim_end()
        ))
    })
}

/// The schema error `message` of a scene with `sets` applied over the
/// file's table `before`, blamed on the first override with which the
/// table gives that error ([`Error::Override`]), or on the file
/// (`origin`, [`Error::SceneParse`]) if the file's table gives it alone.
pub(super) fn blame_override(
    mut before: toml::Table,
    sets: &[String],
    origin: &str,
    message: String,
) -> Error {
    let same = |t: &toml::Table| {
        let mut t = t.clone();
        preset::apply(&mut t).is_ok() && deserialize_table(t).err().as_ref() == Some(&message)
    };
    if !same(&before) {
        for s in sets {
            if overrides::apply(&mut before, s).is_err() {
                break;
            }
            if same(&before) {
                return Error::override_of(s, message);
            }
        }
    }
    Error::SceneParse {
        path: origin.to_string(),
        message,
    }
}

pub(super) fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}
