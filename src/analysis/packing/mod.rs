//! The structure of a rest state: packing fraction, coordination number, rattlers and
//! the fabric of the contact normals.
//!
//! It uses the neighbour grid at the root of `analysis`; nothing else of it.

pub mod state;
pub mod structure;
