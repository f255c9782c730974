//! The quasistatic withdrawal: build the packing (state 0), then for every step move the
//! intruder's tip down by one step length, hold it there and let the world run until every
//! disc and lid is at rest by the sleep rule, or until the scene's substep bound; record the
//! rest state. A step that reaches the bound is recorded as unsettled and counted, never hidden.

use crate::analysis::avalanches::sizes::avalanche_size;
use crate::analysis::forces::loads;
use crate::analysis::median;
use crate::input::scene::Scene;
use crate::output::contacts::{Contact, ContactsKept, Loads, Networks};
use crate::output::progress::bar;
use crate::output::record_error::RecordError;
use crate::output::run_folder::{RunFolder, RunInfo, StepRow, Totals};
use crate::output::sealed;
use crate::sim::contacts::overlaps;
use crate::sim::packing;
use crate::sim::world::World;
use std::path::{Path, PathBuf};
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

pub use crate::output::progress::Progress;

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
struct Checkpoint {
    scene: Scene,
    world: Vec<u8>,
    radii: Vec<f32>,
    states: Vec<Vec<[f32; 2]>>,
    lid_states: Vec<Vec<f32>>,
    rows: Vec<StepRow>,
    packing: PackingRecord,
    withdrawal_wall_time: f64,
    forces: CheckpointForces,
}

/// The forces of a checkpoint: the networks themselves are in [`CHECKPOINT_NETWORKS`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct CheckpointForces {
    kept: ContactsKept,
    loads: Vec<Loads>,
    saved: SavedNetworks,
}

/// How much of [`CHECKPOINT_NETWORKS`] holds networks of the run: its first `states`
/// networks, in its first `bytes` bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct SavedNetworks {
    states: usize,
    bytes: u64,
}

/// The forces recorded so far: which networks are kept, the network of every state
/// (empty when not kept), the loads of every state, and how many networks the checkpoints'
/// file holds. The networks lie end to end in one array rather than one list a state, so
/// that keeping them does not scatter allocations among the engine's (docs/decisions.md,
/// "`--contacts all` by default").
#[derive(Debug, Clone)]
struct ForceRecord {
    kept: ContactsKept,
    networks: Networks,
    loads: Vec<Loads>,
    saved: SavedNetworks,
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

/// A settled packing kept in the packing cache.
#[derive(serde::Serialize, serde::Deserialize)]
struct CachedPacking {
    world: Vec<u8>,
    radii: Vec<f32>,
    packing: PackingRecord,
}

/// What defines a packing: everything of the scene that the deposit depends on, and the
/// versions that made it. Solver bounds of the withdrawal (`max_substeps`), the number and
/// length of steps and the output folder do not enter, so runs that differ only in those
/// share a packing; anything else makes another packing.
#[derive(serde::Serialize)]
struct PackingKey<'a> {
    seed: u64,
    discs: &'a crate::input::scene::Discs,
    cell: &'a crate::input::scene::Cell,
    intruder_width: f64,
    tip_height: f64,
    lids: &'a crate::input::scene::Lids,
    material: &'a crate::input::scene::Material,
    solver: crate::input::scene::Solver,
    /// The preparation, left out for `Rain` so that its packings keep the key they had
    /// before protocols could be chosen.
    #[serde(skip_serializing_if = "Option::is_none")]
    packing: Option<crate::input::scene::Preparation>,
    intruder_version: &'a str,
    rapier2d_version: &'a str,
    rand_version: &'a str,
}

/// What of a preparation makes its packing: nothing for `Rain` (its fields do not enter),
/// the friction for `Deposit`, the friction, the time and the press speed for `Tilt`.
fn preparation_key(
    p: &crate::input::scene::Preparation,
) -> Option<crate::input::scene::Preparation> {
    use crate::input::scene::{Preparation, Protocol};
    match p.protocol {
        Protocol::Rain => None,
        Protocol::Deposit => Some(Preparation {
            tilt_time: 0.0,
            press_speed: 0.0,
            ..p.clone()
        }),
        Protocol::Tilt => Some(p.clone()),
    }
}

/// File of a scene's packing in the packing cache `dir`.
pub fn packing_cache_file(scene: &Scene, dir: &std::path::Path) -> PathBuf {
    use sha2::Digest;
    let key = PackingKey {
        seed: scene.seed,
        discs: &scene.discs,
        cell: &scene.cell,
        intruder_width: scene.intruder.width,
        tip_height: scene.intruder.tip_height,
        lids: &scene.lids,
        material: &scene.material,
        solver: crate::input::scene::Solver {
            max_substeps: 0,
            ..scene.solver.clone()
        },
        packing: preparation_key(&scene.packing),
        intruder_version: crate::output::run_folder::INTRUDER_VERSION,
        rapier2d_version: crate::output::run_folder::RAPIER_VERSION,
        rand_version: crate::output::run_folder::RAND_VERSION,
    };
    let text = ron::to_string(&key).expect("a packing key always serialises");
    let digest = sha2::Sha256::digest(text.as_bytes());
    let hex: String = digest[..8].iter().map(|b| format!("{b:02x}")).collect();
    dir.join(format!("{}-seed-{}-{hex}.packing", scene.name, scene.seed))
}

/// State 0: from the packing cache when it holds this scene's packing, else built (and
/// stored in the cache).
fn packing(
    scene: &Scene,
    options: &RunOptions,
) -> Result<(World, Vec<f32>, PackingRecord), RunError> {
    let cache_file = options
        .packing_cache
        .as_ref()
        .map(|d| packing_cache_file(scene, d));
    if let Some(file) = &cache_file {
        if let Ok(bytes) = std::fs::read(file) {
            // An unreadable cache entry is rebuilt, never trusted, and said so.
            match cached_packing(&bytes) {
                Ok((world, c)) => {
                    if options.progress == Progress::Lines {
                        eprintln!("packing: from the cache {}", file.display());
                    }
                    return Ok((world, c.radii, c.packing));
                }
                Err(why) => eprintln!(
                    "packing: the cache entry {} is unreadable ({why}); building the packing again",
                    file.display()
                ),
            }
        }
    }
    let packing_bar = bar(
        options.progress,
        crate::sim::protocol::max_substeps(scene) as u64,
        "packing   [{bar:40}] {pos}/{len} substeps  {msg}  {elapsed_precise}",
    );
    let started = Instant::now();
    let built = packing::build(scene, |substeps, awake| {
        packing_bar.set_position(substeps as u64);
        packing_bar.set_message(format!("{awake} bodies moving"));
    });
    packing_bar.finish_and_clear();
    let record = PackingRecord {
        wall_time: started.elapsed().as_secs_f64(),
        substeps: built.settling.substeps,
        settled: built.settling.settled,
        rest_speed: built.settling.rest_speed,
    };
    if options.progress == Progress::Lines {
        eprintln!(
            "packing: {} substeps, {:.1} s{}",
            record.substeps,
            record.wall_time,
            if record.settled { "" } else { ", UNSETTLED" }
        );
    }
    if let (Some(file), true) = (&cache_file, record.settled) {
        let cached = CachedPacking {
            world: built.world.save(),
            radii: built.radii.clone(),
            packing: record,
        };
        let bytes = sealed::seal(
            sealed::PACKING,
            &postcard::to_stdvec(&cached).expect("a packing always serialises"),
        );
        if let Some(dir) = file.parent() {
            std::fs::create_dir_all(dir).map_err(|source| RecordError::Io {
                path: dir.to_owned(),
                source,
            })?;
        }
        crate::output::atomic::write_atomic(file, |w| std::io::Write::write_all(w, &bytes))?;
    }
    Ok((built.world, built.radii, record))
}

/// State 0 of a scene as `run` makes it: the packing from the cache when it holds this
/// scene's, else built (and stored in the cache). Returns the world at rest, the radii and
/// how the packing was made.
pub fn state0(
    scene: &Scene,
    options: &RunOptions,
) -> Result<(World, Vec<f32>, PackingRecord), RunError> {
    let (mut world, radii, record) = packing(scene, options)?;
    world.apply_solver(scene);
    Ok((world, radii, record))
}

/// A packing-cache entry and its world, or why it cannot be used.
fn cached_packing(bytes: &[u8]) -> Result<(World, CachedPacking), String> {
    let payload = sealed::open(sealed::PACKING, bytes).map_err(|e| e.to_string())?;
    let c: CachedPacking = postcard::from_bytes(payload)
        .map_err(|e| format!("not a packing of this version of intruder: {e}"))?;
    let world = World::restore(&c.world).map_err(|e| e.to_string())?;
    Ok((world, c))
}

/// How to go on when a checkpoint cannot be used.
const START_AFRESH: &str =
    "to start the run afresh, run the same command with --force instead of --resume";

/// The refusal of an unusable checkpoint at `path`.
fn bad_checkpoint(path: &Path, why: impl std::fmt::Display) -> RunError {
    RunError::Record(RecordError::Invalid {
        path: path.to_owned(),
        reason: format!("{why}; {START_AFRESH}"),
    })
}

fn read_checkpoint(folder: &RunFolder, scene: &Scene) -> Result<Option<Checkpoint>, RunError> {
    let path = folder.file(CHECKPOINT);
    let Ok(bytes) = std::fs::read(&path) else {
        return Ok(None);
    };
    let payload = sealed::open(sealed::CHECKPOINT, &bytes).map_err(|e| bad_checkpoint(&path, e))?;
    let c: Checkpoint = postcard::from_bytes(payload).map_err(|e| {
        bad_checkpoint(
            &path,
            format!("a checkpoint of another version of intruder ({e})"),
        )
    })?;
    if &c.scene != scene {
        return Err(RunError::OtherScene(path));
    }
    Ok(Some(c))
}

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

/// A run in progress: the world and everything recorded so far.
struct InProgress {
    world: World,
    radii: Vec<f32>,
    packing: PackingRecord,
    states: Vec<Vec<[f32; 2]>>,
    lid_states: Vec<Vec<f32>>,
    rows: Vec<StepRow>,
    withdrawal_wall_time: f64,
    forces: ForceRecord,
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

/// Refuses to start afresh over the checkpoint of an interrupted run (unasked, its progress
/// would be thrown away), saying which state it holds and whose run it is.
fn refuse_a_checkpoint(folder: &RunFolder, scene: &Scene) -> Result<(), RunError> {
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
fn finished_before(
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
fn from_checkpoint(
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
fn read_networks(folder: &RunFolder, saved: SavedNetworks) -> Result<Networks, RunError> {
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
fn save_networks(folder: &RunFolder, f: &ForceRecord) -> Result<SavedNetworks, RunError> {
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
        bytes.extend(sealed::seal(
            sealed::NETWORK,
            &postcard::to_stdvec(n).expect("a network always serialises"),
        ));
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
    let m = &scene.material;
    let cap_centre_y = run.world.tip_y() - scene.intruder.width / 2.0;
    f.loads.push(loads::loads(
        step,
        &contacts,
        run.lid_states[0].len(),
        cap_centre_y,
        |a, b| loads::friction_between(a, b, m.friction, m.wall_friction),
    ));
    if f.kept.keeps(step, scene.intruder.steps) {
        f.networks.push(&contacts);
    } else {
        f.networks.push(&[]);
    }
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

/// A checkpoint of the state reached so far.
fn write_checkpoint(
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
    let bytes = sealed::seal(
        sealed::CHECKPOINT,
        &postcard::to_stdvec(&c).expect("a checkpoint always serialises"),
    );
    crate::output::atomic::write_atomic(&folder.file(CHECKPOINT), |w| {
        std::io::Write::write_all(w, &bytes)
    })?;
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
    let step_rows = &rows[1..];
    let withdrawal_substeps: usize = step_rows.iter().map(|r| r.substeps).sum();
    let totals = Totals {
        packing_wall_time: packing.wall_time,
        packing_substeps: packing.substeps,
        packing_settled: packing.settled,
        withdrawal_wall_time: run.withdrawal_wall_time,
        withdrawal_substeps,
        unsettled_steps: step_rows.iter().filter(|r| !r.settled).count(),
        median_step_wall_time: median(step_rows.iter().map(|r| r.wall_time)).unwrap_or(0.0),
        max_step_wall_time: step_rows.iter().map(|r| r.wall_time).fold(0.0, f64::max),
        median_step_substeps: median(step_rows.iter().map(|r| r.substeps as f64)).unwrap_or(0.0),
        wall_time_per_substep: if withdrawal_substeps > 0 {
            step_rows.iter().map(|r| r.wall_time).sum::<f64>() / withdrawal_substeps as f64
        } else {
            0.0
        },
        max_overlap: rows.iter().map(|r| r.max_overlap).fold(0.0, f32::max),
    };
    let info = RunInfo {
        scene: scene.clone(),
        intruder_version: crate::output::run_folder::INTRUDER_VERSION.into(),
        rapier2d_version: crate::output::run_folder::RAPIER_VERSION.into(),
        states: run.states.len(),
        discs: run.radii.len(),
        totals,
        source: crate::output::run_folder::Source::Simulation,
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
