//! The simulation: [`world`] (the only room that names rapier2d), the seeded [`packing`]
//! of state 0 and the [`protocol`] that prepares it, the contact geometry of a state ([`contacts`]) and the quasistatic
//! [`withdrawal`] loop with its rule of rest, checkpoints and packing cache.

pub mod contacts;
pub mod packing;
pub mod protocol;
pub mod withdrawal;
pub mod world;
