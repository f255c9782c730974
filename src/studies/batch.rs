//! Ensembles: many (scene, seed) runs, `jobs` at a time (rayon), each single-threaded and in
//! a folder of its own, with one overall progress bar and a line per finished run. A run
//! that fails is reported with its reason ([`JobError`]) and does not stop the others.

use crate::analysis::ensemble::AnalysisOptions;
use crate::figures::FiguresError;
use crate::input::scene::Scene;
use crate::output::progress::{self, Progress};
use crate::sim::run_state::{RunError, RunOptions};
use crate::sim::withdrawal::run;
use indicatif::MultiProgress;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// One run of an ensemble: a scene (its seed set) and its folder.
#[derive(Debug, Clone)]
pub struct Job {
    /// The scene, with the seed of this run.
    pub scene: Scene,
    /// The run folder.
    pub dir: PathBuf,
}

/// Settings shared by every run of an ensemble.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// Runs at a time.
    pub jobs: usize,
    /// Overwrite finished runs.
    pub force: bool,
    /// Continue interrupted runs, skip finished ones.
    pub resume: bool,
    /// The packing cache folder.
    pub packing_cache: Option<PathBuf>,
    /// A run with more unsettled steps than this counts as failed.
    pub max_unsettled: usize,
    /// Write each run's single-run figures into `<run>/figures`.
    pub figures: bool,
    /// Show the progress bar.
    pub progress: bool,
    /// Which rest states of each run keep their contact network.
    pub contacts: crate::output::contacts::ContactsKept,
}

/// How one run of an ensemble ended.
#[derive(Debug)]
pub struct JobResult {
    /// The run.
    pub job: Job,
    /// `Ok(line describing the run)` or why it failed.
    pub outcome: Result<String, JobError>,
}

/// The jobs of scenes times seeds under `root`: `<root>/<scene name>/seed-<seed>`.
pub fn jobs(scenes: &[Scene], seeds: &[u64], root: &std::path::Path) -> Vec<Job> {
    scenes
        .iter()
        .flat_map(|s| {
            seeds.iter().map(move |&seed| {
                let scene = Scene { seed, ..s.clone() };
                let dir = root.join(&scene.name).join(format!("seed-{seed}"));
                Job { scene, dir }
            })
        })
        .collect()
}

/// The first two jobs that would write the same run folder, by their index: each job's
/// folder must be its own, or one run would overwrite (or wait for) the other.
pub fn clash(jobs: &[Job]) -> Option<(usize, usize)> {
    let mut seen: std::collections::HashMap<&std::path::Path, usize> =
        std::collections::HashMap::new();
    for (k, job) in jobs.iter().enumerate() {
        if let Some(&first) = seen.get(job.dir.as_path()) {
            return Some((first, k));
        }
        seen.insert(&job.dir, k);
    }
    None
}

/// Why one run of an ensemble failed.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The run could not be made.
    #[error(transparent)]
    Run(#[from] RunError),
    /// More of its steps (or its packing) did not reach rest than allowed.
    #[error(
        "{}: {unsettled} unsettled steps (allowed {allowed}){}",
        dir.display(),
        if *packing_settled { "" } else { ", packing not at rest" }
    )]
    Unsettled {
        /// The run folder.
        dir: PathBuf,
        /// Steps that did not reach rest.
        unsettled: usize,
        /// Unsettled steps allowed.
        allowed: usize,
        /// Whether the packing reached rest.
        packing_settled: bool,
    },
    /// Its figures could not be made.
    #[error(transparent)]
    Figures(#[from] FiguresError),
}

/// The single-run figures of the run folder `dir`, into `dir/figures`: the temporaries of
/// a killed drawing go first. Its report, `index.html`, is written last.
pub fn run_figures(
    dir: &Path,
    progress: bool,
) -> Result<crate::figures::FiguresReport, FiguresError> {
    let out = dir.join(RUN_FIGURES);
    crate::output::atomic::remove_temporaries(&out);
    crate::figures::figures(
        std::slice::from_ref(&dir.to_path_buf()),
        &out,
        AnalysisOptions::default(),
        crate::plot::map::MapScale::default(),
        progress,
    )
}

/// Whether the single-run figures of `dir` were all drawn: their report, written last, is
/// there.
pub fn run_figures_complete(dir: &Path) -> bool {
    dir.join(RUN_FIGURES)
        .join(crate::figures::report::INDEX)
        .is_file()
}

/// The folder of a run's own figures, inside its run folder.
pub const RUN_FIGURES: &str = "figures";

fn one(job: &Job, options: &BatchOptions) -> Result<String, JobError> {
    let run_options = RunOptions {
        force: options.force,
        resume: options.resume,
        packing_cache: options.packing_cache.clone(),
        progress: Progress::Quiet,
        contacts: options.contacts,
        ..RunOptions::new(&job.dir)
    };
    let outcome = run(&job.scene, &run_options)?;
    let t = &outcome.info.totals;
    if outcome.already_finished {
        if options.figures && !run_figures_complete(&job.dir) {
            run_figures(&job.dir, false)?;
            return Ok(format!(
                "{}: already finished; its figures were incomplete and are drawn",
                job.dir.display()
            ));
        }
        return Ok(format!("{}: already finished, skipped", job.dir.display()));
    }
    if !t.packing_settled || t.unsettled_steps > options.max_unsettled {
        return Err(JobError::Unsettled {
            dir: job.dir.clone(),
            unsettled: t.unsettled_steps,
            allowed: options.max_unsettled,
            packing_settled: t.packing_settled,
        });
    }
    if options.figures {
        run_figures(&job.dir, false)?;
    }
    Ok(format!(
        "{}: done in {:.0} s ({} steps, median {:.2} s a step{})",
        job.dir.display(),
        t.packing_wall_time + t.withdrawal_wall_time,
        outcome.info.states - 1,
        t.median_step_wall_time,
        match outcome.resumed_from {
            Some(k) => format!(", resumed from state {k}"),
            None => String::new(),
        }
    ))
}

/// Runs every job, `options.jobs` at a time; returns how each ended, in job order.
pub fn run_all(jobs: &[Job], options: &BatchOptions) -> Vec<JobResult> {
    let multi = MultiProgress::new();
    let bar = progress::bar(
        Progress::bars_if(options.progress),
        jobs.len() as u64,
        "runs [{bar:40}] {pos}/{len}  {msg}  eta {eta}",
    );
    // Drawn through the group, so that the runs' own bars can stand under it.
    let bar = if options.progress {
        multi.add(bar)
    } else {
        bar
    };
    let failed = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build();
    let work = || {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|job| {
                let outcome = one(job, options);
                if outcome.is_err() {
                    failed.fetch_add(1, Ordering::Relaxed);
                }
                let line = match &outcome {
                    Ok(l) => format!("ok      {l}"),
                    Err(e) => format!("FAILED  {e}"),
                };
                // Without a terminal the bars are hidden and would swallow the line: a
                // log must still say how every run ended, and why it failed.
                if options.progress && !multi.is_hidden() {
                    let _ = multi.println(line);
                } else {
                    eprintln!("{line}");
                }
                bar.set_message(format!("{} failed", failed.load(Ordering::Relaxed)));
                bar.inc(1);
                JobResult {
                    job: job.clone(),
                    outcome,
                }
            })
            .collect()
    };
    let results = match pool {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    };
    bar.finish_and_clear();
    results
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_folder_per_scene_and_seed() {
        let a = Scene {
            name: "a".into(),
            ..Scene::default()
        };
        let b = Scene {
            name: "b".into(),
            ..Scene::default()
        };
        let j = jobs(&[a, b], &[1, 2], std::path::Path::new("out"));
        let dirs: Vec<_> = j.iter().map(|j| j.dir.display().to_string()).collect();
        assert_eq!(
            dirs,
            [
                "out/a/seed-1",
                "out/a/seed-2",
                "out/b/seed-1",
                "out/b/seed-2"
            ]
        );
        assert_eq!(j[1].scene.seed, 2);
    }

    #[test]
    fn an_unsettled_run_reads_as_before() {
        let unsettled = |packing_settled| JobError::Unsettled {
            dir: "out/tight/seed-1".into(),
            unsettled: 4,
            allowed: 1,
            packing_settled,
        };
        assert_eq!(
            unsettled(true).to_string(),
            "out/tight/seed-1: 4 unsettled steps (allowed 1)"
        );
        assert_eq!(
            unsettled(false).to_string(),
            "out/tight/seed-1: 4 unsettled steps (allowed 1), packing not at rest"
        );
    }
}
