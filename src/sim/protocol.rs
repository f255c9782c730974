//! The protocols of preparation: how the loose deposit (the discs in rows around the
//! intruder, the lids flat above them) is made into the packing at rest that is state 0.
//!
//! Each protocol is a sequence of phases on the world: a settling to rest under some gravity
//! and friction, or a ramp of the gravity over a set time. A protocol ends with the scene's
//! material, full gravity and no push on the lids, so the withdrawal never knows which one
//! made its packing. To add one, add its variant to [`Protocol`], its checks to the scene's
//! validation, and its phases here.

use crate::input::scene::{Protocol, Scene};
use crate::sim::world::{Settling, World};

/// The phases of a protocol so far: the substeps taken, whether every settling came to rest
/// within its bound, and the rest speed of the last one.
struct Phases<F: FnMut(usize, usize)> {
    substeps: usize,
    settled: bool,
    rest_speed: f64,
    on_substep: F,
}

impl<F: FnMut(usize, usize)> Phases<F> {
    /// Settles the world to rest, within `solver.packing_max_substeps` substeps.
    fn settle(&mut self, world: &mut World, scene: &Scene) {
        world.wake_all();
        let done = self.substeps;
        let on_substep = &mut self.on_substep;
        let s = world.settle(scene.solver.packing_max_substeps, |n, awake| {
            on_substep(done + n, awake)
        });
        self.substeps += s.substeps;
        self.settled &= s.settled;
        self.rest_speed = s.rest_speed;
    }

    /// Raises the cell from flat to vertical over `time`: at each substep the gravity in its
    /// plane is `g sin(pi t / (2 time))` and the lids are pushed with the rest of their
    /// weight. Every body is kept awake, since a sleeping one would not feel the change.
    fn tilt(&mut self, world: &mut World, time: f64, dt: f64) {
        let n = tilt_substeps(time, dt);
        for k in 1..=n {
            let fraction = (std::f64::consts::FRAC_PI_2 * k as f64 / n as f64).sin();
            world.set_gravity_fraction(fraction);
            world.press_lids(1.0 - fraction);
            world.wake_all();
            world.substep();
            self.substeps += 1;
            if self.substeps.is_multiple_of(20) {
                (self.on_substep)(self.substeps, world.awake_count());
            }
        }
        world.set_gravity_fraction(1.0);
        world.press_lids(0.0);
    }
}

/// The most substeps the protocol of `scene` can take: each settling's bound, and the tilt.
pub fn max_substeps(scene: &Scene) -> usize {
    let bound = scene.solver.packing_max_substeps;
    match scene.packing.protocol {
        Protocol::Rain => bound,
        Protocol::Deposit => 2 * bound,
        Protocol::Tilt => 2 * bound + tilt_substeps(scene.packing.tilt_time, scene.solver.dt),
    }
}

/// Substeps of a tilt over `time` at the substep `dt`.
fn tilt_substeps(time: f64, dt: f64) -> usize {
    (time / dt).ceil().max(1.0) as usize
}

/// Prepares the packing of `scene` from the loose deposit in `world` by the scene's protocol,
/// and says how its settlings went: the substeps of every phase together, settled only if
/// every settling came to rest within its bound, the rest speed of the last.
/// `on_substep(substeps, awake)` reports progress.
pub fn prepare(scene: &Scene, world: &mut World, on_substep: impl FnMut(usize, usize)) -> Settling {
    let p = &scene.packing;
    let mut phases = Phases {
        substeps: 0,
        settled: true,
        rest_speed: 0.0,
        on_substep,
    };
    match p.protocol {
        Protocol::Rain => phases.settle(world, scene),
        Protocol::Deposit => {
            world.set_friction(p.deposit_friction, p.deposit_friction);
            phases.settle(world, scene);
            world.set_material_friction(scene);
            phases.settle(world, scene);
        }
        Protocol::Tilt => {
            world.set_friction(p.deposit_friction, p.deposit_friction);
            world.set_gravity_fraction(0.0);
            world.press_lids(1.0);
            phases.settle(world, scene);
            world.set_material_friction(scene);
            phases.tilt(world, p.tilt_time, scene.solver.dt);
            phases.settle(world, scene);
        }
    }
    Settling {
        substeps: phases.substeps,
        settled: phases.settled,
        rest_speed: phases.rest_speed,
    }
}
