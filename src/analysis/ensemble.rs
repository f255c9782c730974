//! The ensemble of one intruder width: every measurement of SPEC.md accumulated over the
//! recorded runs of one scene geometry, and the fitted results.
//!
//! A run is folded in as soon as it is read ([`Ensemble::add_run`]) and its states are then
//! dropped, so that 40 full-size runs never sit in memory together.

use crate::analysis::arches::arch::{Arch, ArchParams};
use crate::analysis::arches::free_space::Walls;
use crate::analysis::arches::life::{avalanches_ending_arches, follow_arches, ArchHistory};
use crate::analysis::avalanches::powerlaw::{
    fit_discrete_power_law, least_squares_tail_slope, PowerLawOptions, Preferred,
};
use crate::analysis::avalanches::sizes::log_binned_pdf;
use crate::analysis::avalanches::sizes::LARGE_AVALANCHE;
use crate::analysis::avalanches::waiting::{analyse_waiting_times, ThresholdRule, WaitingAnalysis};
use crate::analysis::field::displacement::{DisplacementGrid, Extent, ProfilePoint};
use crate::analysis::field::kinematic_fit::{
    fit_kinematic_model, fit_region, model, Estimate, FieldSample, KinematicFit, DEFAULT_FIT_Y_MIN,
};
use crate::analysis::resample::bootstrap_over_runs;
use crate::output::run_folder::RecordedRun;
use serde::{Deserialize, Serialize};

/// Fewest waiting times on which the exponential and power-law forms are compared.
pub const MIN_WAITING_TIMES: usize = 10;
/// Height of the horizontal displacement profile above the tip's initial height, `d_g`.
pub const PROFILE_Y: f64 = 3.0;
/// Half-width of the band of initial positions averaged into a profile, `d_g`.
pub const PROFILE_HALF_WIDTH: f64 = 0.5;
/// Top of the region fitted with the kinematic model, below the pile's top (where the lids
/// and the free surface change the flow), `d_g` above the tip's initial height.
pub const FIT_Y_MAX: f64 = 25.0;
/// Default significance level of the comparison of waiting-time forms: a verdict is
/// `exponential` or `power_law` only when Vuong's p-value is below it (Clauset, Shalizi &
/// Newman 2009 use 0.1), else `undetermined`.
pub const SIGNIFICANCE_LEVEL: f64 = 0.1;
/// Default half-width of the band fit region, in units of the intruder width `D`.
pub const BAND_HALF_WIDTH: f64 = 3.0;

/// A named region of the displacement field over which the kinematic model is fitted
/// (always between `DEFAULT_FIT_Y_MIN` and [`FIT_Y_MAX`] above the tip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitRegion {
    /// Every bin of the field, all `x`, each weighted by its number of discs.
    Whole,
    /// The two profiles together: along `y = PROFILE_Y` (all `x`) and along the axis
    /// `x = 0` (discs within [`PROFILE_HALF_WIDTH`] of each line, in bins of the grid).
    Profiles,
    /// The bins with `|x| <= k D` ([`AnalysisOptions::band_half_width`] is `k`).
    Band,
}

impl FitRegion {
    /// Every region, in the order they are reported.
    pub const ALL: [FitRegion; 3] = [FitRegion::Whole, FitRegion::Profiles, FitRegion::Band];

    /// Its name in `results.ron`, legends and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FitRegion::Whole => "whole",
            FitRegion::Profiles => "profiles",
            FitRegion::Band => "band",
        }
    }
}

impl std::str::FromStr for FitRegion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        FitRegion::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("unknown fit region `{s}`: use whole, profiles or band"))
    }
}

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

/// Per-state arch measurement of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArchRow {
    /// Rest state.
    pub state: usize,
    /// Number of discs in the standing arch (0: none).
    pub size: usize,
    /// Distance between the centres of the two base discs, `d_g` (NaN: no arch).
    pub base_separation: f64,
    /// Id of the standing arch in its run (see [`crate::analysis::arches::life::ArchLife`]).
    pub arch_id: Option<usize>,
    /// Age of the standing arch in rest states (0 at formation).
    pub age_states: Option<usize>,
    /// Age of the standing arch in tip travel, `d_g`.
    pub age_travel: Option<f64>,
    /// Height of the arch's highest disc centre above its bases' centres, `d_g` (NaN: no
    /// arch).
    pub rise: f64,
    /// Widest horizontal extent of the space the arch holds open, `d_g` (NaN: no arch).
    pub span: f64,
    /// Area of the free space above the tip, `d_g^2` (0: none; NaN: not judged)
    /// ([`crate::analysis::arches::free_space`]).
    pub free_area: f64,
    /// Height of the free space's highest point above the tip, `d_g` (0: none).
    pub free_height: f64,
    /// Whether the free space is held open (no probe can leave it).
    pub held_open: bool,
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
    pub structure: Option<crate::analysis::forces::statistics::RunStructure>,
}

impl RunSummary {
    /// The arch measurement of every state, as table rows.
    pub fn arch_rows(&self) -> Vec<ArchRow> {
        self.history
            .states
            .iter()
            .enumerate()
            .map(|(state, a)| ArchRow {
                state,
                size: a.as_ref().map_or(0, |a| a.arch.size),
                base_separation: a.as_ref().map_or(f64::NAN, |a| a.arch.base_separation),
                arch_id: a.as_ref().map(|a| a.id),
                age_states: a.as_ref().map(|a| a.age_states),
                age_travel: a.as_ref().map(|a| a.age_travel),
                rise: a.as_ref().map_or(f64::NAN, |a| a.arch.rise),
                span: a.as_ref().map_or(f64::NAN, |a| a.arch.span),
                free_area: self
                    .history
                    .free_space
                    .get(state)
                    .map_or(f64::NAN, |f| f.area),
                free_height: self
                    .history
                    .free_space
                    .get(state)
                    .map_or(f64::NAN, |f| f.height),
                held_open: self
                    .history
                    .free_space
                    .get(state)
                    .is_some_and(|f| f.held_open),
            })
            .collect()
    }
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
                crate::output::run_folder::Source::Experiment { .. }
            ),
            discs: first.radii.len(),
            grid,
            runs: Vec::new(),
            options,
            lid_load: None,
            wall_mu: f64::NAN,
            cell_width: scene.cell.width,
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
            structure: crate::analysis::forces::statistics::run_structure(run),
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

    /// All avalanche sizes of the ensemble, pooled.
    pub fn pooled_avalanche_sizes(&self) -> Vec<u32> {
        pooled_sizes(&self.runs, &(0..self.runs.len()).collect::<Vec<_>>())
    }

    /// Waiting times between avalanches above the ensemble's mean size, or above 50
    /// (`above_50`), computed in each run and pooled, with the comparison of forms.
    pub fn waiting(&self, above_50: bool) -> WaitingAnalysis {
        let per_run: Vec<Vec<u32>> = self
            .runs
            .iter()
            .map(|r| r.avalanche_sizes.clone())
            .collect();
        let rule = if above_50 {
            ThresholdRule::Fixed(crate::analysis::avalanches::waiting::ARCH_WAITING_THRESHOLD)
        } else {
            ThresholdRule::EnsembleMean
        };
        let mut w = analyse_waiting_times(&per_run, rule, 1);
        // Below a handful of times a likelihood ratio says nothing (two times gave p = 0):
        // the verdict is then "undetermined".
        if w.count < MIN_WAITING_TIMES {
            w.comparison = None;
            w.uncensored = None;
        }
        w
    }

    /// The kinematic model fitted over `region` of the whole ensemble's field.
    pub fn fit(&self, region: FitRegion) -> Option<KinematicFit> {
        fit_kinematic_model(
            &region_samples(&self.grid, region, self.width, self.options.band_half_width),
            self.width,
        )
        .ok()
    }

    /// The kinematic model fitted over the headline region ([`AnalysisOptions::fit_region`]).
    pub fn kinematic_fit(&self) -> Option<KinematicFit> {
        self.fit(self.options.fit_region)
    }

    /// The fit over `region` with its errors over runs.
    pub fn region_fit(&self, region: FitRegion) -> RegionFit {
        let fit = self.fit(region);
        let (mut g0s, mut dps) = (Vec::new(), Vec::new());
        // One bootstrap pass fits both parameters on the same resamples.
        crate::analysis::resample::for_each_resample(
            self.runs.len(),
            self.options.bootstrap,
            |drawn| {
                let grid = self.grid.resampled(drawn);
                let samples =
                    region_samples(&grid, region, self.width, self.options.band_half_width);
                if let Ok(f) = fit_kinematic_model(&samples, self.width) {
                    g0s.push(f.gamma_0.value);
                    dps.push(f.d_p.value);
                }
            },
        );
        let over_runs =
            |v: &[f64]| crate::analysis::resample::standard_deviation(v).unwrap_or(f64::NAN);
        RegionFit {
            region,
            gamma_0: Measured::new(fit.map(|f| f.gamma_0), over_runs(&g0s)),
            d_p: Measured::new(fit.map(|f| f.d_p), over_runs(&dps)),
            points: fit.map_or(0, |f| f.n_points),
            residual_rms: fit.map_or(f64::NAN, |f| f.residual_rms),
        }
    }

    /// Profile along the horizontal line `y = PROFILE_Y`.
    pub fn horizontal_profile(&self) -> Vec<ProfilePoint> {
        self.grid.profile_horizontal(PROFILE_Y, PROFILE_HALF_WIDTH)
    }

    /// Profile along the vertical axis `x = 0`.
    pub fn vertical_profile(&self) -> Vec<ProfilePoint> {
        self.grid.profile_vertical(0.0, PROFILE_HALF_WIDTH)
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
            waiting_above_mean: WaitingResult::new(&above_mean, self.options.significance),
            waiting_above_50: WaitingResult::new(&above_50, self.options.significance),
            arches: self.arch_results(),
            coverage: self.coverage(),
            forces: self.force_results(),
            packing: self.packing_results(),
        }
    }

    /// The runs with force files, each with its avalanche sizes.
    pub fn runs_with_forces(
        &self,
    ) -> Vec<(&crate::analysis::forces::statistics::RunForces, &[u32])> {
        self.runs
            .iter()
            .filter_map(|r| r.forces.as_ref().map(|f| (f, &r.avalanche_sizes[..])))
            .collect()
    }

    /// The force results of the runs with force files (`None`: no run has them).
    pub fn force_results(&self) -> Option<crate::analysis::forces::statistics::ForceResults> {
        crate::analysis::forces::statistics::force_results(
            &self.runs_with_forces(),
            self.lid_load.unwrap_or(f64::NAN),
            self.cell_width,
            self.wall_mu,
            self.options.bootstrap,
        )
    }

    /// The structure of the first and last states (`None`: no run could be measured).
    pub fn packing_results(&self) -> Option<crate::analysis::forces::statistics::PackingResults> {
        let runs: Vec<_> = self
            .runs
            .iter()
            .filter_map(|r| r.structure.as_ref())
            .collect();
        crate::analysis::forces::statistics::packing_results(&runs, self.options.bootstrap)
    }

    /// The lids' weight per cell width, the disc–wall friction and the cell width:
    /// Janssen's inputs.
    pub fn janssen_inputs(&self) -> (f64, f64, f64) {
        (
            self.lid_load.unwrap_or(f64::NAN),
            self.wall_mu,
            self.cell_width,
        )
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

    /// The maximum-likelihood exponent of the pooled avalanche-size tail, without errors
    /// (`None` if no tail could be fitted): the cheap form of [`WidthResults::avalanche_tail`]
    /// for comparing many ensembles.
    pub fn tail_exponent(&self) -> Option<f64> {
        let options = PowerLawOptions {
            bootstrap: 0,
            x_min: self.options.tail_x_min,
            ..PowerLawOptions::default()
        };
        fit_discrete_power_law(&self.pooled_avalanche_sizes(), &options).map(|f| f.alpha)
    }

    /// Share of the avalanches with `N_A > 100` that end an arch standing before them,
    /// over every run, without errors (`None` without such avalanches): the cheap form of
    /// [`ArchResults::above_100`]'s `ending_an_arch`.
    pub fn share_of_large_avalanches_ending_an_arch(&self) -> Option<f64> {
        let (n, k) = self.runs.iter().fold((0, 0), |(n, k), r| {
            let c = avalanches_ending_arches(&r.history, &r.avalanche_sizes, LARGE_AVALANCHE);
            (n + c.0, k + c.1)
        });
        (n > 0).then(|| k as f64 / n as f64)
    }

    /// The avalanche-size tail: maximum likelihood, its error over runs, and the
    /// least-squares slope of the log-binned density over the same tail.
    fn tail(&self) -> TailResult {
        let options = PowerLawOptions {
            bootstrap: 0,
            x_min: self.options.tail_x_min,
            ..PowerLawOptions::default()
        };
        let Some(fit) = fit_discrete_power_law(&self.pooled_avalanche_sizes(), &options) else {
            return TailResult::none();
        };
        let error = bootstrap_over_runs(self.runs.len(), self.options.bootstrap, |drawn| {
            fit_discrete_power_law(&pooled_sizes(&self.runs, drawn), &options).map(|f| f.alpha)
        });
        let slope = least_squares_tail_slope(&self.avalanche_pdf(), fit.x_min);
        TailResult {
            alpha: fit.alpha,
            error: error.unwrap_or(f64::NAN),
            fit_error: fit.alpha_error,
            x_min: fit.x_min,
            n_tail: fit.n_tail,
            least_squares_slope: Estimate {
                value: slope.map_or(f64::NAN, |s| s.0),
                error: slope.map_or(f64::NAN, |s| s.1),
            },
        }
    }

    fn arch_results(&self) -> ArchResults {
        let all: Vec<usize> = (0..self.runs.len()).collect();
        let arches = || self.runs.iter().flat_map(|r| r.arches.iter().flatten());
        let sizes: Vec<usize> = arches().map(|a| a.size).collect();
        let mut counts = std::collections::BTreeMap::new();
        for &s in &sizes {
            *counts.entry(s).or_insert(0usize) += 1;
        }
        let size_mode = counts
            .iter()
            .max_by_key(|(s, c)| (**c, std::cmp::Reverse(**s)))
            .map_or(0, |(s, _)| *s);
        let separations: Vec<f64> = arches().map(|a| a.base_separation).collect();
        let mean = |v: Vec<f64>| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let width = self.width;
        let outlived = |factor: f64| {
            move |drawn: &[usize]| {
                let broken: Vec<f64> = drawn
                    .iter()
                    .flat_map(|&i| self.runs[i].history.lives.iter())
                    .filter(|l| l.collapsed())
                    .map(|l| l.tip_travel)
                    .collect();
                (!broken.is_empty()).then(|| {
                    broken
                        .iter()
                        .filter(|&&t| t >= factor * width - 1e-9)
                        .count() as f64
                        / broken.len() as f64
                })
            }
        };
        let lives = |drawn: &[usize]| -> Vec<&crate::analysis::arches::life::ArchLife> {
            drawn
                .iter()
                .flat_map(|&i| self.runs[i].history.lives.iter())
                .collect()
        };
        let broken_lifetimes = |drawn: &[usize]| -> Vec<f64> {
            lives(drawn)
                .iter()
                .filter(|l| l.collapsed())
                .map(|l| l.lifetime() as f64)
                .collect()
        };
        let state_share = |drawn: &[usize]| {
            let (with, total) = drawn.iter().fold((0usize, 0usize), |(w, t), &i| {
                let a = &self.runs[i].arches;
                (w + a.iter().flatten().count(), t + a.len())
            });
            (total > 0).then(|| with as f64 / total as f64)
        };
        let all_lives = lives(&all);
        let lifetimes = broken_lifetimes(&all);
        let travels: Vec<f64> = all_lives
            .iter()
            .filter(|l| l.collapsed())
            .map(|l| l.tip_travel)
            .collect();
        ArchResults {
            states_with_arch: sizes.len(),
            share_of_states: self.with_run_error(state_share),
            size_mode,
            size_min: sizes.iter().copied().min().unwrap_or(0),
            size_max: sizes.iter().copied().max().unwrap_or(0),
            size_median: crate::analysis::median(sizes.iter().map(|&s| s as f64))
                .unwrap_or(f64::NAN),
            base_separation_mean: mean(separations),
            rise_mean: mean(arches().map(|a| a.rise).collect()),
            span_mean: mean(arches().map(|a| a.span).collect()),
            arches: all_lives.len(),
            collapsed: lifetimes.len(),
            gave_way: all_lives
                .iter()
                .filter(|l| {
                    matches!(
                        l.end,
                        crate::analysis::arches::life::ArchEnd::GaveWay { .. }
                    )
                })
                .count(),
            standing_at_end: all_lives
                .iter()
                .filter(|l| l.end == crate::analysis::arches::life::ArchEnd::Standing)
                .count(),
            lost_from_view: all_lives
                .iter()
                .filter(|l| {
                    matches!(
                        l.end,
                        crate::analysis::arches::life::ArchEnd::Unobserved { .. }
                    )
                })
                .count(),
            lifetime_median: self.with_run_error(|d| crate::analysis::median(broken_lifetimes(d))),
            lifetime_min: lifetimes
                .iter()
                .copied()
                .reduce(f64::min)
                .unwrap_or(f64::NAN),
            lifetime_max: lifetimes
                .iter()
                .copied()
                .reduce(f64::max)
                .unwrap_or(f64::NAN),
            lifetime_travel_median: crate::analysis::median(travels).unwrap_or(f64::NAN),
            outlived_tip_radius: self.with_run_error(outlived(0.5)),
            outlived_tip_diameter: self.with_run_error(outlived(1.0)),
            size_at_collapse_median: crate::analysis::median(
                all_lives
                    .iter()
                    .filter(|l| l.collapsed())
                    .map(|l| l.size_last as f64),
            )
            .unwrap_or(f64::NAN),
            waiting_between_collapses: self.collapse_waits(),
            above_100: self.avalanche_arch_ends(LARGE_AVALANCHE),
            above_50: self.avalanche_arch_ends(
                crate::analysis::avalanches::waiting::ARCH_WAITING_THRESHOLD as u32,
            ),
        }
    }

    /// The waiting times between consecutive collapses within each run, pooled.
    fn collapse_waits(&self) -> CollapseWaits {
        // Each run as a series with 1 at the steps of a collapse: the waiting times above
        // a threshold of one half are the times between collapses.
        let per_run: Vec<Vec<u32>> = self
            .runs
            .iter()
            .map(|r| {
                let mut series = vec![0u32; r.avalanche_sizes.len()];
                for step in r.history.collapse_steps() {
                    if let Some(s) = step.checked_sub(1).and_then(|i| series.get_mut(i)) {
                        *s = 1;
                    }
                }
                series
            })
            .collect();
        let w = analyse_waiting_times(&per_run, ThresholdRule::Fixed(0.5), 1);
        let c = w
            .comparison
            .as_ref()
            .filter(|_| w.count >= MIN_WAITING_TIMES);
        CollapseWaits {
            count: w.count,
            mean: w.mean().unwrap_or(f64::NAN),
            median: crate::analysis::median(w.times.iter().map(|&t| f64::from(t)))
                .unwrap_or(f64::NAN),
            log_likelihood_ratio: c.map_or(f64::NAN, |c| c.log_likelihood_ratio),
            p_value: c.map_or(f64::NAN, |c| c.p_value),
        }
    }

    /// The value of `statistic` over every run, with its standard deviation over
    /// resamples of the runs.
    fn with_run_error(&self, statistic: impl Fn(&[usize]) -> Option<f64>) -> Estimate {
        let all: Vec<usize> = (0..self.runs.len()).collect();
        Estimate {
            value: statistic(&all).unwrap_or(f64::NAN),
            error: bootstrap_over_runs(self.runs.len(), self.options.bootstrap, statistic)
                .unwrap_or(f64::NAN),
        }
    }

    /// What the avalanches with `N_A > large` did to the arches standing before them.
    fn avalanche_arch_ends(&self, large: u32) -> AvalancheArchEnds {
        let counts: Vec<(usize, usize, usize)> = self
            .runs
            .iter()
            .map(|r| avalanches_ending_arches(&r.history, &r.avalanche_sizes, large))
            .collect();
        let counts = &counts;
        let share = |pick: fn(&(usize, usize, usize)) -> usize| {
            move |drawn: &[usize]| {
                let n: usize = drawn.iter().map(|&i| counts[i].0).sum();
                let k: usize = drawn.iter().map(|&i| pick(&counts[i])).sum();
                (n > 0).then(|| k as f64 / n as f64)
            }
        };
        let before: Vec<crate::analysis::arches::life::FreeSpaceRow> = self
            .runs
            .iter()
            .flat_map(|r| {
                r.avalanche_sizes
                    .iter()
                    .enumerate()
                    .filter(|(_, &n)| n > large)
                    .filter_map(|(i, _)| r.history.free_space.get(i).copied())
            })
            .collect();
        let heights: Vec<f64> = before.iter().map(|f| f.height).collect();
        AvalancheArchEnds {
            threshold: large,
            avalanches: counts.iter().map(|c| c.0).sum(),
            ending_an_arch: self.with_run_error(share(|c| c.1)),
            breaking_one_fully: self.with_run_error(share(|c| c.2)),
            held_open_before: before.iter().filter(|f| f.held_open).count(),
            free_area_before_median: crate::analysis::median(before.iter().map(|f| f.area))
                .unwrap_or(f64::NAN),
            free_space_before_median: crate::analysis::median(heights.iter().copied())
                .unwrap_or(f64::NAN),
            free_space_before_min: heights.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
            free_space_before_max: heights.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
        }
    }

    /// The fitted model along the horizontal profile line, for drawing.
    pub fn model_horizontal(&self, fit: &KinematicFit) -> Vec<(f64, f64)> {
        let hw = self.grid.extent().x_max;
        (0..=400)
            .map(|i| {
                let x = -hw + 2.0 * hw * i as f64 / 400.0;
                (
                    x,
                    model(x, PROFILE_Y, self.width, fit.gamma_0.value, fit.d_p.value),
                )
            })
            .collect()
    }

    /// The fitted model along the vertical axis, for drawing (above the tip only).
    pub fn model_vertical(&self, fit: &KinematicFit) -> Vec<(f64, f64)> {
        (1..=400)
            .map(|i| {
                let y = FIT_Y_MAX * i as f64 / 400.0;
                (
                    y,
                    model(0.0, y, self.width, fit.gamma_0.value, fit.d_p.value),
                )
            })
            .collect()
    }

    /// Log-binned density of the pooled avalanche sizes (zeros left out: no avalanche).
    pub fn avalanche_pdf(&self) -> Vec<crate::analysis::avalanches::sizes::PdfPoint> {
        let samples: Vec<f64> = self
            .pooled_avalanche_sizes()
            .iter()
            .map(|&n| n as f64)
            .collect();
        log_binned_pdf(&samples, 5)
    }
}

/// The field samples of one fit region of `grid`, for an intruder of width `width`
/// (`band_half_width` is the `k` of the band `|x| <= k D`).
pub fn region_samples(
    grid: &DisplacementGrid,
    region: FitRegion,
    width: f64,
    band_half_width: f64,
) -> Vec<FieldSample> {
    let above_tip = fit_region(&grid.samples(), DEFAULT_FIT_Y_MIN, FIT_Y_MAX);
    match region {
        FitRegion::Whole => above_tip,
        FitRegion::Band => {
            let half = band_half_width * width;
            above_tip
                .into_iter()
                .filter(|p| p.x.abs() <= half)
                .collect()
        }
        FitRegion::Profiles => {
            let sample = |x: f64, y: f64, p: &ProfilePoint| FieldSample {
                x,
                y,
                value: p.mean,
                weight: p.count as f64,
            };
            let horizontal = grid.profile_horizontal(PROFILE_Y, PROFILE_HALF_WIDTH);
            let vertical = grid.profile_vertical(0.0, PROFILE_HALF_WIDTH);
            horizontal
                .iter()
                .map(|p| sample(p.pos, PROFILE_Y, p))
                .chain(
                    vertical
                        .iter()
                        .filter(|p| p.pos >= DEFAULT_FIT_Y_MIN && p.pos <= FIT_Y_MAX)
                        .map(|p| sample(0.0, p.pos, p)),
                )
                .collect()
        }
    }
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The avalanche sizes of the drawn runs, pooled (a run drawn twice counts twice).
fn pooled_sizes(runs: &[RunSummary], drawn: &[usize]) -> Vec<u32> {
    drawn
        .iter()
        .flat_map(|&i| runs[i].avalanche_sizes.iter().copied())
        .collect()
}

/// A fitted number of an ensemble with its two uncertainties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    /// Best-fit value on the whole ensemble.
    pub value: f64,
    /// Standard deviation over bootstrap resamples of the runs: how much the value changes
    /// from one set of packings to another. NaN with one run (no ensemble error exists).
    pub error: f64,
    /// The fit's own standard error (from its covariance over the bins); it ignores the
    /// correlations within a run and is kept for comparison only.
    pub fit_error: f64,
}

impl Measured {
    fn new(fit: Option<Estimate>, error: f64) -> Measured {
        Measured {
            value: fit.map_or(f64::NAN, |f| f.value),
            error,
            fit_error: fit.map_or(f64::NAN, |f| f.error),
        }
    }
}

/// The kinematic model fitted over one region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Fit")]
pub struct RegionFit {
    /// The region.
    pub region: FitRegion,
    /// Amplitude, `d_g`.
    pub gamma_0: Measured,
    /// Diffusion length, `d_g`.
    #[serde(rename = "D_p")]
    pub d_p: Measured,
    /// Bins (or profile points) fitted.
    pub points: usize,
    /// Weighted root-mean-square residual, `d_g`.
    pub residual_rms: f64,
}

/// The fitted avalanche-size tail, `p(N_A) ~ N_A^-alpha` for `N_A >= x_min`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Tail")]
pub struct TailResult {
    /// Maximum-likelihood exponent (positive): the headline number.
    pub alpha: f64,
    /// Its error over runs (bootstrap over runs, the cut-off chosen again in each); NaN
    /// with one run.
    pub error: f64,
    /// The fit's own asymptotic error `(alpha - 1) / sqrt(n_tail)`, which treats the
    /// avalanches as independent.
    pub fit_error: f64,
    /// Lower cut-off: chosen by the Kolmogorov-Smirnov criterion, or the fixed one asked for.
    pub x_min: f64,
    /// Number of avalanches in the tail.
    pub n_tail: usize,
    /// The least-squares slope of the log-binned density over the bins at or above
    /// `x_min`, as an exponent, with its regression error: what papers in the field
    /// usually quote, for comparison with them.
    pub least_squares_slope: Estimate,
}

impl TailResult {
    fn none() -> TailResult {
        TailResult {
            alpha: f64::NAN,
            error: f64::NAN,
            fit_error: f64::NAN,
            x_min: f64::NAN,
            n_tail: 0,
            least_squares_slope: Estimate {
                value: f64::NAN,
                error: f64::NAN,
            },
        }
    }
}

/// Waiting times above one threshold and the verdict on their distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Waiting")]
pub struct WaitingResult {
    /// The threshold on `N_A` (the ensemble mean, or 50).
    pub threshold: f64,
    /// Number of waiting times.
    pub count: usize,
    /// `"exponential"` or `"power_law"` when Vuong's test tells them apart at
    /// `significance`; `"undetermined"` otherwise, or when too few times to fit.
    pub preferred: String,
    /// The form the likelihood ratio leans to, whatever its significance
    /// (`"exponential"`, `"power_law"`, or `"none"` when not compared).
    pub leaning: String,
    /// `L_power_law - L_exponential`.
    pub log_likelihood_ratio: f64,
    /// Significance of the sign of the ratio (Vuong).
    pub p_value: f64,
    /// The level below which `p_value` makes a verdict.
    pub significance: f64,
    /// Mean waiting time, steps (the exponential's mean).
    pub mean: f64,
    /// Maximum-likelihood power-law exponent over the times (NaN: not compared).
    pub power_law_alpha: f64,
    /// The verdict's form and p-value blind to the run's window (the complete waits alone,
    /// as before the window was taken into account), to show what it changes.
    #[serde(default)]
    pub uncensored_leaning: String,
    /// Vuong's p-value blind to the window.
    #[serde(default = "nan")]
    pub uncensored_p_value: f64,
    /// The power-law exponent blind to the window (steeper: the long waits are missing).
    #[serde(default = "nan")]
    pub uncensored_power_law_alpha: f64,
    /// Whether the events cluster in time beyond a random order in each run and in each
    /// quarter of it (`None`: fewer than two events in every run).
    #[serde(default)]
    pub clustering: Option<crate::analysis::avalanches::waiting::Clustering>,
    /// Share of steps above the threshold in each quarter of the withdrawal: mean over runs
    /// and its error.
    #[serde(default)]
    pub rate_by_quarter: Vec<(f64, f64)>,
}

fn nan() -> f64 {
    f64::NAN
}

impl WaitingResult {
    /// The verdict as a reader says it: "exponential", "power law" or "undetermined".
    pub fn verdict_in_words(&self) -> String {
        self.preferred.replace('_', " ")
    }

    /// The verdict on `w` at the significance level `significance`.
    pub fn new(w: &WaitingAnalysis, significance: f64) -> Self {
        let threshold = match w.threshold {
            ThresholdRule::Fixed(t) => t,
            _ => w
                .run_thresholds
                .iter()
                .flatten()
                .copied()
                .next()
                .unwrap_or(f64::NAN),
        };
        let name = |p: Preferred| match p {
            Preferred::Exponential => "exponential",
            Preferred::PowerLaw => "power_law",
        };
        let c = w.comparison.as_ref();
        WaitingResult {
            threshold,
            count: w.count,
            preferred: match c {
                Some(c) if c.p_value < significance => name(c.preferred),
                _ => "undetermined",
            }
            .into(),
            leaning: c.map_or("none", |c| name(c.preferred)).into(),
            log_likelihood_ratio: c.map_or(f64::NAN, |c| c.log_likelihood_ratio),
            p_value: c.map_or(f64::NAN, |c| c.p_value),
            significance,
            mean: w.mean().unwrap_or(f64::NAN),
            power_law_alpha: c.map_or(f64::NAN, |c| c.power_law_alpha),
            uncensored_leaning: w
                .uncensored
                .as_ref()
                .map_or("none", |c| name(c.preferred))
                .into(),
            uncensored_p_value: w.uncensored.as_ref().map_or(f64::NAN, |c| c.p_value),
            uncensored_power_law_alpha: w
                .uncensored
                .as_ref()
                .map_or(f64::NAN, |c| c.power_law_alpha),
            clustering: w.clustering,
            rate_by_quarter: w.rate_by_quarter.clone(),
        }
    }
}

/// What the avalanches above a threshold did to the arches standing before them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "ArchEnds")]
pub struct AvalancheArchEnds {
    /// The threshold on `N_A`.
    pub threshold: u32,
    /// Avalanches with `N_A > threshold`.
    pub avalanches: usize,
    /// Share of them at an arch's collapse (its space closed, fully or in part), with its
    /// error over runs (NaN: no such avalanche).
    pub ending_an_arch: Estimate,
    /// Share of them at a full collapse (no free space left where the arch's was).
    pub breaking_one_fully: Estimate,
    /// How many of them follow a state whose free space above the tip was held open.
    pub held_open_before: usize,
    /// Median area of the free space above the tip in the state before them, `d_g^2`.
    pub free_area_before_median: f64,
    /// Median height of the free space above the tip in the state before them, `d_g`.
    pub free_space_before_median: f64,
    /// Smallest such height, `d_g`.
    pub free_space_before_min: f64,
    /// Largest such height, `d_g`.
    pub free_space_before_max: f64,
}

/// Waiting times between consecutive arch collapses within a run, pooled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "CollapseWaits")]
pub struct CollapseWaits {
    /// Number of waiting times.
    pub count: usize,
    /// Mean, steps (NaN: none).
    pub mean: f64,
    /// Median, steps (NaN: none).
    pub median: f64,
    /// `L_power_law - L_exponential` of Vuong's comparison (NaN: fewer than
    /// [`MIN_WAITING_TIMES`] times).
    pub log_likelihood_ratio: f64,
    /// Significance of the sign of the ratio (NaN: not compared).
    pub p_value: f64,
}

/// Arch statistics of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Arches")]
pub struct ArchResults {
    /// Rest states with a standing arch, over all runs.
    pub states_with_arch: usize,
    /// Share of rest states with a standing arch, with its error over runs.
    pub share_of_states: Estimate,
    /// Most frequent arch size (0: no arch seen).
    pub size_mode: usize,
    /// Smallest arch seen (0: none).
    pub size_min: usize,
    /// Largest arch seen.
    pub size_max: usize,
    /// Median arch size over the states with an arch, discs (NaN: no arch).
    pub size_median: f64,
    /// Mean distance between the base discs' centres, `d_g` (NaN: no arch).
    pub base_separation_mean: f64,
    /// Mean rise of the arches, their highest disc centre above their bases' centres,
    /// `d_g` (NaN: no arch).
    pub rise_mean: f64,
    /// Mean span of the arches, the widest extent of the space they hold open, `d_g`.
    pub span_mean: f64,
    /// Arches formed, over all runs.
    pub arches: usize,
    /// Of them, collapsed: their space closed in an avalanche.
    #[serde(alias = "broken")]
    pub collapsed: usize,
    /// Of them, gave way without their space closing (it opened to the pore space around
    /// it, or the ceiling lost more than one disc at once).
    pub gave_way: usize,
    /// Of them, still standing at the end of their run (lifetimes cut by the run).
    pub standing_at_end: usize,
    /// Of them, cut where a member was not seen (experiments only; absent when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_from_view: usize,
    /// Median lifetime of the broken arches, in rest states, with its error over runs.
    pub lifetime_median: Estimate,
    /// Shortest lifetime of a broken arch, rest states.
    pub lifetime_min: f64,
    /// Longest lifetime of a broken arch, rest states.
    pub lifetime_max: f64,
    /// Median tip travel over a broken arch's life, `d_g`.
    pub lifetime_travel_median: f64,
    /// Share of the broken arches that stood while the tip went down by its radius `D/2`
    /// or more, with its error over runs.
    pub outlived_tip_radius: Estimate,
    /// Share of the broken arches that stood while the tip went down by its diameter `D`
    /// or more, with its error over runs.
    pub outlived_tip_diameter: Estimate,
    /// Median size of the broken arches at their last state, discs.
    pub size_at_collapse_median: f64,
    /// Waiting times between consecutive collapses within a run, steps.
    pub waiting_between_collapses: CollapseWaits,
    /// Avalanches with `N_A > 100` against the arches.
    pub above_100: AvalancheArchEnds,
    /// Avalanches with `N_A > 50` against the arches.
    pub above_50: AvalancheArchEnds,
}

/// How many discs and states the quantities of an ensemble used: all of them in a
/// simulation; in an experiment, only what the tracker saw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Coverage")]
pub struct Coverage {
    /// Disc displacements in the long-term field (discs seen in the first and last
    /// state, starting inside the grid), over all runs.
    pub field_discs: usize,
    /// Fewest discs seen in both states of a step (what one `N_A` could count).
    pub avalanche_discs_min: usize,
    /// Mean number of discs seen in both states of a step.
    pub avalanche_discs_mean: f64,
    /// Rest states, over all runs.
    pub states: usize,
    /// Of them, states whose column was fully observed (where arches were judged).
    pub states_observed: usize,
}

/// Every fitted value of one intruder width, with its uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Width")]
pub struct WidthResults {
    /// The group of runs (`figures --group LABEL=PATH`); absent when not grouped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
    /// Intruder width, `d_g`.
    #[serde(rename = "D")]
    pub width: f64,
    /// Name of the scene of these runs.
    pub scene: String,
    /// Number of runs.
    pub runs: usize,
    /// Rest states per run (steps + 1).
    pub states_per_run: usize,
    /// The region of the headline fit.
    pub fit_region: FitRegion,
    /// Amplitude of the kinematic model over `fit_region`, `d_g`.
    pub gamma_0: Measured,
    /// Diffusion length of the kinematic model over `fit_region`, `d_g`.
    #[serde(rename = "D_p")]
    pub d_p: Measured,
    /// The fit over every region.
    pub fits: Vec<RegionFit>,
    /// Power-law tail of the avalanche sizes.
    pub avalanche_tail: TailResult,
    /// Waiting times between avalanches above the mean size.
    pub waiting_above_mean: WaitingResult,
    /// Waiting times between avalanches above 50 discs.
    pub waiting_above_50: WaitingResult,
    /// Arch statistics.
    pub arches: ArchResults,
    /// How many discs and states the quantities used.
    pub coverage: Coverage,
    /// The forces (absent: no run of this width recorded them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forces: Option<crate::analysis::forces::statistics::ForceResults>,
    /// The packing fraction, coordination and fabric of the first and last states.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<crate::analysis::forces::statistics::PackingResults>,
}

/// `results.ron`: the results of every width analysed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Results")]
pub struct Results {
    /// One entry per intruder width, in increasing `D`.
    pub widths: Vec<WidthResults>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `figures`, its report and `compare` say a verdict in the same words.
    #[test]
    fn a_verdict_is_said_in_words() {
        let w = |preferred: &str| WaitingResult {
            threshold: 50.0,
            count: 10,
            preferred: preferred.into(),
            leaning: preferred.into(),
            log_likelihood_ratio: 0.0,
            p_value: 0.5,
            significance: 0.1,
            mean: 1.0,
            power_law_alpha: f64::NAN,
            uncensored_leaning: "none".into(),
            uncensored_p_value: f64::NAN,
            uncensored_power_law_alpha: f64::NAN,
            clustering: None,
            rate_by_quarter: Vec::new(),
        };
        assert_eq!(w("power_law").verdict_in_words(), "power law");
        assert_eq!(w("exponential").verdict_in_words(), "exponential");
        assert_eq!(w("undetermined").verdict_in_words(), "undetermined");
    }
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// A run's avalanche series whose events (N_A = 100) are the given waiting times apart.
    fn series_with_waits(waits: &[u32]) -> Vec<u32> {
        let mut s = vec![100];
        for &w in waits {
            s.extend(std::iter::repeat_n(0, w as usize - 1));
            s.push(100);
        }
        s
    }

    fn verdict(waits: &[u32], level: f64) -> WaitingResult {
        let runs = vec![series_with_waits(waits)];
        let w = analyse_waiting_times(&runs, ThresholdRule::Fixed(50.0), 1);
        assert_eq!(w.times, waits, "the series encodes the waiting times");
        WaitingResult::new(&w, level)
    }

    fn geometric(rng: &mut StdRng, mean: f64, n: usize) -> Vec<u32> {
        let q = 1.0 / mean;
        (0..n)
            .map(|_| {
                let u: f64 = 1.0 - rng.random::<f64>();
                1 + (u.ln() / (1.0 - q).ln()).floor() as u32
            })
            .collect()
    }

    #[test]
    fn waiting_time_verdicts_honour_their_significance() {
        let mut rng = StdRng::seed_from_u64(7);
        // Exponential (geometric) times: exponential, significantly.
        let r = verdict(&geometric(&mut rng, 8.0, 300), SIGNIFICANCE_LEVEL);
        assert_eq!(r.preferred, "exponential", "{r:?}");
        assert!(r.p_value < SIGNIFICANCE_LEVEL);
        // Heavy-tailed times (a power law of exponent 1.8 from 1): power law.
        let heavy: Vec<u32> = (0..300)
            .map(|_| {
                let u: f64 = 1.0 - rng.random::<f64>();
                (u.powf(-1.0 / 0.8).floor() as u32).clamp(1, 5000)
            })
            .collect();
        let r = verdict(&heavy, SIGNIFICANCE_LEVEL);
        assert_eq!(r.preferred, "power_law", "{r:?}");
        // A dozen times spread between the two forms (about evenly in log t) cannot tell
        // them apart: undetermined, though the ratio leans one way; at a level above its
        // p-value the same data would be called.
        let few = [1, 1, 1, 2, 2, 3, 4, 5, 7, 10, 15, 30];
        let r = verdict(&few, SIGNIFICANCE_LEVEL);
        assert!(r.p_value >= SIGNIFICANCE_LEVEL, "{r:?}");
        assert_eq!(r.preferred, "undetermined");
        assert_ne!(r.leaning, "none");
        let lax = verdict(&few, (r.p_value + 1.0) / 2.0);
        assert_eq!(lax.preferred, r.leaning);
        // No comparison at all (one time): undetermined, leaning nowhere.
        let r = verdict(&[4], SIGNIFICANCE_LEVEL);
        assert_eq!(
            (r.preferred.as_str(), r.leaning.as_str()),
            ("undetermined", "none")
        );
    }

    #[test]
    fn the_fit_over_each_region_recovers_a_synthetic_field() {
        // Discs on a 0.5 d_g lattice whose displacement is the model's (D = 5, gamma_0 = 8,
        // D_p = 3) with noise of 0.05 d_g, in two runs.
        let (width, g0, dp) = (5.0, 8.0, 3.0);
        let extent = Extent {
            x_min: -30.0,
            x_max: 30.0,
            y_min: -5.0,
            y_max: 30.0,
        };
        let mut grid = DisplacementGrid::new(extent, 1.0).unwrap();
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..2 {
            let (mut initial, mut last) = (Vec::new(), Vec::new());
            for i in 0..120 {
                for j in 0..70 {
                    let (x, y) = (-29.75 + 0.5 * i as f64, -4.75 + 0.5 * j as f64);
                    let m = if y > 0.0 {
                        model(x, y, width, g0, dp)
                    } else {
                        0.0
                    };
                    let noise = 0.05 * (rng.random::<f64>() - 0.5) * 12f64.sqrt();
                    initial.push([x as f32, y as f32]);
                    last.push([x as f32, (y + m + noise) as f32]);
                }
            }
            grid.add_run(&initial, &last);
        }
        for region in FitRegion::ALL {
            let samples = region_samples(&grid, region, width, BAND_HALF_WIDTH);
            let fit = fit_kinematic_model(&samples, width).unwrap();
            assert!(
                (fit.gamma_0.value - g0).abs() < 0.02 * g0
                    && (fit.d_p.value - dp).abs() < 0.05 * dp,
                "{region:?}: {fit:?}"
            );
        }
        // The band holds only |x| <= 15, the profiles only the two lines.
        let band = region_samples(&grid, FitRegion::Band, width, BAND_HALF_WIDTH);
        assert!(band.iter().all(|p| p.x.abs() <= 15.0) && band.len() == 30 * 24);
        let profiles = region_samples(&grid, FitRegion::Profiles, width, BAND_HALF_WIDTH);
        assert!(profiles.iter().all(|p| p.x == 0.0 || p.y == PROFILE_Y));
    }
}
