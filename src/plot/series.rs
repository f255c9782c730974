//! Time series against the step number, in stacked panels sharing the step axis.

use super::style;
use super::{chart, colour};
use super::{write_atomically, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Grey level of the panels' grid lines, a shade lighter than a single chart's.
const PANEL_GRID_GREY: u8 = 232;

/// Height of the band above each panel that holds its name.
const PANEL_LABEL_BAND: u32 = 26;

/// One panel: a series `(step, value)` with its own vertical axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Text written in the panel's upper left corner, e.g. `"D = 2.5"`.
    pub label: String,
    /// Name of the vertical axis, e.g. `"N_A"` or `"arch size"`.
    pub y_label: String,
    /// The points `(step, value)`, drawn as a line with small dots.
    pub series: Vec<(f64, f64)>,
    /// Logarithmic vertical axis for counts such as `N_A`: each positive value is drawn as
    /// a stem from the axis, never joined to the next, and each zero (a quiet step) as a
    /// grey tick at the foot of the axis, so no line crosses a step where nothing happened.
    /// Negative values are left out.
    pub log_y: bool,
}

impl Panel {
    /// The panel `label` of a run's avalanche sizes `N_A(k)`, `k = 1, 2, ...`, on a
    /// logarithmic axis.
    pub fn avalanches(label: String, sizes: &[u32]) -> Panel {
        Panel {
            label,
            y_label: "N_A".into(),
            series: sizes
                .iter()
                .enumerate()
                .map(|(i, &n)| ((i + 1) as f64, n as f64))
                .collect(),
            log_y: true,
        }
    }
}

/// Pixel size of a time-series figure with `n_panels` panels.
pub fn time_series_size(n_panels: usize) -> (u32, u32) {
    (
        style::SERIES_WIDTH,
        style::TITLE_HEIGHT + n_panels.max(1) as u32 * style::PANEL_HEIGHT + style::X_LABEL_AREA,
    )
}

/// Draws the panels stacked top to bottom, all on the same step range (the union of the
/// panels' steps), with the axis name `step` under the bottom panel only (e.g. `N_A`
/// against step for the four widths, or the arch size over `N_A`). The figure is
/// [`time_series_size`]`(panels.len())` pixels.
///
/// Errors: no panel, or no drawable point at all ([`PlotError::NoData`]); drawing or
/// writing failures. A panel without points is drawn empty.
pub fn time_series(path: &Path, title: &str, panels: &[Panel]) -> Result<(), PlotError> {
    let usable = |p: &Panel| -> Vec<(f64, f64)> {
        p.series
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!p.log_y || *y > 0.0))
            .collect()
    };
    let data: Vec<Vec<(f64, f64)>> = panels.iter().map(usable).collect();
    let quiet: Vec<Vec<f64>> = panels
        .iter()
        .map(|p| {
            p.series
                .iter()
                .filter(|(x, y)| p.log_y && x.is_finite() && *y == 0.0)
                .map(|p| p.0)
                .collect()
        })
        .collect();
    let Some((x0, x1)) = style::padded_range(
        data.iter()
            .flatten()
            .map(|p| p.0)
            .chain(quiet.iter().flatten().copied()),
        0.01,
    ) else {
        return Err(PlotError::no_data(path, "no drawable point in any panel"));
    };
    let size = time_series_size(panels.len());

    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = chart::page(tmp, size, title).map_err(e)?;
        let body = root.margin(style::TITLE_HEIGHT, 0, 10, 30);
        let (_, body_h) = body.dim_in_pixel();
        let n = panels.len() as u32;
        for (i, panel) in panels.iter().enumerate() {
            let last = i + 1 == panels.len();
            let top = i as u32 * style::PANEL_HEIGHT;
            let height = if last {
                body_h - top
            } else {
                style::PANEL_HEIGHT
            };
            let (w, _) = body.dim_in_pixel();
            let area = body.clone().shrink((0, top), (w, height));
            let colour = colour::curve_colour(if n > 1 { i } else { 0 });
            draw_panel(&area, panel, &data[i], &quiet[i], (x0, x1), last, colour).map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    points: &[(f64, f64)],
    quiet: &[f64],
    (x0, x1): (f64, f64),
    bottom: bool,
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let x_area = if bottom { style::X_LABEL_AREA } else { 28 };
    let mut builder = ChartBuilder::on(area);
    builder
        .x_label_area_size(x_area)
        .y_label_area_size(style::Y_LABEL_AREA)
        .margin_top(PANEL_LABEL_BAND);
    let ys = points.iter().map(|p| p.1);
    // Panels stacked on one step axis: its description under the bottom one only.
    let axes = chart::Axes {
        x_label: bottom.then_some("step"),
        y_label: &panel.y_label,
        x_ticks: chart::Ticks::Linear,
        y_ticks: chart::Ticks::Linear,
        grid: Some(PANEL_GRID_GREY),
    };
    let line = colour.stroke_width(1);
    let dot = colour.filled();
    if panel.log_y {
        let (y0, y1) = style::log_range(ys, 1.5).unwrap_or((0.5, 10.0));
        let mut chart = builder.build_cartesian_2d(x0..x1, style::log_axis(y0, y1))?;
        chart::draw_axes(
            &mut chart,
            &chart::Axes {
                y_ticks: chart::Ticks::log(y0, y1),
                ..axes
            },
        )?;
        chart.draw_series(
            points
                .iter()
                .map(|&(x, y)| PathElement::new(vec![(x, y0), (x, y)], line)),
        )?;
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 2, dot)))?;
        // A quiet step is a short grey tick standing on the axis: seen, and never read as
        // an avalanche.
        let foot = y0 * (y1 / y0).powf(0.03);
        let grey = RGBColor(150, 150, 150).stroke_width(1);
        chart.draw_series(
            quiet
                .iter()
                .map(|&x| PathElement::new(vec![(x, y0), (x, foot)], grey)),
        )?;
    } else {
        let (y0, y1) = style::padded_range(ys.chain([0.0]), 0.06).unwrap_or((0.0, 1.0));
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
        chart::draw_axes(&mut chart, &axes)?;
        chart.draw_series(LineSeries::new(points.iter().copied(), line))?;
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 2, dot)))?;
    }
    // The panel's name sits in the band above its plotting area, clear of the data.
    let label_style = style::legend_font().pos(Pos::new(HPos::Left, VPos::Center));
    let label = if panel.log_y && !quiet.is_empty() {
        format!(
            "{}; {} steps with {} = 0: grey ticks at the foot",
            panel.label,
            quiet.len(),
            panel.y_label
        )
    } else {
        panel.label.clone()
    };
    area.draw_text(
        &label,
        &label_style,
        (style::Y_LABEL_AREA as i32 + 4, PANEL_LABEL_BAND as i32 / 2),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    pub(crate) fn synthetic_panels() -> Vec<Panel> {
        [2.5, 5.0, 7.5, 10.0]
            .iter()
            .enumerate()
            .map(|(j, &d)| Panel {
                label: format!("D = {d}"),
                y_label: "N_A".into(),
                series: (1..=160)
                    .map(|k| {
                        let burst = if (k * (j + 3)) % 23 == 0 { 300.0 } else { 0.0 };
                        (k as f64, 5.0 + d * ((k as f64 * 0.37).sin() + 1.0) + burst)
                    })
                    .collect(),
                log_y: j % 2 == 1,
            })
            .collect()
    }

    #[test]
    fn stacked_panels_make_a_png_of_the_announced_size() {
        let dir = out_dir("series");
        let path = dir.join("series.png");
        let panels = synthetic_panels();
        time_series(&path, "N_A against step", &panels).unwrap();
        assert_eq!(png_size(&path), time_series_size(4));
        assert!(distinct_colours(&path) > 10);
        no_temporary_left(&dir);
    }

    #[test]
    fn log_panel_without_positive_values_is_empty_not_an_error() {
        let dir = out_dir("series_log");
        let path = dir.join("s.png");
        let panels = vec![
            Panel {
                label: "a".into(),
                y_label: "N_A".into(),
                series: vec![(0.0, 0.0), (1.0, -1.0)],
                log_y: true,
            },
            Panel {
                label: "b".into(),
                y_label: "arch size".into(),
                series: vec![(0.0, 3.0), (1.0, 0.0)],
                log_y: false,
            },
        ];
        time_series(&path, "t", &panels).unwrap();
        assert_eq!(png_size(&path), time_series_size(2));
        // A quiet step alone is something to show (a tick at the foot of the axis)...
        time_series(&path, "t", &panels[..1]).unwrap();
        // ...a negative count is not.
        let negative = Panel {
            series: vec![(1.0, -1.0)],
            ..panels[0].clone()
        };
        assert_no_data(time_series(&path, "t", &[negative]));
        assert_no_data(time_series(&path, "t", &[]));
    }
}
