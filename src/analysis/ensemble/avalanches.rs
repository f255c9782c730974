//! The avalanches of an ensemble: the pooled sizes, their tail with its error over runs,
//! and the waiting times between large ones.

use super::{Ensemble, RunSummary};
use crate::analysis::avalanches::powerlaw::{
    fit_discrete_power_law, least_squares_tail_slope, PowerLawOptions,
};
use crate::analysis::avalanches::sizes::log_binned_pdf;
use crate::analysis::avalanches::waiting::MIN_WAITING_TIMES;
use crate::analysis::avalanches::waiting::{analyse_waiting_times, ThresholdRule, WaitingAnalysis};
use crate::analysis::field::kinematic_fit::Estimate;
use crate::analysis::resample::bootstrap_over_runs;
use crate::analysis::results::TailResult;

impl Ensemble {
    /// All avalanche sizes of the ensemble, pooled.
    pub fn pooled_avalanche_sizes(&self) -> Vec<u32> {
        pooled_sizes(&self.runs, &(0..self.runs.len()).collect::<Vec<_>>())
    }

    /// Waiting times between avalanches above the ensemble's mean size, or above 50
    /// (`above_50`), computed in each run and pooled, with the comparison of forms. Made
    /// once (its permutation tests are the dearest part of the analysis) for the results
    /// and every figure.
    pub fn waiting(&self, above_50: bool) -> &WaitingAnalysis {
        self.waits[usize::from(above_50)].get_or_init(|| self.analyse_waiting(above_50))
    }

    fn analyse_waiting(&self, above_50: bool) -> WaitingAnalysis {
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

    /// The maximum-likelihood exponent of the pooled avalanche-size tail, without errors
    /// (`None` if no tail could be fitted): the cheap form of [`crate::analysis::results::WidthResults::avalanche_tail`]
    /// for comparing many ensembles.
    pub fn tail_exponent(&self) -> Option<f64> {
        let options = PowerLawOptions {
            bootstrap: 0,
            x_min: self.options.tail_x_min,
            ..PowerLawOptions::default()
        };
        fit_discrete_power_law(&self.pooled_avalanche_sizes(), &options).map(|f| f.alpha)
    }

    /// The avalanche-size tail: maximum likelihood, its error over runs, and the
    /// least-squares slope of the log-binned density over the same tail.
    pub(super) fn tail(&self) -> TailResult {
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

/// The avalanche sizes of the drawn runs, pooled (a run drawn twice counts twice).
fn pooled_sizes(runs: &[RunSummary], drawn: &[usize]) -> Vec<u32> {
    drawn
        .iter()
        .flat_map(|&i| runs[i].avalanche_sizes.iter().copied())
        .collect()
}
