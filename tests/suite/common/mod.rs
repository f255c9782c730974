//! What the integration tests share: the small scene, runs of it made once per test binary,
//! and the `intruder` binary. A test file takes them with `mod common;`; each file uses only
//! some of them.
#![allow(dead_code)]

pub mod python;

use intruder::analysis::ensemble::AnalysisOptions;
use intruder::figures::{figures, FiguresError, FiguresReport};
use intruder::input::scene::Scene;
use intruder::output::run_folder::{files, RecordedRun};
use intruder::plot::map::MapScale;
use intruder::sim::contacts::Boundaries;
use intruder::sim::run_state::RunOptions;
use intruder::sim::withdrawal::run;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The crate's folder (where Cargo.toml, `scenes/` and `tests/` are).
pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// `scenes/small.ron`: 500 discs, D = 5, 48 steps of d_g/16, seed 1.
pub fn small() -> Scene {
    Scene::load(&Path::new(ROOT).join("scenes/small.ron")).unwrap()
}

/// Runs `scene` in-process into the new run folder `dir`, with the default options.
pub fn run_scene(scene: &Scene, dir: &Path) {
    run(scene, &RunOptions::new(dir)).unwrap();
}

/// One run of the small scene, read back.
pub struct SmallRun {
    /// The temporary folder that holds the run folder (and what tests write beside it).
    pub dir: tempfile::TempDir,
    /// The run folder.
    pub run_dir: PathBuf,
    /// What it recorded.
    pub run: RecordedRun,
}

/// One run of the small scene, made once per test binary by the first test that asks.
pub fn small_run() -> &'static SmallRun {
    static RUN: OnceLock<SmallRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let run_dir = dir.path().join("run");
        run_scene(&small(), &run_dir);
        let run = RecordedRun::load(&run_dir).unwrap();
        SmallRun { dir, run_dir, run }
    })
}

/// Runs of the small scene with seeds 1 and 2, as an ensemble lays them out.
pub struct SmallSeeds {
    /// The folder of the ensemble: `small/seed-1` and `small/seed-2` below it.
    pub root: tempfile::TempDir,
    /// The run folders, seed 1 first.
    pub runs: Vec<PathBuf>,
}

/// Runs of the small scene with seeds 1 and 2, made in-process once per test binary.
pub fn small_seeds() -> &'static SmallSeeds {
    static RUNS: OnceLock<SmallSeeds> = OnceLock::new();
    RUNS.get_or_init(|| {
        let root = tempfile::tempdir().unwrap();
        let runs = [1, 2]
            .into_iter()
            .map(|seed| {
                let d = root.path().join("small").join(format!("seed-{seed}"));
                run_scene(&Scene { seed, ..small() }, &d);
                d
            })
            .collect();
        SmallSeeds { root, runs }
    })
}

/// The bytes of the positions file of the run folder `dir`.
pub fn positions(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join(files::POSITIONS)).unwrap()
}

/// A copy of the run folder `from` in `to` whose positions file keeps only `keep(length)`
/// of its bytes: a damaged run.
pub fn damaged_copy(from: &Path, to: &Path, keep: impl FnOnce(usize) -> usize) {
    std::fs::create_dir_all(to).unwrap();
    for f in files::ALL {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
    let pos = to.join(files::POSITIONS);
    let bytes = std::fs::read(&pos).unwrap();
    std::fs::write(&pos, &bytes[..keep(bytes.len())]).unwrap();
}

/// The analysis options of the figure tests: the defaults with fewer bootstrap samples.
pub fn analysis_options() -> AnalysisOptions {
    AnalysisOptions {
        bootstrap: 50,
        ..AnalysisOptions::default()
    }
}

/// `figures` over the runs below `roots` into `out`, at the default map scale, without a
/// progress bar.
pub fn figures_of(
    roots: &[PathBuf],
    out: &Path,
    options: AnalysisOptions,
) -> Result<FiguresReport, FiguresError> {
    figures(roots, out, options, MapScale::default(), false)
}

/// The `intruder` binary, to be run in the crate's folder.
pub fn intruder() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_intruder"));
    c.current_dir(ROOT);
    c
}

/// Runs `intruder ARGS` in the crate's folder to the end.
pub fn intruder_output(args: &[&str]) -> Output {
    intruder().args(args).output().expect("the binary runs")
}

/// Runs `intruder ARGS` in the crate's folder: whether it succeeded, its stdout, its stderr.
pub fn intruder_said(args: &[&str]) -> (bool, String, String) {
    let out = intruder_output(args);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// No NaN, no disc pressed more than `tolerance` (`d_g`) into or through a wall, the floor,
/// the intruder or a lid, and none above the lids: every disc of a rest state inside the cell.
pub fn assert_inside(
    positions: &[[f32; 2]],
    radii: &[f32],
    bounds: &Boundaries,
    tolerance: f32,
    label: &str,
) {
    let lid_top = bounds
        .lids
        .iter()
        .map(|b| b[2])
        .fold(f32::NEG_INFINITY, f32::max);
    for (i, (p, &r)) in positions.iter().zip(radii).enumerate() {
        assert!(
            p[0].is_finite() && p[1].is_finite(),
            "{label}: disc {i} at {p:?}"
        );
        let o = bounds.overlap(*p, r);
        assert!(
            o < tolerance,
            "{label}: disc {i} at {p:?} (r {r}) is {o} d_g into a boundary (half-width {}, \
             floor {}, tip at {})",
            bounds.half_width,
            bounds.floor_y,
            bounds.tip_y
        );
        if lid_top.is_finite() {
            assert!(
                p[1] + r <= lid_top + tolerance,
                "{label}: disc {i} at {p:?} (r {r}) lies above the lids' bottom {lid_top}"
            );
        }
    }
}
