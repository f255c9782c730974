//! The command line: argument parsing and wiring only. This file holds the commands and
//! their dispatch; each command's options and wiring are in the file named after it, the
//! parsers of the typed option values in [`values`], and the one error type in [`error`].

mod accuracy;
mod animate;
mod check;
mod compare;
mod contact_dynamics;
pub mod error;
mod export;
mod figures;
mod import;
mod new;
mod run;
mod snapshot;
mod sweep;
pub mod values;

pub use error::CliError;

use crate::sim::run_state::Progress;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Quasistatic withdrawal of an intruder from a 2D granular packing (rapier2d).
#[derive(Debug, Parser)]
#[command(name = "intruder", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands of `intruder`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build the packing of a scene and withdraw the intruder, recording every rest state.
    /// With several scenes or `--seeds`, runs the whole ensemble, `--jobs` at a time.
    Run(run::RunArgs),
    /// Analyse recorded runs: figures, their numbers as CSV, results.ron and a summary.
    Figures(figures::FiguresArgs),
    /// Sweep scene fields over lists of values: one derived scene per combination, its
    /// ensemble of runs, and every fitted quantity against the swept value.
    Sweep(sweep::SweepArgs),
    /// Validate a scene and print what it resolves to.
    Check(check::CheckArgs),
    /// Draw one rest state of a run as a PNG: discs coloured by vertical displacement.
    Snapshot(snapshot::SnapshotArgs),
    /// Draw the withdrawal of a run as an animated GIF, one frame per rest state.
    Animate(animate::AnimateArgs),
    /// Export a run for ParaView (`--vtk`: one VTK PolyData file per rest state and a .pvd
    /// collection), or a scene as the LAMMPS input of the DEM yardstick (`--lammps`).
    Export(export::ExportArgs),
    /// Measure speed against error: run the scene under a ladder of solver settings and
    /// compare each with the tightest (table, accuracy.csv, speed_vs_error.png).
    Accuracy(accuracy::AccuracyArgs),
    /// Compare ensembles of runs with a reference ensemble made elsewhere (another engine,
    /// stiffer contacts): every quantity with its error over runs, and the errors against
    /// the reference's noise floor (table, compare.csv, quantities.csv, speed_vs_error.png).
    Compare(compare::CompareArgs),
    /// Write a commented scene template that `check` accepts.
    New(new::NewArgs),
    /// Import an experiment's particle tracks (trackpy's linked table) as a run folder.
    Import(import::ImportArgs),
    /// Withdraw the intruder in contact dynamics, the study's own contact law (rigid
    /// discs, Signorini and exact Coulomb, Moreau-Jean with NSGS), from the state 0 of a
    /// recorded rapier run, into an ordinary run folder.
    ContactDynamics(contact_dynamics::ContactDynamicsArgs),
}

/// Runs the command line; the exit status is non-zero on any error.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Runs one command.
fn execute(command: Command) -> Result<(), CliError> {
    match command {
        Command::Run(args) => run::execute(args),
        Command::Figures(args) => figures::execute(args),
        Command::Sweep(args) => sweep::execute(args),
        Command::Check(args) => check::execute(args),
        Command::Snapshot(args) => snapshot::execute(args),
        Command::Animate(args) => animate::execute(args),
        Command::Export(args) => export::execute(args),
        Command::Accuracy(args) => accuracy::execute(args),
        Command::Compare(args) => compare::execute(args),
        Command::New(args) => new::execute(args),
        Command::Import(args) => import::execute(args),
        Command::ContactDynamics(args) => contact_dynamics::execute(args),
    }
}

/// `--jobs`, or the number of cores; at most the cores, saying so when `--jobs` asked for
/// more (each run is single-threaded and takes a core: more at a time only share them).
fn jobs_or_cores(jobs: Option<usize>) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match jobs {
        Some(j) if j > cores => {
            eprintln!(
                "--jobs {j}: this machine has {cores} core{}; running {cores} at a time",
                crate::plot::style::plural(cores)
            );
            cores
        }
        Some(j) => j,
        None => cores,
    }
}

/// The packing cache of `scene`'s runs: `--packings DIR`, none with `--no-packing-cache`,
/// else `packings/` in the folder that holds the runs, `below` (the ensemble's `--out`, or
/// the folder above a lone run's `--out`: nothing is written outside what `--out` names),
/// else `<scene output>/packings`.
fn packing_cache(
    scene: &crate::input::scene::Scene,
    packings: Option<&std::path::Path>,
    no_packing_cache: bool,
    below: Option<&std::path::Path>,
) -> Option<std::path::PathBuf> {
    if no_packing_cache {
        return None;
    }
    Some(match (packings, below) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(root)) => root.join("packings"),
        (None, None) => scene.output.join("packings"),
    })
}

/// The folder above a lone run folder `--out DIR` (where its packing cache goes).
fn above(dir: &std::path::Path) -> std::path::PathBuf {
    match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    }
}

/// Where the packing cache is, in words, for a run's first lines.
fn cache_in_words(cache: Option<&std::path::Path>) -> String {
    match cache {
        Some(c) => format!("packing cache {}", c.display()),
        None => "no packing cache".to_string(),
    }
}

/// Refuses a folder option (`--out DIR`, `--packings DIR`) that names an existing file,
/// before any work starts: the system's own "File exists" would not say which option.
fn folder_option(option: &'static str, path: Option<&std::path::Path>) -> Result<(), CliError> {
    match path {
        Some(p) if p.exists() && !p.is_dir() => Err(CliError::Path {
            option,
            path: p.to_path_buf(),
            reason: "is a file, and this option names a folder".into(),
        }),
        _ => Ok(()),
    }
}

/// Progress bars, or nothing with `--quiet`.
fn progress(quiet: bool) -> Progress {
    if quiet {
        Progress::Quiet
    } else {
        Progress::Bars
    }
}
