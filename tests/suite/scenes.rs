//! Scene files: every shipped scene is valid, and every bad scene in `tests/bad_scenes/`
//! is refused, by `Scene::load` and by `intruder check`, with the message it must give,
//! without a panic.
//!
//! A bad scene carries its expected message itself: each line `//^ TEXT` in the file is a
//! text the message must contain (RON reads it as a comment). Put such lines after the
//! offending line, so that they do not shift a `file:line:column` of a syntax error. A bad
//! scene without a `//^` line fails the test.

use crate::common;

use common::{intruder_said as intruder, ROOT};
use intruder::input::scene::Scene;
use std::path::{Path, PathBuf};

#[test]
fn shipped_scenes_are_valid() {
    for name in ["d2.5", "d5", "d7.5", "d10", "small"] {
        let path = format!("scenes/{name}.ron");
        let (ok, stdout, stderr) = intruder(&["check", &path]);
        assert!(ok, "{path}: {stderr}");
        assert!(stdout.contains("valid scene"), "{stdout}");
    }
    let full = Scene::load(Path::new("scenes/d2.5.ron")).unwrap();
    assert_eq!(full.discs.count, 5500);
    assert_eq!(full.intruder.width, 2.5);
    assert_eq!(full.intruder.steps, 160);
}

/// The folder of the bad scenes, as a path relative to the crate's folder.
const BAD_SCENES: &str = "tests/bad_scenes";

/// Every `*.ron` file of `tests/bad_scenes/` (its path relative to the crate's folder) with
/// the texts of its `//^` lines, in the order of their names.
fn bad_scenes() -> Vec<(PathBuf, Vec<String>)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join(BAD_SCENES))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .map(|p| Path::new(BAD_SCENES).join(p.file_name().unwrap()))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no bad scene in {BAD_SCENES}/");
    paths
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(Path::new(ROOT).join(&path)).unwrap();
            let expected: Vec<String> = text
                .lines()
                .filter_map(|l| l.trim_start().strip_prefix("//^"))
                .map(|t| t.trim().to_owned())
                .collect();
            assert!(
                !expected.is_empty() && expected.iter().all(|t| !t.is_empty()),
                "{}: a bad scene says what its message must contain, in lines `//^ TEXT`",
                path.display()
            );
            (path, expected)
        })
        .collect()
}

#[test]
fn bad_scenes_are_refused_by_load_with_the_message_each_file_expects() {
    for (path, expected) in bad_scenes() {
        let full = Path::new(ROOT).join(&path);
        let e = match Scene::load(&full) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains(&full.display().to_string()),
            "{}: message does not name the file:\n{e}",
            path.display()
        );
        for f in &expected {
            assert!(
                e.contains(f.as_str()),
                "{}: message lacks `{f}`:\n{e}",
                path.display()
            );
        }
    }
}

#[test]
fn bad_scenes_are_refused_by_check_naming_the_file() {
    for (path, expected) in bad_scenes() {
        let path = path.to_str().unwrap();
        let (ok, _, stderr) = intruder(&["check", path]);
        assert!(!ok, "{path} was accepted");
        assert!(!stderr.contains("panicked"), "{path}: {stderr}");
        assert!(
            stderr.contains(path),
            "{path}: message does not name the file:\n{stderr}"
        );
        for f in &expected {
            assert!(
                stderr.contains(f.as_str()),
                "{path}: message lacks `{f}`:\n{stderr}"
            );
        }
    }
}

#[test]
fn missing_scene_names_the_file() {
    let (ok, _, stderr) = intruder(&["check", "scenes/no-such-scene.ron"]);
    assert!(!ok);
    assert!(stderr.contains("scenes/no-such-scene.ron"), "{stderr}");
}

#[test]
fn new_writes_a_template_that_check_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.ron");
    let p = path.to_str().unwrap();
    let (ok, _, stderr) = intruder(&["new", p, "--width", "7.5"]);
    assert!(ok, "{stderr}");
    let (ok, stdout, stderr) = intruder(&["check", p]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("D = 7.5 d_g"), "{stdout}");
    // It does not overwrite without being asked.
    let (ok, _, stderr) = intruder(&["new", p, "--width", "5"]);
    assert!(!ok);
    assert!(stderr.contains("--force"), "{stderr}");
    // A width that does not fit the cell is refused, naming the field.
    let wide = dir.path().join("wide.ron");
    let (ok, _, stderr) = intruder(&["new", wide.to_str().unwrap(), "--width", "200"]);
    assert!(!ok);
    assert!(stderr.contains("intruder.width"), "{stderr}");
    assert!(!wide.exists());
}
