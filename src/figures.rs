//! `intruder figures`: from recorded runs to the study's figures, the numbers behind them
//! (CSV), `results.ron` and a text summary. Finds the finished runs under the given folders,
//! groups them by intruder width, analyses each group ([`crate::analysis::ensemble`]) and
//! draws ([`crate::plot`]). Reads run folders only, never the engine.

use crate::analysis::avalanche::PdfPoint;
use crate::analysis::displacement::ProfilePoint;
use crate::analysis::ensemble::{AnalysisOptions, Ensemble, Results, WidthResults, PROFILE_Y};
use crate::plot::{self, map::MapData, pdf, profile::ProfileCurve, series::Panel};
use crate::record::{files, write_atomic, RecordedRun};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why `figures` could not do its work at all (single bad runs are reported, not fatal).
#[derive(Debug, thiserror::Error)]
pub enum FiguresError {
    /// No finished run under the given folders.
    #[error("no finished run (a folder with {}) under {}", files::RUN, .0)]
    NoRuns(String),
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
    /// Over a sweep: where each fitted quantity steps along the swept field.
    pub change_points: Vec<crate::sweep::ChangePoint>,
}

/// Finished run folders under `roots` (a root may itself be a run), sorted.
pub fn find_runs(roots: &[PathBuf]) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>, depth: usize) {
        if dir.join(files::RUN).is_file() {
            out.push(dir.to_owned());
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
    let mut out = Vec::new();
    for r in roots {
        walk(r, &mut out, 6);
    }
    out.sort();
    out.dedup();
    out
}

fn bar(show: bool, len: u64) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("analysing [{bar:40}] {pos}/{len} runs  {msg}  eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b
}

/// Width key that sorts and compares exactly (the scene's `D` in thousandths of `d_g`).
fn width_key(d: f64) -> i64 {
    (d * 1000.0).round() as i64
}

/// Label of a width in legends and file names: "10", "2.5".
fn width_label(d: f64) -> String {
    let s = format!("{d:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Reads, groups and analyses the runs under `roots`, writing everything into `out`.
pub fn figures(
    roots: &[PathBuf],
    out: &Path,
    options: AnalysisOptions,
    progress: bool,
) -> Result<FiguresReport, FiguresError> {
    let runs = find_runs(roots);
    if runs.is_empty() {
        return Err(FiguresError::NoRuns(
            roots
                .iter()
                .map(|r| r.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    // Grouped by width, then by scene name: the four widths of the study, or the points of
    // a sweep over any other field (same width, one scene per value).
    let mut ensembles: BTreeMap<(i64, String), Ensemble> = BTreeMap::new();
    let mut skipped = Vec::new();
    let b = bar(progress, runs.len() as u64);
    for dir in &runs {
        b.set_message(dir.display().to_string());
        let run = match RecordedRun::load(dir) {
            Ok(r) => r,
            Err(e) => {
                skipped.push(e.to_string());
                b.inc(1);
                continue;
            }
        };
        let key = (
            width_key(run.info.scene.intruder.width),
            run.info.scene.name.clone(),
        );
        let result = match ensembles.get_mut(&key) {
            Some(e) => e.add_run(&run),
            None => Ensemble::new(&run, options).and_then(|mut e| {
                e.add_run(&run)?;
                ensembles.insert(key, e);
                Ok(())
            }),
        };
        if let Err(e) = result {
            skipped.push(e.to_string());
        }
        b.inc(1);
    }
    b.finish_and_clear();
    if ensembles.is_empty() {
        return Err(FiguresError::NoRuns(format!(
            "{} (every run found was unreadable)",
            roots
                .iter()
                .map(|r| r.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| FiguresError::Write(format!("{}: {e}", out.display())))?;
    let ensembles: Vec<Ensemble> = ensembles.into_values().collect();
    let mut writer = Writer {
        out: out.to_owned(),
        written: Vec::new(),
        problems: Vec::new(),
    };
    let results = Results {
        widths: ensembles.iter().map(|e| e.results()).collect(),
    };
    draw_all(&ensembles, &results, &mut writer);
    writer.results(&results);
    let mut change_points = Vec::new();
    for root in roots {
        if let Ok(text) = std::fs::read_to_string(root.join(crate::sweep::SWEEP_FILE)) {
            match ron::from_str::<crate::sweep::Sweep>(&text) {
                Ok(sweep) => match crate::sweep::summary_figures(&sweep, &results, out) {
                    Ok(summary) => {
                        writer.written.extend(summary.written);
                        if !summary.change_points.is_empty() {
                            writer.csv("sweep_change_points.csv", &summary.change_points);
                        }
                        change_points.extend(summary.change_points);
                    }
                    Err(e) => writer.problems.push(e),
                },
                Err(e) => writer.problems.push(format!(
                    "{}: not a sweep description: {e}",
                    root.join(crate::sweep::SWEEP_FILE).display()
                )),
            }
        }
    }
    if !writer.problems.is_empty() {
        return Err(FiguresError::Write(writer.problems.join("\n")));
    }
    Ok(FiguresReport {
        results,
        written: writer.written,
        skipped,
        change_points,
    })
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

    /// `results.ron` in its documented shape: `Results(widths: [Width(D: .., gamma_0:
    /// (value: .., error: ..), ..)])`, the outer structs named, the inner ones bare.
    fn results(&mut self, results: &Results) {
        let path = self.path("results.ron");
        let text = match ron::ser::to_string_pretty(
            results,
            ron::ser::PrettyConfig::default().struct_names(true),
        ) {
            Ok(t) => ["Estimate(", "TailResult(", "WaitingResult(", "ArchResults("]
                .iter()
                .fold(t, |t, name| t.replace(name, "(")),
            Err(e) => {
                self.problems.push(format!("{}: {e}", path.display()));
                return;
            }
        };
        match write_atomic(&path, |w| std::io::Write::write_all(w, text.as_bytes())) {
            Ok(()) => self.written.push(path),
            Err(e) => self.problems.push(e.to_string()),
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
        .filter(|o| width_key(o.width) == width_key(e.width))
        .count()
        > 1;
    if shared {
        e.scene_name.clone()
    } else {
        format!("D = {}", width_label(e.width))
    }
}

/// File-name tag of an ensemble: its width, and its scene name when the width is shared.
fn tag_of(ensembles: &[Ensemble], e: &Ensemble) -> String {
    let d = width_label(e.width);
    if ensembles
        .iter()
        .filter(|o| width_key(o.width) == width_key(e.width))
        .count()
        > 1
    {
        format!("D{d}-{}", e.scene_name)
    } else {
        format!("D{d}")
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

fn draw_all(ensembles: &[Ensemble], results: &Results, w: &mut Writer) {
    // 1. Maps of the mean vertical displacement, one per width.
    for e in ensembles {
        let g = &e.grid;
        let ext = g.extent();
        let map = MapData {
            x_edges: (0..=g.nx())
                .map(|i| ext.x_min + i as f64 * g.bin())
                .collect(),
            y_edges: (0..=g.ny())
                .map(|i| ext.y_min + i as f64 * g.bin())
                .collect(),
            values: (0..g.ny())
                .flat_map(|iy| (0..g.nx()).map(move |ix| (ix, iy)))
                .map(|(ix, iy)| g.mean(ix, iy))
                .collect(),
        };
        let d = width_label(e.width);
        let tag = tag_of(ensembles, e);
        let title = format!(
            "Mean vertical displacement, {} ({} run{})",
            if tag.contains('-') {
                e.scene_name.clone()
            } else {
                format!("D = {d} d_g")
            },
            e.runs.len(),
            if e.runs.len() == 1 { "" } else { "s" }
        );
        w.png(&format!("displacement_map_{tag}.png"), |p| {
            plot::map::displacement_map(p, &map, &title, e.width)
        });
        w.csv(&format!("displacement_map_{tag}.csv"), &g.records());
    }

    // 2. Profiles along y = 3 and x = 0 with the fitted model.
    let fits: Vec<_> = ensembles.iter().map(|e| e.kinematic_fit()).collect();
    for (vertical, name, x_label) in [
        (false, "profile_y3", "x (d_g)"),
        (true, "profile_x0", "y (d_g)"),
    ] {
        let mut curves = Vec::new();
        let mut rows = Vec::new();
        for (e, fit) in ensembles.iter().zip(&fits) {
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
                    let v = crate::analysis::kinematic_fit::model(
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

    // 3. gamma_0 and D_p against D.
    if results.widths.len() >= 2 {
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
            plot::scatter::parameter_vs_width(p, "Kinematic model: amplitude", "γ₀ (d_g)", &g)
        });
        w.png("Dp_vs_D.png", |p| {
            plot::scatter::parameter_vs_width(
                p,
                "Kinematic model: diffusion length",
                "D_p (d_g)",
                &dp,
            )
        });
    }

    // 4. N_A against step (the first run of each width) and the table of every run.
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

    // 6. Waiting-time PDFs above <N_A> and above 50.
    for (name, above_50) in [("waiting_above_mean", false), ("waiting_above_50", true)] {
        let mut curves = Vec::new();
        let mut rows = Vec::new();
        for (e, r) in ensembles.iter().zip(&results.widths) {
            let wa = e.waiting(above_50);
            let points = wa.pdf(1.0);
            rows.extend(pdf_rows(e.width, &points));
            let res = if above_50 {
                &r.waiting_above_50
            } else {
                &r.waiting_above_mean
            };
            let x_max = points.iter().map(|p| p.hi).fold(0.0, f64::max);
            let (exponential, power_law) = match &wa.comparison {
                Some(c) if x_max > c.x_min => {
                    let n_frac = c.n_tail as f64 / wa.count.max(1) as f64;
                    let lambda = c.exponential_lambda;
                    (
                        Some(pdf::ExponentialFit {
                            mean: 1.0 / lambda,
                            mean_err: f64::NAN,
                            x_min: c.x_min,
                            x_max,
                            density_at_x_min: n_frac * (1.0 - (-lambda).exp()),
                        }),
                        Some(pdf::PowerLawTail {
                            alpha: c.power_law_alpha,
                            alpha_err: f64::NAN,
                            x_min: c.x_min,
                            x_max,
                            // Discrete power law: p(x) = x^-alpha / zeta(alpha, x_min).
                            density_at_x_min: n_frac * c.x_min.powf(-c.power_law_alpha)
                                / crate::analysis::powerlaw::hurwitz_zeta(
                                    c.power_law_alpha,
                                    c.x_min,
                                ),
                        }),
                    )
                }
                _ => (None, None),
            };
            curves.push(pdf::WaitingCurve {
                label: format!(
                    "D = {} (N_A > {:.0}, {} times, {})",
                    width_label(e.width),
                    res.threshold,
                    res.count,
                    res.preferred.replace('_', " ")
                ),
                points: points.iter().map(|p| (p.x, p.density)).collect(),
                exponential,
                power_law,
            });
        }
        let title = if above_50 {
            "Waiting times between avalanches with N_A > 50".to_string()
        } else {
            "Waiting times between avalanches with N_A > <N_A>".to_string()
        };
        w.png(&format!("{name}_pdf.png"), |p| {
            pdf::pdf_semilog(p, &title, "waiting time (steps)", &curves)
        });
        w.csv(&format!("{name}_pdf.csv"), &rows);
    }

    // 7. Arches: size over N_A against step, and the PDF of sizes.
    let mut size_curves = Vec::new();
    let mut rows = Vec::new();
    for e in ensembles {
        let tag = tag_of(ensembles, e);
        let label = label_of(ensembles, e);
        if let Some(r) = e.runs.first() {
            let arch_rows = r.arch_rows();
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
                avalanche_panel("avalanche size".into(), r),
            ];
            if arch_rows.iter().any(|a| a.size > 0) {
                w.png(&format!("arch_series_{tag}.png"), |p| {
                    plot::series::time_series(p, &format!("Arches above the tip, {label}"), &panels)
                });
            }
        }
        let sizes: Vec<f64> = e
            .runs
            .iter()
            .flat_map(|r| r.arches.iter().flatten().map(|a| a.size as f64))
            .collect();
        if !sizes.is_empty() {
            let points = crate::analysis::avalanche::linear_binned_pdf(&sizes, 1.0);
            rows.extend(pdf_rows(e.width, &points));
            size_curves.push(pdf::WaitingCurve {
                label: format!("{label} ({} states with an arch)", sizes.len()),
                points: points.iter().map(|p| (p.x, p.density)).collect(),
                exponential: None,
                power_law: None,
            });
        }
    }
    if !size_curves.is_empty() {
        w.png("arch_size_pdf.png", |p| {
            pdf::pdf_semilog(p, "Arch sizes", "arch size (discs)", &size_curves)
        });
        w.csv("arch_size_pdf.csv", &rows);
    }
}

/// The text summary printed at the end of `figures`.
pub fn summary(results: &Results) -> String {
    let mut s = String::new();
    for r in &results.widths {
        let a = &r.arches;
        s.push_str(&format!(
            "D = {} d_g: {} run{}\n  kinematic model  gamma_0 = {:.3} ± {:.3} d_g, D_p = {:.3} ± {:.3} d_g\n  avalanches       tail alpha = {:.2} ± {:.2} (N_A >= {}, {} avalanches)\n  waiting times    above <N_A> = {:.1}: {} times, {} (LLR {:.2}, p = {:.3}); above 50: {} times, {} (LLR {:.2}, p = {:.3})\n  arches           {} states with an arch; size mode {}, range {}..{}; base separation {:.2} d_g; {} large avalanches (N_A > 100), {:.0}% at a collapse\n",
            width_label(r.width),
            r.runs,
            if r.runs == 1 { "" } else { "s" },
            r.gamma_0.value,
            r.gamma_0.error,
            r.d_p.value,
            r.d_p.error,
            r.avalanche_tail.alpha,
            r.avalanche_tail.error,
            r.avalanche_tail.x_min,
            r.avalanche_tail.n_tail,
            r.waiting_above_mean.threshold,
            r.waiting_above_mean.count,
            r.waiting_above_mean.preferred,
            r.waiting_above_mean.log_likelihood_ratio,
            r.waiting_above_mean.p_value,
            r.waiting_above_50.count,
            r.waiting_above_50.preferred,
            r.waiting_above_50.log_likelihood_ratio,
            r.waiting_above_50.p_value,
            a.states_with_arch,
            a.size_mode,
            a.size_min,
            a.size_max,
            a.base_separation_mean,
            a.large_avalanches,
            100.0 * a.large_avalanches_at_collapse,
        ));
    }
    s
}
