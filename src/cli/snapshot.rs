//! `intruder snapshot`: one rest state of a run as a PNG.

use super::CliError;
use crate::output::run_folder::RecordedRun;
use crate::render;
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder snapshot`.
#[derive(Debug, Args)]
pub struct SnapshotArgs {
    /// The run folder.
    run: PathBuf,
    /// The rest state (default: the last).
    #[arg(long)]
    state: Option<usize>,
    /// The PNG file (default: RUN/snapshot-<state>.png, RUN/snapshot-<state>-zoom.png with
    /// --zoom, -forces with --forces).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    view: ViewArgs,
}

/// How a picture of the packing is framed and what it draws over the discs, as `snapshot`
/// and `animate` take it.
#[derive(Debug, Args)]
pub(super) struct ViewArgs {
    /// Show the region around the intruder only.
    #[arg(long)]
    zoom: bool,
    /// Pixels per d_g (default: the cell 1000 pixels wide in a snapshot, 625 in an
    /// animation; a zoom 640).
    #[arg(long)]
    scale: Option<f64>,
    /// Draw the contact forces as chains over the discs (of every frame), each line as
    /// wide as its normal force.
    #[arg(long)]
    forces: bool,
}

impl ViewArgs {
    pub(super) fn view(&self) -> render::View {
        render::View {
            zoom: self.zoom,
            pixels_per_dg: self.scale,
            forces: self.forces,
        }
    }
}

/// Runs `intruder snapshot`.
pub fn execute(args: SnapshotArgs) -> Result<(), CliError> {
    let recorded = RecordedRun::load(&args.run)?;
    let options = render::SnapshotOptions {
        state: args.state,
        out: args.out,
        view: args.view.view(),
    };
    let picture = render::snapshot(&recorded, &options)?;
    println!(
        "{}: state {} ({} x {} pixels)",
        picture.path.display(),
        picture.states[0],
        picture.size.0,
        picture.size.1
    );
    Ok(())
}
