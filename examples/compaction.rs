//! The motion of a pile compacted with the friction of a scene's `packing.deposit_friction`,
//! under gravity (`Deposit`) or in the flat cell pushed by the lids (`flat`, as `Tilt`), for
//! a set number of substeps without any end rule: every 1000 substeps, the largest and the
//! rms disc speed, the discs not yet still, the discs that have left the cell, and the lids'
//! heights. It shows the creep that a frictionless pile keeps up at full size, which is why a
//! compaction ends on the discs' rms speed rather than at rest, and the discs that heavy lids
//! push out of a flat cell (`sim::protocol`, docs/decisions.md).
//!
//! `cargo run --release --example compaction -- SCENE [flat] [SUBSTEPS]`

use intruder::input::scene::Scene;
use intruder::sim::packing::{discs_outside_the_cell, lids, loose_deposit, radii};
use intruder::sim::world::World;
use rand::{rngs::StdRng, SeedableRng};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: compaction SCENE [flat] [SUBSTEPS]");
        std::process::exit(2);
    };
    let scene = match Scene::load(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let flat = args.iter().any(|a| a == "flat");
    let substeps: usize = args
        .iter()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(20000);
    let mut rng = StdRng::seed_from_u64(scene.seed);
    let r = radii(&scene, &mut rng);
    let (discs, top) = loose_deposit(&scene, &r, &mut rng);
    let mut world = World::new(&scene, &discs, &lids(&scene, top + 0.01));
    let mu = scene.packing.deposit_friction;
    world.set_friction(mu, mu);
    if flat {
        world.set_gravity_fraction(0.0);
        world.press_lids(1.0);
        if let Some(v) = args.iter().find_map(|a| a.strip_prefix("press=")) {
            world.limit_lid_speed(v.parse().expect("press=SPEED, d_g/s"));
        }
    }
    world.wake_all();
    println!("substeps,max_speed,rms_speed,restless,outside,lid_bottoms");
    for k in 1..=substeps {
        world.substep();
        if k % 1000 == 0 {
            let lid_bottoms: Vec<String> = world
                .lid_boxes()
                .iter()
                .map(|b| format!("{:.3}", b[2]))
                .collect();
            println!(
                "{k},{:.2},{:.3},{},{},{}",
                world.max_speed(),
                world.rms_disc_speed(),
                world.restless().len(),
                discs_outside_the_cell(&scene, &world.disc_positions()).len(),
                lid_bottoms.join(" ")
            );
        }
    }
}
