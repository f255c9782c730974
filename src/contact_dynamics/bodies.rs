//! The bodies of a contact-dynamics system and their degrees of freedom: rigid discs (two
//! translations and a rotation), lids (rigid blocks with one vertical translation, their
//! horizontal motion and rotation locked), and the fixed or kinematic bodies (the walls and
//! floor pieces as boxes, the intruder as a vertical capsule), whose motion is imposed and
//! which no impulse moves.
//!
//! Every body has one slot in flat arrays, discs first, then lids, then the imposed bodies,
//! so that a contact is always between two slots `a < b` and the solver needs no case per
//! kind: a locked or imposed degree of freedom is one whose inverse mass is 0. The mass
//! matrix is diagonal in each body's own frame at its centre (a disc's inertia is `m r^2/2`).

use serde::{Deserialize, Serialize};

/// The shape of an imposed body, in its own frame at its centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// An axis-aligned box of half-extents `half`, `d_g`.
    Box {
        /// Half-width and half-height, `d_g`.
        half: [f64; 2],
    },
    /// A vertical capsule: the segment from `-half_length` to `+half_length` along `y`,
    /// swept by a disc of `radius`.
    Capsule {
        /// Half-length of the straight part, `d_g`.
        half_length: f64,
        /// Radius of the round ends and half-width of the bar, `d_g`.
        radius: f64,
    },
}

/// The bodies of a system, in flat arrays indexed by slot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bodies {
    /// Centre of each body, `d_g`.
    pub pos: Vec<[f64; 2]>,
    /// Velocity of each body's centre and its angular velocity: `[vx, vy, omega]`, `d_g`/s
    /// and rad/s. An imposed body's is the one imposed for the current time step.
    pub vel: Vec<[f64; 3]>,
    /// Inverse mass along `x` and `y` and inverse moment of inertia, per body (0: locked or
    /// imposed), in the inverse of the engine's mass unit (and per `d_g^2` for the last).
    pub inv_mass: Vec<[f64; 3]>,
    /// Coulomb coefficient of each body's surface; a contact takes the mean of its two
    /// bodies' (rapier's rule, which the study's runs use).
    pub friction: Vec<f64>,
    /// The body's number in the run folder's contact files (a disc's index in
    /// `positions.npy`, or a boundary: [`crate::output::contacts::body`]).
    pub label: Vec<i32>,
    /// Radius of each disc, `d_g` (slots `0 .. discs`).
    pub radius: Vec<f64>,
    /// Half-width and half-height of each lid, `d_g` (slots `discs .. discs + lids`).
    pub lid_half: Vec<[f64; 2]>,
    /// Shape of each imposed body (slots `discs + lids ..`).
    pub shapes: Vec<Shape>,
    /// Where each imposed body has been ordered to be at the end of the next time step
    /// (`None`: it keeps its velocity).
    pub targets: Vec<Option<[f64; 2]>>,
    /// Number of discs.
    pub discs: usize,
    /// Number of lids.
    pub lids: usize,
}

impl Bodies {
    /// No bodies.
    pub fn new() -> Bodies {
        Bodies {
            pos: Vec::new(),
            vel: Vec::new(),
            inv_mass: Vec::new(),
            friction: Vec::new(),
            label: Vec::new(),
            radius: Vec::new(),
            lid_half: Vec::new(),
            shapes: Vec::new(),
            targets: Vec::new(),
            discs: 0,
            lids: 0,
        }
    }

    fn push(&mut self, pos: [f64; 2], inv_mass: [f64; 3], friction: f64, label: i32) -> usize {
        self.pos.push(pos);
        self.vel.push([0.0; 3]);
        self.inv_mass.push(inv_mass);
        self.friction.push(friction);
        self.label.push(label);
        self.pos.len() - 1
    }

    /// Adds a disc at rest of radius `r` and mass `m` (its inertia `m r^2/2`; with
    /// `rotates` false its rotation is locked). Discs come before any lid or imposed body.
    pub fn add_disc(
        &mut self,
        pos: [f64; 2],
        r: f64,
        m: f64,
        rotates: bool,
        friction: f64,
        label: i32,
    ) -> usize {
        assert!(self.lids == 0 && self.shapes.is_empty(), "discs come first");
        let inv_i = if rotates { 2.0 / (m * r * r) } else { 0.0 };
        let slot = self.push(pos, [1.0 / m, 1.0 / m, inv_i], friction, label);
        self.radius.push(r);
        self.discs += 1;
        slot
    }

    /// Adds a lid at rest: a box of half-extents `half` centred at `pos`, of mass `m`, free
    /// to move vertically only. Lids come after the discs and before any imposed body.
    pub fn add_lid(
        &mut self,
        pos: [f64; 2],
        half: [f64; 2],
        m: f64,
        friction: f64,
        label: i32,
    ) -> usize {
        assert!(self.shapes.is_empty(), "lids come before imposed bodies");
        let slot = self.push(pos, [0.0, 1.0 / m, 0.0], friction, label);
        self.lid_half.push(half);
        self.lids += 1;
        slot
    }

    /// Adds a body whose motion is imposed (fixed until given a velocity or a target).
    pub fn add_imposed(&mut self, pos: [f64; 2], shape: Shape, friction: f64, label: i32) -> usize {
        let slot = self.push(pos, [0.0; 3], friction, label);
        self.shapes.push(shape);
        self.targets.push(None);
        slot
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Slot of the first imposed body.
    pub fn first_imposed(&self) -> usize {
        self.discs + self.lids
    }

    /// The shape of imposed body `slot`.
    pub fn shape(&self, slot: usize) -> Shape {
        self.shapes[slot - self.first_imposed()]
    }

    /// Orders imposed body `slot` to be at `target` at the end of the next time step: it
    /// moves there at constant velocity within that one step, then stops (what rapier does
    /// with a position-driven kinematic body).
    pub fn order_to(&mut self, slot: usize, target: [f64; 2]) {
        let k = slot - self.first_imposed();
        self.targets[k] = Some(target);
    }

    /// Gives imposed body `slot` a constant velocity `[vx, vy]`, `d_g`/s.
    pub fn set_velocity(&mut self, slot: usize, v: [f64; 2]) {
        assert!(slot >= self.first_imposed(), "only imposed bodies");
        let k = slot - self.first_imposed();
        self.targets[k] = None;
        self.vel[slot] = [v[0], v[1], 0.0];
    }

    /// Mass of body `slot` along `y` (0 for an imposed body).
    pub fn mass_y(&self, slot: usize) -> f64 {
        let im = self.inv_mass[slot][1];
        if im > 0.0 {
            1.0 / im
        } else {
            0.0
        }
    }

    /// Fastest speed of any point of a disc or lid: the centre's speed plus the rim's
    /// speed of rotation, `d_g`/s (the measure of the rule of rest).
    pub fn fastest_point_speed(&self, slot: usize) -> f64 {
        let [vx, vy, w] = self.vel[slot];
        let rim = if slot < self.discs {
            w.abs() * self.radius[slot]
        } else {
            0.0
        };
        (vx * vx + vy * vy).sqrt() + rim
    }
}

impl Default for Bodies {
    fn default() -> Self {
        Bodies::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locked_and_imposed_freedoms_have_no_inverse_mass() {
        let mut b = Bodies::new();
        let d = b.add_disc([0.0, 0.0], 0.5, 2.0, true, 0.1, 0);
        let l = b.add_lid([0.0, 3.0], [2.0, 1.0], 4.0, 0.1, -5);
        let w = b.add_imposed([5.0, 0.0], Shape::Box { half: [1.0, 1.0] }, 0.1, -2);
        assert_eq!(b.inv_mass[d], [0.5, 0.5, 2.0 / (2.0 * 0.25)]);
        assert_eq!(b.inv_mass[l], [0.0, 0.25, 0.0]);
        assert_eq!(b.inv_mass[w], [0.0; 3]);
        assert_eq!(b.first_imposed(), 2);
        assert_eq!(b.shape(w), Shape::Box { half: [1.0, 1.0] });
        b.vel[d] = [3.0, 4.0, 2.0];
        assert_eq!(b.fastest_point_speed(d), 5.0 + 1.0);
    }
}
