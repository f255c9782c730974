//! Two things the crate would otherwise repeat by hand:
//!
//! - the versions of the engine and of the random-number generator, read from Cargo.lock,
//!   so that a run's record and the packing cache's key say what made them:
//!   `RAPIER2D_VERSION` and `RAND_VERSION` for `env!`;
//! - the doc comment of every field of the scene, read from `src/input/scene.rs`, so that
//!   the template of `intruder new` explains each field in the words of its one definition:
//!   `$OUT_DIR/field_docs.rs`, included by `src/input/template.rs`.

use std::path::Path;

/// The version of the dependency `name` of this package in the lock file's text: the one
/// named in the package's own dependency list (`"name x.y.z"` when several versions are
/// locked), else the only locked package of that name.
fn locked_version(lock: &str, name: &str) -> Option<String> {
    let packages: Vec<&str> = lock.split("[[package]]").collect();
    let field = |p: &str, key: &str| {
        p.lines()
            .find_map(|l| l.strip_prefix(&format!("{key} = \"")))
            .map(|v| v.trim_end_matches('"').to_string())
    };
    let own = packages
        .iter()
        .find(|p| field(p, "name").as_deref() == Some(env!("CARGO_PKG_NAME")))?;
    let listed = own
        .lines()
        .map(|l| l.trim().trim_matches(|c| c == '"' || c == ','))
        .find(|l| *l == name || l.starts_with(&format!("{name} ")))?;
    if let Some((_, version)) = listed.split_once(' ') {
        return Some(version.to_string());
    }
    let versions: Vec<String> = packages
        .iter()
        .filter(|p| field(p, "name").as_deref() == Some(name))
        .filter_map(|p| field(p, "version"))
        .collect();
    (versions.len() == 1).then(|| versions[0].clone())
}

/// A field of a struct: its name, its type as written, its doc text.
struct Field {
    name: String,
    ty: String,
    doc: String,
}

/// The `pub` fields of every `pub struct ... {` in the source, with the text of the `///`
/// lines above each (joined by spaces; an undocumented field gets an empty text).
fn struct_fields(source: &str) -> Vec<(String, Vec<Field>)> {
    let mut structs: Vec<(String, Vec<Field>)> = Vec::new();
    let mut inside = false;
    let mut doc: Vec<String> = Vec::new();
    for line in source.lines() {
        let t = line.trim();
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim().to_string());
            continue;
        }
        if t.starts_with("#[") {
            continue;
        }
        if let Some(name) = t
            .strip_prefix("pub struct ")
            .and_then(|r| r.strip_suffix('{'))
        {
            structs.push((name.trim().to_string(), Vec::new()));
            inside = true;
        } else if inside && t.starts_with('}') {
            inside = false;
        } else if let (true, Some((name, ty))) = (
            inside,
            t.strip_prefix("pub ").and_then(|f| f.split_once(':')),
        ) {
            let doc = doc.iter().filter(|l| !l.is_empty()).cloned();
            structs.last_mut().expect("inside a struct").1.push(Field {
                name: name.trim().to_string(),
                ty: ty.trim().trim_end_matches(',').trim().to_string(),
                doc: doc.collect::<Vec<_>>().join(" "),
            });
        }
        doc.clear();
    }
    structs
}

/// `(path, doc)` of every field reachable from struct `root`, depth first in the order of
/// the source: a field whose type is another struct of the source is followed by its fields
/// (`discs`, then `discs.count`, ...).
fn field_docs(structs: &[(String, Vec<Field>)], root: &str, prefix: &str) -> Vec<(String, String)> {
    let Some((_, fields)) = structs.iter().find(|(name, _)| name == root) else {
        return Vec::new();
    };
    let mut docs = Vec::new();
    for f in fields {
        let path = format!("{prefix}{}", f.name);
        docs.push((path.clone(), f.doc.clone()));
        docs.extend(field_docs(structs, &f.ty, &format!("{path}.")));
    }
    docs
}

/// Writes `$OUT_DIR/field_docs.rs`: the table `FIELD_DOCS` of the scene's field docs.
fn write_field_docs() {
    let scene_rs = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/input/scene.rs");
    println!("cargo:rerun-if-changed=src/input/scene.rs");
    let source = std::fs::read_to_string(&scene_rs).expect("src/input/scene.rs is readable");
    let docs = field_docs(&struct_fields(&source), "Scene", "");
    assert!(
        !docs.is_empty(),
        "build.rs found no fields of `pub struct Scene` in src/input/scene.rs"
    );
    let mut out = String::from(
        "/// The doc comment of every field of the scene, by its path from `Scene`, depth first in\n\
         /// the order of `src/input/scene.rs`: generated from that file by build.rs.\n\
         pub const FIELD_DOCS: &[(&str, &str)] = &[\n",
    );
    for (path, doc) in &docs {
        out.push_str(&format!("    ({path:?}, {doc:?}),\n"));
    }
    out.push_str("];\n");
    let target =
        Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("field_docs.rs");
    std::fs::write(&target, out).expect("OUT_DIR is writable");
}

fn main() {
    write_field_docs();
    let lock_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.lock");
    println!("cargo:rerun-if-changed=Cargo.lock");
    let lock = std::fs::read_to_string(&lock_path).unwrap_or_default();
    for (name, var) in [("rapier2d", "RAPIER2D_VERSION"), ("rand", "RAND_VERSION")] {
        let version = locked_version(&lock, name).unwrap_or_else(|| "unknown".to_string());
        println!("cargo:rustc-env={var}={version}");
    }
}
