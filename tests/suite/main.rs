//! The integration tests, one binary of modules so that a fresh clone links rapier2d and
//! plotters into one test program rather than one per file. Each module is a concern of the
//! program run as a user runs it; `common` holds what they share (the small scene, its runs
//! made once for the whole binary, the `intruder` binary).
//!
//! The modules that simulate are the physics tier: `cargo test --release` runs the others
//! (and the unit tests), `cargo test --release --features physics` all of them.

mod common;

mod arch_fixture;
mod import;
mod refusals;
mod scenes;

#[cfg(feature = "physics")]
mod accuracy;
#[cfg(feature = "physics")]
mod contact_dynamics;
#[cfg(feature = "physics")]
mod dem;
#[cfg(feature = "physics")]
mod ensemble;
#[cfg(feature = "physics")]
mod figures;
#[cfg(feature = "physics")]
mod forces;
#[cfg(feature = "physics")]
mod packing;
#[cfg(feature = "physics")]
mod python;
#[cfg(feature = "physics")]
mod render;
#[cfg(feature = "physics")]
mod siconos;
#[cfg(feature = "physics")]
mod simulation;
#[cfg(feature = "physics")]
mod stability;
#[cfg(feature = "physics")]
mod sweep;
