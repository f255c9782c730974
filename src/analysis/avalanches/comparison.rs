//! The comparison of a power-law tail with an exponential one: Vuong's normalised
//! log-likelihood ratio with its two-sided p-value (Clauset, Shalizi & Newman 2009,
//! section 5), on the data as given or on waits seen through a window of known length
//! (the wait after each run's last event censored).

use super::powerlaw::{
    continuous_alpha_mle, discrete_alpha_mle, golden_max, hurwitz_zeta, ALPHA_HI, ALPHA_LO,
};
use serde::{Deserialize, Serialize};

/// Which tail form a likelihood-ratio comparison favours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preferred {
    /// The exponential tail has the larger likelihood (serialised as `"exponential"`).
    Exponential,
    /// The power-law tail has the larger likelihood (serialised as `"power_law"`).
    PowerLaw,
}

/// Maximum-likelihood exponential tail `p(x) ~ exp(-lambda (x - x_min))`, `x >= x_min`.
///
/// Discrete (integer data): `p(x) = (1 - e^-lambda) e^(-lambda (x - x_min))`, a geometric
/// law, the waiting-time law of avalanches that occur independently at a constant rate.
/// Continuous: `p(x) = lambda e^(-lambda (x - x_min))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExponentialFit {
    /// Decay rate, in inverse units of the data (inverse steps for waiting times).
    pub lambda: f64,
    /// Lower end of the fitted tail.
    pub x_min: f64,
    /// Number of data points `>= x_min`.
    pub n_tail: usize,
    /// Log-likelihood of the tail under the fitted law.
    pub log_likelihood: f64,
}

/// Likelihood-ratio comparison of a power-law and an exponential tail above the same
/// `x_min` (Clauset et al. 2009, section 5.1; Vuong's test).
///
/// `preferred` follows the sign of `log_likelihood_ratio` whatever `p_value` is. When
/// `p_value` is large (say > 0.1) the sign could be produced by chance: the data cannot
/// tell the two forms apart, and `preferred` must not be read as a conclusion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// `PowerLaw` when `log_likelihood_ratio > 0`, else `Exponential`.
    pub preferred: Preferred,
    /// `R = L_power_law - L_exponential`, summed over the tail.
    pub log_likelihood_ratio: f64,
    /// Two-sided significance of the sign of `R`: `erfc(|R| / (sqrt(2 n) sigma))`, with
    /// `sigma` the standard deviation of the per-point log-likelihood differences.
    pub p_value: f64,
    /// Lower end of the compared tail.
    pub x_min: f64,
    /// Number of data points `>= x_min`.
    pub n_tail: usize,
    /// Maximum-likelihood exponent of the power law at this `x_min`.
    pub power_law_alpha: f64,
    /// Maximum-likelihood rate of the exponential at this `x_min`.
    pub exponential_lambda: f64,
}

/// Discrete exponential (geometric) tail of the integer data `>= x_min`:
/// `lambda = ln(1 + 1 / m)` with `m` the mean excess over `x_min`. `None` when the tail
/// is empty or all at `x_min` (infinite rate).
pub fn fit_discrete_exponential(data: &[u32], x_min: u32) -> Option<ExponentialFit> {
    let tail: Vec<f64> = data
        .iter()
        .filter(|&&x| x >= x_min)
        .map(|&x| f64::from(x - x_min))
        .collect();
    let n = tail.len();
    let mean = tail.iter().sum::<f64>() / n as f64;
    if n == 0 || mean <= 0.0 {
        return None;
    }
    let lambda = (1.0 + 1.0 / mean).ln();
    let log_norm = (-(-lambda).exp_m1()).ln(); // ln(1 - e^-lambda)
    let log_likelihood = tail.iter().map(|e| log_norm - lambda * e).sum();
    Some(ExponentialFit {
        lambda,
        x_min: f64::from(x_min),
        n_tail: n,
        log_likelihood,
    })
}

/// Continuous exponential tail of the data `>= x_min`: `lambda = 1 / m` with `m` the
/// mean excess over `x_min`. `None` when the tail is empty or all at `x_min`.
pub fn fit_continuous_exponential(data: &[f64], x_min: f64) -> Option<ExponentialFit> {
    let tail: Vec<f64> = data
        .iter()
        .filter(|x| x.is_finite() && **x >= x_min)
        .map(|&x| x - x_min)
        .collect();
    let n = tail.len();
    let mean = tail.iter().sum::<f64>() / n as f64;
    if n == 0 || mean.is_nan() || mean <= 0.0 {
        return None;
    }
    let lambda = 1.0 / mean;
    let log_likelihood = tail.iter().map(|e| lambda.ln() - lambda * e).sum();
    Some(ExponentialFit {
        lambda,
        x_min,
        n_tail: n,
        log_likelihood,
    })
}

/// Vuong's test on the per-point log-likelihood differences `l_pl - l_exp`.
fn vuong(
    diffs: &[f64],
    x_min: f64,
    power_law_alpha: f64,
    exponential_lambda: f64,
) -> Option<Comparison> {
    let n = diffs.len();
    if n < 2 {
        return None;
    }
    let r: f64 = diffs.iter().sum();
    let mean = r / n as f64;
    let sigma = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let p_value = if sigma > 0.0 {
        statrs::function::erf::erfc(r.abs() / ((2.0 * n as f64).sqrt() * sigma))
    } else if r == 0.0 {
        1.0
    } else {
        // Every point favours the same side by the same amount.
        0.0
    };
    Some(Comparison {
        preferred: if r > 0.0 {
            Preferred::PowerLaw
        } else {
            Preferred::Exponential
        },
        log_likelihood_ratio: r,
        p_value,
        x_min,
        n_tail: n,
        power_law_alpha,
        exponential_lambda,
    })
}

/// Compares a discrete power law with a discrete exponential, both fitted by maximum
/// likelihood to the integer data `>= x_min` (see [`Comparison`] for how to read it).
///
/// `None` when either fit fails (`x_min` 0, fewer than two distinct tail values).
pub fn compare_exponential_power_law(data: &[u32], x_min: u32) -> Option<Comparison> {
    let alpha = discrete_alpha_mle(data, x_min)?;
    let exp = fit_discrete_exponential(data, x_min)?;
    let xm = f64::from(x_min);
    let ln_z = hurwitz_zeta(alpha, xm).ln();
    let log_norm = (-(-exp.lambda).exp_m1()).ln();
    let diffs: Vec<f64> = data
        .iter()
        .filter(|&&x| x >= x_min)
        .map(|&x| {
            let x = f64::from(x);
            let l_pl = -alpha * x.ln() - ln_z;
            let l_exp = log_norm - exp.lambda * (x - xm);
            l_pl - l_exp
        })
        .collect();
    vuong(&diffs, xm, alpha, exp.lambda)
}

/// Waiting times seen through windows of known length: the complete waits between two
/// events of one run, and for each run with an event the censored wait after its last
/// event (the next event, if any, would fall beyond the run's end).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowedWaits {
    /// Complete waits, steps (`>= 1`).
    pub complete: Vec<u32>,
    /// For each run with an event, the steps from its last event to the run's end plus one:
    /// the wait after it is at least this long.
    pub at_least: Vec<u32>,
}

/// Compares a discrete power law `P(W = w) = w^-alpha / zeta(alpha, 1)` with a geometric law
/// `P(W = w) = q (1 - q)^(w - 1)` (the discrete exponential) for waits that a window of
/// known length cuts, both fitted by maximum likelihood with the censored waits as
/// `P(W >= u)`: a renewal process observed from its first event in each run, so that long
/// waits, which a run of 160 steps can hold only if they begin early, weigh what they
/// should. Vuong's test as in [`compare_exponential_power_law`], over the complete and the
/// censored terms. `None` with fewer than two complete waits or all of one value.
pub fn compare_windowed_exponential_power_law(w: &WindowedWaits) -> Option<Comparison> {
    let first = *w.complete.first()?;
    if w.complete.len() < 2 || w.complete.iter().all(|&x| x == first) {
        return None;
    }
    if w.complete.iter().chain(&w.at_least).any(|&x| x == 0) {
        return None;
    }
    // Geometric: log L = n ln q + (sum (w - 1) + sum (u - 1)) ln(1 - q), whose maximum is
    // closed-form.
    let n = w.complete.len() as f64;
    let excess: f64 = w
        .complete
        .iter()
        .chain(&w.at_least)
        .map(|&x| f64::from(x - 1))
        .sum();
    let q = n / (n + excess);
    let lambda = -(-q).ln_1p();
    let sum_ln: f64 = w.complete.iter().map(|&x| f64::from(x).ln()).sum();
    let log_l_pl = |a: f64| {
        let z1 = hurwitz_zeta(a, 1.0).ln();
        -a * sum_ln - n * z1
            + w.at_least
                .iter()
                .map(|&u| hurwitz_zeta(a, f64::from(u)).ln() - z1)
                .sum::<f64>()
    };
    let alpha = golden_max(log_l_pl, ALPHA_LO, ALPHA_HI);
    let z1 = hurwitz_zeta(alpha, 1.0).ln();
    let diffs: Vec<f64> = w
        .complete
        .iter()
        .map(|&x| {
            let x = f64::from(x);
            (-alpha * x.ln() - z1) - (q.ln() - lambda * (x - 1.0))
        })
        .chain(w.at_least.iter().map(|&u| {
            let u = f64::from(u);
            (hurwitz_zeta(alpha, u).ln() - z1) - (-lambda * (u - 1.0))
        }))
        .collect();
    vuong(&diffs, 1.0, alpha, lambda).map(|mut c| {
        c.n_tail = w.complete.len();
        c
    })
}

/// Compares a continuous power law with a continuous exponential, both fitted by maximum
/// likelihood to the data `>= x_min`. `None` when either fit fails.
pub fn compare_exponential_power_law_continuous(data: &[f64], x_min: f64) -> Option<Comparison> {
    let alpha = continuous_alpha_mle(data, x_min)?;
    let exp = fit_continuous_exponential(data, x_min)?;
    let diffs: Vec<f64> = data
        .iter()
        .filter(|x| x.is_finite() && **x >= x_min)
        .map(|&x| {
            let l_pl = (alpha - 1.0).ln() - x_min.ln() - alpha * (x / x_min).ln();
            let l_exp = exp.lambda.ln() - exp.lambda * (x - x_min);
            l_pl - l_exp
        })
        .collect();
    vuong(&diffs, x_min, alpha, exp.lambda)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::avalanches::powerlaw::tests::{
        draw_discrete_power_law, draw_geometric, draws,
    };
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    #[test]
    fn exponential_fit_recovers_rate() {
        let mut rng = StdRng::seed_from_u64(5);
        let data: Vec<u32> = draws(&mut rng, 5000, |r| draw_geometric(r, 0.2, 1));
        let e = fit_discrete_exponential(&data, 1).unwrap();
        assert!((e.lambda - 0.2).abs() < 0.01, "{e:?}");
        let cont: Vec<f64> = (0..5000)
            .map(|_| 2.0 - (1.0 - rng.random::<f64>()).ln() / 0.5)
            .collect();
        let c = fit_continuous_exponential(&cont, 2.0).unwrap();
        assert!((c.lambda - 0.5).abs() < 0.03, "{c:?}");
    }

    #[test]
    fn comparison_prefers_the_true_form() {
        let mut rng = StdRng::seed_from_u64(6);
        let geometric: Vec<u32> = draws(&mut rng, 2000, |r| draw_geometric(r, 0.1, 1));
        let c = compare_exponential_power_law(&geometric, 1).unwrap();
        assert_eq!(c.preferred, Preferred::Exponential, "{c:?}");
        assert!(c.log_likelihood_ratio < 0.0 && c.p_value < 0.01, "{c:?}");

        let pl: Vec<u32> = draws(&mut rng, 2000, |r| draw_discrete_power_law(r, 2.5, 1));
        let c = compare_exponential_power_law(&pl, 1).unwrap();
        assert_eq!(c.preferred, Preferred::PowerLaw, "{c:?}");
        assert!(c.log_likelihood_ratio > 0.0 && c.p_value < 0.01, "{c:?}");
        assert!((c.power_law_alpha - 2.5).abs() < 0.15);

        let cont: Vec<f64> = (0..2000)
            .map(|_| (1.0 - rng.random::<f64>()).powf(-1.0 / 1.5))
            .collect();
        let c = compare_exponential_power_law_continuous(&cont, 1.0).unwrap();
        assert_eq!(c.preferred, Preferred::PowerLaw, "{c:?}");
        let cont: Vec<f64> = (0..2000)
            .map(|_| 1.0 - (1.0 - rng.random::<f64>()).ln())
            .collect();
        let c = compare_exponential_power_law_continuous(&cont, 1.0).unwrap();
        assert_eq!(c.preferred, Preferred::Exponential, "{c:?}");
    }

    #[test]
    fn preferred_serialises_as_snake_case_strings() {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(vec![]);
        w.serialize(Preferred::PowerLaw).unwrap();
        w.serialize(Preferred::Exponential).unwrap();
        let s = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(s, "power_law\nexponential\n");
    }
}
