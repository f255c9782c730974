//! The checkpoint of a run in progress: the world and the rest states so far, written
//! every few steps (and the contact networks beside it), read back by `--resume` and
//! refused otherwise, so a killed run continues where it stopped, bit for bit.

use super::run_state::{
    ForceRecord, InProgress, PackingRecord, RunError, RunOptions, RunOutcome, SavedNetworks,
};
use crate::input::scene::Scene;
use crate::output::contacts::{Contact, ContactsKept, Loads, Networks};
use crate::output::record_error::RecordError;
use crate::output::run_folder::RunFolder;
use crate::output::run_record::StepRow;
use crate::output::sealed;
use crate::sim::world::World;
use std::path::Path;

/// Name of the checkpoint file in a run folder while the run is in progress.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Name of the file beside the checkpoint that holds the contact networks recorded so far:
/// one sealed envelope per rest state, appended at each checkpoint, so that each network is
/// written once rather than with every checkpoint. The checkpoint says how many states and
/// bytes of it are its own; whatever lies beyond was written for a checkpoint that never
/// came, and is cut off.
pub const CHECKPOINT_NETWORKS: &str = "checkpoint-networks.bin";

/// Everything a run in progress needs to continue exactly where it was: written to
/// `checkpoint.bin` (atomically) as the run goes, removed when it is finished.
#[derive(serde::Serialize, serde::Deserialize)]
pub(super) struct Checkpoint {
    pub(super) scene: Scene,
    pub(super) world: Vec<u8>,
    pub(super) radii: Vec<f32>,
    pub(super) states: Vec<Vec<[f32; 2]>>,
    pub(super) lid_states: Vec<Vec<f32>>,
    pub(super) rows: Vec<StepRow>,
    pub(super) packing: PackingRecord,
    pub(super) withdrawal_wall_time: f64,
    pub(super) forces: CheckpointForces,
}

/// The forces of a checkpoint: the networks themselves are in [`CHECKPOINT_NETWORKS`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct CheckpointForces {
    pub(super) kept: ContactsKept,
    pub(super) loads: Vec<Loads>,
    pub(super) saved: SavedNetworks,
}

/// How to go on when a checkpoint cannot be used.
pub(super) const START_AFRESH: &str =
    "to start the run afresh, run the same command with --force instead of --resume";

/// The refusal of an unusable checkpoint at `path`.
pub(super) fn bad_checkpoint(path: &Path, why: impl std::fmt::Display) -> RunError {
    RunError::Record(RecordError::Invalid {
        path: path.to_owned(),
        reason: format!("{why}; {START_AFRESH}"),
    })
}

pub(super) fn read_checkpoint(
    folder: &RunFolder,
    scene: &Scene,
) -> Result<Option<Checkpoint>, RunError> {
    let path = folder.file(CHECKPOINT);
    let Some(c) = sealed::read_value::<Checkpoint>(sealed::CHECKPOINT, &path)
        .map_err(|e| bad_checkpoint(&path, e))?
    else {
        return Ok(None);
    };
    if &c.scene != scene {
        return Err(RunError::OtherScene(path));
    }
    Ok(Some(c))
}

/// Refuses to start afresh over the checkpoint of an interrupted run (unasked, its progress
/// would be thrown away), saying which state it holds and whose run it is.
pub(super) fn refuse_a_checkpoint(folder: &RunFolder, scene: &Scene) -> Result<(), RunError> {
    let path = folder.file(CHECKPOINT);
    if !path.exists() {
        return Ok(());
    }
    let held = match read_checkpoint(folder, scene) {
        Ok(Some(c)) => format!(
            "holds the checkpoint of an interrupted run of this scene at state {} of {}",
            c.states.len() - 1,
            scene.intruder.steps
        ),
        Ok(None) => return Ok(()),
        Err(RunError::OtherScene(_)) => {
            "holds the checkpoint of an interrupted run of another scene (or seed)".to_string()
        }
        Err(_) => "holds a checkpoint that cannot be read".to_string(),
    };
    Err(RunError::Interrupted { path, held })
}

/// A finished run already in the folder: its outcome with `resume`, refused otherwise;
/// `None` when there is none, or `force` asks to redo it.
pub(super) fn finished_before(
    folder: &RunFolder,
    scene: &Scene,
    options: &RunOptions,
) -> Result<Option<RunOutcome>, RunError> {
    if !folder.is_finished() || options.force {
        return Ok(None);
    }
    if !options.resume {
        return Err(RunError::Finished(options.dir.clone()));
    }
    let info = folder.read_info()?;
    if &info.scene != scene {
        return Err(RunError::OtherScene(
            folder.file(crate::output::run_folder::files::RUN),
        ));
    }
    let steps = folder.read_steps()?;
    Ok(Some(RunOutcome {
        info,
        steps,
        resumed_from: None,
        already_finished: true,
    }))
}

/// The run as its checkpoint left it; refused if it kept other contact networks than
/// `contacts` asks for (the finished run would keep some states' networks and not others).
pub(super) fn from_checkpoint(
    c: Checkpoint,
    folder: &RunFolder,
    contacts: ContactsKept,
) -> Result<InProgress, RunError> {
    if c.forces.kept != contacts {
        return Err(RunError::Record(RecordError::Invalid {
            path: folder.file(CHECKPOINT),
            reason: format!(
                "this run was started with --contacts {}; resume it with the same, or {START_AFRESH}",
                c.forces.kept.name()
            ),
        }));
    }
    let world =
        World::restore(&c.world).map_err(|e| bad_checkpoint(&folder.file(CHECKPOINT), e))?;
    let networks = read_networks(folder, c.forces.saved)?;
    Ok(InProgress {
        world,
        radii: c.radii,
        packing: c.packing,
        states: c.states,
        lid_states: c.lid_states,
        rows: c.rows,
        withdrawal_wall_time: c.withdrawal_wall_time,
        forces: ForceRecord {
            kept: c.forces.kept,
            networks,
            loads: c.forces.loads,
            saved: c.forces.saved,
        },
    })
}

/// The networks a checkpoint saved: the first `saved.states` envelopes of
/// [`CHECKPOINT_NETWORKS`].
pub(super) fn read_networks(
    folder: &RunFolder,
    saved: SavedNetworks,
) -> Result<Networks, RunError> {
    let mut networks = Networks::from_states(std::iter::empty());
    if saved.states == 0 {
        return Ok(networks);
    }
    let path = folder.file(CHECKPOINT_NETWORKS);
    let bytes = std::fs::read(&path).map_err(|e| {
        bad_checkpoint(
            &path,
            format!("the checkpoint's networks are unreadable ({e})"),
        )
    })?;
    let Some(mut rest) = bytes.get(..saved.bytes as usize) else {
        return Err(bad_checkpoint(
            &path,
            format!(
                "truncated: {} bytes, the checkpoint's {} networks take {}",
                bytes.len(),
                saved.states,
                saved.bytes
            ),
        ));
    };
    while !rest.is_empty() {
        let state = networks.states();
        let (payload, after) = sealed::open_first(sealed::NETWORK, rest)
            .map_err(|e| bad_checkpoint(&path, format!("state {state}: {e}")))?;
        let network: Vec<Contact> = postcard::from_bytes(payload).map_err(|e| {
            bad_checkpoint(
                &path,
                format!("state {state}: a network of another version of intruder ({e})"),
            )
        })?;
        networks.push(&network);
        rest = after;
    }
    if networks.states() != saved.states {
        return Err(bad_checkpoint(
            &path,
            format!(
                "{} networks where the checkpoint saved {}",
                networks.states(),
                saved.states
            ),
        ));
    }
    Ok(networks)
}

/// Appends the networks recorded since the last checkpoint to [`CHECKPOINT_NETWORKS`]
/// (cut first to what the last checkpoint saved), flushed to disk before the checkpoint
/// that counts them is written.
pub(super) fn save_networks(
    folder: &RunFolder,
    f: &ForceRecord,
) -> Result<SavedNetworks, RunError> {
    use std::io::{Seek, Write};
    if f.saved.states == f.networks.states() {
        return Ok(f.saved);
    }
    let path = folder.file(CHECKPOINT_NETWORKS);
    let io = |source| {
        RunError::Record(RecordError::Io {
            path: path.clone(),
            source,
        })
    };
    let mut bytes = Vec::new();
    for k in f.saved.states..f.networks.states() {
        let n = f.networks.state(k);
        bytes.extend(sealed::seal_value(sealed::NETWORK, &n));
    }
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io)?;
    file.set_len(f.saved.bytes).map_err(io)?;
    file.seek(std::io::SeekFrom::End(0)).map_err(io)?;
    file.write_all(&bytes).map_err(io)?;
    file.sync_data().map_err(io)?;
    Ok(SavedNetworks {
        states: f.networks.states(),
        bytes: f.saved.bytes + bytes.len() as u64,
    })
}

/// A checkpoint of the state reached so far.
pub(super) fn write_checkpoint(
    scene: &Scene,
    folder: &RunFolder,
    run: &mut InProgress,
    withdrawal_wall_time: f64,
) -> Result<(), RunError> {
    run.forces.saved = save_networks(folder, &run.forces)?;
    let c = Checkpoint {
        scene: scene.clone(),
        world: run.world.save(),
        radii: run.radii.clone(),
        states: run.states.clone(),
        lid_states: run.lid_states.clone(),
        rows: run.rows.clone(),
        packing: run.packing,
        withdrawal_wall_time,
        forces: CheckpointForces {
            kept: run.forces.kept,
            loads: run.forces.loads.clone(),
            saved: run.forces.saved,
        },
    };
    let bytes = sealed::seal_value(sealed::CHECKPOINT, &c);
    crate::output::atomic::write_atomic(&folder.file(CHECKPOINT), |w| {
        std::io::Write::write_all(w, &bytes)
    })?;
    Ok(())
}
