//! Experimental particle tracks in: trackpy's linked table and a [`Calibration`] become an
//! ordinary run folder, which every analysis, figure and picture of the project reads like
//! a simulated run (issue #17).
//!
//! What the import does, and what it does not:
//!
//! - One disc per track id (`particle`). A track that breaks and restarts under a new id is
//!   a new disc: the tracker's linking is not second-guessed.
//! - Missing detections are data: a disc not seen in a rest frame is at NaN in
//!   `positions.npy` there. Nothing is interpolated unless asked (`interpolate_gaps`: gaps
//!   of at most N rest states between two sightings, filled linearly in the state index,
//!   and recorded in `run.ron`). Tracks never seen in a rest frame are left out.
//! - `N_A(k)` in `steps.csv` counts the discs seen in both states `k-1` and `k` that moved
//!   more than the scene's `intruder.step`
//!   ([`crate::analysis::avalanches::sizes::avalanche_size`], for which a NaN never counts).
//! - The engine's columns of `steps.csv` mean nothing here: `substeps` 0, `sim_time`,
//!   `wall_time`, `max_overlap`, `mean_overlap`, `rest_speed` NaN, `settled` true.
//! - `lids.npy` holds no lid (`[states, 0]`): the tracks do not follow the lids.
//! - `run.ron` holds the given scene with `discs.count` the imported discs and
//!   `intruder.steps` the rest states less one, and says where the run came from
//!   ([`Source::Experiment`]: the tracks' file name and SHA-256, the calibration, ...).

pub mod tracks;

use crate::input::calibration;
pub use crate::input::calibration::{Calibration, CalibrationError, RestFrames, Sizes, TipHeights};

use crate::analysis::avalanches::sizes::avalanche_size;
use crate::input::scene::Scene;
use crate::output::progress::Progress;
use crate::output::record_error::RecordError;
use crate::output::run_folder::RunFolder;
use crate::output::run_record::{RunInfo, Source, StepRow, Totals, INTRUDER_VERSION};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use tracks::Tracks;

/// What `rapier2d_version` says in the `run.ron` of an imported run.
pub const NO_ENGINE: &str = "none (experiment)";

/// Why tracks could not be imported. Each message names the file, and the line and column
/// or the field.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A required column is missing from the table's header.
    #[error(
        "{}:1: no column `{missing}`; a linked table needs the columns frame, particle, x, y \
         (found: {})", path.display(), found.join(", ")
    )]
    Columns {
        /// The table.
        path: PathBuf,
        /// The missing column.
        missing: String,
        /// The header's columns.
        found: Vec<String>,
    },
    /// A value of a table is not allowed.
    #[error("{}:{line}: column `{column}`: {message}", path.display())]
    Table {
        /// The table.
        path: PathBuf,
        /// 1-based line (1: the header).
        line: u64,
        /// The column.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A row of a table cannot be read (wrong number of fields, not UTF-8).
    #[error("{}:{line}: {message}", path.display())]
    Row {
        /// The table.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A table without a detection.
    #[error("{}: no detection (only a header)", .0.display())]
    Empty(PathBuf),
    /// The tracks and the sizes do not fit together.
    #[error("{}: {message}", path.display())]
    Sizes {
        /// The file at fault (the tracks or the sizes file).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The calibration cannot be read, or does not fit the tracks.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The run folder could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The output folder holds a finished run.
    #[error("{}: already holds a finished run; pass --force to overwrite it", .0.display())]
    Finished(PathBuf),
}

/// Settings of an import.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportOptions {
    /// Fill gaps of at most this many rest states between two sightings of a disc,
    /// linearly (`None`: nothing is filled).
    pub interpolate_gaps: Option<usize>,
    /// Overwrite a finished run in the output folder.
    pub force: bool,
    /// How reading a large table reports its progress.
    pub progress: Progress,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            interpolate_gaps: None,
            force: false,
            progress: Progress::Quiet,
        }
    }
}

/// What an import made.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The run folder.
    pub dir: PathBuf,
    /// Its `run.ron`.
    pub info: RunInfo,
    /// Track ids of the discs, in the order of `radii.npy` (increasing).
    pub particles: Vec<i64>,
    /// Tracks left out because they are never seen in a rest frame.
    pub unseen_tracks: usize,
    /// Small and large discs.
    pub small_large: (usize, usize),
    /// Positions filled by interpolation.
    pub interpolated: usize,
}

/// Imports the linked table `tracks_path` with the calibration file `calibration_path`
/// into the run folder `out`, under the geometry of `scene`.
pub fn import(
    tracks_path: &Path,
    calibration_path: &Path,
    scene: &Scene,
    out: &Path,
    options: &ImportOptions,
) -> Result<Imported, ImportError> {
    let calibration = Calibration::load(calibration_path)?;
    let folder = RunFolder::new(out);
    if folder.is_finished() && !options.force {
        return Err(ImportError::Finished(out.to_owned()));
    }
    let tracks = tracks::read(tracks_path, options.progress)?;
    check_tip_inside(&calibration, calibration_path, &tracks)?;
    let frames = rest_frames(&calibration, calibration_path, &tracks)?;
    let tips = tip_heights(&calibration, calibration_path, scene, frames.len())?;

    // Discs: every track seen in a rest frame, by increasing id.
    let state_of: HashMap<u64, usize> = frames.iter().enumerate().map(|(k, &f)| (f, k)).collect();
    let mut disc_of: BTreeMap<i64, usize> = BTreeMap::new();
    for d in &tracks.detections {
        if state_of.contains_key(&d.frame) {
            disc_of.insert(d.particle, 0);
        }
    }
    for (i, v) in disc_of.values_mut().enumerate() {
        *v = i;
    }
    let particles: Vec<i64> = disc_of.keys().copied().collect();
    let all_tracks: std::collections::HashSet<i64> =
        tracks.detections.iter().map(|d| d.particle).collect();
    let unseen_tracks = all_tracks.len() - particles.len();

    let discs = particles.len();
    let mut positions = vec![vec![[f32::NAN; 2]; discs]; frames.len()];
    let mut seen = vec![vec![false; discs]; frames.len()];
    let tip0 = tips[0];
    for d in &tracks.detections {
        let Some(&k) = state_of.get(&d.frame) else {
            continue;
        };
        let i = disc_of[&d.particle];
        if seen[k][i] {
            let first = tracks
                .detections
                .iter()
                .find(|e| e.frame == d.frame && e.particle == d.particle)
                .map_or(0, |e| e.line);
            return Err(ImportError::Table {
                path: tracks_path.to_owned(),
                line: d.line,
                column: "particle".into(),
                message: format!(
                    "particle {} is detected twice in frame {} (also on line {first}): \
                     a linked table has one row per particle and frame",
                    d.particle, d.frame
                ),
            });
        }
        seen[k][i] = true;
        let p = calibration.to_cell(d.x, d.y, tip0);
        positions[k][i] = [p[0] as f32, p[1] as f32];
    }
    let discs_seen_per_state: Vec<usize> = seen
        .iter()
        .map(|s| s.iter().filter(|&&v| v).count())
        .collect();
    let interpolated = match options.interpolate_gaps {
        Some(n) => interpolate_gaps(&mut positions, &seen, n),
        None => 0,
    };

    let diameters = diameters(
        &calibration,
        calibration_path,
        tracks_path,
        &tracks,
        scene,
        &particles,
    )?;
    let small = diameters
        .iter()
        .filter(|&&d| d == scene.discs.small_diameter)
        .count();
    let radii: Vec<f32> = diameters.iter().map(|d| (d / 2.0) as f32).collect();

    let rows: Vec<StepRow> = (0..frames.len())
        .map(|k| StepRow {
            step: k,
            tip_y: tips[k],
            substeps: 0,
            sim_time: f64::NAN,
            wall_time: f64::NAN,
            avalanche_size: if k == 0 {
                0
            } else {
                avalanche_size(&positions[k - 1], &positions[k], scene.intruder.step)
            },
            settled: true,
            max_overlap: f32::NAN,
            mean_overlap: f32::NAN,
            rest_speed: f64::NAN,
        })
        .collect();

    let mut scene = scene.clone();
    scene.discs.count = discs;
    scene.intruder.steps = frames.len() - 1;
    let info = RunInfo {
        scene,
        intruder_version: INTRUDER_VERSION.into(),
        rapier2d_version: NO_ENGINE.into(),
        states: frames.len(),
        discs,
        totals: Totals {
            packing_settled: true,
            ..Totals::default()
        },
        source: Source::Experiment {
            tracks: tracks_path.file_name().map_or_else(
                || tracks_path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            ),
            tracks_sha256: tracks.sha256.clone(),
            calibration,
            frames,
            interpolated_gaps: options.interpolate_gaps,
            interpolated_positions: interpolated,
            detections: tracks.detections.len(),
            discs_seen_per_state,
        },
        contacts: None,
    };
    let _lock = folder.lock()?;
    folder.write_positions(&positions)?;
    folder.write_radii(&radii)?;
    folder.write_lids(&vec![Vec::new(); info.states])?;
    folder.write_steps(&rows)?;
    folder.write_info(&info)?;
    Ok(Imported {
        dir: out.to_owned(),
        info,
        particles,
        unseen_tracks,
        small_large: (small, discs - small),
        interpolated,
    })
}

/// The intruder's axis and tip must lie inside the image: within the span of the
/// detections.
fn check_tip_inside(c: &Calibration, path: &Path, t: &Tracks) -> Result<(), ImportError> {
    for (field, v, (lo, hi), axis) in [
        ("axis_x_px", c.axis_x_px, t.x_range, "x"),
        ("tip_y_px", c.tip_y_px, t.y_range, "y"),
    ] {
        if !(lo..=hi).contains(&v) {
            return Err(calibration::invalid(
                path,
                field,
                v,
                format!(
                    "outside the image: the detections' {axis} spans {lo} to {hi} px, and \
                     the intruder's tip is inside the packing"
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// The rest frames, each present in the tracks.
fn rest_frames(c: &Calibration, path: &Path, t: &Tracks) -> Result<Vec<u64>, ImportError> {
    let (lo, hi) = (t.frames[0], t.frames[t.frames.len() - 1]);
    let present = |f: &u64| t.frames.binary_search(f).is_ok();
    let missing = |field: &str, f: u64| -> ImportError {
        calibration::invalid(
            path,
            field,
            f,
            format!(
                "frame {f} is not in the tracks (they have {} frames, {lo} to {hi}); every \
                 rest frame must have detections",
                t.frames.len()
            ),
        )
        .into()
    };
    match &c.rest_frames {
        RestFrames::All => Ok(t.frames.clone()),
        RestFrames::Every { every, first, last } => {
            let last = last.unwrap_or(hi);
            if last < *first {
                return Err(missing("rest_frames.first", *first));
            }
            // Every rest frame must be in the tracks, so there are no more of them than the
            // tracks have frames: walking one past that finds the first missing frame
            // without ever listing a range of a billion frames.
            let mut frames = Vec::new();
            for f in (*first..=last).step_by(*every as usize) {
                if !present(&f) {
                    let field = match f == *first {
                        true => "rest_frames.first",
                        false => "rest_frames",
                    };
                    return Err(missing(field, f));
                }
                frames.push(f);
            }
            Ok(frames)
        }
        RestFrames::List(frames) => match frames.iter().find(|f| !present(f)) {
            Some(&f) => Err(missing("rest_frames", f)),
            None => Ok(frames.clone()),
        },
    }
}

/// The tip height of each of the `states` rest states.
fn tip_heights(
    c: &Calibration,
    path: &Path,
    scene: &Scene,
    states: usize,
) -> Result<Vec<f64>, ImportError> {
    match &c.tip_heights {
        TipHeights::FromScene => Ok((0..states)
            .map(|k| -(k as f64) * scene.intruder.step)
            .collect()),
        TipHeights::List(h) if h.len() == states => Ok(h.clone()),
        TipHeights::List(h) => Err(calibration::invalid(
            path,
            "tip_heights",
            format!("a list of {}", h.len()),
            format!("must give one height per rest state: {states}"),
        )
        .into()),
    }
}

/// The diameter of each disc (track id in `particles`), `d_g`.
fn diameters(
    c: &Calibration,
    calibration_path: &Path,
    tracks_path: &Path,
    t: &Tracks,
    scene: &Scene,
    particles: &[i64],
) -> Result<Vec<f64>, ImportError> {
    match &c.sizes {
        Sizes::Threshold(threshold) => {
            let Some(sizes) = &t.sizes else {
                return Err(ImportError::Sizes {
                    path: tracks_path.to_owned(),
                    message: "no column `size`, which `sizes: Threshold(..)` of the \
                              calibration needs; give the diameters with `sizes: File(..)`"
                        .into(),
                });
            };
            particles
                .iter()
                .map(|p| match sizes.get(p) {
                    Some(&(sum, n)) if n > 0 => Ok(if sum / (n as f64) < *threshold {
                        scene.discs.small_diameter
                    } else {
                        scene.discs.large_diameter
                    }),
                    _ => Err(ImportError::Sizes {
                        path: tracks_path.to_owned(),
                        message: format!(
                            "column `size`: particle {p} has no size on any line (empty or NaN)"
                        ),
                    }),
                })
                .collect()
        }
        Sizes::File(name) => {
            let path = calibration_path
                .parent()
                .unwrap_or(Path::new(""))
                .join(name);
            let table = read_sizes(&path)?;
            particles
                .iter()
                .map(|p| {
                    table.get(p).copied().ok_or_else(|| ImportError::Sizes {
                        path: path.clone(),
                        message: format!(
                            "no diameter for particle {p}, a track of {}",
                            tracks_path.display()
                        ),
                    })
                })
                .collect()
        }
    }
}

/// The table `particle,diameter_dg` (columns by name, any extra columns).
fn read_sizes(path: &Path) -> Result<HashMap<i64, f64>, ImportError> {
    let file = std::fs::File::open(path).map_err(|source| ImportError::Io {
        path: path.to_owned(),
        source,
    })?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(file);
    let row_error = |e: csv::Error| ImportError::Row {
        path: path.to_owned(),
        line: e.position().map_or(0, |p| p.line()),
        message: e.to_string(),
    };
    let names: Vec<String> = reader
        .headers()
        .map_err(row_error)?
        .iter()
        .map(str::to_string)
        .collect();
    let at = |name: &str| {
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| ImportError::Sizes {
                path: path.to_owned(),
                message: format!(
                    "line 1: no column `{name}`; the sizes file needs the columns \
                     particle,diameter_dg (found: {})",
                    names.join(", ")
                ),
            })
    };
    let (p_at, d_at) = (at("particle")?, at("diameter_dg")?);
    let mut table = HashMap::new();
    for record in reader.records() {
        let record = record.map_err(row_error)?;
        let line = record.position().map_or(0, |p| p.line());
        let refuse = |column: &str, message: String| ImportError::Table {
            path: path.to_owned(),
            line,
            column: column.into(),
            message,
        };
        let text = record.get(p_at).unwrap_or("");
        let particle: i64 = text
            .parse()
            .map_err(|_| refuse("particle", format!("`{text}` is not a whole number")))?;
        let text = record.get(d_at).unwrap_or("");
        let d: f64 = text
            .parse()
            .ok()
            .filter(|d: &f64| d.is_finite() && *d > 0.0)
            .ok_or_else(|| {
                refuse(
                    "diameter_dg",
                    format!("`{text}` is not a diameter (a number > 0, d_g)"),
                )
            })?;
        if table.insert(particle, d).is_some() {
            return Err(refuse(
                "particle",
                format!("particle {particle} is given twice"),
            ));
        }
    }
    Ok(table)
}

/// Fills every gap of at most `n` rest states between two sightings of a disc linearly in
/// the state index; returns the positions filled. Gaps before the first or after the last
/// sighting are left NaN.
pub fn interpolate_gaps(positions: &mut [Vec<[f32; 2]>], seen: &[Vec<bool>], n: usize) -> usize {
    let states = positions.len();
    let discs = positions.first().map_or(0, |s| s.len());
    let mut filled = 0;
    for i in 0..discs {
        let mut last: Option<usize> = None;
        for k in 0..states {
            if !seen[k][i] {
                continue;
            }
            if let Some(a) = last {
                let gap = k - a - 1;
                if gap > 0 && gap <= n {
                    let (pa, pb) = (positions[a][i], positions[k][i]);
                    for (j, state) in positions.iter_mut().enumerate().take(k).skip(a + 1) {
                        let t = (j - a) as f32 / (k - a) as f32;
                        state[i] = [pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])];
                        filled += 1;
                    }
                }
            }
            last = Some(k);
        }
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_gaps_up_to_n_between_two_sightings_are_filled() {
        let nan = [f32::NAN; 2];
        // One disc seen at states 0, 2 and 6: a gap of 1 and a gap of 3; unseen at 7.
        let mut p = vec![
            vec![[0.0, 0.0]],
            vec![nan],
            vec![[2.0, -2.0]],
            vec![nan],
            vec![nan],
            vec![nan],
            vec![[6.0, -6.0]],
            vec![nan],
        ];
        let seen: Vec<Vec<bool>> = p.iter().map(|s| vec![!s[0][0].is_nan()]).collect();
        let mut q = p.clone();
        assert_eq!(interpolate_gaps(&mut p, &seen, 1), 1);
        assert_eq!(p[1][0], [1.0, -1.0]);
        assert!(p[3][0][0].is_nan() && p[7][0][0].is_nan());
        assert_eq!(interpolate_gaps(&mut q, &seen, 3), 4);
        assert_eq!(q[4][0], [4.0, -4.0]);
        assert!(q[7][0][0].is_nan());
    }
}
