//! Power-law tails by maximum likelihood, with an objective lower cut-off, after
//! Clauset, Shalizi & Newman, "Power-law distributions in empirical data", SIAM Review
//! 51, 661 (2009). Their comparison with an exponential tail is [`super::comparison`].
//!
//! The tail `p(x) ~ x^-alpha` for `x >= x_min` is fitted by maximum likelihood at each
//! candidate `x_min` (the distinct data values that leave at least
//! [`PowerLawOptions::min_tail`] points in the tail), and the `x_min` kept is the one
//! whose fitted tail is closest to the data in the Kolmogorov-Smirnov distance between
//! the empirical and fitted tail CDFs. The uncertainty of `alpha` is the standard
//! deviation of `alpha` over a seeded nonparametric bootstrap: the full data set is
//! resampled with replacement and the whole procedure (choice of `x_min`, then fit) is
//! redone on each resample, so the error includes the uncertainty of `x_min`.
//!
//! Avalanche sizes and waiting times are integers, for which the continuous
//! approximation is biased at small `x_min`: use the discrete functions for them. The
//! discrete law is `p(x) = x^-alpha / zeta(alpha, x_min)` with the Hurwitz zeta function
//! as normalisation.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// Result of a power-law tail fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLawFit {
    /// Positive exponent of the tail, `p(x) ~ x^-alpha` for `x >= x_min`.
    pub alpha: f64,
    /// Standard error of `alpha`: standard deviation over the bootstrap resamples, or,
    /// when no bootstrap was asked for (or fewer than two resamples could be fitted), the
    /// asymptotic `(alpha - 1) / sqrt(n_tail)`.
    pub alpha_error: f64,
    /// Lower cut-off of the power-law tail, chosen by minimising `ks_distance`.
    pub x_min: f64,
    /// Number of data points `>= x_min` (the tail the fit used).
    pub n_tail: usize,
    /// Kolmogorov-Smirnov distance between the empirical tail CDF and the fitted one.
    pub ks_distance: f64,
}

/// Settings of [`fit_discrete_power_law`] and [`fit_continuous_power_law`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLawOptions {
    /// Smallest tail accepted for a candidate `x_min`: fewer points make `alpha` and the
    /// KS distance meaningless. Default 10.
    pub min_tail: usize,
    /// Number of bootstrap resamples for `alpha_error`. Default 200; 0 gives the
    /// asymptotic error instead.
    pub bootstrap: usize,
    /// Seed of the bootstrap's random generator: same data and seed, same error.
    pub seed: u64,
    /// A fixed lower cut-off of the tail of integer data, instead of the KS choice: to
    /// compare exponents over the same range of sizes (e.g. along a sweep). Default `None`.
    pub x_min: Option<u32>,
}

impl Default for PowerLawOptions {
    fn default() -> Self {
        Self {
            min_tail: 10,
            bootstrap: 200,
            seed: 0x5EED_A1FA,
            x_min: None,
        }
    }
}

// Search range of alpha. Below 1 the law is not normalisable; above 50 the tail is a
// single value for any data this project produces.
pub(crate) const ALPHA_LO: f64 = 1.0 + 1e-6;
pub(crate) const ALPHA_HI: f64 = 50.0;

/// Hurwitz zeta function `zeta(s, q) = sum_{k >= 0} (k + q)^-s`, for `s > 1`, `q > 0`
/// (NaN otherwise): the normalisation of the discrete power law starting at `q`.
///
/// Direct summation until `k + q >= 10 + s`, then the Euler-Maclaurin formula with
/// Bernoulli terms up to `B_14`; the relative error is below 1e-14 there.
pub fn hurwitz_zeta(s: f64, q: f64) -> f64 {
    if !(s > 1.0 && q > 0.0 && s.is_finite() && q.is_finite()) {
        return f64::NAN;
    }
    // Bernoulli numbers B_2j divided by (2j)!.
    const B_OVER_FACT: [f64; 7] = [
        1.0 / 6.0 / 2.0,
        -1.0 / 30.0 / 24.0,
        1.0 / 42.0 / 720.0,
        -1.0 / 30.0 / 40_320.0,
        5.0 / 66.0 / 3_628_800.0,
        -691.0 / 2730.0 / 479_001_600.0,
        7.0 / 6.0 / 87_178_291_200.0,
    ];
    let start = 10.0 + s;
    let mut sum = 0.0;
    let mut a = q;
    while a < start {
        sum += a.powf(-s);
        a += 1.0;
    }
    let a_s = a.powf(-s);
    sum += a_s * a / (s - 1.0) + 0.5 * a_s;
    let inv_a2 = 1.0 / (a * a);
    let mut poch = s; // s (s+1) ... (s+2j-2)
    let mut pow = a_s / a; // a^(-s-2j+1)
    for (j, c) in B_OVER_FACT.iter().enumerate() {
        sum += c * poch * pow;
        let m = 2.0 * (j as f64 + 1.0);
        poch *= (s + m - 1.0) * (s + m);
        pow *= inv_a2;
    }
    sum
}

/// Probability of the value `x` under the discrete power law `x^-alpha / zeta(alpha,
/// x_min)`, for `x >= x_min` (0 below it): the fitted tail to draw over a histogram,
/// after multiplying by the fraction of the data in the tail.
pub fn discrete_power_law_pmf(x: f64, alpha: f64, x_min: f64) -> f64 {
    if x < x_min {
        return 0.0;
    }
    x.powf(-alpha) / hurwitz_zeta(alpha, x_min)
}

/// Maximises a unimodal function on `[lo, hi]` by golden-section search.
pub(crate) fn golden_max(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_8;
    let mut c = hi - R * (hi - lo);
    let mut d = lo + R * (hi - lo);
    let (mut fc, mut fd) = (f(c), f(d));
    while hi - lo > 1e-9 * (1.0 + lo.abs()) {
        if fc >= fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - R * (hi - lo);
            fc = f(c);
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + R * (hi - lo);
            fd = f(d);
        }
    }
    0.5 * (lo + hi)
}

/// Discrete MLE of alpha for a tail of `n` points `>= x_min` whose logs sum to `sum_ln`.
/// The log-likelihood `-n ln zeta(alpha, x_min) - alpha sum_ln` is concave in alpha, so
/// the golden-section search finds its maximum.
fn discrete_alpha(n: f64, sum_ln: f64, x_min: f64) -> f64 {
    golden_max(
        |a| -n * hurwitz_zeta(a, x_min).ln() - a * sum_ln,
        ALPHA_LO,
        ALPHA_HI,
    )
}

/// Distinct values of the data with their multiplicities, ascending.
fn distinct_counts(sorted: &[u32]) -> Vec<(u32, usize)> {
    let mut out: Vec<(u32, usize)> = Vec::new();
    for &v in sorted {
        match out.last_mut() {
            Some((u, c)) if *u == v => *c += 1,
            _ => out.push((v, 1)),
        }
    }
    out
}

/// Maximum-likelihood exponent of the discrete power law fitted to the data `>= x_min`.
///
/// `None` when `x_min` is 0, or the tail has fewer than two distinct values (the MLE
/// would be infinite).
pub fn discrete_alpha_mle(data: &[u32], x_min: u32) -> Option<f64> {
    if x_min == 0 {
        return None;
    }
    let tail: Vec<u32> = data.iter().copied().filter(|&x| x >= x_min).collect();
    let first = *tail.first()?;
    if tail.iter().all(|&x| x == first) {
        return None;
    }
    let sum_ln: f64 = tail.iter().map(|&x| f64::from(x).ln()).sum();
    Some(discrete_alpha(tail.len() as f64, sum_ln, f64::from(x_min)))
}

/// Best `(alpha, x_min, n_tail, ks)` for sorted data, or `None` if no candidate.
fn discrete_select(
    sorted: &[u32],
    min_tail: usize,
    fixed_x_min: Option<u32>,
) -> Option<(f64, u32, usize, f64)> {
    let d = distinct_counts(sorted);
    let m = d.len();
    // Suffix counts and log sums, so each candidate's tail statistics cost O(1).
    let mut suffix_n = vec![0usize; m + 1];
    let mut suffix_ln = vec![0.0f64; m + 1];
    for j in (0..m).rev() {
        suffix_n[j] = suffix_n[j + 1] + d[j].1;
        suffix_ln[j] = suffix_ln[j + 1] + d[j].1 as f64 * f64::from(d[j].0).ln();
    }
    let mut best: Option<(f64, u32, usize, f64)> = None;
    // The last distinct value is never a candidate: a one-valued tail has no exponent.
    for j in 0..m.saturating_sub(1) {
        let (u, _) = d[j];
        let n_t = suffix_n[j];
        if u == 0 || n_t < min_tail.max(2) {
            continue;
        }
        // With a fixed cut-off the only candidate is the tail of the values at or above it.
        let u = match fixed_x_min {
            Some(x) if u < x || (j > 0 && d[j - 1].0 >= x) => continue,
            Some(x) => x.max(1),
            None => u,
        };
        let x_min = f64::from(u);
        let alpha = discrete_alpha(n_t as f64, suffix_ln[j], x_min);
        let z0 = hurwitz_zeta(alpha, x_min);
        // KS distance: the empirical CDF is constant between data values and the model
        // CDF increases, so the largest gap on the integers is at a data value or just
        // below the next one.
        let mut ks: f64 = 0.0;
        let mut cum = 0usize;
        for &(v, c) in &d[j..] {
            let vf = f64::from(v);
            let z_v = hurwitz_zeta(alpha, vf); // P(X >= v) * z0
            let f_below = 1.0 - z_v / z0; // model CDF at v - 1
            ks = ks.max((cum as f64 / n_t as f64 - f_below).abs());
            cum += c;
            let f_at = 1.0 - (z_v - vf.powf(-alpha)) / z0; // model CDF at v
            ks = ks.max((cum as f64 / n_t as f64 - f_at).abs());
        }
        if best.is_none_or(|b| ks < b.3) {
            best = Some((alpha, u, n_t, ks));
        }
    }
    best
}

/// Bootstrap standard deviation of `alpha` from `fit_one` on resamples of `data`.
fn bootstrap_error<T: Copy>(
    data: &[T],
    options: &PowerLawOptions,
    fit_one: impl Fn(&mut Vec<T>) -> Option<f64>,
) -> Option<f64> {
    let mut rng = StdRng::seed_from_u64(options.seed);
    let n = data.len();
    let mut alphas = Vec::with_capacity(options.bootstrap);
    let mut buf = Vec::with_capacity(n);
    for _ in 0..options.bootstrap {
        buf.clear();
        buf.extend((0..n).map(|_| data[rng.random_range(0..n)]));
        if let Some(a) = fit_one(&mut buf) {
            alphas.push(a);
        }
    }
    if alphas.len() < 2 {
        return None;
    }
    let k = alphas.len() as f64;
    let mean = alphas.iter().sum::<f64>() / k;
    let var = alphas.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (k - 1.0);
    Some(var.sqrt())
}

/// Power-law tail of integer data (avalanche sizes, waiting times): discrete MLE of
/// `alpha`, `x_min` by the minimum KS distance over the distinct data values, bootstrap
/// error (see the module documentation).
///
/// Zeros are kept in the data (they count in the bootstrap resampling) but never lie in
/// a tail, since `x_min >= 1`. `None` when no candidate `x_min` leaves at least
/// `options.min_tail` points with two distinct values.
pub fn fit_discrete_power_law(data: &[u32], options: &PowerLawOptions) -> Option<PowerLawFit> {
    let mut sorted = data.to_vec();
    sorted.sort_unstable();
    let (alpha, x_min, n_tail, ks) = discrete_select(&sorted, options.min_tail, options.x_min)?;
    let alpha_error = bootstrap_error(data, options, |buf| {
        buf.sort_unstable();
        discrete_select(buf, options.min_tail, options.x_min).map(|r| r.0)
    })
    .unwrap_or((alpha - 1.0) / (n_tail as f64).sqrt());
    Some(PowerLawFit {
        alpha,
        alpha_error,
        x_min: f64::from(x_min),
        n_tail,
        ks_distance: ks,
    })
}

/// Maximum-likelihood exponent of the continuous power law fitted to the data `>=
/// x_min`: `alpha = 1 + n / sum ln(x / x_min)`. `None` when `x_min` is not positive or
/// the tail has no point above `x_min`.
pub fn continuous_alpha_mle(data: &[f64], x_min: f64) -> Option<f64> {
    if !(x_min > 0.0 && x_min.is_finite()) {
        return None;
    }
    let (n, s) = data
        .iter()
        .filter(|x| x.is_finite() && **x >= x_min)
        .fold((0usize, 0.0), |(n, s), &x| (n + 1, s + (x / x_min).ln()));
    (s > 0.0).then(|| 1.0 + n as f64 / s)
}

/// Best `(alpha, x_min, n_tail, ks)` for sorted finite data.
fn continuous_select(sorted: &[f64], min_tail: usize) -> Option<(f64, f64, usize, f64)> {
    let mut d: Vec<(f64, usize)> = Vec::new();
    for &v in sorted {
        match d.last_mut() {
            Some((u, c)) if *u == v => *c += 1,
            _ => d.push((v, 1)),
        }
    }
    let m = d.len();
    let mut suffix_n = vec![0usize; m + 1];
    let mut suffix_ln = vec![0.0f64; m + 1];
    for j in (0..m).rev() {
        suffix_n[j] = suffix_n[j + 1] + d[j].1;
        suffix_ln[j] = suffix_ln[j + 1] + d[j].1 as f64 * d[j].0.ln();
    }
    let mut best: Option<(f64, f64, usize, f64)> = None;
    for j in 0..m.saturating_sub(1) {
        let (u, _) = d[j];
        let n_t = suffix_n[j];
        if u <= 0.0 || n_t < min_tail.max(2) {
            continue;
        }
        let s = suffix_ln[j] - n_t as f64 * u.ln();
        if s <= 0.0 {
            continue;
        }
        let alpha = 1.0 + n_t as f64 / s;
        let mut ks: f64 = 0.0;
        let mut cum = 0usize;
        for &(v, c) in &d[j..] {
            let f = 1.0 - (v / u).powf(1.0 - alpha);
            ks = ks.max((cum as f64 / n_t as f64 - f).abs());
            cum += c;
            ks = ks.max((cum as f64 / n_t as f64 - f).abs());
        }
        if best.is_none_or(|b| ks < b.3) {
            best = Some((alpha, u, n_t, ks));
        }
    }
    best
}

/// Power-law tail of continuous data: `alpha = 1 + n / sum ln(x / x_min)`, `x_min` by
/// the minimum KS distance over the distinct data values, bootstrap error. Non-finite
/// and non-positive values are left out of the candidates (they can never be in a
/// tail) but kept in the resampling. `None` when no candidate qualifies.
pub fn fit_continuous_power_law(data: &[f64], options: &PowerLawOptions) -> Option<PowerLawFit> {
    let finite: Vec<f64> = data.iter().copied().filter(|x| x.is_finite()).collect();
    let mut sorted = finite.clone();
    sorted.sort_unstable_by(f64::total_cmp);
    let (alpha, x_min, n_tail, ks) = continuous_select(&sorted, options.min_tail)?;
    let alpha_error = bootstrap_error(&finite, options, |buf| {
        buf.sort_unstable_by(f64::total_cmp);
        continuous_select(buf, options.min_tail).map(|r| r.0)
    })
    .unwrap_or((alpha - 1.0) / (n_tail as f64).sqrt());
    Some(PowerLawFit {
        alpha,
        alpha_error,
        x_min,
        n_tail,
        ks_distance: ks,
    })
}

/// The least-squares slope of a log-binned density over a tail: the straight line
/// `log10 p = a - s log10 x` fitted by ordinary least squares to the bins whose centre is
/// at or above `x_min` (density positive), returned as the exponent `s` (positive for a
/// decreasing tail) and its standard error from the residuals. This is the exponent most
/// papers in the field quote; it is biased by the binning and the bin counts, so the
/// maximum-likelihood exponent remains the headline number. `None` with fewer than three
/// bins in the tail.
pub fn least_squares_tail_slope(
    pdf: &[crate::analysis::avalanches::sizes::PdfPoint],
    x_min: f64,
) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = pdf
        .iter()
        .filter(|p| p.x >= x_min && p.density > 0.0 && p.x > 0.0)
        .map(|p| (p.x.log10(), p.density.log10()))
        .collect();
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let rss: f64 = pts
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let error = (rss / (nf - 2.0) / sxx).sqrt();
    Some((-slope, error))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::analysis::avalanches::comparison::{
        compare_exponential_power_law, compare_exponential_power_law_continuous,
        fit_discrete_exponential,
    };

    /// Exact inverse-CDF draw from the discrete power law `x^-alpha / zeta(alpha, x_min)`:
    /// the largest `x` with `P(X >= x) >= r`, found by doubling then bisection.
    pub(crate) fn draw_discrete_power_law(rng: &mut StdRng, alpha: f64, x_min: u32) -> u32 {
        let r: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
        let z0 = hurwitz_zeta(alpha, f64::from(x_min));
        let ccdf = |x: u64| hurwitz_zeta(alpha, x as f64) / z0;
        let mut lo = u64::from(x_min);
        let mut hi = lo * 2;
        while ccdf(hi) >= r {
            lo = hi;
            hi *= 2;
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if ccdf(mid) >= r {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo.min(u64::from(u32::MAX)) as u32
    }

    /// Power-law tail above `x_min` plus a flat head on `1..x_min`, a form below the
    /// cut-off that the KS selection must reject.
    fn mixed_sample(alpha: f64, x_min: u32, n_tail: usize, n_head: usize, seed: u64) -> Vec<u32> {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut v: Vec<u32> = draws(&mut rng, n_tail, |r| {
            draw_discrete_power_law(r, alpha, x_min)
        });
        v.extend((0..n_head).map(|_| rng.random_range(1..x_min)));
        v
    }

    /// `n` numbers, each drawn by `draw` from `rng`.
    pub(crate) fn draws<T>(
        rng: &mut StdRng,
        n: usize,
        mut draw: impl FnMut(&mut StdRng) -> T,
    ) -> Vec<T> {
        (0..n).map(|_| draw(rng)).collect()
    }

    pub(crate) fn draw_geometric(rng: &mut StdRng, lambda: f64, x_min: u32) -> u32 {
        let u: f64 = 1.0 - rng.random::<f64>();
        x_min + (u.ln() / -lambda).floor() as u32
    }

    #[test]
    fn hurwitz_zeta_known_values() {
        let pi2_6 = std::f64::consts::PI.powi(2) / 6.0;
        assert!((hurwitz_zeta(2.0, 1.0) - pi2_6).abs() < 1e-13);
        assert!((hurwitz_zeta(3.0, 1.0) - 1.202_056_903_159_594_3).abs() < 1e-13);
        assert!((hurwitz_zeta(1.5, 1.0) - 2.612_375_348_685_488).abs() < 1e-12);
        // zeta(2, 3) = pi^2/6 - 1 - 1/4.
        assert!((hurwitz_zeta(2.0, 3.0) - (pi2_6 - 1.25)).abs() < 1e-13);
        assert!(hurwitz_zeta(1.0, 1.0).is_nan());
        assert!(hurwitz_zeta(2.0, 0.0).is_nan());
    }

    #[test]
    fn a_fixed_cut_off_fits_the_tail_from_there() {
        let data = mixed_sample(2.2, 10, 3000, 1000, 11);
        let fixed = |x| PowerLawOptions {
            bootstrap: 50,
            x_min: Some(x),
            ..Default::default()
        };
        let at_12 = fit_discrete_power_law(&data, &fixed(12)).expect("fit");
        assert_eq!(at_12.x_min, 12.0);
        assert_eq!(at_12.n_tail, data.iter().filter(|&&v| v >= 12).count());
        assert!(
            (at_12.alpha - 2.2).abs() < 3.0 * at_12.alpha_error,
            "{at_12:?}"
        );
        // Below the power-law range the exponent is biased: the fixed cut-off is honoured.
        let at_1 = fit_discrete_power_law(&data, &fixed(1)).expect("fit");
        assert_eq!(at_1.x_min, 1.0);
        assert!((at_1.alpha - 2.2).abs() > 0.1, "{at_1:?}");
        assert!(fit_discrete_power_law(&data, &fixed(u32::MAX)).is_none());
    }

    fn check_recovery(alpha: f64, seed: u64) {
        let data = mixed_sample(alpha, 10, 2000, 1000, seed);
        let opts = PowerLawOptions {
            bootstrap: 100,
            ..Default::default()
        };
        let fit = fit_discrete_power_law(&data, &opts).expect("fit");
        assert!(fit.alpha_error > 0.0 && fit.alpha_error < 0.3, "{fit:?}");
        assert!(
            (fit.alpha - alpha).abs() < 3.0 * fit.alpha_error,
            "alpha {alpha}: {fit:?}"
        );
        assert!((7.0..=16.0).contains(&fit.x_min), "x_min: {fit:?}");
        assert!(fit.ks_distance > 0.0 && fit.ks_distance < 0.05, "{fit:?}");
        // Same seed, same answer.
        assert_eq!(fit_discrete_power_law(&data, &opts), Some(fit));
    }

    #[test]
    fn discrete_fit_recovers_alpha_2_5() {
        check_recovery(2.5, 1);
    }

    #[test]
    fn discrete_fit_recovers_alpha_1_5() {
        check_recovery(1.5, 2);
    }

    #[test]
    fn discrete_mle_at_true_x_min_is_accurate() {
        let mut rng = StdRng::seed_from_u64(3);
        let data: Vec<u32> = draws(&mut rng, 5000, |r| draw_discrete_power_law(r, 2.2, 1));
        let a = discrete_alpha_mle(&data, 1).unwrap();
        // Asymptotic error ~ (alpha - 1) / sqrt(n) = 0.017.
        assert!((a - 2.2).abs() < 0.05, "alpha = {a}");
        assert!(discrete_alpha_mle(&data, 0).is_none());
        assert!(discrete_alpha_mle(&[5, 5, 5], 1).is_none());
    }

    #[test]
    fn continuous_fit_recovers_alpha() {
        let mut rng = StdRng::seed_from_u64(4);
        let mut data: Vec<f64> = (0..3000)
            .map(|_| 5.0 * (1.0 - rng.random::<f64>()).powf(-1.0 / 1.8))
            .collect();
        data.extend((0..1000).map(|_| 5.0 * rng.random::<f64>()));
        let fit = fit_continuous_power_law(
            &data,
            &PowerLawOptions {
                bootstrap: 50,
                ..Default::default()
            },
        )
        .unwrap();
        assert!((fit.alpha - 2.8).abs() < 3.0 * fit.alpha_error, "{fit:?}");
        assert!((4.0..=7.0).contains(&fit.x_min), "{fit:?}");
    }

    #[test]
    fn empty_and_degenerate_data_give_none() {
        let o = PowerLawOptions::default();
        assert!(fit_discrete_power_law(&[], &o).is_none());
        assert!(fit_discrete_power_law(&[0, 0, 0], &o).is_none());
        assert!(fit_discrete_power_law(&[3; 50], &o).is_none());
        assert!(fit_continuous_power_law(&[], &o).is_none());
        assert!(fit_continuous_power_law(&[f64::NAN; 20], &o).is_none());
        assert!(fit_discrete_exponential(&[], 1).is_none());
        assert!(fit_discrete_exponential(&[2, 2], 2).is_none());
        assert!(compare_exponential_power_law(&[], 1).is_none());
        assert!(compare_exponential_power_law_continuous(&[1.0], 1.0).is_none());
    }

    #[test]
    fn least_squares_slope_of_an_exact_power_law_density() {
        use crate::analysis::avalanches::sizes::PdfPoint;
        let pdf: Vec<PdfPoint> = (0..12)
            .map(|j| {
                let x = 10f64.powf(j as f64 / 5.0);
                PdfPoint {
                    x,
                    density: 0.3 * x.powf(-1.7),
                    count: 10,
                    lo: x / 1.2,
                    hi: x * 1.2,
                }
            })
            .collect();
        let (s, e) = least_squares_tail_slope(&pdf, 3.0).unwrap();
        assert!((s - 1.7).abs() < 1e-9 && e < 1e-9, "{s} {e}");
        assert!(least_squares_tail_slope(&pdf[..3], 3.0).is_none());
    }
}
