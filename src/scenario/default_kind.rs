//! Serde helper for the scenario's sections selected by `kind` (`[reference]`, `[planner]`):
//! a section written without `kind` is its default kind's (the paper's circle, the Riccati
//! planner), so that every key of a scenario has a default. Errors inside such a section keep
//! the section's place in the document and say which kind was assumed.

use serde::de::{DeserializeOwned, Deserializer, Error};
use serde::Deserialize;

/// A section type selected by `kind`, with the kind a section without one takes.
pub(crate) trait DefaultKind {
    /// The `kind` of a section that names none.
    const DEFAULT_KIND: &'static str;
}

/// Deserialize a section, giving it [`DefaultKind::DEFAULT_KIND`] when it has no `kind`.
pub(crate) fn or_default_kind<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: DeserializeOwned + DefaultKind,
{
    let mut table = toml::Table::deserialize(d)?;
    let assumed = !table.contains_key("kind");
    if assumed {
        table.insert("kind".into(), toml::Value::String(T::DEFAULT_KIND.into()));
    }
    T::deserialize(toml::Value::Table(table.clone())).map_err(|e| {
        let message = with_key(e.message().trim_end(), &table);
        D::Error::custom(if assumed {
            format!(
                "{message} (no kind given: kind = \"{}\" assumed)",
                T::DEFAULT_KIND
            )
        } else {
            message.to_string()
        })
    })
}

/// serde's message for a bad value inside a section selected by `kind` has no key ("invalid
/// type: string \"x\", expected f64"): the key whose value is the one the message shows, when
/// exactly one is, goes in front ("speed: invalid type ...").
fn with_key(message: &str, table: &toml::Table) -> String {
    let shown = ["invalid type: ", "invalid value: "]
        .iter()
        .find_map(|p| message.strip_prefix(p))
        .and_then(|rest| rest.split_once(", expected"))
        .map(|(shown, _)| shown);
    let Some(shown) = shown else {
        return message.to_string();
    };
    let mut keys = Vec::new();
    for (key, value) in table.iter().filter(|(k, _)| *k != "kind") {
        if unexpected(value).as_deref() == Some(shown) {
            keys.push(key.clone());
        }
        for (i, item) in value.as_array().into_iter().flatten().enumerate() {
            if unexpected(item).as_deref() == Some(shown) {
                keys.push(format!("{key}[{i}]"));
            }
        }
    }
    match keys.as_slice() {
        [key] => format!("{key}: {message}"),
        _ => message.to_string(),
    }
}

/// How serde shows `value` in an "invalid type" message.
fn unexpected(value: &toml::Value) -> Option<String> {
    use serde::de::Unexpected;
    Some(match value {
        toml::Value::String(s) => Unexpected::Str(s).to_string(),
        toml::Value::Integer(i) => Unexpected::Signed(*i).to_string(),
        toml::Value::Float(f) => Unexpected::Float(*f).to_string(),
        toml::Value::Boolean(b) => Unexpected::Bool(*b).to_string(),
        toml::Value::Array(_) => Unexpected::Seq.to_string(),
        toml::Value::Table(_) => Unexpected::Map.to_string(),
        toml::Value::Datetime(_) => return None,
    })
}

/// Deserialize `reference.segments` one element at a time, so that an error names the segment
/// ("segments[2]: missing field `radius`"): inside a section selected by `kind`, serde's own
/// message has no path.
pub(crate) fn segments<'de, D>(d: D) -> Result<Vec<crate::reference::Segment>, D::Error>
where
    D: Deserializer<'de>,
{
    indexed("segments", d)
}

/// A list whose elements are deserialized one by one, errors prefixed with `name[i]`.
fn indexed<'de, D, T>(name: &str, d: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: DeserializeOwned,
{
    Vec::<toml::Value>::deserialize(d)?
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            T::deserialize(v)
                .map_err(|e| D::Error::custom(format!("{name}[{i}]: {}", e.message().trim_end())))
        })
        .collect()
}
