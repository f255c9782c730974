//! `intruder run`: one run with its summary and figures, or an ensemble of runs.

use super::{jobs_or_cores, progress, values, CliError};
use crate::input::scene::Scene;
use crate::output::run_record::RunInfo;
use crate::plot::style::plural;
use crate::sim::run_state::{Progress, RunOptions};
use crate::sim::withdrawal::run;
use crate::studies::batch::{self, BatchOptions};
use clap::Args;
use std::ops::RangeInclusive;
use std::path::PathBuf;

/// The options of `intruder run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene file(s) (RON).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Seed of the packing (default: the scene's).
    #[arg(long, conflicts_with = "seeds")]
    seed: Option<u64>,
    /// A range of seeds, `A..B` inclusive: one run per scene and seed (at most 100000 seeds).
    #[arg(long, value_name = "A..B", value_parser = values::seed_range)]
    seeds: Option<RangeInclusive<u64>>,
    /// Runs at a time (default: the number of cores); each run is single-threaded.
    #[arg(long, short = 'j', value_parser = values::jobs)]
    jobs: Option<usize>,
    /// One run: the run folder itself (default <scene output>/<name>/seed-<seed>).
    /// An ensemble: the folder under which each run goes to <name>/seed-<seed>
    /// (default: the scene's output folder).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite finished runs.
    #[arg(long)]
    force: bool,
    /// Continue interrupted runs from their last checkpoint; skip finished ones.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Folder of the packing cache (default: <scene output>/packings).
    #[arg(long)]
    packings: Option<PathBuf>,
    /// Build every packing afresh, neither reading nor writing the cache.
    #[arg(long, conflicts_with = "packings")]
    no_packing_cache: bool,
    /// In an ensemble, a run with more unsettled steps than this counts as failed.
    #[arg(long, default_value_t = 0)]
    max_unsettled: usize,
    /// Least wall-clock time between checkpoints of a run, s (0: after every step).
    #[arg(long, value_name = "SECONDS", default_value_t = crate::sim::run_state::DEFAULT_CHECKPOINT_INTERVAL, value_parser = super::values::wall_seconds)]
    checkpoint_interval: f64,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// One plain line per step instead of progress bars (for logs of batch jobs).
    #[arg(long, conflicts_with = "quiet")]
    log: bool,
    /// Do not write the single-run figures into <run>/figures at the end.
    #[arg(long)]
    no_figures: bool,
    /// Which rest states keep their whole contact network (the loads of forces.csv are
    /// written for every state, except with `none`, which writes no force files).
    #[arg(long, value_name = "all|ends|none", default_value_t = crate::output::contacts::ContactsKept::default())]
    contacts: crate::output::contacts::ContactsKept,
}

impl RunArgs {
    /// The packing cache of `scene`'s runs, if any, beside the runs under `root`.
    fn cache(&self, scene: &Scene, root: Option<&std::path::Path>) -> Option<PathBuf> {
        super::packing_cache(scene, self.packings.as_deref(), self.no_packing_cache, root)
    }
}

/// Runs `intruder run`.
pub fn execute(args: RunArgs) -> Result<(), CliError> {
    super::folder_option("--out", args.out.as_deref())?;
    super::folder_option("--packings", args.packings.as_deref())?;
    let mut scenes = Vec::new();
    for path in &args.scenes {
        scenes.push(Scene::load(path)?);
    }
    if args.seeds.is_none() && scenes.len() == 1 {
        single(&args, scenes.remove(0))
    } else {
        ensemble(&args, &scenes)
    }
}

/// One scene, one seed: the run folder itself.
fn single(args: &RunArgs, mut scene: Scene) -> Result<(), CliError> {
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    let dir = args.out.clone().unwrap_or_else(|| scene.default_run_dir());
    let options = RunOptions {
        force: args.force,
        resume: args.resume,
        packing_cache: args.cache(&scene, args.out.as_deref().map(super::above).as_deref()),
        checkpoint_interval: args.checkpoint_interval,
        contacts: args.contacts,
        progress: if args.log {
            Progress::Lines
        } else {
            progress(args.quiet)
        },
        ..RunOptions::new(&dir)
    };
    run_one(&scene, &options, !args.no_figures, args.quiet)
}

/// Every scene with every seed, `--jobs` at a time.
fn ensemble(args: &RunArgs, scenes: &[Scene]) -> Result<(), CliError> {
    let seeds: Vec<u64> = match (&args.seeds, args.seed) {
        (Some(range), _) => range.clone().collect(),
        (None, Some(seed)) => vec![seed],
        (None, None) => Vec::new(),
    };
    let mut jobs = Vec::new();
    let mut made_by = Vec::new();
    for (scene, path) in scenes.iter().zip(&args.scenes) {
        let root = args.out.clone().unwrap_or_else(|| scene.output.clone());
        let seeds = if seeds.is_empty() {
            vec![scene.seed]
        } else {
            seeds.clone()
        };
        let of_scene = batch::jobs(std::slice::from_ref(scene), &seeds, &root);
        made_by.extend(of_scene.iter().map(|j| {
            format!(
                "{} (name `{}`, seed {})",
                path.display(),
                j.scene.name,
                j.scene.seed
            )
        }));
        jobs.extend(of_scene);
    }
    if let Some((a, b)) = batch::clash(&jobs) {
        return Err(CliError::Clash {
            first: made_by[a].clone(),
            second: made_by[b].clone(),
            dir: jobs[a].dir.clone(),
        });
    }
    let options = BatchOptions {
        jobs: jobs_or_cores(args.jobs),
        force: args.force,
        resume: args.resume,
        packing_cache: scenes
            .first()
            .and_then(|s| args.cache(s, args.out.as_deref())),
        max_unsettled: args.max_unsettled,
        figures: !args.no_figures,
        progress: !args.quiet && !args.log,
        contacts: args.contacts,
    };
    let per_scene = jobs.len() / scenes.len().max(1);
    eprintln!(
        "{} runs ({} scene{} x {per_scene} seed{}), {} at a time; {}",
        jobs.len(),
        scenes.len(),
        plural(scenes.len()),
        plural(per_scene),
        options.jobs,
        super::cache_in_words(options.packing_cache.as_deref())
    );
    let results = batch::run_all(&jobs, &options);
    let failed = results.iter().filter(|r| r.outcome.is_err()).count();
    println!(
        "{} runs: {} done, {failed} failed",
        results.len(),
        results.len() - failed
    );
    if failed > 0 {
        return Err(CliError::RunsFailed {
            failed,
            total: results.len(),
        });
    }
    Ok(())
}

/// One run with its summary and, unless told otherwise, its figures.
fn run_one(
    scene: &Scene,
    options: &RunOptions,
    with_figures: bool,
    quiet: bool,
) -> Result<(), CliError> {
    let dir = &options.dir;
    eprintln!(
        "{}: {} discs, D = {} d_g, {} steps, seed {} -> {}; {}",
        scene.name,
        scene.discs.count,
        scene.intruder.width,
        scene.intruder.steps,
        scene.seed,
        dir.display(),
        super::cache_in_words(options.packing_cache.as_deref())
    );
    let outcome = run(scene, options)?;
    if outcome.already_finished {
        if with_figures && !batch::run_figures_complete(dir) {
            let report = batch::run_figures(dir, !quiet)?;
            println!(
                "{}: already finished; its figures were incomplete: {} files drawn in {}",
                dir.display(),
                report.written.len(),
                dir.join(batch::RUN_FIGURES).display()
            );
            return Ok(());
        }
        println!("{}: already finished, nothing to do", dir.display());
        return Ok(());
    }
    if let Some(k) = outcome.resumed_from {
        println!("resumed:    from state {k}");
    }
    print_summary(&outcome.info);
    print_state0(dir)?;
    if with_figures {
        let out = dir.join(batch::RUN_FIGURES);
        let report = batch::run_figures(dir, !quiet)?;
        println!(
            "figures:    {} files in {}",
            report.written.len(),
            out.display()
        );
    }
    let totals = &outcome.info.totals;
    if totals.unsettled_steps > 0 || !totals.packing_settled {
        // A packing that did not rest may have lost discs out of the cell: name them.
        let escaped = match totals.packing_settled {
            true => Vec::new(),
            false => crate::output::run_folder::RunFolder::new(dir)
                .read_positions()
                .ok()
                .and_then(|states| states.into_iter().next())
                .map(|p| crate::sim::packing::discs_outside_the_cell(scene, &p))
                .unwrap_or_default(),
        };
        return Err(CliError::Unsettled {
            dir: dir.clone(),
            unsettled: totals.unsettled_steps,
            steps: scene.intruder.steps,
            packing_settled: totals.packing_settled,
            escaped,
        });
    }
    Ok(())
}

/// What state 0 is: packing fraction, coordination, rattlers and fabric in the bulk
/// region, contacts from the recorded network (from gaps without one).
fn print_state0(dir: &std::path::Path) -> Result<(), CliError> {
    let run = crate::output::run_folder::RecordedRun::load(dir)?;
    let Some(s) = crate::analysis::packing::structure::run_structure(&run) else {
        return Ok(());
    };
    let [first, last] = &s.states;
    let contacts = if s.from_forces {
        "contacts of the recorded network".to_string()
    } else {
        format!(
            "contacts by a gap of {} d_g",
            crate::analysis::packing::state::CONTACT_GAP
        )
    };
    for (name, st) in [("state 0:", first), ("last:", last)] {
        println!(
            "{name:<11} phi {:.4}, Z {:.3} ({:.3} without rattlers), rattlers {:.2}%, fabric anisotropy {:.3}",
            st.packing_fraction,
            st.coordination,
            st.coordination_without_rattlers,
            100.0 * st.rattlers,
            st.fabric_anisotropy
        );
    }
    println!(
        "            in the bulk ({} d_g clear of the walls, floor, lids and intruder), {} discs; {contacts}",
        crate::analysis::packing::state::BULK_MARGIN,
        first.discs
    );
    Ok(())
}

/// The wall time, substeps and rest of a finished run.
fn print_summary(info: &RunInfo) {
    let t = &info.totals;
    println!(
        "packing:    {:.1} s wall, {} substeps{}",
        t.packing_wall_time,
        t.packing_substeps,
        if t.packing_settled {
            ""
        } else {
            " (NOT at rest)"
        }
    );
    println!(
        "withdrawal: {:.1} s wall, {} steps, {} substeps; per step median {:.3} s (max {:.3} s), median {} substeps; {:.2} ms per substep",
        t.withdrawal_wall_time,
        info.states - 1,
        t.withdrawal_substeps,
        t.median_step_wall_time,
        t.max_step_wall_time,
        t.median_step_substeps,
        t.wall_time_per_substep * 1e3
    );
    println!(
        "rest:       {} unsettled steps; largest overlap {:.4} d_g",
        t.unsettled_steps, t.max_overlap
    );
}
