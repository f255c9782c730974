//! Where a measured quantity changes along a swept parameter: the best step between two
//! plateaus, for locating the critical intruder width at which the avalanche exponent jumps.
//!
//! Model: the quantity is `below` for every swept value under the change point and `above`
//! over it. For each way of splitting the sorted points into a lower and an upper group (at
//! least [`MIN_SIDE`] points each), the plateaus are the inverse-variance weighted means of
//! the groups and the split is scored by its chi-square; the best split puts the change
//! point halfway between its two neighbouring swept values. Its uncertainty comes from a
//! parametric bootstrap: every point is redrawn from a normal distribution of its value and
//! error and the step refitted; the 16th and 84th percentiles of the refitted change points
//! bound the one-sigma interval. The chi-square of a single plateau (no change) is reported
//! beside the step's, so that a change the data do not support can be told from one they do.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Fewest points on either side of a change point.
pub const MIN_SIDE: usize = 2;

/// The fitted step of a quantity along a swept parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepChange {
    /// The change point: halfway between the last swept value of the lower plateau and the
    /// first of the upper one.
    pub location: f64,
    /// 16th percentile of the bootstrapped change points.
    pub location_low: f64,
    /// 84th percentile of the bootstrapped change points.
    pub location_high: f64,
    /// The plateau below the change point, and its error.
    pub below: (f64, f64),
    /// The plateau above the change point, and its error.
    pub above: (f64, f64),
    /// Chi-square of the step.
    pub chi2_step: f64,
    /// Chi-square of one plateau over all points (no change).
    pub chi2_flat: f64,
    /// Points used (finite value, positive finite error).
    pub points: usize,
}

/// Weighted mean, its error and the chi-square about it.
fn plateau(points: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let w: f64 = points.iter().map(|p| 1.0 / (p.2 * p.2)).sum();
    let mean = points.iter().map(|p| p.1 / (p.2 * p.2)).sum::<f64>() / w;
    let chi2 = points
        .iter()
        .map(|p| ((p.1 - mean) / p.2).powi(2))
        .sum::<f64>();
    (mean, w.sqrt().recip(), chi2)
}

/// Best split of sorted points: (index of the first upper point, chi-square).
fn best_split(points: &[(f64, f64, f64)]) -> Option<(usize, f64)> {
    (MIN_SIDE..=points.len().checked_sub(MIN_SIDE)?)
        .map(|k| (k, plateau(&points[..k]).2 + plateau(&points[k..]).2))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Fits the step to `(swept value, quantity, error)` points, with `resamples` bootstrap
/// refits drawn from `seed`. Points without a finite value and a positive finite error are
/// left out; `None` with fewer than `2 * MIN_SIDE` points left.
pub fn fit_step(points: &[(f64, f64, f64)], resamples: usize, seed: u64) -> Option<StepChange> {
    let mut pts: Vec<(f64, f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite() && p.2 > 0.0)
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (k, chi2_step) = best_split(&pts)?;
    let at = |k: usize| (pts[k - 1].0 + pts[k].0) / 2.0;
    let below = plateau(&pts[..k]);
    let above = plateau(&pts[k..]);
    let mut rng = StdRng::seed_from_u64(seed);
    let mut locations: Vec<f64> = (0..resamples)
        .filter_map(|_| {
            let drawn: Vec<(f64, f64, f64)> = pts
                .iter()
                .map(|p| (p.0, p.1 + p.2 * standard_normal(&mut rng), p.2))
                .collect();
            best_split(&drawn).map(|(k, _)| at(k))
        })
        .collect();
    locations.sort_by(f64::total_cmp);
    let percentile = |q: f64| {
        if locations.is_empty() {
            f64::NAN
        } else {
            locations
                [((q * (locations.len() - 1) as f64).round() as usize).min(locations.len() - 1)]
        }
    };
    Some(StepChange {
        location: at(k),
        location_low: percentile(0.16),
        location_high: percentile(0.84),
        below: (below.0, below.1),
        above: (above.0, above.1),
        chi2_step,
        chi2_flat: plateau(&pts).2,
        points: pts.len(),
    })
}

/// A standard normal deviate (Box-Muller), from the seeded generator.
fn standard_normal(rng: &mut StdRng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stepped(noise: f64, seed: u64) -> Vec<(f64, f64, f64)> {
        let mut rng = StdRng::seed_from_u64(seed);
        (0..16)
            .map(|i| {
                let x = 2.5 + 0.5 * i as f64;
                let v = if x < 4.2 { 1.6 } else { 2.3 };
                (x, v + noise * standard_normal(&mut rng), noise.max(1e-3))
            })
            .collect()
    }

    #[test]
    fn a_clean_step_is_found_between_its_neighbouring_values() {
        let s = fit_step(&stepped(0.0, 1), 200, 7).unwrap();
        assert_eq!(s.location, 4.25);
        assert!((s.below.0 - 1.6).abs() < 1e-9 && (s.above.0 - 2.3).abs() < 1e-9);
        assert!(s.chi2_step < 1e-9 && s.chi2_flat > 100.0);
        assert_eq!((s.location_low, s.location_high), (4.25, 4.25));
    }

    #[test]
    fn a_noisy_step_is_located_within_its_interval() {
        let s = fit_step(&stepped(0.1, 3), 400, 7).unwrap();
        assert!(s.location_low <= 4.25 && 4.25 <= s.location_high, "{s:?}");
        assert!(s.location_high - s.location_low <= 1.5, "{s:?}");
        assert!(s.chi2_flat - s.chi2_step > 20.0, "{s:?}");
    }

    #[test]
    fn no_step_gives_a_wide_interval_and_no_chi_square_gain() {
        let mut rng = StdRng::seed_from_u64(5);
        let flat: Vec<_> = (0..16)
            .map(|i| (i as f64, 2.0 + 0.1 * standard_normal(&mut rng), 0.1))
            .collect();
        let s = fit_step(&flat, 400, 7).unwrap();
        assert!(s.location_high - s.location_low > 3.0, "{s:?}");
        assert!(s.chi2_flat - s.chi2_step < 15.0, "{s:?}");
    }

    #[test]
    fn too_few_or_unusable_points_give_none() {
        assert!(fit_step(&[(1.0, 1.0, 0.1), (2.0, 2.0, 0.1), (3.0, 2.0, 0.1)], 10, 1).is_none());
        let bad = [
            (1.0, f64::NAN, 0.1),
            (2.0, 1.0, 0.0),
            (3.0, 1.0, f64::NAN),
            (4.0, 1.0, 0.1),
        ];
        assert!(fit_step(&bad, 10, 1).is_none());
    }
}
