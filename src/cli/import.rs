//! `intruder import`: an experiment's particle tracks (trackpy's linked table) and their
//! calibration as an ordinary run folder.

use super::CliError;
use crate::import::{import, ImportOptions};
use crate::input::scene::Scene;
use crate::output::progress::Progress;
use crate::output::run_record::Source;
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The linked tracks: trackpy's table written by pandas' to_csv (columns frame,
    /// particle, x, y in pixels, by name in any order; size for `sizes: Threshold`).
    tracks: PathBuf,
    /// The scene of the experiment (RON): the intruder's width and step, the cell, the two
    /// disc diameters.
    #[arg(long)]
    scene: PathBuf,
    /// The calibration (RON): scale, the tip's pixel, image orientation, the rest frames,
    /// the tip heights, the disc sizes (see scenes/calibration-example.ron).
    #[arg(long)]
    calibration: PathBuf,
    /// The run folder to write.
    #[arg(long)]
    out: PathBuf,
    /// Fill gaps of at most N rest states between two sightings of a disc linearly
    /// (recorded in run.ron). Default: nothing is filled, an unseen disc is NaN.
    #[arg(long, value_name = "N")]
    interpolate_gaps: Option<usize>,
    /// Overwrite a finished run in --out.
    #[arg(long)]
    force: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `intruder import`.
pub fn execute(args: ImportArgs) -> Result<(), CliError> {
    super::folder_option("--out", Some(&args.out))?;
    if args.tracks.is_dir() {
        return Err(CliError::Path {
            option: "TRACKS",
            path: args.tracks.clone(),
            reason:
                "is a folder; give the tracks file (trackpy's linked table, written with to_csv)"
                    .into(),
        });
    }
    let scene = Scene::load(&args.scene)?;
    let options = ImportOptions {
        interpolate_gaps: args.interpolate_gaps,
        force: args.force,
        progress: Progress::bars_if(!args.quiet),
    };
    let imported = import(&args.tracks, &args.calibration, &scene, &args.out, &options)?;
    let info = &imported.info;
    let Source::Experiment {
        detections,
        discs_seen_per_state: seen,
        ..
    } = &info.source
    else {
        unreachable!("an import records an experiment");
    };
    let (small, large) = imported.small_large;
    println!(
        "{}: {} discs ({small} small, {large} large) over {} rest states, from {detections} \
         detections",
        imported.dir.display(),
        info.discs,
        info.states
    );
    println!(
        "seen:       {} to {} discs per state{}",
        seen.iter().min().copied().unwrap_or(0),
        seen.iter().max().copied().unwrap_or(0),
        match args.interpolate_gaps {
            Some(n) => format!(
                "; {} positions filled in gaps of at most {n} states",
                imported.interpolated
            ),
            None => "; unseen discs are NaN".to_string(),
        }
    );
    if imported.unseen_tracks > 0 {
        println!(
            "left out:   {} tracks never seen in a rest frame",
            imported.unseen_tracks
        );
    }
    Ok(())
}
