//! `intruder sweep`: derived scenes over lists of field values, their ensembles, and every
//! fitted quantity against the swept values.

use super::{figures::print_report, jobs_or_cores, values, CliError};
use crate::analysis::ensemble::AnalysisOptions;
use crate::figures::figures;
use crate::input::fields::Axis;
use crate::input::scene::Scene;
use crate::output::run_folder::write_atomic;
use crate::output::sweep_record::{Sweep, SWEEP_FILE};
use crate::studies::batch::{self, BatchOptions};
use clap::Args;
use std::io::Write;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

/// The options of `intruder sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The base scene (RON).
    scene: PathBuf,
    /// A field and its values, FIELD=V1,V2,... (e.g. intruder.width=2.5,3,3.5); repeat
    /// for several fields (every combination is run). Values are split on the commas
    /// outside brackets: discs.number_ratio=(10,7),(1,1) is two values.
    #[arg(long = "set", required = true, value_name = "FIELD=V1,V2,...", value_parser = values::axis)]
    set: Vec<Axis>,
    /// Seeds of each ensemble, A..B inclusive (at most 100000 seeds).
    #[arg(long, value_name = "A..B", default_value = "1..4", value_parser = values::seed_range)]
    seeds: RangeInclusive<u64>,
    /// Runs at a time (default: the number of cores).
    #[arg(long, short = 'j', value_parser = values::jobs)]
    jobs: Option<usize>,
    /// The sweep folder (default: <scene output>/sweep-<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue an interrupted sweep: finished runs are skipped.
    #[arg(long)]
    resume: bool,
    /// Bootstrap resamples for the uncertainty of the avalanche exponent.
    #[arg(long, default_value_t = 200)]
    bootstrap: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Which rest states of each run keep their whole contact network (as `run --contacts`).
    #[arg(long, value_name = "all|ends|none", default_value_t = crate::output::contacts::ContactsKept::default())]
    contacts: crate::output::contacts::ContactsKept,
}

/// Runs `intruder sweep`.
pub fn execute(args: SweepArgs) -> Result<(), CliError> {
    super::folder_option("--out", args.out.as_deref())?;
    let base = Scene::load(&args.scene)?;
    // Every derived scene is validated before anything runs.
    let (sweep, scenes) =
        crate::studies::sweep::derive(&base, &args.set).map_err(|source| CliError::Sweep {
            scene: args.scene.clone(),
            source,
        })?;
    let seeds: Vec<u64> = args.seeds.clone().collect();
    let root = args
        .out
        .clone()
        .unwrap_or_else(|| base.output.join(format!("sweep-{}", base.name)));
    write_scenes(&root, &sweep, &scenes)?;
    let runs = batch::jobs(&scenes, &seeds, &root);
    eprintln!(
        "sweep of {}: {} scenes x {} seeds = {} runs into {}",
        base.name,
        scenes.len(),
        seeds.len(),
        runs.len(),
        root.display()
    );
    let options = BatchOptions {
        jobs: jobs_or_cores(args.jobs),
        force: false,
        resume: args.resume,
        packing_cache: Some(root.join("packings")),
        max_unsettled: 0,
        figures: false,
        progress: !args.quiet,
        contacts: args.contacts,
    };
    let results = batch::run_all(&runs, &options);
    let failed = results.iter().filter(|r| r.outcome.is_err()).count();
    let out = root.join("figures");
    let report = figures(
        std::slice::from_ref(&root),
        &out,
        AnalysisOptions {
            bootstrap: args.bootstrap,
            ..AnalysisOptions::default()
        },
        crate::plot::map::MapScale::default(),
        !args.quiet,
    )?;
    print_report(&report, &out);
    if failed > 0 {
        return Err(CliError::RunsFailed {
            failed,
            total: results.len(),
        });
    }
    Ok(())
}

/// The sweep folder with every derived scene and `sweep.ron`.
fn write_scenes(root: &Path, sweep: &Sweep, scenes: &[Scene]) -> Result<(), CliError> {
    std::fs::create_dir_all(root).map_err(|source| CliError::Io {
        path: root.to_owned(),
        source,
    })?;
    for s in scenes {
        let path = root.join(format!("{}.ron", s.name));
        write_atomic(&path, |w| w.write_all(s.to_ron().as_bytes()))?;
    }
    let text = ron::ser::to_string_pretty(sweep, Default::default())?;
    write_atomic(&root.join(SWEEP_FILE), |w| w.write_all(text.as_bytes()))?;
    Ok(())
}
