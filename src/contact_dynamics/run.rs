//! The quasistatic withdrawal in contact dynamics, into an ordinary run folder.
//!
//! From a state 0 (a rapier run's, [`crate::dem::state0_of_run`]): the system is built
//! ([`super::cell`]) and settled to rest by the rule of rest — rigid contacts find their
//! own equilibrium, so state 0 of this run is rapier's state 0 relaxed, and is the state
//! the steps start from. Then, for every step, the tip is ordered down by
//! `intruder.step` (it gets there within one time step, as rapier's kinematic body does
//! within one substep), the pile settles, and the rest state is recorded: positions, lids,
//! `N_A` ([`crate::analysis::avalanches::sizes::avalanche_size`] against the previous rest state),
//! the overlaps, and the contact network with forces = impulse / `h` in `m_g g`.
//!
//! The run folder is the one [`crate::sim::withdrawal`] writes (`positions.npy`,
//! `radii.npy`, `lids.npy`, `steps.csv` whose `substeps` are time steps, the force files,
//! `run.json`, `run.ron` last, with `source: ContactDynamics(settings: ...)` holding every
//! setting), so `figures`, `compare` and `RecordedRun::load` read it unchanged, plus
//! `contact_dynamics.csv`: per rest state, what the solver did. The whole engine state is
//! the [`super::stepper::System`] (positions, velocities, warm-start impulses), so a
//! checkpoint is that and the records so far.

use super::cell::{weight_unit, Cell, CellError};
use super::checkpoint::{self, Checkpoint};
use super::rest::{Fastest, RestRule, Settler, Settling, SolverRow};
use super::settings::{Settings, SettingsError};
use super::stepper::StepReport;
use crate::analysis::avalanches::sizes::avalanche_size;
use crate::analysis::forces::loads;
use crate::dem::State0;
use crate::input::scene::Scene;
use crate::output::contacts::{ContactsKept, Loads, Networks};
use crate::output::progress::{bar, Progress};
use crate::output::record_error::RecordError;
use crate::output::run_folder::{files, RunFolder};
use crate::output::run_record::{ContactDynamicsSettings, RunInfo, Source, StepRow};
use crate::sim::contacts::overlaps;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Name of the solver's table in the run folder.
pub const SOLVER_TABLE: &str = "contact_dynamics.csv";

/// What `run.ron` says made the states, in place of a rapier version.
pub const ENGINE: &str = "none (contact dynamics: intruder's own NSCD engine)";

/// Why a contact-dynamics run could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CdError {
    /// The run folder already holds a finished run.
    #[error("{}: a finished run is already there; pass --force to overwrite it, --resume to skip it, or --out to write elsewhere", .0.display())]
    Finished(PathBuf),
    /// The run folder holds the checkpoint of an interrupted run (the checkpoint, and how
    /// far the run got: `state K of N`), and neither `resume` nor `force` was given: its
    /// progress is not thrown away unasked.
    #[error("{}: holds the checkpoint of an interrupted run at {}; pass --resume to continue it, or --force to start afresh", .0.display(), .1)]
    Interrupted(PathBuf, String),
    /// A setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// State 0 does not fit the scene.
    #[error(transparent)]
    Cell(#[from] CellError),
    /// Writing the run failed (a file not written whole among them).
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// Options of a contact-dynamics run besides the engine's settings.
#[derive(Debug, Clone)]
pub struct CdOptions {
    /// Overwrite a finished run in the folder.
    pub force: bool,
    /// How to report progress.
    pub progress: Progress,
    /// Which rest states keep their contact network.
    pub contacts: ContactsKept,
    /// Continue an interrupted run from its checkpoint; skip a finished one.
    pub resume: bool,
    /// Least wall-clock time between checkpoints, s (0: after every time step).
    pub checkpoint_interval: f64,
}

/// Least wall-clock time between two checkpoints by default, s: a full-size checkpoint
/// with every network kept is tens of megabytes.
pub const CHECKPOINT_INTERVAL: f64 = 60.0;

impl Default for CdOptions {
    fn default() -> Self {
        CdOptions {
            force: false,
            progress: Progress::Quiet,
            contacts: ContactsKept::default(),
            resume: false,
            checkpoint_interval: CHECKPOINT_INTERVAL,
        }
    }
}

/// What a finished run leaves in memory besides its folder.
#[derive(Debug, Clone)]
pub struct CdOutcome {
    /// The provenance written to `run.ron`.
    pub info: RunInfo,
    /// The per-step table.
    pub steps: Vec<StepRow>,
    /// The solver's table.
    pub solver: Vec<SolverRow>,
}

/// The record of `settings` for `scene` in `run.ron`.
pub fn record_of(scene: &Scene, settings: &Settings, state0: &State0) -> ContactDynamicsSettings {
    let m = &scene.material;
    ContactDynamicsSettings {
        method: "nonsmooth contact dynamics: rigid discs, Signorini and exact Coulomb at each \
                 contact, no restitution, Moreau-Jean theta-method"
            .into(),
        signorini: "velocity level (u_n >= 0 at the end of the step, restitution 0) on the \
                    contacts whose gap predicted half a step ahead, g + h/2 u_n, is closed"
            .into(),
        dt: settings.dt,
        theta: settings.theta,
        solver: "nonlinear Gauss-Seidel, each contact's 2D Coulomb problem solved exactly, \
                 symmetric sweeps from the bottom of the pile, impulses warm-started by pair"
            .into(),
        tolerance: settings.tolerance,
        max_iterations: settings.max_iterations,
        relaxation: settings.relaxation,
        activation_distance: settings.activation_distance,
        gap_correction: "positions projected out of overlaps larger than the slop, velocities \
                         untouched"
            .into(),
        overlap_slop: settings.overlap_slop,
        projection_sweeps: settings.projection_sweeps,
        friction: m.friction,
        wall_friction: 0.5 * (m.friction + m.wall_friction),
        intruder: "a kinematic capsule whose upper round end is the tip, ordered down by one \
                   step and getting there within one time step"
            .into(),
        lids: "rigid boxes moving vertically only".into(),
        rest_rule: "every disc's and lid's fastest point (centre speed plus |omega| r) slower \
                    than sleep_velocity for sleep_time without a break"
            .into(),
        sleep_velocity: scene.solver.sleep_velocity,
        sleep_time: scene.solver.sleep_time,
        max_step_time: settings.step_time_bound(scene),
        max_state0_time: settings.state0_time_bound(scene),
        state0: state0.origin.clone(),
    }
}

/// A run in progress: the system and everything recorded so far.
struct InProgress {
    cell: Cell,
    states: Vec<Vec<[f32; 2]>>,
    lid_states: Vec<Vec<f32>>,
    rows: Vec<StepRow>,
    solver: Vec<SolverRow>,
    networks: Networks,
    loads: Vec<Loads>,
}

/// Runs the withdrawal of `scene` (its `intruder.steps` steps) in contact dynamics from
/// `state0` with `settings`, into the run folder `out`. Refuses to overwrite a finished run
/// unless `options.force`.
pub fn run(
    scene: &Scene,
    state0: &State0,
    settings: &Settings,
    out: &Path,
    options: &CdOptions,
) -> Result<CdOutcome, CdError> {
    settings.validate()?;
    let folder = RunFolder::new(out);
    let mut scene = scene.clone();
    scene.seed = state0.seed;
    if folder.is_finished() && !options.force {
        if options.resume {
            let source = Source::ContactDynamics {
                settings: record_of(&scene, settings, state0),
            };
            return finished_outcome(&folder, &scene, &source);
        }
        return Err(CdError::Finished(out.to_owned()));
    }
    let lock = folder.lock()?;
    let mut run = InProgress {
        cell: Cell::new(&scene, state0, settings)?,
        states: Vec::new(),
        lid_states: Vec::new(),
        rows: Vec::new(),
        solver: Vec::new(),
        networks: Networks::from_states(std::iter::empty()),
        loads: Vec::new(),
    };
    let mut settling_under_way = None;
    let mut withdrawal_wall_time = 0.0;
    if options.force {
        checkpoint::remove(&folder);
    } else if let Some(c) = checkpoint::read(&folder, &scene, settings, &state0.origin)? {
        if !options.resume {
            let reached = c.states.len().saturating_sub(1);
            return Err(CdError::Interrupted(
                folder.file(checkpoint::CHECKPOINT),
                format!("state {reached} of {}", scene.intruder.steps),
            ));
        }
        if options.progress != Progress::Quiet {
            let steps = scene.intruder.steps;
            let into = |settler: &Settler| settler.so_far().time_steps;
            let at = match (c.states.len(), &c.settling) {
                (0, Some((s, _))) => format!("{} time steps into state 0's settling", into(s)),
                (k, Some((s, _))) => {
                    format!(
                        "state {} of {steps}, {} time steps into the next",
                        k - 1,
                        into(s)
                    )
                }
                (k, None) => format!("state {} of {steps}", k.saturating_sub(1)),
            };
            eprintln!("{}: resumed from its checkpoint at {at}", out.display());
        }
        run.cell.restore(c.cell.clone());
        run.networks = c.networks();
        settling_under_way = c.settling;
        withdrawal_wall_time = c.withdrawal_wall_time;
        (run.states, run.lid_states, run.rows) = (c.states, c.lid_states, c.rows);
        (run.solver, run.loads) = (c.solver, c.loads);
    }
    // The old record goes first, so that a crash cannot leave a mix that looks finished.
    let _ = std::fs::remove_file(folder.file(files::RUN));
    let _ = std::fs::remove_file(folder.file(files::RUN_JSON));
    let rule = RestRule {
        sleep_velocity: scene.solver.sleep_velocity,
        sleep_time: scene.solver.sleep_time,
    };
    let lines = options.progress == Progress::Lines;
    let steps = scene.intruder.steps;
    let steps_bar = bar(
        options.progress,
        steps as u64,
        "contact dynamics [{bar:40}] {pos}/{len} steps  {msg}  eta {eta}",
    );
    let first = run.states.len();
    steps_bar.set_position(first.saturating_sub(1) as u64);
    let mut last_checkpoint = Instant::now();
    for step in first..=steps {
        let (mut settler, wall_before) = match settling_under_way.take() {
            // Resumed inside the settling: the tip was ordered before the checkpoint.
            Some(under_way) => under_way,
            None => {
                let bound = if step == 0 {
                    settings.state0_time_bound(&scene)
                } else {
                    run.cell.move_tip_to(-(step as f64) * scene.intruder.step);
                    settings.step_time_bound(&scene)
                };
                (Settler::new(settings.dt, rule, bound), 0.0)
            }
        };
        let t0 = Instant::now();
        let mut on_step = progress_lines(lines, if step == 0 { "state 0" } else { "step" });
        let settling = loop {
            if let Some(done) = settler.advance(&mut run.cell.system, rule, &mut on_step) {
                break done;
            }
            if last_checkpoint.elapsed().as_secs_f64() >= options.checkpoint_interval {
                let under_way = Some((settler, wall_before + t0.elapsed().as_secs_f64()));
                let c = checkpoint_of(
                    &scene,
                    settings,
                    state0,
                    &run,
                    under_way,
                    withdrawal_wall_time,
                );
                checkpoint::write(&folder, &c)?;
                last_checkpoint = Instant::now();
            }
        };
        let wall_time = wall_before + t0.elapsed().as_secs_f64();
        if step > 0 {
            withdrawal_wall_time += wall_time;
        }
        record(
            &scene,
            &mut run,
            step,
            &settling,
            wall_time,
            options.contacts,
        );
        if step > 0 {
            let row = &run.rows[step];
            steps_bar.set_message(format!(
                "N_A {:>5}  time steps {:>6}{}",
                row.avalanche_size,
                row.substeps,
                if row.settled { "" } else { " UNSETTLED" }
            ));
            steps_bar.inc(1);
        }
        if lines {
            say(&run, step, steps);
        }
        if step < steps && last_checkpoint.elapsed().as_secs_f64() >= options.checkpoint_interval {
            let c = checkpoint_of(&scene, settings, state0, &run, None, withdrawal_wall_time);
            checkpoint::write(&folder, &c)?;
            last_checkpoint = Instant::now();
        }
    }
    steps_bar.finish_and_clear();
    let info = write_run(
        &scene,
        &folder,
        &run,
        Source::ContactDynamics {
            settings: record_of(&scene, settings, state0),
        },
        withdrawal_wall_time,
        options.contacts,
    )?;
    checkpoint::remove(&folder);
    lock.release_finished();
    Ok(CdOutcome {
        info,
        steps: run.rows,
        solver: run.solver,
    })
}

/// The checkpoint of `run`, with the settling under way (if any) and the withdrawal's wall
/// time so far.
fn checkpoint_of(
    scene: &Scene,
    settings: &Settings,
    state0: &State0,
    run: &InProgress,
    settling: Option<(Settler, f64)>,
    withdrawal_wall_time: f64,
) -> Checkpoint {
    Checkpoint {
        scene: scene.clone(),
        settings: settings.clone(),
        state0: state0.origin.clone(),
        cell: run.cell.saved(),
        states: run.states.clone(),
        lid_states: run.lid_states.clone(),
        rows: run.rows.clone(),
        solver: run.solver.clone(),
        loads: run.loads.clone(),
        networks: (run.networks.offsets.clone(), run.networks.contacts.clone()),
        settling,
        withdrawal_wall_time,
    }
}

/// The outcome of the finished run in `folder`, read back (for `--resume`); refused,
/// naming its `run.ron`, when it is a run of another scene or another engine.
fn finished_outcome(
    folder: &RunFolder,
    scene: &Scene,
    source: &Source,
) -> Result<CdOutcome, CdError> {
    let info = folder.read_info()?;
    if &info.scene != scene || &info.source != source {
        return Err(RecordError::Invalid {
            path: folder.file(files::RUN),
            reason: "a finished run of another scene, state 0 or engine settings; pass --force \
                     to overwrite it, or --out to write elsewhere"
                .into(),
        }
        .into());
    }
    let steps = folder.read_steps()?;
    let path = folder.file(SOLVER_TABLE);
    let solver = csv::Reader::from_path(&path)
        .and_then(|mut r| r.deserialize().collect::<Result<Vec<SolverRow>, _>>())
        .map_err(|e| crate::output::record_error::invalid(&path, e.to_string()))?;
    Ok(CdOutcome {
        info,
        steps,
        solver,
    })
}

/// A progress line every 1000 time steps of a long settling, with `--log`: the solver's
/// work, and the fastest point at the last time step (what keeps the pile from rest).
fn progress_lines(lines: bool, what: &'static str) -> impl FnMut(&StepReport, Fastest) {
    let mut n = 0usize;
    let mut sweeps = 0usize;
    let t0 = Instant::now();
    move |r, fastest| {
        n += 1;
        sweeps += r.solve.iterations;
        if lines && n.is_multiple_of(1000) {
            eprintln!(
                "  {what}: {n} time steps, {:.1} sweeps each, {} active contacts, {:.1} ms each; \
                 fastest point {:.3} d_g/s, of a {} at ({:.1}, {:.1})",
                sweeps as f64 / n as f64,
                r.active,
                t0.elapsed().as_secs_f64() * 1e3 / n as f64,
                fastest.speed,
                if fastest.lid { "lid" } else { "disc" },
                fastest.centre[0],
                fastest.centre[1]
            );
        }
    }
}

/// The line of a rest state, with `--log`.
fn say(run: &InProgress, step: usize, steps: usize) {
    let (r, s) = (&run.rows[step], &run.solver[step]);
    eprintln!(
        "{} {step}/{steps}: N_A {}, {} time steps ({:.4} s), {:.1} s wall ({:.2} ms a time \
         step), sweeps {:.1} mean / {} max, {} unconverged, {:.0} active contacts{}",
        if step == 0 { "state" } else { "step" },
        r.avalanche_size,
        r.substeps,
        r.sim_time,
        r.wall_time,
        s.wall_time_per_time_step * 1e3,
        s.mean_iterations,
        s.max_iterations,
        s.unconverged,
        s.mean_active_contacts,
        if r.settled { "" } else { ", UNSETTLED" }
    );
}

/// Records rest state `step`, reached by `settling` since `t0`.
fn record(
    scene: &Scene,
    run: &mut InProgress,
    step: usize,
    settling: &Settling,
    wall_time: f64,
    kept: ContactsKept,
) {
    let positions = run.cell.disc_positions();
    let radii = run.cell.disc_radii();
    // SPEC: N_A counts the discs that moved farther than the intruder's step.
    let n_a = match run.states.last() {
        Some(prev) => avalanche_size(prev, &positions, scene.intruder.step),
        None => 0,
    };
    let o = overlaps(&positions, &radii, &run.cell.boundaries(scene));
    run.rows.push(StepRow {
        step,
        tip_y: run.cell.tip_y(),
        substeps: settling.time_steps,
        sim_time: settling.sim_time,
        wall_time,
        avalanche_size: n_a,
        settled: settling.settled,
        max_overlap: o.max,
        mean_overlap: o.mean,
        rest_speed: settling.rest_speed,
    });
    let contacts = run.cell.contacts(weight_unit(scene));
    let t = settling.time_steps.max(1) as f64;
    run.solver.push(SolverRow {
        step,
        time_steps: settling.time_steps,
        iterations: settling.iterations,
        mean_iterations: settling.iterations as f64 / t,
        max_iterations: settling.max_iterations,
        unconverged: settling.unconverged,
        mean_active_contacts: settling.active_contacts as f64 / t,
        contacts_at_rest: contacts.len(),
        projections: settling.projections,
        max_projected_overlap: settling.max_projected_overlap,
        wall_time_per_time_step: wall_time / t,
    });
    run.states.push(positions);
    run.lid_states.push(run.cell.lid_bottoms());
    if kept != ContactsKept::None {
        let tip_y = run.cell.tip_y();
        let lids = scene.lids.count;
        run.loads
            .push(loads::state_loads(scene, step, &contacts, lids, tip_y));
        run.networks
            .push_kept(kept, step, scene.intruder.steps, &contacts);
    }
}

/// The finished run's totals and provenance, and every file of its folder.
fn write_run(
    scene: &Scene,
    folder: &RunFolder,
    run: &InProgress,
    source: Source,
    withdrawal_wall_time: f64,
    kept: ContactsKept,
) -> Result<RunInfo, CdError> {
    let rows = &run.rows;
    let totals = crate::sim::run_state::totals_of(
        rows,
        (rows[0].wall_time, rows[0].substeps, rows[0].settled),
        withdrawal_wall_time,
    );
    let radii = run.cell.disc_radii();
    let info = RunInfo {
        scene: scene.clone(),
        intruder_version: crate::output::run_record::INTRUDER_VERSION.into(),
        rapier2d_version: ENGINE.into(),
        states: run.states.len(),
        discs: radii.len(),
        totals,
        source,
        contacts: Some(kept),
    };
    folder.write_positions(&run.states)?;
    if kept == ContactsKept::None {
        for name in crate::output::contacts::files::ALL {
            let _ = std::fs::remove_file(folder.file(name));
        }
    } else {
        crate::output::contacts::write_networks(&folder.dir, &run.networks)?;
        crate::output::contacts::write_loads(&folder.dir, &run.loads)?;
    }
    folder.write_radii(&radii)?;
    folder.write_lids(&run.lid_states)?;
    folder.write_steps(rows)?;
    crate::output::atomic::write_atomic(&folder.file(SOLVER_TABLE), |w| {
        let mut csv = csv::Writer::from_writer(w);
        for r in &run.solver {
            csv.serialize(r).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })
    .map_err(RecordError::from)?;
    folder.write_info(&info)?;
    Ok(info)
}
