//! `intruder`: quasistatic withdrawal of a round-ended intruder from a vertical 2D packing of
//! bidisperse discs, simulated with rapier2d, and the analysis of the runs into the figures
//! of the study (displacement field, kinematic model fit, avalanches, waiting times, arches).
//!
//! Data flows one way: a [`scene::Scene`] is validated, [`packing`] builds state 0 in a
//! [`world::World`], [`run`] withdraws the intruder step by step and [`record`] writes the run
//! folder; [`analysis`], the figures and [`seeing`] read run folders only.

pub mod accuracy;
pub mod analysis;
pub mod batch;
pub mod cli;
pub mod contacts;
pub mod figures;
pub mod packing;
pub mod plot;
pub mod record;
pub mod run;
pub mod scene;
pub mod seeing;
pub mod sweep;
pub mod world;
