//! The speed-against-error ladder end to end, on a few steps of the small scene: the
//! reference against itself has no error, the table and the figure are written, and the
//! rungs share the reference's packing unless each is asked to deposit its own.

use crate::common;

use common::small;
use intruder::output::run_folder::RecordedRun;
use intruder::studies::accuracy::{measure, AccuracyOptions, ReferenceRest};
use std::path::Path;

fn options(out: &Path, own_packings: bool) -> AccuracyOptions {
    AccuracyOptions {
        out: out.to_path_buf(),
        seeds: 2,
        steps: 3,
        full: false,
        verbose: false,
        only: vec!["sleept-0.02".into()],
        reference_rest: ReferenceRest::TIGHT,
        custom: vec![],
        own_packings,
        resume: false,
        force: false,
    }
}

/// State 0 (the packing) of rung `rung`, seed `seed`.
fn packing_of(out: &Path, rung: &str, seed: u64) -> Vec<[f32; 2]> {
    let run = RecordedRun::load(&out.join(rung).join(format!("seed-{seed}"))).unwrap();
    run.positions[0].clone()
}

#[test]
fn ladder_shares_the_reference_packing_unless_asked_not_to() {
    let scene = small();
    for own in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let report = measure(&scene, &options(dir.path(), own)).unwrap();
        assert_eq!(
            report
                .packings
                .starts_with("each setting deposited its own"),
            own,
            "{}",
            report.packings
        );
        let names: Vec<&str> = report.rungs.iter().map(|r| r.rung.name.as_str()).collect();
        assert_eq!(names, ["reference", "sleept-0.02"]);
        let reference = &report.rungs[0];
        assert_eq!(reference.unsettled_steps, 0);
        assert_eq!(reference.steps, 2 * 3);
        let e = &reference.errors;
        for (name, v) in [
            ("field", e.field),
            ("KS", e.ks),
            ("arch share", e.arch_share),
            ("arch KS", e.arch_ks),
        ] {
            assert_eq!(
                v, 0.0,
                "own packings {own}: reference against itself, {name}"
            );
        }
        assert!(dir.path().join("accuracy.csv").is_file());
        assert!(dir.path().join("speed_vs_error.png").is_file());
        let csv = std::fs::read_to_string(dir.path().join("accuracy.csv")).unwrap();
        assert!(csv.lines().next().unwrap().contains("arch_share_change"));
        for seed in [scene.seed, scene.seed + 1] {
            let same = packing_of(dir.path(), "reference", seed)
                == packing_of(dir.path(), "sleept-0.02", seed);
            // A sleep time of 0.02 s ends the deposit much sooner than the reference's 0.1 s.
            assert_eq!(same, !own, "own packings {own}, seed {seed}");
        }
    }
}

/// Total recorded wall time of each rung, by name: equal only where the runs were reused,
/// since the wall times are read back from the run folders.
fn wall_times(report: &intruder::studies::accuracy::AccuracyReport) -> Vec<(String, f64)> {
    report
        .rungs
        .iter()
        .map(|r| (r.rung.name.clone(), r.total_wall_time))
        .collect()
}

#[test]
fn a_second_round_reuses_finished_runs_and_never_overwrites_unasked() {
    let scene = small();
    let dir = tempfile::tempdir().unwrap();
    let first = measure(&scene, &options(dir.path(), false)).unwrap();
    let resume = |o: AccuracyOptions| measure(&scene, &AccuracyOptions { resume: true, ..o });

    // The same call again would overwrite the finished runs: refused, naming the way out.
    let e = measure(&scene, &options(dir.path(), false))
        .expect_err("a second run into a finished ladder must be refused")
        .to_string();
    assert!(
        e.contains("a finished run") && e.contains("--resume") && e.contains("--force"),
        "{e}"
    );

    // --resume reuses every run: the same recorded wall times, the same errors.
    let resumed = resume(options(dir.path(), false)).unwrap();
    assert_eq!(wall_times(&resumed), wall_times(&first));
    // (Compared as printed: an error that cannot be measured on 3 steps is NaN on both.)
    assert_eq!(
        format!("{:?}", resumed.rungs[1].errors),
        format!("{:?}", first.rungs[1].errors)
    );

    // A new rung runs, the finished ones are reused.
    let more = resume(AccuracyOptions {
        only: vec!["sleept-0.02".into(), "sleepv-1".into()],
        ..options(dir.path(), false)
    })
    .unwrap();
    let times = wall_times(&more);
    for (name, t) in wall_times(&first) {
        assert!(times.contains(&(name.clone(), t)), "{name} was not reused");
    }
    assert!(
        times.iter().any(|(name, _)| name == "sleepv-1"),
        "{times:?}"
    );

    // Own packings are not the shared ones: refused rather than mixed.
    let e = resume(options(dir.path(), true))
        .expect_err("resuming shared-packing runs with own packings must be refused")
        .to_string();
    assert!(e.contains("shared packings"), "{e}");
    // The same for a folder from before the ladder recorded how its packings were made.
    std::fs::remove_file(dir.path().join("packings")).unwrap();
    let e = resume(options(dir.path(), true))
        .expect_err("resuming a folder of shared-packing runs with own packings")
        .to_string();
    assert!(e.contains("shared packings"), "{e}");

    // Another reference deposits other packings: nothing that stood on the old ones is kept.
    let other = resume(AccuracyOptions {
        reference_rest: ReferenceRest {
            velocity: 0.2,
            time: 0.1,
        },
        ..options(dir.path(), false)
    })
    .unwrap();
    for ((name, t), (_, t0)) in wall_times(&other).iter().zip(wall_times(&first)) {
        assert_ne!(*t, t0, "{name} was reused on another reference's packing");
    }
}

/// `compare` judges ensembles as ensembles: the reference against itself has no error and
/// is within its floor; one of its seeds alone is an ensemble that differs; every quantity
/// has a cell per ensemble; the files are written; a folder without runs is refused by name.
#[test]
fn compare_judges_ensembles_against_a_reference() {
    use intruder::studies::accuracy::{compare, quantity_rows};
    let seeds = common::small_seeds();
    let reference = seeds.root.path().to_path_buf();
    let out = tempfile::tempdir().unwrap();
    let c = compare(
        &reference,
        &[reference.clone(), seeds.runs[0].clone()],
        out.path(),
    )
    .unwrap();
    assert_eq!(c.ensembles.len(), 3);
    let itself = &c.report.rungs[1];
    let e = &itself.errors;
    assert!(
        (e.field, e.ks, e.gamma_0, e.arch_share) == (0.0, 0.0, 0.0, 0.0)
            && itself.within(&c.report.noise_floor),
        "{e:?}"
    );
    let one_seed = &c.report.rungs[2];
    assert!(one_seed.errors.field > 0.0 && one_seed.errors.ks > 0.0);
    assert_eq!(c.ensembles[2].results.runs, 1);
    assert_eq!(
        c.report
            .packings
            .matches("the reference's packings, seed by seed")
            .count(),
        2,
        "both candidates start from the reference's state 0: {}",
        c.report.packings
    );
    for (name, cells) in quantity_rows(&c) {
        assert_eq!(cells.len(), 3, "{name}");
    }
    for f in ["compare.csv", "quantities.csv", "speed_vs_error.png"] {
        assert!(out.path().join(f).is_file(), "{f}");
    }
    let empty = tempfile::tempdir().unwrap();
    let (ok, _, err) = common::intruder_said(&[
        "compare",
        "--reference",
        reference.to_str().unwrap(),
        empty.path().to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains(&empty.path().display().to_string()) && err.contains("no finished run"),
        "{err}"
    );
}
