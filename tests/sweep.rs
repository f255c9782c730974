//! `intruder sweep` on the small scene: two values of a field make two derived scenes that
//! differ in that field only, both ensembles run, and the summary against the value is
//! drawn; bad paths and values are refused before anything runs.

use intruder::input::scene::Scene;
use std::path::Path;
use std::process::Command;

fn intruder(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_intruder"))
        .args(args)
        .arg("--out")
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

#[test]
fn a_sweep_over_two_values_runs_both_and_draws_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let o = intruder(
        &[
            "sweep",
            "scenes/small.ron",
            "--set",
            "material.friction=0.1,0.2",
            "--seeds",
            "1..1",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = Scene::load(&out.join("small-material.friction=0.1.ron")).unwrap();
    let b = Scene::load(&out.join("small-material.friction=0.2.ron")).unwrap();
    assert_eq!((a.material.friction, b.material.friction), (0.1, 0.2));
    // Nothing but the swept field (and the name) differs.
    let same = Scene {
        name: a.name.clone(),
        material: a.material.clone(),
        ..b.clone()
    };
    assert_eq!(same, a);
    for s in [&a, &b] {
        assert!(out.join(&s.name).join("seed-1").join("run.ron").is_file());
    }
    for f in [
        "sweep_gamma0.png",
        "sweep_Dp.png",
        "sweep_alpha.png",
        "results.ron",
    ] {
        assert!(out.join("figures").join(f).is_file(), "{f} missing");
    }
    let results = std::fs::read_to_string(out.join("figures/results.ron")).unwrap();
    assert!(results.contains("small-material.friction=0.1"));
    assert!(results.contains("small-material.friction=0.2"));
}

#[test]
fn bad_paths_and_values_are_refused_before_anything_runs() {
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
        let o = intruder(&["sweep", "scenes/small.ron", "--set", set], &out);
        assert!(!o.status.success(), "{set} accepted");
        let stderr = String::from_utf8_lossy(&o.stderr);
        for f in fragments {
            assert!(stderr.contains(f), "{set}: message lacks `{f}`: {stderr}");
        }
        assert!(!out.exists(), "{set}: something was written");
    }
}
