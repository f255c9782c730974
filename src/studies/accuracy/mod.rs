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
//!
//! Here the options, the report and [`measure`]; the rungs in `ladder.rs`, the errors and
//! the noise floor in `metrics.rs`, the runs (packings shared or own, resume) in `runs.rs`,
//! the table and `accuracy.csv` in `table.rs`, `speed_vs_error.png` in `figure.rs`, and
//! why a ladder could not be measured in `error.rs`.

mod compare;
mod error;
mod figure;
mod ladder;
mod metrics;
mod runs;
mod table;

pub use compare::{compare, comparison_text, quantity_rows, Compared, Comparison};
pub use error::{AccuracyError, RungError};
pub use figure::speed_vs_error;
pub use ladder::{
    custom_rung, ladder, parse_rung, reference_solver, stiffer, CustomRung, ReferenceRest, Rung,
    STIFFNESS_FACTORS,
};
pub use metrics::{errors, ks_distance, noise_floor, Errors, ERRORS, ERROR_NAMES};
pub use runs::Packings;
pub use table::{table_csv, table_text};

use crate::input::scene::Scene;
use std::path::PathBuf;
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
    /// Rungs of one's own, each a list of solver settings changed from the scene's, e.g.
    /// `sleep_velocity=1,sleep_time=0.005`, already parsed (see [`parse_rung`] and
    /// [`custom_rung`]).
    pub custom: Vec<CustomRung>,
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
    /// Runs behind the rung (one per seed).
    pub runs: usize,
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
    /// Seeds of the reference (the noise floor is made from them).
    pub seeds: usize,
    /// Steps per run.
    pub steps: usize,
    /// Wall time of the whole measurement, s.
    pub wall_time: f64,
    /// Where each rung's packings came from, as one line of the table's notes.
    pub packings: String,
    /// The reference's settings, as one line of the table's notes.
    pub reference: String,
}

impl AccuracyReport {
    /// How many runs each setting has: `8 seeds` when every rung has the reference's
    /// number, `4 to 8 runs` when ensembles of other sizes are compared.
    pub fn runs_per_setting(&self) -> String {
        let runs = self.rungs.iter().map(|r| r.runs);
        let (least, most) = (runs.clone().min(), runs.max());
        match (least, most) {
            (Some(a), Some(b)) if a != b => format!("{a} to {b} runs"),
            _ => format!("{} seeds", self.seeds),
        }
    }

    /// The fastest rung (by median wall time per step) whose errors are within the noise
    /// floor and whose steps all came to rest; the reference is always a candidate.
    pub fn fastest_within_floor(&self) -> Option<&RungReport> {
        self.rungs
            .iter()
            .filter(|r| r.within(&self.noise_floor))
            .min_by(|a, b| a.median_step_wall_time.total_cmp(&b.median_step_wall_time))
    }
}

/// Runs the ladder on `scene` and writes `accuracy.csv` and `speed_vs_error.png` into
/// `options.out` (runs in `out/<rung>/seed-<n>`). Everything the options or the folder
/// could refuse is refused before anything runs.
pub fn measure(scene: &Scene, options: &AccuracyOptions) -> Result<AccuracyReport, AccuracyError> {
    let steps = steps_per_run(scene, options)?;
    let started = Instant::now();
    let mut base = scene.clone();
    base.intruder.steps = steps;
    let rungs = ladder::chosen(scene, &base, options)?;
    let plan = runs::Plan::new(base, &rungs, options);
    plan.check_folder()?;
    plan.prepare_folder()?;
    let runs = plan.run()?;
    let (reports, noise_floor) = metrics::rung_reports(&rungs, &runs)?;
    let report = AccuracyReport {
        rungs: reports,
        noise_floor,
        seeds: options.seeds,
        steps,
        wall_time: started.elapsed().as_secs_f64(),
        packings: table::packings_line(options.own_packings).into(),
        reference: table::describe_solver(&rungs[0].solver),
    };
    table::write_csv(&options.out.join("accuracy.csv"), &report)?;
    speed_vs_error(&options.out.join("speed_vs_error.png"), &report)?;
    Ok(report)
}

/// The steps of each run (the scene's, or `options.steps` of them), refused when there
/// would be no seed or no step.
fn steps_per_run(scene: &Scene, options: &AccuracyOptions) -> Result<usize, AccuracyError> {
    if options.seeds == 0 {
        return Err(AccuracyError::NoSeeds);
    }
    let steps = if options.full {
        scene.intruder.steps
    } else {
        options.steps.min(scene.intruder.steps)
    };
    if steps == 0 {
        return Err(AccuracyError::NoSteps);
    }
    Ok(steps)
}
