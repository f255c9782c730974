//! Ensembles against a reference ensemble made elsewhere: another engine (the DEM
//! yardstick), stiffer contacts, other defaults. Unlike the ladder's rungs, which share
//! packings and are paired seed by seed, these ensembles are judged as ensembles: each
//! error is set against the reference's noise floor (the same errors between halves of its
//! seeds), and every quantity is reported with its error over runs.

use super::metrics;
use super::{AccuracyError, AccuracyReport, Rung, RungReport};
use crate::analysis::results::ForceResults;
use crate::analysis::results::{
    AvalancheArchEnds, FitRegion, Measured, OverRuns, RegionFit, StructureResults, WidthResults,
};
use crate::output::atomic::write_atomic;
use crate::output::run_folder::RecordedRun;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One ensemble of a comparison: its runs' quantities, cost and rest.
#[derive(Debug, Clone)]
pub struct Compared {
    /// The ensemble's folder as given.
    pub dir: PathBuf,
    /// What made the runs: `rapier2d <version>` or the source a run folder names.
    pub engine: String,
    /// Every quantity of the ensemble with its error over runs.
    pub results: WidthResults,
    /// Median wall time of a whole run (packing and withdrawal), s.
    pub median_run_wall_time: f64,
    /// The ensemble as a rung: cost, rest and its errors against the reference.
    pub report: RungReport,
}

/// A comparison: the reference first, then each candidate.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The reference, then the candidates, in the order given.
    pub ensembles: Vec<Compared>,
    /// The same as an accuracy report (for the table and `speed_vs_error.png`).
    pub report: AccuracyReport,
}

/// Every finished run under `dir`, read back (refused when there is none).
fn load_runs(dir: &Path) -> Result<Vec<RecordedRun>, AccuracyError> {
    let found = crate::figures::find_runs(&[dir.to_path_buf()]);
    if found.is_empty() {
        return Err(AccuracyError::NoRunIn(dir.to_path_buf()));
    }
    found
        .iter()
        .map(|d| RecordedRun::load(d).map_err(AccuracyError::from))
        .collect()
}

/// Where an ensemble's packings came from, seen from their state 0 against the reference's
/// run of the same seed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PackingOrigin {
    /// State 0 is the reference's, bit for bit, for every seed.
    Shared,
    /// State 0 is the reference's with 99% of the discs moved by less than a small disc's
    /// radius for every seed: the same packings relaxed under another contact law. The
    /// median and the 99th percentile of the displacements, `d_g`.
    Relaxed { median: f32, p99: f32 },
    /// Some seed's state 0 is not the reference's.
    Own,
}

impl PackingOrigin {
    fn of(runs: &[RecordedRun], reference: &[RecordedRun]) -> Self {
        let mut moved = Vec::new();
        for run in runs {
            let Some(same_seed) = reference
                .iter()
                .find(|r| r.info.scene.seed == run.info.scene.seed)
            else {
                return PackingOrigin::Own;
            };
            let (a, b) = (&run.positions[0], &same_seed.positions[0]);
            if a.len() != b.len() || run.radii != same_seed.radii {
                return PackingOrigin::Own;
            }
            moved.extend(
                a.iter()
                    .zip(b)
                    .map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()),
            );
        }
        moved.sort_by(f32::total_cmp);
        let at = |q: f64| moved[((moved.len() - 1) as f64 * q).round() as usize];
        let radius = (runs[0].info.scene.discs.small_diameter / 2.0) as f32;
        if moved.is_empty() || at(1.0) == 0.0 {
            PackingOrigin::Shared
        } else if at(0.99) < radius {
            PackingOrigin::Relaxed {
                median: at(0.5),
                p99: at(0.99),
            }
        } else {
            PackingOrigin::Own
        }
    }

    fn describe(self) -> String {
        match self {
            PackingOrigin::Shared => "the reference's packings, seed by seed".into(),
            PackingOrigin::Relaxed { median, p99 } => format!(
                "the reference's packings, seed by seed, each relaxed under the other contact \
                 law (state 0's discs moved by a median {median:.3} d_g, 99% of them by less \
                 than {p99:.3})"
            ),
            PackingOrigin::Own => "its own packings (the differences include the deposit's)".into(),
        }
    }
}

/// What made a run, for the table.
fn engine(run: &RecordedRun) -> String {
    if run.info.source.is_simulation() {
        format!("rapier2d {}", run.info.rapier2d_version)
    } else {
        let text = ron::to_string(&run.info.source).unwrap_or_default();
        text.split('(').next().unwrap_or("other").to_string()
    }
}

/// The settings of the reference, for the notes under the table: a rapier run's solver,
/// or another code's contact model, time step and rule of rest.
fn describe_reference(run: &RecordedRun) -> String {
    use crate::output::run_record::Source;
    match &run.info.source {
        Source::Dem {
            engine,
            version,
            settings: s,
        } => format!(
            "{engine} {version}, {}, dt {:.3} µs against a contact time of {:.3} ms, rest below \
             {} d_g/s for {:.2} ms",
            s.contact_model,
            s.dt * 1e6,
            s.contact_time * 1e3,
            s.sleep_velocity,
            s.sleep_time * 1e3
        ),
        Source::ContactDynamics { settings: s } => format!(
            "contact dynamics, Moreau-Jean theta {} with NSGS, dt {:.3} µs, tolerance {:e} \
             (at most {} sweeps), rest below {} d_g/s for {:.2} ms",
            s.theta,
            s.dt * 1e6,
            s.tolerance,
            s.max_iterations,
            s.sleep_velocity,
            s.sleep_time * 1e3
        ),
        Source::Experiment { tracks, .. } => format!("an experiment's tracks ({tracks})"),
        Source::Simulation => super::table::describe_solver(&run.info.scene.solver),
    }
}

/// The names of the ensembles in the table: the last two components of each folder, or as
/// many more as it takes to tell every folder from the others.
fn short_names(dirs: &[&Path]) -> Vec<String> {
    let tail = |dir: &Path, n: usize| {
        let parts: Vec<String> = dir
            .components()
            .rev()
            .take(n)
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        parts.into_iter().rev().collect::<Vec<_>>().join("/")
    };
    let deepest = dirs
        .iter()
        .map(|d| d.components().count())
        .max()
        .unwrap_or(0);
    let mut n = 2;
    loop {
        let names: Vec<String> = dirs.iter().map(|d| tail(d, n)).collect();
        let unique = names
            .iter()
            .enumerate()
            .all(|(i, a)| names[..i].iter().all(|b| b != a));
        if unique || n >= deepest {
            return names;
        }
        n += 1;
    }
}

/// Compares every ensemble of `candidates` with the ensemble `reference` (each a folder of
/// finished runs of one geometry, read recursively), and writes `compare.csv`,
/// `quantities.csv` and `speed_vs_error.png` into `out`.
pub fn compare(
    reference: &Path,
    candidates: &[PathBuf],
    out: &Path,
) -> Result<Comparison, AccuracyError> {
    let started = Instant::now();
    let reference_runs = load_runs(reference)?;
    let floor = metrics::noise_floor(&reference_runs)?;
    let reference_ensemble = metrics::ensemble(&reference_runs.iter().collect::<Vec<_>>())?;
    let dirs: Vec<&Path> = std::iter::once(reference)
        .chain(candidates.iter().map(PathBuf::as_path))
        .collect();
    let names = short_names(&dirs);
    let mut ensembles = Vec::new();
    let mut origins = Vec::new();
    for (k, (dir, name)) in dirs.into_iter().zip(names).enumerate() {
        // The reference's runs and ensemble are the ones already made; a candidate's are
        // loaded and dropped in turn.
        let (loaded, built);
        let (runs, e) = if k == 0 {
            (&reference_runs, &reference_ensemble)
        } else {
            loaded = load_runs(dir)?;
            built = metrics::ensemble(&loaded.iter().collect::<Vec<_>>())?;
            origins.push(format!(
                "{name}: {}",
                PackingOrigin::of(&loaded, &reference_runs).describe()
            ));
            (&loaded, &built)
        };
        if e.width != reference_ensemble.width {
            return Err(AccuracyError::OtherGeometry {
                dir: dir.to_path_buf(),
                width: e.width,
                reference_width: reference_ensemble.width,
            });
        }
        let errors = metrics::errors(e, &reference_ensemble);
        let rung = Rung {
            name,
            solver: runs[0].info.scene.solver.clone(),
        };
        let walls: Vec<f64> = runs
            .iter()
            .map(|r| r.info.totals.packing_wall_time + r.info.totals.withdrawal_wall_time)
            .collect();
        ensembles.push(Compared {
            dir: dir.to_path_buf(),
            engine: engine(&runs[0]),
            results: e.results(),
            median_run_wall_time: crate::analysis::median(walls).unwrap_or(f64::NAN),
            report: metrics::summarise(&rung, runs, errors),
        });
    }
    let report = AccuracyReport {
        rungs: ensembles.iter().map(|c| c.report.clone()).collect(),
        noise_floor: floor,
        seeds: reference_runs.len(),
        steps: reference_runs[0].info.states.saturating_sub(1),
        wall_time: started.elapsed().as_secs_f64(),
        packings: origins.join("; "),
        reference: describe_reference(&reference_runs[0]),
    };
    std::fs::create_dir_all(out).map_err(|e| AccuracyError::Folder {
        dir: out.to_path_buf(),
        reason: e.to_string(),
    })?;
    let comparison = Comparison { ensembles, report };
    write_atomic(&out.join("compare.csv"), |w| {
        std::io::Write::write_all(w, super::table_csv(&comparison.report).as_bytes())
    })?;
    write_atomic(&out.join("quantities.csv"), |w| {
        std::io::Write::write_all(w, quantities_csv(&comparison).as_bytes())
    })?;
    super::speed_vs_error(&out.join("speed_vs_error.png"), &comparison.report)?;
    Ok(comparison)
}

/// A value with its error over runs, as the table writes it.
fn pm(value: f64, error: f64, decimals: usize) -> String {
    if value.is_nan() {
        "-".into()
    } else if error.is_nan() {
        format!("{value:.decimals$}")
    } else {
        format!("{value:.decimals$} ± {error:.decimals$}")
    }
}

/// The difference of a quantity between ensemble `e` and the reference in units of their
/// errors over runs combined, `(a - b) / sqrt(sa^2 + sb^2)`: beyond about 2 the two differ
/// by more than their packings explain. `-` for the reference itself.
fn z(e: &Compared, c: &Comparison, q: impl Fn(&WidthResults) -> (f64, f64)) -> String {
    let reference = &c.ensembles[0];
    if std::ptr::eq(e, reference) {
        return "-".into();
    }
    let ((a, sa), (b, sb)) = (q(&e.results), q(&reference.results));
    let v = (a - b) / (sa * sa + sb * sb).sqrt();
    if v.is_finite() {
        format!("{v:+.1}")
    } else {
        "-".into()
    }
}

/// A force quantity of an ensemble, or `-` for one without forces (imported films, runs
/// made before forces were recorded).
fn forces(e: &Compared, q: impl Fn(&ForceResults) -> String) -> String {
    e.results.forces.as_ref().map_or_else(|| "-".into(), q)
}

/// The fit of `region` of an ensemble, one parameter with its error over runs.
fn region(e: &Compared, region: FitRegion, q: impl Fn(&RegionFit) -> Measured) -> String {
    match e.results.fits.iter().find(|f| f.region == region) {
        Some(f) => pm(q(f).value, q(f).error, 2),
        None => "-".into(),
    }
}

/// The share of the large avalanches that end an arch, with its error, "of" their count.
fn ending_arches(a: &AvalancheArchEnds) -> String {
    format!(
        "{} of {}",
        pm(a.ending_an_arch.value, a.ending_an_arch.error, 2),
        a.avalanches
    )
}

/// A structure quantity of state 0 (`initial`) or of the last state, with its error over
/// runs, or `-` where the ensemble's structure was not measured.
fn structure(
    e: &Compared,
    initial: bool,
    q: impl Fn(&StructureResults) -> &OverRuns,
    decimals: usize,
) -> String {
    match &e.results.packing {
        Some(p) => {
            let v = q(if initial { &p.initial } else { &p.last });
            pm(v.value, v.error, decimals)
        }
        None => "-".into(),
    }
}

/// A force quantity of a width's results with its error over runs, NaN without forces.
fn force_value(
    r: &WidthResults,
    q: impl Fn(&ForceResults) -> &crate::analysis::results::OverRuns,
) -> (f64, f64) {
    r.forces
        .as_ref()
        .map_or((f64::NAN, f64::NAN), |f| (q(f).value, q(f).error))
}

/// The quantities of each ensemble, one row per quantity and one column per ensemble:
/// `(name, one cell per ensemble)`.
pub fn quantity_rows(c: &Comparison) -> Vec<(&'static str, Vec<String>)> {
    let cell = |f: &dyn Fn(&Compared) -> String| c.ensembles.iter().map(f).collect::<Vec<_>>();
    let mut rows = vec![
        ("engine", cell(&|e| e.engine.clone())),
        ("runs", cell(&|e| e.results.runs.to_string())),
        (
            "gamma_0 (d_g)",
            cell(&|e| pm(e.results.gamma_0.value, e.results.gamma_0.error, 2)),
        ),
        (
            "D_p (d_g)",
            cell(&|e| pm(e.results.d_p.value, e.results.d_p.error, 2)),
        ),
        (
            "tail exponent",
            cell(&|e| {
                pm(
                    e.results.avalanche_tail.alpha,
                    e.results.avalanche_tail.error,
                    2,
                )
            }),
        ),
    ];
    // The two parameters of the kinematic fit in each of its regions.
    let gamma_0: fn(&RegionFit) -> Measured = |f| f.gamma_0;
    let d_p: fn(&RegionFit) -> Measured = |f| f.d_p;
    for (name, fit_region, parameter) in [
        ("gamma_0, whole field (d_g)", FitRegion::Whole, gamma_0),
        ("gamma_0, profiles (d_g)", FitRegion::Profiles, gamma_0),
        ("gamma_0, band (d_g)", FitRegion::Band, gamma_0),
        ("D_p, whole field (d_g)", FitRegion::Whole, d_p),
        ("D_p, profiles (d_g)", FitRegion::Profiles, d_p),
        ("D_p, band (d_g)", FitRegion::Band, d_p),
    ] {
        rows.push((name, cell(&|e| region(e, fit_region, parameter))));
    }
    rows.extend([
        (
            "waits above <N_A>: verdict (p)",
            cell(&|e| {
                let w = &e.results.waiting_above_mean;
                format!("{} ({:.3})", w.verdict_in_words(), w.p_value)
            }),
        ),
        (
            "waits above 50: verdict (p)",
            cell(&|e| {
                let w = &e.results.waiting_above_50;
                format!("{} ({:.3})", w.verdict_in_words(), w.p_value)
            }),
        ),
        (
            "share of states with an arch",
            cell(&|e| {
                let s = &e.results.arches.share_of_states;
                pm(s.value, s.error, 3)
            }),
        ),
        (
            "N_A > 100 ending an arch",
            cell(&|e| ending_arches(&e.results.arches.above_100)),
        ),
        (
            "N_A > 50 ending an arch",
            cell(&|e| ending_arches(&e.results.arches.above_50)),
        ),
        (
            "arch size: median (mode, range)",
            cell(&|e| {
                let a = &e.results.arches;
                if a.arches == 0 {
                    "-".into()
                } else {
                    format!(
                        "{:.1} ({}, {}..{})",
                        a.size_median, a.size_mode, a.size_min, a.size_max
                    )
                }
            }),
        ),
        (
            "arches; lifetime median (states)",
            cell(&|e| {
                let a = &e.results.arches;
                format!(
                    "{}; {}",
                    a.arches,
                    pm(a.lifetime_median.value, a.lifetime_median.error, 1)
                )
            }),
        ),
        (
            "free space before N_A > 100: height (d_g), area (d_g^2)",
            cell(&|e| {
                let a = &e.results.arches.above_100;
                format!(
                    "{:.2}, {:.2}",
                    a.free_space_before_median, a.free_area_before_median
                )
            }),
        ),
        (
            "gamma_0: difference / sigma",
            cell(&|e| z(e, c, |r| (r.gamma_0.value, r.gamma_0.error))),
        ),
        (
            "D_p: difference / sigma",
            cell(&|e| z(e, c, |r| (r.d_p.value, r.d_p.error))),
        ),
        (
            "tail exponent: difference / sigma",
            cell(&|e| z(e, c, |r| (r.avalanche_tail.alpha, r.avalanche_tail.error))),
        ),
        (
            "arch share: difference / sigma",
            cell(&|e| {
                z(e, c, |r| {
                    let s = &r.arches.share_of_states;
                    (s.value, s.error)
                })
            }),
        ),
        (
            "tip load, mean (m_g g)",
            cell(&|e| forces(e, |f| pm(f.tip_load.value, f.tip_load.error, 1))),
        ),
        (
            "tip load fluctuation (std / mean)",
            cell(&|e| {
                forces(e, |f| {
                    pm(
                        f.tip_load_fluctuation.value,
                        f.tip_load_fluctuation.error,
                        2,
                    )
                })
            }),
        ),
        (
            "tip load before N_A > 100 (m_g g)",
            cell(&|e| {
                forces(e, |f| {
                    if f.large_avalanches == 0 {
                        return "none".into();
                    }
                    format!(
                        "{} of {}",
                        pm(
                            f.tip_load_before_large.value,
                            f.tip_load_before_large.error,
                            1
                        ),
                        f.large_avalanches
                    )
                })
            }),
        ),
        (
            "force decay beta of P(f/<f>)",
            cell(&|e| forces(e, |f| pm(f.force_decay.value, f.force_decay.error, 3))),
        ),
        (
            "K = sigma_xx / sigma_yy (bulk), state 0",
            cell(&|e| {
                forces(e, |f| match &f.janssen {
                    Some(j) => pm(j.k_direct.value, j.k_direct.error, 3),
                    None => "-".into(),
                })
            }),
        ),
        (
            "K = sigma_xx / sigma_yy (bulk), last state",
            cell(&|e| {
                forces(e, |f| match &f.janssen {
                    Some(j) => pm(j.k_direct_last.value, j.k_direct_last.error, 3),
                    None => "-".into(),
                })
            }),
        ),
        (
            "sliding share (at the Coulomb limit)",
            cell(&|e| {
                forces(e, |f| {
                    pm(f.at_coulomb_limit.value, f.at_coulomb_limit.error, 4)
                })
            }),
        ),
        (
            "coordination Z, state 0",
            cell(&|e| match &e.results.packing {
                Some(p) => pm(
                    p.initial.coordination.value,
                    p.initial.coordination.error,
                    3,
                ),
                None => "-".into(),
            }),
        ),
    ]);
    // The packing's structure at state 0 and at the last state.
    type Quantity = fn(&StructureResults) -> &OverRuns;
    let structure_rows: [(&'static str, bool, usize, Quantity); 6] = [
        ("packing fraction, state 0 (bulk)", true, 4, |s| {
            &s.packing_fraction
        }),
        ("Z without rattlers, state 0", true, 3, |s| {
            &s.coordination_without_rattlers
        }),
        ("rattlers, state 0", true, 4, |s| &s.rattlers),
        ("fabric anisotropy, state 0", true, 3, |s| {
            &s.fabric_anisotropy
        }),
        ("packing fraction, last state (bulk)", false, 4, |s| {
            &s.packing_fraction
        }),
        ("coordination Z, last state", false, 3, |s| &s.coordination),
    ];
    for (name, initial, decimals, quantity) in structure_rows {
        rows.push((name, cell(&|e| structure(e, initial, quantity, decimals))));
    }
    rows.extend([
        (
            "packing fraction: difference / sigma",
            cell(&|e| {
                z(e, c, |r| {
                    r.packing.as_ref().map_or((f64::NAN, f64::NAN), |p| {
                        (
                            p.initial.packing_fraction.value,
                            p.initial.packing_fraction.error,
                        )
                    })
                })
            }),
        ),
        (
            "balance residual / weight: median, p99",
            cell(&|e| {
                forces(e, |f| {
                    format!("{:.1e}, {:.1e}", f.balance.median, f.balance.p99)
                })
            }),
        ),
        (
            "force decay: difference / sigma",
            cell(&|e| z(e, c, |r| force_value(r, |f| &f.force_decay))),
        ),
        (
            "tip load: difference / sigma",
            cell(&|e| z(e, c, |r| force_value(r, |f| &f.tip_load))),
        ),
        (
            "largest overlap (d_g)",
            cell(&|e| format!("{:.4}", e.report.max_overlap)),
        ),
        (
            "mean overlap (d_g)",
            cell(&|e| format!("{:.5}", e.report.mean_overlap)),
        ),
        (
            "unsettled steps",
            cell(&|e| format!("{} of {}", e.report.unsettled_steps, e.report.steps)),
        ),
        (
            "substeps a step (median)",
            cell(&|e| format!("{}", e.report.median_substeps)),
        ),
        (
            "wall time a step (median, s)",
            cell(&|e| format!("{:.3}", e.report.median_step_wall_time)),
        ),
        (
            "wall time a run (median, s)",
            cell(&|e| format!("{:.1}", e.median_run_wall_time)),
        ),
    ]);
    rows
}

/// [`quantity_rows`] as CSV, the ensembles' folders as the header.
fn quantities_csv(c: &Comparison) -> String {
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut s = String::from("quantity");
    for e in &c.ensembles {
        s += ",";
        s += &quote(&e.dir.display().to_string());
    }
    s += "\n";
    for (name, cells) in quantity_rows(c) {
        s += &quote(name);
        for v in cells {
            s += ",";
            s += &quote(&v);
        }
        s += "\n";
    }
    s
}

/// The comparison as text: the quantities, one column per ensemble, then each ensemble's
/// errors against the reference beside the reference's noise floor.
pub fn comparison_text(c: &Comparison) -> String {
    let mut s = String::new();
    let width = 24;
    let _ = write!(s, "{:<32}", "");
    for (k, e) in c.ensembles.iter().enumerate() {
        let label = if k == 0 { "reference: " } else { "" };
        let _ = write!(s, " {:>width$}", format!("{label}{}", e.report.rung.name));
    }
    s += "\n";
    for (name, cells) in quantity_rows(c) {
        let _ = write!(s, "{name:<32}");
        for v in cells {
            let _ = write!(s, " {v:>width$}");
        }
        s += "\n";
    }
    s += "\nerrors against the reference (noise floor: the same errors between halves of its seeds)\n";
    s += &super::table_text(&c.report);
    s
}

#[cfg(test)]
mod tests {
    use super::short_names;
    use std::path::Path;

    /// Two ensembles whose folders end alike (the DEM's and rapier's `ens/d2.5`) are named
    /// apart by one more component, and every ensemble is named to the same depth.
    #[test]
    fn ensembles_are_named_apart() {
        let dirs = [
            Path::new("/work/dem/ens/d2.5"),
            Path::new("/work/ens/d2.5"),
            Path::new("/work/stiff/E/d2.5-f4000"),
        ];
        assert_eq!(
            short_names(&dirs),
            ["dem/ens/d2.5", "work/ens/d2.5", "stiff/E/d2.5-f4000"].map(String::from)
        );
        let apart = [Path::new("a/ens/d10"), Path::new("b/stiff/d10-f8000")];
        assert_eq!(
            short_names(&apart),
            ["ens/d10", "stiff/d10-f8000"].map(String::from)
        );
    }
}
