//! The quasistatic withdrawal: build the packing (state 0), then for every step move the
//! intruder's tip down by one step length, hold it there and let the world run until every
//! disc and lid is at rest by the sleep rule, or until the scene's substep bound; record the
//! rest state. A step that reaches the bound is recorded as unsettled and counted, never hidden.

use super::checkpoint::{
    finished_before, from_checkpoint, read_checkpoint, refuse_a_checkpoint, write_checkpoint,
    CHECKPOINT, CHECKPOINT_NETWORKS,
};
use super::packing_cache::packing;
use super::run_state::{
    ForceRecord, InProgress, PackingRecord, Progress, RunError, RunOptions, RunOutcome,
    SavedNetworks,
};
use crate::analysis::avalanches::sizes::avalanche_size;
use crate::analysis::forces::loads;
use crate::input::scene::Scene;
use crate::output::contacts::{ContactsKept, Networks};
use crate::output::progress::bar;
use crate::output::run_folder::RunFolder;
use crate::output::run_record::{RunInfo, StepRow};
use crate::sim::contacts::overlaps;
use crate::sim::packing;
use crate::sim::world::World;
use std::time::Instant;

/// Runs a scene: packing, withdrawal, and the run folder. Refuses to overwrite a finished
/// run unless `force` is set; with `resume`, skips a finished run and continues an
/// interrupted one from its last checkpoint, ending byte-identical to an uninterrupted run.
pub fn run(scene: &Scene, options: &RunOptions) -> Result<RunOutcome, RunError> {
    run_inner(scene, options, None)
}

/// Runs the withdrawal of a scene from a packing built beforehand (e.g. one packing per
/// seed restored with [`World::restore`] for every rung of a solver ladder):
/// `packing.settling` and `packing_wall_time` are recorded as state 0's, and the scene's
/// solver settings are applied to the world.
pub fn run_from(
    scene: &Scene,
    packing: packing::Packing,
    packing_wall_time: f64,
    options: &RunOptions,
) -> Result<RunOutcome, RunError> {
    let record = PackingRecord {
        wall_time: packing_wall_time,
        substeps: packing.settling.substeps,
        settled: packing.settling.settled,
        rest_speed: packing.settling.rest_speed,
    };
    run_inner(scene, options, Some((packing.world, packing.radii, record)))
}

fn run_inner(
    scene: &Scene,
    options: &RunOptions,
    given: Option<(World, Vec<f32>, PackingRecord)>,
) -> Result<RunOutcome, RunError> {
    let folder = RunFolder::new(&options.dir);
    if folder.is_finished() && !options.force && !options.resume {
        return Err(RunError::Finished(options.dir.clone()));
    }
    let lock = folder.lock()?;
    // What a killed writer left half-made goes: a resume finishes with no temporary files.
    crate::output::atomic::remove_temporaries(&folder.dir);
    if let Some(outcome) = finished_before(&folder, scene, options)? {
        lock.release_finished();
        return Ok(outcome);
    }
    if !options.force && !options.resume {
        refuse_a_checkpoint(&folder, scene)?;
    }
    if options.force {
        // The old record goes first, so a crash now cannot leave a mix of old and new files
        // that looks finished; an old checkpoint would resume another run.
        let _ = std::fs::remove_file(folder.file(crate::output::run_folder::files::RUN));
        let _ = std::fs::remove_file(folder.file(crate::output::run_folder::files::RUN_JSON));
        let _ = std::fs::remove_file(folder.file(CHECKPOINT));
        let _ = std::fs::remove_file(folder.file(CHECKPOINT_NETWORKS));
    }
    let checkpoint = if options.resume {
        read_checkpoint(&folder, scene)?
    } else {
        None
    };
    let resumed_from = checkpoint.as_ref().map(|c| c.states.len() - 1);
    let mut run = match checkpoint {
        Some(c) => from_checkpoint(c, &folder, options.contacts)?,
        None => from_packing(scene, options, given)?,
    };
    withdraw(scene, options, &folder, &mut run)?;
    let info = write_run(scene, &folder, &run)?;
    let _ = std::fs::remove_file(folder.file(CHECKPOINT));
    let _ = std::fs::remove_file(folder.file(CHECKPOINT_NETWORKS));
    lock.release_finished();
    Ok(RunOutcome {
        info,
        steps: run.rows,
        resumed_from,
        already_finished: false,
    })
}

/// The run at state 0: the given packing, or the cached or newly built one.
fn from_packing(
    scene: &Scene,
    options: &RunOptions,
    given: Option<(World, Vec<f32>, PackingRecord)>,
) -> Result<InProgress, RunError> {
    let (mut world, radii, packing) = match given {
        Some(p) => p,
        None => packing(scene, options)?,
    };
    // A cached packing may come from a scene with another step bound: the scene's own
    // solver settings hold from here on.
    world.apply_solver(scene);
    if world.contacts(World::weight_unit(scene)).is_empty() {
        return Err(RunError::NoContacts(options.dir.clone()));
    }
    let state0 = world.disc_positions();
    let o = overlaps(&state0, &radii, &world.boundaries(scene));
    let rows = vec![StepRow {
        step: 0,
        tip_y: world.tip_y(),
        substeps: packing.substeps,
        sim_time: world.time(),
        wall_time: packing.wall_time,
        avalanche_size: 0,
        settled: packing.settled,
        max_overlap: o.max,
        mean_overlap: o.mean,
        rest_speed: packing.rest_speed,
    }];
    let lids = vec![world.lid_boxes().iter().map(|b| b[2]).collect::<Vec<_>>()];
    let mut run = InProgress {
        world,
        radii,
        packing,
        states: vec![state0],
        lid_states: lids,
        rows,
        withdrawal_wall_time: 0.0,
        forces: ForceRecord {
            kept: options.contacts,
            networks: Networks::from_states(std::iter::empty()),
            loads: Vec::new(),
            saved: SavedNetworks::default(),
        },
    };
    record_forces(scene, &mut run, 0);
    Ok(run)
}

/// The forces of the rest state just reached, `step`: its loads, and its contact network
/// if it is kept (nothing with `--contacts none`).
fn record_forces(scene: &Scene, run: &mut InProgress, step: usize) {
    let f = &mut run.forces;
    if f.kept == ContactsKept::None {
        return;
    }
    let contacts = run.world.contacts(World::weight_unit(scene));
    let (tip_y, lids) = (run.world.tip_y(), run.lid_states[0].len());
    f.loads
        .push(loads::state_loads(scene, step, &contacts, lids, tip_y));
    f.networks
        .push_kept(f.kept, step, scene.intruder.steps, &contacts);
}

/// The withdrawal: every step not yet made, each settled to rest and recorded, with a
/// checkpoint at most every `checkpoint_interval` seconds.
fn withdraw(
    scene: &Scene,
    options: &RunOptions,
    folder: &RunFolder,
    run: &mut InProgress,
) -> Result<(), RunError> {
    let steps_bar = bar(
        options.progress,
        scene.intruder.steps as u64,
        "withdrawal [{bar:40}] {pos}/{len} steps  {msg}  eta {eta}",
    );
    let first = run.states.len();
    steps_bar.set_position((first - 1) as u64);
    steps_bar.reset_eta();
    let mut last_checkpoint: Option<Instant> = None;
    let started = Instant::now();
    let withdrawal_before = run.withdrawal_wall_time;
    for step in first..=scene.intruder.steps {
        if last_checkpoint.is_none_or(|t| t.elapsed().as_secs_f64() >= options.checkpoint_interval)
        {
            let elapsed = withdrawal_before + started.elapsed().as_secs_f64();
            write_checkpoint(scene, folder, run, elapsed)?;
            last_checkpoint = Some(Instant::now());
        }
        let t0 = Instant::now();
        let (n_a, settling) = take_step(scene, run, step);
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
    run.withdrawal_wall_time += started.elapsed().as_secs_f64();
    Ok(())
}

/// One step: the tip moves down, the pile settles, the rest state is recorded. Returns the
/// step's `N_A` and how it settled.
fn take_step(
    scene: &Scene,
    run: &mut InProgress,
    step: usize,
) -> (u32, crate::sim::world::Settling) {
    let t0 = Instant::now();
    let world = &mut run.world;
    let sim0 = world.time();
    world.move_tip_to(-(step as f64) * scene.intruder.step);
    let settling = world.settle(scene.solver.max_substeps, |_, _| {});
    let positions = world.disc_positions();
    // SPEC: N_A counts the discs that moved farther than the intruder's step.
    let n_a = avalanche_size(&run.states[step - 1], &positions, scene.intruder.step);
    let o = overlaps(&positions, &run.radii, &world.boundaries(scene));
    run.rows.push(StepRow {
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
    run.states.push(positions);
    run.lid_states
        .push(world.lid_boxes().iter().map(|b| b[2]).collect());
    record_forces(scene, run, step);
    (n_a, settling)
}

/// The finished run's totals and provenance, and every file of its folder.
fn write_run(scene: &Scene, folder: &RunFolder, run: &InProgress) -> Result<RunInfo, RunError> {
    let (rows, packing) = (&run.rows, &run.packing);
    let totals = crate::sim::run_state::totals_of(
        rows,
        (packing.wall_time, packing.substeps, packing.settled),
        run.withdrawal_wall_time,
    );
    let info = RunInfo {
        scene: scene.clone(),
        intruder_version: crate::output::run_record::INTRUDER_VERSION.into(),
        rapier2d_version: crate::output::run_record::RAPIER_VERSION.into(),
        states: run.states.len(),
        discs: run.radii.len(),
        totals,
        source: crate::output::run_record::Source::Simulation,
        contacts: Some(run.forces.kept),
    };
    folder.write_positions(&run.states)?;
    if run.forces.kept == ContactsKept::None {
        // Force files of an earlier run in this folder (overwritten with --force) would
        // otherwise be read as this run's.
        for name in crate::output::contacts::files::ALL {
            let _ = std::fs::remove_file(folder.file(name));
        }
    } else {
        crate::output::contacts::write_networks(&folder.dir, &run.forces.networks)?;
        crate::output::contacts::write_loads(&folder.dir, &run.forces.loads)?;
    }
    folder.write_radii(&run.radii)?;
    folder.write_lids(&run.lid_states)?;
    folder.write_steps(rows)?;
    folder.write_info(&info)?;
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::world::{DiscSpec, Settling};

    #[test]
    fn a_state_0_without_contacts_is_refused_naming_the_run() {
        // Discs held apart in mid-air, touching neither each other nor the cell: what a
        // rule of rest that stops falling discs would leave. Validation refuses the scene
        // values that lead there; this is the run's own guard behind it.
        let scene = Scene::default();
        let discs: Vec<DiscSpec> = (0..20)
            .map(|i| DiscSpec {
                radius: 0.5,
                position: [-20.0 + 2.0 * i as f32, 60.0],
            })
            .collect();
        let world = World::new(&scene, &discs, &[]);
        let packing = packing::Packing {
            world,
            radii: vec![0.5; discs.len()],
            settling: Settling {
                substeps: 1,
                settled: true,
                rest_speed: 0.0,
            },
        };
        let dir = tempfile::tempdir().unwrap();
        let run_dir = dir.path().join("run");
        let e = run_from(&scene, packing, 0.0, &RunOptions::new(&run_dir)).unwrap_err();
        assert!(matches!(e, RunError::NoContacts(_)), "{e}");
        let message = e.to_string();
        assert!(
            message.contains(&run_dir.display().to_string()),
            "{message}"
        );
        assert!(message.contains("no contact"), "{message}");
        assert!(!run_dir.join(crate::output::run_folder::files::RUN).exists());
    }
}
