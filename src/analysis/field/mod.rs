//! The displacement field: how far each part of the packing sinks over the whole
//! withdrawal, on a grid and along profiles, and the kinematic silo model fitted to it.
//!
//! It reads recorded positions only and uses nothing of `analysis` but the shared
//! statistics at its root.

pub mod displacement;
pub mod kinematic_fit;
