//! The ensemble of one intruder width: every run of one scene geometry folded in, and
//! reduced, concept by concept, into its [`WidthResults`].
//!
//! A run is folded in as soon as it is read ([`Ensemble::add_run`]) and its states are then
//! dropped, so that 40 full-size runs never sit in memory together. Each child room
//! reduces one concept: [`field`], [`avalanches`], [`arches`], [`forces`]. The ensemble
//! fills [`crate::analysis::results`]; it defines no result of its own.

use crate::analysis::arches::arch::{Arch, ArchParams};
use crate::analysis::arches::free_space::Walls;
use crate::analysis::arches::life::{follow_arches, ArchHistory};
use crate::analysis::avalanches::waiting::{WaitingAnalysis, SIGNIFICANCE_LEVEL};
use crate::analysis::field::displacement::{DisplacementGrid, Extent};
use crate::analysis::results::{Coverage, FitRegion, RegionFit, WaitingResult, WidthResults};
use crate::output::run_folder::RecordedRun;

pub mod arches;
pub mod avalanches;
pub mod field;
pub mod forces;

pub use arches::ArchRow;
pub use field::{region_samples, BAND_HALF_WIDTH, FIT_Y_MAX, PROFILE_HALF_WIDTH, PROFILE_Y};

/// Settings of the analysis of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// Side of the square bins of the displacement field, `d_g`.
    pub bin: f64,
    /// Resamples of every bootstrap over runs (the ensemble errors).
    pub bootstrap: usize,
    /// Arch detection settings.
    pub arch: ArchParams,
    /// A fixed lower cut-off of the avalanche-size tail (`None`: chosen by the KS
    /// distance for each width), so that exponents along a sweep share one range of sizes.
    pub tail_x_min: Option<u32>,
    /// The fit region whose `gamma_0` and `D_p` are the headline numbers (profiles' model
    /// lines, the residual map, the parameters against `D`, sweeps). Default
    /// [`FitRegion::Whole`]: it has the smallest errors over runs, and the band's answer
    /// at `D = 2.5` moves with its half-width (see docs/decisions.md).
    pub fit_region: FitRegion,
    /// Half-width `k` of the band region `|x| <= k D`, in units of `D`.
    pub band_half_width: f64,
    /// Significance level of the waiting-time verdicts.
    pub significance: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            bin: 1.0,
            bootstrap: 200,
            arch: ArchParams::default(),
            tail_x_min: None,
            fit_region: FitRegion::Whole,
            band_half_width: BAND_HALF_WIDTH,
            significance: SIGNIFICANCE_LEVEL,
        }
    }
}

/// One run reduced to what the ensemble needs.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Where it came from.
    pub dir: std::path::PathBuf,
    /// Its seed.
    pub seed: u64,
    /// `N_A(k)` for k = 1..=steps.
    pub avalanche_sizes: Vec<u32>,
    /// The standing arch (or none) at every rest state, followed over its life.
    pub arches: Vec<Option<Arch>>,
    /// The arches' lives, the arch and the free space of each state.
    pub history: ArchHistory,
    /// Discs seen in both states of each step, the ones its `N_A` can count (all of them
    /// in a simulation; an experiment's tracker misses some).
    pub discs_seen_per_step: Vec<usize>,
    /// Rest states whose column was fully observed, where arches could be judged.
    pub states_observed: usize,
    /// Its forces, reduced (`None`: a run without force files).
    pub forces: Option<crate::analysis::forces::statistics::RunForces>,
    /// The structure of its first and last state (`None`: a disc not seen).
    pub structure: Option<crate::analysis::packing::structure::RunStructure>,
}

/// Everything accumulated for one intruder width.
pub struct Ensemble {
    /// Intruder width `D`, `d_g`.
    pub width: f64,
    /// Name of the scene of the first run.
    pub scene_name: String,
    /// The label of the group of runs it belongs to (`figures --group LABEL=PATH`), e.g.
    /// `sim` or `exp`; `None` when the runs were not grouped.
    pub group: Option<String>,
    /// Whether its runs are an experiment's imported tracks (else simulations).
    pub experiment: bool,
    /// Discs per run (all runs of an ensemble must agree).
    pub discs: usize,
    /// The long-term displacement field.
    pub grid: DisplacementGrid,
    /// The runs, reduced.
    pub runs: Vec<RunSummary>,
    options: AnalysisOptions,
    /// The lids' weight per cell width, `m_g g / d_g`, of the first run.
    lid_load: Option<f64>,
    /// Disc–wall friction coefficient and cell width of the first run.
    wall_mu: f64,
    cell_width: f64,
    /// The waiting-time analyses above `<N_A>` and above 50, once made.
    waits: [std::sync::OnceLock<WaitingAnalysis>; 2],
}

/// Why a run cannot join an ensemble.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnsembleError {
    /// Its disc count differs from the ensemble's.
    #[error("{path}: {found} discs, but the other runs of D = {width} have {expected}")]
    DiscCount {
        /// The run folder's positions file.
        path: String,
        /// Intruder width of the ensemble.
        width: f64,
        /// Discs of the ensemble.
        expected: usize,
        /// Discs of this run.
        found: usize,
    },
    /// The cell cannot be binned.
    #[error("{path}: the cell cannot be binned with bins of {bin} d_g")]
    Grid {
        /// The run.
        path: String,
        /// The bin size.
        bin: f64,
    },
}

impl Ensemble {
    /// A new, empty ensemble for the scene geometry of `first`.
    pub fn new(first: &RecordedRun, options: AnalysisOptions) -> Result<Ensemble, EnsembleError> {
        let scene = &first.info.scene;
        let hw = scene.cell.width / 2.0;
        let extent = Extent {
            x_min: -hw,
            x_max: hw,
            y_min: -scene.intruder.tip_height,
            // Up to the top of the pile (plus a bin), not the empty cell above it.
            y_max: first
                .positions
                .first()
                .and_then(|s| s.iter().map(|p| p[1] as f64).reduce(f64::max))
                .map_or(scene.cell.height - scene.intruder.tip_height, |top| {
                    (top + options.bin).min(scene.cell.height - scene.intruder.tip_height)
                }),
        };
        let grid =
            DisplacementGrid::new(extent, options.bin).ok_or_else(|| EnsembleError::Grid {
                path: first.folder.dir.display().to_string(),
                bin: options.bin,
            })?;
        Ok(Ensemble {
            width: scene.intruder.width,
            scene_name: scene.name.clone(),
            group: None,
            experiment: matches!(
                first.info.source,
                crate::output::run_record::Source::Experiment { .. }
            ),
            discs: first.radii.len(),
            grid,
            runs: Vec::new(),
            options,
            lid_load: None,
            wall_mu: f64::NAN,
            cell_width: scene.cell.width,
            waits: Default::default(),
        })
    }

    /// The analysis settings.
    pub fn options(&self) -> &AnalysisOptions {
        &self.options
    }

    /// Folds one run in.
    pub fn add_run(&mut self, run: &RecordedRun) -> Result<(), EnsembleError> {
        if run.radii.len() != self.discs {
            return Err(EnsembleError::DiscCount {
                path: run
                    .folder
                    .file(crate::output::run_folder::files::POSITIONS)
                    .display()
                    .to_string(),
                width: self.width,
                expected: self.discs,
                found: run.radii.len(),
            });
        }
        self.waits = Default::default();
        if let (Some(first), Some(last)) = (run.positions.first(), run.positions.last()) {
            self.grid.add_run(first, last);
        }
        let tips = run.tip_heights();
        let avalanche_sizes: Vec<u32> =
            run.steps.iter().skip(1).map(|r| r.avalanche_size).collect();
        let scene = &run.info.scene;
        let walls = Walls {
            half_width: 0.5 * scene.cell.width,
            floor_y: -scene.intruder.tip_height,
        };
        let history = follow_arches(
            &run.positions,
            &run.radii,
            self.width,
            &tips,
            &avalanche_sizes,
            Some(walls),
            &self.options.arch,
        );
        let known = |p: &[f32; 2]| p[0].is_finite() && p[1].is_finite();
        let discs_seen_per_step = run
            .positions
            .windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .filter(|(a, b)| known(a) && known(b))
                    .count()
            })
            .collect();
        self.runs.push(RunSummary {
            dir: run.folder.dir.clone(),
            seed: run.info.scene.seed,
            avalanche_sizes,
            arches: history.arches(),
            discs_seen_per_step,
            states_observed: history.observed.iter().filter(|&&o| o).count(),
            history,
            forces: crate::analysis::forces::statistics::run_forces(run),
            structure: crate::analysis::packing::structure::run_structure(run),
        });
        if self.lid_load.is_none() {
            let d = scene.discs.small_diameter;
            let discs: f64 = run
                .radii
                .iter()
                .map(|&r| crate::analysis::forces::loads::disc_weight(r, d))
                .sum();
            self.lid_load = Some(scene.lids.weight * discs / scene.cell.width);
            self.wall_mu = crate::analysis::forces::statistics::wall_mu(run);
            self.cell_width = scene.cell.width;
        }
        Ok(())
    }

    /// The results of this width.
    pub fn results(&self) -> WidthResults {
        let fits: Vec<RegionFit> = FitRegion::ALL.iter().map(|&r| self.region_fit(r)).collect();
        let headline = fits
            .iter()
            .find(|f| f.region == self.options.fit_region)
            .cloned()
            .unwrap_or_else(|| self.region_fit(self.options.fit_region));
        let above_mean = self.waiting(false);
        let above_50 = self.waiting(true);
        WidthResults {
            group: self.group.clone(),
            width: self.width,
            scene: self.scene_name.clone(),
            runs: self.runs.len(),
            states_per_run: self.runs.first().map_or(0, |r| r.arches.len()),
            fit_region: self.options.fit_region,
            gamma_0: headline.gamma_0,
            d_p: headline.d_p,
            fits,
            avalanche_tail: self.tail(),
            waiting_above_mean: WaitingResult::new(above_mean, self.options.significance),
            waiting_above_50: WaitingResult::new(above_50, self.options.significance),
            arches: self.arch_results(),
            coverage: self.coverage(),
            forces: self.force_results(),
            packing: self.packing_results(),
        }
    }

    /// How many discs and states each quantity could use.
    fn coverage(&self) -> Coverage {
        let per_step: Vec<usize> = self
            .runs
            .iter()
            .flat_map(|r| r.discs_seen_per_step.iter().copied())
            .collect();
        Coverage {
            field_discs: self.grid.discs(),
            avalanche_discs_min: per_step.iter().copied().min().unwrap_or(0),
            avalanche_discs_mean: if per_step.is_empty() {
                f64::NAN
            } else {
                per_step.iter().sum::<usize>() as f64 / per_step.len() as f64
            },
            states: self.runs.iter().map(|r| r.arches.len()).sum(),
            states_observed: self.runs.iter().map(|r| r.states_observed).sum(),
        }
    }
}
