//! What a run records of itself: `run.ron` (and `run.json`), the resolved scene, the
//! source that made the run (rapier2d, the DEM, contact dynamics or an experiment's
//! tracks) with its versions and settings, and the totals; and each row of `steps.csv`.
//! The run folder ([`super::run_folder`]) writes and reads them.

use crate::input::scene::Scene;
use serde::{Deserialize, Serialize};

/// Version of this program, recorded in every run.
pub const INTRUDER_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Version of the rigid-body engine that this program was built with (read from Cargo.lock
/// by build.rs), recorded in every run.
pub const RAPIER_VERSION: &str = env!("RAPIER2D_VERSION");

/// Version of the `rand` crate whose `StdRng` draws the packings (read from Cargo.lock by
/// build.rs): `StdRng`'s stream may change between its releases, so the packing cache's key
/// holds it.
pub const RAND_VERSION: &str = env!("RAND_VERSION");

/// One row of the per-step table: how rest state `step` was reached and what it is like.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRow {
    /// Index of the rest state (0: the settled packing, before any step).
    pub step: usize,
    /// Height of the intruder's tip, `d_g`.
    pub tip_y: f64,
    /// Engine substeps taken to reach this rest.
    pub substeps: usize,
    /// Simulated time of the settling, s.
    pub sim_time: f64,
    /// Wall-clock time of the settling, s.
    pub wall_time: f64,
    /// Avalanche size `N_A`: discs that moved more than one intruder step since the previous
    /// rest state (0 for state 0).
    pub avalanche_size: u32,
    /// Whether every disc and lid came to rest within the scene's substep bound.
    pub settled: bool,
    /// Largest disc overlap at rest (disc-disc or disc-boundary), `d_g`.
    pub max_overlap: f32,
    /// Mean overlap of the overlapping contacts at rest, `d_g`.
    pub mean_overlap: f32,
    /// Residual speed at the accepted rest, `d_g`/s: the largest disc or lid speed on the
    /// last substep before the sleep rule stopped every body (see `world::Settling`).
    /// Absent from the tables of older runs, read as 0.
    #[serde(default)]
    pub rest_speed: f64,
}

/// Totals of a run, for the record and for the summary printed at its end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Totals {
    /// Wall-clock time of the packing (deposit and settling), s.
    pub packing_wall_time: f64,
    /// Substeps of the packing's settling.
    pub packing_substeps: usize,
    /// Whether the packing came to rest within its bound.
    pub packing_settled: bool,
    /// Wall-clock time of the withdrawal (all steps), s.
    pub withdrawal_wall_time: f64,
    /// Substeps of the withdrawal.
    pub withdrawal_substeps: usize,
    /// Steps that did not reach rest within the bound.
    pub unsettled_steps: usize,
    /// Median wall-clock time of a quasistatic step to rest, s.
    pub median_step_wall_time: f64,
    /// Longest wall-clock time of a quasistatic step to rest, s.
    pub max_step_wall_time: f64,
    /// Median substeps per quasistatic step.
    pub median_step_substeps: f64,
    /// Mean wall-clock time of one engine substep during the withdrawal, s.
    pub wall_time_per_substep: f64,
    /// Largest overlap seen at any rest state, `d_g`.
    pub max_overlap: f32,
}

/// `run.ron`: the provenance of a finished run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The fully resolved scene (its `seed` is the seed of this run).
    pub scene: Scene,
    /// Version of intruder that made the run.
    pub intruder_version: String,
    /// Version of rapier2d that made the run.
    pub rapier2d_version: String,
    /// Number of rest states recorded (steps + 1).
    pub states: usize,
    /// Number of discs.
    pub discs: usize,
    /// Totals of the run.
    pub totals: Totals,
    /// Where the run came from. A simulation's `run.ron` does not write it (and reads as a
    /// simulation without it), so simulated run folders stay as they were.
    #[serde(default, skip_serializing_if = "Source::is_simulation")]
    pub source: Source,
    /// Which rest states kept their contact network (`--contacts`); absent from the
    /// records of runs made before forces were recorded, of imports and of DEM runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<crate::output::contacts::ContactsKept>,
}

/// Where a run folder's states came from: the engine, an experiment's tracks imported by
/// `intruder import` ([`crate::import`]), or the DEM yardstick ([`crate::dem`]). One per run: the size of its variants does not
/// matter, and a boxed variant would nest one more pair of brackets in `run.ron`.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum Source {
    /// Simulated by this program (the scene and seed make it again).
    #[default]
    Simulation,
    /// Imported from an experiment's particle tracks.
    Experiment {
        /// The tracks file's name (trackpy's linked table).
        tracks: String,
        /// SHA-256 of the tracks file, hex.
        tracks_sha256: String,
        /// The calibration the tracks were imported with, as parsed.
        calibration: crate::input::calibration::Calibration,
        /// The frame of each rest state, in order.
        frames: Vec<u64>,
        /// Gaps of at most this many rest states were filled linearly (`None`: nothing was
        /// interpolated; unseen discs are NaN).
        interpolated_gaps: Option<usize>,
        /// Positions filled by interpolation.
        interpolated_positions: usize,
        /// Rows (detections) of the tracks file, rest frames or not.
        detections: usize,
        /// Discs detected in each rest state (before any interpolation).
        discs_seen_per_state: Vec<usize>,
    },
    /// Computed by an independent discrete-element code, the DEM yardstick
    /// ([`crate::dem`]): `intruder export --lammps` wrote its deck from a state 0 of this
    /// program, `dem/driver.py` ran it and wrote this folder.
    Dem {
        /// The code, `LAMMPS`.
        engine: String,
        /// Its version as it reports itself (LAMMPS: the date of the release, `20250722`).
        version: String,
        /// Its contact model and every setting of the run.
        settings: DemSettings,
    },
    /// Computed by this program's contact-dynamics engine, the study's own contact law
    /// ([`crate::contact_dynamics`]), from a state 0 of a rapier run.
    ContactDynamics {
        /// The method and every setting of the run.
        settings: ContactDynamicsSettings,
    },
}

/// The method and settings of a contact-dynamics run ([`Source::ContactDynamics`]), in the
/// run's units: lengths in `d_g`, times in s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactDynamicsSettings {
    /// The contact law and time stepping, in words.
    pub method: String,
    /// The Signorini condition as it is imposed, in words.
    pub signorini: String,
    /// Time step `h`, s.
    pub dt: f64,
    /// Theta of the Moreau–Jean scheme.
    pub theta: f64,
    /// The solver, in words.
    pub solver: String,
    /// Relative change of the impulses in a sweep at which they are converged.
    pub tolerance: f64,
    /// Largest number of Gauss–Seidel sweeps per time step.
    pub max_iterations: usize,
    /// Over-relaxation of the Gauss–Seidel update (1: none).
    pub relaxation: f64,
    /// Contact candidates: gap below this plus two steps of the fastest body, `d_g`.
    pub activation_distance: f64,
    /// The gap correction, in words.
    pub gap_correction: String,
    /// Overlap the gap correction leaves alone, `d_g`.
    pub overlap_slop: f64,
    /// Largest number of sweeps of the gap correction per time step.
    pub projection_sweeps: usize,
    /// Coulomb coefficient between two discs, and between a disc and a lid.
    pub friction: f64,
    /// Coulomb coefficient between a disc and a wall, the floor or the intruder (the mean
    /// of the two surfaces', as rapier combines them).
    pub wall_friction: f64,
    /// How the intruder is modelled.
    pub intruder: String,
    /// How the lids are modelled.
    pub lids: String,
    /// The rule of rest, in words.
    pub rest_rule: String,
    /// Speed below which every point of every disc and lid must stay, `d_g`/s.
    pub sleep_velocity: f64,
    /// Time for which it must stay below, s.
    pub sleep_time: f64,
    /// Longest simulated time of one step before it is recorded as unsettled, s.
    pub max_step_time: f64,
    /// Longest simulated time of the settling of state 0, s.
    pub max_state0_time: f64,
    /// Where state 0 came from.
    pub state0: String,
}

/// The contact model and settings of a DEM run ([`Source::Dem`]), in the run's units:
/// lengths in `d_g`, times in s, masses in the unit in which a disc of radius `r` weighs
/// `pi r^2 density/1000` (the unit of rapier's world).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemSettings {
    /// The contact law as the code names it: `pair gran/hooke/history` (Cundall-Strack: a
    /// linear spring-dashpot normal force, a tangential spring capped by Coulomb).
    pub contact_model: String,
    /// Normal stiffness `k_n`, mass unit / s^2 (force per `d_g` of overlap).
    pub kn: f64,
    /// Tangential stiffness `k_t`, mass unit / s^2.
    pub kt: f64,
    /// Normal damping `gamma_n`, 1/s (the dashpot force is `m_eff gamma_n v_n`).
    pub gamma_n: f64,
    /// Tangential damping `gamma_t`, 1/s.
    pub gamma_t: f64,
    /// Damping ratio of the normal contact between two small discs, the lightest pair
    /// (heavier pairs and contacts with walls are damped more).
    pub damping_ratio: f64,
    /// Coefficient of restitution that the normal contact law gives (0: none).
    pub restitution: f64,
    /// Contact time `pi sqrt(m_eff/k_n)` of two small discs without damping, s: the
    /// shortest time scale of the model.
    pub contact_time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Coulomb coefficient between discs, and between discs and lids.
    pub friction: f64,
    /// Coulomb coefficient between discs and the walls, the floor and the intruder.
    pub wall_friction: f64,
    /// How the intruder is modelled.
    pub intruder: String,
    /// Time over which the tip moves down by one step at constant speed, s.
    pub move_time: f64,
    /// How the lids are modelled.
    pub lids: String,
    /// Radius of the particles whose row makes a lid's bottom, `d_g`.
    pub lid_particle_radius: f64,
    /// Distance between the centres of neighbouring lid particles, `d_g`.
    pub lid_particle_spacing: f64,
    /// The rule of rest, in words.
    pub rest_rule: String,
    /// Speed below which every point of every disc and lid must stay, `d_g`/s.
    pub sleep_velocity: f64,
    /// Time for which it must stay below, s.
    pub sleep_time: f64,
    /// Longest simulated time of one step before it is recorded as unsettled, s.
    pub max_step_time: f64,
    /// Longest simulated time of the settling of state 0, s.
    pub max_state0_time: f64,
    /// Where state 0 came from (this program's packing of the seed, or a run folder).
    pub state0: String,
}

impl Source {
    /// Whether the run was simulated.
    pub fn is_simulation(&self) -> bool {
        matches!(self, Source::Simulation)
    }
}

/// What a `run.ron`'s scene says of its preparation (`text` has already parsed as a
/// [`RunInfo`]): whether it has a `packing` section (every record written since scenes chose
/// their preparation), and whether that section has a `press_speed` (every record written
/// since `Tilt`'s press was damped).
pub(super) fn recorded_preparation(text: &str) -> (bool, bool) {
    // The names of the structs they stand for: RON checks a struct's name where a record
    // writes one (`Scene(...)`).
    #[derive(Deserialize)]
    #[serde(rename = "RunInfo")]
    struct Record {
        scene: RecordedScene,
    }
    #[derive(Deserialize)]
    #[serde(rename = "Scene")]
    struct RecordedScene {
        #[serde(default)]
        packing: Section,
    }
    /// The `packing` section, if there is one (RON writes it without `Some`).
    #[derive(Default)]
    struct Section(Option<RecordedPreparation>);
    impl<'de> Deserialize<'de> for Section {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            RecordedPreparation::deserialize(d).map(|p| Section(Some(p)))
        }
    }
    #[derive(Deserialize)]
    #[serde(rename = "Preparation")]
    struct RecordedPreparation {
        #[serde(default)]
        press_speed: Present,
    }
    /// Whether a field is there, whatever its value.
    #[derive(Default)]
    struct Present(bool);
    impl<'de> Deserialize<'de> for Present {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            serde::de::IgnoredAny::deserialize(d).map(|_| Present(true))
        }
    }
    match ron::from_str::<Record>(text).map(|r| r.scene.packing.0) {
        Ok(Some(p)) => (true, p.press_speed.0),
        _ => (false, false),
    }
}
