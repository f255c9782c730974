//! Where the runs are: the finished and unfinished run folders under the folders given,
//! and each run read and folded into the ensemble of its group, width and scene.

use super::names::width_key;
use crate::analysis::ensemble::{AnalysisOptions, Ensemble};
use crate::output::progress::{bar, Progress};
use crate::output::run_folder::{files, RecordedRun};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Finished run folders under `roots` (a root may itself be a run), sorted.
pub fn find_runs(roots: &[PathBuf]) -> Vec<PathBuf> {
    find_run_folders(roots).finished
}

/// The run folders under some folders: finished ones, and those a run has begun and not
/// finished (a checkpoint, a lock or some of a run's files, but no `run.ron`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunFolders {
    /// Finished runs, sorted.
    pub finished: Vec<PathBuf>,
    /// Runs begun and not finished, sorted.
    pub unfinished: Vec<PathBuf>,
}

/// Whether `dir` holds the beginnings of a run without its `run.ron`.
pub(super) fn begun(dir: &Path) -> bool {
    [
        crate::sim::checkpoint::CHECKPOINT,
        crate::output::run_folder::LOCK,
        files::POSITIONS,
        files::STEPS,
    ]
    .iter()
    .any(|f| dir.join(f).exists())
}

/// The finished and unfinished run folders under `roots` (a root may itself be a run).
pub fn find_run_folders(roots: &[PathBuf]) -> RunFolders {
    fn walk(dir: &Path, out: &mut RunFolders, depth: usize) {
        if dir.join(files::RUN).is_file() {
            out.finished.push(dir.to_owned());
            return;
        }
        if begun(dir) {
            out.unfinished.push(dir.to_owned());
            return;
        }
        if depth == 0 {
            return;
        }
        if let Ok(entries) = std::fs::read_dir(dir) {
            let mut subdirs: Vec<PathBuf> = entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_dir())
                .collect();
            subdirs.sort();
            for d in subdirs {
                walk(&d, out, depth - 1);
            }
        }
    }
    let mut out = RunFolders::default();
    for r in roots {
        walk(r, &mut out, 6);
    }
    for list in [&mut out.finished, &mut out.unfinished] {
        list.sort();
        list.dedup();
    }
    out
}

/// Reads every run and folds it into the ensemble of its group, width and scene name (the
/// four widths of the study, or the points of a sweep over any other field: same width,
/// one scene per value). Returns the ensembles in that order, and the runs that could not
/// be read or joined, with the reason.
pub(super) fn read_ensembles(
    runs: &[(Option<String>, PathBuf)],
    options: AnalysisOptions,
    progress: bool,
) -> (Vec<Ensemble>, Vec<String>) {
    let mut ensembles: BTreeMap<(Option<String>, i64, String), Ensemble> = BTreeMap::new();
    let mut skipped = Vec::new();
    let b = bar(
        Progress::bars_if(progress),
        runs.len() as u64,
        "analysing [{bar:40}] {pos}/{len} runs  {msg}  eta {eta}",
    );
    for (group, dir) in runs {
        b.set_message(dir.display().to_string());
        b.inc(1);
        let run = match RecordedRun::load(dir) {
            Ok(r) => r,
            Err(e) => {
                skipped.push(e.to_string());
                continue;
            }
        };
        let key = (
            group.clone(),
            width_key(run.info.scene.intruder.width),
            run.info.scene.name.clone(),
        );
        let result = match ensembles.get_mut(&key) {
            Some(e) => e.add_run(&run),
            None => Ensemble::new(&run, options).and_then(|mut e| {
                e.group = group.clone();
                e.add_run(&run)?;
                ensembles.insert(key, e);
                Ok(())
            }),
        };
        if let Err(e) = result {
            skipped.push(e.to_string());
        }
    }
    b.finish_and_clear();
    (ensembles.into_values().collect(), skipped)
}
