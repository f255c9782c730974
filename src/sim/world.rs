//! The physical world: the only module that names rapier2d types.
//!
//! Rigid discs (dynamic balls), the cell (floor with a slot of width `D` at the centre and two
//! side walls, all fixed), the lids (dynamic blocks free to move vertically only) and the
//! intruder (a kinematic, position-driven bar of width `D` with a semicircular tip, filling
//! the slot). Lengths are in `d_g`, times in seconds, gravity is 9.81 m/s^2 expressed in
//! `d_g`/s^2. The frame is the one of the run: `x` from the intruder's axis, `y` up from the
//! tip's initial height, so the floor lies at `y = -tip_height`.
//!
//! rapier2d's defaults suit human-size game objects; a 4 mm grain has a time scale
//! sqrt(d_g/g) = 20 ms, so the contact constraints are made stiff (natural frequency of order
//! 1 kHz against the default 30 Hz) and the sleep rule is set from the scene.

use crate::input::scene::{Scene, GRAVITY};
use crate::output::contacts::{body, Contact};
use crate::sim::contacts::Boundaries;
use rapier2d::prelude::*;

/// Thickness of the fixed walls and floor, `d_g`: thick enough that no disc can cross one in
/// a substep even at the engine's speed cap.
const WALL_THICKNESS: f32 = 5.0;

/// Geometry of the cell in the run's frame, shared by the world, the checks and the figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellGeometry {
    /// Inner half-width of the cell, `d_g`.
    pub half_width: f64,
    /// Height of the floor's top surface, `d_g` (negative: the tip starts above it).
    pub floor_y: f64,
    /// Height of the top of the side walls, `d_g`.
    pub top_y: f64,
    /// Width of the intruder, which is also the width of the slot, `d_g`.
    pub intruder_width: f64,
}

impl CellGeometry {
    /// The cell of a scene.
    pub fn of(scene: &Scene) -> CellGeometry {
        CellGeometry {
            half_width: scene.cell.width / 2.0,
            floor_y: -scene.intruder.tip_height,
            top_y: scene.cell.height - scene.intruder.tip_height,
            intruder_width: scene.intruder.width,
        }
    }

    /// The boundaries a disc can press into in this cell, with the intruder's tip at
    /// `tip_y` and the lids as the boxes `lids` (`d_g`).
    pub fn boundaries(&self, tip_y: f32, lids: Vec<[f32; 4]>) -> Boundaries {
        Boundaries {
            half_width: self.half_width as f32,
            floor_y: self.floor_y as f32,
            intruder_width: self.intruder_width as f32,
            tip_y,
            lids,
        }
    }
}

/// Why a saved world could not be restored.
#[derive(Debug, thiserror::Error)]
#[error("not a saved world of this version of intruder: {0}")]
pub struct RestoreError(String);

/// One disc of the population: its radius and where the deposit starts it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscSpec {
    /// Radius, `d_g`.
    pub radius: f32,
    /// Initial centre, `d_g`.
    pub position: [f32; 2],
}

/// A confining lid: a rigid block moving vertically only.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LidSpec {
    /// Left and right edges, `d_g`.
    pub x_range: [f32; 2],
    /// Initial height of its bottom face, `d_g`.
    pub bottom_y: f32,
    /// Height of the block, `d_g`.
    pub thickness: f32,
    /// Mass in the engine's mass unit (the disc density is 1 per `d_g^2` in that unit
    /// times the scene density over 1000 kg/m^3).
    pub mass: f32,
}

/// How a settling to rest ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// Engine substeps taken.
    pub substeps: usize,
    /// Whether every disc and lid came to rest (else the bound was reached).
    pub settled: bool,
    /// Residual speed at the accepted rest, `d_g`/s: the largest speed of any disc or lid
    /// on the last substep before the sleep rule stopped them all (the engine zeroes the
    /// velocity of a body it puts to sleep, so the speed after rest is always 0). For an
    /// unsettled settling, the largest speed on the last substep.
    pub rest_speed: f64,
}

/// The rigid-body world of one experiment. It can be saved whole ([`World::save`]) and
/// restored ([`World::restore`]): contacts, warm-start impulses and sleep timers included, so
/// a restored world continues exactly as the original would have.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct World {
    physics: PhysicsWorld,
    discs: Vec<RigidBodyHandle>,
    lids: Vec<RigidBodyHandle>,
    lid_specs: Vec<LidSpec>,
    intruder: RigidBodyHandle,
    /// Half-height of the straight part of the intruder's capsule.
    intruder_half_length: f32,
    intruder_radius: f32,
    /// Current tip height, `d_g`.
    tip_y: f64,
    /// Simulated time since the world was built, s.
    time: f64,
}

/// Mass per `d_g^2` of disc area in the engine (water = 1), from the scene's density.
pub fn areal_density(scene: &Scene) -> f32 {
    (scene.discs.density / 1000.0) as f32
}

fn integration_parameters(scene: &Scene) -> IntegrationParameters {
    let s = &scene.solver;
    IntegrationParameters {
        dt: s.dt as f32,
        num_solver_iterations: s.iterations,
        contact_softness: SpringCoefficients::new(
            s.contact_frequency as f32,
            s.contact_damping as f32,
        ),
        static_contact_softness: SpringCoefficients::new(
            s.static_contact_frequency as f32,
            s.contact_damping as f32,
        ),
        normalized_max_corrective_velocity: s.max_corrective_velocity as f32,
        // length_unit stays 1: one engine length unit is one d_g, so the engine's default
        // slop (0.005), prediction distance (0.02) and contact-recycling distance are read
        // as fractions of a grain, which is the scale the study needs.
        ..IntegrationParameters::default()
    }
}

/// The fixed cell on one fixed body: the two side walls, then the floor in two pieces that
/// leave the slot `|x| < D/2` for the intruder.
fn insert_cell(physics: &mut PhysicsWorld, scene: &Scene) {
    let cell = CellGeometry::of(scene);
    let m = &scene.material;
    let hw = cell.half_width as f32;
    let floor_y = cell.floor_y as f32;
    // Side walls rise well above the cell so that the loose deposit, which starts taller
    // than the settled pile, stays inside them.
    let wall_top = (cell.top_y as f32) + scene.cell.height as f32;
    let wall_half_h = (wall_top - floor_y) / 2.0 + WALL_THICKNESS;
    let wall = |x: f32| {
        ColliderBuilder::cuboid(WALL_THICKNESS / 2.0, wall_half_h)
            .translation(Vector::new(x, floor_y + wall_half_h - WALL_THICKNESS))
            .friction(m.wall_friction as f32)
            .restitution(m.restitution as f32)
    };
    let fixed = physics.bodies.insert(RigidBodyBuilder::fixed());
    let colliders = &mut physics.colliders;
    let bodies = &mut physics.bodies;
    colliders.insert_with_parent(wall(-hw - WALL_THICKNESS / 2.0), fixed, bodies);
    colliders.insert_with_parent(wall(hw + WALL_THICKNESS / 2.0), fixed, bodies);
    let half_d = (scene.intruder.width / 2.0) as f32;
    let piece_half_w = (hw + WALL_THICKNESS - half_d) / 2.0;
    for side in [-1.0f32, 1.0] {
        colliders.insert_with_parent(
            ColliderBuilder::cuboid(piece_half_w, WALL_THICKNESS / 2.0)
                .translation(Vector::new(
                    side * (half_d + piece_half_w),
                    floor_y - WALL_THICKNESS / 2.0,
                ))
                .friction(m.wall_friction as f32)
                .restitution(m.restitution as f32),
            fixed,
            bodies,
        );
    }
}

/// The intruder, its tip at `y = 0`: a kinematic body with a capsule whose upper round end
/// is the tip. Its lower end lies far below the floor, so the bar fills the slot during the
/// whole withdrawal. Returns the body, the half-length of the capsule's straight part and
/// its radius.
fn insert_intruder(physics: &mut PhysicsWorld, scene: &Scene) -> (RigidBodyHandle, f32, f32) {
    let m = &scene.material;
    let radius = (scene.intruder.width / 2.0) as f32;
    let below = scene.intruder.tip_height as f32 + 2.0 * WALL_THICKNESS + radius;
    let half_length = (scene.intruder.tip_height as f32 + below) / 2.0;
    let (intruder, _) = physics.insert(
        RigidBodyBuilder::kinematic_position_based()
            .translation(Vector::new(0.0, -radius - half_length)),
        ColliderBuilder::capsule_y(half_length, radius)
            .friction(m.wall_friction as f32)
            .restitution(m.restitution as f32),
    );
    (intruder, half_length, radius)
}

/// The discs: dynamic balls of the scene's density, allowed to sleep, in the given order.
fn insert_discs(
    physics: &mut PhysicsWorld,
    scene: &Scene,
    discs: &[DiscSpec],
) -> Vec<RigidBodyHandle> {
    let m = &scene.material;
    let density = areal_density(scene);
    discs
        .iter()
        .map(|d| {
            let (h, _) = physics.insert(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(d.position[0], d.position[1]))
                    .can_sleep(true),
                ColliderBuilder::ball(d.radius)
                    .density(density)
                    .friction(m.friction as f32)
                    .restitution(m.restitution as f32),
            );
            h
        })
        .collect()
}

/// The lids: dynamic blocks of the given mass, free to move vertically only.
fn insert_lids(
    physics: &mut PhysicsWorld,
    scene: &Scene,
    lids: &[LidSpec],
) -> Vec<RigidBodyHandle> {
    let m = &scene.material;
    lids.iter()
        .map(|l| {
            let half_w = (l.x_range[1] - l.x_range[0]) / 2.0;
            let (h, _) = physics.insert(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(
                        (l.x_range[0] + l.x_range[1]) / 2.0,
                        l.bottom_y + l.thickness / 2.0,
                    ))
                    .enabled_translations(false, true)
                    .lock_rotations(),
                ColliderBuilder::cuboid(half_w, l.thickness / 2.0)
                    .mass(l.mass)
                    .friction(m.friction as f32)
                    .restitution(m.restitution as f32),
            );
            h
        })
        .collect()
}

impl World {
    /// Builds the cell, the intruder with its tip at `y = 0`, the given discs and lids. The
    /// bodies are inserted in this order (the cell, the intruder, the discs, the lids): the
    /// engine's handles and its solver's order follow it, so a run depends on it.
    pub fn new(scene: &Scene, discs: &[DiscSpec], lids: &[LidSpec]) -> World {
        let mut physics = PhysicsWorld {
            gravity: Vector::new(0.0, -GRAVITY as f32),
            integration_parameters: integration_parameters(scene),
            ..PhysicsWorld::default()
        };
        insert_cell(&mut physics, scene);
        let (intruder, half_length, radius) = insert_intruder(&mut physics, scene);
        let discs_inserted = insert_discs(&mut physics, scene, discs);
        let lids_inserted = insert_lids(&mut physics, scene, lids);
        let mut world = World {
            physics,
            discs: discs_inserted,
            lids: lids_inserted,
            lid_specs: lids.to_vec(),
            intruder,
            intruder_half_length: half_length,
            intruder_radius: radius,
            tip_y: 0.0,
            time: 0.0,
        };
        world.set_sleep_rule(scene.solver.sleep_velocity, scene.solver.sleep_time);
        world
    }

    /// The colliders of the cell, the intruder and the lids (every collider that is not a
    /// disc), as the engine holds them, for the tests of [`crate::sim::contacts`].
    #[cfg(test)]
    pub(crate) fn boundary_colliders(&self) -> impl Iterator<Item = &Collider> {
        self.physics
            .colliders
            .iter()
            .map(|(_, c)| c)
            .filter(|c| c.parent().is_none_or(|b| !self.discs.contains(&b)))
    }

    /// The whole world as bytes (engine state included), for checkpoints and cached packings.
    pub fn save(&self) -> Vec<u8> {
        postcard::to_stdvec(self).expect("a world always serialises")
    }

    /// A world saved by [`World::save`].
    pub fn restore(bytes: &[u8]) -> Result<World, RestoreError> {
        postcard::from_bytes(bytes).map_err(|e| RestoreError(e.to_string()))
    }

    /// Applies a scene's solver settings and rule of rest (e.g. to a cached packing built
    /// under other solver settings).
    pub fn apply_solver(&mut self, scene: &Scene) {
        self.physics.integration_parameters = integration_parameters(scene);
        self.set_sleep_rule(scene.solver.sleep_velocity, scene.solver.sleep_time);
    }

    /// Sets the rule of rest on every body, the kinematic intruder included (it has a sleep
    /// timer of its own, which would otherwise hold every step for the default 0.5 s).
    pub fn set_sleep_rule(&mut self, velocity: f64, time: f64) {
        let handles = self
            .discs
            .iter()
            .chain(self.lids.iter())
            .chain(std::iter::once(&self.intruder));
        for &h in handles {
            let a = self.physics.bodies[h].activation_mut();
            // The engine lets a body sleep while its pose moves by less than twice its
            // threshold times dt in a substep (the centre's move plus the rotation's chord at
            // the rim, rapier 0.36 `update_energy`): half the scene's speed makes the scene's
            // the fastest speed of any point of a still body.
            a.normalized_linear_threshold = (0.5 * velocity) as f32;
            a.angular_threshold = 0.5;
            a.time_until_sleep = time as f32;
        }
    }

    /// Advances the world by one engine substep.
    pub fn substep(&mut self) {
        self.physics.step();
        self.time += self.physics.integration_parameters.dt as f64;
    }

    /// Steps the world until every disc and lid is asleep, or `max_substeps` have been taken.
    /// `on_substep(substeps_so_far, awake)` is called after each substep (for progress).
    pub fn settle(
        &mut self,
        max_substeps: usize,
        mut on_substep: impl FnMut(usize, usize),
    ) -> Settling {
        // At least one substep: a move of the intruder is only carried out by the next one,
        // and only then does the engine wake what the move touches.
        let mut substeps = 0;
        let mut last_speed = 0.0;
        // The body that was furthest from rest at the last speed scan: while it cannot be
        // put to sleep by the next substep, neither can the pile, so this substep's speeds
        // will not be the rest speed and the O(bodies) scan is skipped.
        let mut least_still: Option<RigidBodyHandle> = None;
        loop {
            self.substep();
            substeps += 1;
            // While the pile moves the first bodies checked are awake: this test is O(1)
            // then, and a full count is only made for the progress report.
            let at_rest = !self.any_awake();
            if substeps % 20 == 0 || at_rest {
                on_substep(substeps, if at_rest { 0 } else { self.awake_count() });
            }
            if at_rest || substeps >= max_substeps {
                return Settling {
                    substeps,
                    settled: at_rest,
                    rest_speed: if at_rest {
                        last_speed
                    } else {
                        self.max_speed()
                    },
                };
            }
            if least_still.is_none_or(|h| self.may_sleep_next_substep(h)) {
                (last_speed, least_still) = self.max_speed_and_least_still();
            }
        }
    }

    /// Whether the next substep could put body `h` to sleep: the engine sleeps only bodies
    /// that have been still for the sleep time, and the timer grows by one dt a substep.
    /// One more dt of slack keeps the answer safe against the rounding of the timer (with
    /// none, the test `rest_speed_is_that_of_the_last_substep_before_rest` fails).
    fn may_sleep_next_substep(&self, h: RigidBodyHandle) -> bool {
        let body = &self.physics.bodies[h];
        let dt = self.physics.integration_parameters.dt;
        let a = body.activation();
        body.is_sleeping() || a.time_since_can_sleep + 2.0 * dt >= a.time_until_sleep
    }

    /// The largest centre speed of any disc or lid, `d_g`/s, and the awake one that has
    /// been still for the shortest time (`None` if all are asleep), in one pass.
    fn max_speed_and_least_still(&self) -> (f64, Option<RigidBodyHandle>) {
        let mut max_speed = 0.0f64;
        let mut least_still: Option<(f32, RigidBodyHandle)> = None;
        for &h in self.discs.iter().chain(self.lids.iter()) {
            let body = &self.physics.bodies[h];
            max_speed = max_speed.max(body.linvel().length() as f64);
            if !body.is_sleeping() {
                let still_for = body.activation().time_since_can_sleep;
                if least_still.is_none_or(|(t, _)| still_for < t) {
                    least_still = Some((still_for, h));
                }
            }
        }
        (max_speed, least_still.map(|(_, h)| h))
    }

    /// Orders the intruder's tip to height `tip_y`; it gets there during the next substep.
    pub fn move_tip_to(&mut self, tip_y: f64) {
        let centre = tip_y as f32 - self.intruder_radius - self.intruder_half_length;
        self.physics.bodies[self.intruder].set_next_kinematic_translation(Vector::new(0.0, centre));
        self.tip_y = tip_y;
    }

    /// Wakes every disc and lid (e.g. before the first settling, or to test a rest).
    pub fn wake_all(&mut self) {
        for &h in self.discs.iter().chain(self.lids.iter()) {
            self.physics
                .islands
                .wake_up(&mut self.physics.bodies, h, true);
        }
    }

    /// Sets the Coulomb coefficient of the discs' and lids' surfaces to `grains` and of the
    /// walls', the floor's and the intruder's to `walls` (a contact takes the mean of its two
    /// surfaces', the engine's rule), e.g. for a frictionless deposit.
    pub fn set_friction(&mut self, grains: f64, walls: f64) {
        let p = &mut self.physics;
        for (_, c) in p.colliders.iter_mut() {
            c.set_friction(walls as f32);
        }
        for &b in self.discs.iter().chain(self.lids.iter()) {
            for &c in p.bodies[b].colliders() {
                p.colliders[c].set_friction(grains as f32);
            }
        }
    }

    /// The scene's own Coulomb coefficients on every surface.
    pub fn set_material_friction(&mut self, scene: &Scene) {
        self.set_friction(scene.material.friction, scene.material.wall_friction);
    }

    /// Gravity in the plane of the cell, as a fraction of `g` (1: the cell stands vertical;
    /// 0: it lies flat).
    pub fn set_gravity_fraction(&mut self, fraction: f64) {
        self.physics.gravity = Vector::new(0.0, -(GRAVITY * fraction) as f32);
    }

    /// Presses each lid down with `fraction` of its weight under the full `g`, besides the
    /// gravity the world applies (0: no push).
    pub fn press_lids(&mut self, fraction: f64) {
        for &h in &self.lids {
            let b = &mut self.physics.bodies[h];
            let push = -(GRAVITY * fraction) as f32 * b.mass();
            b.reset_forces(false);
            if push != 0.0 {
                b.add_force(Vector::new(0.0, push), true);
            }
        }
    }

    /// Damps each lid's motion so that, pushed by its weight and nothing else, it moves no
    /// faster than `speed` (`d_g`/s): a linear damping of `g / speed` per second. An infinite
    /// `speed` removes the damping.
    pub fn limit_lid_speed(&mut self, speed: f64) {
        let damping = if speed.is_finite() {
            GRAVITY / speed
        } else {
            0.0
        };
        for &h in &self.lids {
            self.physics.bodies[h].set_linear_damping(damping as f32);
        }
    }

    /// Whether any disc or lid is still awake.
    pub fn any_awake(&self) -> bool {
        self.discs
            .iter()
            .chain(self.lids.iter())
            .any(|&h| !self.physics.bodies[h].is_sleeping())
    }

    /// Number of discs and lids not yet asleep: the pile is at rest when this is zero.
    pub fn awake_count(&self) -> usize {
        self.discs
            .iter()
            .chain(self.lids.iter())
            .filter(|&&h| !self.physics.bodies[h].is_sleeping())
            .count()
    }

    /// Current tip height, `d_g`.
    pub fn tip_y(&self) -> f64 {
        self.tip_y
    }

    /// Simulated time since the world was built, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Centres of all discs, in the order of the population, `d_g`.
    pub fn disc_positions(&self) -> Vec<[f32; 2]> {
        self.discs
            .iter()
            .map(|&h| {
                let t = self.physics.bodies[h].translation();
                [t.x, t.y]
            })
            .collect()
    }

    /// Largest speed of any disc or lid centre, `d_g`/s.
    pub fn max_speed(&self) -> f64 {
        self.discs
            .iter()
            .chain(self.lids.iter())
            .map(|&h| self.physics.bodies[h].linvel().length() as f64)
            .fold(0.0, f64::max)
    }

    /// Largest speed of a lid, `d_g`/s (0 without lids).
    pub fn max_lid_speed(&self) -> f64 {
        self.lids
            .iter()
            .map(|&h| self.physics.bodies[h].linvel().length() as f64)
            .fold(0.0, f64::max)
    }

    /// Root-mean-square speed of the disc centres, `d_g`/s.
    pub fn rms_disc_speed(&self) -> f64 {
        let sum: f64 = self
            .discs
            .iter()
            .map(|&h| (self.physics.bodies[h].linvel().length() as f64).powi(2))
            .sum();
        (sum / self.discs.len().max(1) as f64).sqrt()
    }

    /// The bodies that hold the pile awake: every disc and lid that has not yet been still
    /// for the sleep time, as (index, centre, centre speed in `d_g`/s), discs first by their
    /// index in the population, then lids numbered after the discs. Empty at rest.
    pub fn restless(&self) -> Vec<(usize, [f32; 2], f64)> {
        self.discs
            .iter()
            .chain(self.lids.iter())
            .enumerate()
            .filter_map(|(i, &h)| {
                let b = &self.physics.bodies[h];
                let a = b.activation();
                (!b.is_sleeping() && a.time_since_can_sleep < a.time_until_sleep).then(|| {
                    let t = b.translation();
                    (i, [t.x, t.y], b.linvel().length() as f64)
                })
            })
            .collect()
    }

    /// Total kinetic energy of discs and lids, in engine units (mass unit times `d_g^2`/s^2).
    pub fn kinetic_energy(&self) -> f64 {
        self.discs
            .iter()
            .chain(self.lids.iter())
            .map(|&h| self.physics.bodies[h].kinetic_energy() as f64)
            .sum()
    }

    /// The boundaries a disc can press into now: the cell of `scene` (the scene this world
    /// was built from), the intruder where its tip stands and the lids where they are.
    pub fn boundaries(&self, scene: &Scene) -> Boundaries {
        CellGeometry::of(scene).boundaries(self.tip_y() as f32, self.lid_boxes())
    }

    /// The weight `m_g g` of a small disc of `scene` in the engine's units (mass unit times
    /// `d_g`/s^2): the unit of the recorded forces.
    pub fn weight_unit(scene: &Scene) -> f64 {
        let r = scene.discs.small_diameter / 2.0;
        areal_density(scene) as f64 * std::f64::consts::PI * r * r * GRAVITY
    }

    /// Every force-carrying contact now: between two discs, or between a disc or a lid and
    /// a wall, the floor, a lid or the intruder. Its force is the contact's impulse over the
    /// last engine step (the sum of the impulses of the solver's substeps, warm start
    /// included) divided by that step's `dt`, in units of `weight_unit` (`m_g g`). Read
    /// right after [`World::settle`], these are the forces of the rest state: a body put to
    /// sleep keeps the impulses of the last step in which it was solved, and a sleeping
    /// body does not move. In the order of the engine's contact graph, which is
    /// deterministic.
    pub fn contacts(&self, weight_unit: f64) -> Vec<Contact> {
        let p = &self.physics;
        let mut body_id = std::collections::HashMap::with_capacity(self.discs.len() + 8);
        for (i, &h) in self.discs.iter().enumerate() {
            body_id.insert(h, i as i32);
        }
        for (k, &h) in self.lids.iter().enumerate() {
            body_id.insert(h, body::lid(k));
        }
        body_id.insert(self.intruder, body::INTRUDER);
        // The fixed body holds the two side walls and the two pieces of the floor: the walls
        // are the fixed colliders centred farthest from the axis, the floor's pieces lie
        // between them.
        let fixed_x = |c: &Collider| {
            c.parent()
                .filter(|&b| p.bodies[b].is_fixed())
                .map(|_| c.translation().x.abs())
        };
        let wall_x = p
            .colliders
            .iter()
            .filter_map(|(_, c)| fixed_x(c))
            .fold(0.0, f32::max);
        let collider_id = |h: ColliderHandle| -> Option<i32> {
            let c = p.colliders.get(h)?;
            let parent = c.parent()?;
            match body_id.get(&parent) {
                Some(&id) => Some(id),
                None => {
                    let x = c.translation().x;
                    Some(if x <= -wall_x {
                        body::LEFT_WALL
                    } else if x >= wall_x {
                        body::RIGHT_WALL
                    } else {
                        body::FLOOR
                    })
                }
            }
        };
        let scale = 1.0 / (p.integration_parameters.dt as f64 * weight_unit);
        let mut out = Vec::new();
        for pair in p.narrow_phase.contact_pairs() {
            let (Some(a), Some(b)) = (collider_id(pair.collider1), collider_id(pair.collider2))
            else {
                continue;
            };
            let (Some(c1), Some(c2)) = (
                p.colliders.get(pair.collider1),
                p.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            for m in pair.solver_manifolds() {
                let n = m.data.normal;
                for sc in &m.data.solver_contacts {
                    let Some(pt) = m.points.get(sc.contact_indices()[0] as usize) else {
                        continue;
                    };
                    if pt.data.impulse == 0.0 && pt.data.tangent_impulse[0] == 0.0 {
                        continue;
                    }
                    let p1 = c1.position() * pt.local_p1;
                    let p2 = c2.position() * pt.local_p2;
                    // The solver pushes collider 1 along -n and collider 2 along +n with the
                    // normal impulse, and collider 1 along the tangent (n_y, -n_x) with the
                    // friction impulse: so collider 2 gets it along (-n_y, n_x).
                    out.push(Contact {
                        a,
                        b,
                        point: [(p1.x + p2.x) / 2.0, (p1.y + p2.y) / 2.0],
                        normal: [n.x, n.y],
                        normal_force: (pt.data.impulse as f64 * scale) as f32,
                        tangential_force: (pt.data.tangent_impulse[0] as f64 * scale) as f32,
                    });
                }
            }
        }
        out
    }

    /// Current lids as boxes `[x_min, x_max, y_min, y_max]`, `d_g`.
    pub fn lid_boxes(&self) -> Vec<[f32; 4]> {
        self.lids
            .iter()
            .zip(&self.lid_specs)
            .map(|(&h, spec)| {
                let y = self.physics.bodies[h].translation().y;
                [
                    spec.x_range[0],
                    spec.x_range[1],
                    y - spec.thickness / 2.0,
                    y + spec.thickness / 2.0,
                ]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_contact_load_model_uses_the_engines_spring_coefficients() {
        for (h, f, z) in [
            (2.5e-4, 1000.0, 1.0),
            (1e-3, 2000.0, 0.5),
            (6.25e-5, 8000.0, 1.0),
        ] {
            let (erp, cfm) = crate::input::contact_load::spring_coefficients(h, f, z);
            let spring = SpringCoefficients::<f32>::new(f as f32, z as f32);
            let (e, c) = (
                spring.erp(h as f32) as f64,
                spring.cfm_coeff(h as f32) as f64,
            );
            assert!(
                (erp - e).abs() < 1e-5 * e && (cfm - c).abs() < 1e-4 * c,
                "{erp} {e} {cfm} {c}"
            );
        }
    }
    use super::*;
    use crate::sim::packing;

    /// A saved and restored world continues bit for bit as the original does: this is what
    /// makes resumed runs identical to uninterrupted ones.
    #[test]
    fn a_restored_world_continues_exactly() {
        let mut scene = Scene::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/small.ron"
        )))
        .unwrap();
        scene.solver.packing_max_substeps = 150;
        let mut a = packing::build(&scene, |_, _| {}).world;
        let mut b = World::restore(&a.save()).unwrap();
        for world in [&mut a, &mut b] {
            for k in 1..=3 {
                world.move_tip_to(-(k as f64) * scene.intruder.step);
                world.settle(60, |_, _| {});
            }
        }
        assert_eq!(a.disc_positions(), b.disc_positions());
        assert_eq!(a.time(), b.time());
        assert!(World::restore(b"not a world").is_err());
    }
}
