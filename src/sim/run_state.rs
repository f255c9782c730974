//! A run of the withdrawal as its rooms share it: what it is asked ([`RunOptions`]), what
//! it holds while in progress ([`InProgress`]: the world, the rest states so far, its
//! forces and how its packing was made), what it gives ([`RunOutcome`]) and why it can
//! fail ([`RunError`]). The loop ([`super::withdrawal`]), its checkpoint and the packing
//! cache all read and write it; it uses none of them.

use crate::output::contacts::{ContactsKept, Loads, Networks};
use crate::output::record_error::RecordError;
use crate::output::run_record::{RunInfo, StepRow};
use crate::sim::world::World;
use std::path::PathBuf;

pub use crate::output::progress::Progress;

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
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// The run folder holds (part of) a run of another scene.
    #[error("{0}: belongs to a run of another scene (or seed); use another --out, or --force to start afresh")]
    OtherScene(PathBuf),
    /// State 0 came to rest without a single contact: the discs do not lie on one another
    /// or on anything, so no pile was made (a rule of rest so loose that the loose deposit
    /// counts as at rest, or masses the engine cannot hold).
    #[error("{}: state 0 has no contact at all: the discs rest on nothing, so the packing is no pile; \
             check the scene's solver.sleep_velocity and discs.density", .0.display())]
    NoContacts(PathBuf),
    /// The run folder holds the checkpoint of an interrupted run, and neither `resume` nor
    /// `force` says what to do with it.
    #[error("{}: {held}; pass --resume to continue it, or --force to start afresh (or another --out)", .path.display())]
    Interrupted {
        /// The checkpoint.
        path: PathBuf,
        /// What it holds, in words.
        held: String,
    },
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
    /// Continue an interrupted run from its checkpoint; skip a finished one.
    pub resume: bool,
    /// Folder of the packing cache (`None`: build the packing every time).
    pub packing_cache: Option<PathBuf>,
    /// Least wall-clock time between two checkpoints, s (0: after every step).
    pub checkpoint_interval: f64,
    /// Which rest states keep their contact network (`None`: no force files).
    pub contacts: ContactsKept,
}

impl RunOptions {
    /// A fresh run into `dir`: no overwrite, no resume, no cache, quiet, checkpoints every 10 s.
    pub fn new(dir: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            dir: dir.into(),
            force: false,
            progress: Progress::Quiet,
            resume: false,
            packing_cache: None,
            checkpoint_interval: DEFAULT_CHECKPOINT_INTERVAL,
            contacts: ContactsKept::default(),
        }
    }
}

/// Default least wall-clock time between checkpoints, s: at most this much work is lost
/// when a run is killed.
pub const DEFAULT_CHECKPOINT_INTERVAL: f64 = 10.0;

/// What a finished run leaves in memory besides its folder.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The provenance written to `run.ron`.
    pub info: RunInfo,
    /// The per-step table.
    pub steps: Vec<StepRow>,
    /// The state a resumed run continued from (`None`: started afresh).
    pub resumed_from: Option<usize>,
    /// The run was already finished (with `resume`): nothing was done.
    pub already_finished: bool,
}

/// A run in progress: the world and everything recorded so far.
pub(super) struct InProgress {
    pub(super) world: World,
    pub(super) radii: Vec<f32>,
    pub(super) packing: PackingRecord,
    pub(super) states: Vec<Vec<[f32; 2]>>,
    pub(super) lid_states: Vec<Vec<f32>>,
    pub(super) rows: Vec<StepRow>,
    pub(super) withdrawal_wall_time: f64,
    pub(super) forces: ForceRecord,
}

/// The forces recorded so far: which networks are kept, the network of every state
/// (empty when not kept), the loads of every state, and how many networks the checkpoints'
/// file holds. The networks lie end to end in one array rather than one list a state, so
/// that keeping them does not scatter allocations among the engine's (docs/decisions.md,
/// "`--contacts all` by default").
#[derive(Debug, Clone)]
pub(super) struct ForceRecord {
    pub(super) kept: ContactsKept,
    pub(super) networks: Networks,
    pub(super) loads: Vec<Loads>,
    pub(super) saved: SavedNetworks,
}

/// How the packing of a run was made.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct PackingRecord {
    /// Wall time of its making, s (of the first making, for a packing from the cache).
    pub wall_time: f64,
    /// Engine substeps its protocol took.
    pub substeps: usize,
    /// Whether every settling of its protocol came to rest within its bound.
    pub settled: bool,
    /// Residual speed at the accepted rest, `d_g`/s.
    pub rest_speed: f64,
}

/// How much of [`CHECKPOINT_NETWORKS`] holds networks of the run: its first `states`
/// networks, in its first `bytes` bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct SavedNetworks {
    pub(super) states: usize,
    pub(super) bytes: u64,
}

/// The totals of a finished run from its rows (`rows[0]` is state 0), how its packing was
/// made (wall time, substeps, settled) and the wall time of its withdrawal: what `run.ron`
/// records, alike for every engine.
pub fn totals_of(
    rows: &[crate::output::run_record::StepRow],
    (packing_wall_time, packing_substeps, packing_settled): (f64, usize, bool),
    withdrawal_wall_time: f64,
) -> crate::output::run_record::Totals {
    let step_rows = rows.get(1..).unwrap_or(&[]);
    let withdrawal_substeps: usize = step_rows.iter().map(|r| r.substeps).sum();
    crate::output::run_record::Totals {
        packing_wall_time,
        packing_substeps,
        packing_settled,
        withdrawal_wall_time,
        withdrawal_substeps,
        unsettled_steps: step_rows.iter().filter(|r| !r.settled).count(),
        median_step_wall_time: crate::analysis::median(step_rows.iter().map(|r| r.wall_time))
            .unwrap_or(0.0),
        max_step_wall_time: step_rows.iter().map(|r| r.wall_time).fold(0.0, f64::max),
        median_step_substeps: crate::analysis::median(step_rows.iter().map(|r| r.substeps as f64))
            .unwrap_or(0.0),
        wall_time_per_substep: if withdrawal_substeps > 0 {
            step_rows.iter().map(|r| r.wall_time).sum::<f64>() / withdrawal_substeps as f64
        } else {
            0.0
        },
        max_overlap: rows.iter().map(|r| r.max_overlap).fold(0.0, f32::max),
    }
}
