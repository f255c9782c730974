//! Waiting times between avalanches larger than a threshold (SPEC.md, "What is
//! measured", 4): the number of steps between consecutive avalanches with
//! `N_A > threshold`. The threshold is the mean `<N_A>` of the run (or of the ensemble)
//! for the avalanche statistics, and 50 for the comparison with arch collapses.

use crate::analysis::avalanches::comparison::{
    compare_exponential_power_law, compare_windowed_exponential_power_law,
};
use crate::analysis::avalanches::comparison::{Comparison, WindowedWaits};
use crate::analysis::avalanches::sizes::{linear_binned_pdf, PdfPoint};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// Fewest waiting times on which the exponential and power-law forms are compared.
pub const MIN_WAITING_TIMES: usize = 10;
/// Default significance level of the comparison of waiting-time forms: a verdict is
/// `exponential` or `power_law` only when Vuong's p-value is below it (Clauset, Shalizi &
/// Newman 2009 use 0.1), else `undetermined`.
pub const SIGNIFICANCE_LEVEL: f64 = 0.1;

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

/// The waits of one run's series as a window of known length sees them: the complete
/// waits ([`waiting_times`]) and, after the last event, the censored one (the next event
/// would come at or after the run's end).
pub fn windowed_waits(avalanche_sizes: &[u32], threshold: f64) -> WindowedWaits {
    let complete = waiting_times(avalanche_sizes, threshold);
    let last = avalanche_sizes
        .iter()
        .rposition(|&n| f64::from(n) > threshold);
    WindowedWaits {
        complete,
        at_least: last
            .map(|i| vec![(avalanche_sizes.len() - i) as u32])
            .unwrap_or_default(),
    }
}

/// Permutations behind each p-value of [`Clustering`].
pub const CLUSTERING_PERMUTATIONS: usize = 2000;
/// Blocks of a run within which the second null model of [`Clustering`] shuffles: the
/// quarters of the withdrawal, over which the rate of large avalanches is measured.
pub const RATE_BLOCKS: usize = 4;
/// Seed of the permutations (fixed: the same data give the same p-values).
const CLUSTERING_SEED: u64 = 0x57a7;

/// Whether large avalanches follow one another more often than chance, a measure that
/// assumes no distribution of waits: the share of events whose next step is an event too,
/// against the same events in a random order within each run (which keeps each run's
/// count, so a run with more events weighs no more than it did), and within each quarter
/// of each run (which also keeps the rate along the withdrawal). Clustering beyond the
/// first null but not the second is a rate that changes along the run; beyond both, the
/// events themselves come in bursts (aftershocks, or a flow counted step after step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Clustering {
    /// Events counted (steps above the threshold), over all runs.
    pub events: usize,
    /// Share of all steps that are events.
    pub rate: f64,
    /// Share of events (but a run's last step) whose next step is an event.
    pub followed: f64,
    /// The same share expected with each run's events in a random order (mean over the
    /// permutations).
    pub followed_shuffled_in_runs: f64,
    /// One-sided p-value of `followed` against the order shuffled within runs.
    pub p_in_runs: f64,
    /// The same share expected with the events shuffled within each quarter of each run.
    pub followed_shuffled_in_quarters: f64,
    /// One-sided p-value of `followed` against the order shuffled within quarters.
    pub p_in_quarters: f64,
}

/// [`Clustering`] of the events `N_A > threshold` of each run (its own threshold; `None`
/// leaves the run out); `None` when no run has two events.
pub fn clustering(runs: &[Vec<u32>], thresholds: &[Option<f64>]) -> Option<Clustering> {
    let series: Vec<Vec<bool>> = runs
        .iter()
        .zip(thresholds)
        .filter_map(|(r, t)| t.map(|t| r.iter().map(|&n| f64::from(n) > t).collect()))
        .collect();
    // Pairs (t, t + 1) both events, and events with a next step in their run.
    let pairs = |s: &[Vec<bool>]| -> usize {
        s.iter()
            .map(|r| r.windows(2).filter(|w| w[0] && w[1]).count())
            .sum()
    };
    let events: usize = series
        .iter()
        .map(|r| r.iter().filter(|&&e| e).count())
        .sum();
    let steps: usize = series.iter().map(Vec::len).sum();
    // A run's last step has no next one: whether it is an event does not move under
    // shuffling within the run, but it does within quarters, so the denominator is taken
    // from each arrangement.
    let with_next = |s: &[Vec<bool>]| -> usize {
        s.iter()
            .map(|r| {
                r.iter()
                    .take(r.len().saturating_sub(1))
                    .filter(|&&e| e)
                    .count()
            })
            .sum()
    };
    if series.iter().all(|r| r.iter().filter(|&&e| e).count() < 2) {
        return None;
    }
    let share = |s: &[Vec<bool>]| pairs(s) as f64 / with_next(s).max(1) as f64;
    let observed = share(&series);
    let mut rng = StdRng::seed_from_u64(CLUSTERING_SEED);
    let mut null = |blocks: usize| -> (f64, f64) {
        let mut shuffled = series.clone();
        let (mut sum, mut above) = (0.0, 0usize);
        for _ in 0..CLUSTERING_PERMUTATIONS {
            for r in &mut shuffled {
                let len = r.len();
                for b in 0..blocks {
                    let (lo, hi) = (b * len / blocks, (b + 1) * len / blocks);
                    r[lo..hi].shuffle(&mut rng);
                }
            }
            let v = share(&shuffled);
            sum += v;
            if v >= observed - 1e-12 {
                above += 1;
            }
        }
        (
            sum / CLUSTERING_PERMUTATIONS as f64,
            (above + 1) as f64 / (CLUSTERING_PERMUTATIONS + 1) as f64,
        )
    };
    let (in_runs, p_in_runs) = null(1);
    let (in_quarters, p_in_quarters) = null(RATE_BLOCKS);
    Some(Clustering {
        events,
        rate: events as f64 / steps.max(1) as f64,
        followed: observed,
        followed_shuffled_in_runs: in_runs,
        p_in_runs,
        followed_shuffled_in_quarters: in_quarters,
        p_in_quarters,
    })
}

/// The share of steps with `N_A > threshold` in each quarter of the withdrawal: the mean
/// over runs and its standard error (NaN with fewer than two runs).
pub fn rate_by_quarter(runs: &[Vec<u32>], thresholds: &[Option<f64>]) -> Vec<(f64, f64)> {
    let shares: Vec<[f64; RATE_BLOCKS]> = runs
        .iter()
        .zip(thresholds)
        .filter(|(r, _)| r.len() >= RATE_BLOCKS)
        .filter_map(|(r, t)| {
            t.map(|t| {
                std::array::from_fn(|b| {
                    let (lo, hi) = (b * r.len() / RATE_BLOCKS, (b + 1) * r.len() / RATE_BLOCKS);
                    r[lo..hi].iter().filter(|&&n| f64::from(n) > t).count() as f64
                        / (hi - lo) as f64
                })
            })
        })
        .collect();
    (0..RATE_BLOCKS)
        .map(|b| {
            let v: Vec<f64> = shares.iter().map(|s| s[b]).collect();
            crate::analysis::resample::mean_and_standard_error(&v)
        })
        .collect()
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
    /// The waits as each run's window saw them, complete and censored.
    pub windowed: WindowedWaits,
    /// Discrete power law against geometric law, fitted to the waits with each run's end
    /// censoring the last ([`compare_windowed_exponential_power_law`]); `None` when there
    /// are too few distinct times to fit both.
    pub comparison: Option<Comparison>,
    /// The same comparison on the complete waits alone, blind to the window, on the times
    /// `>= x_min` ([`compare_exponential_power_law`]): what long waits cut by the run's end
    /// do to a verdict.
    pub uncensored: Option<Comparison>,
    /// Whether the events cluster in time beyond chance and beyond a changing rate.
    pub clustering: Option<Clustering>,
    /// The share of steps above the threshold in each quarter of the withdrawal, mean over
    /// runs with its error.
    pub rate_by_quarter: Vec<(f64, f64)>,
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
    let mut windowed = WindowedWaits::default();
    for (r, t) in runs.iter().zip(&run_thresholds) {
        if let Some(t) = t {
            let w = windowed_waits(r, *t);
            windowed.complete.extend(w.complete);
            windowed.at_least.extend(w.at_least);
        }
    }
    // The pooled times are the complete waits, run after run.
    let times = windowed.complete.clone();
    WaitingAnalysis {
        threshold: rule,
        count: times.len(),
        comparison: compare_windowed_exponential_power_law(&windowed),
        uncensored: compare_exponential_power_law(&times, x_min.max(1)),
        clustering: clustering(runs, &run_thresholds),
        rate_by_quarter: rate_by_quarter(runs, &run_thresholds),
        run_thresholds,
        windowed,
        times,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::avalanches::comparison::Preferred;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Runs of `runs` x `steps` steps cut from one long series of events (`true`: a large
    /// avalanche), drawn by `next_is_event(step, previous_was_event)` after a burn-in, as
    /// avalanche sizes (100 for an event, 5 otherwise).
    fn cut_series(
        runs: usize,
        steps: usize,
        mut event: impl FnMut(usize) -> bool,
    ) -> Vec<Vec<u32>> {
        (0..runs)
            .map(|_| (0..steps).map(|k| if event(k) { 100 } else { 5 }).collect())
            .collect()
    }

    /// A draw of the zeta law `P(W = w) = w^-alpha / zeta(alpha)` (Devroye's rejection
    /// method).
    fn zeta_draw(rng: &mut StdRng, alpha: f64) -> usize {
        let b = 2f64.powf(alpha - 1.0);
        loop {
            let u: f64 = 1.0 - rng.random::<f64>();
            let v: f64 = rng.random();
            let x = u.powf(-1.0 / (alpha - 1.0)).floor();
            let t = (1.0 + 1.0 / x).powf(alpha - 1.0);
            if x < 1e12 && v * x * (t - 1.0) / (b - 1.0) <= t / b {
                return x as usize;
            }
        }
    }

    /// Runs of a renewal process whose waits follow the zeta law of exponent `alpha`, each
    /// begun `steps` steps before the run's window (so that the window opens in the middle
    /// of the process, not at an event): bursts of short waits between long silences.
    fn bursty(rng: &mut StdRng, alpha: f64, runs: usize, steps: usize) -> Vec<Vec<u32>> {
        (0..runs)
            .map(|_| {
                let mut sizes = vec![5; steps];
                let mut t = 0usize;
                while t < 2 * steps {
                    if t >= steps {
                        sizes[t - steps] = 100;
                    }
                    t += zeta_draw(rng, alpha);
                }
                sizes
            })
            .collect()
    }

    fn windowed_comparison(runs: &[Vec<u32>]) -> (Comparison, Option<Comparison>) {
        let a = analyse_waiting_times(runs, ThresholdRule::Fixed(ARCH_WAITING_THRESHOLD), 1);
        (a.comparison.expect("fitted"), a.uncensored)
    }

    #[test]
    fn a_bernoulli_process_in_160_step_runs_is_exponential_and_unclustered() {
        let mut rng = StdRng::seed_from_u64(3);
        let runs = cut_series(40, 160, |_| rng.random::<f64>() < 0.1);
        let (c, _) = windowed_comparison(&runs);
        assert_eq!(c.preferred, Preferred::Exponential, "{c:?}");
        assert!(c.p_value < 0.01, "{c:?}");
        // q = 0.1: lambda = -ln 0.9 = 0.105.
        assert!((c.exponential_lambda - 0.105).abs() < 0.012, "{c:?}");
        let thresholds = vec![Some(50.0); runs.len()];
        let k = clustering(&runs, &thresholds).unwrap();
        assert!(k.p_in_runs > 0.01 && k.p_in_quarters > 0.01, "{k:?}");
        assert!((k.followed - 0.1).abs() < 0.03, "{k:?}");
        for (share, error) in rate_by_quarter(&runs, &thresholds) {
            assert!(
                (share - 0.1).abs() < 3.0 * error + 0.005,
                "{share} ± {error}"
            );
        }
    }

    #[test]
    fn a_bursty_process_in_160_step_runs_is_a_power_law_with_its_exponent() {
        let mut rng = StdRng::seed_from_u64(5);
        let runs = bursty(&mut rng, 1.8, 40, 160);
        let (c, uncensored) = windowed_comparison(&runs);
        assert_eq!(c.preferred, Preferred::PowerLaw, "{c:?}");
        assert!(c.p_value < 0.1, "{c:?}");
        assert!((c.power_law_alpha - 1.8).abs() < 0.15, "{c:?}");
        // Blind to the window, the long waits the runs cut are lost and the law looks
        // steeper than it is.
        let u = uncensored.unwrap();
        assert!(u.power_law_alpha > c.power_law_alpha, "{u:?} against {c:?}");
    }

    #[test]
    fn a_rate_rising_along_the_run_clusters_against_the_run_but_not_its_quarters() {
        // Independent events whose probability rises from 0.03 to 0.33 along the run, as
        // the share of steps above <N_A> rises along the withdrawal.
        let mut rng = StdRng::seed_from_u64(9);
        let runs = cut_series(40, 160, |k| {
            rng.random::<f64>() < 0.03 + 0.3 * k as f64 / 160.0
        });
        let thresholds = vec![Some(50.0); runs.len()];
        let k = clustering(&runs, &thresholds).unwrap();
        assert!(k.p_in_runs < 0.01, "{k:?}");
        assert!(k.p_in_quarters > 0.05, "{k:?}");
        let rate = rate_by_quarter(&runs, &thresholds);
        assert!(rate[3].0 > 3.0 * rate[0].0, "{rate:?}");
    }

    #[test]
    fn aftershocks_cluster_against_both_orders() {
        // Events at a steady rate of 0.05, each followed by another with probability 0.5.
        let mut rng = StdRng::seed_from_u64(13);
        let mut previous = false;
        let runs = cut_series(40, 160, |k| {
            let p = if previous && k > 0 { 0.5 } else { 0.05 };
            previous = rng.random::<f64>() < p;
            previous
        });
        let thresholds = vec![Some(50.0); runs.len()];
        let k = clustering(&runs, &thresholds).unwrap();
        assert!(k.followed > 0.3, "{k:?}");
        assert!(k.p_in_runs < 0.01 && k.p_in_quarters < 0.01, "{k:?}");
        // The same seeds give the same p-values, bit for bit.
        assert_eq!(clustering(&runs, &thresholds).unwrap(), k);
    }

    #[test]
    fn windowed_waits_of_a_hand_built_series() {
        // Events at steps 1, 4 and 5 of 8: waits 3 and 1, then at least 3 after step 5.
        let w = windowed_waits(&[0, 60, 0, 0, 70, 80, 0, 0], 50.0);
        assert_eq!(w.complete, vec![3, 1]);
        assert_eq!(w.at_least, vec![3]);
        assert_eq!(windowed_waits(&[0, 0], 50.0), WindowedWaits::default());
    }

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
