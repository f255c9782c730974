//! Speed against error: a ladder of solver settings, each run on the same packings, its
//! cost (wall time, substeps) and its errors against the tightest setting, the reference.
//!
//! Every rung varies one solver setting from the scene's own; the reference is the
//! tightest of all (dt 0.5 ms, 8 iterations, rest below 0.1 `d_g`/s for 0.1 s). Each seed's
//! packing is built once, with the reference settings, saved, and restored for every rung
//! with that rung's solver settings applied: the rungs differ by the withdrawal only, and
//! their errors are paired differences on the same packings (with `own_packings` each rung
//! deposits its own instead, and its errors include the deposit's). The noise floor is the same
//! errors between two disjoint halves of the reference's seeds (averaged over the ways of
//! splitting them): the spread a different choice of packings alone produces.

use crate::analysis::arch::Arch;
use crate::analysis::ensemble::{AnalysisOptions, Ensemble};
use crate::input::scene::{Scene, Solver};
use crate::output::run_folder::{RecordedRun, StepRow};
use crate::plot::{style, write_atomically, PlotError};
use crate::sim::packing::{self, Packing};
use crate::sim::withdrawal::{run_from, RunError, RunOptions};
use crate::sim::world::World;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `intruder accuracy`.
#[derive(Debug, Clone)]
pub struct AccuracyOptions {
    /// Where the runs, the table and the figure go.
    pub out: PathBuf,
    /// Number of seeds (the scene's seed and the following ones).
    pub seeds: usize,
    /// Steps of each run (ignored with `full`).
    pub steps: usize,
    /// Run all the scene's steps.
    pub full: bool,
    /// Print a line per run on stderr.
    pub verbose: bool,
    /// Rungs to run besides the reference, by name (empty: all of them).
    pub only: Vec<String>,
    /// The reference's rest rule (default [`ReferenceRest::TIGHT`]).
    pub reference_rest: ReferenceRest,
    /// Rungs of one's own, each a comma-separated list of solver settings changed from the
    /// scene's, e.g. `sleep_velocity=1,sleep_time=0.005` (see [`custom_rung`]).
    pub custom: Vec<String>,
    /// Each rung deposits its own packing with its own settings, so that the errors include
    /// what the settings do to the deposit (state 0). Otherwise one packing per seed is
    /// deposited with the reference settings and shared, and the rungs differ by the
    /// withdrawal only.
    pub own_packings: bool,
    /// Reuse every finished run in `out` made with the same scene, settings, seed, steps and
    /// versions (a second round then costs only its new rungs); run the others again.
    pub resume: bool,
    /// Run every rung again, overwriting finished runs in `out`.
    pub force: bool,
}

/// File in the ladder's folder that says how its packings were made: `shared` or `own`.
const PACKINGS_FILE: &str = "packings";

/// A finished run in `dir` that recorded exactly `scene` (seed and steps included) with
/// this program's and this engine's versions.
fn reusable(dir: &Path, scene: &Scene) -> bool {
    let folder = crate::output::run_folder::RunFolder::new(dir);
    folder.is_finished()
        && folder.read_info().is_ok_and(|info| {
            info.scene == *scene
                && info.intruder_version == crate::output::run_folder::INTRUDER_VERSION
                && info.rapier2d_version == crate::output::run_folder::RAPIER_VERSION
        })
}

/// A rung of one's own from `field=value[,field=value...]`, the fields those of the scene's
/// `solver` (with or without the `solver.` prefix). Its name is the text with `=` written
/// `-` and `,` written `+` (`sleep_velocity-1+sleep_time-0.005`); its substep bounds are
/// scaled with its time step like every rung's unless it sets them itself.
pub fn custom_rung(base: &Scene, text: &str) -> Result<Rung, String> {
    let mut scene = base.clone();
    let mut sets_bounds = false;
    for (field, value) in parse_rung(text).map_err(|e| format!("--rung {text}: {e}"))? {
        let field = field.strip_prefix("solver.").unwrap_or(&field);
        sets_bounds |= field == "max_substeps" || field == "packing_max_substeps";
        scene = crate::input::fields::set_field(&scene, &format!("solver.{field}"), &value)
            .map_err(|e| format!("--rung {text}: {e}"))?;
    }
    let solver = if sets_bounds {
        scene.solver
    } else {
        with_bounds(&base.solver, scene.solver)
    };
    Ok(Rung {
        name: text.replace('=', "-").replace(',', "+").replace(' ', ""),
        solver,
    })
}

/// The settings of a rung of one's own, `field=value[,field=value...]`, split on the
/// commas outside brackets ([`crate::input::fields::split_values`]), each field and value
/// trimmed (the field as written, `solver.` prefix and all). Refused when a piece is not
/// `field=value` with both sides non-empty; the message does not name `--rung`.
pub fn parse_rung(text: &str) -> Result<Vec<(String, String)>, String> {
    crate::input::fields::split_values(text)?
        .into_iter()
        .map(|assignment| match assignment.split_once('=') {
            Some((field, value)) if !field.trim().is_empty() && !value.trim().is_empty() => {
                Ok((field.trim().to_string(), value.trim().to_string()))
            }
            _ => Err(format!(
                "`{assignment}` is not field=value (e.g. sleep_time=0.005)"
            )),
        })
        .collect()
}

/// The rest rule of the reference: a body is still below `velocity` (`d_g`/s) held for
/// `time` (s). The tight default is met by the small scenes; a full-size pile never gets
/// that still (its tall force chains keep a residual creep above 0.1 `d_g`/s), so a
/// full-size ladder needs a looser one, and its report says which it used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceRest {
    /// Sleep velocity, `d_g`/s.
    pub velocity: f64,
    /// Sleep time, s.
    pub time: f64,
}

impl ReferenceRest {
    /// 0.1 `d_g`/s for 0.1 s: twenty times stiller, for twenty times longer, than the
    /// defaults (2 `d_g`/s for 0.005 s).
    pub const TIGHT: ReferenceRest = ReferenceRest {
        velocity: 0.1,
        time: 0.1,
    };
}

/// Why the ladder could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum AccuracyError {
    /// A run failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A run folder could not be read back.
    #[error(transparent)]
    Record(#[from] crate::output::run_folder::RecordError),
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// The analysis of a rung failed.
    #[error("{0}")]
    Analysis(String),
    /// The figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The options make no sense.
    #[error("{0}")]
    Options(String),
}

/// One setting of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung {
    /// Short name, also the folder name, e.g. `dt-1.5ms`.
    pub name: String,
    /// The solver settings.
    pub solver: Solver,
}

/// The reference: the tightest solver settings of the ladder. Its contacts may push
/// overlaps out ten times faster than the scene's (`max_corrective_velocity`), because at
/// its smaller sub-substep the same cap holds less force: with the scene's cap the
/// full-size pile's strongest force chains would yield (see [`crate::input::contact_load::ContactLoad`]).
pub fn reference_solver(base: &Solver, rest: ReferenceRest) -> Solver {
    with_bounds(
        base,
        Solver {
            dt: 0.5e-3,
            iterations: 8,
            sleep_velocity: rest.velocity,
            sleep_time: rest.time,
            max_corrective_velocity: 10.0 * base.max_corrective_velocity,
            ..base.clone()
        },
    )
}

/// Scales the substep bounds with the time step so that every rung gets the same bound in
/// simulated time as the scene (a 0.5 ms rung gets twice the substeps of a 1 ms scene).
fn with_bounds(base: &Solver, s: Solver) -> Solver {
    let scale = base.dt / s.dt;
    Solver {
        max_substeps: ((base.max_substeps as f64) * scale).ceil() as usize,
        packing_max_substeps: ((base.packing_max_substeps as f64) * scale).ceil() as usize,
        ..s
    }
}

fn ms(dt: f64) -> String {
    let v = dt * 1e3;
    style::tick_label(&v)
}

/// The ladder: the reference, the scene's own settings (`default`) and one rung for each
/// value of one setting that differs from the scene's. A rung whose settings equal another's
/// is dropped. The contact-frequency rungs keep the scene's ratio of the fixed-body contact
/// frequency to the moving-body one.
pub fn ladder(base: &Solver, reference_rest: ReferenceRest) -> Vec<Rung> {
    let mut rungs = vec![
        Rung {
            name: "reference".into(),
            solver: reference_solver(base, reference_rest),
        },
        Rung {
            name: "default".into(),
            solver: base.clone(),
        },
    ];
    let mut push = |name: String, s: Solver| {
        let s = with_bounds(base, s);
        if !rungs.iter().any(|r| r.solver == s) {
            rungs.push(Rung { name, solver: s });
        }
    };
    for dt in [0.5e-3, 1.0e-3, 1.5e-3] {
        push(format!("dt-{}ms", ms(dt)), Solver { dt, ..base.clone() });
    }
    for iterations in [3, 4, 6, 8] {
        push(
            format!("iter-{iterations}"),
            Solver {
                iterations,
                ..base.clone()
            },
        );
    }
    for v in [0.1, 0.4, 1.0, 2.0, 4.0] {
        push(
            format!("sleepv-{v}"),
            Solver {
                sleep_velocity: v,
                ..base.clone()
            },
        );
    }
    for t in [0.001, 0.0025, 0.005, 0.01, 0.02, 0.05, 0.1] {
        push(
            format!("sleept-{t}"),
            Solver {
                sleep_time: t,
                ..base.clone()
            },
        );
    }
    push(
        "mcv-10x".into(),
        Solver {
            max_corrective_velocity: 10.0 * base.max_corrective_velocity,
            ..base.clone()
        },
    );
    let ratio = base.static_contact_frequency / base.contact_frequency;
    for f in [1000.0, 3000.0] {
        push(
            format!("contact-{f}Hz"),
            Solver {
                contact_frequency: f,
                static_contact_frequency: f * ratio,
                ..base.clone()
            },
        );
    }
    rungs
}

/// The errors of one ensemble against another.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Errors {
    /// Relative L2 error of the mean vertical displacement field over the bins both have
    /// data in: `sqrt(sum (a - b)^2 / sum b^2)`.
    pub field: f64,
    /// Kolmogorov-Smirnov distance between the pooled `N_A` distributions.
    pub ks: f64,
    /// `|gamma_0(a) - gamma_0(b)| / |gamma_0(b)|` (NaN if a fit failed).
    pub gamma_0: f64,
    /// `|D_p(a) - D_p(b)| / |D_p(b)|` (NaN if a fit failed).
    pub d_p: f64,
    /// `|f(a) - f(b)|`, where `f` is the share of rest states with an arch above the tip:
    /// what a rest rule that stops the pile too early loses first on a narrow intruder.
    /// 0 where neither has an arch (wide intruders).
    pub arch_share: f64,
    /// Kolmogorov-Smirnov distance between the sizes of the arches found (0 where neither
    /// has an arch, 1 where only one has).
    pub arch_ks: f64,
}

impl Errors {
    fn values(&self) -> [f64; 6] {
        [
            self.field,
            self.ks,
            self.gamma_0,
            self.d_p,
            self.arch_share,
            self.arch_ks,
        ]
    }

    fn from_values(v: [f64; 6]) -> Errors {
        Errors {
            field: v[0],
            ks: v[1],
            gamma_0: v[2],
            d_p: v[3],
            arch_share: v[4],
            arch_ks: v[5],
        }
    }
}

/// Names of the six errors, for the table and the figure.
pub const ERROR_NAMES: [&str; 6] = [
    "field error (rel. L2)",
    "KS distance of N_A",
    "|Δγ₀| / γ₀",
    "|ΔD_p| / D_p",
    "change of the share of states with an arch",
    "KS distance of arch sizes",
];

/// The arch (or none) of every rest state of every run of `e`.
fn arch_states(e: &Ensemble) -> Vec<&Option<Arch>> {
    e.runs.iter().flat_map(|r| r.arches.iter()).collect()
}

/// Share of the rest states with an arch above the tip, and the sizes of those arches.
fn arches(states: &[&Option<Arch>]) -> (f64, Vec<u32>) {
    let sizes: Vec<u32> = states
        .iter()
        .filter_map(|a| a.as_ref().map(|a| a.size as u32))
        .collect();
    (sizes.len() as f64 / states.len().max(1) as f64, sizes)
}

/// What one rung measured.
#[derive(Debug, Clone)]
pub struct RungReport {
    /// The rung.
    pub rung: Rung,
    /// Median wall time of a step, s (all steps of all seeds).
    pub median_step_wall_time: f64,
    /// Total wall time of the withdrawals of all seeds, s.
    pub total_wall_time: f64,
    /// Median substeps of a step.
    pub median_substeps: f64,
    /// Largest overlap at any rest after a step, `d_g`.
    pub max_overlap: f64,
    /// Mean of the steps' mean overlaps, `d_g`.
    pub mean_overlap: f64,
    /// Largest residual speed at an accepted rest, `d_g`/s.
    pub max_rest_speed: f64,
    /// Median residual speed at an accepted rest, `d_g`/s.
    pub median_rest_speed: f64,
    /// Steps that did not reach rest within the bound.
    pub unsettled_steps: usize,
    /// Steps in all.
    pub steps: usize,
    /// Errors against the reference.
    pub errors: Errors,
}

impl RungReport {
    /// Whether every error is within the noise floor (an error that could not be computed,
    /// NaN, counts as within only if the floor's is NaN too) and every step came to rest.
    pub fn within(&self, floor: &Errors) -> bool {
        self.unsettled_steps == 0
            && self
                .errors
                .values()
                .iter()
                .zip(floor.values())
                .all(|(e, f)| if e.is_nan() { f.is_nan() } else { *e <= f })
    }
}

/// The whole measurement.
#[derive(Debug, Clone)]
pub struct AccuracyReport {
    /// One report per rung, the reference first.
    pub rungs: Vec<RungReport>,
    /// The errors between halves of the reference's seeds.
    pub noise_floor: Errors,
    /// Seeds per rung.
    pub seeds: usize,
    /// Steps per run.
    pub steps: usize,
    /// Wall time of the whole measurement, s.
    pub wall_time: f64,
    /// Whether each rung deposited its own packing (else all shared the reference's).
    pub own_packings: bool,
}

impl AccuracyReport {
    /// The fastest rung (by median wall time per step) whose errors are within the noise
    /// floor and whose steps all came to rest; the reference is always a candidate.
    pub fn fastest_within_floor(&self) -> Option<&RungReport> {
        self.rungs
            .iter()
            .filter(|r| r.within(&self.noise_floor))
            .min_by(|a, b| a.median_step_wall_time.total_cmp(&b.median_step_wall_time))
    }
}

/// Median, NaN for an empty sample (a rung with no settled step has no rest speed).
fn median(v: Vec<f64>) -> f64 {
    crate::analysis::median(v).unwrap_or(f64::NAN)
}

/// Two-sample Kolmogorov-Smirnov distance: the largest gap between the empirical
/// distribution functions (1 if one sample is empty and the other not, 0 if both are).
pub fn ks_distance(a: &[u32], b: &[u32]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return if a.is_empty() && b.is_empty() {
            0.0
        } else {
            1.0
        };
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_unstable();
    b.sort_unstable();
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] == x {
            i += 1;
        }
        while j < b.len() && b[j] == x {
            j += 1;
        }
        d = d.max((i as f64 / na - j as f64 / nb).abs());
    }
    d
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The errors of ensemble `a` against ensemble `b` (same scene geometry).
pub fn errors(a: &Ensemble, b: &Ensemble) -> Errors {
    let (mut num, mut den) = (0.0, 0.0);
    let (nx, ny) = (a.grid.nx().min(b.grid.nx()), a.grid.ny().min(b.grid.ny()));
    for ix in 0..nx {
        for iy in 0..ny {
            if let (Some(x), Some(y)) = (a.grid.mean(ix, iy), b.grid.mean(ix, iy)) {
                num += (x - y) * (x - y);
                den += y * y;
            }
        }
    }
    let field = if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::NAN
    };
    let ks = ks_distance(&a.pooled_avalanche_sizes(), &b.pooled_avalanche_sizes());
    let (gamma_0, d_p) = match (a.kinematic_fit(), b.kinematic_fit()) {
        (Some(fa), Some(fb)) => (
            relative(fa.gamma_0.value, fb.gamma_0.value),
            relative(fa.d_p.value, fb.d_p.value),
        ),
        _ => (f64::NAN, f64::NAN),
    };
    let (arch_share, arch_ks) = arch_errors(&arch_states(a), &arch_states(b));
    Errors {
        field,
        ks,
        gamma_0,
        d_p,
        arch_share,
        arch_ks,
    }
}

/// The change of the share of states with an arch, and the KS distance of arch sizes,
/// between the rest states `a` and `b`.
fn arch_errors(a: &[&Option<Arch>], b: &[&Option<Arch>]) -> (f64, f64) {
    let ((share_a, sizes_a), (share_b, sizes_b)) = (arches(a), arches(b));
    ((share_a - share_b).abs(), ks_distance(&sizes_a, &sizes_b))
}

fn ensemble(runs: &[&RecordedRun]) -> Result<Ensemble, AccuracyError> {
    let first = runs
        .first()
        .ok_or_else(|| AccuracyError::Analysis("no run".into()))?;
    let mut e = Ensemble::new(first, AnalysisOptions::default())
        .map_err(|e| AccuracyError::Analysis(e.to_string()))?;
    for r in runs {
        e.add_run(r)
            .map_err(|e| AccuracyError::Analysis(e.to_string()))?;
    }
    Ok(e)
}

/// The noise floor: the errors between two disjoint halves of the reference's seeds,
/// averaged (ignoring NaN) over every split of `floor(n/2)` seeds against the rest.
/// NaN everywhere with fewer than two seeds.
pub fn noise_floor(reference: &[RecordedRun]) -> Result<Errors, AccuracyError> {
    let n = reference.len();
    if n < 2 {
        return Ok(Errors::from_values([f64::NAN; 6]));
    }
    let k = n / 2;
    let mut sums = [0.0; 6];
    let mut counts = [0usize; 6];
    // Subsets of size k as bit masks (n is small: a handful of seeds); at most 64 splits.
    let mut splits = 0;
    for mask in 0u64..(1u64 << n.min(20)) {
        if mask.count_ones() as usize != k || splits >= 64 {
            continue;
        }
        splits += 1;
        let a: Vec<&RecordedRun> = (0..n)
            .filter(|i| mask & (1 << i) != 0)
            .map(|i| &reference[i])
            .collect();
        let b: Vec<&RecordedRun> = (0..n)
            .filter(|i| mask & (1 << i) == 0)
            .map(|i| &reference[i])
            .collect();
        let e = errors(&ensemble(&a)?, &ensemble(&b)?);
        for (q, v) in e.values().iter().enumerate() {
            if v.is_finite() {
                sums[q] += v;
                counts[q] += 1;
            }
        }
    }
    Ok(Errors::from_values(std::array::from_fn(|q| {
        if counts[q] > 0 {
            sums[q] / counts[q] as f64
        } else {
            f64::NAN
        }
    })))
}

fn summarise(rung: &Rung, runs: &[RecordedRun], errors: Errors) -> RungReport {
    let rows: Vec<&StepRow> = runs.iter().flat_map(|r| r.steps.iter().skip(1)).collect();
    let settled: Vec<&&StepRow> = rows.iter().filter(|r| r.settled).collect();
    RungReport {
        rung: rung.clone(),
        median_step_wall_time: median(rows.iter().map(|r| r.wall_time).collect()),
        total_wall_time: rows.iter().map(|r| r.wall_time).sum(),
        median_substeps: median(rows.iter().map(|r| r.substeps as f64).collect()),
        max_overlap: rows
            .iter()
            .map(|r| r.max_overlap as f64)
            .fold(0.0, f64::max),
        mean_overlap: rows.iter().map(|r| r.mean_overlap as f64).sum::<f64>()
            / rows.len().max(1) as f64,
        max_rest_speed: settled.iter().map(|r| r.rest_speed).fold(0.0, f64::max),
        median_rest_speed: median(settled.iter().map(|r| r.rest_speed).collect()),
        unsettled_steps: rows.iter().filter(|r| !r.settled).count(),
        steps: rows.len(),
        errors,
    }
}

/// Runs the ladder on `scene` and writes `accuracy.csv` and `speed_vs_error.png` into
/// `options.out` (runs in `out/<rung>/seed-<n>`).
pub fn measure(scene: &Scene, options: &AccuracyOptions) -> Result<AccuracyReport, AccuracyError> {
    if options.seeds == 0 {
        return Err(AccuracyError::Options("--seeds must be at least 1".into()));
    }
    let steps = if options.full {
        scene.intruder.steps
    } else {
        options.steps.min(scene.intruder.steps)
    };
    if steps == 0 {
        return Err(AccuracyError::Options("--steps must be at least 1".into()));
    }
    let started = Instant::now();
    let mut base = scene.clone();
    base.intruder.steps = steps;
    let all = ladder(&scene.solver, options.reference_rest);
    if let Some(unknown) = options
        .only
        .iter()
        .find(|name| !all.iter().any(|r| &r.name == *name))
    {
        return Err(AccuracyError::Options(format!(
            "--only {unknown}: no such rung; the rungs are {}",
            all.iter()
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    // The reference is always run: every error is measured against it. Without --only,
    // every rung; but rungs of one's own alone mean the reference, the defaults and those.
    let mut rungs: Vec<Rung> = all
        .into_iter()
        .enumerate()
        .filter(|(i, r)| {
            *i == 0
                || if options.only.is_empty() {
                    options.custom.is_empty() || *i == 1
                } else {
                    options.only.contains(&r.name)
                }
        })
        .map(|(_, r)| r)
        .collect();
    for text in &options.custom {
        let rung = custom_rung(scene, text).map_err(AccuracyError::Options)?;
        if let Some(same) = rungs.iter().find(|r| r.solver == rung.solver) {
            return Err(AccuracyError::Options(format!(
                "--rung {text}: the same settings as the rung {}",
                same.name
            )));
        }
        rungs.push(rung);
    }
    // A rung whose settings the scene's validation refuses (e.g. contacts that cannot hold
    // this pile's load) would measure a broken pile, not an error: refuse before running.
    for rung in &rungs {
        let mut s = base.clone();
        s.solver = rung.solver.clone();
        s.validate()
            .map_err(|e| AccuracyError::Options(format!("rung {}: {e}", rung.name)))?;
    }
    let seeds: Vec<u64> = (0..options.seeds as u64).map(|k| scene.seed + k).collect();
    if options.resume && options.force {
        return Err(AccuracyError::Options(
            "--resume and --force exclude each other".into(),
        ));
    }
    let dir_of = |rung: &Rung, seed: u64| options.out.join(&rung.name).join(format!("seed-{seed}"));
    let scene_of = |rung: &Rung, seed: u64| {
        let mut s = base.clone();
        s.seed = seed;
        s.solver = rung.solver.clone();
        s
    };
    // Never overwrite a finished measurement unasked.
    if !options.resume && !options.force {
        for rung in &rungs {
            for &seed in &seeds {
                let dir = dir_of(rung, seed);
                if crate::output::run_folder::RunFolder::new(&dir).is_finished() {
                    return Err(AccuracyError::Options(format!(
                        "{}: a finished run; pass --resume to reuse the finished runs of the \
                         same settings, or --force to run every rung again",
                        dir.display()
                    )));
                }
            }
        }
    }
    let packings_file = options.out.join(PACKINGS_FILE);
    let packings = if options.own_packings {
        "own"
    } else {
        "shared"
    };
    if options.resume {
        // A folder from before the file was written holds shared-packing runs.
        let has_runs = rungs.iter().any(|r| {
            seeds.iter().any(|&seed| {
                crate::output::run_folder::RunFolder::new(dir_of(r, seed)).is_finished()
            })
        });
        let found = std::fs::read_to_string(&packings_file)
            .ok()
            .or_else(|| has_runs.then(|| "shared".to_string()));
        if let Some(found) = found {
            if found.trim() != packings {
                return Err(AccuracyError::Options(format!(
                    "{}: its runs were made with {} packings, these would be {packings}; \
                     {} --own-packings, or use another --out",
                    options.out.display(),
                    found.trim(),
                    if options.own_packings { "drop" } else { "pass" }
                )));
            }
        }
    }
    std::fs::create_dir_all(&options.out).map_err(|source| {
        crate::output::run_folder::RecordError::Io {
            path: options.out.clone(),
            source,
        }
    })?;
    crate::output::atomic::write_atomic(&packings_file, |w| {
        std::io::Write::write_all(w, format!("{packings}\n").as_bytes())
    })?;

    // Run folders, per rung, per seed.
    let mut dirs: Vec<Vec<PathBuf>> = vec![Vec::new(); rungs.len()];
    let deposit = |solver: &Solver, seed: u64, label: &str| {
        let mut packing_scene = base.clone();
        packing_scene.seed = seed;
        packing_scene.solver = solver.clone();
        let t0 = Instant::now();
        let packing = packing::build(&packing_scene, |_, _| {});
        let packing_wall_time = t0.elapsed().as_secs_f64();
        if options.verbose {
            eprintln!(
                "seed {seed}: packing{label} {} substeps, {:.1} s{}",
                packing.settling.substeps,
                packing_wall_time,
                if packing.settling.settled {
                    ""
                } else {
                    " (NOT at rest)"
                }
            );
        }
        (packing, packing_wall_time)
    };
    for &seed in &seeds {
        let mut reused: Vec<bool> = rungs
            .iter()
            .map(|r| options.resume && reusable(&dir_of(r, seed), &scene_of(r, seed)))
            .collect();
        // A shared packing is the reference's deposit: a rung's run is reused only with the
        // reference's, whose settings made its packing.
        if !options.own_packings && !reused[0] {
            reused.iter_mut().for_each(|r| *r = false);
        }
        let shared = if options.own_packings || reused.iter().all(|&r| r) {
            None
        } else {
            let (packing, wall_time) = deposit(&rungs[0].solver, seed, "");
            Some((
                packing.world.save(),
                packing.radii,
                packing.settling,
                wall_time,
            ))
        };
        for (k, rung) in rungs.iter().enumerate() {
            let s = scene_of(rung, seed);
            let dir = dir_of(rung, seed);
            if reused[k] {
                if options.verbose {
                    eprintln!("seed {seed} {:<14} finished before: reused", rung.name);
                }
                dirs[k].push(dir);
                continue;
            }
            let (packing, packing_wall_time) = match &shared {
                Some((saved, radii, settling, wall_time)) => {
                    let mut world = World::restore(saved).map_err(|e| {
                        AccuracyError::Analysis(format!("restoring the packing: {e}"))
                    })?;
                    world.apply_solver(&s);
                    let packing = Packing {
                        world,
                        radii: radii.clone(),
                        settling: *settling,
                    };
                    (packing, *wall_time)
                }
                None => deposit(&rung.solver, seed, &format!(" ({})", rung.name)),
            };
            let outcome = run_from(
                &s,
                packing,
                packing_wall_time,
                &RunOptions {
                    force: true,
                    ..RunOptions::new(&dir)
                },
            )?;
            if options.verbose {
                let t = &outcome.info.totals;
                eprintln!(
                    "seed {seed} {:<14} {:>7.1} s, median {:>6} substeps a step, {} unsettled",
                    rung.name, t.withdrawal_wall_time, t.median_step_substeps, t.unsettled_steps
                );
            }
            dirs[k].push(dir);
        }
    }

    let mut loaded: Vec<Vec<RecordedRun>> = Vec::new();
    for d in &dirs {
        loaded.push(
            d.iter()
                .map(|p| RecordedRun::load(p))
                .collect::<Result<_, _>>()?,
        );
    }
    let reference = ensemble(&loaded[0].iter().collect::<Vec<_>>())?;
    let floor = noise_floor(&loaded[0])?;
    let mut reports = Vec::new();
    for (rung, runs) in rungs.iter().zip(&loaded) {
        let e = errors(&ensemble(&runs.iter().collect::<Vec<_>>())?, &reference);
        reports.push(summarise(rung, runs, e));
    }
    let report = AccuracyReport {
        rungs: reports,
        noise_floor: floor,
        seeds: options.seeds,
        steps,
        wall_time: started.elapsed().as_secs_f64(),
        own_packings: options.own_packings,
    };
    let csv = options.out.join("accuracy.csv");
    crate::output::atomic::write_atomic(&csv, |w| {
        std::io::Write::write_all(w, table_csv(&report).as_bytes())
    })?;
    speed_vs_error(&options.out.join("speed_vs_error.png"), &report)?;
    Ok(report)
}

fn num(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else {
        format!("{v:.6}")
    }
}

/// The table as CSV: one row per rung, then the noise floor.
pub fn table_csv(report: &AccuracyReport) -> String {
    let mut s = String::from(
        "rung,dt,iterations,contact_frequency,sleep_velocity,sleep_time,seeds,steps,\
         median_step_wall_time,total_wall_time,median_substeps,max_overlap,mean_overlap,\
         max_rest_speed,median_rest_speed,unsettled_steps,field_error,ks_na,gamma_0_change,\
         d_p_change,arch_share_change,ks_arch_size,within_noise_floor\n",
    );
    for r in &report.rungs {
        let v = &r.rung.solver;
        let e = &r.errors;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.rung.name,
            v.dt,
            v.iterations,
            v.contact_frequency,
            v.sleep_velocity,
            v.sleep_time,
            report.seeds,
            r.steps,
            num(r.median_step_wall_time),
            num(r.total_wall_time),
            r.median_substeps,
            num(r.max_overlap),
            num(r.mean_overlap),
            num(r.max_rest_speed),
            num(r.median_rest_speed),
            r.unsettled_steps,
            num(e.field),
            num(e.ks),
            num(e.gamma_0),
            num(e.d_p),
            num(e.arch_share),
            num(e.arch_ks),
            r.within(&report.noise_floor)
        );
    }
    let f = &report.noise_floor;
    let _ = writeln!(
        s,
        "noise-floor,,,,,,{},{},,,,,,,,,{},{},{},{},{},{},",
        report.seeds,
        report.steps,
        num(f.field),
        num(f.ks),
        num(f.gamma_0),
        num(f.d_p),
        num(f.arch_share),
        num(f.arch_ks)
    );
    s
}

/// The table as text for the terminal.
pub fn table_text(report: &AccuracyReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<14} {:>9} {:>8} {:>8} {:>7} {:>7} {:>8} {:>5} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6}  within",
        "rung",
        "step(ms)",
        "total(s)",
        "substeps",
        "maxovl",
        "meanovl",
        "restspd",
        "unset",
        "field",
        "KS",
        "dgamma0",
        "dD_p",
        "darches",
        "KSarch"
    );
    let e4 = |v: f64| {
        if v.is_nan() {
            "-".to_string()
        } else {
            format!("{v:.3}")
        }
    };
    for r in &report.rungs {
        let e = &r.errors;
        let _ = writeln!(
            s,
            "{:<14} {:>9.1} {:>8.1} {:>8} {:>7.4} {:>7.4} {:>8.3} {:>5} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6}  {}",
            r.rung.name,
            r.median_step_wall_time * 1e3,
            r.total_wall_time,
            r.median_substeps,
            r.max_overlap,
            r.mean_overlap,
            r.max_rest_speed,
            r.unsettled_steps,
            e4(e.field),
            e4(e.ks),
            e4(e.gamma_0),
            e4(e.d_p),
            e4(e.arch_share),
            e4(e.arch_ks),
            if r.within(&report.noise_floor) {
                "yes"
            } else {
                "no"
            }
        );
    }
    let f = &report.noise_floor;
    let _ = writeln!(
        s,
        "{:<14} {:>9} {:>8} {:>8} {:>7} {:>7} {:>8} {:>5} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6}",
        "noise floor",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        e4(f.field),
        e4(f.ks),
        e4(f.gamma_0),
        e4(f.d_p),
        e4(f.arch_share),
        e4(f.arch_ks)
    );
    let _ = writeln!(
        s,
        "{} seeds x {} steps per rung; noise floor: the errors between halves of the \
         reference's seeds; measured in {:.0} s",
        report.seeds, report.steps, report.wall_time
    );
    if let Some(r) = report.rungs.first() {
        let v = &r.rung.solver;
        let _ = writeln!(
            s,
            "reference: dt {} ms, {} iterations, overlaps pushed out at {} d_g/s, rest below \
             {} d_g/s for {} s",
            ms(v.dt),
            v.iterations,
            v.max_corrective_velocity,
            v.sleep_velocity,
            v.sleep_time
        );
    }
    let _ = writeln!(
        s,
        "{}",
        if report.own_packings {
            "packings: each setting deposited its own (the errors include the deposit's)"
        } else {
            "packings: one per seed, deposited with the reference settings and shared (the \
             settings differ by the withdrawal only; --own-packings to include the deposit)"
        }
    );
    s
}

/// Log range covering `values` (positive, finite), padded by a fraction of a decade.
fn log_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    let (lo, hi) = if hi / lo < 3.0 {
        let mid = (lo * hi).sqrt();
        (mid / 2.0, mid * 2.0)
    } else {
        (lo, hi)
    };
    // plotters' log scale puts its key points from the first power of ten in the range on,
    // none below it: the start goes down to just below a power of ten (10^-2 computed is
    // not always at or above 0.01, hence the 0.999) unless that would leave more than 0.7
    // of a decade empty; then it is rounded to one significant digit, and the labels begin
    // at the power of ten just above it. The end on one significant digit.
    let (lo, hi) = (lo / 1.6, hi * 1.6);
    let unit = |v: f64| 10f64.powf(v.log10().floor());
    let start = if lo / unit(lo) <= 5.0 {
        0.999 * unit(lo)
    } else {
        (lo / unit(lo)).floor() * unit(lo)
    };
    Some((start, (hi / unit(hi)).ceil() * unit(hi)))
}

/// Draws wall time per step against each error, six panels, log axes, points numbered by
/// rung with the key of numbers and names beside the panels (a full ladder puts a dozen
/// points within a factor of two in wall time, where names would overprint one another),
/// the noise floor as a dashed line. An error of 0 (the reference against itself) or
/// NaN (a fit that failed) is not drawn.
pub fn speed_vs_error(path: &Path, report: &AccuracyReport) -> Result<(), PlotError> {
    let key_width = 300u32;
    let size = (1900u32 + key_width, 1100u32);
    let xs = || report.rungs.iter().map(|r| r.median_step_wall_time * 1e3);
    // Room on the right for the number of the slowest point.
    let Some((x0, x1)) = log_range(xs().chain(xs().map(|x| 1.5 * x))) else {
        return Err(PlotError::no_data(path, "no wall time"));
    };
    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        style::draw_title(
            &root,
            &format!(
                "Speed against error: {} seeds × {} steps per setting; dashed: noise floor",
                report.seeds, report.steps
            ),
        )
        .map_err(e)?;
        let area = root.margin(style::TITLE_HEIGHT, 5, 5, 5);
        let (area, key) = area.split_horizontally(size.0 - key_width - 10);
        let line = 26;
        key.draw(&Text::new("rungs", (10, 40), style::label_font()))
            .map_err(e)?;
        for (k, r) in report.rungs.iter().enumerate() {
            let within = if r.within(&report.noise_floor) {
                ""
            } else {
                "  (outside)"
            };
            key.draw(&Text::new(
                format!("{:>2}  {}{within}", k + 1, r.rung.name),
                (10, 40 + line * (k as i32 + 1)),
                style::tick_font(),
            ))
            .map_err(e)?;
        }
        let panels = area.split_evenly((2, 3));
        for (q, panel) in panels.iter().enumerate() {
            let floor = report.noise_floor.values()[q];
            // (wall time, error, index of the rung in the key)
            let points: Vec<(f64, f64, usize)> = report
                .rungs
                .iter()
                .enumerate()
                .map(|(k, r)| (r.median_step_wall_time * 1e3, r.errors.values()[q], k))
                .filter(|p| p.1.is_finite() && p.1 > 0.0)
                .collect();
            let ys = points.iter().map(|p| p.1).chain([floor]);
            let (y0, y1) = log_range(ys).unwrap_or((1e-3, 1.0));
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .caption(ERROR_NAMES[q], style::label_font())
                .x_label_area_size(style::X_LABEL_AREA)
                .y_label_area_size(style::Y_LABEL_AREA)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(e)?;
            let (xd, yd) = ((x1 / x0).log10(), (y1 / y0).log10());
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(230, 230, 230))
                .x_desc("wall time per step, median (ms)")
                .y_desc("error against the reference")
                // Ask for many key points: plotters' log scale otherwise puts none below the
                // first power of ten, and the formatter keeps only 1, 2, 5 of each decade.
                .x_labels(40)
                .y_labels(40)
                .x_label_formatter(&|v| style::log_tick_label(*v, xd))
                .y_label_formatter(&|v| style::log_tick_label(*v, yd))
                .label_style(style::tick_font())
                .axis_desc_style(style::label_font())
                .draw()
                .map_err(e)?;
            if floor.is_finite() && floor > 0.0 {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, floor), (x1, floor)],
                        10,
                        6,
                        ShapeStyle::from(&style::curve_colour(1)).stroke_width(2),
                    ))
                    .map_err(e)?;
            }
            if points.is_empty() {
                // Log axes cannot show a 0: say why the panel is empty (on a wide intruder
                // no run has an arch, so every rung agrees with the reference exactly).
                chart
                    .plotting_area()
                    .draw(&Text::new(
                        "every rung: 0 or not measurable",
                        ((x0 * x1).sqrt() / 2.0, (y0 * y1).sqrt()),
                        style::label_font(),
                    ))
                    .map_err(e)?;
            }
            let colour = style::curve_colour(0);
            chart
                .draw_series(points.iter().map(|p| {
                    EmptyElement::at((p.0, p.1))
                        + Circle::new((0, 0), style::MARKER_SIZE, colour.filled())
                        // Above and below by turns, so that close points keep legible names.
                        + Text::new(
                            (p.2 + 1).to_string(),
                            (7, if p.2 % 2 == 0 { -18 } else { 2 }),
                            style::tick_font(),
                        )
                }))
                .map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ks_distance_of_samples() {
        assert_eq!(ks_distance(&[1, 2, 3], &[1, 2, 3]), 0.0);
        assert_eq!(ks_distance(&[1, 1], &[5, 5]), 1.0);
        assert!((ks_distance(&[1, 2, 3, 4], &[3, 4, 5, 6]) - 0.5).abs() < 1e-12);
        assert_eq!(ks_distance(&[], &[]), 0.0);
    }

    #[test]
    fn arch_errors_of_synthetic_states() {
        let arch = |size: usize| {
            Some(Arch {
                size,
                members: (0..size).collect(),
                base_separation: 3.0,
            })
        };
        let a = [None, arch(5), arch(7), None];
        let b = [None, None, arch(5), None];
        let (a, b): (Vec<_>, Vec<_>) = (a.iter().collect(), b.iter().collect());
        // Shares 1/2 and 1/4; sizes {5, 7} against {5}: the CDFs differ by 1/2 at 5.
        assert_eq!(arch_errors(&a, &b), (0.25, 0.5));
        assert_eq!(arch_errors(&a, &a), (0.0, 0.0));
        // No arch on either side (a wide intruder): no error; an arch on one side only: KS 1.
        let none = [&None, &None];
        assert_eq!(arch_errors(&none, &none), (0.0, 0.0));
        assert_eq!(arch_errors(&a, &none), (0.5, 1.0));
    }

    #[test]
    fn ladder_varies_one_setting_at_a_time() {
        let base = Solver::default();
        let l = ladder(&base, ReferenceRest::TIGHT);
        assert_eq!(l[0].name, "reference");
        assert_eq!(l[1].solver, base);
        let names: Vec<&str> = l.iter().map(|r| r.name.as_str()).collect();
        for n in ["dt-0.5ms", "dt-1.5ms", "iter-8", "sleepv-0.1", "sleept-0.1"] {
            assert!(names.contains(&n), "{names:?}");
        }
        // The defaults' own values are not repeated.
        assert!(!names.contains(&"dt-1ms") && !names.contains(&"iter-4"));
        assert_eq!(l[0].solver.sleep_velocity, ReferenceRest::TIGHT.velocity);
        assert_eq!(l[0].solver.sleep_time, ReferenceRest::TIGHT.time);
        let loose = ReferenceRest {
            velocity: 0.2,
            time: 0.05,
        };
        let reference = &ladder(&base, loose)[0].solver;
        assert_eq!(
            (reference.sleep_velocity, reference.sleep_time),
            (0.2, 0.05)
        );
        assert_eq!((reference.dt, reference.iterations), (0.5e-3, 8));
        let dt05 = l.iter().find(|r| r.name == "dt-0.5ms").unwrap();
        assert_eq!(dt05.solver.max_substeps, 2 * base.max_substeps);
        assert_eq!(dt05.solver.iterations, base.iterations);
    }

    #[test]
    fn a_rung_of_ones_own_changes_the_named_solver_settings() {
        let scene = Scene::default();
        let r = custom_rung(&scene, "sleep_velocity=1,solver.sleep_time=0.005").unwrap();
        assert_eq!(r.name, "sleep_velocity-1+solver.sleep_time-0.005");
        assert_eq!((r.solver.sleep_velocity, r.solver.sleep_time), (1.0, 0.005));
        assert_eq!(r.solver.dt, scene.solver.dt);
        let half = custom_rung(&scene, "dt=0.0005").unwrap();
        assert_eq!(half.solver.max_substeps, 2 * scene.solver.max_substeps);
        let own = custom_rung(&scene, "dt=0.0005,max_substeps=10").unwrap();
        assert_eq!(own.solver.max_substeps, 10);
        let e = custom_rung(&scene, "sleep_speed=1").unwrap_err();
        assert!(
            e.contains("sleep_speed") && e.contains("sleep_velocity"),
            "{e}"
        );
        let e = custom_rung(&scene, "sleep_time").unwrap_err();
        assert!(e.contains("not field=value"), "{e}");
    }

    #[test]
    fn speed_vs_error_draws_a_report() {
        let rung = |name: &str, ms: f64, e: f64| RungReport {
            rung: Rung {
                name: name.into(),
                solver: Solver::default(),
            },
            median_step_wall_time: ms / 1e3,
            total_wall_time: 1.0,
            median_substeps: 40.0,
            max_overlap: 0.04,
            mean_overlap: 0.004,
            max_rest_speed: 0.9,
            median_rest_speed: 0.3,
            unsettled_steps: 0,
            steps: 10,
            errors: Errors::from_values([e; 6]),
        };
        let report = AccuracyReport {
            rungs: vec![
                rung("reference", 2900.0, 0.0),
                rung("default", 430.0, 0.03),
                rung("fast", 280.0, 0.05),
                rung("slow", 700.0, 0.01),
            ],
            noise_floor: Errors::from_values([0.2, 0.15, 0.05, 0.1, 0.08, 0.3]),
            seeds: 2,
            steps: 10,
            wall_time: 1.0,
            own_packings: false,
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("speed_vs_error.png");
        speed_vs_error(&path, &report).unwrap();
        if let Ok(keep) = std::env::var("INTRUDER_KEEP_TEST_FIGURE") {
            std::fs::copy(&path, keep).unwrap();
        }
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let files = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(files, 1, "only the figure, no temporary file left");
    }
}
