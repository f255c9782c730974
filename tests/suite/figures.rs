//! `figures` over real runs of the small scene: every figure and table is written, the
//! results parse, and bad runs are reported by file while the others are analysed. (A
//! folder without runs is refused in `refusals.rs`.)

use crate::common;

use common::{
    analysis_options as options, damaged_copy, figures_of, run_scene, small, small_seeds,
};
use intruder::analysis::ensemble::AnalysisOptions;
use intruder::analysis::results::Results;

#[test]
fn figures_over_two_runs_write_every_figure_and_results_that_parse() {
    let root = &small_seeds().root;
    let out = tempfile::tempdir().unwrap();
    let report = figures_of(&[root.path().to_owned()], out.path(), options()).unwrap();
    assert!(report.skipped.is_empty(), "{:?}", report.skipped);
    for f in [
        "displacement_map_D5.png",
        "displacement_map_D5.csv",
        "profile_y3.png",
        "profile_y3.csv",
        "profile_x0.png",
        "profile_x0.csv",
        "avalanche_series.png",
        "avalanche_pdf.png",
        "avalanche_pdf.csv",
        "waiting_above_mean.png",
        "waiting_above_mean_pdf.csv",
        "waiting_above_mean_survival.csv",
        "fit_residual_map_D5.png",
        "series.csv",
        "results.ron",
        "results.json",
    ] {
        let p = out.path().join(f);
        assert!(p.is_file(), "{f} missing");
        if f.ends_with(".png") {
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f} is not a PNG");
        }
    }
    let text = std::fs::read_to_string(out.path().join("results.ron")).unwrap();
    assert!(text.starts_with("Results("), "{text}");
    assert!(text.contains("gamma_0: Measured("), "{text}");
    let results: Results = ron::from_str(&text).unwrap();
    // (NaN marks values that cannot be computed, e.g. too few large avalanches: compare
    // through their printed form, since NaN != NaN.)
    assert_eq!(format!("{results:?}"), format!("{:?}", report.results));
    assert_eq!(results.widths.len(), 1);
    let w = &results.widths[0];
    assert_eq!(w.width, 5.0);
    assert_eq!(w.runs, 2);
    // Withdrawing the intruder by 3 d_g lowers the grains above it: the fitted amplitude is
    // positive and of the order of the withdrawal (the model conserves the displaced area
    // gamma_0 * D at every height), the diffusion length positive.
    assert!(w.gamma_0.value > 1.5 && w.gamma_0.value < 6.0, "{w:?}");
    assert!(w.d_p.value > 0.0 && w.d_p.error.is_finite(), "{w:?}");
    // Every region is fitted, the headline one is the default's.
    assert_eq!(w.fits.len(), 3);
    assert_eq!(w.fit_region, intruder::analysis::results::FitRegion::Whole);
    assert_eq!(w.fits[0].gamma_0, w.gamma_0);
    // results.json holds the same structs under the same field names.
    let json = std::fs::read_to_string(out.path().join("results.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(json, serde_json::to_value(&report.results).unwrap());
    let jw = &json["widths"][0];
    assert_eq!(jw["D"], 5.0);
    assert_eq!(jw["runs"], 2);
    assert_eq!(jw["gamma_0"]["value"], w.gamma_0.value);
    assert_eq!(jw["D_p"]["error"], w.d_p.error);
    assert_eq!(jw["fit_region"], "whole");
    // index.html: self-contained, every figure embedded with its caption, the provenance.
    let html = std::fs::read_to_string(out.path().join("index.html")).unwrap();
    assert!(!html.contains("(no caption)"), "a file without a caption");
    assert!(
        !html.contains("http") && !html.contains("<script"),
        "not self-contained"
    );
    let pngs = report
        .written
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"));
    for png in pngs {
        let name = png.file_name().unwrap().to_str().unwrap();
        assert!(
            html.contains(&format!(
                "<figure id=\"{name}\"><img src=\"data:image/png;base64,"
            )),
            "{name}"
        );
    }
    assert!(html.contains(&format!("{:.3} ± {:.3}", w.gamma_0.value, w.gamma_0.error)));
    assert!(
        html.contains("simulation (rapier2d)") && html.contains("<td>1..2</td>"),
        "provenance"
    );
    // series.csv holds every state of both runs, with the recorded N_A.
    let series = std::fs::read_to_string(out.path().join("series.csv")).unwrap();
    assert_eq!(series.lines().count(), 1 + 2 * 49);
}

#[test]
fn bad_runs_are_reported_by_file_and_the_others_analysed() {
    let dirs = &small_seeds().runs;
    let root = tempfile::tempdir().unwrap();
    // A copy of run 1 with a truncated positions file.
    let broken = root.path().join("broken");
    damaged_copy(&dirs[0], &broken, |len| len / 2);
    // A copy of run 1 whose contact forces are cut short.
    let cut_forces = root.path().join("cut-forces");
    damaged_copy(&dirs[0], &cut_forces, |len| len);
    for f in intruder::output::contacts::files::ALL {
        std::fs::copy(dirs[0].join(f), cut_forces.join(f)).unwrap();
    }
    let forces = cut_forces.join(intruder::output::contacts::files::FORCES);
    let bytes = std::fs::read(&forces).unwrap();
    std::fs::write(&forces, &bytes[..bytes.len() / 2]).unwrap();
    // A run of the same width with fewer discs.
    let fewer = root.path().join("fewer");
    let mut scene = small();
    scene.discs.count = 450;
    scene.intruder.steps = 4;
    run_scene(&scene, &fewer);
    let out = tempfile::tempdir().unwrap();
    let report = figures_of(
        &[
            dirs[1].clone(),
            broken.clone(),
            cut_forces.clone(),
            fewer.clone(),
        ],
        out.path(),
        options(),
    )
    .unwrap();
    assert_eq!(report.skipped.len(), 3, "{:?}", report.skipped);
    assert!(report
        .skipped
        .iter()
        .any(|s| s.contains("broken") && s.contains("positions.npy")));
    assert!(
        report.skipped.iter().any(|s| s.contains("cut-forces")
            && s.contains("contact_forces.npy")
            && s.contains("truncated")
            && s.contains("state ")),
        "{:?}",
        report.skipped
    );
    // Whichever of the two complete runs is read first sets the group's disc count; the
    // other is refused, naming its file and both counts.
    assert!(
        report.skipped.iter().any(|s| s.contains("positions.npy")
            && s.contains("discs, but the other runs of D = 5 have")
            && s.contains("450")
            && s.contains("500")),
        "{:?}",
        report.skipped
    );
    assert_eq!(report.results.widths[0].runs, 1);
}

#[test]
fn a_fixed_tail_cut_off_is_used_for_the_exponent() {
    let root = &small_seeds().root;
    let out = tempfile::tempdir().unwrap();
    let report = figures_of(
        &[root.path().to_owned()],
        out.path(),
        AnalysisOptions {
            tail_x_min: Some(2),
            ..options()
        },
    )
    .unwrap();
    let tail = &report.results.widths[0].avalanche_tail;
    assert_eq!(tail.x_min, 2.0, "{tail:?}");
    // `--tail-from 0` is refused by the command, naming the option.
    let o = common::intruder()
        .args(["figures", "--tail-from", "0", "--out"])
        .arg(out.path())
        .arg(root.path())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--tail-from 0"));
}

/// Values no run can have are refused by every reader, naming the file, the state and the
/// disc: an infinite position, a negative radius; a `run.json` that is missing, cut short
/// or of another run beside a good `run.ron`.
#[test]
fn values_no_run_can_have_are_refused_naming_the_file_state_and_disc() {
    use intruder::output::run_folder::{files, RecordedRun, RunFolder};
    let good = &small_seeds().runs[0];
    let tmp = tempfile::tempdir().unwrap();
    let copy = |name: &str| {
        let dir = tmp.path().join(name);
        whole_copy(good, &dir);
        dir
    };
    let refusal = |dir: &std::path::Path| RecordedRun::load(dir).unwrap_err().to_string();
    let inf = copy("inf");
    let folder = RunFolder::new(&inf);
    let mut positions = folder.read_positions().unwrap();
    positions[3][7][0] = f32::INFINITY;
    folder.write_positions(&positions).unwrap();
    let e = refusal(&inf);
    assert!(
        e.contains("positions.npy") && e.contains("state 3, disc 7: (inf,") && e.contains("finite"),
        "{e}"
    );
    let negative = copy("negative");
    let folder = RunFolder::new(&negative);
    let mut radii = folder.read_radii().unwrap();
    radii[2] = -0.5;
    folder.write_radii(&radii).unwrap();
    let e = refusal(&negative);
    assert!(
        e.contains("radii.npy") && e.contains("disc 2: radius -0.5"),
        "{e}"
    );
    let no_json = copy("no-json");
    std::fs::remove_file(no_json.join(files::RUN_JSON)).unwrap();
    assert!(refusal(&no_json).contains("run.json"));
    let cut_json = copy("cut-json");
    let json = std::fs::read(cut_json.join(files::RUN_JSON)).unwrap();
    std::fs::write(cut_json.join(files::RUN_JSON), &json[..json.len() / 2]).unwrap();
    let e = refusal(&cut_json);
    assert!(
        e.contains("run.json") && e.contains("not the run's record"),
        "{e}"
    );
    let other_json = copy("other-json");
    std::fs::copy(
        small_seeds().runs[1].join(files::RUN_JSON),
        other_json.join(files::RUN_JSON),
    )
    .unwrap();
    let e = refusal(&other_json);
    assert!(e.contains("run.json") && e.contains("seed 2"), "{e}");
    // `figures` over the infinite one alone gives the cause, not just that it failed.
    let out = tempfile::tempdir().unwrap();
    let e = figures_of(std::slice::from_ref(&inf), out.path(), options())
        .unwrap_err()
        .to_string();
    assert!(e.contains("state 3, disc 7"), "{e}");
}

/// An ensemble's folder holding a run that was begun and not finished: `figures` says it
/// skipped it, and analyses the rest.
#[test]
fn an_unfinished_run_in_an_ensemble_is_said_to_be_skipped() {
    let root = tempfile::tempdir().unwrap();
    let done = root.path().join("small/seed-1");
    whole_copy(&small_seeds().runs[0], &done);
    let begun = root.path().join("small/seed-2");
    std::fs::create_dir_all(&begun).unwrap();
    std::fs::write(begun.join("checkpoint.bin"), b"a run in progress").unwrap();
    let out = tempfile::tempdir().unwrap();
    let report = figures_of(&[root.path().to_owned()], out.path(), options()).unwrap();
    assert_eq!(report.unfinished, vec![begun.clone()]);
    assert_eq!(report.results.widths[0].runs, 1);
    let o = common::intruder()
        .args(["figures", "--quiet", "--bootstrap", "20", "--out"])
        .arg(out.path())
        .arg(root.path())
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains(&format!("skipped: {}: not finished", begun.display())),
        "{said}"
    );
}

/// A copy of the run folder `from` in `to`: its files and its force files.
fn whole_copy(from: &std::path::Path, to: &std::path::Path) {
    damaged_copy(from, to, |len| len);
    for f in intruder::output::contacts::files::ALL {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
}
