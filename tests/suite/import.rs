//! `intruder import` on a synthetic experiment: the real trajectories of
//! `tests/fixtures/arch-d2.5-seed3` (102 discs near the column of a D = 2.5 run, rest states
//! 66 to 123) turned into trackpy's linked table with a known calibration (25 px per d_g,
//! image y downward, a camera turned by 1.5 degrees), Gaussian noise of 0.05 d_g on every
//! coordinate, 2% of the detections dropped, a few tracks broken and relabelled, frames
//! between the rest frames, the columns in trackpy's order with pandas' index column.
//! Nothing here simulates.

use intruder::analysis::avalanches::sizes::avalanche_size;
use intruder::import::{import, Calibration, ImportError, ImportOptions};
use intruder::input::scene::Scene;
use intruder::output::run_folder::{RecordedRun, RunFolder};
use intruder::output::run_record::{RunInfo, Source, Totals};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use sha2::Digest;
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// Pixels per d_g of the synthetic camera.
const PX_PER_DG: f64 = 25.0;
const AXIS_X_PX: f64 = 640.5;
const TIP_Y_PX: f64 = 700.25;
const ROTATION_DEG: f64 = 1.5;
/// Rest state k is frame FIRST + EVERY k; the frames between are the moving packing.
const FIRST: u64 = 5;
const EVERY: u64 = 3;
/// trackpy's `size` of a uniform disc of radius R px: R / sqrt(2). Between the small
/// (8.8 px) and the large (11.0 px) discs.
const SIZE_THRESHOLD_PX: f64 = 9.9;
/// Track id of disc i (not its index: ids need not be consecutive).
fn track_id(i: usize) -> i64 {
    100 + 3 * i as i64
}
/// Track id of the second piece of broken disc i.
fn new_id(i: usize) -> i64 {
    10_000 + i as i64
}

fn d25() -> Scene {
    Scene::load(&Path::new(ROOT).join("scenes/d2.5.ron")).unwrap()
}

/// The fixture's trajectories and tip heights.
struct Truth {
    positions: Vec<Vec<[f32; 2]>>,
    radii: Vec<f32>,
    tips: Vec<f64>,
}

fn truth() -> Truth {
    let folder = RunFolder::new(Path::new(ROOT).join("tests/fixtures/arch-d2.5-seed3"));
    let text = std::fs::read_to_string(folder.file("states.csv")).unwrap();
    let tips = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    Truth {
        positions: folder.read_positions().unwrap(),
        radii: folder.read_radii().unwrap(),
        tips,
    }
}

/// The camera: a cell position (d_g, frame of SPEC.md) as image pixels, written out here
/// independently of the importer's own conversion.
fn to_pixels(p: [f32; 2], tip0: f64) -> [f64; 2] {
    let (x, y) = (f64::from(p[0]), f64::from(p[1]) - tip0);
    let (s, c) = ROTATION_DEG.to_radians().sin_cos();
    // The cell's axes appear turned counterclockwise by the angle (y up), then y flips.
    let (u, v) = (c * x - s * y, s * x + c * y);
    [AXIS_X_PX + u * PX_PER_DG, TIP_Y_PX - v * PX_PER_DG]
}

fn gaussian(rng: &mut StdRng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A synthetic experiment and what the import must find in it.
struct Synthetic {
    truth: Truth,
    /// (state, disc) detections left out.
    dropped: HashSet<(usize, usize)>,
    /// Broken discs and the first state of their second track.
    breaks: Vec<(usize, usize)>,
    /// Rows of the table (detections).
    rows: usize,
    csv: String,
}

impl Synthetic {
    /// The track id of disc i in state k.
    fn id(&self, i: usize, k: usize) -> i64 {
        match self.breaks.iter().find(|b| b.0 == i) {
            Some(&(_, from)) if k >= from => new_id(i),
            _ => track_id(i),
        }
    }

    /// The imported disc (index in radii.npy) of disc i's piece holding state k: the ids
    /// increase, so the first pieces keep their order and the second pieces follow.
    fn imported_index(&self, i: usize, k: usize) -> usize {
        let n = self.truth.radii.len();
        match self.breaks.iter().position(|b| b.0 == i) {
            Some(j) if k >= self.breaks[j].1 => n + j,
            _ => i,
        }
    }
}

/// The table of the fixture with `noise` d_g on every coordinate and `drop` of the
/// detections left out.
fn synthetic(noise: f64, drop: f64, seed: u64) -> Synthetic {
    let truth = truth();
    let mut rng = StdRng::seed_from_u64(seed);
    let states = truth.positions.len();
    let discs = truth.radii.len();
    let breaks = vec![(7, 20), (40, 31), (77, 50)];
    let mut dropped = HashSet::new();
    let mut csv = String::from(",y,x,mass,size,ecc,signal,raw_mass,ep,frame,particle\n");
    let mut index = 0usize;
    let mut s = Synthetic {
        truth,
        dropped: HashSet::new(),
        breaks,
        rows: 0,
        csv: String::new(),
    };
    let tip0 = s.truth.tips[0];
    let mut row = |rng: &mut StdRng, csv: &mut String, p: [f32; 2], r: f32, frame: u64, id: i64| {
        let n = [gaussian(rng) * noise, gaussian(rng) * noise];
        let q = to_pixels([p[0] + n[0] as f32, p[1] + n[1] as f32], tip0);
        let size = f64::from(r) * PX_PER_DG / 2f64.sqrt() + 0.2 * gaussian(rng);
        let mass = 1800.0 + 50.0 * gaussian(rng);
        writeln!(
            csv,
            "{index},{:.4},{:.4},{mass:.3},{size:.4},{:.4},{:.3},{:.1},{:.5},{frame},{id}",
            q[1],
            q[0],
            0.02 + 0.01 * rng.random::<f64>(),
            40.0 + rng.random::<f64>(),
            mass * 1.7,
            0.01 * rng.random::<f64>(),
        )
        .unwrap();
        index += 1;
    };
    for k in 0..states {
        // The rest frame, in trackpy's order within a frame (none in particular).
        let mut order: Vec<usize> = (0..discs).collect();
        order.shuffle(&mut rng);
        for &i in &order {
            if rng.random::<f64>() < drop {
                dropped.insert((k, i));
                continue;
            }
            row(
                &mut rng,
                &mut csv,
                s.truth.positions[k][i],
                s.truth.radii[i],
                FIRST + EVERY * k as u64,
                s.id(i, k),
            );
        }
        // Two frames of the moving packing before the next rest frame: some discs,
        // half-way.
        if k + 1 < states {
            for f in 1..EVERY {
                for i in (0..discs).step_by(5) {
                    let (a, b) = (s.truth.positions[k][i], s.truth.positions[k + 1][i]);
                    let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0 - 0.3];
                    let id = s.id(i, k);
                    row(
                        &mut rng,
                        &mut csv,
                        m,
                        s.truth.radii[i],
                        FIRST + EVERY * k as u64 + f,
                        id,
                    );
                }
            }
        }
    }
    s.rows = index;
    s.dropped = dropped;
    s.csv = csv;
    s
}

/// The calibration of the synthetic camera.
fn calibration_text(s: &Synthetic) -> String {
    let tips: Vec<String> = s.truth.tips.iter().map(|t| format!("{t}")).collect();
    format!(
        "// The synthetic camera of tests/suite/import.rs.\n\
         Calibration(\n    d_g_per_pixel: {},\n    axis_x_px: {AXIS_X_PX},\n    \
         tip_y_px: {TIP_Y_PX},\n    rotation_deg: {ROTATION_DEG},\n    \
         rest_frames: Every(every: {EVERY}, first: {FIRST}),\n    \
         tip_heights: List([{}]),\n    sizes: Threshold({SIZE_THRESHOLD_PX}),\n)\n",
        1.0 / PX_PER_DG,
        tips.join(", ")
    )
}

/// A folder with `tracks.csv` and `cal.ron`.
struct Files {
    dir: tempfile::TempDir,
    tracks: PathBuf,
    cal: PathBuf,
}

impl Files {
    fn new(csv: &str, cal: &str) -> Files {
        let dir = tempfile::tempdir().unwrap();
        let tracks = dir.path().join("tracks.csv");
        let cal_path = dir.path().join("cal.ron");
        std::fs::write(&tracks, csv).unwrap();
        std::fs::write(&cal_path, cal).unwrap();
        Files {
            dir,
            tracks,
            cal: cal_path,
        }
    }

    fn out(&self) -> PathBuf {
        self.dir.path().join("run")
    }

    fn import(&self, options: &ImportOptions) -> Result<RecordedRun, ImportError> {
        import(&self.tracks, &self.cal, &d25(), &self.out(), options)?;
        Ok(RecordedRun::load(&self.out()).unwrap())
    }
}

#[test]
fn import_recovers_the_positions_within_the_noise_and_nan_where_unseen() {
    let noise = 0.05;
    let s = synthetic(noise, 0.02, 1);
    let f = Files::new(&s.csv, &calibration_text(&s));
    let run = f.import(&ImportOptions::default()).unwrap();
    let (states, discs) = (s.truth.positions.len(), s.truth.radii.len());
    // One disc per track id: every disc, and the second piece of each broken one.
    assert_eq!(run.info.discs, discs + s.breaks.len());
    assert_eq!(run.info.states, states);
    assert_eq!(run.info.scene.discs.count, run.info.discs);
    assert_eq!(run.info.scene.intruder.steps, states - 1);
    assert_eq!(run.info.scene.intruder.width, 2.5);
    // Every position is the truth within the noise, or NaN exactly where the disc was
    // not seen under that id.
    let mut expected_nan = vec![vec![true; run.info.discs]; states];
    let (mut sum2, mut n) = (0.0, 0usize);
    for (k, unseen) in expected_nan.iter_mut().enumerate() {
        for i in 0..discs {
            if s.dropped.contains(&(k, i)) {
                continue;
            }
            let j = s.imported_index(i, k);
            unseen[j] = false;
            let (p, t) = (run.positions[k][j], s.truth.positions[k][i]);
            for a in 0..2 {
                let e = f64::from(p[a]) - f64::from(t[a]);
                assert!(e.abs() < 6.0 * noise, "state {k} disc {i}: {p:?} vs {t:?}");
                sum2 += e * e;
                n += 1;
            }
        }
    }
    let rms = (sum2 / n as f64).sqrt();
    assert!((rms - noise).abs() < 0.1 * noise, "rms error {rms}");
    for (k, unseen) in expected_nan.iter().enumerate() {
        for (j, &nan) in unseen.iter().enumerate() {
            let p = run.positions[k][j];
            assert_eq!(p[0].is_nan(), nan, "state {k} disc {j}: {p:?}");
            assert_eq!(p[1].is_nan(), nan, "state {k} disc {j}: {p:?}");
        }
    }
    assert!(s.dropped.len() > 50, "{} dropped", s.dropped.len());
    // The broken pieces: the first piece is unseen after the break, the second before.
    for (b, &(i, from)) in s.breaks.iter().enumerate() {
        assert!(run.positions[from][i][0].is_nan());
        assert!(run.positions[from - 1][discs + b][0].is_nan());
        assert_eq!(run.radii[discs + b], s.truth.radii[i]);
    }
    // The sizes: the threshold splits the two populations without a mistake.
    assert_eq!(&run.radii[..discs], &s.truth.radii[..]);
    // Tip heights as given, no lids, the engine's columns empty.
    assert_eq!(run.tip_heights(), s.truth.tips);
    assert!(run.lids.iter().all(|l| l.is_empty()));
    assert!(run
        .steps
        .iter()
        .all(|r| r.settled && r.substeps == 0 && r.wall_time.is_nan()));
    // Where it came from.
    let Source::Experiment {
        tracks,
        tracks_sha256,
        calibration,
        frames,
        interpolated_gaps,
        detections,
        discs_seen_per_state,
        ..
    } = &run.info.source
    else {
        panic!("not an experiment: {:?}", run.info.source)
    };
    assert_eq!(tracks, "tracks.csv");
    let sha: String = sha2::Sha256::digest(s.csv.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(tracks_sha256, &sha);
    assert_eq!(calibration, &Calibration::load(&f.cal).unwrap());
    assert_eq!(frames[..3], [5, 8, 11]);
    assert_eq!(*interpolated_gaps, None);
    assert_eq!(*detections, s.rows);
    for (k, &seen) in discs_seen_per_state.iter().enumerate() {
        let dropped = (0..discs).filter(|&i| s.dropped.contains(&(k, i))).count();
        assert_eq!(seen, discs - dropped, "state {k}");
    }
    let text = std::fs::read_to_string(run.folder.file("run.ron")).unwrap();
    assert!(text.contains("source: Experiment("), "{text}");
}

/// The chance that a disc whose true displacement between two states is `d` appears to
/// move more than `t` when each position carries Gaussian noise `sigma` per coordinate
/// (Monte Carlo).
fn chance_counted(d: [f64; 2], t: f64, sigma: f64, rng: &mut StdRng) -> f64 {
    let draws = 4000;
    let s = sigma * 2f64.sqrt();
    let hits = (0..draws)
        .filter(|_| {
            let (x, y) = (d[0] + s * gaussian(rng), d[1] + s * gaussian(rng));
            x * x + y * y > t * t
        })
        .count();
    hits as f64 / draws as f64
}

/// N_A read from the imported folder against the truth: N_A counts the discs seen in both
/// states (an unseen disc never counts), and over those it is the true count as the noise
/// changes it (each disc counted with the chance that its noisy displacement exceeds the
/// step), within four standard deviations.
fn check_avalanches(noise: f64, seed: u64) -> (u64, u64, f64) {
    let s = synthetic(noise, 0.02, seed);
    let f = Files::new(&s.csv, &calibration_text(&s));
    let run = f.import(&ImportOptions::default()).unwrap();
    let step = run.info.scene.intruder.step;
    let mut rng = StdRng::seed_from_u64(99);
    let (mut imported_total, mut true_total, mut expected_total) = (0u64, 0u64, 0.0);
    for k in 1..run.steps.len() {
        let n_a = run.steps[k].avalanche_size;
        assert_eq!(
            n_a,
            avalanche_size(&run.positions[k - 1], &run.positions[k], step)
        );
        let (mut truth, mut mean, mut var) = (0u64, 0.0, 0.0);
        for i in 0..s.truth.radii.len() {
            let seen = |k: usize| !s.dropped.contains(&(k, i));
            if !(seen(k - 1) && seen(k)) || s.imported_index(i, k - 1) != s.imported_index(i, k) {
                continue;
            }
            let (a, b) = (s.truth.positions[k - 1][i], s.truth.positions[k][i]);
            let d = [f64::from(b[0] - a[0]), f64::from(b[1] - a[1])];
            truth += u64::from(d[0] * d[0] + d[1] * d[1] > step * step);
            let p = chance_counted(d, step, noise, &mut rng);
            mean += p;
            var += p * (1.0 - p);
        }
        assert!(
            (f64::from(n_a) - mean).abs() <= 4.0 * var.sqrt() + 1.0,
            "state {k}: N_A {n_a}, expected {mean:.1} +- {:.1} (true {truth})",
            var.sqrt()
        );
        imported_total += u64::from(n_a);
        true_total += truth;
        expected_total += mean;
    }
    (imported_total, true_total, expected_total)
}

#[test]
fn avalanche_sizes_match_the_truth_within_the_effect_of_the_noise() {
    // At 0.05 d_g of noise a disc at rest seems to move more than d_g/16 two times in
    // three: N_A is mostly noise (the noise; the check is the noise's own count).
    let (imported, truth, expected) = check_avalanches(0.05, 2);
    assert!(imported > 3 * truth, "{imported} vs {truth}");
    assert!((imported as f64 - expected).abs() < 0.05 * expected);
    // At 0.005 d_g the noise moves only the discs near the step: N_A is the truth.
    let (imported, truth, _) = check_avalanches(0.005, 3);
    let off = (imported as f64 - truth as f64).abs();
    assert!(off <= 0.02 * truth as f64 + 5.0, "{imported} vs {truth}");
}

#[test]
fn gaps_are_filled_only_when_asked_and_the_run_says_so() {
    let s = synthetic(0.0, 0.05, 4);
    let f = Files::new(&s.csv, &calibration_text(&s));
    let options = ImportOptions {
        interpolate_gaps: Some(1),
        ..ImportOptions::default()
    };
    let run = f.import(&options).unwrap();
    let Source::Experiment {
        interpolated_gaps,
        interpolated_positions,
        ..
    } = &run.info.source
    else {
        panic!()
    };
    assert_eq!(*interpolated_gaps, Some(1));
    let states = s.truth.positions.len();
    let mut filled = 0;
    for &(k, i) in &s.dropped {
        let j = s.imported_index(i, k);
        let isolated = k > 0
            && k + 1 < states
            && !s.dropped.contains(&(k - 1, i))
            && !s.dropped.contains(&(k + 1, i))
            && s.imported_index(i, k - 1) == j
            && s.imported_index(i, k + 1) == j;
        let p = run.positions[k][j];
        if isolated {
            // A gap of one state between two sightings of the same track: filled.
            let (a, b) = (run.positions[k - 1][j], run.positions[k + 1][j]);
            for c in 0..2 {
                assert!((p[c] - (a[c] + b[c]) / 2.0).abs() < 1e-4, "{p:?}");
            }
            filled += 1;
        } else {
            // A longer gap, an end of the run or of a broken track: left NaN.
            assert!(p[0].is_nan() && p[1].is_nan(), "state {k} disc {i}: {p:?}");
        }
    }
    assert!(filled > 0);
    assert_eq!(*interpolated_positions, filled);
}

#[test]
fn sizes_can_come_from_a_file() {
    let s = synthetic(0.0, 0.0, 5);
    let cal = calibration_text(&s).replace(
        &format!("Threshold({SIZE_THRESHOLD_PX})"),
        "File(\"sizes.csv\")",
    );
    let f = Files::new(&s.csv, &cal);
    let mut sizes = String::from("particle,diameter_dg\n");
    for (i, r) in s.truth.radii.iter().enumerate() {
        writeln!(sizes, "{},{}", track_id(i), 2.0 * r).unwrap();
    }
    for &(i, _) in &s.breaks {
        writeln!(sizes, "{},{}", new_id(i), 2.0 * s.truth.radii[i]).unwrap();
    }
    std::fs::write(f.dir.path().join("sizes.csv"), &sizes).unwrap();
    let run = f.import(&ImportOptions::default()).unwrap();
    assert_eq!(&run.radii[..s.truth.radii.len()], &s.truth.radii[..]);
    // A track without a diameter is refused, naming the file and the track.
    let short: String = sizes.lines().take(5).map(|l| format!("{l}\n")).collect();
    std::fs::write(f.dir.path().join("sizes.csv"), short).unwrap();
    let options = ImportOptions {
        force: true,
        ..ImportOptions::default()
    };
    let e = f.import(&options).unwrap_err().to_string();
    assert!(e.contains("sizes.csv") && e.contains("particle 112"), "{e}");
}

#[test]
fn the_imported_run_goes_through_the_figures() {
    let s = synthetic(0.05, 0.02, 6);
    let f = Files::new(&s.csv, &calibration_text(&s));
    f.import(&ImportOptions::default()).unwrap();
    let out = f.dir.path().join("figures");
    let options = intruder::analysis::ensemble::AnalysisOptions {
        bootstrap: 10,
        ..Default::default()
    };
    let report = intruder::figures::figures(
        &[f.out()],
        &out,
        options,
        intruder::plot::map::MapScale::default(),
        false,
    )
    .unwrap();
    assert!(!report.written.is_empty());
    assert!(out.join("avalanche_series.png").is_file());
}

#[test]
fn a_finished_run_is_not_overwritten_without_force() {
    let s = synthetic(0.0, 0.0, 7);
    let f = Files::new(&s.csv, &calibration_text(&s));
    f.import(&ImportOptions::default()).unwrap();
    let e = f.import(&ImportOptions::default()).unwrap_err().to_string();
    assert!(
        e.contains("already holds a finished run") && e.contains("--force"),
        "{e}"
    );
}

/// A small linked table: two discs seen in frames 0, 1 and 2.
const SMALL_TABLE: &str = ",y,x,mass,size,ecc,signal,raw_mass,ep,frame,particle
0,100.0,50.0,1,8.8,0,1,1,0,0,1
1,100.0,70.0,1,11.0,0,1,1,0,0,2
2,101.0,50.0,1,8.8,0,1,1,0,1,1
3,101.0,70.0,1,11.0,0,1,1,0,1,2
4,102.0,50.0,1,8.8,0,1,1,0,2,1
5,102.0,70.0,1,11.0,0,1,1,0,2,2
";
const SMALL_CAL: &str =
    "(d_g_per_pixel: 0.04, axis_x_px: 60, tip_y_px: 101, sizes: Threshold(9.9))";

fn refusal(table: &str, cal: &str) -> String {
    let f = Files::new(table, cal);
    let e = import(
        &f.tracks,
        &f.cal,
        &d25(),
        &f.out(),
        &ImportOptions::default(),
    )
    .unwrap_err()
    .to_string();
    // Every refusal names its file.
    assert!(e.contains("tracks.csv") || e.contains("cal.ron"), "{e}");
    e
}

#[test]
fn the_small_table_imports_with_columns_in_any_order() {
    let f = Files::new(SMALL_TABLE, SMALL_CAL);
    let run = f.import(&ImportOptions::default()).unwrap();
    assert_eq!((run.info.states, run.info.discs), (3, 2));
    assert_eq!(run.positions[1], vec![[-0.4, 0.0], [0.4, 0.0]]);
    assert_eq!(run.radii, vec![0.5, 0.625]);
    assert_eq!(run.tip_heights(), vec![0.0, -0.0625, -0.125]);
    // The same table with its columns in another order and no index column.
    let reordered: String = SMALL_TABLE
        .lines()
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            format!("{},{},{},{},{}\n", c[10], c[2], c[9], c[1], c[4])
        })
        .collect();
    let g = Files::new(&reordered, SMALL_CAL);
    let again = g.import(&ImportOptions::default()).unwrap();
    assert_eq!(again.positions, run.positions);
}

#[test]
fn malformed_tables_are_refused_naming_the_file_the_line_and_the_column() {
    // A missing column.
    let no_particle: String = SMALL_TABLE
        .lines()
        .map(|l| format!("{}\n", l.rsplit_once(',').unwrap().0))
        .collect();
    let e = refusal(&no_particle, SMALL_CAL);
    assert!(
        e.contains("tracks.csv:1:") && e.contains("no column `particle`"),
        "{e}"
    );
    // Text in a number (line 4 of the file: the header is line 1).
    let text = SMALL_TABLE.replace("3,101.0,70.0", "3,101.0,70.O");
    let e = refusal(&text, SMALL_CAL);
    assert!(
        e.contains("tracks.csv:5: column `x`: `70.O` is not a number"),
        "{e}"
    );
    let text = SMALL_TABLE.replace(
        "2,101.0,50.0,1,8.8,0,1,1,0,1,1",
        "2,101.0,50.0,1,8.8,0,1,1,0,one,1",
    );
    let e = refusal(&text, SMALL_CAL);
    assert!(e.contains("tracks.csv:4: column `frame`"), "{e}");
    // Frames out of order.
    let text = SMALL_TABLE.replace(
        "4,102.0,50.0,1,8.8,0,1,1,0,2,1",
        "4,102.0,50.0,1,8.8,0,1,1,0,0,1",
    );
    let e = refusal(&text, SMALL_CAL);
    assert!(
        e.contains("tracks.csv:6: column `frame`: frame 0 after frame 1"),
        "{e}"
    );
    // A missing position, a row too short, a particle twice in a frame.
    let e = refusal(&SMALL_TABLE.replace("2,101.0,50.0", "2,,50.0"), SMALL_CAL);
    assert!(e.contains("tracks.csv:4: column `y`"), "{e}");
    let e = refusal(
        &SMALL_TABLE.replace("0,1,1,0,1,2\n", "0,1,1,0,1\n"),
        SMALL_CAL,
    );
    assert!(e.contains("tracks.csv:5:") && e.contains("fields"), "{e}");
    let e = refusal(
        &SMALL_TABLE.replace("0,1,1,0,0,2", "0,1,1,0,0,1"),
        SMALL_CAL,
    );
    assert!(
        e.contains("tracks.csv:3: column `particle`") && e.contains("twice"),
        "{e}"
    );
    // A position beyond any image: refused, where f32 would have stored it as inf.
    let e = refusal(
        &SMALL_TABLE.replace("3,101.0,70.0", "3,101.0,1e300"),
        SMALL_CAL,
    );
    assert!(
        e.contains("tracks.csv:5: column `x`: `1e300` px: outside any image"),
        "{e}"
    );
    // `sizes: Threshold` needs the size column.
    let no_size = SMALL_TABLE.replace(",size,", ",rg,");
    let e = refusal(&no_size, SMALL_CAL);
    assert!(e.contains("no column `size`"), "{e}");
}

#[test]
fn bad_calibrations_are_refused_naming_the_file_and_the_field() {
    // The tip outside the image.
    let e = refusal(
        SMALL_TABLE,
        &SMALL_CAL.replace("axis_x_px: 60", "axis_x_px: 6000"),
    );
    assert!(
        e.contains("cal.ron: field `axis_x_px` = 6000: outside the image"),
        "{e}"
    );
    let e = refusal(
        SMALL_TABLE,
        &SMALL_CAL.replace("tip_y_px: 101", "tip_y_px: -3"),
    );
    assert!(
        e.contains("field `tip_y_px` = -3: outside the image"),
        "{e}"
    );
    // A missing field.
    let e = refusal(SMALL_TABLE, &SMALL_CAL.replace("tip_y_px: 101, ", ""));
    assert!(e.contains("cal.ron:1:") && e.contains("tip_y_px"), "{e}");
    // An unknown field.
    let e = refusal(
        SMALL_TABLE,
        "(\n  d_g_per_pixel: 0.04,\n  axis_x_px: 60,\n  pixel_size: 3,\n)",
    );
    assert!(e.contains("cal.ron:4:") && e.contains("pixel_size"), "{e}");
    // No scale, or two.
    let e = refusal(SMALL_TABLE, &SMALL_CAL.replace("d_g_per_pixel: 0.04, ", ""));
    assert!(e.contains("field `d_g_per_pixel` = missing"), "{e}");
    // Rest frames that the tracks do not have, and tip heights that do not fit them.
    let e = refusal(
        SMALL_TABLE,
        &SMALL_CAL.replace("sizes", "rest_frames: List([0, 2, 4]), sizes"),
    );
    assert!(
        e.contains("field `rest_frames` = 4: frame 4 is not in the tracks"),
        "{e}"
    );
    let e = refusal(
        SMALL_TABLE,
        &SMALL_CAL.replace("sizes", "rest_frames: Every(every: 1, first: 7), sizes"),
    );
    assert!(e.contains("field `rest_frames.first` = 7"), "{e}");
    // One frame far beyond the others, every frame a rest frame: the first missing frame
    // is named, without listing the nine quadrillion frames between.
    let far = SMALL_TABLE.replace(
        "5,102.0,70.0,1,11.0,0,1,1,0,2,2",
        "5,102.0,70.0,1,11.0,0,1,1,0,8999999999999999,2",
    );
    let e = refusal(
        &far,
        &SMALL_CAL.replace("sizes", "rest_frames: Every(every: 1, first: 0), sizes"),
    );
    assert!(
        e.contains("field `rest_frames` = 3: frame 3 is not in the tracks"),
        "{e}"
    );
    let e = refusal(
        SMALL_TABLE,
        &SMALL_CAL.replace("sizes", "tip_heights: List([0, -1]), sizes"),
    );
    assert!(e.contains("field `tip_heights`") && e.contains("3"), "{e}");
    // The scale in mm.
    let f = Files::new(
        SMALL_TABLE,
        &SMALL_CAL.replace("d_g_per_pixel: 0.04", "mm_per_pixel: 0.2, d_g_mm: 5.0"),
    );
    let run = f.import(&ImportOptions::default()).unwrap();
    assert_eq!(run.positions[1][1], [0.4, 0.0]);
}

#[test]
fn the_example_calibration_is_valid() {
    let c = Calibration::load(&Path::new(ROOT).join("scenes/calibration-example.ron")).unwrap();
    assert!(c.scale() > 0.0);
}

#[test]
fn a_simulated_run_record_is_as_it_was() {
    // run.ron as written before runs had a source: the same fields, in order.
    #[derive(serde::Serialize)]
    struct Before<'a> {
        scene: &'a Scene,
        intruder_version: &'a str,
        rapier2d_version: &'a str,
        states: usize,
        discs: usize,
        totals: &'a Totals,
    }
    let info = RunInfo {
        scene: d25(),
        intruder_version: "0.1.0".into(),
        rapier2d_version: "0.36.1".into(),
        states: 161,
        discs: 5500,
        totals: Totals::default(),
        source: Source::Simulation,
        contacts: None,
    };
    let before = Before {
        scene: &info.scene,
        intruder_version: &info.intruder_version,
        rapier2d_version: &info.rapier2d_version,
        states: info.states,
        discs: info.discs,
        totals: &info.totals,
    };
    let pretty = ron::ser::PrettyConfig::default;
    let old = ron::ser::to_string_pretty(&before, pretty()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let folder = RunFolder::new(dir.path());
    folder.write_info(&info).unwrap();
    let now = std::fs::read_to_string(folder.file("run.ron")).unwrap();
    assert_eq!(now, old);
    // And an old record reads as a simulation.
    let back: RunInfo = ron::from_str(&old).unwrap();
    assert_eq!(back, info);
}

#[test]
fn the_command_line_imports_and_refuses() {
    let s = synthetic(0.05, 0.02, 8);
    let f = Files::new(&s.csv, &calibration_text(&s));
    let exe = env!("CARGO_BIN_EXE_intruder");
    let out = f.out();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "import".to_string(),
            f.tracks.display().to_string(),
            "--scene".into(),
            format!("{ROOT}/scenes/d2.5.ron"),
            "--calibration".into(),
            f.cal.display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "--quiet".into(),
        ];
        args.extend(extra.iter().map(|a| a.to_string()));
        std::process::Command::new(exe)
            .args(&args)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("105 discs"), "{stdout}");
    RecordedRun::load(&out).unwrap();
    let o = run(&[]);
    assert!(!o.status.success());
    let o = run(&["--force", "--interpolate-gaps", "2"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("filled in gaps of at most 2"));
    std::fs::write(&f.tracks, SMALL_TABLE.replace("70.0", "x")).unwrap();
    let o = run(&["--force"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("tracks.csv:3: column `x`: `x` is not a number"),
        "{stderr}"
    );
}
