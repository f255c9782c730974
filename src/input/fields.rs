//! Scene fields named by their path, as in the RON file (`intruder.width`,
//! `material.friction`, `discs.number_ratio`): setting one on a scene, and parsing
//! `FIELD=V1,V2,...` lists of values for sweeps and ladders.

use crate::input::scene::Scene;
use ron::Value;
use serde::{Deserialize, Serialize};

/// One swept field and its values (as RON text, e.g. `3.5`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Path of the field, e.g. `intruder.width`.
    pub field: String,
    /// The values, as written on the command line.
    pub values: Vec<String>,
}

/// Splits `text` on the commas outside brackets, parentheses, braces and double-quoted
/// strings, trimming each piece: `(10,7),(1,1)` is `(10,7)` and `(1,1)`, so that a RON
/// tuple, list or struct is one value. Refused when a bracket closes one never opened or
/// is never closed.
pub fn split_values(text: &str) -> Result<Vec<&str>, String> {
    let mut pieces = Vec::new();
    let mut open = Vec::new();
    let (mut in_string, mut escaped, mut start) = (false, false, 0);
    for (i, c) in text.char_indices() {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '(' | '[' | '{' => open.push(c),
            ')' | ']' | '}' => {
                let opener = match c {
                    ')' => '(',
                    ']' => '[',
                    _ => '{',
                };
                if open.pop() != Some(opener) {
                    return Err(format!("`{c}` closes no `{opener}` in `{text}`"));
                }
            }
            ',' if open.is_empty() => {
                pieces.push(text[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    if let Some(c) = open.last() {
        return Err(format!("`{c}` is never closed in `{text}`"));
    }
    if in_string {
        return Err(format!("a string is never closed in `{text}`"));
    }
    pieces.push(text[start..].trim());
    Ok(pieces)
}

/// Parses `FIELD=V1,V2,...` (the value of `--set`, which clap names in its message), the
/// values split on the commas outside brackets ([`split_values`]): `discs.number_ratio=
/// (10,7),(1,1)` is two values. Refused without a field, without a value, or with an
/// empty one (`2.5,,3`).
pub fn parse_set(text: &str) -> Result<Axis, String> {
    let (field, values) = text
        .split_once('=')
        .ok_or("expected FIELD=V1,V2,... (e.g. intruder.width=2.5,5)")?;
    let field = field.trim();
    if field.is_empty() || values.trim().is_empty() {
        return Err("expected FIELD=V1,V2,... with at least one value".into());
    }
    let values = split_values(values)?;
    if let Some(k) = values.iter().position(|v| v.is_empty()) {
        return Err(format!(
            "expected FIELD=V1,V2,... with no empty value (value {} of `{field}` is empty)",
            k + 1
        ));
    }
    Ok(Axis {
        field: field.to_string(),
        values: values.into_iter().map(str::to_string).collect(),
    })
}

/// The names of the fields of a struct value, for messages.
fn field_names(map: &serde_json::Map<String, serde_json::Value>) -> String {
    map.keys()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The scene with the field at `path` set to the RON value `value`; refused, naming the
/// field and the reason, when the path does not exist, the value has the wrong type, or
/// the resulting scene fails validation. The scene is walked as a JSON tree, which keeps
/// the name of an enum's variant (`packing.protocol = Tilt`), where a RON value would not.
pub fn set_field(scene: &Scene, path: &str, value: &str) -> Result<Scene, String> {
    use serde_json::Value as Json;
    let mut root = serde_json::to_value(scene).map_err(|e| e.to_string())?;
    let new: Value = ron::from_str(value)
        .map_err(|e| format!("field `{path}`: `{value}` is not a RON value ({})", e.code))?;
    let mut node = &mut root;
    let mut walked = String::new();
    for part in path.split('.') {
        let Json::Object(map) = node else {
            return Err(format!("unknown field `{path}`: `{walked}` has no fields"));
        };
        let names = field_names(map);
        let Some(child) = map.get_mut(part) else {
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
    if let Json::Object(m) = node {
        return Err(format!(
            "field `{path}` is a group of fields; set one of them, e.g. `{path}.{}`",
            m.keys().next().map(String::as_str).unwrap_or("")
        ));
    }
    // A bare name (`Tilt`) reads in RON as a unit value: it is the variant of an enum
    // field, which the JSON tree holds as its name.
    let expected = match &*node {
        Json::Number(_) => "a number",
        Json::Bool(_) => "true or false",
        Json::String(_) => "one of the field's names",
        Json::Array(_) => "a tuple of numbers, e.g. (10, 7)",
        _ => "a value of the field's type",
    };
    let wrong = |e: &dyn std::fmt::Display| match expected {
        "a number" => format!("field `{path}` = {value}: {e}"),
        _ => format!("field `{path}` = {value}: expected {expected} ({e})"),
    };
    *node = match (&*node, &new) {
        (Json::String(_), Value::Unit) => Json::String(value.trim().to_string()),
        (Json::Number(_), Value::Number(_)) | (Json::Array(_), Value::Seq(_)) => {
            serde_json::to_value(&new).map_err(|e| wrong(&e))?
        }
        (Json::Number(_), _) => {
            return Err(format!(
                "field `{path}` = {value}: `{value}` is not a number"
            ))
        }
        _ => serde_json::to_value(&new).map_err(|e| wrong(&e))?,
    };
    let derived: Scene = serde_json::from_value(root).map_err(|e| wrong(&e))?;
    derived.validate().map_err(|e| e.to_string())?;
    Ok(derived)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_on_the_commas_outside_brackets() {
        assert_eq!(split_values("2.5, 3 ,3.5").unwrap(), ["2.5", "3", "3.5"]);
        assert_eq!(split_values("(10,7),(1,1)").unwrap(), ["(10,7)", "(1,1)"]);
        assert_eq!(
            split_values("[1,(2,3)], {\"a\": 1, \"b\": 2},\"x,)\\\"y\"").unwrap(),
            ["[1,(2,3)]", "{\"a\": 1, \"b\": 2}", "\"x,)\\\"y\""]
        );
        assert!(split_values("(10,7").unwrap_err().contains("never closed"));
        assert!(split_values("10,7)").unwrap_err().contains("closes no"));
        assert!(split_values("(10,7]").unwrap_err().contains("closes no"));
    }

    #[test]
    fn a_set_is_a_field_and_its_values() {
        let axis = parse_set("discs.number_ratio=(10,7),(1,1)").unwrap();
        assert_eq!(axis.field, "discs.number_ratio");
        assert_eq!(axis.values, ["(10,7)", "(1,1)"]);
        let axis = parse_set(" intruder.width = 2.5,5 ").unwrap();
        assert_eq!(
            (axis.field.as_str(), &axis.values[..]),
            ("intruder.width", &["2.5".to_string(), "5".into()][..])
        );
        assert!(parse_set("intruder.width")
            .unwrap_err()
            .contains("FIELD=V1,V2"));
        for no_value in ["intruder.width=", "intruder.width= ", "=3"] {
            assert!(parse_set(no_value)
                .unwrap_err()
                .contains("at least one value"));
        }
        for empty in [
            "intruder.width=2.5,,3",
            "intruder.width=2.5,",
            "intruder.width=,2.5",
        ] {
            assert!(parse_set(empty).unwrap_err().contains("empty"), "{empty}");
        }
        assert!(parse_set("discs.number_ratio=(10,7")
            .unwrap_err()
            .contains("never closed"));
    }
}
