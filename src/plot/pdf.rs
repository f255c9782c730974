//! Probability densities: avalanche sizes on log-log axes with fitted power-law tails,
//! waiting times on semi-log axes with exponential and power-law fits.

use super::style;
use super::PlotError;
use super::{chart, colour, marks};
use plotters::prelude::*;
use std::path::Path;

/// A fitted power-law tail `p(x) = density_at_x_min * (x / x_min)^(-alpha)` on
/// `x_min <= x <= x_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLawTail {
    /// Exponent of the tail.
    pub alpha: f64,
    /// Its uncertainty (one standard error); NaN when unknown.
    pub alpha_err: f64,
    pub x_min: f64,
    pub x_max: f64,
    /// Density of the fitted curve at `x_min` (its normalisation on the plot).
    pub density_at_x_min: f64,
}

/// A fitted curve `y(x)` at 101 points `x(i)`, `i = 0..=100`.
fn sampled(x: impl Fn(usize) -> f64, y: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=100).map(|i| (x(i), y(x(i)))).collect()
}

/// Whether a fit can be drawn: its numbers finite, its scale (`x_min` of a power law, the
/// mean of an exponential) positive, a range to draw over and a positive density.
fn drawable(numbers: [f64; 4], scale: f64, x_min: f64, x_max: f64, density: f64) -> bool {
    numbers.iter().all(|v| v.is_finite()) && scale > 0.0 && x_max > x_min && density > 0.0
}

impl PowerLawTail {
    fn curve(&self, log_spaced: bool) -> Vec<(f64, f64)> {
        let x = |i: usize| {
            let t = i as f64 / 100.0;
            if log_spaced {
                self.x_min * (self.x_max / self.x_min).powf(t)
            } else {
                self.x_min + t * (self.x_max - self.x_min)
            }
        };
        sampled(x, |x| {
            self.density_at_x_min * (x / self.x_min).powf(-self.alpha)
        })
    }

    fn usable(&self) -> bool {
        let (lo, hi, d) = (self.x_min, self.x_max, self.density_at_x_min);
        drawable([self.alpha, lo, hi, d], lo, lo, hi, d)
    }
}

/// A fitted exponential `p(x) = density_at_x_min * exp(-(x - x_min) / mean)` on
/// `x_min <= x <= x_max` (`mean` is the mean excess over `x_min`, e.g. in steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExponentialFit {
    pub mean: f64,
    /// Uncertainty of `mean`; NaN when unknown.
    pub mean_err: f64,
    pub x_min: f64,
    pub x_max: f64,
    pub density_at_x_min: f64,
}

impl ExponentialFit {
    fn curve(&self) -> Vec<(f64, f64)> {
        let x = |i: usize| self.x_min + (self.x_max - self.x_min) * i as f64 / 100.0;
        sampled(x, |x| {
            self.density_at_x_min * (-(x - self.x_min) / self.mean).exp()
        })
    }

    fn usable(&self) -> bool {
        let (lo, hi, d) = (self.x_min, self.x_max, self.density_at_x_min);
        drawable([self.mean, lo, hi, d], self.mean, lo, hi, d)
    }
}

/// One measured density with its optional power-law tail fit.
#[derive(Debug, Clone, PartialEq)]
pub struct PdfCurve {
    /// Legend text, e.g. `"D = 10"`.
    pub label: String,
    /// `(x, density)` at the bin centres (logarithmic bins).
    pub points: Vec<(f64, f64)>,
    pub fit: Option<PowerLawTail>,
    /// Draw the data as a line through the points instead of markers (a simulation beside
    /// an experiment's markers, as the study draws them).
    pub line: bool,
}

/// One measured waiting-time density with optional fits of both forms.
#[derive(Debug, Clone, PartialEq)]
pub struct WaitingCurve {
    pub label: String,
    /// The legend gives the exponential's decay rate `beta = 1/mean` (as for forces,
    /// `P ~ exp(-beta f/<f>)`) instead of its mean.
    pub as_rate: bool,
    /// `(waiting time, density)`.
    pub points: Vec<(f64, f64)>,
    pub exponential: Option<ExponentialFit>,
    pub power_law: Option<PowerLawTail>,
}

/// Each curve's fitted line as points, empty where the curve has no usable fit.
fn fitted_lines<C>(
    curves: &[C],
    line: impl Fn(&C) -> Option<Vec<(f64, f64)>>,
) -> Vec<Vec<(f64, f64)>> {
    curves.iter().map(|c| line(c).unwrap_or_default()).collect()
}

/// Draws densities on log-log axes ([`style::FIGURE_SIZE`] pixels): data as markers (one
/// colour and shape per curve), each fitted tail as a line of the curve's colour over its
/// fitted range, with its exponent in the legend (`"D = 10: α = 2.1 ± 0.1"`). Vertical
/// axis `P(x)`.
///
/// Errors: no positive finite point ([`PlotError::NoData`]); drawing or writing
/// failures. Points with `x <= 0` or density `<= 0` cannot be shown and are left out.
pub fn pdf_loglog(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &[PdfCurve],
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
    let data: Vec<Vec<(f64, f64)>> = curves.iter().map(|c| positive(&c.points)).collect();
    let fits = fitted_lines(curves, |c| {
        c.fit.filter(|f| f.usable()).map(|f| f.curve(true))
    });
    let all = || data.iter().flatten().chain(fits.iter().flatten());
    let (Some((x0, x1)), Some((y0, y1))) = (
        style::log_range(all().map(|p| p.0), 1.3),
        style::log_range(all().map(|p| p.1), 2.0),
    ) else {
        return Err(PlotError::no_data(path, "no positive density"));
    };
    let norm = |v: f64, lo: f64, hi: f64| (v / lo).ln() / (hi / lo).ln();
    let normalised: Vec<(f64, f64)> = all()
        .map(|p| (norm(p.0, x0, x1), norm(p.1, y0, y1)))
        .collect();

    let axes = chart::Axes::density(x_label, chart::Ticks::log(x0, x1), (y0, y1));
    chart::one_chart_figure(
        path,
        style::FIGURE_SIZE,
        title,
        (style::log_axis(x0, x1), style::log_axis(y0, y1)),
        &axes,
        |chart, _| {
            let e = |err| PlotError::draw(path, err);
            for (i, curve) in curves.iter().enumerate() {
                let colour = colour::curve_colour(i);
                let label = match curve.fit {
                    Some(f) if f.usable() => format!(
                        "{}: α = {}",
                        curve.label,
                        style::format_with_error(f.alpha, f.alpha_err)
                    ),
                    _ => curve.label.clone(),
                };
                if fits[i].len() >= 2 {
                    chart
                        .draw_series(LineSeries::new(
                            fits[i].iter().copied(),
                            colour.stroke_width(style::LINE_WIDTH),
                        ))
                        .map_err(e)?;
                }
                if curve.line {
                    let stroke = colour.stroke_width(style::LINE_WIDTH + 1);
                    chart
                        .draw_series(LineSeries::new(data[i].iter().copied(), stroke))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x - 12, y), (x + 12, y)], stroke)
                        });
                } else {
                    marks::draw_markers(
                        chart,
                        &data[i],
                        i,
                        colour,
                        Some(&label),
                        fits[i].len() >= 2,
                    )
                    .map_err(e)?;
                }
            }
            chart::draw_legend(chart, chart::legend_position(&normalised)).map_err(e)?;
            Ok(())
        },
    )
}

/// Draws waiting-time densities on semi-log axes (linear `x`, logarithmic density;
/// [`style::FIGURE_SIZE`] pixels): data as markers, the exponential fit as a solid line
/// and the power-law fit as a dashed line of the curve's colour, each with its parameter
/// in the legend (`"D = 2.5: exp, mean = 12 ± 1"`, `"D = 2.5: power law, α = 1.8 ± 0.2"`).
/// Exponentials are straight lines on these axes, so the eye can compare the two forms.
///
/// Errors: no finite point with positive density ([`PlotError::NoData`]); drawing or
/// writing failures.
pub fn pdf_semilog(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &[WaitingCurve],
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
    let data: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .map(|c| {
            c.points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite() && p.1 > 0.0)
                .collect()
        })
        .collect();
    let exps = fitted_lines(curves, |c| {
        c.exponential.filter(|f| f.usable()).map(|f| f.curve())
    });
    let powers = fitted_lines(curves, |c| {
        c.power_law.filter(|f| f.usable()).map(|f| f.curve(false))
    });
    let all = || {
        data.iter()
            .flatten()
            .chain(exps.iter().flatten())
            .chain(powers.iter().flatten())
    };
    let (Some((x0, x1)), Some((y0, y1))) = (
        style::padded_range(all().map(|p| p.0).chain([0.0]), 0.03),
        style::log_range(all().map(|p| p.1), 2.0),
    ) else {
        return Err(PlotError::no_data(path, "no positive density"));
    };
    let normalised: Vec<(f64, f64)> = all()
        .map(|p| ((p.0 - x0) / (x1 - x0), (p.1 / y0).ln() / (y1 / y0).ln()))
        .collect();

    let axes = chart::Axes::density(x_label, chart::Ticks::Linear, (y0, y1));
    chart::one_chart_figure(
        path,
        style::FIGURE_SIZE,
        title,
        (x0..x1, style::log_axis(y0, y1)),
        &axes,
        |chart, _| {
            let e = |err| PlotError::draw(path, err);
            for (i, curve) in curves.iter().enumerate() {
                let colour = colour::curve_colour(i);
                let stroke = colour.stroke_width(style::LINE_WIDTH);
                if exps[i].len() >= 2 {
                    let fit = curve.exponential.expect("curve drawn only for a fit");
                    chart
                        .draw_series(LineSeries::new(exps[i].iter().copied(), stroke))
                        .map_err(e)?
                        .label(if curve.as_rate {
                            format!(
                                "{}: exp, β = {}",
                                curve.label,
                                style::format_with_error(
                                    1.0 / fit.mean,
                                    fit.mean_err / (fit.mean * fit.mean)
                                )
                            )
                        } else {
                            format!(
                                "{}: exp, mean = {}",
                                curve.label,
                                style::format_with_error(fit.mean, fit.mean_err)
                            )
                        })
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x - 12, y), (x + 12, y)], stroke)
                        });
                }
                if powers[i].len() >= 2 {
                    let fit = curve.power_law.expect("curve drawn only for a fit");
                    chart
                        .draw_series(DashedLineSeries::new(
                            powers[i].iter().copied(),
                            8,
                            5,
                            stroke,
                        ))
                        .map_err(e)?
                        .label(format!(
                            "{}: power law, α = {}",
                            curve.label,
                            style::format_with_error(fit.alpha, fit.alpha_err)
                        ))
                        .legend(move |(x, y)| {
                            EmptyElement::at((x, y))
                                + PathElement::new(vec![(-12, 0), (-5, 0)], stroke)
                                + PathElement::new(vec![(-2, 0), (5, 0)], stroke)
                                + PathElement::new(vec![(8, 0), (12, 0)], stroke)
                        });
                }
                marks::draw_markers(chart, &data[i], i, colour, Some(&curve.label), false)
                    .map_err(e)?;
            }
            chart::draw_legend(chart, chart::legend_position(&normalised)).map_err(e)?;
            Ok(())
        },
    )
}

fn positive(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite() && p.0 > 0.0 && p.1 > 0.0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    pub(crate) fn synthetic_pdfs() -> Vec<PdfCurve> {
        [(2.5, 1.6), (5.0, 1.9), (10.0, 2.3)]
            .iter()
            .map(|&(d, alpha)| {
                let points: Vec<(f64, f64)> = (0..14)
                    .map(|i| {
                        let x = 1.5_f64.powi(i);
                        (x, 0.5 * x.powf(-alpha) * (1.0 + 0.1 * (i as f64).sin()))
                    })
                    .collect();
                PdfCurve {
                    label: format!("D = {d}"),
                    points,
                    fit: Some(PowerLawTail {
                        alpha,
                        alpha_err: 0.1,
                        x_min: 5.0,
                        x_max: 200.0,
                        density_at_x_min: 0.5 * 5f64.powf(-alpha),
                    }),
                    line: d == 5.0,
                }
            })
            .collect()
    }

    pub(crate) fn synthetic_waiting() -> Vec<WaitingCurve> {
        [(2.5, 6.0), (10.0, 12.0)]
            .iter()
            .map(|&(d, tau)| WaitingCurve {
                as_rate: false,
                label: format!("D = {d}"),
                points: (1..30)
                    .map(|i| {
                        let t = 2.0 * i as f64;
                        (t, (-(t - 1.0) / tau).exp() / tau)
                    })
                    .collect(),
                exponential: Some(ExponentialFit {
                    mean: tau,
                    mean_err: 0.8,
                    x_min: 1.0,
                    x_max: 60.0,
                    density_at_x_min: 1.0 / tau,
                }),
                power_law: Some(PowerLawTail {
                    alpha: 1.5,
                    alpha_err: 0.2,
                    x_min: 2.0,
                    x_max: 60.0,
                    density_at_x_min: (-(1.0) / tau).exp() / tau,
                }),
            })
            .collect()
    }

    #[test]
    fn loglog_pdf_is_a_png_of_the_figure_size() {
        assert_drawn("pdf_loglog", style::FIGURE_SIZE, 10, |path| {
            pdf_loglog(path, "PDF of N_A", "N_A", &synthetic_pdfs())
        });
    }

    #[test]
    fn semilog_pdf_is_a_png_of_the_figure_size() {
        assert_drawn("pdf_semilog", style::FIGURE_SIZE, 1, |path| {
            pdf_semilog(
                path,
                "Waiting times",
                "waiting time (steps)",
                &synthetic_waiting(),
            )
        });
    }

    #[test]
    fn densities_that_cannot_be_shown_are_refused() {
        assert_refused("pdf_semilog_empty", |p| pdf_semilog(p, "t", "x", &[]));
        // Neither a density of 0 nor a size of 0 can stand on log-log axes.
        let unshowable = [(0.0, 1.0), (1.0, 0.0)];
        assert_refused("pdf_loglog_unshowable", |p| {
            let label = "x".into();
            let (points, fit, line) = (unshowable.to_vec(), None, false);
            pdf_loglog(
                p,
                "t",
                "x",
                &[PdfCurve {
                    label,
                    points,
                    fit,
                    line,
                }],
            )
        });
    }
}
