//! Ensembles: many (scene, seed) runs, `jobs` at a time (rayon), each single-threaded and in
//! a folder of its own, with one overall progress bar and a line per finished run. A run
//! that fails is reported with its reason and does not stop the others.

use crate::analysis::ensemble::AnalysisOptions;
use crate::input::scene::Scene;
use crate::output::progress::{self, Progress};
use crate::sim::withdrawal::{run, RunOptions};
use indicatif::MultiProgress;
use std::path::PathBuf;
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
}

/// How one run of an ensemble ended.
#[derive(Debug, Clone)]
pub struct JobResult {
    /// The run.
    pub job: Job,
    /// `Ok(line describing the run)` or `Err(reason)`.
    pub outcome: Result<String, String>,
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

fn one(job: &Job, options: &BatchOptions) -> Result<String, String> {
    let run_options = RunOptions {
        force: options.force,
        resume: options.resume,
        packing_cache: options.packing_cache.clone(),
        progress: Progress::Quiet,
        ..RunOptions::new(&job.dir)
    };
    let outcome = run(&job.scene, &run_options).map_err(|e| e.to_string())?;
    let t = &outcome.info.totals;
    if outcome.already_finished {
        return Ok(format!("{}: already finished, skipped", job.dir.display()));
    }
    if !t.packing_settled || t.unsettled_steps > options.max_unsettled {
        return Err(format!(
            "{}: {} unsettled steps (allowed {}){}",
            job.dir.display(),
            t.unsettled_steps,
            options.max_unsettled,
            if t.packing_settled {
                ""
            } else {
                ", packing not at rest"
            }
        ));
    }
    if options.figures {
        crate::figures::figures(
            std::slice::from_ref(&job.dir),
            &job.dir.join("figures"),
            AnalysisOptions::default(),
            crate::plot::map::MapScale::default(),
            false,
        )
        .map_err(|e| e.to_string())?;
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
                if options.progress {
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

/// Parses a seed range `A..B` (inclusive) or a single seed `A`.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("--seeds {text}: expected A..B (inclusive, A <= B) or a single seed");
    match text.split_once("..") {
        Some((a, b)) => {
            let a: u64 = a.trim().parse().map_err(|_| bad())?;
            let b: u64 = b
                .trim()
                .trim_start_matches('=')
                .parse()
                .map_err(|_| bad())?;
            if a > b {
                return Err(bad());
            }
            Ok((a..=b).collect())
        }
        None => Ok(vec![text.trim().parse().map_err(|_| bad())?]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_ranges() {
        assert_eq!(parse_seeds("3..6").unwrap(), vec![3, 4, 5, 6]);
        assert_eq!(parse_seeds("7").unwrap(), vec![7]);
        assert!(parse_seeds("6..3").unwrap_err().contains("A..B"));
        assert!(parse_seeds("x..3").is_err());
    }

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
}
