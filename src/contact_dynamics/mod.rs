//! The contact-dynamics yardstick: the study's own contact law, nonsmooth contact dynamics
//! (NSCD) as LMGC90 and Siconos do it, run on a state 0 of this program into an ordinary
//! run folder (docs/contact-dynamics.md).
//!
//! Perfectly rigid discs; at every contact the Signorini condition (no interpenetration, a
//! normal impulse that only pushes, and only while the bodies touch) and exact Coulomb
//! friction (stick below `mu` times the normal impulse, slide against the slip at it), with
//! no restitution. Time is stepped by the Moreau–Jean theta-method (theta = 1/2), and each
//! step's contact problem is solved by nonlinear Gauss–Seidel (NSGS): one contact at a time,
//! its local 2D Coulomb problem solved exactly, until the impulses stop changing. There is
//! no contact stiffness, so no contact time to resolve: the time step is set by the motion.
//!
//! Everything else is the scene's, as [`crate::sim::world`] builds it for rapier (the
//! geometry is copied, the engine is not): the two side walls and the floor in two pieces
//! around the slot, as fixed boxes; the lids, rigid blocks moving vertically only; the
//! intruder, a kinematic capsule whose upper round end is the tip, ordered to each new tip
//! height and getting there in one time step; gravity 2452.5 `d_g`/s^2; masses `pi r^2
//! density/1000`; each contact's friction the mean of its two surfaces' coefficients.
//!
//! One concern per file: [`bodies`] (what moves and how), [`cell`] (the scene as bodies),
//! [`detect`] (which pairs touch), [`projection`] (the gap correction), [`delassus`] (the
//! local contact operators), [`solver`] (NSGS), [`stepper`] (one Moreau–Jean step),
//! [`rest`] (the rule of rest), [`run`] (the withdrawal into a run folder), [`checkpoint`]
//! (the run in progress, for `--resume`), [`settings`].
//! This room never names rapier2d: it reads a state 0 from a run folder and writes one.

pub mod bodies;
pub mod cell;
pub mod checkpoint;
pub mod delassus;
pub mod detect;
pub mod projection;
pub mod rest;
pub mod run;
pub mod settings;
pub mod solver;
pub mod stepper;

#[cfg(test)]
mod known_answers;

pub use run::{run, CdError, CdOptions, CdOutcome};
pub use settings::Settings;
