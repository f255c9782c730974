//! `intruder animate`: the withdrawal of a run as an animated GIF.

use super::snapshot::ViewArgs;
use super::{progress, CliError};
use crate::output::run_folder::RecordedRun;
use crate::render;
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder animate`.
#[derive(Debug, Args)]
pub struct AnimateArgs {
    /// The run folder.
    run: PathBuf,
    /// The GIF file (default: RUN/animation.gif, RUN/animation-zoom.gif with --zoom).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw every N-th rest state (and the last).
    #[arg(long, default_value_t = 1, value_name = "N")]
    every: usize,
    #[command(flatten)]
    view: ViewArgs,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `intruder animate`.
pub fn execute(args: AnimateArgs) -> Result<(), CliError> {
    let recorded = RecordedRun::load(&args.run)?;
    let options = render::AnimateOptions {
        out: args.out,
        every: args.every,
        view: args.view.view(),
        progress: progress(args.quiet),
    };
    let started = std::time::Instant::now();
    let picture = render::animate(&recorded, &options)?;
    println!(
        "{}: {} frames ({} x {} pixels) in {:.1} s",
        picture.path.display(),
        picture.states.len(),
        picture.size.0,
        picture.size.1,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
