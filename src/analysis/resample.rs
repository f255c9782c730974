//! Uncertainties of ensemble quantities from resampling whole runs (a bootstrap over runs).
//!
//! The discs, avalanches and arches of one run are correlated: they share one packing. So
//! the error of anything fitted to an ensemble is measured by how much it changes from one
//! set of packings to another: the runs are drawn with replacement, as many as there are,
//! the quantity is computed again on the drawn runs, and its standard deviation over the
//! resamples is the error. With one run there is no such error (`None`).

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Seed of the resampling: the same runs give the same errors.
pub const SEED: u64 = 0x5EED_B007;

/// Standard deviation over `resamples` bootstrap resamples of the runs `0..n_runs` of the
/// quantity `statistic(drawn run indices)`. Resamples where the statistic is undefined
/// (`None` or non-finite) are left out. `None` with fewer than two runs, or fewer than two
/// defined resamples.
pub fn bootstrap_over_runs(
    n_runs: usize,
    resamples: usize,
    mut statistic: impl FnMut(&[usize]) -> Option<f64>,
) -> Option<f64> {
    let mut values = Vec::with_capacity(resamples);
    for_each_resample(n_runs, resamples, |drawn| {
        if let Some(v) = statistic(drawn).filter(|v| v.is_finite()) {
            values.push(v);
        }
    });
    standard_deviation(&values)
}

/// Calls `visit` with each of `resamples` seeded draws of `n_runs` runs with replacement
/// (the same draws as [`bootstrap_over_runs`]); nothing with fewer than two runs. For
/// several statistics computed on the same resamples.
pub fn for_each_resample(n_runs: usize, resamples: usize, mut visit: impl FnMut(&[usize])) {
    if n_runs < 2 {
        return;
    }
    let mut rng = StdRng::seed_from_u64(SEED);
    let mut drawn = vec![0usize; n_runs];
    for _ in 0..resamples {
        for d in drawn.iter_mut() {
            *d = rng.random_range(0..n_runs);
        }
        visit(&drawn);
    }
}

/// The mean of `values` (one per run) and its standard error over them, `sd / sqrt(n)`
/// (NaN for fewer than two values).
pub fn mean_and_standard_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let error = if values.len() >= 2 {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
    } else {
        f64::NAN
    };
    (mean, error)
}

/// Sample standard deviation (`n - 1`); `None` for fewer than two values.
pub fn standard_deviation(values: &[f64]) -> Option<f64> {
    if values.len() < 2 {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    Some((values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_of_a_mean_over_runs_is_its_standard_error() {
        // 40 runs with values 0..40: the bootstrap error of the mean approaches
        // sd / sqrt(n) = 11.69 / 6.32 = 1.85.
        let values: Vec<f64> = (0..40).map(f64::from).collect();
        let e = bootstrap_over_runs(40, 2000, |d| {
            Some(d.iter().map(|&i| values[i]).sum::<f64>() / d.len() as f64)
        })
        .unwrap();
        let expected = standard_deviation(&values).unwrap() / 40f64.sqrt();
        assert!((e - expected).abs() < 0.1 * expected, "{e} vs {expected}");
    }

    #[test]
    fn one_run_has_no_ensemble_error() {
        assert_eq!(bootstrap_over_runs(1, 100, |_| Some(1.0)), None);
        assert_eq!(bootstrap_over_runs(5, 100, |_| None), None);
        assert_eq!(bootstrap_over_runs(5, 100, |_| Some(2.0)), Some(0.0));
    }
}
