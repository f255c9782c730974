//! The DEM yardstick: the same experiment in an independent discrete-element code, LAMMPS's
//! GRANULAR package, against which rapier's answers are judged (docs/dem.md).
//!
//! The model is Cundall-Strack, the standard of soft-contact DEM: every contact is a linear
//! spring-dashpot along the normal and a tangential spring capped by the Coulomb limit, so
//! static friction is real (a contact holds a tangential force below `mu F_n` without
//! sliding), and the equations of motion are integrated explicitly with a time step far
//! below the contact time. Everything else is the scene's, as [`crate::sim::world`] builds it
//! for rapier: the two side walls, the floor in two pieces around the slot of width `D`, the
//! intruder (a bar of width `D` whose round end is the tip, filling the slot), the lids
//! (rigid blocks moving vertically only, of the scene's weight), gravity, friction 0.13 and
//! no restitution.
//!
//! [`deck`] writes the LAMMPS input (`intruder export SCENE --lammps`): the deck, the data
//! file of state 0 and the numbers of the quasistatic loop, which `dem/driver.py` runs into
//! an ordinary run folder. State 0 is this program's own packing of the seed
//! ([`state0_of_packing`], through the packing cache as `intruder run` makes it) or state 0
//! of a recorded run ([`state0_of_run`]), so that both engines start from one packing.
//!
//! Units: LAMMPS's `lj` units, read as lengths in `d_g`, times in s and masses in the unit
//! of rapier's world (a disc of radius `r` weighs `pi r^2 density/1000`), so every number
//! of the deck is in the units of the project's files.

pub mod deck;

use crate::input::scene::{Scene, GRAVITY};
use crate::output::record_error::RecordError;
use crate::output::run_folder::RecordedRun;
use crate::sim::run_state::{Progress, RunError, RunOptions};
use crate::sim::world::areal_density;
use std::path::{Path, PathBuf};

/// Normal stiffness in weights of a small disc per `d_g` of overlap: a contact that carries
/// the weight of `n` small discs overlaps by `n / STIFFNESS_IN_WEIGHTS` `d_g`. Chosen so that
/// the largest overlap of the full-size pile at rest, at its floor contacts (about 270
/// weights), stays below 0.005 `d_g`: 5e4 gave 0.0054 (measured: docs/dem.md).
pub const STIFFNESS_IN_WEIGHTS: f64 = 6.0e4;
/// Time steps per contact time: the explicit integration resolves the fastest contact
/// oscillation with 50 steps (velocity Verlet is stable below about 3).
pub const STEPS_PER_CONTACT_TIME: f64 = 50.0;
/// Damping ratio of the normal contact between two small discs, the lightest pair: critical,
/// so no contact rebounds (every heavier pair and every wall contact is damped more).
pub const DAMPING_RATIO: f64 = 1.0;
/// `k_t / k_n`: 2/7, LAMMPS's recommended value, which makes the tangential and normal
/// oscillations of a sphere equally fast.
pub const TANGENTIAL_STIFFNESS_RATIO: f64 = 2.0 / 7.0;
/// `gamma_t / gamma_n`: one half, LAMMPS's recommended value.
pub const TANGENTIAL_DAMPING_RATIO: f64 = 0.5;
/// Radius of the particles whose row is a lid's bottom, `d_g`.
pub const LID_PARTICLE_RADIUS: f64 = 0.5;
/// Largest distance between the centres of neighbouring lid particles, `d_g`: the bottom
/// between two of them lies higher than the flat face by `s^2/(8 r)` = 0.000625 `d_g`, a
/// tenth of the overlaps at rest.
pub const LID_PARTICLE_SPACING: f64 = 0.05;
/// Time over which the tip moves down by one step, s: 1 ms (62.5 `d_g`/s for a step of
/// `d_g/16`); rapier's kinematic intruder makes the move within one substep (0.25 ms). Either
/// is far faster than the discs above the tip can follow under gravity, so the move is a
/// jump.
pub const MOVE_TIME: f64 = 1.0e-3;
/// Windows into which the sleep time is cut: the rule of rest is judged on whole windows,
/// so a still spell counts from the start of the first window without motion.
pub const WINDOWS_PER_SLEEP_TIME: usize = 10;
/// The speeds of the rule of rest are sampled every this many time steps (1e-4 s at the
/// full-size scene's step: ten times as often as rapier's substeps; every 5 steps cost 12%
/// of the run, every 25 steps 3%).
pub const SAMPLE_EVERY: usize = 25;
/// Margin of the bands of discs that are tested against the floor and the intruder, `d_g`:
/// only discs within it of their reach are, and the driver renews the bands every window,
/// refusing to go on if any disc was fast enough to cross the margin in one window.
pub const BAND_MARGIN: f64 = 1.0;

/// The contact law and time step of the DEM for a scene, in the run's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Mass of a small disc, engine mass unit.
    pub small_mass: f64,
    /// Normal stiffness, mass unit / s^2.
    pub kn: f64,
    /// Tangential stiffness, mass unit / s^2.
    pub kt: f64,
    /// Normal damping, 1/s.
    pub gamma_n: f64,
    /// Tangential damping, 1/s.
    pub gamma_t: f64,
    /// Contact time of two small discs without damping, s.
    pub contact_time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Coefficient of restitution of the normal law between two small discs.
    pub restitution: f64,
}

impl Model {
    /// The model of a scene: the stiffness from the small discs' weight, the damping
    /// critical for the lightest pair, the time step a fiftieth of its contact time.
    pub fn of(scene: &Scene) -> Model {
        let r = scene.discs.small_diameter / 2.0;
        let small_mass = std::f64::consts::PI * r * r * areal_density(scene) as f64;
        let kn = STIFFNESS_IN_WEIGHTS * small_mass * GRAVITY;
        // Two small discs: the lightest pair, so the fastest oscillation of the model.
        let m_eff = small_mass / 2.0;
        let omega = (kn / m_eff).sqrt();
        let gamma_n = 2.0 * DAMPING_RATIO * omega;
        let contact_time = std::f64::consts::PI / omega;
        Model {
            small_mass,
            kn,
            kt: TANGENTIAL_STIFFNESS_RATIO * kn,
            gamma_n,
            gamma_t: TANGENTIAL_DAMPING_RATIO * gamma_n,
            contact_time,
            dt: contact_time / STEPS_PER_CONTACT_TIME,
            restitution: restitution(DAMPING_RATIO),
        }
    }
}

/// Coefficient of restitution of a linear spring-dashpot of damping ratio `zeta` whose
/// dashpot may pull (LAMMPS's default, without `limit_damping`): `exp(-pi zeta /
/// sqrt(1 - zeta^2))` below critical, 0 from critical on (the overlap then returns to zero
/// without the discs ever parting at a speed).
pub fn restitution(zeta: f64) -> f64 {
    if zeta >= 1.0 {
        0.0
    } else {
        (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
    }
}

/// State 0 of a DEM run: where its discs and lids start.
#[derive(Debug, Clone, PartialEq)]
pub struct State0 {
    /// Disc centres, `d_g`, in the order of the population (the order of every state of
    /// the DEM's run folder).
    pub positions: Vec<[f32; 2]>,
    /// Disc radii, `d_g`.
    pub radii: Vec<f32>,
    /// Height of each lid's bottom face, `d_g`.
    pub lid_bottoms: Vec<f32>,
    /// The seed of the packing.
    pub seed: u64,
    /// Where it came from, in words (for `run.ron`).
    pub origin: String,
}

/// Why a DEM deck could not be written. Each message names the file or the field.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// The packing could not be made.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A run folder could not be read, or a file of the deck not written whole.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A folder could not be made or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The run given as state 0 is of another geometry than the scene.
    #[error(
        "{}: its scene has `{field}` = {run}, the scene to export has {scene}; \
         a state 0 must come from a run of the same geometry",
        path.display()
    )]
    Mismatch {
        /// The run's `run.ron`.
        path: PathBuf,
        /// The field that differs.
        field: &'static str,
        /// Its value in the run.
        run: String,
        /// Its value in the scene.
        scene: String,
    },
    /// The run given as state 0 is no simulation (an experiment's tracks, another DEM run).
    #[error(
        "{}: not a simulated run of this program (its source is {source_name}); state 0 must \
         be a rapier run's",
        path.display()
    )]
    NotSimulated {
        /// The run's `run.ron`.
        path: PathBuf,
        /// The variant of its source.
        source_name: String,
    },
    /// State 0 of the run given has a position that is not a number (an unseen disc).
    #[error("{}: disc {disc} has no position in state 0", path.display())]
    Unseen {
        /// `positions.npy` of the run.
        path: PathBuf,
        /// Index of the disc.
        disc: usize,
    },
}

/// State 0 of `scene`'s seed as `intruder run` makes it: the packing from the cache `cache`
/// (built and stored there when missing), settled under the scene's solver settings.
/// It runs this program's withdrawal with no step into a scratch folder and reads state 0
/// back from it, so it is the very state 0 of a rapier run of the scene and seed.
pub fn state0_of_packing(
    scene: &Scene,
    cache: Option<&Path>,
    scratch_in: &Path,
    progress: Progress,
) -> Result<State0, DemError> {
    std::fs::create_dir_all(scratch_in).map_err(|source| DemError::Io {
        path: scratch_in.to_owned(),
        source,
    })?;
    let scratch = tempfile::Builder::new()
        .prefix(".state0-")
        .tempdir_in(scratch_in)
        .map_err(|source| DemError::Io {
            path: scratch_in.to_owned(),
            source,
        })?;
    let mut no_steps = scene.clone();
    // The packing's key leaves out the number of steps: the cache entry is shared with the
    // scene's own runs.
    no_steps.intruder.steps = 0;
    let options = RunOptions {
        packing_cache: cache.map(Path::to_path_buf),
        progress,
        ..RunOptions::new(scratch.path().join("run"))
    };
    crate::sim::withdrawal::run(&no_steps, &options)?;
    let run = RecordedRun::load(&options.dir)?;
    Ok(State0 {
        positions: run.positions[0].clone(),
        radii: run.radii,
        lid_bottoms: run.lids[0].clone(),
        seed: scene.seed,
        origin: format!(
            "the packing of seed {} by intruder {} (rapier2d {})",
            scene.seed,
            crate::output::run_record::INTRUDER_VERSION,
            crate::output::run_record::RAPIER_VERSION
        ),
    })
}

/// State 0 of the recorded run in `dir`, which must be a simulation of `scene`'s geometry
/// (discs, cell, intruder and lids; its seed is the packing's).
pub fn state0_of_run(scene: &Scene, dir: &Path) -> Result<State0, DemError> {
    let run = RecordedRun::load(dir)?;
    let run_ron = run.folder.file(crate::output::run_folder::files::RUN);
    if !run.info.source.is_simulation() {
        let text = ron::to_string(&run.info.source).unwrap_or_default();
        let name = text.split('(').next().unwrap_or("other").to_string();
        return Err(DemError::NotSimulated {
            path: run_ron,
            source_name: name,
        });
    }
    let theirs = &run.info.scene;
    let checks: [(&'static str, String, String); 8] = [
        (
            "discs",
            format!("{:?}", theirs.discs),
            format!("{:?}", scene.discs),
        ),
        (
            "cell",
            format!("{:?}", theirs.cell),
            format!("{:?}", scene.cell),
        ),
        shown(
            "intruder.width",
            theirs.intruder.width,
            scene.intruder.width,
        ),
        shown(
            "intruder.tip_height",
            theirs.intruder.tip_height,
            scene.intruder.tip_height,
        ),
        shown("lids.count", theirs.lids.count, scene.lids.count),
        shown("lids.weight", theirs.lids.weight, scene.lids.weight),
        shown(
            "lids.thickness",
            theirs.lids.thickness,
            scene.lids.thickness,
        ),
        shown("tip height of state 0", run.steps[0].tip_y, 0.0),
    ];
    for (field, theirs, ours) in checks {
        if theirs != ours {
            return Err(DemError::Mismatch {
                path: run_ron,
                field,
                run: theirs,
                scene: ours,
            });
        }
    }
    let positions = run.positions[0].clone();
    if let Some(disc) = positions
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(DemError::Unseen {
            path: run.folder.file(crate::output::run_folder::files::POSITIONS),
            disc,
        });
    }
    Ok(State0 {
        positions,
        radii: run.radii,
        lid_bottoms: run.lids[0].clone(),
        seed: theirs.seed,
        origin: format!(
            "state 0 of the run {} (seed {}, intruder {}, rapier2d {})",
            dir.display(),
            theirs.seed,
            run.info.intruder_version,
            run.info.rapier2d_version
        ),
    })
}

/// One field of the run's scene beside the same field of the scene, both as written.
fn shown<T: std::fmt::Display>(
    field: &'static str,
    theirs: T,
    ours: T,
) -> (&'static str, String, String) {
    (field, theirs.to_string(), ours.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_resolves_the_contact_and_does_not_rebound() {
        let m = Model::of(&Scene::default());
        // A fiftieth of the contact time, and critical damping of the lightest pair.
        assert!((m.contact_time / m.dt - 50.0).abs() < 1e-9);
        let omega = (m.kn / (m.small_mass / 2.0)).sqrt();
        assert!((m.gamma_n / (2.0 * omega) - 1.0).abs() < 1e-12);
        assert_eq!(m.restitution, 0.0);
        // The overlap under one small disc's weight.
        let overlap = m.small_mass * GRAVITY / m.kn;
        assert!(
            (overlap - 1.0 / STIFFNESS_IN_WEIGHTS).abs() < 1e-12,
            "{overlap}"
        );
        assert!((restitution(0.5) - 0.163).abs() < 1e-3);
    }
}
