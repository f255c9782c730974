//! Measurements on recorded rest states, never on the engine: one file per measurement of
//! SPEC.md, "What is measured".
//!
//! - [`displacement`]: the long-term vertical displacement field on a grid, and its
//!   profiles along horizontal and vertical lines.
//! - [`kinematic_fit`]: the diffusive kinematic model of quasistatic silo flow and its
//!   weighted least-squares fit to the displacement field above the tip.
//! - [`avalanche`]: the avalanche size `N_A(k)` between consecutive rest states and
//!   binned probability densities.
//! - [`powerlaw`]: maximum-likelihood power-law tails with an objective lower cut-off
//!   (Clauset, Shalizi & Newman 2009), exponential tails, and their comparison.
//! - [`waiting`]: waiting times between avalanches larger than a threshold.
//! - [`arch`]: arches spanning the column above a narrow intruder's tip, and their
//!   collapses.
//!
//! All statistics are in `f64`; lengths in `d_g`; times in steps. No function panics on
//! any input: empty or degenerate data give `None`, `Err` or an empty result.

pub mod arch;
pub mod avalanche;
pub mod displacement;
pub mod ensemble;
pub mod kinematic_fit;
pub mod powerlaw;
pub mod waiting;
