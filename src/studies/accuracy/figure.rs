//! `speed_vs_error.png`: wall time per step against each error, one panel per error.

use super::{AccuracyReport, ERROR_NAMES};
use crate::plot::{chart, colour};
use crate::plot::{style, write_atomically, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Width of the key of rung numbers and names, pixels.
const KEY_WIDTH: u32 = 300;

/// Log range covering `values` (positive, finite), padded by a fraction of a decade.
fn log_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    let (lo, hi) = if hi / lo < 3.0 {
        let mid = (lo * hi).sqrt();
        (mid / 2.0, mid * 2.0)
    } else {
        (lo, hi)
    };
    // plotters' log scale puts its key points from the first power of ten in the range on,
    // none below it: the start goes down to just below a power of ten (10^-2 computed is
    // not always at or above 0.01, hence the 0.999) unless that would leave more than 0.7
    // of a decade empty; then it is rounded to one significant digit, and the labels begin
    // at the power of ten just above it. The end on one significant digit.
    let (lo, hi) = (lo / 1.6, hi * 1.6);
    let unit = |v: f64| 10f64.powf(v.log10().floor());
    let start = if lo / unit(lo) <= 5.0 {
        0.999 * unit(lo)
    } else {
        (lo / unit(lo)).floor() * unit(lo)
    };
    Some((start, (hi / unit(hi)).ceil() * unit(hi)))
}

/// Draws wall time per step against each error, eight panels, log axes, points numbered by
/// rung with the key of numbers and names beside the panels (a full ladder puts a dozen
/// points within a factor of two in wall time, where names would overprint one another),
/// the noise floor as a dashed line. An error of 0 (the reference against itself) or
/// NaN (a fit that failed) is not drawn.
pub fn speed_vs_error(path: &Path, report: &AccuracyReport) -> Result<(), PlotError> {
    let size = (2400u32 + KEY_WIDTH, 1100u32);
    let xs = || report.rungs.iter().map(|r| r.median_step_wall_time * 1e3);
    // Room on the right for the number of the slowest point.
    let Some(x_range) = log_range(xs().chain(xs().map(|x| 1.5 * x))) else {
        return Err(PlotError::no_data(path, "no wall time"));
    };
    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = crate::plot::canvas(tmp, size);
        root.fill(&WHITE).map_err(e)?;
        chart::draw_title(
            &root,
            &format!(
                "Speed against error: {} × {} steps per setting; dashed: noise floor",
                report.runs_per_setting(),
                report.steps
            ),
        )
        .map_err(e)?;
        let area = root.margin(style::TITLE_HEIGHT, 5, 5, 5);
        let (area, key) = area.split_horizontally(size.0 - KEY_WIDTH - 10);
        draw_key(&key, report).map_err(e)?;
        for (q, panel) in area.split_evenly((2, 4)).iter().enumerate() {
            draw_panel(panel, report, q, x_range).map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

/// The key: each rung's number and name, marked where it is outside the noise floor.
fn draw_key<DB: DrawingBackend>(
    key: &DrawingArea<DB, Shift>,
    report: &AccuracyReport,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let line = 26;
    key.draw(&Text::new("rungs", (10, 40), style::label_font()))?;
    for (k, r) in report.rungs.iter().enumerate() {
        let within = if r.within(&report.noise_floor) {
            ""
        } else {
            "  (outside)"
        };
        key.draw(&Text::new(
            format!("{:>2}  {}{within}", k + 1, r.rung.name),
            (10, 40 + line * (k as i32 + 1)),
            style::tick_font(),
        ))?;
    }
    Ok(())
}

/// The panel of error `q`: every rung's point (wall time, error) numbered as in the key,
/// and the noise floor dashed. Long because a plotters chart is built and configured in
/// one chain of calls, then drawn in three layers.
fn draw_panel<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    report: &AccuracyReport,
    q: usize,
    (x0, x1): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let floor = report.noise_floor.values()[q];
    // (wall time, error, index of the rung in the key)
    let points: Vec<(f64, f64, usize)> = report
        .rungs
        .iter()
        .enumerate()
        .map(|(k, r)| (r.median_step_wall_time * 1e3, r.errors.values()[q], k))
        .filter(|p| p.1.is_finite() && p.1 > 0.0)
        .collect();
    let ys = points.iter().map(|p| p.1).chain([floor]);
    let (y0, y1) = log_range(ys).unwrap_or((1e-3, 1.0));
    let mut chart = ChartBuilder::on(panel)
        .margin(12)
        .caption(ERROR_NAMES[q], style::label_font())
        .x_label_area_size(style::X_LABEL_AREA)
        .y_label_area_size(style::Y_LABEL_AREA)
        .build_cartesian_2d(
            crate::plot::style::log_axis(x0, x1),
            crate::plot::style::log_axis(y0, y1),
        )?;
    let (xd, yd) = ((x1 / x0).log10(), (y1 / y0).log10());
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(230, 230, 230))
        .x_desc("wall time per step, median (ms)")
        .y_desc("error against the reference")
        // Ask for many key points: plotters' log scale otherwise puts none below the
        // first power of ten, and the formatter keeps only 1, 2, 5 of each decade.
        .x_labels(40)
        .y_labels(40)
        .x_label_formatter(&|v| style::log_tick_label(*v, xd))
        .y_label_formatter(&|v| style::log_tick_label(*v, yd))
        .label_style(style::tick_font())
        .axis_desc_style(style::label_font())
        .draw()?;
    if floor.is_finite() && floor > 0.0 {
        chart.draw_series(DashedLineSeries::new(
            [(x0, floor), (x1, floor)],
            10,
            6,
            ShapeStyle::from(&colour::curve_colour(1)).stroke_width(2),
        ))?;
    }
    if points.is_empty() {
        // Log axes cannot show a 0: say why the panel is empty (on a wide intruder
        // no run has an arch, so every rung agrees with the reference exactly).
        chart.plotting_area().draw(&Text::new(
            "every rung: 0 or not measurable",
            ((x0 * x1).sqrt() / 2.0, (y0 * y1).sqrt()),
            style::label_font(),
        ))?;
    }
    let colour = colour::curve_colour(0);
    chart.draw_series(points.iter().map(|p| {
        EmptyElement::at((p.0, p.1))
            + Circle::new((0, 0), style::MARKER_SIZE, colour.filled())
            // Above and below by turns, so that close points keep legible names.
            + Text::new(
                (p.2 + 1).to_string(),
                (7, if p.2 % 2 == 0 { -18 } else { 2 }),
                style::tick_font(),
            )
    }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::scene::Solver;
    use crate::studies::accuracy::{Errors, Rung, RungReport};

    #[test]
    fn speed_vs_error_draws_a_report() {
        let rung = |name: &str, ms: f64, e: f64| RungReport {
            rung: Rung {
                name: name.into(),
                solver: Solver::default(),
            },
            median_step_wall_time: ms / 1e3,
            total_wall_time: 1.0,
            median_substeps: 40.0,
            max_overlap: 0.04,
            mean_overlap: 0.004,
            max_rest_speed: 0.9,
            median_rest_speed: 0.3,
            unsettled_steps: 0,
            steps: 10,
            runs: 2,
            errors: Errors::from_values([e; crate::studies::accuracy::ERRORS]),
        };
        let report = AccuracyReport {
            rungs: vec![
                rung("reference", 2900.0, 0.0),
                rung("default", 430.0, 0.03),
                rung("fast", 280.0, 0.05),
                rung("slow", 700.0, 0.01),
            ],
            noise_floor: Errors::from_values([0.2, 0.15, 0.05, 0.1, 0.08, 0.3, 0.05, 0.1]),
            seeds: 2,
            steps: 10,
            wall_time: 1.0,
            packings: crate::studies::accuracy::table::packings_line(false).into(),
            reference: String::new(),
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("speed_vs_error.png");
        speed_vs_error(&path, &report).unwrap();
        if let Ok(keep) = std::env::var("INTRUDER_KEEP_TEST_FIGURE") {
            std::fs::copy(&path, keep).unwrap();
        }
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let files = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(files, 1, "only the figure, no temporary file left");
    }
}
