//! The checkpoint of a contact-dynamics run in progress: the system between two time steps
//! (inside a step's settling too, since a full-size step can take an hour of a core) and the
//! rest states recorded so far, written as the run goes, read back by `--resume` and refused
//! otherwise, so that a killed run continues where it stopped, bit for bit.

use super::rest::{Settler, SolverRow};
use super::settings::Settings;
use super::stepper::SavedSystem;
use crate::input::scene::Scene;
use crate::output::contacts::{Contact, Loads, Networks};
use crate::output::record_error::{invalid, RecordError};
use crate::output::run_folder::RunFolder;
use crate::output::run_record::StepRow;
use crate::output::sealed;
use serde::{Deserialize, Serialize};

/// Name of the checkpoint in a run folder while a contact-dynamics run is in progress.
pub const CHECKPOINT: &str = "checkpoint-cd.bin";

/// How to go on when a checkpoint cannot be used.
const START_AFRESH: &str =
    "to start the run afresh, run the same command with --force instead of --resume";

/// Everything a run in progress needs to continue exactly where it was.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The scene, with the seed of state 0.
    pub scene: Scene,
    /// The engine's settings.
    pub settings: Settings,
    /// Where state 0 came from, as `run.ron` records it.
    pub state0: String,
    /// The cell between two time steps: the system and the tip's height.
    pub cell: (SavedSystem, f64),
    /// The rest states so far: positions, lid bottoms, rows of `steps.csv` and of
    /// `contact_dynamics.csv`, loads and kept networks (offsets, contacts).
    pub states: Vec<Vec<[f32; 2]>>,
    /// Lid bottoms of each rest state so far.
    pub lid_states: Vec<Vec<f32>>,
    /// Rows of `steps.csv` so far.
    pub rows: Vec<StepRow>,
    /// Rows of `contact_dynamics.csv` so far.
    pub solver: Vec<SolverRow>,
    /// Loads of each rest state so far.
    pub loads: Vec<Loads>,
    /// The kept networks so far, as offsets and contacts.
    pub networks: (Vec<u64>, Vec<Contact>),
    /// The settling of the next rest state, if it had begun, with its wall time so far, s.
    pub settling: Option<(Settler, f64)>,
    /// Wall time of the withdrawal so far, s.
    pub withdrawal_wall_time: f64,
}

impl Checkpoint {
    /// The networks it holds.
    pub fn networks(&self) -> Networks {
        Networks {
            offsets: self.networks.0.clone(),
            contacts: self.networks.1.clone(),
        }
    }
}

/// Writes `c` as the folder's checkpoint, atomically.
pub fn write(folder: &RunFolder, c: &Checkpoint) -> Result<(), RecordError> {
    let bytes = sealed::seal_value(sealed::CD_CHECKPOINT, c);
    crate::output::atomic::write_atomic(&folder.file(CHECKPOINT), |w| {
        std::io::Write::write_all(w, &bytes)
    })?;
    Ok(())
}

/// The folder's checkpoint, if it has one; refused, naming the file, when it is damaged,
/// of another version, or of a run of another scene, engine settings or state 0 (whose
/// origin is `state0`).
pub fn read(
    folder: &RunFolder,
    scene: &Scene,
    settings: &Settings,
    state0: &str,
) -> Result<Option<Checkpoint>, RecordError> {
    let path = folder.file(CHECKPOINT);
    let Some(c) = sealed::read_value::<Checkpoint>(sealed::CD_CHECKPOINT, &path)
        .map_err(|e| invalid(&path, format!("{e}; {START_AFRESH}")))?
    else {
        return Ok(None);
    };
    let other = if &c.scene != scene {
        Some("another scene (or seed)".to_string())
    } else if &c.settings != settings {
        Some(format!(
            "other engine settings (the checkpoint's against this command's: {})",
            c.settings.differences(settings).join(", ")
        ))
    } else if c.state0 != state0 {
        Some("another state 0".to_string())
    } else {
        None
    };
    if let Some(what) = other {
        return Err(invalid(
            &path,
            format!("the checkpoint of a run of {what}; resume with the command that started it, or {START_AFRESH}"),
        ));
    }
    Ok(Some(c))
}

/// Removes the checkpoint of a finished run.
pub fn remove(folder: &RunFolder) {
    let _ = std::fs::remove_file(folder.file(CHECKPOINT));
}
