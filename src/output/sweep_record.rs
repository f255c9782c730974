//! `sweep.ron`: the description of a sweep folder (the swept fields, their values and the
//! derived scene of each point), so that `figures` can draw every quantity against the
//! swept values.

use serde::{Deserialize, Serialize};

/// Name of the file that describes a sweep in its folder.
pub const SWEEP_FILE: &str = "sweep.ron";

pub use crate::input::fields::Axis;

/// One point of a sweep: a derived scene and the values that made it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Name of the derived scene (its runs are under `<sweep>/<name>/seed-<seed>`).
    pub scene: String,
    /// The value of each swept field, in the order of the axes.
    pub values: Vec<String>,
}

/// `sweep.ron`: what a sweep folder holds, so that `figures` can draw against the values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Name of the base scene.
    pub base: String,
    /// The swept fields.
    pub axes: Vec<Axis>,
    /// Every combination, in order.
    pub points: Vec<Point>,
}
