//! Which discs hold a step awake: builds a scene's packing, withdraws to a given step and
//! prints, while that step settles, the bodies not yet still. A diagnostic for choosing a
//! rest rule: `cargo run --release --example restless -- SCENE STEP [EVERY]`.

use intruder::input::scene::Scene;
use intruder::sim::packing;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scene, step, rest @ ..] = args.as_slice() else {
        return Err("usage: restless SCENE STEP [EVERY]".into());
    };
    let scene = Scene::load(std::path::Path::new(scene)).map_err(|e| e.to_string())?;
    let target: usize = step.parse().map_err(|e| format!("STEP: {e}"))?;
    let every: usize = rest
        .first()
        .map(|s| s.parse().map_err(|e| format!("EVERY: {e}")))
        .transpose()?
        .unwrap_or(500);
    let packing = packing::build(&scene, |_, _| {});
    let mut world = packing.world;
    // The steps before the watched one settle as in a run.
    for k in 1..target {
        world.move_tip_to(-(k as f64) * scene.intruder.step);
        let settling = world.settle(scene.solver.max_substeps, |_, _| {});
        println!("step {k}: {} substeps", settling.substeps);
    }
    // The watched step is stepped here, as `World::settle` does, to look inside it.
    if target > 0 {
        let k = target;
        world.move_tip_to(-(k as f64) * scene.intruder.step);
        let mut substeps = 0;
        loop {
            world.substep();
            substeps += 1;
            if !world.any_awake() {
                break;
            }
            if substeps % every == 0 {
                let r = world.restless();
                let fastest = r.iter().map(|b| b.2).fold(0.0, f64::max);
                println!(
                    "step {k} substep {substeps}: {} restless, fastest centre {fastest:.3} d_g/s",
                    r.len()
                );
                for (i, p, v) in r.iter().take(12) {
                    println!("    body {i} at ({:.2}, {:.2}) speed {v:.3}", p[0], p[1]);
                }
            }
            if substeps >= scene.solver.max_substeps {
                break;
            }
        }
        println!("step {k}: {substeps} substeps");
    }
    Ok(())
}
