//! Every result an ensemble writes: the schema of `results.ron` and `results.json`, one
//! struct per table of the study, each value with its uncertainty.
//!
//! The ensemble ([`crate::analysis::ensemble`]) fills it and nothing else defines it; the
//! figures, the report, `compare` and the sweeps read it.

use crate::analysis::avalanches::comparison::Preferred;
use crate::analysis::avalanches::waiting::{ThresholdRule, WaitingAnalysis};
use crate::analysis::field::kinematic_fit::Estimate;
use crate::analysis::resample::bootstrap_over_runs;
use serde::{Deserialize, Serialize};

/// A named region of the displacement field over which the kinematic model is fitted
/// (always between `DEFAULT_FIT_Y_MIN` and [`crate::analysis::ensemble::FIT_Y_MAX`] above the tip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitRegion {
    /// Every bin of the field, all `x`, each weighted by its number of discs.
    Whole,
    /// The two profiles together: along `y = PROFILE_Y` (all `x`) and along the axis
    /// `x = 0` (discs within [`crate::analysis::ensemble::PROFILE_HALF_WIDTH`] of each line, in bins of the grid).
    Profiles,
    /// The bins with `|x| <= k D` ([`crate::analysis::ensemble::AnalysisOptions::band_half_width`] is `k`).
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

fn is_zero(n: &usize) -> bool {
    *n == 0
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
    pub(crate) fn new(fit: Option<Estimate>, error: f64) -> Measured {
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
    pub(crate) fn none() -> TailResult {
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
    /// [`crate::analysis::avalanches::waiting::MIN_WAITING_TIMES`] times).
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
    pub forces: Option<crate::analysis::results::ForceResults>,
    /// The packing fraction, coordination and fabric of the first and last states.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<crate::analysis::results::PackingResults>,
}

/// `results.ron`: the results of every width analysed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Results")]
pub struct Results {
    /// One entry per intruder width, in increasing `D`.
    pub widths: Vec<WidthResults>,
}

/// A mean over runs with its error (the standard deviation of the mean over bootstrap
/// resamples of the runs; NaN with one run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OverRuns {
    /// The value over every run.
    pub value: f64,
    /// Its error over runs.
    pub error: f64,
}

impl OverRuns {
    /// A quantity that was not measured.
    pub fn unmeasured() -> Self {
        OverRuns {
            value: f64::NAN,
            error: f64::NAN,
        }
    }

    pub(crate) fn of(
        n_runs: usize,
        bootstrap: usize,
        statistic: impl Fn(&[usize]) -> Option<f64>,
    ) -> Self {
        let all: Vec<usize> = (0..n_runs).collect();
        OverRuns {
            value: statistic(&all).unwrap_or(f64::NAN),
            error: bootstrap_over_runs(n_runs, bootstrap, statistic).unwrap_or(f64::NAN),
        }
    }
}

/// The balance of the discs at rest: quantiles of the residual `|sum of contact forces +
/// weight| / weight` over every disc of every kept state of every run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Balance {
    /// Median.
    pub median: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// Largest relative difference between the weight of discs and lids and what the
    /// supports carry, over every state of every run.
    pub supports_error: f64,
}

/// The structure of a state (state 0 or the last), means over runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StructureResults {
    /// Packing fraction of the bulk region.
    pub packing_fraction: OverRuns,
    /// Mean contacts per disc.
    pub coordination: OverRuns,
    /// Mean contacts per disc without the rattlers.
    pub coordination_without_rattlers: OverRuns,
    /// Share of rattlers (fewer than two contacts).
    pub rattlers: OverRuns,
    /// Anisotropy of the fabric of the contact normals.
    pub fabric_anisotropy: OverRuns,
}

/// Janssen's profile fitted to the ensemble's mean vertical stress of state 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JanssenResults {
    /// Ratio of horizontal to vertical stress at the walls, `W / (2 mu_w lambda)`: Janssen's
    /// `K` if the walls' friction is fully mobilised.
    #[serde(rename = "K")]
    pub k: OverRuns,
    /// Saturation length, `d_g`.
    pub saturation_length: OverRuns,
    /// The fitted load at the top, `m_g g / d_g`.
    pub top_load: OverRuns,
    /// The lids' weight per cell width, `m_g g / d_g`: what `top_load` should be.
    pub lid_load: f64,
    /// The disc–wall friction coefficient `mu_w` (the engine's mean of the two surfaces').
    pub wall_mu: f64,
    /// `sigma_xx / sigma_yy` in the bulk region of state 0: `K` measured directly.
    pub k_direct: OverRuns,
    /// The same in the last state (NaN in results written before it was measured).
    #[serde(default = "OverRuns::unmeasured")]
    pub k_direct_last: OverRuns,
    /// Share of the weight of discs and lids that the walls' friction carries, mean over
    /// states.
    pub wall_friction_share: OverRuns,
    /// The wall friction that the fitted saturation length implies with `K` measured
    /// directly, `W / (2 k_direct lambda)`: how much of `mu_w` the walls mobilise (Janssen
    /// assumes all of it).
    pub mobilised_wall_friction: OverRuns,
}

/// The forces of one intruder width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceResults {
    /// Runs with force files.
    pub runs: usize,
    /// Mean downward load of the discs on the intruder, `m_g g`.
    pub intruder_load: OverRuns,
    /// Mean load on the round tip, `m_g g`.
    pub tip_load: OverRuns,
    /// The tip load's standard deviation over the states of a run, over its mean: its
    /// fluctuation.
    pub tip_load_fluctuation: OverRuns,
    /// Mean tip load in the state before an avalanche with `N_A > 100`.
    pub tip_load_before_large: OverRuns,
    /// Mean tip load in the state before every other step.
    pub tip_load_before_other: OverRuns,
    /// Avalanches with `N_A > 100` behind `tip_load_before_large`.
    pub large_avalanches: usize,
    /// Pearson correlation of the tip load's drop over step `k`, `L(k-1) - L(k)`, with
    /// `N_A(k + lag)`, for the lags of [`crate::analysis::forces::statistics::LAGS`]: `(lag, correlation, error over runs)`.
    pub drop_correlation: Vec<(i32, f64, f64)>,
    /// Decay rate `beta` of the exponential tail `P(f/<f>) ~ exp(-beta f/<f>)` above
    /// [`crate::analysis::forces::statistics::FORCE_TAIL_FROM`] (maximum likelihood), disc–disc contacts, `<f>` the mean of the
    /// state's band of depth ([`crate::analysis::forces::statistics::FORCE_BAND`]).
    pub force_decay: OverRuns,
    /// Share of the contacts at the Coulomb limit, mean over states.
    pub at_coulomb_limit: OverRuns,
    /// The discs' balance.
    pub balance: Balance,
    /// Janssen's profile.
    pub janssen: Option<JanssenResults>,
}

/// The structure of the first and last states of one intruder width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PackingResults {
    /// Runs measured.
    pub runs: usize,
    /// Whether every run's contacts came from its recorded forces (else from gaps of
    /// `CONTACT_GAP`).
    pub contacts_from_forces: bool,
    /// State 0.
    pub initial: StructureResults,
    /// The last state.
    pub last: StructureResults,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::avalanches::waiting::{
        analyse_waiting_times, ThresholdRule, SIGNIFICANCE_LEVEL,
    };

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
}
