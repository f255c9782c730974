//! Survival functions of waiting times, `S(t) = P(T >= t)`, side by side on log-linear
//! axes (where an exponential is a straight line) and on log-log axes (where a power law
//! is).

use super::chart::{LegendEntry, LegendSample};
use super::style;
use super::{chart, colour, marks};
use super::{write_atomically, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Name of the vertical axis of both panels.
const Y_LABEL: &str = "P(T ≥ t)";
/// Gap in pixels between the two panels.
const PANEL_GAP: u32 = 30;
/// Dash length and gap of the power-law fit, in pixels.
const DASH: (u32, u32) = (8, 5);

/// One measured survival function of waiting times with its optional fits.
#[derive(Debug, Clone, PartialEq)]
pub struct SurvivalCurve {
    /// Legend text of the series (said once), e.g. "D = 2.5 (N_A > 14): 74 times,
    /// undetermined (p = 0.19)".
    pub label: String,
    /// `(t, S(t))` with `S(t) = P(T >= t)`, the empirical complementary cumulative
    /// distribution, one point per distinct `t`, `S` decreasing, `S(t_min) = 1`.
    pub points: Vec<(f64, f64)>,
    /// The fitted exponential's `S(t)`, as `(t, S)` points over the data's range (drawn as
    /// a solid line in the series colour); `None` when not fitted.
    pub exponential: Option<Vec<(f64, f64)>>,
    /// The fitted power law's `S(t)` (dashed line in the series colour); `None` when not
    /// fitted.
    pub power_law: Option<Vec<(f64, f64)>>,
}

/// Draws the survival functions of waiting times in two panels side by side
/// ([`style::TWO_PANEL_SIZE`] pixels): on the left linear `t` and logarithmic `S`, where
/// an exponential `S(t) = exp(-t/τ)` is a straight line; on the right both axes
/// logarithmic, where a power law `S(t) ∝ t^(1-α)` is. Data as markers (one colour and
/// shape per series), the exponential fit as a solid line and the power-law fit as a
/// dashed line of the series' colour. Both vertical axes are `P(T ≥ t)`, both horizontal
/// ones `x_label` (e.g. `"waiting time t (steps)"`). One legend under the panels names
/// each series once and each fit form drawn once, in black.
///
/// Errors: no point with `t > 0` and `S > 0` ([`PlotError::NoData`]); drawing or writing
/// failures. Points with `t <= 0` or `S <= 0` cannot be shown on the log-log panel and are
/// left out of both.
pub fn survival(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &[SurvivalCurve],
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
    let positive = |points: &[(f64, f64)]| -> Vec<(f64, f64)> {
        points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite() && p.0 > 0.0 && p.1 > 0.0)
            .collect()
    };
    let data: Vec<Vec<(f64, f64)>> = curves.iter().map(|c| positive(&c.points)).collect();
    if data.iter().all(Vec::is_empty) {
        return Err(PlotError::no_data(path, "no waiting time with S > 0"));
    }
    let fit = |f: &Option<Vec<(f64, f64)>>| f.as_deref().map(positive).unwrap_or_default();
    let exps: Vec<Vec<(f64, f64)>> = curves.iter().map(|c| fit(&c.exponential)).collect();
    let powers: Vec<Vec<(f64, f64)>> = curves.iter().map(|c| fit(&c.power_law)).collect();
    let all = || {
        data.iter()
            .flatten()
            .chain(exps.iter().flatten())
            .chain(powers.iter().flatten())
    };
    let (Some((x0, x1)), Some((lx0, lx1)), Some((y0, y1))) = (
        style::padded_range(all().map(|p| p.0).chain([0.0]), 0.03),
        style::log_range(all().map(|p| p.0), 1.3),
        style::log_range(all().map(|p| p.1), 1.3),
    ) else {
        return Err(PlotError::no_data(path, "no waiting time with S > 0"));
    };
    // S never exceeds 1: the top of the axis is just above it.
    let y1 = y1.min(1.3);

    let mut entries: Vec<LegendEntry> = curves
        .iter()
        .enumerate()
        .filter(|(i, _)| !data[*i].is_empty())
        .map(|(i, c)| LegendEntry {
            sample: LegendSample::Marker {
                shape: i,
                colour: colour::curve_colour(i),
            },
            label: c.label.clone(),
        })
        .collect();
    for (fits, dashed, label) in [
        (&exps, false, "exponential fit"),
        (&powers, true, "power-law fit"),
    ] {
        if fits.iter().any(|f| f.len() >= 2) {
            entries.push(LegendEntry {
                sample: LegendSample::Line {
                    colour: BLACK,
                    dashed,
                },
                label: label.to_string(),
            });
        }
    }

    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let (w, h) = style::TWO_PANEL_SIZE;
        let root = crate::plot::canvas(tmp, (w, h));
        let (areas, legend) =
            chart::panels_over_legend(&root, title, &entries, 2, PANEL_GAP).map_err(e)?;
        let (left, right) = (&areas[0], &areas[1]);
        let series = Series {
            data: &data,
            exps: &exps,
            powers: &powers,
        };
        let (linear, log) = (chart::Ticks::Linear, chart::Ticks::log(lx0, lx1));
        draw_panel(left, x_label, x0..x1, linear, (y0, y1), &series).map_err(e)?;
        let x = style::log_axis(lx0, lx1);
        draw_panel(right, x_label, x, log, (y0, y1), &series).map_err(e)?;
        chart::draw_legend_band(&legend, &entries).map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

/// The drawable points of every series: data, exponential and power-law fits.
struct Series<'a> {
    data: &'a [Vec<(f64, f64)>],
    exps: &'a [Vec<(f64, f64)>],
    powers: &'a [Vec<(f64, f64)>],
}

/// One panel: the survival on a logarithmic axis against `x` (linear or logarithmic, as
/// `x_ticks` says), fits and data.
fn draw_panel<DB, X>(
    area: &DrawingArea<DB, Shift>,
    x_label: &str,
    x: X,
    x_ticks: chart::Ticks,
    (y0, y1): (f64, f64),
    series: &Series,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: plotters::coord::ranged1d::AsRangedCoord,
    X::CoordDescType: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut chart = chart::chart_on(area, x, style::log_axis(y0, y1))?;
    chart::draw_axes(
        &mut chart,
        &chart::Axes {
            x_label: Some(x_label),
            y_label: Y_LABEL,
            x_ticks,
            y_ticks: chart::Ticks::log(y0, y1),
            grid: Some(chart::GRID_GREY),
        },
    )?;
    draw_series(&mut chart, series)
}

/// Fits first, markers over them, series by series.
fn draw_series<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    series: &Series,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    for (i, data) in series.data.iter().enumerate() {
        let colour = colour::curve_colour(i);
        let stroke = colour.stroke_width(style::LINE_WIDTH);
        if series.exps[i].len() >= 2 {
            chart.draw_series(LineSeries::new(series.exps[i].iter().copied(), stroke))?;
        }
        if series.powers[i].len() >= 2 {
            chart.draw_series(DashedLineSeries::new(
                series.powers[i].iter().copied(),
                DASH.0,
                DASH.1,
                stroke,
            ))?;
        }
        marks::draw_markers(chart, data, i, colour, None, false)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    /// The empirical `S(t)` of `times`: one point per distinct time.
    fn empirical(times: &mut [f64]) -> Vec<(f64, f64)> {
        times.sort_by(f64::total_cmp);
        let n = times.len() as f64;
        let mut points = Vec::new();
        for (i, &t) in times.iter().enumerate() {
            if i == 0 || t != times[i - 1] {
                points.push((t, (n - i as f64) / n));
            }
        }
        points
    }

    fn curve(t0: f64, t1: f64, s: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        (0..=100)
            .map(|k| {
                let t = t0 * (t1 / t0).powf(k as f64 / 100.0);
                (t, s(t))
            })
            .collect()
    }

    /// A geometric sample of 72 times (mean 12 steps) and a power-law one of 40 times
    /// (`S ∝ t^-0.8` from 1 step), with both fits on the first and the power law only on
    /// the second.
    pub(crate) fn synthetic_survival() -> Vec<SurvivalCurve> {
        let q: f64 = 1.0 - 1.0 / 12.0;
        let mut geometric: Vec<f64> = (0..72)
            .map(|i| {
                let u = (i as f64 + 0.5) / 72.0;
                (u.ln() / q.ln()).ceil().max(1.0)
            })
            .collect();
        let mut power: Vec<f64> = (0..40)
            .map(|i| {
                let u = (i as f64 + 0.5) / 40.0;
                u.powf(-1.0 / 0.8).round()
            })
            .collect();
        let g = empirical(&mut geometric);
        let p = empirical(&mut power);
        let (g0, g1) = (g[0].0, g[g.len() - 1].0);
        let (p0, p1) = (p[0].0, p[p.len() - 1].0);
        vec![
            SurvivalCurve {
                label: "D = 2.5 (N_A > 14): 72 times, exponential (p = 0.41)".into(),
                points: g,
                exponential: Some(curve(g0, g1, |t| (-(t - g0) / 12.0).exp())),
                power_law: Some(curve(g0, g1, |t| (t / g0).powf(-0.9))),
            },
            SurvivalCurve {
                label: "D = 10 (N_A > 40): 40 times, power law (p = 0.03)".into(),
                points: p,
                exponential: None,
                power_law: Some(curve(p0, p1, |t| (t / p0).powf(-0.8))),
            },
        ]
    }

    #[test]
    fn survival_is_a_png_of_two_panels() {
        assert_drawn("survival", style::TWO_PANEL_SIZE, 10, |path| {
            survival(
                path,
                "Waiting times between avalanches",
                "waiting time t (steps)",
                &synthetic_survival(),
            )
        });
    }

    #[test]
    fn survival_without_positive_points_is_refused() {
        assert_refused("survival_empty", |p| survival(p, "t", "t", &[]));
        // A survival of 0 cannot stand on its logarithmic axis, nor a time of 0 on log-log.
        let exponential = Some(vec![(1.0, 1.0), (2.0, 0.5)]);
        assert_refused("survival_unshowable", |p| {
            let (label, points) = ("x".into(), vec![(0.0, 1.0), (3.0, 0.0)]);
            let curve = SurvivalCurve {
                label,
                points,
                exponential,
                power_law: None,
            };
            survival(p, "t", "t", &[curve])
        });
    }
}
