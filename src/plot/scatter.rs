//! A fitted parameter (e.g. `gamma_0` or `D_p`) against the intruder width.

use super::chart::{LegendEntry, LegendSample};
use super::style;
use super::{chart, colour, marks};
use super::{write_atomically, PlotError};
use crate::analysis::avalanches::change_point::StepChange;
use plotters::chart::DualCoordChartContext;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One fit region's fitted parameter against the intruder width.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionSeries {
    /// Name of the fit region in the legend (said once for all panels).
    pub label: String,
    /// `(D, value, uncertainty)`, `D` in `d_g`; an uncertainty that is not finite draws no
    /// error bar.
    pub points: Vec<(f64, f64, f64)>,
}

/// Horizontal distance in `d_g` between the points of neighbouring regions at one `D`, so
/// that their error bars stay apart.
const REGION_OFFSET: f64 = 0.12;
/// Gap in pixels between neighbouring panels.
const PANEL_GAP: u32 = 30;

/// A region's points in one panel: `(region index, (D set apart, value, uncertainty))`.
type PlacedRegion = (usize, Vec<(f64, f64, f64)>);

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
        None,
    )
}

/// A share (`0` to `1`) drawn beside a parameter on an axis of its own at the right.
#[derive(Debug, Clone, Copy)]
pub struct Share<'a> {
    /// The right axis's name, also its legend entry.
    pub label: &'a str,
    /// `(x, share, error)`; points with a non-finite share are left out.
    pub points: &'a [(f64, f64, f64)],
}

/// Top of a share's axis: a little above 1, so that a share of 1 is not drawn on the frame.
const SHARE_TOP: f64 = 1.05;

/// Draws `(x, value, uncertainty)` points as markers with error bars against any scene
/// quantity `x` (a swept field), axes `x_label` and `y_label`; the horizontal axis starts at
/// 0 when every `x` is positive, the vertical one includes 0 when all values have one sign.
/// With a fitted `step`, its two plateaus are drawn as lines, the change point as a dashed
/// vertical line and its one-sigma interval as a shaded band, all named in a legend.
/// With a `share`, it is drawn on a second axis at the right, from 0 to 1 (e.g. the share
/// of rest states with an arch beside the tail exponent, the study's figure 4c): its points
/// hollow squares of another colour with error bars, named in the legend.
///
/// Errors: no finite point of the parameter ([`PlotError::NoData`]); drawing or writing
/// failures.
pub fn parameter_vs(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64, f64)],
    step: Option<&StepChange>,
    share: Option<Share>,
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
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
        let root = chart::page(tmp, style::FIGURE_SIZE, title).map_err(e)?;
        let area = chart::body(&root);
        let axes = chart::Axes::linear(x_label, y_label);
        match share {
            None => {
                let mut chart = chart::chart_on(&area, x0..x1, y0..y1).map_err(e)?;
                chart::draw_axes(&mut chart, &axes).map_err(e)?;
                draw_parameter(&mut chart, &data, None, step, (y0, y1)).map_err(e)?;
                if step.is_some() {
                    chart::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(e)?;
                }
            }
            Some(share) => {
                // The second axis takes the right label band before the first axes are
                // drawn, so that their labels stay on the left.
                let right = style::Y_LABEL_AREA;
                let mut chart = chart::chart_with_right_on(&area, (x0..x1, y0..y1), right)
                    .map_err(e)?
                    .set_secondary_coord(x0..x1, 0.0..SHARE_TOP);
                chart::draw_axes(&mut chart, &axes).map_err(e)?;
                let label = format!("{y_label} (left axis)");
                draw_parameter(&mut chart, &data, Some(&label), step, (y0, y1)).map_err(e)?;
                draw_share(&mut chart, share).map_err(e)?;
                chart::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(e)?;
            }
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

/// The parameter's error bars and markers (named `label` in the legend, if given), and the
/// step fitted to it (its interval, the change and the two plateaus, each named).
fn draw_parameter<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    data: &[(f64, f64, f64)],
    label: Option<&str>,
    step: Option<&StepChange>,
    (y0, y1): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let colour = colour::curve_colour(0);
    marks::draw_error_bars(chart, data, colour)?;
    let markers: Vec<(f64, f64)> = data.iter().map(|p| (p.0, p.1)).collect();
    marks::draw_markers(chart, &markers, 0, colour, label, false)?;
    if let Some(s) = step {
        let fit = colour::curve_colour(1);
        let (lo, hi) = (s.location_low, s.location_high);
        if lo.is_finite() && hi.is_finite() && hi > lo {
            chart
                .draw_series([Rectangle::new([(lo, y0), (hi, y1)], fit.mix(0.15).filled())])?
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
            ))?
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
            ])?
            .label(format!(
                "plateaus {} and {}",
                style::format_with_error(s.below.0, s.below.1),
                style::format_with_error(s.above.0, s.above.1)
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], fit.stroke_width(3)));
    }
    Ok(())
}

/// The share on the right axis: its name, error bars and hollow squares, and its legend
/// entry.
fn draw_share<'a, DB: DrawingBackend + 'a>(
    chart: &mut DualCoordChartContext<
        'a,
        DB,
        Cartesian2d<RangedCoordf64, RangedCoordf64>,
        Cartesian2d<RangedCoordf64, RangedCoordf64>,
    >,
    share: Share,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart::draw_right_axis(chart, share.label)?;
    let points: Vec<(f64, f64, f64)> = share
        .points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let colour = colour::curve_colour(2);
    let line = colour.stroke_width(1);
    let bars = points.iter().filter(|p| p.2.is_finite() && p.2 > 0.0);
    chart.draw_secondary_series(bars.map(|&(x, y, e)| {
        PathElement::new(vec![(x, (y - e).max(0.0)), (x, (y + e).min(1.0))], line)
    }))?;
    let s = style::MARKER_SIZE;
    let square = colour.stroke_width(2);
    chart
        .draw_secondary_series(
            points
                .iter()
                .map(|p| EmptyElement::at((p.0, p.1)) + Rectangle::new([(-s, -s), (s, s)], square)),
        )?
        .label(format!("{} (right axis)", share.label))
        .legend(move |(x, y)| Rectangle::new([(x - s, y - s), (x + s, y + s)], square));
    Ok(())
}

/// Draws fitted parameters per fit region against the intruder width, one panel per
/// parameter side by side (e.g. `γ₀ (d_g)` and `D_p`): each `(name of the vertical axis,
/// regions)` a panel with axis `D (d_g)`, each region a colour and marker shape (the same
/// in every panel, matched by label) with error bars. At one `D` the regions' points are
/// set [`REGION_OFFSET`] apart horizontally, centred on `D`, so that no error bar hides
/// another. A vertical axis includes 0 when all of its values share a sign. One legend
/// under the panels names each region once. The figure is [`style::TWO_PANEL_SIZE`] for
/// two panels, 700 pixels wider for each further one.
///
/// Errors: no finite point in any panel ([`PlotError::NoData`]); drawing or writing
/// failures. A panel without finite points is drawn empty.
pub fn regions_vs_width(
    path: &Path,
    title: &str,
    panels: &[(String, Vec<RegionSeries>)],
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
    // Regions in the order they first appear; region j keeps colour and shape j.
    let mut labels: Vec<&str> = Vec::new();
    for (_, regions) in panels {
        for r in regions {
            if !labels.contains(&r.label.as_str()) {
                labels.push(&r.label);
            }
        }
    }
    let n = labels.len();
    let half_spread = REGION_OFFSET * (n.max(3) - 1) as f64 / 2.0;
    let offset = |j: usize| {
        if n > 1 {
            -half_spread + 2.0 * half_spread * j as f64 / (n - 1) as f64
        } else {
            0.0
        }
    };
    // Per panel: (y axis name, [(region index, shifted points)]).
    let data: Vec<(&str, Vec<PlacedRegion>)> = panels
        .iter()
        .map(|(y_label, regions)| {
            let series = regions
                .iter()
                .map(|r| {
                    let j = labels.iter().position(|l| *l == r.label).unwrap_or(0);
                    let points = r
                        .points
                        .iter()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .map(|&(d, v, e)| (d + offset(j), v, e))
                        .collect();
                    (j, points)
                })
                .collect();
            (y_label.as_str(), series)
        })
        .collect();
    let mut drawn = vec![false; n];
    for (_, series) in &data {
        for (j, points) in series {
            drawn[*j] |= !points.is_empty();
        }
    }
    if !drawn.iter().any(|&d| d) {
        return Err(PlotError::no_data(path, "no finite point"));
    }
    let x_max = data
        .iter()
        .flat_map(|(_, s)| s.iter().flat_map(|(_, p)| p.iter().map(|p| p.0)))
        .fold(f64::NEG_INFINITY, f64::max);
    let x_min = data
        .iter()
        .flat_map(|(_, s)| s.iter().flat_map(|(_, p)| p.iter().map(|p| p.0)))
        .fold(f64::INFINITY, f64::min);
    let (x_lo, x1) = style::padded_range([x_min, x_max, 0.0].into_iter(), 0.08)
        .expect("finite points were found");
    let x0 = if x_min >= 0.0 { 0.0 } else { x_lo };
    let entries: Vec<LegendEntry> = labels
        .iter()
        .enumerate()
        .filter(|(j, _)| drawn[*j])
        .map(|(j, l)| LegendEntry {
            sample: LegendSample::Marker {
                shape: j,
                colour: colour::curve_colour(j),
            },
            label: l.to_string(),
        })
        .collect();
    let (w, h) = style::TWO_PANEL_SIZE;
    let w = w + 700 * (panels.len().max(2) as u32 - 2);

    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = crate::plot::canvas(tmp, (w, h));
        let (areas, legend) =
            chart::panels_over_legend(&root, title, &entries, data.len() as u32, PANEL_GAP)
                .map_err(e)?;
        for (area, (y_label, series)) in areas.iter().zip(&data) {
            draw_region_panel(area, y_label, (x0, x1), series).map_err(e)?;
        }
        chart::draw_legend_band(&legend, &entries).map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

/// One panel of [`regions_vs_width`]: `series` are `(region index, points)` already set
/// apart horizontally.
fn draw_region_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    y_label: &str,
    (x0, x1): (f64, f64),
    series: &[PlacedRegion],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let err = |e: f64| if e.is_finite() { e.abs() } else { 0.0 };
    let points = || series.iter().flat_map(|(_, p)| p.iter());
    let all_positive = points().all(|p| p.1 >= 0.0);
    let all_negative = points().all(|p| p.1 <= 0.0);
    let ys = points()
        .flat_map(|p| [p.1 - err(p.2), p.1 + err(p.2)])
        .chain((all_positive || all_negative).then_some(0.0));
    let (mut y0, mut y1) = style::padded_range(ys, 0.1).unwrap_or((0.0, 1.0));
    // A sign shared by all values: the axis starts at 0 unless an error bar crosses it.
    if all_positive && points().all(|p| p.1 - err(p.2) >= 0.0) {
        y0 = 0.0;
    } else if all_negative && points().all(|p| p.1 + err(p.2) <= 0.0) {
        y1 = 0.0;
    }
    let mut chart = chart::chart_on(area, x0..x1, y0..y1)?;
    chart::draw_axes(
        &mut chart,
        &chart::Axes::linear(&style::length_label("D"), y_label),
    )?;
    for (j, points) in series {
        let colour = colour::curve_colour(*j);
        marks::draw_error_bars(&mut chart, points, colour)?;
        let markers: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
        marks::draw_markers(&mut chart, &markers, *j, colour, None, false)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    /// The exponent with the arch share on its own axis draws both, the second in its own
    /// colour, and is refused without a finite exponent however many shares it has.
    #[test]
    fn a_share_on_a_second_axis_is_drawn_beside_the_parameter() {
        let alpha = [
            (2.5, 1.66, 0.04),
            (5.0, 2.0, 0.03),
            (7.5, 2.19, 0.09),
            (10.0, 2.56, 0.13),
        ];
        let arches = [
            (2.5, 0.65, 0.03),
            (5.0, 0.22, 0.02),
            (7.5, 0.01, 0.01),
            (10.0, 0.0, 0.0),
        ];
        let share = Share {
            label: "share of states with an arch",
            points: &arches,
        };
        let path = assert_drawn("share", style::FIGURE_SIZE, 5, |p| {
            parameter_vs(p, "α and arches", "D (d_g)", "α", &alpha, None, Some(share))
        });
        let img = image::open(&path).unwrap().to_rgb8();
        let second = colour::curve_colour(2);
        assert!(
            img.pixels().any(|p| p.0 == [second.0, second.1, second.2]),
            "the share's colour is drawn"
        );
        assert_no_data(parameter_vs(
            &path,
            "t",
            "x",
            "y",
            &[(f64::NAN, 1.0, 0.1)],
            None,
            Some(share),
        ));
    }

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
        assert_no_data(parameter_vs_width(&path, "t", "y", &[(f64::NAN, 1.0, 0.1)]));
        no_temporary_left(&dir);
    }

    #[test]
    fn regions_against_width_make_one_png_of_side_by_side_panels() {
        let dir = out_dir("regions");
        let path = dir.join("regions.png");
        let widths = [2.5, 5.0, 7.5, 10.0];
        let regions = |scale: f64, err: f64| -> Vec<RegionSeries> {
            ["core (|x| < D)", "flank (D < |x| < 3D)", "far field"]
                .iter()
                .enumerate()
                .map(|(j, name)| RegionSeries {
                    label: name.to_string(),
                    points: widths
                        .iter()
                        .map(|&d| {
                            let v = scale * (0.3 + 0.06 * d) * (1.0 - 0.25 * j as f64);
                            (d, v, err * (1.0 + 0.3 * j as f64))
                        })
                        .collect(),
                })
                .collect()
        };
        let panels = vec![
            ("γ₀ (d_g)".to_string(), regions(1.0, 0.06)),
            (style::length_label("D_p"), regions(4.0, 0.3)),
        ];
        regions_vs_width(&path, "Kinematic fit per region against D", &panels).unwrap();
        assert_eq!(png_size(&path), style::TWO_PANEL_SIZE);
        assert!(distinct_colours(&path) > 10);
        let empty = vec![("γ₀".to_string(), Vec::new())];
        assert_no_data(regions_vs_width(&path, "t", &empty));
        no_temporary_left(&dir);
    }
}
