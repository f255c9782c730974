//! The frame every 2D figure starts from: its page (the canvas, white, with the title),
//! its axes (the label bands, the mesh and the tick labels, linear or logarithmic), and
//! its legend (in the corner clear of the data, or in a band of its own above panels).

use super::marks::marker_polygon;
use super::style::{
    label_font, legend_font, log_tick_label, tick_font, tick_label, FONT, LINE_WIDTH, MARKER_SIZE,
    TITLE_FONT, TITLE_HEIGHT, X_LABEL_AREA, Y_LABEL_AREA,
};
use plotters::chart::SeriesLabelPosition;
use plotters::coord::ranged1d::AsRangedCoord;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The legend corner holding the fewest data points; `normalised` are the points mapped
/// to `[0, 1]^2` over the axes (log axes in log space). Ties go to the upper right.
pub(crate) fn legend_position(normalised: &[(f64, f64)]) -> SeriesLabelPosition {
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let count = |right: bool, upper: bool| {
        normalised
            .iter()
            .filter(|(x, y)| {
                let in_x = if right { *x > 0.55 } else { *x < 0.45 };
                let in_y = if upper { *y > 0.6 } else { *y < 0.4 };
                in_x && in_y
            })
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (position, right, upper) in corners {
        let c = count(right, upper);
        if c < best.0 {
            best = (c, position);
        }
    }
    best.1
}

/// What a legend entry shows before its text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LegendSample {
    /// A data marker as drawn by [`draw_markers`].
    Marker { shape: usize, colour: RGBColor },
    /// A line, solid or dashed.
    Line { colour: RGBColor, dashed: bool },
}

/// One entry of a legend band: its sample and its text.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    pub sample: LegendSample,
    pub label: String,
}

/// Width of the sample of a legend entry, the gap after it, between columns, and the
/// height of a row, in pixels.
pub(crate) const LEGEND_SAMPLE: u32 = 30;

pub(crate) const LEGEND_SAMPLE_GAP: u32 = 8;

pub(crate) const LEGEND_COLUMN_GAP: u32 = 40;

pub(crate) const LEGEND_ROW: u32 = 28;

pub(crate) const LEGEND_PAD: u32 = 8;

/// Space above a legend band, between it and the axis names of the panels.
pub(crate) const LEGEND_TOP_GAP: u32 = 12;

/// Columns, column width and rows of a legend band of `entries` across `width` pixels:
/// as many equal columns as fit, filled row by row.
pub(crate) fn legend_grid<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: u32,
) -> Result<(u32, u32, u32), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = legend_font();
    let mut text = 0;
    for entry in entries {
        text = text.max(area.estimate_text_size(&entry.label, &font)?.0);
    }
    let column = LEGEND_SAMPLE + LEGEND_SAMPLE_GAP + text + LEGEND_COLUMN_GAP;
    let columns = ((width + LEGEND_COLUMN_GAP) / column).clamp(1, entries.len().max(1) as u32);
    let rows = (entries.len() as u32).div_ceil(columns);
    Ok((columns, column, rows))
}

/// The layout of a figure of `panels` side by side under `title`, with one legend band of
/// `entries` beneath them: fills the root, draws the title, and returns the panels' areas
/// (left to right, `gap` pixels apart) and the legend's area.
#[allow(clippy::type_complexity)]
pub(crate) fn panels_over_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[LegendEntry],
    panels: u32,
    gap: u32,
) -> Result<
    (Vec<DrawingArea<DB, Shift>>, DrawingArea<DB, Shift>),
    DrawingAreaErrorKind<DB::ErrorType>,
> {
    let (w, _) = root.dim_in_pixel();
    root.fill(&WHITE)?;
    draw_title(root, title)?;
    let band = legend_band_height(root, entries, w - 40)?;
    let body = root.margin(TITLE_HEIGHT, 10, 20, 20);
    let (bw, bh) = body.dim_in_pixel();
    let ph = bh.saturating_sub(band);
    let k = panels.max(1);
    let pw = bw.saturating_sub(gap * (k - 1)) / k;
    let areas = (0..k)
        .map(|i| body.clone().shrink((i * (pw + gap), 0), (pw, ph)))
        .collect();
    Ok((areas, body.clone().shrink((0, ph), (bw, band))))
}

/// Height in pixels of a legend band holding `entries` across `width` pixels (0 without
/// entries); `area` only measures the text.
pub(crate) fn legend_band_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: u32,
) -> Result<u32, DrawingAreaErrorKind<DB::ErrorType>> {
    if entries.is_empty() {
        return Ok(0);
    }
    let (_, _, rows) = legend_grid(area, entries, width)?;
    Ok(LEGEND_TOP_GAP + rows * LEGEND_ROW + 2 * LEGEND_PAD)
}

/// Draws a legend outside the plots, filling `area` (a band under the panels): the
/// entries in equal columns, row by row, centred, each said once.
pub(crate) fn draw_legend_band<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    if entries.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let (columns, column, _) = legend_grid(area, entries, w)?;
    let used = columns * column - LEGEND_COLUMN_GAP;
    let left = w.saturating_sub(used) as i32 / 2;
    let font = legend_font().pos(Pos::new(HPos::Left, VPos::Center));
    for (i, entry) in entries.iter().enumerate() {
        let (c, r) = (i as u32 % columns, i as u32 / columns);
        let x = left + (c * column) as i32;
        let y = (LEGEND_TOP_GAP + LEGEND_PAD + r * LEGEND_ROW + LEGEND_ROW / 2) as i32;
        let mid = x + LEGEND_SAMPLE as i32 / 2;
        match entry.sample {
            LegendSample::Marker { shape, colour } => {
                let style = colour.filled();
                match marker_polygon(shape, MARKER_SIZE) {
                    None => area.draw(&Circle::new((mid, y), MARKER_SIZE, style))?,
                    Some(points) => area.draw(&Polygon::new(
                        points
                            .into_iter()
                            .map(|(dx, dy)| (mid + dx, y + dy))
                            .collect::<Vec<_>>(),
                        style,
                    ))?,
                }
            }
            LegendSample::Line { colour, dashed } => {
                let stroke = colour.stroke_width(LINE_WIDTH);
                let (x0, x1) = (x, x + LEGEND_SAMPLE as i32);
                if dashed {
                    let mut a = x0;
                    while a < x1 {
                        area.draw(&PathElement::new(
                            vec![(a, y), ((a + 8).min(x1), y)],
                            stroke,
                        ))?;
                        a += 13;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(x0, y), (x1, y)], stroke))?;
                }
            }
        }
        area.draw_text(
            &entry.label,
            &font,
            (x + (LEGEND_SAMPLE + LEGEND_SAMPLE_GAP) as i32, y),
        )?;
    }
    Ok(())
}

/// Writes the figure title centred in the top band of `root`.
pub(crate) fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = root.dim_in_pixel();
    // A long title (a snapshot's caption on a narrow zoom) is set smaller until it fits.
    let mut size = TITLE_FONT as f64;
    while size > 10.0 {
        let font: TextStyle = (FONT, size).into_font().into();
        match root.estimate_text_size(title, &font) {
            Ok((tw, _)) if tw + 16 > w => size -= 1.0,
            _ => break,
        }
    }
    let font: TextStyle = (FONT, size).into_font().into();
    let style = font.pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Center,
        plotters::style::text_anchor::VPos::Center,
    ));
    root.draw_text(title, &style, ((w / 2) as i32, (TITLE_HEIGHT / 2) as i32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_avoids_the_data() {
        let upper_right_crowded = [(0.9, 0.9), (0.8, 0.7), (0.1, 0.1)];
        assert_eq!(
            legend_position(&upper_right_crowded),
            SeriesLabelPosition::UpperLeft
        );
    }
}

/// The backend of every figure's bitmap: plotters' bitmap with the units' subscripts.
pub(crate) type Bitmap<'a> = super::subscripts::Subscripts<BitMapBackend<'a>>;

/// What drawing on the backend `DB` gives: `T`, or the backend's error.
pub(crate) type Drawn<T, DB> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A chart on the backend `DB` with the axes `X` by `Y`.
pub(crate) type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;

/// The page of a figure: a canvas of `size` pixels at `path`, white, with `title` in the
/// band at its top.
pub(crate) fn page<'a>(
    path: &'a std::path::Path,
    size: (u32, u32),
    title: &str,
) -> Drawn<DrawingArea<Bitmap<'a>, Shift>, Bitmap<'a>> {
    let root = super::canvas(path, size);
    root.fill(&WHITE)?;
    draw_title(&root, title)?;
    Ok(root)
}

/// The plotting area of a one-chart page: below the title, with the margins every such
/// figure keeps.
pub(crate) fn body<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>) -> DrawingArea<DB, Shift> {
    root.margin(TITLE_HEIGHT, 10, 10, 30)
}

/// A figure of one chart, written whole to `path` or not at all: the page of `size`
/// pixels with `title`, the chart over `x` by `y` below it with `axes` drawn, handed to
/// `draw` for the data and the legend (with the page, on which the chart lies), then the
/// page presented.
pub(crate) fn one_chart_figure<X, Y>(
    path: &std::path::Path,
    size: (u32, u32),
    title: &str,
    (x, y): (X, Y),
    axes: &Axes,
    draw: impl for<'c, 'b> FnOnce(
        &mut Chart<'c, Bitmap<'b>, X::CoordDescType, Y::CoordDescType>,
        &'c DrawingArea<Bitmap<'b>, Shift>,
    ) -> Result<(), super::PlotError>,
) -> Result<(), super::PlotError>
where
    X: AsRangedCoord,
    Y: AsRangedCoord,
    X::CoordDescType: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    super::write_atomically(path, |tmp| {
        let e = |err| super::PlotError::draw(path, err);
        let root = page(tmp, size, title).map_err(e)?;
        let area = body(&root);
        let mut chart = chart_on(&area, x, y).map_err(e)?;
        draw_axes(&mut chart, axes).map_err(e)?;
        draw(&mut chart, &root)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

/// How an axis is ticked and its ticks labelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Ticks {
    /// A linear axis: short decimal labels ([`tick_label`]).
    Linear,
    /// A logarithmic axis spanning `decades`: the given ticks, each labelled once
    /// ([`log_tick_label`]).
    Log {
        /// Decades the axis spans.
        decades: f64,
    },
}

impl Ticks {
    /// The logarithmic ticks of an axis from `lo` to `hi`.
    pub(crate) fn log(lo: f64, hi: f64) -> Ticks {
        Ticks::Log {
            decades: (hi / lo).log10(),
        }
    }

    fn label(self, v: f64) -> String {
        match self {
            Ticks::Linear => tick_label(&v),
            Ticks::Log { decades } => log_tick_label(v, decades),
        }
    }
}

/// The axes of a chart as every figure draws them: the descriptions, the ticks of each
/// axis, and the grid.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axes<'t> {
    /// Description under the `x` axis (`None`: none, e.g. a panel above another).
    pub(crate) x_label: Option<&'t str>,
    /// Description beside the `y` axis.
    pub(crate) y_label: &'t str,
    /// Ticks of the `x` axis.
    pub(crate) x_ticks: Ticks,
    /// Ticks of the `y` axis.
    pub(crate) y_ticks: Ticks,
    /// Grey level of the grid lines at the labelled ticks (`None`: no grid, as on maps).
    pub(crate) grid: Option<u8>,
}

impl<'t> Axes<'t> {
    /// Linear axes with the light grid of the line figures.
    pub(crate) fn linear(x_label: &'t str, y_label: &'t str) -> Axes<'t> {
        Axes {
            x_label: Some(x_label),
            y_label,
            x_ticks: Ticks::Linear,
            y_ticks: Ticks::Linear,
            grid: Some(GRID_GREY),
        }
    }

    /// The axes of a probability density against `x_label`: the density's axis
    /// logarithmic over `densities` (lowest, highest), both with the light grid.
    pub(crate) fn density(x_label: &'t str, x_ticks: Ticks, densities: (f64, f64)) -> Axes<'t> {
        Axes {
            x_label: Some(x_label),
            y_label: "probability density",
            x_ticks,
            y_ticks: Ticks::log(densities.0, densities.1),
            grid: Some(GRID_GREY),
        }
    }
}

impl Axes<'static> {
    /// The axes of a map or a picture of the packing: `x` and `y` in `d_g`, no grid.
    pub(crate) const PLANE: Axes<'static> = Axes {
        x_label: Some("x (d_g)"),
        y_label: "y (d_g)",
        x_ticks: Ticks::Linear,
        y_ticks: Ticks::Linear,
        grid: None,
    };
}

/// The area of a map or a picture of the packing on `root`: a plot of `plot` pixels whose
/// top left corner is `corner`, with the label bands of [`chart_on`] beside it.
pub(crate) fn plane_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    corner: (u32, u32),
    plot: (u32, u32),
) -> DrawingArea<DB, Shift> {
    root.clone()
        .shrink(corner, (Y_LABEL_AREA + plot.0, plot.1 + X_LABEL_AREA))
}

/// Grey level of the grid lines of the line figures.
pub(crate) const GRID_GREY: u8 = 230;

/// A chart on `area` over the ranges `x` by `y`, with the label bands of every figure.
pub(crate) fn chart_on<DB: DrawingBackend, X: AsRangedCoord, Y: AsRangedCoord>(
    area: &DrawingArea<DB, Shift>,
    x: X,
    y: Y,
) -> Drawn<Chart<'_, DB, X::CoordDescType, Y::CoordDescType>, DB> {
    chart_with_right_on(area, (x, y), 0)
}

/// As [`chart_on`], with a band of `right` pixels at the right for a second vertical axis.
pub(crate) fn chart_with_right_on<DB: DrawingBackend, X: AsRangedCoord, Y: AsRangedCoord>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (X, Y),
    right: u32,
) -> Drawn<Chart<'_, DB, X::CoordDescType, Y::CoordDescType>, DB> {
    ChartBuilder::on(area)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .right_y_label_area_size(right)
        .build_cartesian_2d(x, y)
}

/// Draws the second vertical axis of `chart`, at its right, named `label`, with the tick
/// labels and fonts of the first.
pub(crate) fn draw_right_axis<'a, DB, X, Y, SX, SY>(
    chart: &mut plotters::chart::DualCoordChartContext<
        'a,
        DB,
        Cartesian2d<X, Y>,
        Cartesian2d<SX, SY>,
    >,
    label: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged,
    Y: Ranged,
    SX: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    SY: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    chart
        .configure_secondary_axes()
        .y_desc(label)
        .y_label_formatter(&|v: &f64| tick_label(v))
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .draw()
}

/// Draws the axes of `chart` as `axes` says: descriptions, tick labels, fonts and grid.
pub(crate) fn draw_axes<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    axes: &Axes,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let x_format = |v: &f64| axes.x_ticks.label(*v);
    let y_format = |v: &f64| axes.y_ticks.label(*v);
    let mut mesh = chart.configure_mesh();
    match axes.grid {
        Some(g) => mesh
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(g, g, g)),
        None => mesh.disable_mesh(),
    };
    if let Some(x) = axes.x_label {
        mesh.x_desc(x);
    }
    mesh.y_desc(axes.y_label)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .draw()
}

/// Draws the series' legend of `chart` in the corner `position`, on a pale box.
pub(crate) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(120, 120, 120))
        .label_font(legend_font())
        .draw()
}
