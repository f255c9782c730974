//! Scene fields named by their path, as in the RON file (`intruder.width`,
//! `material.friction`, `discs.number_ratio`): setting one on a scene, and parsing
//! `FIELD=V1,V2,...` lists of values for sweeps and ladders.

use crate::input::scene::Scene;
use crate::output::sweep_record::Axis;
use ron::Value;

/// Parses `FIELD=V1,V2,...`.
pub fn parse_set(text: &str) -> Result<Axis, String> {
    let (field, values) = text.split_once('=').ok_or_else(|| {
        format!("--set {text}: expected FIELD=V1,V2,... (e.g. intruder.width=2.5,5)")
    })?;
    let values: Vec<String> = values
        .split(',')
        .map(|v| v.trim().to_string())
        .filter(|v| !v.is_empty())
        .collect();
    if field.trim().is_empty() || values.is_empty() {
        return Err(format!(
            "--set {text}: expected FIELD=V1,V2,... with at least one value"
        ));
    }
    Ok(Axis {
        field: field.trim().to_string(),
        values,
    })
}

/// The names of the fields of a RON struct value, for messages.
fn field_names(map: &ron::Map) -> String {
    map.keys()
        .filter_map(|k| match k {
            Value::String(s) => Some(format!("`{s}`")),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The scene with the field at `path` set to the RON value `value`; refused, naming the
/// field and the reason, when the path does not exist, the value has the wrong type, or
/// the resulting scene fails validation.
pub fn set_field(scene: &Scene, path: &str, value: &str) -> Result<Scene, String> {
    let text = ron::to_string(scene).map_err(|e| e.to_string())?;
    let mut root: Value = ron::from_str(&text).map_err(|e| e.to_string())?;
    let new: Value = ron::from_str(value)
        .map_err(|e| format!("field `{path}`: `{value}` is not a RON value ({})", e.code))?;
    let mut node = &mut root;
    let mut walked = String::new();
    for part in path.split('.') {
        let Value::Map(map) = node else {
            return Err(format!("unknown field `{path}`: `{walked}` has no fields"));
        };
        let names = field_names(map);
        let key = Value::String(part.to_string());
        let Some(child) = map.get_mut(&key) else {
            return Err(format!(
                "unknown field `{path}`: {} has the fields {names}",
                if walked.is_empty() {
                    "the scene".to_string()
                } else {
                    format!("`{walked}`")
                }
            ));
        };
        node = child;
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
    }
    if matches!(node, Value::Map(_)) {
        return Err(format!(
            "field `{path}` is a group of fields; set one of them, e.g. `{path}.{}`",
            match node {
                Value::Map(m) => field_names(m)
                    .split(", ")
                    .next()
                    .unwrap_or("")
                    .trim_matches('`')
                    .to_string(),
                _ => String::new(),
            }
        ));
    }
    *node = new;
    let derived: Scene = root
        .into_rust()
        .map_err(|e| format!("field `{path}` = {value}: {e}"))?;
    derived.validate().map_err(|e| e.to_string())?;
    Ok(derived)
}
