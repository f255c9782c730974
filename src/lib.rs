//! `intruder`: quasistatic withdrawal of a round-ended intruder from a vertical 2D packing of
//! bidisperse discs, simulated with rapier2d, and the analysis of the runs into the figures
//! of the study (displacement field, kinematic model fit, avalanches, waiting times, arches).
//!
//! Data flows one way (docs/ARCHITECTURE.md): a scene is read and validated in [`input`];
//! [`sim`] builds state 0 and withdraws the intruder step by step in the one room that names
//! rapier2d ([`sim::world`]); [`output`] writes the run folder; [`analysis`], [`figures`]
//! and [`render`] read run folders only; [`studies`] drive ensembles, sweeps and the
//! accuracy ladder; [`dem`] writes the LAMMPS input of the independent DEM yardstick and
//! [`contact_dynamics`] is the study's own contact law, both run on a state 0 of this
//! program into ordinary run folders; [`cli`] wires the commands.

pub mod analysis;
pub mod cli;
pub mod contact_dynamics;
pub mod dem;
pub mod figures;
pub mod import;
pub mod input;
pub mod output;
pub mod plot;
pub mod render;
pub mod sim;
pub mod studies;
