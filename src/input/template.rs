//! The commented scene template that `intruder new` writes: every field of the scene with
//! its default, under the doc comment of that field in `src/input/scene.rs`, which build.rs
//! copies into the table [`FIELD_DOCS`]. The doc comments are thus the one text of each
//! field's meaning; the README's scene table follows them (a test checks that it lists
//! every field).

use super::scene::{Intruder, Scene};

include!(concat!(env!("OUT_DIR"), "/field_docs.rs"));

/// Width of the template's lines, comments included.
const LINE_WIDTH: usize = 92;

/// The lines above `Scene(` in the template.
const HEADER: &str = "\
// Scene of the intruder-withdrawal experiment: the full-size set-up of the study, every
// field with its default and its doc comment (from src/input/scene.rs). Lengths in d_g
// (small disc diameter, 4 mm), times in seconds. Any field left out takes the default
// shown here.
";

/// The doc text of the field at `path` (e.g. `discs.count`), from [`FIELD_DOCS`].
pub fn field_doc(path: &str) -> Option<&'static str> {
    FIELD_DOCS
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(_, doc)| *doc)
}

/// A commented scene template for an intruder of width `width`, accepted by `check`: the
/// full-size set-up of the study with every field written out and explained.
pub fn template(name: &str, width: f64) -> String {
    let scene = Scene {
        name: name.to_string(),
        intruder: Intruder {
            width,
            ..Intruder::default()
        },
        ..Scene::default()
    };
    let mut out = String::from(HEADER);
    out.push_str("Scene");
    let mut open = Vec::new();
    for (k, line) in pretty_ron(&scene).lines().enumerate() {
        if let Some((path, indent)) = field_path(line, &mut open) {
            // A blank line before each struct of fields and after the last one.
            if k > 1 && (line.trim_end().ends_with('(') || out.ends_with("    ),\n")) {
                out.push('\n');
            }
            let doc = field_doc(&path).map(plain).unwrap_or_default();
            let margin = " ".repeat(indent);
            for comment in wrap(&doc, LINE_WIDTH.saturating_sub(indent + 3)) {
                out.push_str(&format!("{margin}// {comment}\n"));
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// The scene as RON without struct names, one field a line, four spaces an indent level.
fn pretty_ron(scene: &Scene) -> String {
    let config = ron::ser::PrettyConfig::default().indentor("    ".to_string());
    ron::ser::to_string_pretty(scene, config).expect("a scene always serialises")
}

/// For a line `name: value` of [`pretty_ron`]'s output, the field's path from the scene
/// (its parents read off the indentation) and the line's indentation; `open` holds the
/// path of the structs open at this line and is updated.
fn field_path(line: &str, open: &mut Vec<String>) -> Option<(String, usize)> {
    let indent = line.len() - line.trim_start().len();
    let (name, value) = line.trim_start().split_once(':')?;
    if indent < 4 || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return None;
    }
    open.truncate(indent / 4 - 1);
    let path = open
        .iter()
        .map(String::as_str)
        .chain([name])
        .collect::<Vec<_>>()
        .join(".");
    if value.trim() == "(" {
        open.push(name.to_string());
    }
    Some((path, indent))
}

/// The paths of every field of the scene, parents before their fields, in the order of
/// the serialised scene.
pub fn field_paths(scene: &Scene) -> Vec<String> {
    let mut open = Vec::new();
    pretty_ron(scene)
        .lines()
        .filter_map(|line| field_path(line, &mut open).map(|(path, _)| path))
        .collect()
}

/// A doc text as plain comment text: an intra-doc link ``[`a::b::Name`]`` becomes
/// `` `Name` ``.
fn plain(doc: &str) -> String {
    let mut out = String::new();
    let mut rest = doc;
    while let Some(start) = rest.find("[`") {
        let Some(len) = rest[start..].find("`]") else {
            break;
        };
        let target = &rest[start + 2..start + len];
        out.push_str(&rest[..start]);
        out.push('`');
        out.push_str(target.rsplit("::").next().unwrap_or(target));
        out.push('`');
        rest = &rest[start + len + 2..];
    }
    out.push_str(rest);
    out
}

/// `text` in lines of at most `width` characters, broken between words (a longer word
/// stands alone on its line).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A field added to the scene without a doc comment fails here (and so does a doc that
    /// build.rs could not attach to its field).
    #[test]
    fn every_field_of_the_scene_has_a_doc() {
        let paths = field_paths(&Scene::default());
        assert!(paths.len() > 30, "{paths:?}");
        let missing: Vec<&String> = paths
            .iter()
            .filter(|p| field_doc(p).is_none_or(|d| d.trim().is_empty()))
            .collect();
        assert!(
            missing.is_empty(),
            "fields without a doc comment: {missing:?}"
        );
        let unknown: Vec<&str> = FIELD_DOCS
            .iter()
            .map(|(p, _)| *p)
            .filter(|p| !paths.iter().any(|q| q == p))
            .collect();
        assert!(unknown.is_empty(), "docs of no field: {unknown:?}");
    }

    /// The field paths in the first column of the table under `## The scene format`: a
    /// name without a dot takes the parent of the dotted name before it in the same cell
    /// (`discs.small_diameter`, `large_diameter` names two fields of `discs`).
    fn scene_table_fields(readme: &str) -> Vec<String> {
        let table = readme
            .split("## The scene format")
            .nth(1)
            .unwrap_or_default();
        let mut listed = Vec::new();
        for row in table
            .lines()
            .skip_while(|l| !l.starts_with("| field |"))
            .skip(2)
            .take_while(|l| l.starts_with('|'))
        {
            let first = row.split('|').nth(1).unwrap_or_default();
            let mut parent = String::new();
            for name in first.split('`').skip(1).step_by(2) {
                if let Some((p, _)) = name.rsplit_once('.') {
                    parent = format!("{p}.");
                    listed.push(name.to_string());
                } else {
                    listed.push(format!("{parent}{name}"));
                }
            }
        }
        listed
    }

    /// The README's scene table lists every field of the scene that holds a value, and no
    /// other.
    #[test]
    fn the_readme_scene_table_lists_every_field() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
            .expect("README.md is readable");
        let listed = scene_table_fields(&readme);
        let paths = field_paths(&Scene::default());
        // The fields that hold a value: a struct's own line is followed by its fields.
        let leaves: Vec<&String> = paths
            .iter()
            .filter(|p| !paths.iter().any(|q| q.starts_with(&format!("{p}."))))
            .collect();
        let missing: Vec<&&String> = leaves.iter().filter(|p| !listed.contains(p)).collect();
        assert!(missing.is_empty(), "README's scene table lacks {missing:?}");
        let unknown: Vec<&String> = listed.iter().filter(|l| !leaves.contains(l)).collect();
        assert!(
            unknown.is_empty(),
            "README's scene table lists no field {unknown:?}"
        );
    }

    #[test]
    fn the_readme_table_is_read_by_rows_and_cells() {
        let readme = "# x\n| field | a |\n## The scene format\n\ntext `no.field`\n\n\
                      | field | default | meaning |\n| --- | --- | --- |\n\
                      | `seed` | 1 | seed |\n| `cell.width`, `cell.height` | 1, 2 | `a.b` |\n\
                      | `discs.small_diameter`, `large_diameter` | 1 | d |\n\n| `after` | |\n";
        assert_eq!(
            scene_table_fields(readme),
            [
                "seed",
                "cell.width",
                "cell.height",
                "discs.small_diameter",
                "discs.large_diameter"
            ]
        );
    }

    #[test]
    fn doc_text_becomes_comment_lines() {
        assert_eq!(
            plain("caps it ([`crate::input::contact_load::ContactLoad`]): so [`GRAVITY`]."),
            "caps it (`ContactLoad`): so `GRAVITY`."
        );
        assert_eq!(wrap("aa bb cc dddddd e", 5), ["aa bb", "cc", "dddddd", "e"]);
    }

    #[test]
    fn every_field_is_written_under_its_doc() {
        let text = template("t", 7.5);
        for line in text.lines() {
            assert!(line.chars().count() <= LINE_WIDTH, "{line}");
        }
        let lines: Vec<&str> = text.lines().collect();
        let mut open = Vec::new();
        let mut fields = 0;
        for (k, line) in lines.iter().enumerate() {
            if let Some((path, _)) = field_path(line, &mut open) {
                fields += 1;
                assert!(
                    lines[k - 1].trim_start().starts_with("// "),
                    "{path}: {line}"
                );
            }
        }
        assert_eq!(fields, field_paths(&Scene::default()).len());
        assert!(text.contains("    name: \"t\",\n"), "{text}");
        assert!(text.contains("        width: 7.5,\n"), "{text}");
    }
}
