//! State 0 and the packing cache: the settled packing of a scene and seed, made once by
//! its preparation and kept under a key of everything it depends on, so runs that differ
//! only in the withdrawal share it.

use super::run_state::{PackingRecord, Progress, RunError, RunOptions};
use crate::input::scene::Scene;
use crate::output::progress::bar;
use crate::output::record_error::RecordError;
use crate::output::sealed;
use crate::sim::packing;
use crate::sim::world::World;
use std::path::PathBuf;
use std::time::Instant;

/// A settled packing kept in the packing cache.
#[derive(serde::Serialize, serde::Deserialize)]
pub(super) struct CachedPacking {
    pub(super) world: Vec<u8>,
    pub(super) radii: Vec<f32>,
    pub(super) packing: PackingRecord,
}

/// What defines a packing: everything of the scene that the deposit depends on, and the
/// versions that made it. Solver bounds of the withdrawal (`max_substeps`), the number and
/// length of steps and the output folder do not enter, so runs that differ only in those
/// share a packing; anything else makes another packing.
#[derive(serde::Serialize)]
pub(super) struct PackingKey<'a> {
    pub(super) seed: u64,
    pub(super) discs: &'a crate::input::scene::Discs,
    pub(super) cell: &'a crate::input::scene::Cell,
    pub(super) intruder_width: f64,
    pub(super) tip_height: f64,
    pub(super) lids: &'a crate::input::scene::Lids,
    pub(super) material: &'a crate::input::scene::Material,
    pub(super) solver: crate::input::scene::Solver,
    /// The preparation, left out for `Rain` so that its packings keep the key they had
    /// before protocols could be chosen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) packing: Option<crate::input::scene::Preparation>,
    pub(super) intruder_version: &'a str,
    rapier2d_version: &'a str,
    pub(super) rand_version: &'a str,
}

/// What of a preparation makes its packing: nothing for `Rain` (its fields do not enter),
/// the friction for `Deposit`, the friction, the time and the press speed for `Tilt`.
pub(super) fn preparation_key(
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
        intruder_version: crate::output::run_record::INTRUDER_VERSION,
        rapier2d_version: crate::output::run_record::RAPIER_VERSION,
        rand_version: crate::output::run_record::RAND_VERSION,
    };
    let text = ron::to_string(&key).expect("a packing key always serialises");
    let digest = sha2::Sha256::digest(text.as_bytes());
    let hex: String = digest[..8].iter().map(|b| format!("{b:02x}")).collect();
    dir.join(format!("{}-seed-{}-{hex}.packing", scene.name, scene.seed))
}

/// State 0: from the packing cache when it holds this scene's packing, else built (and
/// stored in the cache).
pub(super) fn packing(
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
        let bytes = sealed::seal_value(sealed::PACKING, &cached);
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
pub(super) fn cached_packing(bytes: &[u8]) -> Result<(World, CachedPacking), String> {
    let payload = sealed::open(sealed::PACKING, bytes).map_err(|e| e.to_string())?;
    let c: CachedPacking = postcard::from_bytes(payload)
        .map_err(|e| format!("not a packing of this version of intruder: {e}"))?;
    let world = World::restore(&c.world).map_err(|e| e.to_string())?;
    Ok((world, c))
}
