//! `intruder export`: a run as VTK files for ParaView (`--vtk`), or a scene as the LAMMPS
//! input of the DEM yardstick (`--lammps`).

use super::{progress, CliError};
use crate::input::scene::Scene;
use crate::output::run_folder::RecordedRun;
use crate::render;
use clap::Args;
use std::path::{Path, PathBuf};

/// The options of `intruder export`: one of `--vtk` and `--lammps`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("format").required(true).args(["vtk", "lammps"])))]
pub struct ExportArgs {
    /// The run folder (--vtk), or the scene file (--lammps).
    input: PathBuf,
    /// Write VTK XML files of the run's states.
    #[arg(long, conflicts_with = "lammps")]
    vtk: bool,
    /// Write the scene as a LAMMPS deck and data file (the DEM yardstick, docs/dem.md), to
    /// be run by dem/driver.py.
    #[arg(long)]
    lammps: bool,
    /// --lammps: seed of the packing of state 0 (default: the scene's).
    #[arg(long, requires = "lammps", conflicts_with = "state0")]
    seed: Option<u64>,
    /// --lammps: take state 0 (positions, radii, lids) from this recorded rapier run
    /// instead of building the packing; its seed is the run's.
    #[arg(long, value_name = "RUN", requires = "lammps")]
    state0: Option<PathBuf>,
    /// --lammps: folder of the packing cache (default: <scene output>/packings).
    #[arg(long, requires = "lammps", conflicts_with_all = ["state0", "no_packing_cache"])]
    packings: Option<PathBuf>,
    /// --lammps: build the packing afresh, neither reading nor writing the cache.
    #[arg(long, requires = "lammps", conflicts_with = "state0")]
    no_packing_cache: bool,
    /// The folder to write (--vtk: default RUN/vtk; --lammps: required).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `intruder export`.
pub fn execute(args: ExportArgs) -> Result<(), CliError> {
    super::folder_option("--out", args.out.as_deref())?;
    super::folder_option("--packings", args.packings.as_deref())?;
    if args.lammps {
        lammps(args)
    } else {
        vtk(args)
    }
}

/// `--vtk`: the run's states for ParaView.
fn vtk(args: ExportArgs) -> Result<(), CliError> {
    if args.input.is_file() {
        return Err(CliError::Message(format!(
            "{}: a file; --vtk exports a run folder (to write a scene's LAMMPS deck, use --lammps)",
            args.input.display()
        )));
    }
    let recorded = RecordedRun::load(&args.input)?;
    let export = render::export_vtk(&recorded, args.out.as_deref(), progress(args.quiet))?;
    println!(
        "{}: {} state files, open {} in ParaView",
        export.dir.display(),
        export.states,
        export.collection.display()
    );
    match &export.contacts {
        Some(c) => println!(
            "the contact networks as lines in {} (cell data normal_force, tangential_force, force)",
            c.display()
        ),
        None => println!("no contact network: this run recorded no forces"),
    }
    Ok(())
}

/// `--lammps`: the scene's deck, data file and loop numbers for `dem/driver.py`.
fn lammps(args: ExportArgs) -> Result<(), CliError> {
    if args.input.is_dir() {
        return Err(CliError::Message(format!(
            "{}: a folder; --lammps exports a scene file (to export a run for ParaView, use --vtk)",
            args.input.display()
        )));
    }
    let Some(out) = args.out.clone() else {
        return Err(CliError::Message(
            "--lammps needs --out DIR, the folder of the deck".into(),
        ));
    };
    let mut scene = Scene::load(&args.input)?;
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    let dem_error = |e: crate::dem::DemError| CliError::Message(e.to_string());
    let state0 = match &args.state0 {
        Some(run) => crate::dem::state0_of_run(&scene, run).map_err(dem_error)?,
        None => {
            let cache = super::packing_cache(
                &scene,
                args.packings.as_deref(),
                args.no_packing_cache,
                Some(&super::above(&out)),
            );
            eprintln!("{}", super::cache_in_words(cache.as_deref()));
            crate::dem::state0_of_packing(&scene, cache.as_deref(), &out, progress(args.quiet))
                .map_err(dem_error)?
        }
    };
    let export = crate::dem::deck::write(&scene, &state0, &out).map_err(dem_error)?;
    let m = &export.model;
    println!(
        "{}: {} discs and {} lid particles from {}",
        export.dir.display(),
        export.discs,
        export.lid_particles,
        state0.origin
    );
    println!(
        "contacts:   k_n {:.4e}, contact time {:.3e} s, dt {:.3e} s; rest: {} windows of {} steps; step bound {} steps",
        m.kn, m.contact_time, m.dt, export.lp.windows_needed, export.lp.window, export.lp.max_step_steps
    );
    println!(
        "run it:     .venv-dem/bin/python dem/driver.py {} --out RUN",
        shown(&export.dir)
    );
    Ok(())
}

/// A path as the user would type it back.
fn shown(path: &Path) -> String {
    path.display().to_string()
}
