//! The forces of a rest state: the loads on the supports and the balance of every body,
//! the Love–Weber stress and Janssen's profile, and a run's forces reduced for its
//! ensemble.
//!
//! It reads the recorded contact networks and may use the packing's structure and the
//! avalanche sizes (to correlate a load's drops with avalanches); nothing above it.

pub mod loads;
pub mod statistics;
pub mod stress;
