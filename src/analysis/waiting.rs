//! Waiting times between avalanches larger than a threshold (SPEC.md, "What is
//! measured", 4): the number of steps between consecutive avalanches with
//! `N_A > threshold`. The threshold is the mean `<N_A>` of the run (or of the ensemble)
//! for the avalanche statistics, and 50 for the comparison with arch collapses.

use crate::analysis::avalanche::{linear_binned_pdf, PdfPoint};
use crate::analysis::powerlaw::{compare_exponential_power_law, Comparison};
use serde::{Deserialize, Serialize};

/// Fixed threshold on `N_A` for the waiting times between large avalanches that are
/// checked against arch collapses.
pub const ARCH_WAITING_THRESHOLD: f64 = 50.0;

/// Steps between consecutive avalanches larger than `threshold` in one run's series of
/// avalanche sizes: if steps `i < j` are consecutive events with `N_A > threshold`
/// (strictly), the waiting time is `j - i`.
///
/// The time before the first and after the last event is not a waiting time (it is cut
/// by the start and end of the run), so `e` events give `e - 1` times. Call this per
/// run: concatenating runs would invent a waiting time across the boundary.
pub fn waiting_times(avalanche_sizes: &[u32], threshold: f64) -> Vec<u32> {
    let events: Vec<usize> = avalanche_sizes
        .iter()
        .enumerate()
        .filter(|(_, &n)| f64::from(n) > threshold)
        .map(|(i, _)| i)
        .collect();
    events.windows(2).map(|w| (w[1] - w[0]) as u32).collect()
}

/// Mean avalanche size `<N_A>` of a series; `None` when it is empty.
pub fn mean_size(sizes: &[u32]) -> Option<f64> {
    if sizes.is_empty() {
        return None;
    }
    Some(sizes.iter().map(|&n| f64::from(n)).sum::<f64>() / sizes.len() as f64)
}

/// How the threshold on `N_A` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ThresholdRule {
    /// Each run uses its own mean `<N_A>`.
    RunMean,
    /// All runs use the mean `<N_A>` over the whole ensemble.
    EnsembleMean,
    /// A fixed threshold, e.g. [`ARCH_WAITING_THRESHOLD`].
    Fixed(f64),
}

/// Waiting times of an ensemble of runs at one threshold, pooled over the runs, with the
/// exponential-against-power-law comparison of their distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaitingAnalysis {
    /// The rule that set the threshold.
    pub threshold: ThresholdRule,
    /// Threshold actually used in each run, in run order; `None` for a run with no
    /// avalanche (its mean is undefined, and it has no waiting time anyway).
    pub run_thresholds: Vec<Option<f64>>,
    /// Number of pooled waiting times.
    pub count: usize,
    /// Pooled waiting times in steps, run after run, each run's in time order.
    pub times: Vec<u32>,
    /// Discrete power law against discrete exponential on the times `>= x_min`; `None`
    /// when there are too few distinct times to fit both.
    pub comparison: Option<Comparison>,
}

impl WaitingAnalysis {
    /// Probability density of the pooled waiting times, one bin per `bin_width` steps
    /// (see [`linear_binned_pdf`]).
    pub fn pdf(&self, bin_width: f64) -> Vec<PdfPoint> {
        let t: Vec<f64> = self.times.iter().map(|&t| f64::from(t)).collect();
        linear_binned_pdf(&t, bin_width)
    }

    /// Mean pooled waiting time in steps; `None` when there is none.
    pub fn mean(&self) -> Option<f64> {
        mean_size(&self.times)
    }
}

/// Waiting times between avalanches larger than the threshold given by `rule`, computed
/// in each run separately (never across run boundaries) and pooled; the comparison is
/// made on the pooled times `>= x_min` (1 compares the whole distribution, since a
/// waiting time is at least one step).
pub fn analyse_waiting_times(
    runs: &[Vec<u32>],
    rule: ThresholdRule,
    x_min: u32,
) -> WaitingAnalysis {
    let all: Vec<u32> = runs.iter().flatten().copied().collect();
    let ensemble_mean = mean_size(&all);
    let run_thresholds: Vec<Option<f64>> = runs
        .iter()
        .map(|r| match rule {
            ThresholdRule::RunMean => mean_size(r),
            ThresholdRule::EnsembleMean => ensemble_mean,
            ThresholdRule::Fixed(t) => Some(t),
        })
        .collect();
    let times: Vec<u32> = runs
        .iter()
        .zip(&run_thresholds)
        .filter_map(|(r, t)| t.map(|t| waiting_times(r, t)))
        .flatten()
        .collect();
    WaitingAnalysis {
        threshold: rule,
        run_thresholds,
        count: times.len(),
        comparison: compare_exponential_power_law(&times, x_min.max(1)),
        times,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::powerlaw::Preferred;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    #[test]
    fn waiting_times_of_a_hand_built_series() {
        assert_eq!(waiting_times(&[0, 60, 0, 0, 70, 10, 55], 50.0), vec![3, 2]);
        // Strictly larger: 50 itself is not an event.
        assert_eq!(waiting_times(&[51, 50, 51], 50.0), vec![2]);
        assert!(waiting_times(&[60], 50.0).is_empty());
        assert!(waiting_times(&[], 50.0).is_empty());
    }

    #[test]
    fn mean_size_of_series() {
        assert_eq!(mean_size(&[1, 2, 3, 6]), Some(3.0));
        assert_eq!(mean_size(&[]), None);
    }

    #[test]
    fn ensemble_pools_per_run_never_across_boundaries() {
        let runs = vec![vec![0, 60, 0, 0, 70], vec![80, 0, 90], vec![]];
        let a = analyse_waiting_times(&runs, ThresholdRule::Fixed(50.0), 1);
        // Across the boundary (70 then 80) would add a time of 1.
        assert_eq!(a.times, vec![3, 2]);
        assert_eq!(a.count, 2);
        assert_eq!(a.run_thresholds, vec![Some(50.0); 3]);

        // Run means: 26 and 56.67; the first run's events are 60 and 70, the second's 80
        // and 90. Ensemble mean 300 / 8 = 37.5 gives the same events here.
        let r = analyse_waiting_times(&runs, ThresholdRule::RunMean, 1);
        assert_eq!(r.times, vec![3, 2]);
        assert_eq!(r.run_thresholds[0], Some(26.0));
        assert_eq!(r.run_thresholds[2], None);
        let e = analyse_waiting_times(&runs, ThresholdRule::EnsembleMean, 1);
        assert_eq!(e.run_thresholds[1], Some(37.5));
        assert!(e.comparison.is_some());

        let empty = analyse_waiting_times(&[], ThresholdRule::RunMean, 1);
        assert_eq!(empty.count, 0);
        assert!(empty.comparison.is_none());
        assert!(empty.pdf(1.0).is_empty());
    }

    #[test]
    fn independent_avalanches_give_exponential_waiting_times() {
        // Each step has a large avalanche with probability 0.2, independently: the waiting
        // times are geometric, so the comparison must prefer the exponential.
        let mut rng = StdRng::seed_from_u64(11);
        let runs: Vec<Vec<u32>> = (0..40)
            .map(|_| {
                (0..160)
                    .map(|_| if rng.random::<f64>() < 0.2 { 100 } else { 5 })
                    .collect()
            })
            .collect();
        let a = analyse_waiting_times(&runs, ThresholdRule::Fixed(ARCH_WAITING_THRESHOLD), 1);
        assert!(a.count > 1000);
        let c = a.comparison.unwrap();
        assert_eq!(c.preferred, Preferred::Exponential, "{c:?}");
        assert!(c.p_value < 0.01);
        assert!((a.mean().unwrap() - 5.0).abs() < 0.5);
        let total: f64 = a.pdf(1.0).iter().map(|p| p.density).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
}
