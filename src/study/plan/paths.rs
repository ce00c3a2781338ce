//! Dotted parameter paths (`suspension.precharge_pa`) in the serialised parameter tree: set,
//! read and flattened, a design resolved from the base and its overrides, and the keys no
//! design may vary.

use crate::study::spec::Model;
use crate::text::hint;
use toml::Value;

/// Keys no design may vary, whatever the model: the plan reads them from the study's base.
pub(super) const STUDY_KEYS: [(&str, &str); 2] = [
    (
        "simulation.speed_kmh",
        "speeds are a run's, not a design's; sweep them as `speed_kmh` in [sweep]",
    ),
    (
        "simulation.terrain_spacing_m",
        "the profiles are built once per terrain case at the study's spacing; set it in [simulation]",
    ),
];

/// Sets `path` (dot-separated) in a serialised parameter tree. Every segment must already exist,
/// so a misspelt path is an error; integers and floats convert to the field's kind.
pub(super) fn set_path(
    tree: &mut toml::Table,
    path: &str,
    value: &Value,
) -> std::result::Result<(), String> {
    let mut segments = path.split('.').peekable();
    let mut table = tree;
    while let Some(seg) = segments.next() {
        let slot = table
            .get_mut(seg)
            .ok_or_else(|| format!("`{path}` is not a parameter (no `{seg}`)"))?;
        if segments.peek().is_none() {
            *slot = match (&*slot, value) {
                (Value::Integer(_), Value::Float(f)) if f.fract() == 0.0 => {
                    Value::Integer(*f as i64)
                }
                (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
                _ => value.clone(),
            };
            return Ok(());
        }
        table = slot
            .as_table_mut()
            .ok_or_else(|| format!("`{path}`: `{seg}` is a value, not a table"))?;
    }
    Err(format!("`{path}` is empty"))
}

/// The leaves of a variant's override: `control = { law = "passive" }` (TOML's unquoted
/// dotted key `control.law`) sets `control.law` alone, not the whole `[control]` table.
pub(super) fn flatten(path: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Table(t) => {
            for (k, sub) in t {
                flatten(&format!("{path}.{k}"), sub, out);
            }
        }
        _ => out.push((path.to_string(), v.clone())),
    }
}

/// `message` about `path`, which names no parameter of `base`, with the parameters (or the
/// speeds of a sweep, `speed_kmh`) it may have meant.
pub(super) fn with_hint(base: &toml::Table, path: &str, message: String) -> String {
    let mut leaves = Vec::new();
    for (k, v) in base {
        flatten(k, v, &mut leaves);
    }
    let paths = leaves.iter().map(|(p, _)| p.as_str()).chain(["speed_kmh"]);
    format!("{message}{}", hint(path, paths))
}

/// Applies overrides to the base and deserialises the result strictly; a path that is not a
/// parameter is an error that suggests the parameters near it.
pub(super) fn resolve(
    base: &toml::Table,
    overrides: &[(&str, &Value)],
) -> std::result::Result<Model, String> {
    let mut tree = base.clone();
    for (path, value) in overrides {
        set_path(&mut tree, path, value).map_err(|m| with_hint(base, path, m))?;
    }
    Value::Table(tree)
        .try_into::<Model>()
        .map_err(|e| e.to_string().trim().to_string())
}

/// The value at dotted `path` of a parameter tree.
pub(crate) fn get_path<'a>(tree: &'a toml::Table, path: &str) -> Option<&'a Value> {
    let mut segments = path.split('.');
    let mut value = tree.get(segments.next()?)?;
    for seg in segments {
        value = value.as_table()?.get(seg)?;
    }
    Some(value)
}

/// The key of a sweep axis (`variant` for the variants).
pub(super) fn axis_key(name: &str) -> String {
    match name {
        "variant" => "variant".into(),
        "speed_kmh" => "sweep.speed_kmh".into(),
        _ => format!("sweep.\"{name}\""),
    }
}
