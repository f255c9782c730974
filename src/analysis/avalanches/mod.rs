//! Avalanches and the times between them: the size `N_A(k)` of each step's
//! reorganization, binned densities, power-law and exponential tails with their
//! comparison, the waiting times between large avalanches, and where a quantity steps
//! along a swept width.
//!
//! It reads recorded positions and uses nothing of `analysis` but the shared statistics
//! at its root.

pub mod change_point;
pub mod comparison;
pub mod powerlaw;
pub mod sizes;
pub mod waiting;
