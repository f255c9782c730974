//! The diffusive kinematic model of quasistatic silo flow and its fit to the long-term
//! vertical displacement field above the intruder's tip (SPEC.md, "What is measured", 2).
//!
//! In the kinematic model the downward velocity obeys a diffusion equation in which the
//! height plays the role of time and `D_p` is the diffusion length. Withdrawing a bar
//! of width `D` by `gamma_0` leaves, at height `y` above the tip, the displacement
//!
//! `gamma(x, y) = -(gamma_0 / 2) [ erf((x + D/2) / (2 sqrt(D_p y))) - erf((x - D/2) / (2 sqrt(D_p y))) ]`,
//!
//! a top-hat of depth `gamma_0` over the tip, spread sideways as `sqrt(D_p y)` with
//! height.
//!
//! The fit is weighted nonlinear least squares in `(gamma_0, D_p)` by a hand-written
//! Levenberg-Marquardt: with two parameters the normal equations are a 2x2 system solved
//! in closed form, so a general LM crate and a linear-algebra crate would add two
//! dependencies for nothing.

use serde::{Deserialize, Serialize};
use statrs::function::erf::erf;

/// Lower height of the default fit region: 1 `d_g` above the tip's initial height. The
/// model is singular at `y = 0` (a discontinuous top-hat) and the first layer of discs
/// above the tip straddles it, so the fit starts one disc diameter up.
pub const DEFAULT_FIT_Y_MIN: f64 = 1.0;

/// One measured value of the displacement field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldSample {
    /// Horizontal position from the intruder axis, `d_g`.
    pub x: f64,
    /// Height above the tip's initial height, `d_g`.
    pub y: f64,
    /// Mean vertical displacement there, `d_g` (negative: downward).
    pub value: f64,
    /// Statistical weight, e.g. the number of discs averaged into `value`.
    pub weight: f64,
}

/// A fitted parameter with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Best-fit value.
    pub value: f64,
    /// Standard error from the covariance matrix of the fit.
    pub error: f64,
}

/// Result of [`fit_kinematic_model`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KinematicFit {
    /// Amplitude: the displacement right above the tip, `d_g`.
    pub gamma_0: Estimate,
    /// Diffusion length `D_p`, `d_g`.
    pub d_p: Estimate,
    /// Weighted root-mean-square residual `sqrt(sum w r^2 / sum w)`, `d_g`.
    pub residual_rms: f64,
    /// Number of samples used (finite, `y > 0`, positive weight).
    pub n_points: usize,
}

/// Why a kinematic fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The intruder width must be a positive finite number.
    #[error("intruder width must be positive and finite, got {0}")]
    InvalidWidth(f64),
    /// Two parameters need at least three usable samples to have an error estimate.
    #[error("need at least 3 usable samples (finite, y > 0, weight > 0), got {0}")]
    NotEnoughPoints(usize),
    /// The data do not constrain both parameters (e.g. a field that is zero everywhere).
    #[error("the data do not determine both gamma_0 and D_p (singular normal equations)")]
    Singular,
    /// Levenberg-Marquardt did not settle within its iteration budget.
    #[error("Levenberg-Marquardt did not converge")]
    DidNotConverge,
}

/// The kinematic model's vertical displacement at `(x, y)` for an intruder of width
/// `width` withdrawn by `gamma_0`, with diffusion length `d_p`.
///
/// Defined for `y > 0` (above the tip) and `d_p > 0`; NaN otherwise.
pub fn model(x: f64, y: f64, width: f64, gamma_0: f64, d_p: f64) -> f64 {
    if !(y > 0.0 && d_p > 0.0) {
        return f64::NAN;
    }
    let s = 2.0 * (d_p * y).sqrt();
    -0.5 * gamma_0 * (erf((x + 0.5 * width) / s) - erf((x - 0.5 * width) / s))
}

/// Model value and its derivatives with respect to `gamma_0` and `d_p`.
fn model_and_gradient(x: f64, y: f64, width: f64, g0: f64, dp: f64) -> (f64, f64, f64) {
    let s = 2.0 * (dp * y).sqrt();
    let a = (x + 0.5 * width) / s;
    let b = (x - 0.5 * width) / s;
    let bracket = erf(a) - erf(b);
    let m = -0.5 * g0 * bracket;
    let d_g0 = -0.5 * bracket;
    // d a / d D_p = -a / (2 D_p), d erf(a)/da = 2 exp(-a^2) / sqrt(pi).
    let d_dp =
        g0 / (2.0 * std::f64::consts::PI.sqrt() * dp) * (a * (-a * a).exp() - b * (-b * b).exp());
    (m, d_g0, d_dp)
}

/// Weighted cost, normal matrix `J^T W J` and gradient `J^T W r` at `(g0, dp)`.
fn normal_equations(
    pts: &[FieldSample],
    width: f64,
    g0: f64,
    dp: f64,
) -> (f64, [f64; 3], [f64; 2]) {
    let mut cost = 0.0;
    let mut a = [0.0; 3]; // a00, a01, a11
    let mut g = [0.0; 2];
    for p in pts {
        let (m, j0, j1) = model_and_gradient(p.x, p.y, width, g0, dp);
        let r = p.value - m;
        cost += p.weight * r * r;
        a[0] += p.weight * j0 * j0;
        a[1] += p.weight * j0 * j1;
        a[2] += p.weight * j1 * j1;
        g[0] += p.weight * j0 * r;
        g[1] += p.weight * j1 * r;
    }
    (cost, a, g)
}

/// Levenberg-Marquardt from one starting point; returns `(g0, dp, cost)` or `None` when
/// it ran out of iterations.
fn levenberg_marquardt(
    pts: &[FieldSample],
    width: f64,
    g0: f64,
    dp: f64,
) -> Option<(f64, f64, f64)> {
    let (mut g0, mut dp) = (g0, dp);
    let (mut cost, mut a, mut g) = normal_equations(pts, width, g0, dp);
    let mut lambda = 1e-3;
    for _ in 0..500 {
        // Marquardt's scaling: damp each direction by its own curvature.
        let a00 = a[0] * (1.0 + lambda) + 1e-300;
        let a11 = a[2] * (1.0 + lambda) + 1e-300;
        let det = a00 * a11 - a[1] * a[1];
        let step0 = (a11 * g[0] - a[1] * g[1]) / det;
        let step1 = (a00 * g[1] - a[1] * g[0]) / det;
        let (n0, n1) = (g0 + step0, dp + step1);
        if !(det.is_finite() && n0.is_finite() && n1 > 0.0 && n1.is_finite()) {
            lambda *= 10.0;
        } else {
            let (c, na, ng) = normal_equations(pts, width, n0, n1);
            if c <= cost {
                let small_step = step0.abs() <= 1e-10 * (1.0 + g0.abs())
                    && step1.abs() <= 1e-10 * (1.0 + dp.abs());
                let small_gain = cost - c <= 1e-15 * (1.0 + cost);
                (g0, dp, cost, a, g) = (n0, n1, c, na, ng);
                lambda = (lambda / 10.0).max(1e-12);
                if small_step || small_gain {
                    return Some((g0, dp, cost));
                }
                continue;
            }
            lambda *= 10.0;
        }
        // No downhill step even with heavy damping: we sit at the minimum.
        if lambda > 1e16 {
            return Some((g0, dp, cost));
        }
    }
    None
}

/// Fits the kinematic model of an intruder of width `width` to the displacement
/// samples by weighted least squares (weights `FieldSample::weight`).
///
/// Samples with a non-finite value, `y <= 0` (where the model is undefined) or a
/// non-positive weight are left out. Starting values: `gamma_0` from the most negative
/// value over the tip (`|x| <= width/2`), `D_p` from 0.3, 1 and 3 `d_g`, keeping the best
/// of the three fits. Standard errors from `s^2 (J^T W J)^-1`, with
/// `s^2 = sum w r^2 / (n - 2)`, so they scale with the scatter of the data about the
/// model rather than with the absolute weights.
pub fn fit_kinematic_model(points: &[FieldSample], width: f64) -> Result<KinematicFit, FitError> {
    if !(width.is_finite() && width > 0.0) {
        return Err(FitError::InvalidWidth(width));
    }
    let pts: Vec<FieldSample> = points
        .iter()
        .copied()
        .filter(|p| {
            p.x.is_finite() && p.y.is_finite() && p.y > 0.0 && p.value.is_finite() && p.weight > 0.0
        })
        .filter(|p| p.weight.is_finite())
        .collect();
    let n = pts.len();
    if n < 3 {
        return Err(FitError::NotEnoughPoints(n));
    }
    // A field at rest everywhere fits gamma_0 = 0, where D_p has no effect at all.
    if pts.iter().all(|p| p.value == 0.0) {
        return Err(FitError::Singular);
    }
    let over_tip = pts
        .iter()
        .filter(|p| p.x.abs() <= 0.5 * width)
        .map(|p| p.value)
        .fold(f64::INFINITY, f64::min);
    let g0_start = if over_tip.is_finite() && over_tip < 0.0 {
        -over_tip
    } else {
        // No downward motion over the tip: start from the largest magnitude anywhere.
        let m = pts.iter().map(|p| p.value.abs()).fold(0.0, f64::max);
        if m > 0.0 {
            m
        } else {
            1.0
        }
    };
    let best = [0.3, 1.0, 3.0]
        .iter()
        .filter_map(|&dp0| levenberg_marquardt(&pts, width, g0_start, dp0))
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .ok_or(FitError::DidNotConverge)?;
    let (g0, dp, cost) = best;
    let (_, a, _) = normal_equations(&pts, width, g0, dp);
    let det = a[0] * a[2] - a[1] * a[1];
    if !det.is_finite() || det <= 1e-12 * a[0] * a[2] {
        return Err(FitError::Singular);
    }
    let s2 = cost / (n as f64 - 2.0);
    let var_g0 = s2 * a[2] / det;
    let var_dp = s2 * a[0] / det;
    let w_sum: f64 = pts.iter().map(|p| p.weight).sum();
    Ok(KinematicFit {
        gamma_0: Estimate {
            value: g0,
            error: var_g0.sqrt(),
        },
        d_p: Estimate {
            value: dp,
            error: var_dp.sqrt(),
        },
        residual_rms: (cost / w_sum).sqrt(),
        n_points: n,
    })
}

/// The samples with `y_min <= y <= y_max`: the region above the tip where the model is
/// fitted. Use [`DEFAULT_FIT_Y_MIN`] for `y_min` (see there why) and the height below
/// the lids' influence, or `f64::INFINITY`, for `y_max`.
pub fn fit_region(points: &[FieldSample], y_min: f64, y_max: f64) -> Vec<FieldSample> {
    points
        .iter()
        .copied()
        .filter(|p| p.y >= y_min && p.y <= y_max)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn gaussian(rng: &mut StdRng) -> f64 {
        // Box-Muller: statrs' samplers use another rand version.
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    fn synthetic_field(g0: f64, dp: f64, width: f64, noise: f64, seed: u64) -> Vec<FieldSample> {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut v = Vec::new();
        for iy in 0..25i32 {
            for ix in -15..=15 {
                let (x, y) = (ix as f64 + 0.5, iy as f64 + 0.5);
                let w: f64 = 1.0 + f64::from((ix + iy).rem_euclid(4));
                // Noise of a mean over w discs: standard deviation noise / sqrt(w).
                let value = model(x, y, width, g0, dp) + noise / w.sqrt() * gaussian(&mut rng);
                v.push(FieldSample {
                    x,
                    y,
                    value,
                    weight: w,
                });
            }
        }
        v
    }

    #[test]
    fn model_shape() {
        // Deep above the tip at low height: close to -gamma_0; far to the side: ~0.
        assert!((model(0.0, 0.01, 5.0, 8.0, 1.5) + 8.0).abs() < 1e-9);
        assert!(model(40.0, 1.0, 5.0, 8.0, 1.5).abs() < 1e-12);
        // Symmetric in x, and spreading with height at constant integral.
        assert_eq!(
            model(2.0, 3.0, 5.0, 8.0, 1.5),
            model(-2.0, 3.0, 5.0, 8.0, 1.5)
        );
        assert!(model(0.0, 10.0, 5.0, 8.0, 1.5) > model(0.0, 1.0, 5.0, 8.0, 1.5));
        assert!(model(1.0, 0.0, 5.0, 8.0, 1.5).is_nan());
        assert!(model(1.0, 1.0, 5.0, 8.0, 0.0).is_nan());
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (x, y, w, g0, dp) = (1.3, 4.0, 5.0, 8.0, 1.5);
        let (_, j0, j1) = model_and_gradient(x, y, w, g0, dp);
        let h = 1e-6;
        let f0 = (model(x, y, w, g0 + h, dp) - model(x, y, w, g0 - h, dp)) / (2.0 * h);
        let f1 = (model(x, y, w, g0, dp + h) - model(x, y, w, g0, dp - h)) / (2.0 * h);
        assert!(
            (j0 - f0).abs() < 1e-7 && (j1 - f1).abs() < 1e-6,
            "{j0} {f0} {j1} {f1}"
        );
    }

    #[test]
    fn fit_recovers_synthetic_field() {
        let data = synthetic_field(8.0, 1.5, 5.0, 0.05, 7);
        let region = fit_region(&data, DEFAULT_FIT_Y_MIN, f64::INFINITY);
        assert_eq!(region.len(), 24 * 31);
        let fit = fit_kinematic_model(&region, 5.0).unwrap();
        assert_eq!(fit.n_points, region.len());
        for (e, truth) in [(fit.gamma_0, 8.0), (fit.d_p, 1.5)] {
            assert!(e.error > 0.0 && e.error < 0.05, "{fit:?}");
            assert!((e.value - truth).abs() < 3.0 * e.error, "{fit:?}");
        }
        // Residual of weighted noise with sigma^2 = noise^2 / w: rms = noise / sqrt(mean w).
        assert!(
            (fit.residual_rms - 0.05 / 2.5f64.sqrt()).abs() < 0.005,
            "{fit:?}"
        );
    }

    #[test]
    fn fit_from_poor_start_and_other_width() {
        // Upward-shifted start: a broad narrow-intruder field, D = 2.5, D_p = 4.
        let data = synthetic_field(10.0, 4.0, 2.5, 0.02, 8);
        let fit = fit_kinematic_model(&fit_region(&data, 1.0, 20.0), 2.5).unwrap();
        assert!(
            (fit.gamma_0.value - 10.0).abs() < 3.0 * fit.gamma_0.error,
            "{fit:?}"
        );
        assert!((fit.d_p.value - 4.0).abs() < 3.0 * fit.d_p.error, "{fit:?}");
    }

    #[test]
    fn fit_errors() {
        let p = FieldSample {
            x: 0.0,
            y: 1.0,
            value: -1.0,
            weight: 1.0,
        };
        assert_eq!(
            fit_kinematic_model(&[], 5.0),
            Err(FitError::NotEnoughPoints(0))
        );
        assert_eq!(
            fit_kinematic_model(&[p, p], 5.0),
            Err(FitError::NotEnoughPoints(2))
        );
        assert!(matches!(
            fit_kinematic_model(&[p; 5], 0.0),
            Err(FitError::InvalidWidth(_))
        ));
        // Below the tip only: nothing usable.
        let below = FieldSample { y: -1.0, ..p };
        assert_eq!(
            fit_kinematic_model(&[below; 5], 5.0),
            Err(FitError::NotEnoughPoints(0))
        );
        // A field at rest everywhere does not determine D_p.
        let zero: Vec<FieldSample> = (0..20)
            .map(|i| FieldSample {
                x: i as f64 - 10.0,
                y: 2.0,
                value: 0.0,
                weight: 1.0,
            })
            .collect();
        assert_eq!(fit_kinematic_model(&zero, 5.0), Err(FitError::Singular));
    }
}
