//! `intruder figures`: from recorded runs to the study's figures, the numbers behind them
//! (CSV), `results.ron` and `results.json`, a text summary and the `index.html` report. Finds the finished runs under the given folders,
//! groups them by intruder width, analyses each group ([`crate::analysis::ensemble`]) and
//! draws ([`crate::plot`]). Reads run folders only, never the engine.

mod forces;
pub mod report;
pub mod summary;
pub mod sweep;

use summary::{verdict, width_label};

use crate::analysis::avalanches::sizes::PdfPoint;
use crate::analysis::avalanches::waiting::WaitingAnalysis;
use crate::analysis::ensemble::{AnalysisOptions, Ensemble, PROFILE_Y};
use crate::analysis::field::displacement::ProfilePoint;
use crate::analysis::field::kinematic_fit::KinematicFit;
use crate::analysis::results::{FitRegion, Results, WidthResults};
use crate::output::atomic::write_atomic;
use crate::output::progress::{bar, Progress};
use crate::output::run_folder::{files, RecordedRun};
use crate::plot::map::{MapData, MapScale};
use crate::plot::scatter::RegionSeries;
use crate::plot::survival::SurvivalCurve;
use crate::plot::{self, pdf, profile::ProfileCurve, series::Panel};
use serde::Serialize;
use std::collections::BTreeMap;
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
fn begun(dir: &Path) -> bool {
    [
        crate::sim::withdrawal::CHECKPOINT,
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

/// Width key that sorts and compares exactly (the scene's `D` in thousandths of `d_g`).
fn width_key(d: f64) -> i64 {
    (d * 1000.0).round() as i64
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
    writer.results(&results);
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

/// Reads every run and folds it into the ensemble of its group, width and scene name (the
/// four widths of the study, or the points of a sweep over any other field: same width,
/// one scene per value). Returns the ensembles in that order, and the runs that could not
/// be read or joined, with the reason.
fn read_ensembles(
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

/// Writes files into the figures folder and remembers what went wrong.
struct Writer {
    out: PathBuf,
    written: Vec<PathBuf>,
    problems: Vec<String>,
}

impl Writer {
    fn path(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    fn png(&mut self, name: &str, draw: impl FnOnce(&Path) -> Result<(), plot::PlotError>) {
        let path = self.path(name);
        match draw(&path) {
            Ok(()) => self.written.push(path),
            // A figure with nothing to show (e.g. no arch ever) is not an error of the run.
            Err(plot::PlotError::NoData { .. }) => {}
            Err(e) => self.problems.push(e.to_string()),
        }
    }

    fn csv<T: Serialize>(&mut self, name: &str, rows: &[T]) {
        let path = self.path(name);
        let r = write_atomic(&path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            for row in rows {
                csv.serialize(row).map_err(std::io::Error::other)?;
            }
            csv.flush()
        });
        match r {
            Ok(()) => self.written.push(path),
            Err(e) => self.problems.push(e.to_string()),
        }
    }

    /// `results.ron`, every struct under the name its type has in the file (`Results(widths:
    /// [Width(D: .., gamma_0: Measured(value: .., error: .., fit_error: ..), ..)])`), and
    /// `results.json`, the same structs with the same field names for readers outside Rust
    /// (a value that is not a number, such as an error of one run, is `null` there).
    fn results(&mut self, results: &Results) {
        let ron = ron::ser::to_string_pretty(
            results,
            ron::ser::PrettyConfig::default().struct_names(true),
        )
        .map_err(|e| e.to_string());
        let json = serde_json::to_string_pretty(results).map_err(|e| e.to_string());
        for (name, text) in [("results.ron", ron), ("results.json", json)] {
            let path = self.path(name);
            let written = text
                .map_err(|e| format!("{}: {e}", path.display()))
                .and_then(|t| {
                    write_atomic(&path, |w| std::io::Write::write_all(w, t.as_bytes()))
                        .map_err(|e| e.to_string())
                });
            match written {
                Ok(()) => self.written.push(path),
                Err(e) => self.problems.push(e),
            }
        }
    }
}

#[derive(Serialize)]
struct ProfileRow {
    #[serde(rename = "D")]
    width: f64,
    pos: f64,
    mean: f64,
    std_error: Option<f64>,
    count: usize,
    model: Option<f64>,
}

#[derive(Serialize)]
struct SeriesRow {
    #[serde(rename = "D")]
    width: f64,
    seed: u64,
    step: usize,
    avalanche_size: u32,
    arch_size: usize,
    base_separation: Option<f64>,
    arch_id: Option<usize>,
    arch_age_states: Option<usize>,
    arch_age_travel: Option<f64>,
    arch_rise: Option<f64>,
    arch_span: Option<f64>,
    free_area: Option<f64>,
    free_height: Option<f64>,
    held_open: bool,
}

#[derive(Serialize)]
struct SurvivalRow {
    #[serde(rename = "D")]
    width: f64,
    t: f64,
    survival: f64,
    exponential: Option<f64>,
    power_law: Option<f64>,
}

#[derive(Serialize)]
struct LifeRow {
    #[serde(rename = "D")]
    width: f64,
    seed: u64,
    arch_id: usize,
    formed: usize,
    last: usize,
    lifetime: usize,
    tip_travel: f64,
    size_formed: usize,
    size_max: usize,
    size_last: usize,
    end: &'static str,
    broken_at_step: Option<usize>,
    avalanche_size: Option<u32>,
    members_moved: Option<usize>,
}

#[derive(Serialize)]
struct PdfRow {
    #[serde(rename = "D")]
    width: f64,
    x: f64,
    lo: f64,
    hi: f64,
    density: f64,
    count: usize,
}

fn pdf_rows(width: f64, points: &[PdfPoint]) -> Vec<PdfRow> {
    points
        .iter()
        .map(|p| PdfRow {
            width,
            x: p.x,
            lo: p.lo,
            hi: p.hi,
            density: p.density,
            count: p.count,
        })
        .collect()
}

fn profile_points(points: &[ProfilePoint]) -> Vec<(f64, f64, f64)> {
    points
        .iter()
        .map(|p| (p.pos, p.mean, p.std_error.unwrap_or(0.0)))
        .collect()
}

/// The power-law tail drawn over a log-binned density: `p(x) = (n_tail/n) (alpha-1)/x_min
/// (x/x_min)^-alpha` (continuous approximation of the fitted discrete tail).
fn tail_curve(r: &WidthResults, n: usize, x_max: f64) -> Option<pdf::PowerLawTail> {
    let t = &r.avalanche_tail;
    if !(t.alpha.is_finite() && t.x_min > 0.0 && n > 0 && x_max > t.x_min) {
        return None;
    }
    Some(pdf::PowerLawTail {
        alpha: t.alpha,
        alpha_err: t.error,
        x_min: t.x_min,
        x_max,
        density_at_x_min: t.n_tail as f64 / n as f64 * (t.alpha - 1.0) / t.x_min,
    })
}

/// Legend label of an ensemble: its width, or its scene name when several ensembles share
/// the width (a sweep over another field).
fn label_of(ensembles: &[Ensemble], e: &Ensemble) -> String {
    let shared = ensembles
        .iter()
        .filter(|o| o.group == e.group && width_key(o.width) == width_key(e.width))
        .count()
        > 1;
    let name = if shared {
        e.scene_name.clone()
    } else {
        format!("D = {}", width_label(e.width))
    };
    match &e.group {
        Some(g) => format!("{g}: {name}"),
        None => name,
    }
}

/// Whether an ensemble's data are drawn as lines: simulations beside an experiment, as
/// the study draws them (lines for the simulation, markers for the experiment).
fn as_line(ensembles: &[Ensemble], e: &Ensemble) -> bool {
    !e.experiment && ensembles.iter().any(|o| o.experiment)
}

/// File-name tag of an ensemble: its width, its scene name when the width is shared, and
/// its group first when the runs were grouped.
fn tag_of(ensembles: &[Ensemble], e: &Ensemble) -> String {
    let d = width_label(e.width);
    let tag = if ensembles
        .iter()
        .filter(|o| o.group == e.group && width_key(o.width) == width_key(e.width))
        .count()
        > 1
    {
        format!("D{d}-{}", e.scene_name)
    } else {
        format!("D{d}")
    };
    match &e.group {
        Some(g) => format!("{g}-{tag}"),
        None => tag,
    }
}

/// A panel of `N_A` against step (log scale) for one run.
fn avalanche_panel(label: String, run: &crate::analysis::ensemble::RunSummary) -> Panel {
    Panel {
        label,
        y_label: "N_A".into(),
        series: run
            .avalanche_sizes
            .iter()
            .enumerate()
            .map(|(i, &n)| ((i + 1) as f64, n as f64))
            .collect(),
        log_y: true,
    }
}

/// Draws every figure; returns what was left out and why.
fn draw_all(
    ensembles: &[Ensemble],
    results: &Results,
    map_scale: MapScale,
    w: &mut Writer,
) -> Vec<String> {
    let fits: Vec<Option<KinematicFit>> = ensembles.iter().map(|e| e.kinematic_fit()).collect();
    draw_maps(ensembles, &fits, map_scale, w);
    draw_profiles(ensembles, &fits, w);
    draw_parameters(results, w);
    draw_avalanches(ensembles, results, w);
    draw_waiting(ensembles, results, w);
    draw_arches(ensembles, w);
    forces::draw_forces(ensembles, results, w)
}

/// A grid's bins as map data, each bin's value given by `value(ix, iy)`.
fn map_data(
    g: &crate::analysis::field::displacement::DisplacementGrid,
    value: impl Fn(usize, usize) -> Option<f64>,
) -> MapData {
    let ext = g.extent();
    MapData {
        x_edges: (0..=g.nx())
            .map(|i| ext.x_min + i as f64 * g.bin())
            .collect(),
        y_edges: (0..=g.ny())
            .map(|i| ext.y_min + i as f64 * g.bin())
            .collect(),
        values: (0..g.ny())
            .flat_map(|iy| (0..g.nx()).map(move |ix| (ix, iy)))
            .map(|(ix, iy)| value(ix, iy))
            .collect(),
    }
}

/// Maps of the mean vertical displacement, one per width, and of the residual of the
/// headline fit (data minus model, where the model is defined: above the tip).
fn draw_maps(
    ensembles: &[Ensemble],
    fits: &[Option<KinematicFit>],
    map_scale: MapScale,
    w: &mut Writer,
) {
    for (e, fit) in ensembles.iter().zip(fits) {
        let g = &e.grid;
        let tag = tag_of(ensembles, e);
        // The label, with the unit on a width ("D = 2.5 d_g"; a scene name stays as it is).
        let label = label_of(ensembles, e);
        let name = if label.ends_with(&format!("D = {}", width_label(e.width))) {
            format!("{label} d_g")
        } else {
            label
        };
        let runs = format!(
            "{} run{}",
            e.runs.len(),
            if e.runs.len() == 1 { "" } else { "s" }
        );
        let title = format!("Mean vertical displacement, {name} ({runs})");
        let map = map_data(g, |ix, iy| g.mean(ix, iy));
        w.png(&format!("displacement_map_{tag}.png"), |p| {
            plot::map::displacement_map(p, &map, &title, e.width, map_scale, "Δy (d_g)")
        });
        w.csv(&format!("displacement_map_{tag}.csv"), &g.records());
        let Some(f) = fit else { continue };
        let residual = map_data(g, |ix, iy| {
            let (x, y) = g.centre(ix, iy);
            let m = crate::analysis::field::kinematic_fit::model(
                x,
                y,
                e.width,
                f.gamma_0.value,
                f.d_p.value,
            );
            g.mean(ix, iy).map(|v| v - m).filter(|r| r.is_finite())
        });
        let title = format!(
            "Residual of the kinematic fit ({} region), {name} ({runs})",
            e.options().fit_region.name()
        );
        w.png(&format!("fit_residual_map_{tag}.png"), |p| {
            plot::map::displacement_map(
                p,
                &residual,
                &title,
                e.width,
                map_scale,
                "data − model (d_g)",
            )
        });
    }
}

/// Profiles along y = 3 and x = 0 with the fitted model.
fn draw_profiles(ensembles: &[Ensemble], fits: &[Option<KinematicFit>], w: &mut Writer) {
    for (vertical, name, x_label) in [
        (false, "profile_y3", "x (d_g)"),
        (true, "profile_x0", "y (d_g)"),
    ] {
        let mut curves = Vec::new();
        let mut rows = Vec::new();
        for (e, fit) in ensembles.iter().zip(fits) {
            let points = if vertical {
                e.vertical_profile()
            } else {
                e.horizontal_profile()
            };
            let model = fit.as_ref().map(|f| {
                if vertical {
                    e.model_vertical(f)
                } else {
                    e.model_horizontal(f)
                }
            });
            for p in &points {
                let m = fit.as_ref().and_then(|f| {
                    let (x, y) = if vertical {
                        (0.0, p.pos)
                    } else {
                        (p.pos, PROFILE_Y)
                    };
                    let v = crate::analysis::field::kinematic_fit::model(
                        x,
                        y,
                        e.width,
                        f.gamma_0.value,
                        f.d_p.value,
                    );
                    v.is_finite().then_some(v)
                });
                rows.push(ProfileRow {
                    width: e.width,
                    pos: p.pos,
                    mean: p.mean,
                    std_error: p.std_error,
                    count: p.count,
                    model: m,
                });
            }
            curves.push(ProfileCurve {
                line: as_line(ensembles, e),
                label: label_of(ensembles, e),
                points: profile_points(&points),
                model,
            });
        }
        let title = if vertical {
            "Vertical displacement along the axis x = 0 (lines: kinematic model)".to_string()
        } else {
            format!("Vertical displacement along y = {PROFILE_Y} d_g (lines: kinematic model)")
        };
        w.png(&format!("{name}.png"), |p| {
            plot::profile::profiles(p, &title, x_label, &curves)
        });
        w.csv(&format!("{name}.csv"), &rows);
    }
}

/// `gamma_0` and `D_p` against D: the headline region with its errors over runs, and
/// every region side by side.
fn draw_parameters(results: &Results, w: &mut Writer) {
    if results.widths.len() < 2 {
        return;
    }
    let g: Vec<_> = results
        .widths
        .iter()
        .map(|r| (r.width, r.gamma_0.value, r.gamma_0.error))
        .collect();
    let dp: Vec<_> = results
        .widths
        .iter()
        .map(|r| (r.width, r.d_p.value, r.d_p.error))
        .collect();
    w.png("gamma0_vs_D.png", |p| {
        plot::scatter::parameter_vs_width(
            p,
            "Kinematic model: amplitude (error bars: over runs)",
            "γ₀ (d_g)",
            &g,
        )
    });
    w.png("Dp_vs_D.png", |p| {
        plot::scatter::parameter_vs_width(
            p,
            "Kinematic model: diffusion length (error bars: over runs)",
            "D_p (d_g)",
            &dp,
        )
    });
    let series =
        |pick: fn(&crate::analysis::results::RegionFit) -> crate::analysis::results::Measured| {
            FitRegion::ALL
                .iter()
                .map(|&region| RegionSeries {
                    label: region.name().to_string(),
                    points: results
                        .widths
                        .iter()
                        .filter_map(|r| {
                            r.fits
                                .iter()
                                .find(|f| f.region == region)
                                .map(|f| (r.width, f))
                        })
                        .map(|(d, f)| (d, pick(f).value, pick(f).error))
                        .collect(),
                })
                .collect::<Vec<_>>()
        };
    let panels = vec![
        ("γ₀ (d_g)".to_string(), series(|f| f.gamma_0)),
        ("D_p (d_g)".to_string(), series(|f| f.d_p)),
    ];
    w.png("fit_regions.png", |p| {
        plot::scatter::regions_vs_width(
            p,
            "Kinematic model fitted over each region (error bars: over runs)",
            &panels,
        )
    });
}

/// N_A against step, the table of every run, and the PDF of N_A with the fitted tails.
fn draw_avalanches(ensembles: &[Ensemble], results: &Results, w: &mut Writer) {
    let panels: Vec<Panel> = ensembles
        .iter()
        .filter_map(|e| e.runs.first().map(|r| (e, r)))
        .map(|(e, r)| avalanche_panel(format!("{}, seed {}", label_of(ensembles, e), r.seed), r))
        .collect();
    w.png("avalanche_series.png", |p| {
        plot::series::time_series(p, "Avalanche size N_A at each step", &panels)
    });
    let mut rows = Vec::new();
    for e in ensembles {
        for r in &e.runs {
            for (state, a) in r.arch_rows().iter().enumerate() {
                rows.push(SeriesRow {
                    width: e.width,
                    seed: r.seed,
                    step: state,
                    avalanche_size: if state == 0 {
                        0
                    } else {
                        r.avalanche_sizes.get(state - 1).copied().unwrap_or(0)
                    },
                    arch_size: a.size,
                    base_separation: a.base_separation.is_finite().then_some(a.base_separation),
                    arch_id: a.arch_id,
                    arch_age_states: a.age_states,
                    arch_age_travel: a.age_travel,
                    arch_rise: a.rise.is_finite().then_some(a.rise),
                    arch_span: a.span.is_finite().then_some(a.span),
                    free_area: a.free_area.is_finite().then_some(a.free_area),
                    free_height: a.free_height.is_finite().then_some(a.free_height),
                    held_open: a.held_open,
                });
            }
        }
    }
    w.csv("series.csv", &rows);

    // 5. PDF of N_A with the fitted tails.
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for (e, r) in ensembles.iter().zip(&results.widths) {
        let points = e.avalanche_pdf();
        let n = e.pooled_avalanche_sizes().len();
        let x_max = points.iter().map(|p| p.hi).fold(0.0, f64::max);
        rows.extend(pdf_rows(e.width, &points));
        curves.push(pdf::PdfCurve {
            line: as_line(ensembles, e),
            label: label_of(ensembles, e),
            points: points.iter().map(|p| (p.x, p.density)).collect(),
            fit: tail_curve(r, n, x_max),
        });
    }
    w.png("avalanche_pdf.png", |p| {
        pdf::pdf_loglog(
            p,
            "Avalanche sizes (lines: power-law tails)",
            "N_A",
            &curves,
        )
    });
    w.csv("avalanche_pdf.csv", &rows);
}

/// The survival function `P(T >= t)` of waiting times at each distinct `t`, with the
/// fitted exponential and power law's (both fitted from `t = 1`).
fn survival_rows(width: f64, wa: &WaitingAnalysis) -> Vec<SurvivalRow> {
    let mut times: Vec<u32> = wa.times.clone();
    times.sort_unstable();
    let n = times.len();
    let mut rows = Vec::new();
    let mut i = 0;
    while i < n {
        let t = times[i];
        let survival = (n - i) as f64 / n as f64;
        let (exponential, power_law) = match &wa.comparison {
            Some(c) => {
                let tf = f64::from(t);
                let z0 =
                    crate::analysis::avalanches::powerlaw::hurwitz_zeta(c.power_law_alpha, c.x_min);
                (
                    Some((-c.exponential_lambda * (tf - c.x_min)).exp()),
                    Some(
                        crate::analysis::avalanches::powerlaw::hurwitz_zeta(c.power_law_alpha, tf)
                            / z0,
                    ),
                )
            }
            None => (None, None),
        };
        rows.push(SurvivalRow {
            width,
            t: f64::from(t),
            survival,
            exponential,
            power_law,
        });
        while i < n && times[i] == t {
            i += 1;
        }
    }
    rows
}

/// Waiting times above <N_A> and above 50: survival functions with both fitted forms
/// (PNG), the binned PDF and the survival function (CSV).
fn draw_waiting(ensembles: &[Ensemble], results: &Results, w: &mut Writer) {
    for (name, above_50) in [("waiting_above_mean", false), ("waiting_above_50", true)] {
        let mut curves = Vec::new();
        let mut pdf = Vec::new();
        let mut survival = Vec::new();
        let analyses: Vec<WaitingAnalysis> =
            ensembles.iter().map(|e| e.waiting(above_50)).collect();
        for ((e, r), wa) in ensembles.iter().zip(&results.widths).zip(&analyses) {
            pdf.extend(pdf_rows(e.width, &wa.pdf(1.0)));
            let rows = survival_rows(e.width, wa);
            let res = if above_50 {
                &r.waiting_above_50
            } else {
                &r.waiting_above_mean
            };
            let fitted = |pick: fn(&SurvivalRow) -> Option<f64>| {
                let v: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|row| pick(row).map(|s| (row.t, s)))
                    .collect();
                (v.len() >= 2).then_some(v)
            };
            curves.push(SurvivalCurve {
                label: format!(
                    "{} (N_A > {:.1}): {} times, {}",
                    label_of(ensembles, e),
                    res.threshold,
                    res.count,
                    verdict(res)
                ),
                points: rows.iter().map(|row| (row.t, row.survival)).collect(),
                exponential: fitted(|row| row.exponential),
                power_law: fitted(|row| row.power_law),
            });
            survival.extend(rows);
        }
        let title = if above_50 {
            "Waiting times between avalanches with N_A > 50".to_string()
        } else {
            "Waiting times between avalanches with N_A > <N_A>".to_string()
        };
        w.png(&format!("{name}.png"), |p| {
            plot::survival::survival(p, &title, "waiting time t (steps)", &curves)
        });
        draw_waiting_pdfs(ensembles, results, &analyses, above_50, name, &title, w);
        w.csv(&format!("{name}_pdf.csv"), &pdf);
        w.csv(&format!("{name}_survival.csv"), &survival);
    }
}

/// The PDF of the waits as the study draws it, on log-log axes (log bins; a power law is a
/// line) and on lin-log axes (bins of a few steps; an exponential is a line), each width,
/// with the two forms fitted with the run's window taken into account. The histogram holds
/// the complete waits, which a run's end thins at long times: the fitted forms lie above
/// it there by as much as the window hides.
fn draw_waiting_pdfs(
    ensembles: &[Ensemble],
    results: &Results,
    analyses: &[WaitingAnalysis],
    above_50: bool,
    name: &str,
    title: &str,
    w: &mut Writer,
) {
    let mut log_curves = Vec::new();
    let mut lin_curves = Vec::new();
    for ((e, r), wa) in ensembles.iter().zip(&results.widths).zip(analyses) {
        let times: Vec<f64> = wa.times.iter().map(|&t| f64::from(t)).collect();
        let longest = times.iter().copied().fold(0.0, f64::max);
        let c = wa.comparison.as_ref();
        let power_law = c.map(|c| pdf::PowerLawTail {
            alpha: c.power_law_alpha,
            alpha_err: f64::NAN,
            x_min: 1.0,
            x_max: longest.max(2.0),
            density_at_x_min: 1.0
                / crate::analysis::avalanches::powerlaw::hurwitz_zeta(c.power_law_alpha, 1.0),
        });
        let exponential = c.map(|c| pdf::ExponentialFit {
            mean: 1.0 / c.exponential_lambda,
            mean_err: f64::NAN,
            x_min: 1.0,
            x_max: longest.max(2.0),
            density_at_x_min: -(-c.exponential_lambda).exp_m1(),
        });
        let label = format!(
            "{} ({} waits, {})",
            label_of(ensembles, e),
            wa.count,
            verdict(if above_50 {
                &r.waiting_above_50
            } else {
                &r.waiting_above_mean
            },)
        );
        log_curves.push(pdf::PdfCurve {
            label: label.clone(),
            points: crate::analysis::avalanches::sizes::log_binned_pmf(&wa.times, 5)
                .iter()
                .map(|p| (p.x, p.density))
                .collect(),
            fit: power_law,
            line: false,
        });
        // Bins of a twentieth of the longest wait, at least a step.
        let bin = (longest / 20.0).ceil().max(1.0);
        lin_curves.push(pdf::WaitingCurve {
            label,
            as_rate: false,
            points: crate::analysis::avalanches::sizes::linear_binned_pdf(&times, bin)
                .iter()
                .map(|p| (p.x, p.density))
                .collect(),
            exponential,
            power_law,
        });
    }
    w.png(&format!("{name}_pdf_loglog.png"), |p| {
        pdf::pdf_loglog(
            p,
            &format!("{title} (line: power law fitted with the window)"),
            "waiting time t (steps)",
            &log_curves,
        )
    });
    w.png(&format!("{name}_pdf_linlog.png"), |p| {
        pdf::pdf_semilog(
            p,
            &format!("{title} (lines: fits with the window)"),
            "waiting time t (steps)",
            &lin_curves,
        )
    });
}

/// Arches: size and free space over N_A against step, the PDFs of sizes and lifetimes,
/// and the table of every arch's life.
fn draw_arches(ensembles: &[Ensemble], w: &mut Writer) {
    for e in ensembles {
        draw_arch_series(ensembles, e, w);
    }
    draw_arch_sizes(ensembles, w);
    draw_arch_lifetimes(ensembles, w);
}

/// Arch size, free space above the tip and N_A against step, for the run of `e` with the
/// most arch states (it shows arches best).
fn draw_arch_series(ensembles: &[Ensemble], e: &Ensemble, w: &mut Writer) {
    let (tag, label) = (tag_of(ensembles, e), label_of(ensembles, e));
    let Some(r) = e
        .runs
        .iter()
        .max_by_key(|r| (r.arches.iter().flatten().count(), std::cmp::Reverse(r.seed)))
    else {
        return;
    };
    let arch_rows = r.arch_rows();
    if !arch_rows.iter().any(|a| a.size > 0) {
        return;
    }
    let panels = vec![
        Panel {
            label: format!("{label}, seed {}: arch size", r.seed),
            y_label: "arch size (discs)".into(),
            series: arch_rows
                .iter()
                .map(|a| (a.state as f64, a.size as f64))
                .collect(),
            log_y: false,
        },
        Panel {
            label: "free space above the tip: area".into(),
            y_label: "area (d_g^2)".into(),
            series: arch_rows
                .iter()
                .map(|a| (a.state as f64, a.free_area))
                .collect(),
            log_y: false,
        },
        Panel {
            label: "free space above the tip: height".into(),
            y_label: "height (d_g)".into(),
            series: arch_rows
                .iter()
                .map(|a| (a.state as f64, a.free_height))
                .collect(),
            log_y: false,
        },
        avalanche_panel("avalanche size".into(), r),
    ];
    w.png(&format!("arch_series_{tag}.png"), |p| {
        plot::series::time_series(p, &format!("Arches above the tip, {label}"), &panels)
    });
}

/// The PDF of arch sizes over the states with an arch, every width on one plot.
fn draw_arch_sizes(ensembles: &[Ensemble], w: &mut Writer) {
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for e in ensembles {
        let sizes: Vec<f64> = e
            .runs
            .iter()
            .flat_map(|r| r.arches.iter().flatten().map(|a| a.size as f64))
            .collect();
        if sizes.is_empty() {
            continue;
        }
        let points = crate::analysis::avalanches::sizes::linear_binned_pdf(&sizes, 1.0);
        rows.extend(pdf_rows(e.width, &points));
        curves.push(pdf::WaitingCurve {
            as_rate: false,
            label: format!(
                "{} ({} states with an arch)",
                label_of(ensembles, e),
                sizes.len()
            ),
            points: points.iter().map(|p| (p.x, p.density)).collect(),
            exponential: None,
            power_law: None,
        });
    }
    if !curves.is_empty() {
        w.png("arch_size_pdf.png", |p| {
            pdf::pdf_semilog(p, "Arch sizes", "arch size (discs)", &curves)
        });
        w.csv("arch_size_pdf.csv", &rows);
    }
}

/// Every arch's life as a table row, and the PDF of the broken arches' lifetimes.
fn draw_arch_lifetimes(ensembles: &[Ensemble], w: &mut Writer) {
    use crate::analysis::arches::life::ArchEnd;
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    let mut lives = Vec::new();
    for e in ensembles {
        let mut broken = Vec::new();
        for r in &e.runs {
            for l in &r.history.lives {
                let (step, size, moved) = match l.end {
                    ArchEnd::Broken {
                        step,
                        avalanche_size,
                        members_moved,
                        ..
                    } => (Some(step), Some(avalanche_size), Some(members_moved)),
                    _ => (None, None, None),
                };
                let end = match l.end {
                    ArchEnd::Broken { fully: true, .. } => "collapsed fully",
                    ArchEnd::Broken { fully: false, .. } => "collapsed in part",
                    ArchEnd::GaveWay { .. } => "gave way",
                    ArchEnd::Standing => "standing at the end",
                    ArchEnd::Unobserved { .. } => "lost from view",
                };
                if step.is_some() {
                    broken.push(l.lifetime() as f64);
                }
                lives.push(LifeRow {
                    width: e.width,
                    seed: r.seed,
                    arch_id: l.id,
                    formed: l.formed,
                    last: l.last,
                    lifetime: l.lifetime(),
                    tip_travel: l.tip_travel,
                    size_formed: l.size_formed,
                    size_max: l.size_max,
                    size_last: l.size_last,
                    end,
                    broken_at_step: step,
                    avalanche_size: size,
                    members_moved: moved,
                });
            }
        }
        if broken.is_empty() {
            continue;
        }
        let unbroken = e.runs.iter().map(|r| r.history.lives.len()).sum::<usize>() - broken.len();
        let points = crate::analysis::avalanches::sizes::log_binned_pdf(&broken, 5);
        rows.extend(pdf_rows(e.width, &points));
        curves.push(pdf::PdfCurve {
            line: as_line(ensembles, e),
            label: format!(
                "{} ({} arches collapsed, {unbroken} not)",
                label_of(ensembles, e),
                broken.len()
            ),
            points: points.iter().map(|p| (p.x, p.density)).collect(),
            fit: None,
        });
    }
    if !curves.is_empty() {
        w.png("arch_lifetime_pdf.png", |p| {
            pdf::pdf_loglog(
                p,
                "Lifetimes of the collapsed arches",
                "lifetime (rest states)",
                &curves,
            )
        });
        w.csv("arch_lifetime_pdf.csv", &rows);
    }
    if !lives.is_empty() {
        w.csv("arch_lives.csv", &lives);
    }
}
