//! The command line: argument parsing and wiring only.

use crate::analysis::ensemble::AnalysisOptions;
use crate::figures::{figures, summary};
use crate::input::scene::Scene;
use crate::input::template::template;
use crate::output::run_folder::{RecordedRun, RunInfo};
use crate::render;
use crate::sim::withdrawal::{run, Progress, RunOptions};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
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
    Run {
        /// The scene file(s) (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Seed of the packing (default: the scene's).
        #[arg(long, conflicts_with = "seeds")]
        seed: Option<u64>,
        /// A range of seeds, `A..B` inclusive: one run per scene and seed.
        #[arg(long, value_name = "A..B")]
        seeds: Option<String>,
        /// Runs at a time (default: the number of cores); each run is single-threaded.
        #[arg(long, short = 'j')]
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
        #[arg(long, default_value_t = crate::sim::withdrawal::DEFAULT_CHECKPOINT_INTERVAL)]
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
    },
    /// Analyse recorded runs: figures, their numbers as CSV, results.ron and a summary.
    Figures {
        /// Run folders, or folders holding runs (searched recursively).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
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
        #[arg(long, default_value_t = crate::analysis::ensemble::SIGNIFICANCE_LEVEL)]
        significance: f64,
        /// Colour scale of the displacement maps: `symlog` (resolves the core's few d_g and
        /// the far field's tenths) or `p99` (linear up to the 99th percentile of |Δy|).
        #[arg(long, default_value = "symlog", value_parser = ["symlog", "p99"])]
        map_scale: String,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Sweep scene fields over lists of values: one derived scene per combination, its
    /// ensemble of runs, and every fitted quantity against the swept value.
    Sweep {
        /// The base scene (RON).
        scene: PathBuf,
        /// A field and its values, FIELD=V1,V2,... (e.g. intruder.width=2.5,3,3.5); repeat
        /// for several fields (every combination is run).
        #[arg(long = "set", required = true, value_name = "FIELD=V1,V2,...")]
        set: Vec<String>,
        /// Seeds of each ensemble, A..B inclusive.
        #[arg(long, value_name = "A..B", default_value = "1..4")]
        seeds: String,
        /// Runs at a time (default: the number of cores).
        #[arg(long, short = 'j')]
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
    },
    /// Validate a scene and print what it resolves to.
    Check {
        /// The scene file (RON).
        scene: PathBuf,
    },
    /// Draw one rest state of a run as a PNG: discs coloured by vertical displacement.
    Snapshot {
        /// The run folder.
        run: PathBuf,
        /// The rest state (default: the last).
        #[arg(long)]
        state: Option<usize>,
        /// The PNG file (default: RUN/snapshot-<state>.png).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Show the region around the intruder only.
        #[arg(long)]
        zoom: bool,
        /// Pixels per d_g (default: the cell 1000 pixels wide, a zoom 640).
        #[arg(long)]
        scale: Option<f64>,
    },
    /// Draw the withdrawal of a run as an animated GIF, one frame per rest state.
    Animate {
        /// The run folder.
        run: PathBuf,
        /// The GIF file (default: RUN/animation.gif, RUN/animation-zoom.gif with --zoom).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Draw every N-th rest state (and the last).
        #[arg(long, default_value_t = 1, value_name = "N")]
        every: usize,
        /// Show the region around the intruder only.
        #[arg(long)]
        zoom: bool,
        /// Pixels per d_g (default: the cell 625 pixels wide, a zoom 640).
        #[arg(long)]
        scale: Option<f64>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Export a run for ParaView: one VTK PolyData file per rest state and a .pvd collection.
    Export {
        /// The run folder.
        run: PathBuf,
        /// Write VTK XML files (the only format so far).
        #[arg(long, required = true)]
        vtk: bool,
        /// The folder to write (default: RUN/vtk).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Measure speed against error: run the scene under a ladder of solver settings and
    /// compare each with the tightest (table, accuracy.csv, speed_vs_error.png).
    Accuracy {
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
        #[arg(long = "rung", value_name = "FIELD=VALUE,...")]
        rungs: Vec<String>,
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
    },
    /// Write a commented scene template that `check` accepts.
    New {
        /// Where to write it.
        path: PathBuf,
        /// Intruder width D, d_g.
        #[arg(long, default_value_t = 10.0)]
        width: f64,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
}

/// Runs the command line; the exit status is non-zero on any error.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn execute(command: Command) -> Result<(), String> {
    match command {
        Command::Run {
            scenes,
            seed,
            seeds,
            jobs,
            out,
            force,
            resume,
            packings,
            no_packing_cache,
            max_unsettled,
            checkpoint_interval,
            quiet,
            log,
            no_figures,
        } => {
            let mut loaded = Vec::new();
            for path in &scenes {
                loaded.push(Scene::load(path).map_err(|e| e.to_string())?);
            }
            if !(checkpoint_interval.is_finite() && checkpoint_interval >= 0.0) {
                return Err(format!(
                    "--checkpoint-interval {checkpoint_interval}: must be a time >= 0 (s)"
                ));
            }
            let cache = |scene: &Scene| {
                if no_packing_cache {
                    None
                } else {
                    Some(
                        packings
                            .clone()
                            .unwrap_or_else(|| scene.output.join("packings")),
                    )
                }
            };
            if seeds.is_none() && loaded.len() == 1 {
                let mut scene = loaded.remove(0);
                if let Some(seed) = seed {
                    scene.seed = seed;
                }
                let dir = out.unwrap_or_else(|| scene.default_run_dir());
                let options = RunOptions {
                    force,
                    resume,
                    packing_cache: cache(&scene),
                    checkpoint_interval,
                    progress: if log {
                        Progress::Lines
                    } else {
                        progress(quiet)
                    },
                    ..RunOptions::new(&dir)
                };
                return run_one(&scene, &options, !no_figures, quiet);
            }
            let seeds = match (seeds, seed) {
                (Some(text), _) => crate::studies::batch::parse_seeds(&text)?,
                (None, Some(seed)) => vec![seed],
                (None, None) => Vec::new(),
            };
            let mut all_jobs = Vec::new();
            for scene in &loaded {
                let root = out.clone().unwrap_or_else(|| scene.output.clone());
                let seeds = if seeds.is_empty() {
                    vec![scene.seed]
                } else {
                    seeds.clone()
                };
                all_jobs.extend(crate::studies::batch::jobs(
                    std::slice::from_ref(scene),
                    &seeds,
                    &root,
                ));
            }
            let options = crate::studies::batch::BatchOptions {
                jobs: jobs
                    .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
                force,
                resume,
                packing_cache: loaded.first().and_then(cache),
                max_unsettled,
                figures: !no_figures,
                progress: !quiet && !log,
            };
            eprintln!(
                "{} runs ({} scene{} x {} seed{}), {} at a time",
                all_jobs.len(),
                loaded.len(),
                if loaded.len() == 1 { "" } else { "s" },
                all_jobs.len() / loaded.len().max(1),
                if all_jobs.len() / loaded.len().max(1) == 1 {
                    ""
                } else {
                    "s"
                },
                options.jobs
            );
            let results = crate::studies::batch::run_all(&all_jobs, &options);
            let failed = results.iter().filter(|r| r.outcome.is_err()).count();
            println!(
                "{} runs: {} done, {failed} failed",
                results.len(),
                results.len() - failed
            );
            if failed > 0 {
                return Err(format!(
                    "{failed} of {} runs failed (see above)",
                    results.len()
                ));
            }
            Ok(())
        }
        Command::Figures {
            runs,
            out,
            bin,
            bootstrap,
            tail_from,
            fit_region,
            band,
            significance,
            map_scale,
            quiet,
        } => {
            if !(bin.is_finite() && bin > 0.0) {
                return Err(format!("--bin {bin}: must be a length > 0 (d_g)"));
            }
            if tail_from == Some(0) {
                return Err(
                    "--tail-from 0: the tail starts at an avalanche of at least 1 disc".into(),
                );
            }
            if !(band.is_finite() && band > 0.0) {
                return Err(format!(
                    "--band {band}: must be a half-width > 0 (in units of D)"
                ));
            }
            if !(significance > 0.0 && significance < 1.0) {
                return Err(format!(
                    "--significance {significance}: must be a level between 0 and 1"
                ));
            }
            let options = AnalysisOptions {
                bin,
                bootstrap,
                tail_x_min: tail_from,
                fit_region: fit_region.parse()?,
                band_half_width: band,
                significance,
                ..AnalysisOptions::default()
            };
            let map_scale = if map_scale == "p99" {
                crate::plot::map::MapScale::Percentile99
            } else {
                crate::plot::map::MapScale::SymLog
            };
            let report =
                figures(&runs, &out, options, map_scale, !quiet).map_err(|e| e.to_string())?;
            print_figures_report(&report, &out);
            if !report.skipped.is_empty() {
                for s in &report.skipped {
                    eprintln!("skipped: {s}");
                }
                return Err(format!(
                    "{} run(s) could not be analysed (see above); the others were",
                    report.skipped.len()
                ));
            }
            Ok(())
        }
        Command::Sweep {
            scene,
            set,
            seeds,
            jobs,
            out,
            resume,
            bootstrap,
            quiet,
        } => {
            let base = Scene::load(&scene).map_err(|e| e.to_string())?;
            let axes = set
                .iter()
                .map(|s| crate::studies::sweep::parse_set(s))
                .collect::<Result<Vec<_>, _>>()?;
            // Every derived scene is validated before anything runs.
            let (sweep, scenes) = crate::studies::sweep::derive(&base, &axes)
                .map_err(|e| format!("{}: {e}", scene.display()))?;
            let seeds = crate::studies::batch::parse_seeds(&seeds)?;
            let root = out.unwrap_or_else(|| base.output.join(format!("sweep-{}", base.name)));
            std::fs::create_dir_all(&root).map_err(|e| format!("{}: {e}", root.display()))?;
            for s in &scenes {
                let path = root.join(format!("{}.ron", s.name));
                crate::output::run_folder::write_atomic(&path, |w| {
                    std::io::Write::write_all(w, s.to_ron().as_bytes())
                })
                .map_err(|e| e.to_string())?;
            }
            let sweep_text = ron::ser::to_string_pretty(&sweep, Default::default())
                .map_err(|e| e.to_string())?;
            crate::output::run_folder::write_atomic(
                &root.join(crate::output::sweep_record::SWEEP_FILE),
                |w| std::io::Write::write_all(w, sweep_text.as_bytes()),
            )
            .map_err(|e| e.to_string())?;
            let runs = crate::studies::batch::jobs(&scenes, &seeds, &root);
            eprintln!(
                "sweep of {}: {} scenes x {} seeds = {} runs into {}",
                base.name,
                scenes.len(),
                seeds.len(),
                runs.len(),
                root.display()
            );
            let options = crate::studies::batch::BatchOptions {
                jobs: jobs_or_cores(jobs),
                force: false,
                resume,
                packing_cache: Some(root.join("packings")),
                max_unsettled: 0,
                figures: false,
                progress: !quiet,
            };
            let results = crate::studies::batch::run_all(&runs, &options);
            let failed = results.iter().filter(|r| r.outcome.is_err()).count();
            let out = root.join("figures");
            let report = figures(
                std::slice::from_ref(&root),
                &out,
                AnalysisOptions {
                    bootstrap,
                    ..AnalysisOptions::default()
                },
                crate::plot::map::MapScale::default(),
                !quiet,
            )
            .map_err(|e| e.to_string())?;
            print_figures_report(&report, &out);
            if failed > 0 {
                return Err(format!(
                    "{failed} of {} runs failed (see above)",
                    results.len()
                ));
            }
            Ok(())
        }
        Command::Check { scene: path } => {
            let scene = Scene::load(&path).map_err(|e| e.to_string())?;
            let r = scene.resolve();
            println!("{}: valid scene `{}`", path.display(), scene.name);
            println!(
                "  discs        {} ({} of {} d_g, {} of {} d_g), density {} kg/m^3",
                scene.discs.count,
                r.small_discs,
                scene.discs.small_diameter,
                r.large_discs,
                scene.discs.large_diameter,
                scene.discs.density
            );
            println!(
                "  cell         {} x {} d_g; floor at y = {} d_g",
                scene.cell.width, scene.cell.height, r.floor_y
            );
            println!(
                "  pile         about {:.1} d_g high (disc area {:.0} d_g^2 at packing fraction {})",
                r.expected_pile_height,
                r.disc_area,
                crate::input::scene::EXPECTED_PACKING_FRACTION
            );
            println!(
                "  intruder     D = {} d_g, tip {} d_g above the floor",
                scene.intruder.width, scene.intruder.tip_height
            );
            println!(
                "  withdrawal   {} steps of {} d_g = {} d_g; final tip at y = {} d_g",
                scene.intruder.steps, scene.intruder.step, r.withdrawal, r.final_tip_y
            );
            println!(
                "  lids         {} blocks weighing {} x the discs",
                scene.lids.count, scene.lids.weight
            );
            println!(
                "  solver       dt {} s, {} iterations, contacts {} Hz / {} Hz (fixed), rest below {} d_g/s for {} s, at most {} substeps a step",
                scene.solver.dt,
                scene.solver.iterations,
                scene.solver.contact_frequency,
                scene.solver.static_contact_frequency,
                scene.solver.sleep_velocity,
                scene.solver.sleep_time,
                scene.solver.max_substeps
            );
            let load = crate::input::contact_load::ContactLoad::of(&scene);
            println!(
                "  contacts     at the floor about {:.0} disc weights each ({:.0} in strong chains), \
                 held up to {:.0}; overlap there about {:.4} d_g",
                load.bottom_contact_load,
                crate::input::contact_load::STRONG_CHAIN_FACTOR * load.bottom_contact_load,
                load.contact_hold_limit,
                load.bottom_overlap
            );
            if load.bottom_overlap > crate::input::contact_load::SOFT_CONTACT_OVERLAP {
                println!(
                    "  warning      the contacts are soft for this load (overlap above {} d_g): \
                     raise solver.contact_frequency (with a smaller solver.dt to keep it stable)",
                    crate::input::contact_load::SOFT_CONTACT_OVERLAP
                );
            }
            println!("  run folder   {}", scene.default_run_dir().display());
            Ok(())
        }
        Command::Snapshot {
            run,
            state,
            out,
            zoom,
            scale,
        } => {
            let recorded = RecordedRun::load(&run).map_err(|e| e.to_string())?;
            let options = render::SnapshotOptions {
                state,
                out,
                zoom,
                pixels_per_dg: scale,
            };
            let picture = render::snapshot(&recorded, &options).map_err(|e| e.to_string())?;
            println!(
                "{}: state {} ({} x {} pixels)",
                picture.path.display(),
                picture.states[0],
                picture.size.0,
                picture.size.1
            );
            Ok(())
        }
        Command::Animate {
            run,
            out,
            every,
            zoom,
            scale,
            quiet,
        } => {
            let recorded = RecordedRun::load(&run).map_err(|e| e.to_string())?;
            let options = render::AnimateOptions {
                out,
                every,
                zoom,
                pixels_per_dg: scale,
                progress: progress(quiet),
            };
            let started = std::time::Instant::now();
            let picture = render::animate(&recorded, &options).map_err(|e| e.to_string())?;
            println!(
                "{}: {} frames ({} x {} pixels) in {:.1} s",
                picture.path.display(),
                picture.states.len(),
                picture.size.0,
                picture.size.1,
                started.elapsed().as_secs_f64()
            );
            Ok(())
        }
        Command::Export {
            run,
            vtk: _,
            out,
            quiet,
        } => {
            let recorded = RecordedRun::load(&run).map_err(|e| e.to_string())?;
            let export = render::export_vtk(&recorded, out.as_deref(), progress(quiet))
                .map_err(|e| e.to_string())?;
            println!(
                "{}: {} state files, open {} in ParaView",
                export.dir.display(),
                export.states,
                export.collection.display()
            );
            Ok(())
        }
        Command::Accuracy {
            scene,
            out,
            seeds,
            steps,
            full,
            only,
            reference_rest,
            rungs,
            own_packings,
            resume,
            force,
            quiet,
        } => {
            let scene = Scene::load(&scene).map_err(|e| e.to_string())?;
            let out = out.unwrap_or_else(|| scene.output.join("accuracy").join(&scene.name));
            let options = crate::studies::accuracy::AccuracyOptions {
                out: out.clone(),
                seeds,
                steps,
                full,
                verbose: !quiet,
                only,
                reference_rest: match reference_rest.as_deref() {
                    None => crate::studies::accuracy::ReferenceRest::TIGHT,
                    Some(&[velocity, time]) => {
                        crate::studies::accuracy::ReferenceRest { velocity, time }
                    }
                    Some(_) => {
                        return Err("--reference-rest takes two numbers: VELOCITY,TIME".into())
                    }
                },
                custom: rungs,
                own_packings,
                resume,
                force,
            };
            let report =
                crate::studies::accuracy::measure(&scene, &options).map_err(|e| e.to_string())?;
            print!("{}", crate::studies::accuracy::table_text(&report));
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
        Command::New { path, width, force } => {
            if path.exists() && !force {
                return Err(format!(
                    "{}: already exists; pass --force to overwrite it",
                    path.display()
                ));
            }
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("scene")
                .to_string();
            let text = template(&name, width);
            // Refuse to write a template that would not pass `check` (e.g. a width too large).
            Scene::parse(&text, &path).map_err(|e| e.to_string())?;
            crate::output::run_folder::write_atomic(&path, |w| {
                std::io::Write::write_all(w, text.as_bytes())
            })
            .map_err(|e| e.to_string())?;
            println!(
                "{}: scene template written (D = {width} d_g)",
                path.display()
            );
            Ok(())
        }
    }
}

/// One run with its summary and, unless told otherwise, its figures.
fn run_one(
    scene: &Scene,
    options: &RunOptions,
    with_figures: bool,
    quiet: bool,
) -> Result<(), String> {
    let dir = &options.dir;
    eprintln!(
        "{}: {} discs, D = {} d_g, {} steps, seed {} -> {}",
        scene.name,
        scene.discs.count,
        scene.intruder.width,
        scene.intruder.steps,
        scene.seed,
        dir.display()
    );
    let outcome = run(scene, options).map_err(|e| e.to_string())?;
    if outcome.already_finished {
        println!("{}: already finished, nothing to do", dir.display());
        return Ok(());
    }
    if let Some(k) = outcome.resumed_from {
        println!("resumed:    from state {k}");
    }
    print_summary(&outcome.info);
    if with_figures {
        let out = dir.join("figures");
        let report = figures(
            std::slice::from_ref(dir),
            &out,
            AnalysisOptions::default(),
            crate::plot::map::MapScale::default(),
            !quiet,
        )
        .map_err(|e| e.to_string())?;
        println!(
            "figures:    {} files in {}",
            report.written.len(),
            out.display()
        );
    }
    if outcome.info.totals.unsettled_steps > 0 || !outcome.info.totals.packing_settled {
        return Err(format!(
            "{}: {} of {} steps (and {} packing) did not reach rest within \
             solver.max_substeps; see steps.csv",
            dir.display(),
            outcome.info.totals.unsettled_steps,
            scene.intruder.steps,
            if outcome.info.totals.packing_settled {
                "not the"
            } else {
                "the"
            }
        ));
    }
    Ok(())
}

/// `--jobs`, or the number of cores.
fn jobs_or_cores(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn progress(quiet: bool) -> Progress {
    if quiet {
        Progress::Quiet
    } else {
        Progress::Bars
    }
}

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

/// The summary of a `figures` pass: every width's results, the sweep's change points, and
/// where the files went.
fn print_figures_report(report: &crate::figures::FiguresReport, out: &std::path::Path) {
    print!("{}", summary(&report.results));
    for c in &report.change_points {
        println!("{c}");
    }
    println!(
        "{} files written to {}",
        report.written.len(),
        out.display()
    );
}
