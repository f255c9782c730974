//! The simulation: [`world`] (the only room that names rapier2d), the seeded [`packing`]
//! of state 0 and the [`protocol`] that prepares it, the contact geometry of a state ([`contacts`]) and the quasistatic
//! [`withdrawal`] loop with its rule of rest, its [`checkpoint`] and the
//! [`packing_cache`] that keeps state 0.

pub mod checkpoint;
pub mod contacts;
pub mod packing;
pub mod packing_cache;
pub mod protocol;
pub mod run_state;
pub mod withdrawal;
pub mod world;
