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

/// `intruder ARGS`, which must fail: its stderr.
fn refused(args: &[&str]) -> String {
    let (ok, _, stderr) = intruder_said(args);
    assert!(!ok, "{args:?} was accepted");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    stderr
}

#[test]
fn jobs_are_at_least_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    for cmd in [
        &["run", "scenes/small.ron", "--seeds", "1..2"][..],
        &["sweep", "scenes/small.ron", "--set", "intruder.width=4,5"][..],
    ] {
        let mut args = cmd.to_vec();
        args.extend(["--jobs", "0", "--out", out.to_str().unwrap()]);
        let e = refused(&args);
        assert!(e.contains("--jobs") && e.contains("at least 1"), "{e}");
        assert!(!out.exists(), "{cmd:?} --jobs 0 wrote something");
    }
}

/// A folder option naming a file is refused by name before any work starts.
#[test]
fn a_folder_option_that_names_a_file_is_refused_naming_the_option() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let f = file.to_str().unwrap();
    let scratch = tmp.path().join("scratch");
    let s = scratch.to_str().unwrap();
    for (args, option) in [
        (vec!["run", "scenes/small.ron", "--out", f], "--out"),
        (
            vec!["run", "scenes/small.ron", "--out", s, "--packings", f],
            "--packings",
        ),
        (
            vec![
                "sweep",
                "scenes/small.ron",
                "--set",
                "intruder.width=4",
                "--out",
                f,
            ],
            "--out",
        ),
        (vec!["figures", s, "--out", f], "--out"),
    ] {
        let e = refused(&args);
        assert!(
            e.contains(&format!("{option} {f}: is a file")),
            "{args:?}: {e}"
        );
    }
    assert!(!scratch.exists(), "a refused command wrote its folder");
}

#[test]
fn import_of_a_folder_says_it_wants_the_tracks_file() {
    let tmp = tempfile::tempdir().unwrap();
    let e = refused(&[
        "import",
        tmp.path().to_str().unwrap(),
        "--scene",
        "scenes/small.ron",
        "--calibration",
        "scenes/calibration-example.ron",
        "--out",
        tmp.path().join("run").to_str().unwrap(),
    ]);
    assert!(
        e.contains("is a folder; give the tracks file") && !e.contains(":0:"),
        "{e}"
    );
}

#[test]
fn export_without_a_format_names_both() {
    let e = refused(&["export", "scenes/small.ron"]);
    assert!(e.contains("--vtk") && e.contains("--lammps"), "{e}");
}

/// A missing folder is said to be missing; a folder of a group that holds no run is an
/// error naming it and its group, not a group dropped from the figures.
#[test]
fn figures_refuse_a_missing_folder_and_a_group_without_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("nonexist");
    let out = tmp.path().join("figs");
    let e = refused(&[
        "figures",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        e.contains(&format!("{}: no such folder", missing.display())),
        "{e}"
    );
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = refused(&[
        "figures",
        "--group",
        &format!("a={}", missing.display()),
        "--group",
        &format!("b={}", empty.display()),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(e.contains("no such folder"), "{e}");
    let e = refused(&[
        "figures",
        "--group",
        &format!("b={}", empty.display()),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        e.contains(&format!(
            "{} (--group b): holds no finished run",
            empty.display()
        )),
        "{e}"
    );
}

/// The only run found is unreadable: the message says which file and why.
#[test]
fn figures_over_one_corrupt_run_say_the_cause() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("run.ron"), "not a record").unwrap();
    let e = refused(&[
        "figures",
        run.to_str().unwrap(),
        "--out",
        tmp.path().join("figs").to_str().unwrap(),
    ]);
    assert!(
        e.contains("every run found was unreadable")
            && e.contains(&run.join("run.ron").display().to_string())
            && e.contains("not a run record"),
        "{e}"
    );
}

/// A value that is no number, and two values that are one scene, are refused before
/// anything runs, naming them.
#[test]
fn sweep_refuses_a_word_for_a_number_and_a_value_given_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    let sweep = |set: &str| {
        refused(&[
            "sweep",
            "scenes/small.ron",
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let e = sweep("intruder.width=abc");
    assert!(
        e.contains("field `intruder.width` = abc: `abc` is not a number"),
        "{e}"
    );
    for twice in ["intruder.width=3,3", "intruder.width=3,3.0"] {
        let e = sweep(twice);
        assert!(e.contains("are the same scene"), "{twice}: {e}");
    }
    let e = sweep("intruder.width=3,3.0");
    assert!(e.contains("intruder.width=3 and intruder.width=3.0"), "{e}");
    assert!(!out.exists());
}

/// Two scenes of one name in one ensemble would share run folders: refused before any run,
/// naming both files.
#[test]
fn an_ensemble_of_two_scenes_with_one_name_is_refused_naming_both() {
    let tmp = tempfile::tempdir().unwrap();
    let twin = tmp.path().join("twin.ron");
    // Another file, the same name: a copy, its width changed.
    let small =
        std::fs::read_to_string(std::path::Path::new(common::ROOT).join("scenes/small.ron"))
            .unwrap();
    std::fs::write(&twin, small.replace("width: 5.0", "width: 4.0")).unwrap();
    let out = tmp.path().join("ens");
    let e = refused(&[
        "run",
        "scenes/small.ron",
        twin.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        e.contains("scenes/small.ron (name `small`, seed 1) and")
            && e.contains(&format!("{} (name `small`, seed 1)", twin.display()))
            && e.contains("would both run into"),
        "{e}"
    );
    assert!(!out.join("small").exists(), "a run started");
}

/// A closed pipe ends the program quietly, as Unix tools end, not with a panic.
#[test]
fn a_closed_pipe_ends_the_program_quietly() {
    use std::process::Stdio;
    let mut child = common::intruder()
        .args(["check", "scenes/d10.ron"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Closing the reading end before the program writes: its first line meets a broken pipe.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

/// `check` says what a run needs of the machine, and ends its sentences.
#[test]
fn check_says_what_a_run_needs_in_whole_sentences() {
    let (ok, stdout, stderr) = intruder_said(&["check", "scenes/d10.ron"]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("a run needs  about") && stdout.contains("MB of disk"),
        "{stdout}"
    );
    assert!(stdout.contains("with the material's friction"), "{stdout}");
}
