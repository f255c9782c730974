//! `intruder figures`: from recorded runs to the study's figures, the numbers behind them
//! (CSV), `results.ron` and `results.json`, a text summary and the `index.html` report. Finds the finished runs under the given folders,
//! groups them by intruder width, analyses each group ([`crate::analysis::ensemble`]) and
//! draws ([`crate::plot`]). Reads run folders only, never the engine.

mod arches;
mod avalanches;
mod discovery;
mod field;
mod forces;
mod names;
pub mod report;
pub mod summary;
pub mod sweep;
mod waits;

use crate::plot::folder::Writer;
use discovery::read_ensembles;
pub use discovery::{find_run_folders, find_runs, RunFolders};

use crate::analysis::ensemble::{AnalysisOptions, Ensemble};
use crate::analysis::results::Results;
use crate::output::run_folder::files;
use crate::plot::map::MapScale;
use std::path::{Path, PathBuf};

/// Why `figures` could not do its work at all (single bad runs are reported, not fatal).
#[derive(Debug, thiserror::Error)]
pub enum FiguresError {
    /// No finished run under the given folders.
    #[error("no finished run (a folder with {}) under {}", files::RUN, .0)]
    NoRuns(String),
    /// A folder given to `figures` does not exist.
    #[error("{}: no such folder", .0.display())]
    Missing(PathBuf),
    /// A folder given to `figures` (in a group, with its label) holds no finished run.
    #[error("{}{}: holds no finished run (a folder with {}){}", .path.display(),
        .label.as_ref().map(|l| format!(" (--group {l})")).unwrap_or_default(), files::RUN,
        if .unfinished.is_empty() { String::new() } else { format!("; not finished: {}", .unfinished.join(", ")) })]
    Empty {
        /// The folder.
        path: PathBuf,
        /// Its group's label, if it was given with one.
        label: Option<String>,
        /// The run folders under it that are not finished.
        unfinished: Vec<String>,
    },
    /// Every run found could not be read: each with its cause.
    #[error("every run found was unreadable:\n  {}", .0.join("\n  "))]
    Unreadable(Vec<String>),
    /// The output could not be written.
    #[error("{0}")]
    Write(String),
}

/// What `figures` produced.
#[derive(Debug, Clone)]
pub struct FiguresReport {
    /// The results written to `results.ron`.
    pub results: Results,
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Runs that could not be analysed, with the reason (naming the file).
    pub skipped: Vec<String>,
    /// Run folders found begun and not finished, left out.
    pub unfinished: Vec<PathBuf>,
    /// What was left out of the figures and why, one line each (e.g. the force figures of
    /// runs without force files).
    pub notes: Vec<String>,
    /// Over a sweep: where each fitted quantity steps along the swept field.
    pub change_points: Vec<crate::figures::sweep::ChangePoint>,
}

/// Runs to analyse together under one label: `sim`, `exp` (`figures --group
/// LABEL=PATH`), or no label for plain `figures RUNS...`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunGroup {
    /// The label in legends, file names and `results.ron`; `None`: ungrouped.
    pub label: Option<String>,
    /// Run folders, or folders holding runs.
    pub roots: Vec<PathBuf>,
}

/// Reads, groups and analyses the runs under `roots`, writing everything into `out`.
pub fn figures(
    roots: &[PathBuf],
    out: &Path,
    options: AnalysisOptions,
    map_scale: MapScale,
    progress: bool,
) -> Result<FiguresReport, FiguresError> {
    let group = RunGroup {
        label: None,
        roots: roots.to_vec(),
    };
    figures_of_groups(
        std::slice::from_ref(&group),
        out,
        options,
        map_scale,
        progress,
    )
}

/// As [`figures`], for several labelled groups of runs (an experiment beside its
/// simulation): each group's widths are analysed apart and drawn on the same figures.
pub fn figures_of_groups(
    groups: &[RunGroup],
    out: &Path,
    options: AnalysisOptions,
    map_scale: MapScale,
    progress: bool,
) -> Result<FiguresReport, FiguresError> {
    let roots: Vec<PathBuf> = groups.iter().flat_map(|g| g.roots.clone()).collect();
    let named = || {
        roots
            .iter()
            .map(|r| r.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    // Every folder given must exist and hold a run: a misspelt path is an error, not a
    // group that silently drops out of the figures.
    let mut runs: Vec<(Option<String>, PathBuf)> = Vec::new();
    let mut unfinished = Vec::new();
    for g in groups {
        for root in &g.roots {
            if !root.exists() {
                return Err(FiguresError::Missing(root.clone()));
            }
            let found = find_run_folders(std::slice::from_ref(root));
            if found.finished.is_empty() {
                return Err(FiguresError::Empty {
                    path: root.clone(),
                    label: g.label.clone(),
                    unfinished: found
                        .unfinished
                        .iter()
                        .map(|d| d.display().to_string())
                        .collect(),
                });
            }
            runs.extend(found.finished.into_iter().map(|r| (g.label.clone(), r)));
            unfinished.extend(found.unfinished);
        }
    }
    if runs.is_empty() {
        return Err(FiguresError::NoRuns(named()));
    }
    let (ensembles, skipped) = read_ensembles(&runs, options, progress);
    if ensembles.is_empty() {
        return Err(FiguresError::Unreadable(skipped));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| FiguresError::Write(format!("{}: {e}", out.display())))?;
    let mut writer = Writer {
        out: out.to_owned(),
        written: Vec::new(),
        problems: Vec::new(),
    };
    let results = Results {
        widths: ensembles.iter().map(|e| e.results()).collect(),
    };
    let mut notes = draw_all(&ensembles, &results, map_scale, &mut writer);
    writer.ron_and_json("results", &results);
    let change_points = sweep_summaries(&roots, &results, &mut writer, &mut notes);
    match report::write(out, &results, &ensembles, &writer.written, &skipped) {
        Ok(path) => writer.written.push(path),
        Err(e) => writer
            .problems
            .push(format!("{}: {e}", out.join("index.html").display())),
    }
    if !writer.problems.is_empty() {
        return Err(FiguresError::Write(writer.problems.join("\n")));
    }
    Ok(FiguresReport {
        results,
        written: writer.written,
        skipped,
        unfinished,
        notes,
        change_points,
    })
}

/// The summary figures of every sweep among `roots` (a folder holding `sweep.ron`), and
/// where each fitted quantity steps along the swept field; a sweep that cannot be drawn
/// against its field says why in `notes`.
fn sweep_summaries(
    roots: &[PathBuf],
    results: &Results,
    writer: &mut Writer,
    notes: &mut Vec<String>,
) -> Vec<crate::figures::sweep::ChangePoint> {
    let mut change_points = Vec::new();
    for root in roots {
        let file = root.join(crate::output::sweep_record::SWEEP_FILE);
        let Ok(text) = std::fs::read_to_string(&file) else {
            continue;
        };
        match ron::from_str::<crate::output::sweep_record::Sweep>(&text) {
            Ok(sweep) => match crate::figures::sweep::summary_figures(&sweep, results, &writer.out)
            {
                Ok(summary) => {
                    writer.written.extend(summary.written);
                    notes.extend(summary.note);
                    if !summary.change_points.is_empty() {
                        writer.csv("sweep_change_points.csv", &summary.change_points);
                    }
                    change_points.extend(summary.change_points);
                }
                Err(e) => writer.problems.push(e),
            },
            Err(e) => writer
                .problems
                .push(format!("{}: not a sweep description: {e}", file.display())),
        }
    }
    change_points
}

/// Draws every figure; returns what was left out and why.
fn draw_all(
    ensembles: &[Ensemble],
    results: &Results,
    map_scale: MapScale,
    w: &mut Writer,
) -> Vec<String> {
    let widths = names::drawn(ensembles, results);
    field::draw_maps(&widths, map_scale, w);
    field::draw_profiles(&widths, w);
    field::draw_parameters(results, w);
    avalanches::draw_avalanches(&widths, w);
    waits::draw_waiting(&widths, w);
    arches::draw_arches(&widths, w);
    forces::draw_forces(&widths, w)
}
