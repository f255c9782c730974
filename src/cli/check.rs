//! `intruder check`: validate a scene and print what it resolves to.

use super::CliError;
use crate::input::contact_load::{ContactLoad, SOFT_CONTACT_OVERLAP, STRONG_CHAIN_FACTOR};
use crate::input::scene::{Scene, EXPECTED_PACKING_FRACTION};
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (RON).
    scene: PathBuf,
    /// Also build the scene's packing (or take it from the packing cache, as `run` does)
    /// and say what its state 0 is: packing fraction, coordination, rattlers, fabric.
    #[arg(long)]
    packing: bool,
    /// Folder of the packing cache (default: <scene output>/packings).
    #[arg(long, requires = "packing")]
    packings: Option<PathBuf>,
    /// Build the packing afresh, neither reading nor writing the cache.
    #[arg(long, requires = "packing", conflicts_with = "packings")]
    no_packing_cache: bool,
}

/// Runs `intruder check`.
pub fn execute(args: CheckArgs) -> Result<(), CliError> {
    let path = &args.scene;
    let scene = Scene::load(path)?;
    println!("{}: valid scene `{}`", path.display(), scene.name);
    print_geometry(&scene);
    print_contacts(&scene);
    let need = crate::input::validate::Footprint::of(&scene);
    println!(
        "  a run needs  about {} of disk (every contact network kept; --contacts ends or none for less) and {} of memory",
        crate::input::validate::bytes_in_words(need.disk),
        crate::input::validate::bytes_in_words(need.memory)
    );
    println!("  run folder   {}", scene.default_run_dir().display());
    if args.packing {
        print_state0(&scene, &args)?;
    }
    Ok(())
}

/// State 0 of the scene's packing, measured in the bulk as `figures` measures it, with the
/// contacts of the engine's network at rest.
fn print_state0(scene: &Scene, args: &CheckArgs) -> Result<(), CliError> {
    use crate::analysis::packing::state::BULK_MARGIN;
    use crate::sim::packing::bulk_structure_of;
    use crate::sim::packing_cache::state0;
    use crate::sim::run_state::{Progress, RunOptions};
    let options = RunOptions {
        packing_cache: super::packing_cache(
            scene,
            args.packings.as_deref(),
            args.no_packing_cache,
            None,
        ),
        progress: Progress::Bars,
        ..RunOptions::new(scene.default_run_dir())
    };
    let (world, radii, made) = state0(scene, &options)?;
    let s = bulk_structure_of(scene, &world, &radii);
    let escaped = crate::sim::packing::discs_outside_the_cell(scene, &world.disc_positions());
    let unsettled = match (
        made.settled,
        crate::sim::packing::lost_discs_in_words(&escaped),
    ) {
        (true, _) => String::new(),
        (false, None) => " (the packing did NOT come to rest)".into(),
        (false, Some(words)) => format!(" (the packing did NOT come to rest: {words})"),
    };
    println!(
        "  state 0      phi {:.4}, Z {:.3} ({:.3} without rattlers), rattlers {:.2}%, fabric anisotropy {:.3}{}",
        s.packing_fraction,
        s.coordination,
        s.coordination_without_rattlers,
        100.0 * s.rattlers,
        s.fabric_anisotropy,
        unsettled
    );
    println!(
        "               in the bulk ({BULK_MARGIN} d_g clear of the walls, floor, lids and intruder), {} discs; contacts of the engine's network",
        s.discs
    );
    println!(
        "               made in {} substeps, {:.1} s of wall time",
        made.substeps, made.wall_time
    );
    Ok(())
}

/// The discs, cell, pile, intruder, withdrawal, lids and solver of the scene.
fn print_geometry(scene: &Scene) {
    let r = scene.resolve();
    println!(
        "  discs        {} ({} of {} d_g, {} of {} d_g), density {} kg/m^3",
        scene.discs.count,
        r.small_discs,
        scene.discs.small_diameter,
        r.large_discs,
        scene.discs.large_diameter,
        scene.discs.density
    );
    println!(
        "  cell         {} x {} d_g; floor at y = {} d_g",
        scene.cell.width, scene.cell.height, r.floor_y
    );
    println!(
        "  pile         about {:.1} d_g high (disc area {:.0} d_g^2 at packing fraction {})",
        r.expected_pile_height, r.disc_area, EXPECTED_PACKING_FRACTION
    );
    println!(
        "  intruder     D = {} d_g, tip {} d_g above the floor",
        scene.intruder.width, scene.intruder.tip_height
    );
    println!(
        "  withdrawal   {} steps of {} d_g = {} d_g; final tip at y = {} d_g",
        scene.intruder.steps, scene.intruder.step, r.withdrawal, r.final_tip_y
    );
    println!(
        "  lids         {} blocks weighing {} x the discs",
        scene.lids.count, scene.lids.weight
    );
    println!("  packing      {}", scene.packing.in_words());
    let s = &scene.solver;
    println!(
        "  solver       dt {} s, {} iterations, contacts {} Hz / {} Hz (fixed), rest below {} d_g/s for {} s, at most {} substeps a step",
        s.dt,
        s.iterations,
        s.contact_frequency,
        s.static_contact_frequency,
        s.sleep_velocity,
        s.sleep_time,
        s.max_substeps
    );
}

/// The load the contacts at the floor carry, and a warning when they are too soft for it.
fn print_contacts(scene: &Scene) {
    let load = ContactLoad::of(scene);
    println!(
        "  contacts     at the floor about {:.0} disc weights each ({:.0} in strong chains), \
         held up to {:.0}; overlap there about {:.4} d_g",
        load.bottom_contact_load,
        STRONG_CHAIN_FACTOR * load.bottom_contact_load,
        load.contact_hold_limit,
        load.bottom_overlap
    );
    if load.bottom_overlap > SOFT_CONTACT_OVERLAP {
        println!(
            "  warning      the contacts are soft for this load (overlap above {} d_g): \
             raise solver.contact_frequency (with a smaller solver.dt to keep it stable)",
            SOFT_CONTACT_OVERLAP
        );
    }
}
