//! `intruder contact-dynamics`: the withdrawal of a scene in contact dynamics, the study's
//! own contact law, from the state 0 of a recorded rapier run, into an ordinary run folder
//! (docs/contact-dynamics.md).

use super::{progress, CliError};
use crate::contact_dynamics::{run, CdOptions, Settings};
use crate::input::scene::Scene;
use crate::output::contacts::ContactsKept;
use crate::output::progress::Progress;
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder contact-dynamics`.
#[derive(Debug, Args)]
pub struct ContactDynamicsArgs {
    /// The scene file (RON); its geometry must be the one of the run given as state 0.
    scene: PathBuf,
    /// The recorded rapier run whose state 0 (positions, radii, lids) the run starts from;
    /// its seed is the run's.
    #[arg(long, value_name = "RUN")]
    state0: PathBuf,
    /// The run folder to write.
    #[arg(long)]
    out: PathBuf,
    /// Number of steps (default: the scene's `intruder.steps`; 0: state 0 only).
    #[arg(long)]
    steps: Option<usize>,
    /// Time step, s.
    #[arg(long, value_name = "H", default_value_t = Settings::default().dt)]
    dt: f64,
    /// Convergence tolerance of the Gauss-Seidel solver: the relative change of the
    /// impulses in a sweep at which they are converged.
    #[arg(long, value_name = "T", default_value_t = Settings::default().tolerance)]
    tolerance: f64,
    /// Largest number of Gauss-Seidel sweeps per time step.
    #[arg(long, value_name = "N", default_value_t = Settings::default().max_iterations)]
    max_iterations: usize,
    /// Over-relaxation of the Gauss-Seidel update (1: none; below 2).
    #[arg(long, default_value_t = Settings::default().relaxation)]
    relaxation: f64,
    /// Overlap the gap correction leaves alone, d_g: above it the positions are projected
    /// out of the overlaps.
    #[arg(long, value_name = "D_G", default_value_t = Settings::default().overlap_slop)]
    overlap_slop: f64,
    /// Longest simulated time of one step before it is unsettled, s (default: the scene's
    /// `solver.max_substeps` times `solver.dt`).
    #[arg(long, value_name = "SECONDS")]
    max_step_time: Option<f64>,
    /// Longest simulated time of the settling of state 0, s (default: the step bound).
    #[arg(long, value_name = "SECONDS")]
    max_state0_time: Option<f64>,
    /// Which rest states keep their whole contact network (the loads of forces.csv are
    /// written for every state, except with `none`, which writes no force files).
    #[arg(long, value_name = "all|ends|none", default_value_t = ContactsKept::default())]
    contacts: ContactsKept,
    /// Overwrite a finished run in --out, or start afresh over an interrupted one.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// Continue an interrupted run from its last checkpoint; skip a finished one.
    #[arg(long)]
    resume: bool,
    /// Least wall-clock time between checkpoints of the run, s (0: after every time step).
    #[arg(long, value_name = "SECONDS", default_value_t = crate::contact_dynamics::run::CHECKPOINT_INTERVAL, value_parser = super::values::wall_seconds)]
    checkpoint_interval: f64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// One plain line per step instead of a progress bar (for logs of batch jobs).
    #[arg(long, conflicts_with = "quiet")]
    log: bool,
}

/// Runs `intruder contact-dynamics`.
pub fn execute(args: ContactDynamicsArgs) -> Result<(), CliError> {
    let mut scene = Scene::load(&args.scene)?;
    if let Some(steps) = args.steps {
        scene.intruder.steps = steps;
        // The scene's bounds on the withdrawal hold for the steps asked for too.
        scene.validate().map_err(|e| {
            CliError::Message(format!(
                "--steps {steps} with {}: {e}",
                args.scene.display()
            ))
        })?;
    }
    let state0 = crate::dem::state0_of_run(&scene, &args.state0)
        .map_err(|e| CliError::Message(e.to_string()))?;
    let settings = Settings {
        dt: args.dt,
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
        relaxation: args.relaxation,
        overlap_slop: args.overlap_slop,
        max_step_time: args.max_step_time,
        max_state0_time: args.max_state0_time,
        ..Settings::default()
    };
    let options = CdOptions {
        force: args.force,
        progress: if args.log {
            Progress::Lines
        } else {
            progress(args.quiet)
        },
        contacts: args.contacts,
        resume: args.resume,
        checkpoint_interval: args.checkpoint_interval,
    };
    let outcome = run(&scene, &state0, &settings, &args.out, &options)?;
    let t = &outcome.info.totals;
    let time_steps: usize = outcome.solver.iter().map(|r| r.time_steps).sum();
    let sweeps: usize = outcome.solver.iter().map(|r| r.iterations).sum();
    let unconverged: usize = outcome.solver.iter().map(|r| r.unconverged).sum();
    println!(
        "{}: {} steps from {}",
        args.out.display(),
        scene.intruder.steps,
        state0.origin
    );
    println!(
        "state 0:    {} time steps, {:.1} s{}",
        t.packing_substeps,
        t.packing_wall_time,
        if t.packing_settled { "" } else { ", UNSETTLED" }
    );
    println!(
        "withdrawal: {} time steps, {:.1} s; median step {:.0} time steps, {:.1} s",
        t.withdrawal_substeps,
        t.withdrawal_wall_time,
        t.median_step_substeps,
        t.median_step_wall_time
    );
    println!(
        "solver:     {:.1} sweeps per time step, {unconverged} of {time_steps} time steps \
         unconverged within {} sweeps; largest overlap at rest {:.2e} d_g",
        sweeps as f64 / time_steps.max(1) as f64,
        settings.max_iterations,
        t.max_overlap
    );
    if t.unsettled_steps > 0 || !t.packing_settled {
        return Err(CliError::Message(format!(
            "{}: {} of {} steps ({} state 0) did not reach rest within their bound of \
             simulated time; see steps.csv",
            args.out.display(),
            t.unsettled_steps,
            scene.intruder.steps,
            if t.packing_settled { "not" } else { "and" }
        )));
    }
    Ok(())
}
