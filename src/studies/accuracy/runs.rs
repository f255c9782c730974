//! The runs of a ladder: every rung on every seed into `out/<rung>/seed-<n>`, on one packing
//! per seed deposited with the reference settings and shared, or on each rung's own; the
//! folder's refusals (a finished run overwritten unasked, runs on other packings resumed)
//! and the reuse of finished runs.

use super::{AccuracyError, AccuracyOptions, Rung};
use crate::input::scene::{Scene, Solver};
use crate::output::record_error::RecordError;
use crate::output::run_folder::{RecordedRun, RunFolder};
use crate::sim::packing::{self, Packing};
use crate::sim::run_state::RunOptions;
use crate::sim::withdrawal::run_from;
use crate::sim::world::{Settling, World};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// File in the ladder's folder that says how its packings were made: `shared` or `own`.
const PACKINGS_FILE: &str = "packings";

/// How a ladder's packings are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Packings {
    /// One per seed, deposited with the reference settings, for every rung.
    Shared,
    /// Each rung deposits its own with its own settings.
    Own,
}

impl Packings {
    /// The word in the packings file and the messages.
    pub fn name(self) -> &'static str {
        match self {
            Packings::Shared => "shared",
            Packings::Own => "own",
        }
    }
}

impl std::fmt::Display for Packings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A finished run in `dir` that recorded exactly `scene` (seed and steps included) with
/// this program's and this engine's versions.
fn reusable(dir: &Path, scene: &Scene) -> bool {
    let folder = RunFolder::new(dir);
    folder.is_finished()
        && folder.read_info().is_ok_and(|info| {
            info.scene == *scene
                && info.intruder_version == crate::output::run_record::INTRUDER_VERSION
                && info.rapier2d_version == crate::output::run_record::RAPIER_VERSION
        })
}

/// A seed's shared packing, saved once and restored for each rung.
struct SharedPacking {
    /// The saved world.
    saved: Vec<u8>,
    /// Radii of the discs.
    radii: Vec<f32>,
    /// How the deposit settled.
    settling: Settling,
    /// Wall time of the deposit, s.
    wall_time: f64,
}

impl SharedPacking {
    /// The packing restored with the solver settings of `scene` applied.
    fn restore(&self, scene: &Scene) -> Result<Packing, AccuracyError> {
        let mut world = World::restore(&self.saved)?;
        world.apply_solver(scene);
        Ok(Packing {
            world,
            radii: self.radii.clone(),
            settling: self.settling,
        })
    }
}

/// The runs of a ladder: its rungs times its seeds, with the options' folder and choices.
pub(super) struct Plan<'a> {
    /// The scene with the steps of a run.
    base: Scene,
    /// The rungs, the reference first.
    rungs: &'a [Rung],
    /// The seeds: the scene's and the following ones.
    seeds: Vec<u64>,
    /// The options.
    options: &'a AccuracyOptions,
    /// How the packings are made.
    packings: Packings,
}

impl<'a> Plan<'a> {
    /// The runs of `rungs` on `options.seeds` seeds from `base`'s.
    pub(super) fn new(base: Scene, rungs: &'a [Rung], options: &'a AccuracyOptions) -> Self {
        Plan {
            seeds: (0..options.seeds as u64).map(|k| base.seed + k).collect(),
            base,
            rungs,
            options,
            packings: if options.own_packings {
                Packings::Own
            } else {
                Packings::Shared
            },
        }
    }

    fn dir_of(&self, rung: &Rung, seed: u64) -> PathBuf {
        self.options
            .out
            .join(&rung.name)
            .join(format!("seed-{seed}"))
    }

    fn scene_of(&self, rung: &Rung, seed: u64) -> Scene {
        let mut s = self.base.clone();
        s.seed = seed;
        s.solver = rung.solver.clone();
        s
    }

    fn any_finished(&self) -> Option<PathBuf> {
        self.rungs.iter().find_map(|rung| {
            self.seeds
                .iter()
                .map(|&seed| self.dir_of(rung, seed))
                .find(|dir| RunFolder::new(dir).is_finished())
        })
    }

    /// Refuses to overwrite a finished run unasked, and to resume runs made on other
    /// packings than these would be.
    pub(super) fn check_folder(&self) -> Result<(), AccuracyError> {
        let options = self.options;
        if options.resume && options.force {
            return Err(AccuracyError::ResumeAndForce);
        }
        if !options.resume && !options.force {
            if let Some(dir) = self.any_finished() {
                return Err(AccuracyError::Finished(dir));
            }
        }
        if options.resume {
            // A folder from before the file was written holds shared-packing runs.
            let found = std::fs::read_to_string(options.out.join(PACKINGS_FILE))
                .ok()
                .or_else(|| self.any_finished().map(|_| "shared".to_string()));
            if let Some(found) = found {
                if found.trim() != self.packings.name() {
                    return Err(AccuracyError::OtherPackings {
                        out: options.out.clone(),
                        found: found.trim().to_string(),
                        wanted: self.packings,
                    });
                }
            }
        }
        Ok(())
    }

    /// The ladder's folder, with the file that says how its packings are made.
    pub(super) fn prepare_folder(&self) -> Result<(), AccuracyError> {
        let out = &self.options.out;
        std::fs::create_dir_all(out).map_err(|source| RecordError::Io {
            path: out.clone(),
            source,
        })?;
        crate::output::atomic::write_atomic(&out.join(PACKINGS_FILE), |w| {
            std::io::Write::write_all(w, format!("{}\n", self.packings).as_bytes())
        })?;
        Ok(())
    }

    /// Runs (or reuses) every rung on every seed; returns the runs of each rung, in the
    /// order of the rungs, read back from their folders.
    pub(super) fn run(&self) -> Result<Vec<Vec<RecordedRun>>, AccuracyError> {
        for &seed in &self.seeds {
            self.run_seed(seed)?;
        }
        let mut loaded = Vec::new();
        for rung in self.rungs {
            loaded.push(
                self.seeds
                    .iter()
                    .map(|&seed| RecordedRun::load(&self.dir_of(rung, seed)))
                    .collect::<Result<_, _>>()?,
            );
        }
        Ok(loaded)
    }

    /// Which rungs' runs of `seed` are reused: with `resume`, those finished with the same
    /// scene; a shared packing is the reference's deposit, so a rung's run is reused only
    /// with the reference's, whose settings made its packing.
    fn reused(&self, seed: u64) -> Vec<bool> {
        let mut reused: Vec<bool> = self
            .rungs
            .iter()
            .map(|r| {
                self.options.resume && reusable(&self.dir_of(r, seed), &self.scene_of(r, seed))
            })
            .collect();
        if self.packings == Packings::Shared && !reused[0] {
            reused.iter_mut().for_each(|r| *r = false);
        }
        reused
    }

    /// Every rung on `seed`: the shared packing deposited once (unless every run is reused
    /// or each rung deposits its own), then each rung's run.
    fn run_seed(&self, seed: u64) -> Result<(), AccuracyError> {
        let reused = self.reused(seed);
        let shared = if self.packings == Packings::Own || reused.iter().all(|&r| r) {
            None
        } else {
            let (packing, wall_time) = self.deposit(&self.rungs[0].solver, seed, "");
            Some(SharedPacking {
                saved: packing.world.save(),
                radii: packing.radii,
                settling: packing.settling,
                wall_time,
            })
        };
        for (rung, reused) in self.rungs.iter().zip(reused) {
            if reused {
                if self.options.verbose {
                    eprintln!("seed {seed} {:<14} finished before: reused", rung.name);
                }
                continue;
            }
            self.run_rung(rung, seed, shared.as_ref())?;
        }
        Ok(())
    }

    /// One rung's run on `seed`, on the shared packing or on one of its own.
    fn run_rung(
        &self,
        rung: &Rung,
        seed: u64,
        shared: Option<&SharedPacking>,
    ) -> Result<(), AccuracyError> {
        let s = self.scene_of(rung, seed);
        let dir = self.dir_of(rung, seed);
        let (packing, packing_wall_time) = match shared {
            Some(shared) => (shared.restore(&s)?, shared.wall_time),
            None => self.deposit(&rung.solver, seed, &format!(" ({})", rung.name)),
        };
        let outcome = run_from(
            &s,
            packing,
            packing_wall_time,
            &RunOptions {
                force: true,
                ..RunOptions::new(&dir)
            },
        )?;
        if self.options.verbose {
            let t = &outcome.info.totals;
            eprintln!(
                "seed {seed} {:<14} {:>7.1} s, median {:>6} substeps a step, {} unsettled",
                rung.name, t.withdrawal_wall_time, t.median_step_substeps, t.unsettled_steps
            );
        }
        Ok(())
    }

    /// The packing of `seed` deposited with `solver`, and its wall time, s.
    fn deposit(&self, solver: &Solver, seed: u64, label: &str) -> (Packing, f64) {
        let mut packing_scene = self.base.clone();
        packing_scene.seed = seed;
        packing_scene.solver = solver.clone();
        let t0 = Instant::now();
        let packing = packing::build(&packing_scene, |_, _| {});
        let packing_wall_time = t0.elapsed().as_secs_f64();
        if self.options.verbose {
            eprintln!(
                "seed {seed}: packing{label} {} substeps, {:.1} s{}",
                packing.settling.substeps,
                packing_wall_time,
                if packing.settling.settled {
                    ""
                } else {
                    " (NOT at rest)"
                }
            );
        }
        (packing, packing_wall_time)
    }
}
