//! The simulation core on the small scene: reproducible packings, physical invariants of every
//! rest state, the bookkeeping of the run folder, and exact determinism.

use crate::common;

use common::{damaged_copy, intruder, intruder_said, run_scene, small, small_run};
use intruder::analysis::avalanches::sizes::avalanche_sizes;
use intruder::output::run_folder::{files, RecordedRun};
use intruder::sim::packing;

/// Largest overlap allowed at rest, `d_g`. The stiff contacts of the default solver give a
/// mean overlap of a few thousandths of a grain and a largest of about 0.01 on this scene;
/// 0.03 (3% of a grain) leaves room for the odd jammed contact while catching any soft
/// or tunnelling setting, which overlaps by tenths.
const MAX_OVERLAP: f32 = 0.03;
/// Mean overlap allowed at rest, `d_g`.
const MAX_MEAN_OVERLAP: f32 = 0.005;

#[test]
fn packing_is_reproducible_from_its_seed_and_differs_between_seeds() {
    let mut scene = small();
    scene.solver.packing_max_substeps = 200; // the deposit's first moments are enough here
    let a = packing::build(&scene, |_, _| {}).world.disc_positions();
    let b = packing::build(&scene, |_, _| {}).world.disc_positions();
    assert_eq!(a, b);
    scene.seed += 1;
    let c = packing::build(&scene, |_, _| {}).world.disc_positions();
    assert_ne!(a, c);
}

#[test]
fn every_state_is_a_packing_at_rest_inside_the_cell() {
    let s = small_run();
    let scene = &s.run.info.scene;
    let hw = (scene.cell.width / 2.0) as f32;
    let floor = -scene.intruder.tip_height as f32;
    let top = (scene.cell.height - scene.intruder.tip_height) as f32;
    let tol = 0.02f32;
    for (k, state) in s.run.positions.iter().enumerate() {
        for (p, &r) in state.iter().zip(&s.run.radii) {
            assert!(p[0].is_finite() && p[1].is_finite(), "state {k}: NaN");
            assert!(
                p[0].abs() <= hw - r + tol,
                "state {k}: disc out at x = {}",
                p[0]
            );
            assert!(
                p[1] >= floor + r - tol,
                "state {k}: disc below the floor: {p:?}"
            );
            assert!(p[1] <= top - r, "state {k}: disc above the cell: {p:?}");
        }
    }
    for row in &s.run.steps {
        assert!(row.settled, "step {} did not come to rest", row.step);
        assert!(
            row.max_overlap < MAX_OVERLAP,
            "step {}: {}",
            row.step,
            row.max_overlap
        );
        assert!(
            row.mean_overlap < MAX_MEAN_OVERLAP,
            "step {}: {}",
            row.step,
            row.mean_overlap
        );
    }
    assert_eq!(s.run.info.totals.unsettled_steps, 0);
    // The pile is as tall as the disc area says: within 10% of the prediction.
    let expected = scene.resolve().expected_pile_height as f32;
    let state0 = &s.run.positions[0];
    let highest = state0
        .iter()
        .zip(&s.run.radii)
        .map(|(p, r)| p[1] + r)
        .fold(f32::MIN, f32::max);
    let height = highest - floor;
    assert!(
        (height - expected).abs() < 0.1 * expected,
        "pile {height} d_g high, expected about {expected}"
    );
}

#[test]
fn intruder_ends_steps_times_step_below_its_start() {
    let s = small_run();
    let scene = &s.run.info.scene;
    let last = s.run.steps.last().unwrap();
    let expected = -(scene.intruder.steps as f64) * scene.intruder.step;
    assert_eq!(s.run.steps.len(), scene.intruder.steps + 1);
    assert!(
        (last.tip_y - expected).abs() < 1e-9,
        "{} vs {expected}",
        last.tip_y
    );
    for (k, row) in s.run.steps.iter().enumerate() {
        assert_eq!(row.step, k);
        assert!((row.tip_y + k as f64 * scene.intruder.step).abs() < 1e-9);
    }
}

#[test]
fn avalanche_sizes_match_a_recount_from_the_recorded_positions() {
    let s = small_run();
    let recount = avalanche_sizes(&s.run.positions, s.run.info.scene.intruder.step);
    let recorded: Vec<u32> = s.run.steps[1..].iter().map(|r| r.avalanche_size).collect();
    assert_eq!(recount, recorded);
    // Withdrawing the intruder must move something.
    assert!(recorded.iter().sum::<u32>() > 0);
}

#[test]
fn a_run_is_bit_for_bit_reproducible() {
    let s = small_run();
    let dir = tempfile::tempdir().unwrap();
    let again = dir.path().join("again");
    run_scene(&small(), &again);
    for f in [files::POSITIONS, files::RADII, files::LIDS] {
        let a = std::fs::read(s.run_dir.join(f)).unwrap();
        let b = std::fs::read(again.join(f)).unwrap();
        assert!(a == b, "{f} differs between two runs of one scene and seed");
    }
}

#[test]
fn a_finished_run_is_not_overwritten_without_force() {
    let s = small_run();
    let before = std::fs::read(s.run_dir.join(files::POSITIONS)).unwrap();
    let out = intruder()
        .args(["run", "scenes/small.ron", "--quiet", "--out"])
        .arg(&s.run_dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--force"), "{stderr}");
    assert_eq!(
        before,
        std::fs::read(s.run_dir.join(files::POSITIONS)).unwrap()
    );
}

#[test]
fn a_damaged_run_folder_is_refused_naming_the_file() {
    let s = small_run();
    let dir = tempfile::tempdir().unwrap();
    damaged_copy(&s.run_dir, dir.path(), |len| len - 100);
    let err = RecordedRun::load(dir.path()).unwrap_err().to_string();
    assert!(err.contains("positions.npy"), "{err}");
}

/// `run.json` is `run.ron`'s record as JSON: the same struct, field for field, for readers
/// outside Rust.
#[test]
fn run_json_holds_the_record_of_run_ron() {
    let small = small_run();
    let text = std::fs::read_to_string(small.run_dir.join(files::RUN_JSON)).unwrap();
    let json: intruder::output::run_record::RunInfo = serde_json::from_str(&text).unwrap();
    assert_eq!(json, small.run.info);
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["scene"]["intruder"]["width"], 5.0);
    assert_eq!(value["states"], small.run.positions.len());
}

/// `intruder run` says what state 0 is: the bulk's packing fraction, coordination,
/// rattlers and fabric, as `figures` measures them, within the bounds of a frictional
/// bidisperse disc packing (between random loose and random close, `Z` between the
/// isostatic 3 of frictional discs and the 4 of frictionless ones).
#[test]
fn run_reports_the_packing_of_state_0() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("run");
    let (ok, stdout, err) = intruder_said(&[
        "run",
        "scenes/small.ron",
        "--quiet",
        "--no-figures",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("state 0:"))
        .unwrap_or_else(|| panic!("no state 0 line in {stdout}"));
    let run = RecordedRun::load(&out_dir).unwrap();
    let s = intruder::analysis::packing::structure::run_structure(&run).unwrap();
    let first = &s.states[0];
    assert!(s.from_forces, "the recorded network gives the contacts");
    assert!(
        line.contains(&format!(
            "phi {:.4}, Z {:.3}",
            first.packing_fraction, first.coordination
        )),
        "{line}"
    );
    assert!(
        (0.78..0.86).contains(&first.packing_fraction),
        "phi {}",
        first.packing_fraction
    );
    assert!(
        (3.0..4.0).contains(&first.coordination),
        "Z {}",
        first.coordination
    );
    assert!(
        stdout.contains("in the bulk (5 d_g clear of the walls, floor, lids and intruder)"),
        "{stdout}"
    );
    // `check --packing` builds the same packing and says the same of it.
    let (ok, checked, err) = intruder_said(&[
        "check",
        "scenes/small.ron",
        "--packing",
        "--no-packing-cache",
    ]);
    assert!(ok, "{err}");
    let line = checked
        .lines()
        .find(|l| l.trim_start().starts_with("state 0"))
        .unwrap_or_else(|| panic!("no state 0 line in {checked}"));
    assert!(
        line.contains(&format!(
            "phi {:.4}, Z {:.3} ({:.3} without rattlers)",
            first.packing_fraction, first.coordination, first.coordination_without_rattlers
        )),
        "{line}"
    );
}
