//! Map of the mean vertical displacement field around the intruder.

use super::style::{self, DivergingScale};
use super::{write_atomically, PlotError};
use plotters::prelude::*;
use std::path::Path;

/// A field binned on a rectangular grid in `(x, y)` (lengths in `d_g`).
#[derive(Debug, Clone, PartialEq)]
pub struct MapData {
    /// Bin edges along x, increasing (`nx + 1` values).
    pub x_edges: Vec<f64>,
    /// Bin edges along y, increasing (`ny + 1` values).
    pub y_edges: Vec<f64>,
    /// Row-major values, `values[iy * nx + ix]` for the bin `[x_ix, x_ix+1) x [y_iy,
    /// y_iy+1)` (row 0 at the bottom); `None` for a bin no disc ever visited.
    pub values: Vec<Option<f64>>,
}

/// Draws the map of the mean vertical displacement `grid` (in `d_g`) as a heat map of
/// [`style::MAP_SIZE`] pixels: a diverging colour map symmetric about 0 (blue downward,
/// red upward, scaled to the 99th percentile of `|Δy|`, beyond which colours saturate), empty bins light grey, axes `x (d_g)` and
/// `y (d_g)` with the same length per `d_g` on both, a colour bar labelled `Δy (d_g)`,
/// and the outline of the intruder of width `intruder_width` in its initial position
/// (tip at `y = 0`).
///
/// Errors: edges not increasing or fewer than two, `values` not of length `nx * ny`, or
/// no finite value ([`PlotError::NoData`]); drawing or writing failures.
pub fn displacement_map(
    path: &Path,
    grid: &MapData,
    title: &str,
    intruder_width: f64,
) -> Result<(), PlotError> {
    let increasing = |e: &[f64]| {
        e.len() >= 2 && e.iter().all(|v| v.is_finite()) && e.windows(2).all(|w| w[1] > w[0])
    };
    if !increasing(&grid.x_edges) || !increasing(&grid.y_edges) {
        return Err(PlotError::no_data(
            path,
            "bin edges must increase, at least two",
        ));
    }
    let nx = grid.x_edges.len() - 1;
    let ny = grid.y_edges.len() - 1;
    if grid.values.len() != nx * ny {
        return Err(PlotError::no_data(
            path,
            format!("{} values for {nx} x {ny} bins", grid.values.len()),
        ));
    }
    let finite = || {
        grid.values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
    };
    if finite().next().is_none() {
        return Err(PlotError::no_data(path, "no bin holds a value"));
    }
    // Scaled to the 99th percentile of |Δy|, not the largest: one bin of a disc that fell
    // far would otherwise wash out the whole field (the rare bins beyond saturate).
    let scale = DivergingScale::at_99th_percentile(finite());

    // Plotting area with equal scales: as large as fits beside the colour bar.
    let (w, h) = style::MAP_SIZE;
    let (x0, x1) = (grid.x_edges[0], grid.x_edges[nx]);
    let (y0, y1) = (grid.y_edges[0], grid.y_edges[ny]);
    let bar_block = 30 + style::COLOUR_BAR_WIDTH + style::COLOUR_BAR_LABELS;
    let avail_w = w - style::Y_LABEL_AREA - bar_block - 40;
    let avail_h = h - style::TITLE_HEIGHT - style::X_LABEL_AREA - 20;
    let px_per_dg = (avail_w as f64 / (x1 - x0)).min(avail_h as f64 / (y1 - y0));
    let pw = ((x1 - x0) * px_per_dg).floor().max(1.0) as u32;
    let ph = ((y1 - y0) * px_per_dg).floor().max(1.0) as u32;
    let used_w = style::Y_LABEL_AREA + pw + bar_block;
    let left = (w - used_w.min(w)) / 2;
    let top = style::TITLE_HEIGHT + (avail_h - ph.min(avail_h)) / 2;

    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = BitMapBackend::new(tmp, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        style::draw_title(&root, title).map_err(e)?;
        let area = root.clone().shrink(
            (left, top),
            (style::Y_LABEL_AREA + pw, ph + style::X_LABEL_AREA),
        );
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(style::X_LABEL_AREA)
            .y_label_area_size(style::Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(style::length_label("x"))
            .y_desc(style::length_label("y"))
            .x_label_formatter(&style::tick_label)
            .y_label_formatter(&style::tick_label)
            .label_style(style::tick_font())
            .axis_desc_style(style::label_font())
            .draw()
            .map_err(e)?;
        chart
            .draw_series((0..ny).flat_map(|iy| {
                (0..nx).map(move |ix| {
                    let colour = match grid.values[iy * nx + ix] {
                        Some(v) if v.is_finite() => scale.colour(v),
                        _ => style::EMPTY_BIN,
                    };
                    Rectangle::new(
                        [
                            (grid.x_edges[ix], grid.y_edges[iy]),
                            (grid.x_edges[ix + 1], grid.y_edges[iy + 1]),
                        ],
                        colour.filled(),
                    )
                })
            }))
            .map_err(e)?;
        if intruder_width.is_finite() && intruder_width > 0.0 {
            let outline = style::clip_polygon(
                &style::intruder_outline(intruder_width, 0.0, y0 - 1.0),
                (x0, x1, y0, y1),
            );
            if outline.len() >= 3 {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        outline.clone(),
                        style::INTRUDER_FILL.filled(),
                    )))
                    .map_err(e)?;
                let mut closed = outline;
                closed.push(closed[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        closed,
                        BLACK.stroke_width(2),
                    )))
                    .map_err(e)?;
            }
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x0, y0), (x1, y1)],
                BLACK.stroke_width(1),
            )))
            .map_err(e)?;
        let bar = root.clone().shrink(
            (left + style::Y_LABEL_AREA + pw + 30, top),
            (style::COLOUR_BAR_WIDTH + style::COLOUR_BAR_LABELS, ph),
        );
        style::draw_colour_bar(&bar, scale, "Δy (d_g)").map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    /// A synthetic field like the measured one: a trough above the tip of width D.
    pub(crate) fn synthetic_map(d: f64) -> MapData {
        let x_edges: Vec<f64> = (0..=60).map(|i| -30.0 + i as f64).collect();
        let y_edges: Vec<f64> = (0..=50).map(|i| -10.0 + i as f64).collect();
        let mut values = Vec::new();
        for iy in 0..50 {
            for ix in 0..60 {
                let x = -29.5 + ix as f64;
                let y = -9.5 + iy as f64;
                let inside_intruder = x.abs() < d / 2.0 && y < 0.0;
                if inside_intruder || (iy + ix) % 97 == 0 {
                    values.push(None);
                } else if y < 0.0 {
                    values.push(Some(0.05 * (x / 10.0).sin()));
                } else {
                    let width = d / 2.0 + 0.3 * y;
                    values.push(Some(-10.0 * (-(x * x) / (2.0 * width * width)).exp() + 0.3));
                }
            }
        }
        MapData {
            x_edges,
            y_edges,
            values,
        }
    }

    #[test]
    fn map_is_a_png_of_the_map_size() {
        let dir = out_dir("map");
        let path = dir.join("map.png");
        displacement_map(&path, &synthetic_map(5.0), "D = 5", 5.0).unwrap();
        assert_eq!(png_size(&path), style::MAP_SIZE);
        assert!(distinct_colours(&path) > 50, "colour map and text drawn");
        no_temporary_left(&dir);
    }

    #[test]
    fn bad_grids_are_refused_naming_the_file() {
        let dir = out_dir("map_bad");
        let path = dir.join("bad.png");
        let mut grid = synthetic_map(5.0);
        grid.values.pop();
        let err = displacement_map(&path, &grid, "t", 5.0).unwrap_err();
        assert!(err.to_string().contains("bad.png"));
        let empty = MapData {
            x_edges: vec![0.0, 1.0],
            y_edges: vec![0.0, 1.0],
            values: vec![None],
        };
        assert!(matches!(
            displacement_map(&path, &empty, "t", 5.0),
            Err(PlotError::NoData { .. })
        ));
        assert!(!path.exists());
        no_temporary_left(&dir);
    }
}
