//! Scene files: every shipped scene is valid, and every bad scene in `tests/bad_scenes/`
//! is refused by `intruder check` with the message it must give, without a panic.

use std::path::Path;
use std::process::Command;

fn intruder(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_intruder"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn shipped_scenes_are_valid() {
    for name in ["d2.5", "d5", "d7.5", "d10", "small"] {
        let path = format!("scenes/{name}.ron");
        let (ok, stdout, stderr) = intruder(&["check", &path]);
        assert!(ok, "{path}: {stderr}");
        assert!(stdout.contains("valid scene"), "{stdout}");
    }
    let full = intruder::input::scene::Scene::load(Path::new("scenes/d2.5.ron")).unwrap();
    assert_eq!(full.discs.count, 5500);
    assert_eq!(full.intruder.width, 2.5);
    assert_eq!(full.intruder.steps, 160);
}

/// Each bad scene and fragments its error message must contain.
const BAD: &[(&str, &[&str])] = &[
    (
        "syntax.ron",
        &["tests/bad_scenes/syntax.ron:3:", "Expected"],
    ),
    (
        "unknown_field.ron",
        &["unknown_field.ron:3:", "tip_hieght", "tip_height"],
    ),
    ("negative_width.ron", &["intruder.width", "-2.5", "> 0"]),
    ("zero_width.ron", &["intruder.width", "= 0", "> 0"]),
    (
        "wider_than_cell.ron",
        &["intruder.width", "40", "narrower than the cell"],
    ),
    (
        "too_many_discs.ron",
        &["discs.count", "5500", "too many discs"],
    ),
    ("zero_dt.ron", &["solver.dt", "= 0", "[1e-6, 0.0015]"]),
    (
        "negative_friction.ron",
        &["material.friction", "-0.1", "[0, 10]"],
    ),
    ("wrong_type.ron", &["wrong_type.ron:1:", "integer"]),
    (
        "heavy_lids.ron",
        &[
            "solver.max_corrective_velocity",
            "must be at least 298",
            "crushed",
        ],
    ),
];

#[test]
fn bad_scenes_are_refused_with_clear_messages() {
    for (file, fragments) in BAD {
        let path = format!("tests/bad_scenes/{file}");
        let (ok, _, stderr) = intruder(&["check", &path]);
        assert!(!ok, "{path} was accepted");
        assert!(!stderr.contains("panicked"), "{path}: {stderr}");
        for f in *fragments {
            assert!(stderr.contains(f), "{path}: message lacks `{f}`:\n{stderr}");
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

/// Runs `intruder accuracy scenes/small.ron ARGS --out DIR`, which must be refused before
/// anything runs (no reference run folder appears); returns what it said on stderr.
fn accuracy_refused(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("acc");
    let mut all = vec!["accuracy", "scenes/small.ron"];
    all.extend_from_slice(args);
    all.extend(["--out", out.to_str().unwrap()]);
    let (ok, _, stderr) = intruder(&all);
    assert!(!ok, "accuracy {args:?} was accepted");
    assert!(
        !out.join("reference").exists(),
        "accuracy {args:?}: nothing runs before the check"
    );
    stderr
}

#[test]
fn accuracy_refuses_an_unknown_rung_naming_the_known_ones() {
    let stderr = accuracy_refused(&["--only", "sleept-0.02,nope"]);
    assert!(stderr.contains("--only nope: no such rung"), "{stderr}");
    assert!(
        stderr.contains("sleept-0.02") && stderr.contains("dt-0.5ms"),
        "{stderr}"
    );
}

#[test]
fn accuracy_refuses_a_reference_rest_rule_that_is_not_a_speed_and_a_time() {
    let stderr = accuracy_refused(&["--reference-rest=-0.2,0.05"]);
    assert!(
        stderr.contains("rung reference") && stderr.contains("solver.sleep_velocity"),
        "{stderr}"
    );
    let stderr = accuracy_refused(&["--reference-rest", "0.2"]);
    assert!(stderr.contains("--reference-rest"), "{stderr}");
}

#[test]
fn accuracy_refuses_a_rung_of_ones_own_that_repeats_another() {
    let stderr = accuracy_refused(&["--rung", "sleep_velocity=2.0"]);
    assert!(
        stderr.contains("--rung sleep_velocity=2.0: the same settings as the rung default"),
        "{stderr}"
    );
    let stderr = accuracy_refused(&["--rung", "sleep_speed=1"]);
    assert!(
        stderr.contains("sleep_speed") && stderr.contains("sleep_velocity"),
        "{stderr}"
    );
}
