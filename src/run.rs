//! The quasistatic withdrawal: build the packing (state 0), then for every step move the
//! intruder's tip down by one step length, hold it there and let the world run until every
//! disc and lid is at rest by the sleep rule, or until the scene's substep bound; record the
//! rest state. A step that reaches the bound is recorded as unsettled and counted, never hidden.

use crate::analysis::avalanche::avalanche_size;
use crate::contacts::{overlaps, Boundaries};
use crate::packing;
use crate::record::{RecordError, RunFolder, RunInfo, StepRow, Totals};
use crate::scene::Scene;
use crate::world::{CellGeometry, World};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

/// Why a run could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The run folder already holds a finished run.
    #[error(
        "{0}: a finished run is already there; pass --force to overwrite it, or --out to write elsewhere"
    )]
    Finished(PathBuf),
    /// Writing the run failed.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// How a run reports its progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Progress bars on the terminal.
    Bars,
    /// One line per step on stderr, for logs of batch jobs (no terminal control codes).
    Lines,
    /// Nothing (tests, ensembles that report per run).
    Quiet,
}

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The run folder.
    pub dir: PathBuf,
    /// Overwrite a finished run in `dir`.
    pub force: bool,
    /// How to report progress.
    pub progress: Progress,
}

/// What a finished run leaves in memory besides its folder.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The provenance written to `run.ron`.
    pub info: RunInfo,
    /// The per-step table.
    pub steps: Vec<StepRow>,
}

/// A progress bar of `len` items drawn with `template` (hidden when quiet).
pub(crate) fn bar(progress: Progress, len: u64, template: &str) -> ProgressBar {
    match progress {
        Progress::Quiet | Progress::Lines => ProgressBar::hidden(),
        Progress::Bars => {
            let b = ProgressBar::new(len);
            b.set_style(
                ProgressStyle::with_template(template)
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b
        }
    }
}

/// The boundaries a disc can press into, at the world's present state.
fn boundaries(scene: &Scene, world: &World) -> Boundaries {
    let cell = CellGeometry::of(scene);
    Boundaries {
        half_width: cell.half_width as f32,
        floor_y: cell.floor_y as f32,
        intruder_width: cell.intruder_width as f32,
        tip_y: world.tip_y() as f32,
        lids: world.lid_boxes(),
    }
}

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

/// Prepares the run folder: refuses a finished run unless `force`, creates it, and removes
/// an old record first so a crash cannot leave a mix of old and new files that looks finished.
fn prepare(options: &RunOptions) -> Result<RunFolder, RunError> {
    let folder = RunFolder::new(&options.dir);
    if folder.is_finished() && !options.force {
        return Err(RunError::Finished(options.dir.clone()));
    }
    folder.create()?;
    if options.force {
        let _ = std::fs::remove_file(folder.file(crate::record::files::RUN));
    }
    Ok(folder)
}

/// Runs a scene: packing, withdrawal, and the run folder. Refuses to overwrite a finished
/// run unless `force` is set.
pub fn run(scene: &Scene, options: &RunOptions) -> Result<RunOutcome, RunError> {
    let folder = prepare(options)?;

    // The packing: state 0.
    let packing_bar = bar(
        options.progress,
        scene.solver.packing_max_substeps as u64,
        "packing   [{bar:40}] {pos}/{len} substeps  {msg}  {elapsed_precise}",
    );
    let started = Instant::now();
    let packing = packing::build(scene, |substeps, awake| {
        packing_bar.set_position(substeps as u64);
        packing_bar.set_message(format!("{awake} bodies moving"));
    });
    packing_bar.finish_and_clear();
    if options.progress == Progress::Lines {
        eprintln!(
            "packing: {} substeps, {:.1} s{}",
            packing.settling.substeps,
            started.elapsed().as_secs_f64(),
            if packing.settling.settled {
                ""
            } else {
                ", UNSETTLED"
            }
        );
    }
    let packing_wall_time = started.elapsed().as_secs_f64();
    withdraw(scene, packing, packing_wall_time, &folder, options)
}

/// Runs the withdrawal of a scene from a packing built beforehand (e.g. a packing restored
/// with [`World::restore`] and given other solver settings with [`World::apply_solver`]):
/// `packing.settling` and `packing_wall_time` are recorded as state 0's. The world is used
/// with the solver settings it has; the scene gives the withdrawal and the substep bound.
pub fn run_from(
    scene: &Scene,
    packing: packing::Packing,
    packing_wall_time: f64,
    options: &RunOptions,
) -> Result<RunOutcome, RunError> {
    let folder = prepare(options)?;
    withdraw(scene, packing, packing_wall_time, &folder, options)
}

/// The withdrawal and the record, from a settled packing.
fn withdraw(
    scene: &Scene,
    packing: packing::Packing,
    packing_wall_time: f64,
    folder: &RunFolder,
    options: &RunOptions,
) -> Result<RunOutcome, RunError> {
    let mut world = packing.world;
    let radii = packing.radii;

    let mut states = vec![world.disc_positions()];
    let mut lid_states = vec![world.lid_boxes().iter().map(|b| b[2]).collect::<Vec<_>>()];
    let o = overlaps(&states[0], &radii, &boundaries(scene, &world));
    let mut rows = vec![StepRow {
        step: 0,
        tip_y: world.tip_y(),
        substeps: packing.settling.substeps,
        sim_time: world.time(),
        wall_time: packing_wall_time,
        avalanche_size: 0,
        settled: packing.settling.settled,
        max_overlap: o.max,
        mean_overlap: o.mean,
        rest_speed: packing.settling.rest_speed,
    }];

    // The withdrawal.
    let steps_bar = bar(
        options.progress,
        scene.intruder.steps as u64,
        "withdrawal [{bar:40}] {pos}/{len} steps  {msg}  eta {eta}",
    );
    let started = Instant::now();
    for step in 1..=scene.intruder.steps {
        let t0 = Instant::now();
        let sim0 = world.time();
        world.move_tip_to(-(step as f64) * scene.intruder.step);
        let settling = world.settle(scene.solver.max_substeps, |_, _| {});
        let positions = world.disc_positions();
        // SPEC: N_A counts the discs that moved farther than the intruder's step.
        let n_a = avalanche_size(&states[step - 1], &positions, scene.intruder.step);
        let o = overlaps(&positions, &radii, &boundaries(scene, &world));
        rows.push(StepRow {
            step,
            tip_y: world.tip_y(),
            substeps: settling.substeps,
            sim_time: world.time() - sim0,
            wall_time: t0.elapsed().as_secs_f64(),
            avalanche_size: n_a,
            settled: settling.settled,
            max_overlap: o.max,
            mean_overlap: o.mean,
            rest_speed: settling.rest_speed,
        });
        states.push(positions);
        lid_states.push(world.lid_boxes().iter().map(|b| b[2]).collect());
        steps_bar.set_message(format!(
            "N_A {n_a:>5}  substeps {:>5}{}",
            settling.substeps,
            if settling.settled { "" } else { " UNSETTLED" }
        ));
        steps_bar.inc(1);
        if options.progress == Progress::Lines {
            eprintln!(
                "step {step}/{}: N_A {n_a}, {} substeps, {:.3} s{}",
                scene.intruder.steps,
                settling.substeps,
                t0.elapsed().as_secs_f64(),
                if settling.settled { "" } else { ", UNSETTLED" }
            );
        }
    }
    steps_bar.finish_and_clear();
    let withdrawal_wall_time = started.elapsed().as_secs_f64();

    let step_rows = &rows[1..];
    let withdrawal_substeps: usize = step_rows.iter().map(|r| r.substeps).sum();
    let totals = Totals {
        packing_wall_time,
        packing_substeps: packing.settling.substeps,
        packing_settled: packing.settling.settled,
        withdrawal_wall_time,
        withdrawal_substeps,
        unsettled_steps: step_rows.iter().filter(|r| !r.settled).count(),
        median_step_wall_time: median(
            &mut step_rows.iter().map(|r| r.wall_time).collect::<Vec<_>>(),
        ),
        max_step_wall_time: step_rows.iter().map(|r| r.wall_time).fold(0.0, f64::max),
        median_step_substeps: median(
            &mut step_rows
                .iter()
                .map(|r| r.substeps as f64)
                .collect::<Vec<_>>(),
        ),
        wall_time_per_substep: if withdrawal_substeps > 0 {
            step_rows.iter().map(|r| r.wall_time).sum::<f64>() / withdrawal_substeps as f64
        } else {
            0.0
        },
        max_overlap: rows.iter().map(|r| r.max_overlap).fold(0.0, f32::max),
    };
    let info = RunInfo {
        scene: scene.clone(),
        intruder_version: crate::record::INTRUDER_VERSION.into(),
        rapier2d_version: crate::record::RAPIER_VERSION.into(),
        states: states.len(),
        discs: radii.len(),
        totals,
    };
    folder.write_positions(&states)?;
    folder.write_radii(&radii)?;
    folder.write_lids(&lid_states)?;
    folder.write_steps(&rows)?;
    folder.write_info(&info)?;
    Ok(RunOutcome { info, steps: rows })
}
