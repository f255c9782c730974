//! The protocols of preparation: how the loose deposit (the discs in rows around the
//! intruder, the lids flat above them) is made into the packing at rest that is state 0.
//!
//! Each protocol is a sequence of phases on the world: a settling to rest under some gravity
//! and friction, a compaction with the friction lowered, or a ramp of the gravity over a set
//! time.
//!
//! A compaction with little or no friction is not asked to rest by the scene's rule: nothing
//! holds a frictionless disc from sliding, and at full size a frictionless pile under its
//! load creeps on for good, a few hundred discs near the floor at 1 to 5 `d_g`/s, while its
//! height changes by about a thousandth (docs/decisions.md, "The packing's
//! preparation"). It ends at rest, or once the discs' root-mean-square speed has fallen
//! below [`COMPACT_RMS_SPEED`] of the scene's rest speed with every lid slower than the rest
//! speed: the field's usual end of a frictionless deposit (a kinetic energy threshold), with
//! the lids to tell a pile that has come down from one that has not yet begun to move (a
//! flat cell's discs start still and wait for the lids' push). The material's friction then
//! brings the pile to rest by the scene's rule.
//!
//! A protocol ends with the scene's material, full gravity and no push on the lids, so the
//! withdrawal never knows which one made its packing. To add one, add its variant to
//! [`Protocol`], its checks to the scene's validation, and its phases here.

use crate::input::scene::{Protocol, Scene};
use crate::sim::world::{Settling, World};

/// End of a compaction: the discs' root-mean-square speed below this share of
/// `solver.sleep_velocity`.
pub const COMPACT_RMS_SPEED: f64 = 0.5;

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

    /// Compacts the pile with the friction it has: until it rests, or until the discs' rms
    /// speed falls below [`COMPACT_RMS_SPEED`] of the rest speed with every lid slower than
    /// the rest speed, within `solver.packing_max_substeps` substeps.
    fn compact(&mut self, world: &mut World, scene: &Scene) {
        world.wake_all();
        let still = COMPACT_RMS_SPEED * scene.solver.sleep_velocity;
        for n in 1..=scene.solver.packing_max_substeps {
            world.substep();
            self.substeps += 1;
            let at_rest = !world.any_awake();
            if self.substeps.is_multiple_of(20) || at_rest {
                (self.on_substep)(self.substeps, world.awake_count());
            }
            // The rms speed is a scan of every disc: once every 20 substeps is enough.
            let slow = || {
                world.max_lid_speed() < scene.solver.sleep_velocity
                    && world.rms_disc_speed() < still
            };
            if at_rest || (n.is_multiple_of(20) && slow()) {
                return;
            }
        }
        self.settled = false;
    }

    /// Raises the cell from flat to vertical over `packing.tilt_time`: at each substep the
    /// gravity in its plane is `g sin(pi t / (2 tilt_time))` and the lids are pushed with the rest of their
    /// weight. Every body is kept awake, since a sleeping one would not feel the change.
    fn tilt(&mut self, world: &mut World, scene: &Scene) {
        let n = scene.packing.tilt_substeps(scene.solver.dt);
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
        Protocol::Tilt => 2 * bound + scene.packing.tilt_substeps(scene.solver.dt),
    }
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
            phases.compact(world, scene);
            world.set_material_friction(scene);
            phases.settle(world, scene);
        }
        Protocol::Tilt => {
            world.set_friction(p.deposit_friction, p.deposit_friction);
            world.set_gravity_fraction(0.0);
            world.press_lids(1.0);
            world.limit_lid_speed(p.press_speed);
            phases.compact(world, scene);
            world.limit_lid_speed(f64::INFINITY);
            world.set_material_friction(scene);
            phases.tilt(world, scene);
            phases.settle(world, scene);
        }
    }
    Settling {
        substeps: phases.substeps,
        settled: phases.settled,
        rest_speed: phases.rest_speed,
    }
}
