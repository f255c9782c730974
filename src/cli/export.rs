//! `intruder export`: a run as VTK files for ParaView.

use super::{progress, CliError};
use crate::output::run_folder::RecordedRun;
use crate::render;
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The run folder.
    run: PathBuf,
    /// Write VTK XML files (the only format so far).
    #[arg(long, required = true)]
    vtk: bool,
    /// The folder to write (default: RUN/vtk).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `intruder export`.
pub fn execute(args: ExportArgs) -> Result<(), CliError> {
    // `--vtk` is required: VTK is the only format so far.
    debug_assert!(args.vtk);
    let recorded = RecordedRun::load(&args.run)?;
    let export = render::export_vtk(&recorded, args.out.as_deref(), progress(args.quiet))?;
    println!(
        "{}: {} state files, open {} in ParaView",
        export.dir.display(),
        export.states,
        export.collection.display()
    );
    Ok(())
}
