//! Arches above a narrow intruder's tip: the free space where a probe disc fits, the
//! arch as the ceiling of the held-open free space, and arches followed from formation
//! to the step that breaks them.
//!
//! It may use the neighbour grid and the avalanche sizes (to say which avalanche ends
//! an arch); nothing above it.

pub mod arch;
pub mod free_space;
pub mod grid;
pub mod life;
