//! Withdraws the intruder of one scene from the packing of another that differs from it in
//! the solver only: the same state 0 (restored from the packing cache, or built there),
//! then the withdrawal under the second scene's solver, e.g. a stricter rule of rest.
//! `cargo run --release --example same_packing -- BASE OTHER SEED OUT PACKINGS`, where
//! PACKINGS is the packing cache of BASE's runs; OUT takes `--resume` semantics: a run
//! interrupted there continues from its checkpoint.

use intruder::input::scene::Scene;
use intruder::sim::packing::Packing;
use intruder::sim::packing_cache::state0;
use intruder::sim::run_state::{Progress, RunOptions};
use intruder::sim::withdrawal::run_from;
use intruder::sim::world::Settling;
use std::path::Path;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let [_, base, other, seed, out, packings] = args.as_slice() else {
        return Err("usage: same_packing BASE OTHER SEED OUT PACKINGS".into());
    };
    let load = |p: &str| Scene::load(Path::new(p)).map_err(|e| e.to_string());
    let (base_file, other_file) = (base, other);
    let (mut base, mut other) = (load(base)?, load(other)?);
    let seed: u64 = seed.parse().map_err(|e| format!("SEED: {e}"))?;
    base.seed = seed;
    other.seed = seed;
    // Only the solver may differ, or the packing would not be the other scene's own.
    let mut probe = other.clone();
    probe.solver = base.solver.clone();
    if probe != base {
        return Err(format!(
            "{other_file} differs from {base_file} beyond `solver`: only the solver may differ, \
             or the packing would not be {other_file}'s own"
        ));
    }
    let options = RunOptions {
        packing_cache: Some(packings.into()),
        progress: Progress::Lines,
        resume: true,
        ..RunOptions::new(Path::new(out))
    };
    let (world, radii, record) = state0(&base, &options).map_err(|e| e.to_string())?;
    let packing = Packing {
        world,
        radii,
        settling: Settling {
            substeps: record.substeps,
            settled: record.settled,
            rest_speed: record.rest_speed,
        },
    };
    let outcome =
        run_from(&other, packing, record.wall_time, &options).map_err(|e| e.to_string())?;
    let t = &outcome.info.totals;
    println!(
        "{out}: {} rest states, {} unsettled steps, withdrawal {:.0} s",
        outcome.info.states, t.unsettled_steps, t.withdrawal_wall_time
    );
    Ok(())
}
