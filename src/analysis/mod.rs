//! Measurements on recorded rest states (never the engine): one file per measurement.

pub mod avalanche;
