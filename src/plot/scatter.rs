//! A fitted parameter (e.g. `gamma_0` or `D_p`) against the intruder width.

use super::style;
use super::{write_atomically, PlotError};
use crate::analysis::change_point::StepChange;
use plotters::prelude::*;
use std::path::Path;

/// Draws `(D, value, uncertainty)` points as markers with error bars against the intruder
/// width, axis `D (d_g)` and `y_label` ([`style::FIGURE_SIZE`] pixels). The vertical axis
/// includes 0 when all values have one sign, so that the size of a trend can be judged.
///
/// Errors: no finite point ([`PlotError::NoData`]); drawing or writing failures.
pub fn parameter_vs_width(
    path: &Path,
    title: &str,
    y_label: &str,
    points: &[(f64, f64, f64)],
) -> Result<(), PlotError> {
    parameter_vs(
        path,
        title,
        &style::length_label("D"),
        y_label,
        points,
        None,
    )
}

/// Draws `(x, value, uncertainty)` points as markers with error bars against any scene
/// quantity `x` (a swept field), axes `x_label` and `y_label`; the horizontal axis starts at
/// 0 when every `x` is positive, the vertical one includes 0 when all values have one sign.
/// With a fitted `step`, its two plateaus are drawn as lines, the change point as a dashed
/// vertical line and its one-sigma interval as a shaded band, all named in a legend.
///
/// Errors: no finite point ([`PlotError::NoData`]); drawing or writing failures.
pub fn parameter_vs(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64, f64)],
    step: Option<&StepChange>,
) -> Result<(), PlotError> {
    let data: Vec<(f64, f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let err = |e: f64| if e.is_finite() { e.abs() } else { 0.0 };
    let same_sign = data.iter().all(|p| p.1 >= 0.0) || data.iter().all(|p| p.1 <= 0.0);
    let zero = if same_sign { vec![0.0] } else { Vec::new() };
    let xs = data.iter().map(|p| p.0).chain([0.0]);
    let ys = data
        .iter()
        .flat_map(|p| [p.1 - err(p.2), p.1 + err(p.2)])
        .chain(zero);
    if data.is_empty() {
        return Err(PlotError::no_data(path, "no finite point"));
    }
    let (Some((x_lo, x1)), Some((y0, y1))) =
        (style::padded_range(xs, 0.1), style::padded_range(ys, 0.1))
    else {
        return Err(PlotError::no_data(path, "no finite point"));
    };
    let x0 = if data.iter().all(|p| p.0 >= 0.0) {
        0.0
    } else {
        x_lo
    };
    let y0 = if same_sign && y0 < 0.0 && data.iter().all(|p| p.1 >= 0.0) {
        0.0
    } else {
        y0
    };

    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = BitMapBackend::new(tmp, style::FIGURE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        style::draw_title(&root, title).map_err(e)?;
        let area = root.margin(style::TITLE_HEIGHT, 10, 10, 30);
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(style::X_LABEL_AREA)
            .y_label_area_size(style::Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(230, 230, 230))
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&style::tick_label)
            .y_label_formatter(&style::tick_label)
            .label_style(style::tick_font())
            .axis_desc_style(style::label_font())
            .draw()
            .map_err(e)?;
        let colour = style::curve_colour(0);
        style::draw_error_bars(&mut chart, &data, colour).map_err(e)?;
        let markers: Vec<(f64, f64)> = data.iter().map(|p| (p.0, p.1)).collect();
        style::draw_markers(&mut chart, &markers, 0, colour, None, false).map_err(e)?;
        if let Some(s) = step {
            let fit = style::curve_colour(1);
            let (lo, hi) = (s.location_low, s.location_high);
            if lo.is_finite() && hi.is_finite() && hi > lo {
                chart
                    .draw_series([Rectangle::new([(lo, y0), (hi, y1)], fit.mix(0.15).filled())])
                    .map_err(e)?
                    .label(format!("change point, 16-84% interval {lo:.2}-{hi:.2}"))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 18, y + 5)], fit.mix(0.15).filled())
                    });
            }
            let x_min = data.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
            let x_max = data.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
            chart
                .draw_series(DashedLineSeries::new(
                    [(s.location, y0), (s.location, y1)],
                    6,
                    4,
                    fit.stroke_width(2),
                ))
                .map_err(e)?
                .label(format!("change at {:.2}", s.location))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], fit.stroke_width(2)));
            chart
                .draw_series([
                    PathElement::new(
                        [(x_min, s.below.0), (s.location, s.below.0)],
                        fit.stroke_width(3),
                    ),
                    PathElement::new(
                        [(s.location, s.above.0), (x_max, s.above.0)],
                        fit.stroke_width(3),
                    ),
                ])
                .map_err(e)?
                .label(format!(
                    "plateaus {} and {}",
                    style::format_with_error(s.below.0, s.below.1),
                    style::format_with_error(s.above.0, s.above.1)
                ))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], fit.stroke_width(3)));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(120, 120, 120))
                .label_font(style::legend_font())
                .draw()
                .map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    #[test]
    fn parameter_plot_is_a_png_of_the_figure_size() {
        let dir = out_dir("scatter");
        let path = dir.join("gamma0.png");
        let points = [
            (2.5, 0.42, 0.05),
            (5.0, 0.61, 0.04),
            (7.5, 0.7, 0.06),
            (10.0, 0.78, 0.03),
        ];
        parameter_vs_width(&path, "γ₀ against D", "γ₀", &points).unwrap();
        assert_eq!(png_size(&path), style::FIGURE_SIZE);
        assert!(distinct_colours(&path) > 5);
        assert!(matches!(
            parameter_vs_width(&path, "t", "y", &[(f64::NAN, 1.0, 0.1)]),
            Err(PlotError::NoData { .. })
        ));
        no_temporary_left(&dir);
    }
}
