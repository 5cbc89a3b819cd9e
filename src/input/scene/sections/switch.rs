//! The scene's switchable tables (`[contact]`, `[vdw]`): a table present
//! is on, absent off. A table may say `enabled = false`, which reads as no
//! table (its other keys are still read and must be valid), and
//! `enabled = true`, which changes nothing; a table is written with
//! `enabled = true` as its first key. For
//! `#[serde(with = "switch")]` on an `Option` field.

use serde::de::{DeserializeOwned, Error as _, Unexpected};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Reads an optional table, `None` when absent or `enabled = false`.
pub fn deserialize<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: DeserializeOwned,
{
    let Some(mut table) = Option::<toml::Table>::deserialize(d)? else {
        return Ok(None);
    };
    let on = match table.remove("enabled") {
        None => true,
        Some(toml::Value::Boolean(b)) => b,
        Some(other) => {
            let what = other.type_str();
            return Err(D::Error::invalid_type(
                Unexpected::Other(what),
                &"a boolean `enabled`",
            ));
        }
    };
    let spec = toml::Value::Table(table)
        .try_into::<T>()
        .map_err(D::Error::custom)?;
    Ok(on.then_some(spec))
}

/// A table as read by [`deserialize`]: `enabled = true` first.
#[derive(Serialize)]
struct On<'a, T> {
    enabled: bool,
    #[serde(flatten)]
    spec: &'a T,
}

/// Writes an optional table (nothing when `None`).
pub fn serialize<S, T>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error>
where
    S: Serializer,
    T: Serialize,
{
    match v {
        Some(spec) => s.serialize_some(&On {
            enabled: true,
            spec,
        }),
        None => s.serialize_none(),
    }
}
