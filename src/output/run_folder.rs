//! The run folder: what a quasistatic run leaves behind, and how it is read back.
//!
//! ```text
//! <run>/positions.npy   f32 [states, discs, 2]  disc centres at every rest state, d_g
//! <run>/radii.npy       f32 [discs]             disc radii, d_g
//! <run>/lids.npy        f32 [states, lids]      height of each lid's bottom face, d_g
//! <run>/steps.csv       one row per rest state: step, tip height, substeps, times, N_A, ...
//! <run>/forces.csv, contact_*.npy  the loads and contact networks of the rest states
//!                       (see `output::contacts`); absent from runs without forces
//! <run>/run.ron         the resolved scene, versions, totals; written last: a run folder
//!                       with a run.ron is a finished run
//! ```
//! Frame and units of SPEC.md: `x` from the intruder's axis, `y` up from the tip's initial
//! height, lengths in `d_g`. Every file is written to a temporary name in the same folder and
//! renamed into place, so an interrupted run never leaves a truncated file under a final name.

use super::run_record::{recorded_preparation, RunInfo, Source, StepRow};
use npyz::WriterBuilder;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Names of the files of a run folder.
pub mod files {
    /// Disc centres at every rest state.
    pub const POSITIONS: &str = "positions.npy";
    /// Disc radii.
    pub const RADII: &str = "radii.npy";
    /// Lid heights at every rest state.
    pub const LIDS: &str = "lids.npy";
    /// The per-step table.
    pub const STEPS: &str = "steps.csv";
    /// Provenance and totals; its presence marks a finished run.
    pub const RUN: &str = "run.ron";
    /// The same record as JSON, for readers outside Rust (written just before `run.ron`;
    /// run folders recorded before it existed lack it).
    pub const RUN_JSON: &str = "run.json";
    /// Every file of a finished run.
    pub const ALL: [&str; 6] = [POSITIONS, RADII, LIDS, STEPS, RUN_JSON, RUN];
}

/// The lock file of a run folder (see [`RunFolder::lock`]).
pub const LOCK: &str = ".lock";

/// A run folder's lock, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    file: std::fs::File,
    path: PathBuf,
}

impl FolderLock {
    /// Releases the lock of a finished run, removing its file: a finished run leaves no
    /// `.lock` behind. The file goes while the lock is still held, so no other process can
    /// have taken it in between.
    pub fn release_finished(self) {
        let _ = std::fs::remove_file(&self.path);
        drop(self.file);
    }
}

pub use crate::output::atomic::write_atomic;
use crate::output::record_error::{invalid, io_err, RecordError};

/// A run folder and the paths of its files.
#[derive(Debug, Clone)]
pub struct RunFolder {
    /// The folder itself.
    pub dir: PathBuf,
}

impl RunFolder {
    /// The run folder at `dir` (not created).
    pub fn new(dir: impl Into<PathBuf>) -> RunFolder {
        RunFolder { dir: dir.into() }
    }

    /// Path of one of its files.
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether it holds a finished run (its `run.ron` exists).
    pub fn is_finished(&self) -> bool {
        self.file(files::RUN).is_file()
    }

    /// Creates the folder (and its parents).
    pub fn create(&self) -> Result<(), RecordError> {
        std::fs::create_dir_all(&self.dir).map_err(io_err(&self.dir))
    }

    /// Takes the folder's lock for this process, creating the folder: while the returned
    /// guard lives, no other process can take it, and a second writer is refused naming the
    /// folder and the holder's process id. The lock is the operating system's lock on
    /// `.lock` in the folder, so it dies with the process that holds it: a stale `.lock`
    /// left by a killed run blocks nothing (`--resume` continues that run).
    pub fn lock(&self) -> Result<FolderLock, RecordError> {
        self.create()?;
        let path = self.file(LOCK);
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io_err(&path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                return Err(RecordError::Locked {
                    dir: self.dir.clone(),
                    holder: if holder.trim().is_empty() {
                        "unknown".to_string()
                    } else {
                        holder.trim().to_string()
                    },
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
        }
        file.set_len(0).map_err(io_err(&path))?;
        (&file)
            .write_all(format!("process {}\n", std::process::id()).as_bytes())
            .map_err(io_err(&path))?;
        Ok(FolderLock { file, path })
    }

    /// Writes the positions of every state, `[states, discs, 2]` f32.
    pub fn write_positions(&self, states: &[Vec<[f32; 2]>]) -> Result<(), RecordError> {
        let discs = states.first().map_or(0, |s| s.len());
        let path = self.file(files::POSITIONS);
        write_atomic(&path, |w| {
            let mut npy = npyz::WriteOptions::<f32>::new()
                .default_dtype()
                .shape(&[states.len() as u64, discs as u64, 2])
                .writer(w)
                .begin_nd()?;
            for s in states {
                for p in s {
                    npy.push(&p[0])?;
                    npy.push(&p[1])?;
                }
            }
            npy.finish()
        })?;
        Ok(())
    }

    /// Writes a 1-D or 2-D f32 array.
    fn write_f32(&self, name: &str, shape: &[u64], data: &[f32]) -> Result<(), RecordError> {
        let path = self.file(name);
        write_atomic(&path, |w| {
            let mut npy = npyz::WriteOptions::<f32>::new()
                .default_dtype()
                .shape(shape)
                .writer(w)
                .begin_nd()?;
            npy.extend(data.iter().copied())?;
            npy.finish()
        })?;
        Ok(())
    }

    /// Writes the disc radii.
    pub fn write_radii(&self, radii: &[f32]) -> Result<(), RecordError> {
        self.write_f32(files::RADII, &[radii.len() as u64], radii)
    }

    /// Writes the lid heights of every state, `[states, lids]`.
    pub fn write_lids(&self, lids: &[Vec<f32>]) -> Result<(), RecordError> {
        let n = lids.first().map_or(0, |l| l.len());
        let flat: Vec<f32> = lids.iter().flatten().copied().collect();
        self.write_f32(files::LIDS, &[lids.len() as u64, n as u64], &flat)
    }

    /// Writes the per-step table.
    pub fn write_steps(&self, rows: &[StepRow]) -> Result<(), RecordError> {
        let path = self.file(files::STEPS);
        write_atomic(&path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            for r in rows {
                csv.serialize(r).map_err(std::io::Error::other)?;
            }
            csv.flush()
        })?;
        Ok(())
    }

    /// Writes `run.json`, then `run.ron`, which marks the run as finished: write it last.
    /// Both are the one [`RunInfo`] through serde.
    pub fn write_info(&self, info: &RunInfo) -> Result<(), RecordError> {
        let json = serde_json::to_string_pretty(info)
            .map_err(|e| invalid(&self.file(files::RUN_JSON), e.to_string()))?;
        write_atomic(&self.file(files::RUN_JSON), |w| {
            w.write_all(json.as_bytes())
        })?;
        let text = ron::ser::to_string_pretty(info, ron::ser::PrettyConfig::default())
            .map_err(|e| invalid(&self.file(files::RUN), e.to_string()))?;
        write_atomic(&self.file(files::RUN), |w| w.write_all(text.as_bytes()))?;
        Ok(())
    }

    /// Reads `run.ron`.
    pub fn read_info(&self) -> Result<RunInfo, RecordError> {
        let path = self.file(files::RUN);
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        let mut info: RunInfo =
            ron::from_str(&text).map_err(|e| invalid(&path, format!("not a run record: {e}")))?;
        let (has_packing, has_press_speed) = recorded_preparation(&text);
        if !has_packing {
            // Written before a scene chose its preparation: the packing was rained, whatever
            // the default protocol is.
            info.scene.packing.protocol = crate::input::scene::Protocol::Rain;
        } else if !has_press_speed {
            // Written before the press was damped: the lids fell freely.
            info.scene.packing.press_speed = f64::INFINITY;
        }
        Ok(info)
    }

    /// Checks that `run.json` is the record `run.ron` holds, as Python reads it: present,
    /// whole, and of the same run.
    pub fn check_json_record(&self, info: &RunInfo) -> Result<(), RecordError> {
        let path = self.file(files::RUN_JSON);
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        // As a value: JSON writes a NaN or an infinity (a free-falling press) as null,
        // which a RunInfo would not take back.
        let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            invalid(
                &path,
                format!("not the run's record ({e}); run.ron beside it is whole"),
            )
        })?;
        let states = json["states"].as_u64().unwrap_or(u64::MAX) as usize;
        let discs = json["discs"].as_u64().unwrap_or(u64::MAX) as usize;
        let name = json["scene"]["name"].as_str().unwrap_or("?");
        let seed = json["scene"]["seed"].as_u64().unwrap_or(u64::MAX);
        let same = states == info.states
            && discs == info.discs
            && name == info.scene.name
            && seed == info.scene.seed;
        if !same {
            return Err(invalid(
                &path,
                format!(
                    "the record of another run ({} states of {} discs, scene {} seed {}) than run.ron's \
                     ({} states of {} discs, scene {} seed {})",
                    json["states"],
                    json["discs"],
                    name,
                    json["scene"]["seed"],
                    info.states,
                    info.discs,
                    info.scene.name,
                    info.scene.seed
                ),
            ));
        }
        Ok(())
    }

    /// Reads the per-step table.
    pub fn read_steps(&self) -> Result<Vec<StepRow>, RecordError> {
        let path = self.file(files::STEPS);
        let file = std::fs::File::open(&path).map_err(io_err(&path))?;
        csv::Reader::from_reader(file)
            .deserialize()
            .collect::<Result<Vec<StepRow>, _>>()
            .map_err(|e| invalid(&path, format!("not a step table: {e}")))
    }

    /// Reads an f32 array and its shape.
    fn read_f32(&self, name: &str) -> Result<(Vec<u64>, Vec<f32>), RecordError> {
        let path = self.file(name);
        let bytes = std::fs::read(&path).map_err(io_err(&path))?;
        let npy = npyz::NpyFile::new(&bytes[..])
            .map_err(|e| invalid(&path, format!("not a .npy array: {e}")))?;
        let shape = npy.shape().to_vec();
        let expected: u64 = shape.iter().product();
        let data: Vec<f32> = npy
            .into_vec()
            .map_err(|e| invalid(&path, format!("unreadable f32 data: {e}")))?;
        if data.len() as u64 != expected {
            return Err(invalid(
                &path,
                format!(
                    "truncated: shape {shape:?} needs {expected} values, found {}",
                    data.len()
                ),
            ));
        }
        Ok((shape, data))
    }

    /// Reads the disc radii.
    pub fn read_radii(&self) -> Result<Vec<f32>, RecordError> {
        let path = self.file(files::RADII);
        let (shape, data) = self.read_f32(files::RADII)?;
        if shape.len() != 1 {
            return Err(invalid(&path, format!("shape {shape:?}, expected [discs]")));
        }
        Ok(data)
    }

    /// Reads the positions of every state.
    pub fn read_positions(&self) -> Result<Vec<Vec<[f32; 2]>>, RecordError> {
        let path = self.file(files::POSITIONS);
        let (shape, data) = self.read_f32(files::POSITIONS)?;
        if shape.len() != 3 || shape[2] != 2 {
            return Err(invalid(
                &path,
                format!("shape {shape:?}, expected [states, discs, 2]"),
            ));
        }
        let discs = shape[1] as usize;
        Ok(data
            .chunks_exact(2 * discs.max(1))
            .map(|s| s.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
            .take(shape[0] as usize)
            .collect())
    }

    /// Reads the lid heights of every state.
    pub fn read_lids(&self) -> Result<Vec<Vec<f32>>, RecordError> {
        let path = self.file(files::LIDS);
        let (shape, data) = self.read_f32(files::LIDS)?;
        if shape.len() != 2 {
            return Err(invalid(
                &path,
                format!("shape {shape:?}, expected [states, lids]"),
            ));
        }
        let n = shape[1] as usize;
        if n == 0 {
            return Ok(vec![Vec::new(); shape[0] as usize]);
        }
        Ok(data.chunks_exact(n).map(|c| c.to_vec()).collect())
    }
}

/// Every value a run's arrays hold is one a run can have: positions finite (NaN only where
/// an experiment did not see a disc), radii finite and > 0, lid heights finite. The first
/// bad value is named by its file, state and disc (or lid).
fn check_values(
    folder: &RunFolder,
    info: &RunInfo,
    positions: &[Vec<[f32; 2]>],
    radii: &[f32],
    lids: &[Vec<f32>],
) -> Result<(), RecordError> {
    let unseen_allowed = matches!(info.source, Source::Experiment { .. });
    for (k, state) in positions.iter().enumerate() {
        for (i, p) in state.iter().enumerate() {
            let seen = p[0].is_finite() && p[1].is_finite();
            let unseen = p[0].is_nan() && p[1].is_nan();
            if !(seen || (unseen_allowed && unseen)) {
                return Err(invalid(
                    &folder.file(files::POSITIONS),
                    format!(
                        "state {k}, disc {i}: ({}, {}) d_g; a position must be finite{}",
                        p[0],
                        p[1],
                        if unseen_allowed {
                            " (or NaN in both coordinates where the disc was not seen)"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
    }
    if let Some((i, r)) = radii
        .iter()
        .enumerate()
        .find(|(_, r)| !(r.is_finite() && **r > 0.0))
    {
        return Err(invalid(
            &folder.file(files::RADII),
            format!("disc {i}: radius {r} d_g; a radius must be finite and > 0"),
        ));
    }
    for (k, state) in lids.iter().enumerate() {
        if let Some((j, y)) = state.iter().enumerate().find(|(_, y)| !y.is_finite()) {
            return Err(invalid(
                &folder.file(files::LIDS),
                format!("state {k}, lid {j}: height {y} d_g; a lid's height must be finite"),
            ));
        }
    }
    Ok(())
}

/// A finished run read back from its folder, checked for consistency between its files.
#[derive(Debug, Clone)]
pub struct RecordedRun {
    /// Where it was read from.
    pub folder: RunFolder,
    /// Its provenance.
    pub info: RunInfo,
    /// Disc centres at every rest state, `d_g`.
    pub positions: Vec<Vec<[f32; 2]>>,
    /// Disc radii, `d_g`.
    pub radii: Vec<f32>,
    /// Lid bottoms at every rest state, `d_g`.
    pub lids: Vec<Vec<f32>>,
    /// The per-step table, one row per rest state.
    pub steps: Vec<StepRow>,
    /// The loads and contact networks (`None` for a folder without force files: runs
    /// recorded before forces were, imported experiments, DEM runs, `--contacts none`).
    pub forces: Option<crate::output::contacts::RecordedForces>,
}

impl RecordedRun {
    /// Reads a finished run and checks that its files agree with one another.
    pub fn load(dir: &Path) -> Result<RecordedRun, RecordError> {
        let folder = RunFolder::new(dir);
        if !folder.is_finished() {
            return Err(invalid(
                &folder.file(files::RUN),
                "missing: this folder is not a finished run",
            ));
        }
        let info = folder.read_info()?;
        folder.check_json_record(&info)?;
        let positions = folder.read_positions()?;
        let radii = folder.read_radii()?;
        let lids = folder.read_lids()?;
        let steps = folder.read_steps()?;
        let pos_path = folder.file(files::POSITIONS);
        check_values(&folder, &info, &positions, &radii, &lids)?;
        if positions.len() != info.states {
            return Err(invalid(
                &pos_path,
                format!(
                    "{} states, but run.ron says {}",
                    positions.len(),
                    info.states
                ),
            ));
        }
        if positions.first().map_or(0, |s| s.len()) != radii.len() || radii.len() != info.discs {
            return Err(invalid(
                &pos_path,
                format!(
                    "{} discs per state, radii.npy has {}, run.ron says {}",
                    positions.first().map_or(0, |s| s.len()),
                    radii.len(),
                    info.discs
                ),
            ));
        }
        if steps.len() != info.states {
            return Err(invalid(
                &folder.file(files::STEPS),
                format!(
                    "{} rows, but run.ron says {} states",
                    steps.len(),
                    info.states
                ),
            ));
        }
        if lids.len() != info.states {
            return Err(invalid(
                &folder.file(files::LIDS),
                format!("{} states, but run.ron says {}", lids.len(), info.states),
            ));
        }
        let forces = crate::output::contacts::read(
            &folder.dir,
            info.contacts,
            info.states,
            info.discs,
            lids.first().map_or(0, |l| l.len()),
        )?;
        Ok(RecordedRun {
            folder,
            info,
            positions,
            radii,
            lids,
            steps,
            forces,
        })
    }

    /// Tip height at every rest state, `d_g`.
    pub fn tip_heights(&self) -> Vec<f64> {
        self.steps.iter().map(|r| r.tip_y).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::scene::Scene;
    use crate::output::run_record::Totals;

    /// A record with a `packing` section keeps its protocol and press speed; one written
    /// before the press was damped had free-falling lids, and one written before scenes had
    /// the section was rained, whatever the defaults are.
    #[test]
    fn a_record_reads_with_the_preparation_it_was_made_with() {
        use crate::input::scene::Protocol;
        let mut scene = Scene::default();
        scene.packing.protocol = Protocol::Tilt;
        let info = RunInfo {
            scene,
            intruder_version: "0".into(),
            rapier2d_version: "0".into(),
            states: 1,
            discs: 1,
            totals: Totals::default(),
            source: Source::Simulation,
            contacts: None,
        };
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        folder.write_info(&info).unwrap();
        let read = folder.read_info().unwrap();
        assert_eq!(read.scene.packing.protocol, info.scene.packing.protocol);
        let text = std::fs::read_to_string(folder.file(files::RUN)).unwrap();
        // As the DEM's driver writes it, with the scene's struct name.
        assert!(text.contains("scene: ("), "{text}");
        let named = text.replacen("scene: (", "scene: Scene(", 1);
        std::fs::write(folder.file(files::RUN), &named).unwrap();
        let read = folder.read_info().unwrap();
        assert_eq!(read.scene.packing, info.scene.packing);
        // As the DEM's driver writes it, every struct named (the scene as `export` wrote it).
        let named =
            ron::ser::to_string_pretty(&info, ron::ser::PrettyConfig::default().struct_names(true))
                .unwrap();
        assert!(named.contains("packing: Preparation("), "{named}");
        std::fs::write(folder.file(files::RUN), &named).unwrap();
        assert_eq!(
            folder.read_info().unwrap().scene.packing,
            info.scene.packing
        );
        let undamped: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("press_speed:"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_ne!(undamped, text);
        std::fs::write(folder.file(files::RUN), &undamped).unwrap();
        let read = folder.read_info().unwrap();
        assert_eq!(read.scene.packing.protocol, Protocol::Tilt);
        assert_eq!(read.scene.packing.press_speed, f64::INFINITY);
        let mut lines = text.lines();
        let mut older = String::new();
        while let Some(line) = lines.next() {
            if line.trim_start().starts_with("packing: (") {
                let indent = line.len() - line.trim_start().len();
                let close = format!("{}),", " ".repeat(indent));
                lines.by_ref().find(|l| *l == close).unwrap();
                continue;
            }
            older.push_str(line);
            older.push('\n');
        }
        assert!(!older.contains("protocol"), "{older}");
        std::fs::write(folder.file(files::RUN), older).unwrap();
        assert_eq!(
            folder.read_info().unwrap().scene.packing.protocol,
            Protocol::Rain
        );
    }

    #[test]
    fn a_second_writer_is_refused_naming_the_folder_and_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path().join("seed-1"));
        let held = folder.lock().unwrap();
        // A second lock on its own open file, as another process would take it.
        let err = folder.lock().unwrap_err().to_string();
        assert!(err.contains(&folder.dir.display().to_string()), "{err}");
        assert!(
            err.contains(&format!("process {}", std::process::id())),
            "{err}"
        );
        drop(held);
        folder.lock().expect("free once the holder is gone");
    }

    #[test]
    fn a_stale_lock_file_blocks_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(dir.path());
        // What a killed run leaves: the file, without the operating system's lock.
        std::fs::write(folder.file(LOCK), "process 4000000\n").unwrap();
        let _lock = folder.lock().expect("a stale lock is taken over");
        let text = std::fs::read_to_string(folder.file(LOCK)).unwrap();
        assert_eq!(text, format!("process {}\n", std::process::id()));
    }
}
