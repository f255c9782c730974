//! The ensemble of one intruder width: every measurement of SPEC.md accumulated over the
//! recorded runs of one scene geometry, and the fitted results.
//!
//! A run is folded in as soon as it is read ([`Ensemble::add_run`]) and its states are then
//! dropped, so that 40 full-size runs never sit in memory together.

use crate::analysis::arch::{arch_series, collapse_coincidence_arches, Arch, ArchParams};
use crate::analysis::avalanche::log_binned_pdf;
use crate::analysis::displacement::{DisplacementGrid, Extent, ProfilePoint};
use crate::analysis::kinematic_fit::{
    fit_kinematic_model, fit_region, model, Estimate, KinematicFit, DEFAULT_FIT_Y_MIN,
};
use crate::analysis::powerlaw::{fit_discrete_power_law, PowerLawFit, PowerLawOptions, Preferred};
use crate::analysis::waiting::{analyse_waiting_times, ThresholdRule, WaitingAnalysis};
use crate::record::RecordedRun;
use serde::{Deserialize, Serialize};

/// Avalanches larger than this many discs are "large" when checked against arch collapses.
pub const LARGE_AVALANCHE: u32 = 100;
/// Fewest waiting times on which the exponential and power-law forms are compared.
pub const MIN_WAITING_TIMES: usize = 10;
/// Height of the horizontal displacement profile above the tip's initial height, `d_g`.
pub const PROFILE_Y: f64 = 3.0;
/// Half-width of the band of initial positions averaged into a profile, `d_g`.
pub const PROFILE_HALF_WIDTH: f64 = 0.5;
/// Top of the region fitted with the kinematic model, below the pile's top (where the lids
/// and the free surface change the flow), `d_g` above the tip's initial height.
pub const FIT_Y_MAX: f64 = 25.0;

/// Settings of the analysis of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// Side of the square bins of the displacement field, `d_g`.
    pub bin: f64,
    /// Bootstrap resamples of the power-law exponent's uncertainty.
    pub bootstrap: usize,
    /// Arch detection settings.
    pub arch: ArchParams,
    /// A fixed lower cut-off of the avalanche-size tail (`None`: chosen by the KS
    /// distance for each width), so that exponents along a sweep share one range of sizes.
    pub tail_x_min: Option<u32>,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            bin: 1.0,
            bootstrap: 200,
            arch: ArchParams::default(),
            tail_x_min: None,
        }
    }
}

/// Per-state arch measurement of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArchRow {
    /// Rest state.
    pub state: usize,
    /// Number of discs in the arch (0: none).
    pub size: usize,
    /// Distance between the centres of the two base discs, `d_g` (NaN: no arch).
    pub base_separation: f64,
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
    /// The arch (or none) at every rest state.
    pub arches: Vec<Option<Arch>>,
}

impl RunSummary {
    /// The arch measurement of every state, as table rows.
    pub fn arch_rows(&self) -> Vec<ArchRow> {
        self.arches
            .iter()
            .enumerate()
            .map(|(state, a)| ArchRow {
                state,
                size: a.as_ref().map_or(0, |a| a.size),
                base_separation: a.as_ref().map_or(f64::NAN, |a| a.base_separation),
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
    /// Discs per run (all runs of an ensemble must agree).
    pub discs: usize,
    /// The long-term displacement field.
    pub grid: DisplacementGrid,
    /// The runs, reduced.
    pub runs: Vec<RunSummary>,
    options: AnalysisOptions,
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
            discs: first.radii.len(),
            grid,
            runs: Vec::new(),
            options,
        })
    }

    /// Folds one run in.
    pub fn add_run(&mut self, run: &RecordedRun) -> Result<(), EnsembleError> {
        if run.radii.len() != self.discs {
            return Err(EnsembleError::DiscCount {
                path: run
                    .folder
                    .file(crate::record::files::POSITIONS)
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
        let arches = arch_series(
            &run.positions,
            &run.radii,
            self.width,
            &tips,
            &self.options.arch,
        );
        self.runs.push(RunSummary {
            dir: run.folder.dir.clone(),
            seed: run.info.scene.seed,
            avalanche_sizes: run.steps.iter().skip(1).map(|r| r.avalanche_size).collect(),
            arches,
        });
        Ok(())
    }

    /// All avalanche sizes of the ensemble, pooled.
    pub fn pooled_avalanche_sizes(&self) -> Vec<u32> {
        self.runs
            .iter()
            .flat_map(|r| r.avalanche_sizes.iter().copied())
            .collect()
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
            ThresholdRule::Fixed(crate::analysis::waiting::ARCH_WAITING_THRESHOLD)
        } else {
            ThresholdRule::EnsembleMean
        };
        let mut w = analyse_waiting_times(&per_run, rule, 1);
        // Below a handful of times a likelihood ratio says nothing (two times gave p = 0):
        // the verdict is then "undetermined".
        if w.count < MIN_WAITING_TIMES {
            w.comparison = None;
        }
        w
    }

    /// The kinematic model fitted to the field above the tip.
    pub fn kinematic_fit(&self) -> Option<KinematicFit> {
        let region = fit_region(&self.grid.samples(), DEFAULT_FIT_Y_MIN, FIT_Y_MAX);
        fit_kinematic_model(&region, self.width).ok()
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
        let sizes = self.pooled_avalanche_sizes();
        let fit = self.kinematic_fit();
        let tail = fit_discrete_power_law(
            &sizes,
            &PowerLawOptions {
                bootstrap: self.options.bootstrap,
                x_min: self.options.tail_x_min,
                ..PowerLawOptions::default()
            },
        );
        let above_mean = self.waiting(false);
        let above_50 = self.waiting(true);
        WidthResults {
            width: self.width,
            scene: self.scene_name.clone(),
            runs: self.runs.len(),
            states_per_run: self.runs.first().map_or(0, |r| r.arches.len()),
            gamma_0: fit.map_or(NAN_ESTIMATE, |f| f.gamma_0),
            d_p: fit.map_or(NAN_ESTIMATE, |f| f.d_p),
            avalanche_tail: TailResult::from(tail),
            waiting_above_mean: WaitingResult::from(&above_mean),
            waiting_above_50: WaitingResult::from(&above_50),
            arches: self.arch_results(),
        }
    }

    fn arch_results(&self) -> ArchResults {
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
        let (mut large, mut at_collapse) = (0usize, 0usize);
        for r in &self.runs {
            let (l, c) =
                collapse_coincidence_arches(&r.arches, &r.avalanche_sizes, LARGE_AVALANCHE);
            large += l;
            at_collapse += c;
        }
        ArchResults {
            states_with_arch: sizes.len(),
            size_mode,
            size_min: sizes.iter().copied().min().unwrap_or(0),
            size_max: sizes.iter().copied().max().unwrap_or(0),
            base_separation_mean: if separations.is_empty() {
                f64::NAN
            } else {
                separations.iter().sum::<f64>() / separations.len() as f64
            },
            large_avalanches: large,
            large_avalanches_at_collapse: if large > 0 {
                at_collapse as f64 / large as f64
            } else {
                f64::NAN
            },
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
    pub fn avalanche_pdf(&self) -> Vec<crate::analysis::avalanche::PdfPoint> {
        let samples: Vec<f64> = self
            .pooled_avalanche_sizes()
            .iter()
            .map(|&n| n as f64)
            .collect();
        log_binned_pdf(&samples, 5)
    }
}

const NAN_ESTIMATE: Estimate = Estimate {
    value: f64::NAN,
    error: f64::NAN,
};

/// The fitted avalanche-size tail, `p(N_A) ~ N_A^-alpha` for `N_A >= x_min`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TailResult {
    /// Exponent (positive).
    pub alpha: f64,
    /// Bootstrap standard error of `alpha`.
    pub error: f64,
    /// Lower cut-off: chosen by the Kolmogorov-Smirnov criterion, or the fixed one asked for.
    pub x_min: f64,
    /// Number of avalanches in the tail.
    pub n_tail: usize,
}

impl From<Option<PowerLawFit>> for TailResult {
    fn from(f: Option<PowerLawFit>) -> Self {
        match f {
            Some(f) => TailResult {
                alpha: f.alpha,
                error: f.alpha_error,
                x_min: f.x_min,
                n_tail: f.n_tail,
            },
            None => TailResult {
                alpha: f64::NAN,
                error: f64::NAN,
                x_min: f64::NAN,
                n_tail: 0,
            },
        }
    }
}

/// Waiting times above one threshold and the verdict on their distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaitingResult {
    /// The threshold on `N_A` (the ensemble mean, or 50).
    pub threshold: f64,
    /// Number of waiting times.
    pub count: usize,
    /// `"exponential"`, `"power_law"`, or `"undetermined"` when too few times to fit.
    pub preferred: String,
    /// `L_power_law - L_exponential`.
    pub log_likelihood_ratio: f64,
    /// Significance of the sign of the ratio (Vuong); above 0.1 the forms are not told apart.
    pub p_value: f64,
}

impl From<&WaitingAnalysis> for WaitingResult {
    fn from(w: &WaitingAnalysis) -> Self {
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
        match &w.comparison {
            Some(c) => WaitingResult {
                threshold,
                count: w.count,
                preferred: match c.preferred {
                    Preferred::Exponential => "exponential".into(),
                    Preferred::PowerLaw => "power_law".into(),
                },
                log_likelihood_ratio: c.log_likelihood_ratio,
                p_value: c.p_value,
            },
            None => WaitingResult {
                threshold,
                count: w.count,
                preferred: "undetermined".into(),
                log_likelihood_ratio: f64::NAN,
                p_value: f64::NAN,
            },
        }
    }
}

/// Arch statistics of an ensemble.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArchResults {
    /// Rest states with an arch, over all runs.
    pub states_with_arch: usize,
    /// Most frequent arch size (0: no arch seen).
    pub size_mode: usize,
    /// Smallest arch seen (0: none).
    pub size_min: usize,
    /// Largest arch seen.
    pub size_max: usize,
    /// Mean distance between the base discs' centres, `d_g` (NaN: no arch).
    pub base_separation_mean: f64,
    /// Avalanches with `N_A > 100`.
    pub large_avalanches: usize,
    /// Share of those that coincide with an arch collapse, 0..1 (NaN: none).
    pub large_avalanches_at_collapse: f64,
}

/// Every fitted value of one intruder width, with its uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Width")]
pub struct WidthResults {
    /// Intruder width, `d_g`.
    #[serde(rename = "D")]
    pub width: f64,
    /// Name of the scene of these runs.
    pub scene: String,
    /// Number of runs.
    pub runs: usize,
    /// Rest states per run (steps + 1).
    pub states_per_run: usize,
    /// Amplitude of the kinematic model, `d_g`.
    pub gamma_0: Estimate,
    /// Diffusion length of the kinematic model, `d_g`.
    #[serde(rename = "D_p")]
    pub d_p: Estimate,
    /// Power-law tail of the avalanche sizes.
    pub avalanche_tail: TailResult,
    /// Waiting times between avalanches above the mean size.
    pub waiting_above_mean: WaitingResult,
    /// Waiting times between avalanches above 50 discs.
    pub waiting_above_50: WaitingResult,
    /// Arch statistics.
    pub arches: ArchResults,
}

/// `results.ron`: the results of every width analysed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Results")]
pub struct Results {
    /// One entry per intruder width, in increasing `D`.
    pub widths: Vec<WidthResults>,
}
