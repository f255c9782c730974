//! Which bodies keep a contact-dynamics settling from rest: builds the system of a scene
//! from a rapier run's state 0 (or from a contact-dynamics run's checkpoint), steps it, and
//! prints every EVERY time steps the bodies whose fastest point is above the sleep
//! velocity: how many, where, and whether they move or only spin. A diagnostic for the
//! settling of a full-size state 0:
//! `cargo run --release --example cd_restless -- SCENE STATE0 STEPS [EVERY] [CHECKPOINT]`
//! (`-` for no checkpoint), with the engine's tolerance, slop, correction sweeps and sweep
//! bound from `CD_TOL`, `CD_SLOP`, `CD_PROJ` and `CD_ITER`. Each report line also gives the
//! boundaries' push on the pile over the time step against its weight.

use intruder::analysis::forces::loads;
use intruder::contact_dynamics::cell::{weight_unit, Cell};
use intruder::contact_dynamics::checkpoint::Checkpoint;
use intruder::contact_dynamics::Settings;
use intruder::input::scene::Scene;
use intruder::output::sealed;
use std::path::Path;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scene, state0, steps, rest @ ..] = args.as_slice() else {
        return Err("usage: cd_restless SCENE STATE0 STEPS [EVERY] [CHECKPOINT]".into());
    };
    let scene = Scene::load(Path::new(scene)).map_err(|e| e.to_string())?;
    let state0 =
        intruder::dem::state0_of_run(&scene, Path::new(state0)).map_err(|e| e.to_string())?;
    let steps: usize = steps.parse().map_err(|e| format!("STEPS: {e}"))?;
    let every: usize = match rest.first() {
        Some(e) => e.parse().map_err(|e| format!("EVERY: {e}"))?,
        None => 100,
    };
    let mut settings = Settings::default();
    if let Some(t) = from_env("CD_TOL")? {
        settings.tolerance = t;
    }
    if let Some(t) = from_env("CD_SLOP")? {
        settings.overlap_slop = t;
    }
    if let Some(n) = from_env("CD_PROJ")? {
        settings.projection_sweeps = n;
    }
    if let Some(n) = from_env("CD_ITER")? {
        settings.max_iterations = n;
    }
    settings.validate().map_err(|e| e.to_string())?;
    let mut cell = Cell::new(&scene, &state0, &settings).map_err(|e| e.to_string())?;
    if let Some(cp) = rest.get(1).filter(|c| c.as_str() != "-") {
        let c: Checkpoint = sealed::read_value(sealed::CD_CHECKPOINT, Path::new(cp))
            .map_err(|e| e.to_string())?
            .ok_or("no checkpoint")?;
        cell.restore(c.cell);
        println!("from the checkpoint at t = {:.4} s", cell.system.time);
    }
    let vs = scene.solver.sleep_velocity;
    for k in 1..=steps {
        let r = cell.system.step();
        if k % every == 0 || k == steps {
            report(&scene, &cell, vs, k, &r);
        }
    }
    Ok(())
}

/// An engine setting from the environment, if set.
fn from_env<T: std::str::FromStr>(name: &str) -> Result<Option<T>, String>
where
    T::Err: std::fmt::Display,
{
    match std::env::var(name) {
        Ok(v) => v.parse().map(Some).map_err(|e| format!("{name}={v}: {e}")),
        Err(_) => Ok(None),
    }
}

fn report(
    scene: &Scene,
    cell: &Cell,
    vs: f64,
    k: usize,
    r: &intruder::contact_dynamics::stepper::StepReport,
) {
    let b = &cell.system.bodies;
    let mut fast = Vec::new();
    let mut ke = 0.0;
    let mut hist = [0usize; 6];
    for s in 0..b.first_imposed() {
        let [vx, vy, w] = b.vel[s];
        let c = (vx * vx + vy * vy).sqrt();
        let spin = if s < b.discs {
            w.abs() * b.radius[s]
        } else {
            0.0
        };
        let m = 1.0 / b.inv_mass[s][1];
        ke += 0.5 * m * (vx * vx + vy * vy);
        let f = c + spin;
        let bin = [0.01, 0.1, 1.0, 2.0, 10.0]
            .iter()
            .position(|&t| f < t)
            .unwrap_or(5);
        hist[bin] += 1;
        if f >= vs {
            fast.push((f, c, spin, b.pos[s], s));
        }
    }
    fast.sort_by(|a, b| b.0.total_cmp(&a.0));
    // The boundaries' push on the pile against its weight, from the loads forces.csv
    // records (in `m_g g`).
    let unit = weight_unit(scene);
    let g = -cell.system.gravity[1];
    let weight: f64 = (0..b.first_imposed()).map(|s| b.mass_y(s) * g).sum::<f64>() / unit;
    let l = loads::state_loads(scene, 0, &cell.contacts(unit), b.lids, cell.tip_y());
    let balance = (l.floor[0] + l.left_wall[1] + l.right_wall[1] - l.intruder[1]) / weight;
    println!(
        "t {:.4} s (+{k}): sweeps {} {} change {:.1e}, active {}, projected {} (overlap {:.1e}); \
         kinetic {ke:.3e}; support/weight {balance:.5}; fastest points <0.01 <0.1 <1 <2 <10 >=10: {hist:?}; above {vs}: {}",
        cell.system.time,
        r.solve.iterations,
        if r.solve.converged { "conv" } else { "CUT" },
        r.solve.change,
        r.active,
        r.projection.sweeps,
        r.projection.overlap_before,
        fast.len()
    );
    for (f, c, spin, p, s) in fast.iter().take(8) {
        println!(
            "   slot {s:5} at ({:6.2}, {:6.2}): fastest {f:.3} = centre {c:.3} + spin {spin:.3}",
            p[0], p[1]
        );
    }
}
