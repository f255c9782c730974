//! `intruder accuracy`: speed against error over a ladder of solver settings.

use super::{values, CliError};
use crate::input::scene::Scene;
use crate::studies::accuracy::{measure, table_text, AccuracyOptions, CustomRung, ReferenceRest};
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder accuracy`.
#[derive(Debug, Args)]
pub struct AccuracyArgs {
    /// The scene file (RON).
    scene: PathBuf,
    /// Where to write (default: <scene output>/accuracy/<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seeds per setting (the scene's seed and the following ones).
    #[arg(long, default_value_t = 3)]
    seeds: usize,
    /// Steps of each run (the scene's steps cut to this).
    #[arg(long, default_value_t = 16)]
    steps: usize,
    /// Run all the scene's steps (ignores --steps).
    #[arg(long)]
    full: bool,
    /// Only these rungs besides the reference (comma-separated names; default: all).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// The reference's rest rule, `VELOCITY,TIME` (d_g/s, s). The default 0.1,0.1 is
    /// never met by a full-size pile; 0.4,0.05 is.
    #[arg(long, value_delimiter = ',', value_name = "VELOCITY,TIME")]
    reference_rest: Option<Vec<f64>>,
    /// A rung of one's own: solver settings changed from the scene's, e.g.
    /// `--rung sleep_velocity=1,sleep_time=0.01` (repeatable).
    #[arg(long = "rung", value_name = "FIELD=VALUE,...", value_parser = values::rung)]
    rungs: Vec<values::RungText>,
    /// Each setting deposits its own packing (default: one packing per seed, deposited
    /// with the reference settings, so that the settings differ by the withdrawal only).
    #[arg(long)]
    own_packings: bool,
    /// Reuse the finished runs in the folder made with the same settings, seed and steps
    /// (a second round costs only its new rungs); run the others.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Run every rung again, overwriting the finished runs in the folder.
    #[arg(long)]
    force: bool,
    /// No line per run on stderr.
    #[arg(long)]
    quiet: bool,
}

/// Runs `intruder accuracy`.
pub fn execute(args: AccuracyArgs) -> Result<(), CliError> {
    super::folder_option("--out", args.out.as_deref())?;
    let scene = Scene::load(&args.scene)?;
    let out = args
        .out
        .unwrap_or_else(|| scene.output.join("accuracy").join(&scene.name));
    let reference_rest = match args.reference_rest.as_deref() {
        None => ReferenceRest::TIGHT,
        Some(&[velocity, time]) => ReferenceRest { velocity, time },
        Some(_) => {
            return Err(CliError::Message(
                "--reference-rest takes two numbers: VELOCITY,TIME".into(),
            ))
        }
    };
    let options = AccuracyOptions {
        out: out.clone(),
        seeds: args.seeds,
        steps: args.steps,
        full: args.full,
        verbose: !args.quiet,
        only: args.only,
        reference_rest,
        custom: args
            .rungs
            .into_iter()
            .map(|r| CustomRung {
                text: r.text,
                settings: r.settings,
            })
            .collect(),
        own_packings: args.own_packings,
        resume: args.resume,
        force: args.force,
    };
    let report = measure(&scene, &options)?;
    print!("{}", table_text(&report));
    match report.fastest_within_floor() {
        Some(r) => println!("fastest setting within the noise floor: {}", r.rung.name),
        None => println!("no setting is within the noise floor"),
    }
    println!(
        "written: {}, {}",
        out.join("accuracy.csv").display(),
        out.join("speed_vs_error.png").display()
    );
    Ok(())
}
