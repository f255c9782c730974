//! `intruder compare`: ensembles against a reference ensemble made elsewhere.

use super::CliError;
use crate::studies::accuracy::{compare, comparison_text};
use clap::Args;
use std::path::PathBuf;

/// The options of `intruder compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The reference ensemble: a folder of finished runs of one scene geometry (read
    /// recursively), e.g. the DEM yardstick's runs or the stiffest contacts'.
    #[arg(long)]
    reference: PathBuf,
    /// The ensembles to judge, each a folder of finished runs of the same geometry.
    #[arg(required = true)]
    ensembles: Vec<PathBuf>,
    /// Where to write compare.csv, quantities.csv and speed_vs_error.png.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `intruder compare`.
pub fn execute(args: CompareArgs) -> Result<(), CliError> {
    super::folder_option("--out", Some(&args.out))?;
    let comparison = compare(&args.reference, &args.ensembles, &args.out)?;
    print!("{}", comparison_text(&comparison));
    println!(
        "wrote {}",
        ["compare.csv", "quantities.csv", "speed_vs_error.png"]
            .map(|f| args.out.join(f).display().to_string())
            .join(", ")
    );
    Ok(())
}
