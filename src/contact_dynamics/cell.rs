//! The scene as a contact-dynamics system: the cell, the intruder, the lids and the discs
//! of a state 0, with the geometry and conventions of [`crate::sim::world`] (the engine is
//! not copied, the geometry is): the run's frame (`x` from the intruder's axis, `y` up from
//! the tip's initial height), two side walls and the floor in two pieces leaving the slot
//! `|x| < D/2`, all boxes 5 `d_g` thick; the intruder a capsule of radius `D/2` whose upper
//! round end is the tip and whose lower end lies far below the floor; lids as boxes of the
//! scene's thickness and weight over the widths [`crate::sim::packing::lids`] gives them;
//! discs of mass `pi r^2 density/1000` and inertia `m r^2/2`; friction `material.friction`
//! on the discs' and lids' surfaces, `material.wall_friction` on the walls', floor's and
//! intruder's, a contact taking the mean of its two.
//!
//! The discs take slots in order of height (then of `x`), so the solver's sweeps run from
//! the bottom of the pile to the top and neighbours sit close in memory; the population's
//! order is restored whenever positions or contacts leave the engine.

use super::bodies::{Bodies, Shape};
use super::settings::Settings;
use super::stepper::{SavedSystem, System};
use crate::dem::State0;
use crate::input::scene::{Scene, GRAVITY};
use crate::output::contacts::{body, Contact};
use crate::sim::contacts::Boundaries;
use crate::sim::world::{areal_density, CellGeometry};

/// Thickness of the walls and floor pieces, `d_g`, as rapier's world builds them.
pub const WALL_THICKNESS: f64 = 5.0;

/// Why a state 0 cannot be made into a system.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// The state 0 has as many radii as positions, and as many lids as the scene.
    #[error("state 0 ({origin}): {what}")]
    Inconsistent {
        /// Where state 0 came from.
        origin: String,
        /// What does not fit.
        what: String,
    },
}

/// The scene's system and where its bodies are.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The system.
    pub system: System,
    /// Slot of each disc of the population (in the order of `positions.npy`).
    pub slot_of_disc: Vec<u32>,
    /// Slot of the intruder.
    pub intruder: usize,
    /// Height of the tip above the capsule's centre, `d_g`.
    tip_above_centre: f64,
    /// Height of each lid's bottom below its centre, `d_g`.
    lid_half_height: f64,
    /// Current tip height, `d_g`.
    tip_y: f64,
}

/// Mass of a small disc's weight `m_g g` of `scene` in the engine's units (mass unit times
/// `d_g`/s^2): the unit of the recorded forces.
pub fn weight_unit(scene: &Scene) -> f64 {
    let r = scene.discs.small_diameter / 2.0;
    areal_density(scene) as f64 * std::f64::consts::PI * r * r * GRAVITY
}

impl Cell {
    /// The system of `scene` with the discs and lids of `state0`, at rest, the tip at
    /// `y = 0`, stepped with `settings`.
    pub fn new(scene: &Scene, state0: &State0, settings: &Settings) -> Result<Cell, CellError> {
        let inconsistent = |what: String| CellError::Inconsistent {
            origin: state0.origin.clone(),
            what,
        };
        let n = state0.positions.len();
        if state0.radii.len() != n {
            return Err(inconsistent(format!(
                "{n} positions but {} radii",
                state0.radii.len()
            )));
        }
        if state0.lid_bottoms.len() != scene.lids.count {
            return Err(inconsistent(format!(
                "{} lids, the scene has lids.count = {}",
                state0.lid_bottoms.len(),
                scene.lids.count
            )));
        }
        if let Some(i) = state0
            .positions
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(inconsistent(format!("disc {i} has no position")));
        }
        let geometry = CellGeometry::of(scene);
        let m = &scene.material;
        let density = areal_density(scene) as f64;
        let mut bodies = Bodies::new();
        // Bottom to top, then left to right; ties keep the population's order.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| {
            let (p, q) = (state0.positions[i], state0.positions[j]);
            p[1].total_cmp(&q[1]).then(p[0].total_cmp(&q[0]))
        });
        let mut slot_of_disc = vec![0u32; n];
        for &i in &order {
            let r = state0.radii[i] as f64;
            let p = state0.positions[i];
            let mass = density * std::f64::consts::PI * r * r;
            let slot = bodies.add_disc(
                [p[0] as f64, p[1] as f64],
                r,
                mass,
                true,
                m.friction,
                i as i32,
            );
            slot_of_disc[i] = slot as u32;
        }
        let specs = crate::sim::packing::lids(scene, 0.0);
        let half_h = scene.lids.thickness / 2.0;
        for (k, (spec, &bottom)) in specs.iter().zip(&state0.lid_bottoms).enumerate() {
            let (x0, x1) = (spec.x_range[0] as f64, spec.x_range[1] as f64);
            bodies.add_lid(
                [(x0 + x1) / 2.0, bottom as f64 + half_h],
                [(x1 - x0) / 2.0, half_h],
                spec.mass as f64,
                m.friction,
                body::lid(k),
            );
        }
        // The cell as rapier's world has it: side walls rising well above the cell, the
        // floor's two pieces reaching under the walls.
        let (hw, floor_y, t) = (geometry.half_width, geometry.floor_y, WALL_THICKNESS);
        let wall_top = geometry.top_y + scene.cell.height;
        let wall_half_h = (wall_top - floor_y) / 2.0 + t;
        let wall_y = floor_y + wall_half_h - t;
        let wall = Shape::Box {
            half: [t / 2.0, wall_half_h],
        };
        bodies.add_imposed(
            [-hw - t / 2.0, wall_y],
            wall,
            m.wall_friction,
            body::LEFT_WALL,
        );
        bodies.add_imposed(
            [hw + t / 2.0, wall_y],
            wall,
            m.wall_friction,
            body::RIGHT_WALL,
        );
        let half_d = scene.intruder.width / 2.0;
        let piece_half_w = (hw + t - half_d) / 2.0;
        for side in [-1.0, 1.0] {
            bodies.add_imposed(
                [side * (half_d + piece_half_w), floor_y - t / 2.0],
                Shape::Box {
                    half: [piece_half_w, t / 2.0],
                },
                m.wall_friction,
                body::FLOOR,
            );
        }
        let radius = half_d;
        let below = scene.intruder.tip_height + 2.0 * t + radius;
        let half_length = (scene.intruder.tip_height + below) / 2.0;
        let intruder = bodies.add_imposed(
            [0.0, -radius - half_length],
            Shape::Capsule {
                half_length,
                radius,
            },
            m.wall_friction,
            body::INTRUDER,
        );
        Ok(Cell {
            system: System::new(bodies, [0.0, -GRAVITY], settings),
            slot_of_disc,
            intruder,
            tip_above_centre: radius + half_length,
            lid_half_height: half_h,
            tip_y: 0.0,
        })
    }

    /// Current tip height, `d_g`.
    pub fn tip_y(&self) -> f64 {
        self.tip_y
    }

    /// What the cell carries from one time step to the next: the system's state and the
    /// tip's height (the rest is made again from the scene and state 0).
    pub fn saved(&self) -> (SavedSystem, f64) {
        (self.system.saved(), self.tip_y)
    }

    /// Puts back what [`Cell::saved`] took, into a cell made from the same scene, state 0
    /// and settings.
    pub fn restore(&mut self, (system, tip_y): (SavedSystem, f64)) {
        self.system.restore(system);
        self.tip_y = tip_y;
    }

    /// Orders the intruder's tip to height `tip_y`; it gets there during the next time step.
    pub fn move_tip_to(&mut self, tip_y: f64) {
        let centre = tip_y - self.tip_above_centre;
        self.system.bodies.order_to(self.intruder, [0.0, centre]);
        self.tip_y = tip_y;
    }

    /// Centres of the discs, in the population's order, `d_g`.
    pub fn disc_positions(&self) -> Vec<[f32; 2]> {
        let pos = &self.system.bodies.pos;
        self.slot_of_disc
            .iter()
            .map(|&s| {
                let p = pos[s as usize];
                [p[0] as f32, p[1] as f32]
            })
            .collect()
    }

    /// The discs' radii in the order of the run folder, `d_g`.
    pub fn disc_radii(&self) -> Vec<f32> {
        let radius = &self.system.bodies.radius;
        self.slot_of_disc
            .iter()
            .map(|&s| radius[s as usize] as f32)
            .collect()
    }

    /// The lids as boxes `[x_min, x_max, y_min, y_max]`, `d_g`.
    pub fn lid_boxes(&self) -> Vec<[f32; 4]> {
        let b = &self.system.bodies;
        (b.discs..b.first_imposed())
            .map(|s| {
                let [cx, cy] = b.pos[s];
                let [hx, hy] = b.lid_half[s - b.discs];
                [
                    (cx - hx) as f32,
                    (cx + hx) as f32,
                    (cy - hy) as f32,
                    (cy + hy) as f32,
                ]
            })
            .collect()
    }

    /// Height of each lid's bottom face, `d_g` (the row of `lids.npy`).
    pub fn lid_bottoms(&self) -> Vec<f32> {
        let b = &self.system.bodies;
        (b.discs..b.first_imposed())
            .map(|s| (b.pos[s][1] - self.lid_half_height) as f32)
            .collect()
    }

    /// The boundaries a disc can press into now, for the overlap measure of `steps.csv`.
    pub fn boundaries(&self, scene: &Scene) -> Boundaries {
        CellGeometry::of(scene).boundaries(self.tip_y as f32, self.lid_boxes())
    }

    /// The force-carrying contacts of the last time step in the project's format: bodies
    /// numbered as in the contact files, a boundary always first, of two discs the lower
    /// index first; forces are the impulses over the time step in units of `weight_unit`.
    pub fn contacts(&self, weight_unit: f64) -> Vec<Contact> {
        let label = &self.system.bodies.label;
        let scale = 1.0 / (self.system.dt() * weight_unit);
        self.system
            .contact_impulses()
            .map(|c| {
                let (la, lb) = (label[c.a], label[c.b]);
                // A boundary (negative) or the lower disc index goes first; swapping the
                // bodies turns the normal and the tangent round, and leaves both forces.
                let swap = lb < la;
                let (a, b, s) = if swap { (lb, la, -1.0) } else { (la, lb, 1.0) };
                Contact {
                    a,
                    b,
                    point: [c.point[0] as f32, c.point[1] as f32],
                    normal: [(s * c.normal[0]) as f32, (s * c.normal[1]) as f32],
                    normal_force: (c.impulse[0] * scale) as f32,
                    tangential_force: (c.impulse[1] * scale) as f32,
                }
            })
            .collect()
    }
}
