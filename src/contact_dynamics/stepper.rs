//! One time step of the Moreau–Jean scheme, and the system it advances.
//!
//! Over a step of length `h` from `(q_k, v_k)`:
//!
//! 1. the imposed bodies take this step's velocity (a body ordered to a target gets there
//!    at constant velocity within the step);
//! 2. contacts are detected at `q_k` ([`super::detect`]) and overlaps beyond the slop are
//!    projected out of the positions ([`super::projection`]);
//! 3. a candidate contact is *active* when its gap predicted half a step ahead is closed,
//!    `g + (h/2) u_n(v_k) <= 0` (Siconos's `MoreauJeanOSI` rule with gamma = 1/2): only
//!    active contacts enter the contact problem, the others carry no impulse;
//! 4. the velocities jump by the external impulse and the contact impulses `r`:
//!    `M (v_k+1 - v_k) = h F_ext + H^T r`, with Signorini at the velocity level and exact
//!    Coulomb at each active contact ([`super::solver`]), the impulses warm-started from
//!    the previous step's by body pair;
//! 5. the positions advance by the theta-method, `q_k+1 = q_k + h ((1 - theta) v_k + theta
//!    v_k+1)` (the imposed bodies by their own velocity, exactly).
//!
//! Why Signorini on velocities with the active set from the gap at `q + h/2 v`, rather than
//! LMGC90's condition on the predicted gap (`0 <= r_n ⊥ g_k + h ((1-theta) u_k + theta
//! u_k+1) >= 0`): with theta = 1/2 the gap condition ends a closing contact with `u_k+1 =
//! -u_k - 2 g_k/h`, a rebound of up to the approach speed, where the study's contacts have
//! no restitution; the velocity condition with restitution 0 stops every impact dead. It is
//! also what Siconos's `MoreauJeanOSI` with `NewtonImpactFrictionNSL(e = 0)` solves, the
//! oracle of the small piles. The price is that an overlap a step makes is stopped but not
//! undone, which the gap correction of step 2 takes care of.

use super::bodies::Bodies;
use super::delassus::Row;
use super::detect::{Candidates, Detector};
use super::projection::{ProjectionReport, Projector};
use super::settings::Settings;
use super::solver::{solve, SolveReport, SolverKnobs};

/// What one time step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// The contact problem's solution.
    pub solve: SolveReport,
    /// Candidate contacts detected.
    pub candidates: usize,
    /// Contacts in the contact problem.
    pub active: usize,
    /// The gap correction.
    pub projection: ProjectionReport,
}

/// A contact-dynamics system: its bodies, gravity, the engine's settings and the state of
/// the stepping (contacts, warm-start impulses, buffers).
#[derive(Debug, Clone)]
pub struct System {
    /// The bodies.
    pub bodies: Bodies,
    /// Acceleration of gravity, `d_g`/s^2.
    pub gravity: [f64; 2],
    /// Simulated time, s.
    pub time: f64,
    h: f64,
    theta: f64,
    knobs: SolverKnobs,
    activation: f64,
    slop: f64,
    projection_sweeps: usize,
    detector: Detector,
    projector: Projector,
    cand: Candidates,
    rows: Vec<Row>,
    row_cand: Vec<u32>,
    warm_keys: Vec<u64>,
    warm_r: Vec<[f64; 2]>,
    v_start: Vec<[f64; 3]>,
}

/// What a [`System`] carries from one time step to the next beyond its settings: the
/// bodies, the clock and the warm-start impulses by pair. Restored into a system of the
/// same settings, it steps on exactly as the saved one would have (the rest is rebuilt at
/// every time step).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedSystem {
    bodies: Bodies,
    time: f64,
    warm_keys: Vec<u64>,
    warm_r: Vec<[f64; 2]>,
}

impl System {
    /// What the system carries to its next time step.
    pub fn saved(&self) -> SavedSystem {
        SavedSystem {
            bodies: self.bodies.clone(),
            time: self.time,
            warm_keys: self.warm_keys.clone(),
            warm_r: self.warm_r.clone(),
        }
    }

    /// Puts back what [`System::saved`] took, into a system made with the same settings.
    pub fn restore(&mut self, saved: SavedSystem) {
        self.bodies = saved.bodies;
        self.time = saved.time;
        self.warm_keys = saved.warm_keys;
        self.warm_r = saved.warm_r;
    }

    /// A system of `bodies` under `gravity`, stepped with `settings`.
    pub fn new(bodies: Bodies, gravity: [f64; 2], settings: &Settings) -> System {
        System {
            bodies,
            gravity,
            time: 0.0,
            h: settings.dt,
            theta: settings.theta,
            knobs: SolverKnobs {
                tolerance: settings.tolerance,
                max_iterations: settings.max_iterations,
                relaxation: settings.relaxation,
            },
            activation: settings.activation_distance,
            slop: settings.overlap_slop,
            projection_sweeps: settings.projection_sweeps,
            detector: Detector::new(),
            projector: Projector::new(),
            cand: Candidates::default(),
            rows: Vec::new(),
            row_cand: Vec::new(),
            warm_keys: Vec::new(),
            warm_r: Vec::new(),
            v_start: Vec::new(),
        }
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.h
    }

    /// Advances the system by one time step.
    pub fn step(&mut self) -> StepReport {
        let h = self.h;
        let first_imposed = self.bodies.first_imposed();
        // 1. The imposed bodies' velocities for this step.
        for k in 0..self.bodies.shapes.len() {
            if let Some(t) = self.bodies.targets[k] {
                let s = first_imposed + k;
                let p = self.bodies.pos[s];
                self.bodies.vel[s] = [(t[0] - p[0]) / h, (t[1] - p[1]) / h, 0.0];
            }
        }
        // 2. Detection, with room for the fastest pair to close in two steps.
        let v_max = self
            .bodies
            .vel
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt())
            .fold(0.0, f64::max);
        let alert = self.activation + 2.0 * h * v_max;
        self.detector.detect(&self.bodies, alert, &mut self.cand);
        let projection = self.projector.project(
            &mut self.bodies,
            &mut self.cand,
            self.slop,
            self.projection_sweeps,
        );
        // 3. The active contacts, warm-started by pair.
        self.v_start.clear();
        self.v_start.extend_from_slice(&self.bodies.vel);
        self.rows.clear();
        self.row_cand.clear();
        let mut w = 0;
        for c in 0..self.cand.len() {
            let (a, b) = (self.cand.a[c], self.cand.b[c]);
            let mut row = Row::new(
                a,
                b,
                self.cand.normal[c],
                self.cand.lever[c],
                &self.bodies.inv_mass,
                0.5 * (self.bodies.friction[a as usize] + self.bodies.friction[b as usize]),
            );
            let un = row.velocity(&self.v_start)[0];
            if self.cand.gap[c] + 0.5 * h * un > 0.0 {
                continue;
            }
            let key = self.cand.key[c];
            while w < self.warm_keys.len() && self.warm_keys[w] < key {
                w += 1;
            }
            if w < self.warm_keys.len() && self.warm_keys[w] == key {
                row.r = self.warm_r[w];
            }
            self.rows.push(row);
            self.row_cand.push(c as u32);
        }
        // 4. The free motion, the warm start's impulses, and the contact problem.
        let g = self.gravity;
        for s in 0..first_imposed {
            let im = self.bodies.inv_mass[s];
            let v = &mut self.bodies.vel[s];
            if im[0] > 0.0 {
                v[0] += h * g[0];
            }
            if im[1] > 0.0 {
                v[1] += h * g[1];
            }
        }
        for row in &self.rows {
            row.apply(row.r, &mut self.bodies.vel, &self.bodies.inv_mass);
        }
        let report = solve(
            &mut self.rows,
            &mut self.bodies.vel,
            &self.bodies.inv_mass,
            self.knobs,
        );
        // 5. The positions.
        let theta = self.theta;
        for s in 0..first_imposed {
            let (v0, v1) = (self.v_start[s], self.bodies.vel[s]);
            let q = &mut self.bodies.pos[s];
            q[0] += h * ((1.0 - theta) * v0[0] + theta * v1[0]);
            q[1] += h * ((1.0 - theta) * v0[1] + theta * v1[1]);
        }
        for k in 0..self.bodies.shapes.len() {
            let s = first_imposed + k;
            match self.bodies.targets[k].take() {
                Some(t) => {
                    self.bodies.pos[s] = t;
                    self.bodies.vel[s] = [0.0; 3];
                }
                None => {
                    let v = self.bodies.vel[s];
                    let q = &mut self.bodies.pos[s];
                    q[0] += h * v[0];
                    q[1] += h * v[1];
                }
            }
        }
        self.warm_keys.clear();
        self.warm_r.clear();
        for (row, &c) in self.rows.iter().zip(&self.row_cand) {
            self.warm_keys.push(self.cand.key[c as usize]);
            self.warm_r.push(row.r);
        }
        self.time += h;
        StepReport {
            solve: report,
            candidates: self.cand.len(),
            active: self.rows.len(),
            projection,
        }
    }

    /// The contacts of the last time step that carry an impulse: for each, the two slots,
    /// the normal (from the first towards the second), the contact point and the impulse
    /// `[r_n, r_t]` on the second body.
    pub fn contact_impulses(&self) -> impl Iterator<Item = ContactImpulse> + '_ {
        self.rows
            .iter()
            .zip(&self.row_cand)
            .filter(|(row, _)| row.r != [0.0, 0.0])
            .map(|(row, &c)| ContactImpulse {
                a: row.a as usize,
                b: row.b as usize,
                normal: row.n,
                point: self.cand.point[c as usize],
                impulse: row.r,
                mu: row.mu,
            })
    }
}

/// One contact of the last time step with its impulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactImpulse {
    /// First body's slot.
    pub a: usize,
    /// Second body's slot.
    pub b: usize,
    /// Unit normal from `a` towards `b`.
    pub normal: [f64; 2],
    /// Contact point, `d_g`.
    pub point: [f64; 2],
    /// Impulse on `b` over the step, `[r_n, r_t]` along the normal and `t = (-n_y, n_x)`.
    pub impulse: [f64; 2],
    /// The contact's Coulomb coefficient.
    pub mu: f64,
}
