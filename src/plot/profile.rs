//! Displacement profiles (along `y = 3` or `x = 0`) with the fitted kinematic model.

use super::style;
use super::PlotError;
use super::{chart, colour, marks};
use plotters::prelude::*;
use std::path::Path;

/// One measured profile and, optionally, the model fitted to it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileCurve {
    /// Legend text, e.g. `"D = 2.5"`.
    pub label: String,
    /// `(position, mean, uncertainty of the mean)`, in `d_g`.
    pub points: Vec<(f64, f64, f64)>,
    /// The model curve `(position, value)`, drawn as a line of the data's colour (dashed
    /// when the data themselves are a line).
    pub model: Option<Vec<(f64, f64)>>,
    /// Draw the data as a line through the points instead of markers with error bars (a
    /// simulation beside an experiment's markers, as the study draws them).
    pub line: bool,
}

/// Draws several profiles on one plot of [`style::FIGURE_SIZE`] pixels: data as markers
/// with error bars (one colour and marker shape per curve), each model as a line of its
/// curve's colour, a legend placed where the data leave room, `x_label` on the
/// horizontal axis and `Δy (d_g)` on the vertical one.
///
/// Errors: no finite point in any curve ([`PlotError::NoData`]); drawing or writing
/// failures. Non-finite points are skipped.
pub fn profiles(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &[ProfileCurve],
) -> Result<(), PlotError> {
    profiles_of(
        path,
        title,
        x_label,
        &style::length_label("Δy"),
        "lines: kinematic model fit",
        curves,
    )
}

/// [`profiles`] of any quantity: `y_label` names the vertical axis with its unit (e.g. the
/// vertical stress against depth), and `model_legend` says once what the lines are.
pub fn profiles_of(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    model_legend: &str,
    curves: &[ProfileCurve],
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
    let finite = |p: &(f64, f64, f64)| p.0.is_finite() && p.1.is_finite();
    let data: Vec<Vec<(f64, f64, f64)>> = curves
        .iter()
        .map(|c| c.points.iter().copied().filter(finite).collect())
        .collect();
    let models: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .map(|c| {
            c.model
                .iter()
                .flatten()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect()
        })
        .collect();
    let xs = data
        .iter()
        .flatten()
        .map(|p| p.0)
        .chain(models.iter().flatten().map(|p| p.0));
    let err = |e: f64| if e.is_finite() { e.abs() } else { 0.0 };
    let ys = data
        .iter()
        .flatten()
        .flat_map(|p| [p.1 - err(p.2), p.1 + err(p.2)])
        .chain(models.iter().flatten().map(|p| p.1));
    let (Some((x0, x1)), Some((y0, y1))) =
        (style::padded_range(xs, 0.03), style::padded_range(ys, 0.08))
    else {
        return Err(PlotError::no_data(path, "no finite profile point"));
    };
    let normalised: Vec<(f64, f64)> = data
        .iter()
        .flatten()
        .map(|p| ((p.0 - x0) / (x1 - x0), (p.1 - y0) / (y1 - y0)))
        .chain(
            models
                .iter()
                .flatten()
                .map(|p| ((p.0 - x0) / (x1 - x0), (p.1 - y0) / (y1 - y0))),
        )
        .collect();
    let any_model = models.iter().any(|m| m.len() >= 2);

    let axes = chart::Axes::linear(x_label, y_label);
    chart::one_chart_figure(
        path,
        style::FIGURE_SIZE,
        title,
        (x0..x1, y0..y1),
        &axes,
        |chart, _| {
            let e = |err| PlotError::draw(path, err);
            if y0 < 0.0 && y1 > 0.0 {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x0, 0.0), (x1, 0.0)],
                        RGBColor(150, 150, 150).stroke_width(1),
                    )))
                    .map_err(e)?;
            }
            for (i, curve) in curves.iter().enumerate() {
                let colour = colour::curve_colour(i);
                let points: Vec<(f64, f64)> = data[i].iter().map(|p| (p.0, p.1)).collect();
                // The model under the data: dashed beside a line of data, solid among markers.
                if models[i].len() >= 2 {
                    let (model, stroke) = (
                        models[i].iter().copied(),
                        colour.stroke_width(style::LINE_WIDTH),
                    );
                    if curve.line {
                        chart.draw_series(DashedLineSeries::new(model, 8, 5, stroke))
                    } else {
                        chart.draw_series(LineSeries::new(model, stroke))
                    }
                    .map_err(e)?;
                }
                if curve.line {
                    let stroke = colour.stroke_width(style::LINE_WIDTH + 1);
                    chart
                        .draw_series(LineSeries::new(points.iter().copied(), stroke))
                        .map_err(e)?
                        .label(curve.label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x - 12, y), (x + 12, y)], stroke)
                        });
                    continue;
                }
                marks::draw_error_bars(chart, &data[i], colour).map_err(e)?;
                marks::draw_markers(
                    chart,
                    &points,
                    i,
                    colour,
                    Some(&curve.label),
                    models[i].len() >= 2,
                )
                .map_err(e)?;
            }
            if any_model {
                // Explain the lines once: they are the fitted model, the markers the data.
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(e)?
                    .label(model_legend)
                    .legend(|(x, y)| {
                        PathElement::new(
                            vec![(x - 12, y), (x + 12, y)],
                            RGBColor(90, 90, 90).stroke_width(style::LINE_WIDTH),
                        )
                    });
            }
            chart::draw_legend(chart, chart::legend_position(&normalised)).map_err(e)?;
            Ok(())
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    pub(crate) fn synthetic_profiles() -> Vec<ProfileCurve> {
        [2.5, 5.0, 7.5, 10.0]
            .iter()
            .map(|&d: &f64| {
                let model = |x: f64| -4.0 * (-(x * x) / (2.0 * (d / 2.0 + 1.0).powi(2))).exp();
                ProfileCurve {
                    label: format!("D = {d}"),
                    points: (-15..=15)
                        .map(|i| {
                            let x = i as f64;
                            (x, model(x) + 0.2 * (x * 1.7).sin(), 0.25)
                        })
                        .collect(),
                    model: Some(
                        (0..=300)
                            .map(|i| -15.0 + 0.1 * i as f64)
                            .map(|x| (x, model(x)))
                            .collect(),
                    ),
                    line: d == 5.0,
                }
            })
            .collect()
    }

    #[test]
    fn profiles_plot_is_a_png_of_the_figure_size() {
        assert_drawn("profiles", style::FIGURE_SIZE, 20, |path| {
            profiles(path, "Δy along y = 3", "x (d_g)", &synthetic_profiles())
        });
    }

    #[test]
    fn no_finite_point_is_an_error() {
        assert_refused("profiles_empty", |p| profiles(p, "t", "x", &[]));
        assert_refused("profiles_not_finite", |p| {
            let (label, points) = ("x".into(), vec![(f64::NAN, 1.0, 0.1)]);
            let curve = ProfileCurve {
                label,
                points,
                model: None,
                line: false,
            };
            profiles(p, "t", "x", &[curve])
        });
    }
}
