//! Seeing a run: a recorded run turned into pictures of the packing and into files that
//! ParaView opens.
//!
//! - [`snapshot`]: one rest state as a PNG, every disc to scale and coloured by its
//!   vertical displacement since state 0, with the walls, the lids, the intruder at its
//!   tip height, the free space held open above the tip shaded and the discs of its arch
//!   (if any) ringed. The colour scale is the
//!   same for every picture of a run (`pictures::colour_range`).
//! - [`animate`]: the withdrawal as an animated GIF, one frame per rest state or every
//!   n-th, the step and `N_A` written on each frame; the whole cell or a zoom on the
//!   region around the intruder.
//! - [`export_vtk`]: one VTK XML PolyData file (`.vtp`) per rest state and a `.pvd`
//!   collection over them, so ParaView opens the run as a time series.
//!
//! Everything is computed from the run folder alone ([`RecordedRun`]): the lids' extents
//! from the scene's lid layout ([`crate::sim::packing::lids`]) and the bottoms in `lids.npy`, the
//! free space and arch of a state with [`analyse_state`] at that state's tip height. The drawing itself is
//! done by [`crate::plot::packing`]. The pictures are one room ([`pictures`]), the ParaView
//! files another ([`vtk`]); what both read of a state (its displacement, its lids, its
//! arch) is here.

mod pictures;
mod vtk;

pub use pictures::{animate, layout, snapshot, AnimateOptions, SnapshotOptions, View};
pub use vtk::{export_vtk, vtk_contacts_file, vtk_state_file, VtkExport};

use crate::analysis::arches::arch::{analyse_state, ArchParams, StateArch};
use crate::analysis::arches::free_space::Walls;
use crate::output::record_error::RecordError;
use crate::output::run_folder::RecordedRun;
use crate::plot::packing::Rect;
use crate::plot::PlotError;
use std::path::PathBuf;

/// Why a run could not be seen.
#[derive(Debug, thiserror::Error)]
pub enum SeeingError {
    /// The run folder could not be read, or an export could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A file could not be written whole.
    #[error(transparent)]
    Write(#[from] crate::output::atomic::WriteError),
    /// A picture could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A rest state that the run does not have.
    #[error("{}: no state {state}: this run has states 0 to {last}", dir.display())]
    StateOutOfRange {
        /// The run folder.
        dir: PathBuf,
        /// The state asked for.
        state: usize,
        /// Its last state.
        last: usize,
    },
    /// A setting out of its range.
    #[error("{0}")]
    Invalid(String),
    /// Force chains asked of a run, or a state, without its contact network.
    #[error("{}: {reason}", dir.display())]
    NoForces {
        /// The run folder.
        dir: PathBuf,
        /// Why there is none, and what would give one.
        reason: String,
    },
}

/// The last rest state of a run, or the error naming the allowed range when `state` is
/// beyond it.
pub fn check_state(run: &RecordedRun, state: Option<usize>) -> Result<usize, SeeingError> {
    let last = run.positions.len().saturating_sub(1);
    match state {
        None => Ok(last),
        Some(k) if k <= last && !run.positions.is_empty() => Ok(k),
        Some(k) => Err(SeeingError::StateOutOfRange {
            dir: run.folder.dir.clone(),
            state: k,
            last,
        }),
    }
}

/// Vertical displacement of every disc between state 0 and state `k`, `d_g`.
pub fn vertical_displacement(run: &RecordedRun, k: usize) -> Vec<f64> {
    run.positions[k]
        .iter()
        .zip(&run.positions[0])
        .map(|(p, p0)| p[1] as f64 - p0[1] as f64)
        .collect()
}

/// The lids of state `k` as rectangles `(x_min, x_max, y_min, y_max)`: the scene's lid
/// layout, each block's bottom at its recorded height.
pub fn lid_rects(run: &RecordedRun, k: usize) -> Vec<Rect> {
    let scene = &run.info.scene;
    let specs = crate::sim::packing::lids(scene, 0.0);
    specs
        .iter()
        .zip(&run.lids[k])
        .map(|(spec, &bottom)| {
            (
                spec.x_range[0] as f64,
                spec.x_range[1] as f64,
                bottom as f64,
                bottom as f64 + spec.thickness as f64,
            )
        })
        .collect()
}

/// The free space above the tip of state `k` and its arch ([`analyse_state`] with the
/// scene's intruder width and walls, the state's tip height and the default settings).
pub fn arch_of(run: &RecordedRun, k: usize) -> StateArch {
    let scene = &run.info.scene;
    analyse_state(
        &run.positions[k],
        &run.radii,
        scene.intruder.width,
        run.steps[k].tip_y,
        Some(Walls {
            half_width: 0.5 * scene.cell.width,
            floor_y: -scene.intruder.tip_height,
        }),
        &ArchParams::default(),
    )
}

/// The discs of a state's arch (none without one).
fn members(state: &StateArch) -> &[usize] {
    state.arch.as_ref().map_or(&[][..], |a| &a.members[..])
}
