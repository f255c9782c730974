//! What the commands refuse before anything runs, naming what is wrong: `accuracy` with an
//! unknown rung, a bad reference rest rule or a rung of one's own that repeats another,
//! `sweep` with a bad field path or value, `figures` over a folder without runs. (Bad scene
//! files are in `scenes.rs`.) Nothing here simulates.

mod common;

use common::{analysis_options, figures_of, intruder_output, intruder_said};

/// Runs `intruder accuracy scenes/small.ron ARGS --out DIR`, which must be refused before
/// anything runs (no reference run folder appears); returns what it said on stderr.
fn accuracy_refused(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("acc");
    let mut all = vec!["accuracy", "scenes/small.ron"];
    all.extend_from_slice(args);
    all.extend(["--out", out.to_str().unwrap()]);
    let (ok, _, stderr) = intruder_said(&all);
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
        stderr.contains("sleept-0.02") && stderr.contains("dt-0.125ms"),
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

#[test]
fn sweep_refuses_bad_paths_and_values_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    for (set, fragments) in [
        (
            "intruder.widht=4",
            &["unknown field `intruder.widht`", "`width`"][..],
        ),
        ("lids.weight=-1", &["lids.weight", "-1"][..]),
        ("intruder.steps=many", &["intruder.steps"][..]),
        ("intruder.width", &["FIELD=V1,V2"][..]),
    ] {
        let out = tmp.path().join("never");
        let o = intruder_output(&[
            "sweep",
            "scenes/small.ron",
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{set} accepted");
        let stderr = String::from_utf8_lossy(&o.stderr);
        for f in fragments {
            assert!(stderr.contains(f), "{set}: message lacks `{f}`: {stderr}");
        }
        assert!(!out.exists(), "{set}: something was written");
    }
}

#[test]
fn figures_refuse_a_folder_without_runs_naming_it() {
    let empty = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    let err = figures_of(&[empty.path().to_owned()], out.path(), analysis_options())
        .unwrap_err()
        .to_string();
    assert!(err.contains(&empty.path().display().to_string()), "{err}");
    assert!(err.contains("no finished run"), "{err}");
}
