//! `intruder sweep` on the small scene: two values of a field make two derived scenes that
//! differ in that field only, both ensembles run, and the summary against the value is
//! drawn. (Bad paths and values are refused in `refusals.rs`.)

use crate::common;

use intruder::input::scene::Scene;

#[test]
fn a_sweep_over_two_values_runs_both_and_draws_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let o = common::intruder()
        .args([
            "sweep",
            "scenes/small.ron",
            "--set",
            "material.friction=0.1,0.2",
        ])
        .args(["--seeds", "1..1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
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
