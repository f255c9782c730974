//! `intruder figures`: analyse recorded runs into figures, CSV, results.ron and a summary.

use super::CliError;
use crate::analysis::ensemble::AnalysisOptions;
use crate::figures::summary::summary;
use crate::figures::{figures, figures_of_groups, FiguresReport, RunGroup};
use crate::plot::map::MapScale;
use clap::Args;
use std::path::{Path, PathBuf};

/// The options of `intruder figures`.
#[derive(Debug, Args)]
pub struct FiguresArgs {
    /// Run folders, or folders holding runs (searched recursively).
    #[arg(required_unless_present = "group")]
    runs: Vec<PathBuf>,
    /// A labelled group of runs, LABEL=PATH (repeat it: e.g. `--group sim=output/d2.5
    /// --group exp=lab/d2.5`): each group is analysed apart, drawn on the same figures
    /// and reported under its label in results.ron.
    #[arg(long, value_name = "LABEL=PATH", value_parser = group)]
    group: Vec<(String, PathBuf)>,
    /// Where to write (default: output/figures).
    #[arg(long, default_value = "output/figures")]
    out: PathBuf,
    /// Side of the square bins of the displacement field, d_g.
    #[arg(long, default_value_t = 1.0)]
    bin: f64,
    /// Resamples of the bootstrap over runs that gives every ensemble error.
    #[arg(long, default_value_t = 200)]
    bootstrap: usize,
    /// Fit the avalanche-size tail from this size up, at every width, instead of the
    /// cut-off that the KS distance chooses for each (to compare exponents over one range).
    #[arg(long, value_name = "N_A")]
    tail_from: Option<u32>,
    /// The fit region whose gamma_0 and D_p are the headline numbers: `whole` (every bin
    /// with 1 <= y <= 25), `band` (those with |x| <= k D, see --band) or `profiles` (the
    /// lines y = 3 and x = 0). Every region is fitted and reported; this one draws the
    /// model lines, the residual map and the parameters against D.
    #[arg(long, default_value = "whole", value_parser = ["whole", "band", "profiles"])]
    fit_region: String,
    /// Half-width k of the band fit region |x| <= k D, in units of the intruder width.
    #[arg(long, value_name = "K", default_value_t = crate::analysis::ensemble::BAND_HALF_WIDTH)]
    band: f64,
    /// Significance level of the waiting-time verdicts: exponential or power law only
    /// when Vuong's p-value is below it, else undetermined.
    #[arg(long, default_value_t = crate::analysis::avalanches::waiting::SIGNIFICANCE_LEVEL)]
    significance: f64,
    /// Colour scale of the displacement maps: `symlog` (resolves the core's few d_g and
    /// the far field's tenths) or `p99` (linear up to the 99th percentile of |Δy|).
    #[arg(long, default_value = "symlog", value_parser = ["symlog", "p99"])]
    map_scale: String,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Parses `LABEL=PATH` of `--group`.
fn group(text: &str) -> Result<(String, PathBuf), String> {
    match text.split_once('=') {
        Some((label, path)) if !label.trim().is_empty() && !path.is_empty() => {
            if label.contains(['/', '\\', ' ']) {
                Err(format!(
                    "label `{label}`: no slashes or spaces (it names files)"
                ))
            } else {
                Ok((label.trim().to_string(), PathBuf::from(path)))
            }
        }
        _ => Err("expected LABEL=PATH, e.g. sim=output/d2.5".into()),
    }
}

impl FiguresArgs {
    /// The analysis options, once every value is checked.
    fn analysis(&self) -> Result<AnalysisOptions, CliError> {
        let refuse = |option, value: String, reason| {
            Err(CliError::Value {
                option,
                value,
                reason,
            })
        };
        let (bin, band, significance) = (self.bin, self.band, self.significance);
        if !(bin.is_finite() && bin > 0.0) {
            return refuse("--bin", bin.to_string(), "must be a length > 0 (d_g)");
        }
        if self.tail_from == Some(0) {
            return refuse(
                "--tail-from",
                "0".into(),
                "the tail starts at an avalanche of at least 1 disc",
            );
        }
        if !(band.is_finite() && band > 0.0) {
            return refuse(
                "--band",
                band.to_string(),
                "must be a half-width > 0 (in units of D)",
            );
        }
        if !(significance > 0.0 && significance < 1.0) {
            return refuse(
                "--significance",
                significance.to_string(),
                "must be a level between 0 and 1",
            );
        }
        Ok(AnalysisOptions {
            bin,
            bootstrap: self.bootstrap,
            tail_x_min: self.tail_from,
            fit_region: self.fit_region.parse()?,
            band_half_width: band,
            significance,
            ..AnalysisOptions::default()
        })
    }
}

/// Runs `intruder figures`.
pub fn execute(args: FiguresArgs) -> Result<(), CliError> {
    super::folder_option("--out", Some(&args.out))?;
    let options = args.analysis()?;
    let map_scale = if args.map_scale == "p99" {
        MapScale::Percentile99
    } else {
        MapScale::SymLog
    };
    let report = if args.group.is_empty() {
        figures(&args.runs, &args.out, options, map_scale, !args.quiet)?
    } else {
        // Folders given without a label form a group of their own, unlabelled.
        let mut groups: Vec<RunGroup> = Vec::new();
        if !args.runs.is_empty() {
            groups.push(RunGroup {
                label: None,
                roots: args.runs.clone(),
            });
        }
        for (label, path) in &args.group {
            match groups.iter_mut().find(|g| g.label.as_ref() == Some(label)) {
                Some(g) => g.roots.push(path.clone()),
                None => groups.push(RunGroup {
                    label: Some(label.clone()),
                    roots: vec![path.clone()],
                }),
            }
        }
        figures_of_groups(&groups, &args.out, options, map_scale, !args.quiet)?
    };
    print_report(&report, &args.out);
    if !report.skipped.is_empty() {
        for s in &report.skipped {
            eprintln!("skipped: {s}");
        }
        return Err(CliError::Unanalysed(report.skipped.len()));
    }
    Ok(())
}

/// The summary of a `figures` pass: every width's results, the sweep's change points, and
/// where the files went.
pub(super) fn print_report(report: &FiguresReport, out: &Path) {
    print!("{}", summary(&report.results));
    for u in &report.unfinished {
        println!("skipped: {}: not finished", u.display());
    }
    for n in &report.notes {
        println!("left out: {n}");
    }
    for c in &report.change_points {
        println!("{c}");
    }
    println!(
        "{} files written to {}",
        report.written.len(),
        out.display()
    );
}
