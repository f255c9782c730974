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
    /// Show the region around the intruder only.
    #[arg(long)]
    zoom: bool,
    /// Pixels per d_g (default: the cell 1000 pixels wide, a zoom 640).
    #[arg(long)]
    scale: Option<f64>,
    /// Draw the contact forces as chains over the discs, each line as wide as its normal
    /// force.
    #[arg(long)]
    forces: bool,
}

/// Runs `intruder snapshot`.
pub fn execute(args: SnapshotArgs) -> Result<(), CliError> {
    let recorded = RecordedRun::load(&args.run)?;
    let options = render::SnapshotOptions {
        state: args.state,
        out: args.out,
        zoom: args.zoom,
        pixels_per_dg: args.scale,
        forces: args.forces,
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
