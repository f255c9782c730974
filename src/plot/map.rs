//! Map of the mean vertical displacement field around the intruder.

use super::colour::{ColourScale, DivergingScale, SymLogScale};
use super::style;
use super::{chart, colour, marks};
use super::{write_atomically, PlotError};
use plotters::prelude::*;
use std::path::Path;

/// Linear threshold `c` of the [`MapScale::SymLog`] colour scale, in `d_g`: displacements
/// well below it are coloured nearly in proportion, those above it by their logarithm.
pub const SYMLOG_LINEAR_THRESHOLD: f64 = 0.05;

/// Gap in pixels between the map and its colour bar.
const BAR_GAP: u32 = 30;
/// Free margin right of the colour bar's labels, and under the axis name.
const RIGHT_MARGIN: u32 = 40;
const BOTTOM_MARGIN: u32 = 20;

/// How the displacement is mapped to colour (always the diverging RdBu map, blue
/// downward, symmetric about 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MapScale {
    /// Symmetric logarithmic, `t = sign(v) ln(1 + |v|/c) / ln(1 + v_max/c)` with `c =`
    /// [`SYMLOG_LINEAR_THRESHOLD`] and `v_max` the largest `|v|` rounded up to a nice
    /// number: resolves both the core above the intruder, where discs fell several `d_g`,
    /// and the tenths of a `d_g` of the far field. The colour bar is labelled at 0, ±0.1,
    /// ±0.3, ±1, ±3... so that values are read off it.
    #[default]
    SymLog,
    /// Linear, scaled to the 99th percentile of `|v|` (rounded up to a nice number): the
    /// few bins beyond it saturate, so one disc that fell far does not wash out the field.
    Percentile99,
}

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

impl MapData {
    /// The same map cut to the smallest block of bins holding every value: the frame of
    /// the region the discs visited (in the tip's frame, the cell as it moved past), not of
    /// a grid laid out wider to hold any cell.
    pub fn trimmed(&self) -> MapData {
        let nx = self.x_edges.len().saturating_sub(1);
        let ny = self.y_edges.len().saturating_sub(1);
        let filled =
            |ix: usize, iy: usize| self.values.get(iy * nx + ix).is_some_and(Option::is_some);
        let cols: Vec<usize> = (0..nx)
            .filter(|&ix| (0..ny).any(|iy| filled(ix, iy)))
            .collect();
        let rows: Vec<usize> = (0..ny)
            .filter(|&iy| (0..nx).any(|ix| filled(ix, iy)))
            .collect();
        let (Some(&x_lo), Some(&x_hi), Some(&y_lo), Some(&y_hi)) =
            (cols.first(), cols.last(), rows.first(), rows.last())
        else {
            return self.clone();
        };
        let values = (y_lo..=y_hi)
            .flat_map(|iy| (x_lo..=x_hi).map(move |ix| (ix, iy)))
            .map(|(ix, iy)| self.values[iy * nx + ix])
            .collect();
        MapData {
            x_edges: self.x_edges[x_lo..=x_hi + 1].to_vec(),
            y_edges: self.y_edges[y_lo..=y_hi + 1].to_vec(),
            values,
        }
    }
}

/// Where the parts of a map figure go, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MapLayout {
    /// Size of the image.
    size: (u32, u32),
    /// Size of the plotting area (the map itself).
    plot: (u32, u32),
    /// Upper left corner of the block made of the y label area and the map.
    left: u32,
    top: u32,
}

/// The layout of a map of `x_span x y_span` `d_g`: [`style::MAP_WIDTH`] wide, the map as
/// wide as fits beside the colour bar, the height following with the same length per `d_g`
/// on both axes (within [`style::MAP_HEIGHT_RANGE`]; a cell too tall for it is narrowed).
fn map_layout(x_span: f64, y_span: f64) -> MapLayout {
    let w = style::MAP_WIDTH;
    let (h_min, h_max) = style::MAP_HEIGHT_RANGE;
    let bar_block = BAR_GAP + style::COLOUR_BAR_WIDTH + style::COLOUR_BAR_LABELS;
    let frame_h = style::TITLE_HEIGHT + style::X_LABEL_AREA + BOTTOM_MARGIN;
    let avail_w = w - style::Y_LABEL_AREA - bar_block - RIGHT_MARGIN;
    let px_per_dg = (avail_w as f64 / x_span).min((h_max - frame_h) as f64 / y_span);
    let pw = (x_span * px_per_dg).floor().clamp(1.0, avail_w as f64) as u32;
    let ph = (y_span * px_per_dg)
        .floor()
        .clamp(1.0, (h_max - frame_h) as f64) as u32;
    let h = (ph + frame_h).clamp(h_min, h_max);
    let used_w = style::Y_LABEL_AREA + pw + bar_block;
    MapLayout {
        size: (w, h),
        plot: (pw, ph),
        left: (w - used_w.min(w)) / 2,
        top: style::TITLE_HEIGHT + (h - frame_h - ph) / 2,
    }
}

/// Draws the map of a mean vertical displacement `grid` (in `d_g`; the measured field, or
/// data minus a model) as a heat map: a diverging colour map symmetric about 0 (blue
/// downward, red upward) on the colour scale `scale`, empty bins light grey, axes `x (d_g)`
/// and `y (d_g)` with the same length per `d_g` on both, a colour bar named `bar_label`
/// (e.g. `"Δy (d_g)"`), and the outline of the intruder of width `intruder_width` in its
/// initial position (tip at `y = 0`). The image is [`style::MAP_WIDTH`] pixels wide and as
/// high as the cell's aspect ratio asks, so that the map fills it.
///
/// Errors: edges not increasing or fewer than two, `values` not of length `nx * ny`, or
/// no finite value ([`PlotError::NoData`]); drawing or writing failures.
pub fn displacement_map(
    path: &Path,
    grid: &MapData,
    title: &str,
    intruder_width: f64,
    scale: MapScale,
    bar_label: &str,
) -> Result<(), PlotError> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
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
    let scale: Box<dyn ColourScale> = match scale {
        MapScale::SymLog => Box::new(SymLogScale::new(SYMLOG_LINEAR_THRESHOLD, finite())),
        MapScale::Percentile99 => Box::new(DivergingScale::at_99th_percentile(finite())),
    };
    field_map(path, grid, title, (intruder_width, 0.0), &*scale, bar_label)
}

/// Draws any binned field as a heat map on the colour scale `scale` (for example a
/// [`colour::SequentialScale`] for a stress), as [`displacement_map`] draws a displacement:
/// the same axes, empty bins and colour bar, and the outline of the intruder of width
/// `intruder.0` with its tip at `y = intruder.1`.
///
/// Errors: as [`displacement_map`].
pub fn field_map(
    path: &Path,
    grid: &MapData,
    title: &str,
    intruder: (f64, f64),
    scale: &dyn ColourScale,
    bar_label: &str,
) -> Result<(), PlotError> {
    let (intruder_width, tip_y) = intruder;
    let nx = grid.x_edges.len().saturating_sub(1);
    let ny = grid.y_edges.len().saturating_sub(1);
    if nx == 0 || ny == 0 || grid.values.len() != nx * ny {
        return Err(PlotError::no_data(
            path,
            format!("{} values for {nx} x {ny} bins", grid.values.len()),
        ));
    }
    if !grid.values.iter().flatten().any(|v| v.is_finite()) {
        return Err(PlotError::no_data(path, "no bin holds a value"));
    }

    let (x0, x1) = (grid.x_edges[0], grid.x_edges[nx]);
    let (y0, y1) = (grid.y_edges[0], grid.y_edges[ny]);
    let MapLayout {
        size: (w, h),
        plot: (pw, ph),
        left,
        top,
    } = map_layout(x1 - x0, y1 - y0);

    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = chart::page(tmp, (w, h), title).map_err(e)?;
        let area = chart::plane_area(&root, (left, top), (pw, ph));
        let mut chart = chart::chart_on(&area, x0..x1, y0..y1).map_err(e)?;
        chart::draw_axes(&mut chart, &chart::Axes::PLANE).map_err(e)?;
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
            let outline = marks::clip_polygon(
                &marks::intruder_outline(intruder_width, tip_y, y0 - 1.0),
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
            (left + style::Y_LABEL_AREA + pw + BAR_GAP, top),
            (
                style::COLOUR_BAR_WIDTH + style::COLOUR_BAR_LABELS,
                ph.max(160),
            ),
        );
        colour::draw_colour_bar(&bar, scale, bar_label).map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trimming_keeps_the_block_of_bins_with_values() {
        // A 4 x 3 grid with values only in the middle two columns of the lower two rows.
        let v = |x: bool| x.then_some(1.0);
        let map = MapData {
            x_edges: vec![-2.0, -1.0, 0.0, 1.0, 2.0],
            y_edges: vec![0.0, 1.0, 2.0, 3.0],
            values: [
                [false, true, true, false],
                [false, false, true, false],
                [false, false, false, false],
            ]
            .iter()
            .flatten()
            .map(|&b| v(b))
            .collect(),
        };
        let t = map.trimmed();
        assert_eq!(t.x_edges, vec![-1.0, 0.0, 1.0]);
        assert_eq!(t.y_edges, vec![0.0, 1.0, 2.0]);
        assert_eq!(t.values, vec![Some(1.0), Some(1.0), None, Some(1.0)]);
        let empty = MapData {
            values: vec![None; 12],
            ..map.clone()
        };
        assert_eq!(empty.trimmed(), empty);
    }
    use crate::plot::test_util::*;

    /// The map over the bins of `x_edges` by `y_edges` whose bin `(ix, iy)` centred at
    /// `(x, y)` holds `value((ix, iy), (x, y))`.
    fn sampled(
        x_edges: Vec<f64>,
        y_edges: Vec<f64>,
        value: impl Fn((usize, usize), (f64, f64)) -> Option<f64>,
    ) -> MapData {
        let centres =
            |e: &[f64]| -> Vec<f64> { e.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect() };
        let (xs, ys) = (centres(&x_edges), centres(&y_edges));
        let values = ys
            .iter()
            .enumerate()
            .flat_map(|(iy, &y)| {
                xs.iter()
                    .enumerate()
                    .map(move |(ix, &x)| ((ix, iy), (x, y)))
            })
            .map(|(bin, centre)| value(bin, centre))
            .collect();
        MapData {
            x_edges,
            y_edges,
            values,
        }
    }

    /// A synthetic field like the measured one: a trough above the tip of width D.
    pub(crate) fn synthetic_map(d: f64) -> MapData {
        let x_edges = (0..=60).map(|i| -30.0 + i as f64).collect();
        let y_edges = (0..=50).map(|i| -10.0 + i as f64).collect();
        sampled(x_edges, y_edges, |(ix, iy), (x, y)| {
            let inside_intruder = x.abs() < d / 2.0 && y < 0.0;
            if inside_intruder || (iy + ix) % 97 == 0 {
                None
            } else if y < 0.0 {
                Some(0.05 * (x / 10.0).sin())
            } else {
                let width = d / 2.0 + 0.3 * y;
                Some(-10.0 * (-(x * x) / (2.0 * width * width)).exp() + 0.3)
            }
        })
    }

    /// A field like the measured one in the full cell, `x` in `[-62.5, 62.5]`, `y` in
    /// `[-8, 67]`, 1 `d_g` bins: a trough of -6 `d_g` above the tip of a `D = 2.5` intruder,
    /// widening upward, and a far field of a few tenths of a `d_g` either way.
    fn synthetic_cell() -> MapData {
        let d = 2.5;
        let x_edges = (0..=125).map(|i| -62.5 + i as f64).collect();
        let y_edges = (0..=75).map(|i| -8.0 + i as f64).collect();
        sampled(x_edges, y_edges, |_, (x, y)| {
            if x.abs() < d / 2.0 && y < 0.0 {
                return None;
            }
            let far = 0.1 + 0.2 * (0.5 + 0.5 * (x / 9.0).sin() * (y / 7.0).cos());
            let far = if (x + y).rem_euclid(40.0) < 20.0 {
                far
            } else {
                -far
            };
            let width = d / 2.0 + 0.25 * y.max(0.0);
            let trough = if y >= 0.0 {
                -6.0 * (-(x * x) / (2.0 * width * width)).exp() * (-y / 60.0).exp()
            } else {
                0.0
            };
            Some(trough + far)
        })
    }

    /// Fraction of the image's rows more than half of whose pixels are not white.
    fn filled_rows(path: &Path) -> f64 {
        let img = image::open(path).unwrap().to_rgb8();
        let (w, h) = img.dimensions();
        let filled = (0..h)
            .filter(|&y| {
                (0..w)
                    .filter(|&x| img.get_pixel(x, y).0 != [255; 3])
                    .count()
                    > w as usize / 2
            })
            .count();
        filled as f64 / h as f64
    }

    #[test]
    fn map_is_as_high_as_the_cell_asks() {
        let dir = out_dir("map");
        let path = dir.join("map.png");
        displacement_map(
            &path,
            &synthetic_map(5.0),
            "D = 5",
            5.0,
            MapScale::Percentile99,
            "Δy (d_g)",
        )
        .unwrap();
        let (w, h) = png_size(&path);
        assert_eq!(w, style::MAP_WIDTH);
        let layout = map_layout(60.0, 50.0);
        assert_eq!((w, h), layout.size);
        let ratio = layout.plot.1 as f64 / layout.plot.0 as f64;
        assert!((ratio - 50.0 / 60.0).abs() < 0.01, "equal scales: {ratio}");
        assert!(distinct_colours(&path) > 50, "colour map and text drawn");
        no_temporary_left(&dir);
    }

    #[test]
    fn full_cell_map_fills_its_image_on_both_scales() {
        let dir = out_dir("map_cell");
        for (scale, name) in [
            (MapScale::SymLog, "symlog.png"),
            (MapScale::Percentile99, "p99.png"),
        ] {
            let path = dir.join(name);
            displacement_map(
                &path,
                &synthetic_cell(),
                "Mean vertical displacement, D = 2.5 d_g",
                2.5,
                scale,
                "Δy (d_g)",
            )
            .unwrap();
            let (w, h) = png_size(&path);
            assert_eq!(w, 1100);
            assert!(h < 700, "125 x 75 d_g cell: {h} px high");
            let layout = map_layout(125.0, 75.0);
            let ratio = layout.plot.1 as f64 / layout.plot.0 as f64;
            assert!((ratio - 0.6).abs() < 0.01, "equal scales: {ratio}");
            let filled = filled_rows(&path);
            assert!(filled > 0.7, "the map fills {filled:.2} of the rows");
        }
        no_temporary_left(&dir);
    }

    #[test]
    fn symlog_scale_resolves_the_far_field_and_labels_nice_values() {
        let s = SymLogScale::new(SYMLOG_LINEAR_THRESHOLD, [-6.3, 0.2].into_iter());
        assert_eq!(s.v_max, 8.0);
        assert_eq!(
            s.ticks(),
            vec![-8.0, -3.0, -1.0, -0.3, -0.1, 0.0, 0.1, 0.3, 1.0, 3.0, 8.0]
        );
        assert!(
            s.position(0.2) > 0.25,
            "a far-field 0.2 d_g is well coloured"
        );
        assert_eq!(s.position(-8.0), -1.0);
        assert_eq!(s.position(0.0), 0.0);
        assert!(s.colour(-6.0).2 > s.colour(-6.0).0, "downward is blue");
        // v_max too close to a nice tick is left unlabelled.
        let s = SymLogScale::new(SYMLOG_LINEAR_THRESHOLD, [4.0].into_iter());
        assert_eq!(
            s.ticks(),
            vec![-3.0, -1.0, -0.3, -0.1, 0.0, 0.1, 0.3, 1.0, 3.0]
        );
        // A small field is labelled below the threshold.
        let s = SymLogScale::new(SYMLOG_LINEAR_THRESHOLD, [0.17].into_iter());
        assert_eq!(s.ticks(), vec![-0.2, -0.1, -0.03, 0.0, 0.03, 0.1, 0.2]);
    }

    #[test]
    fn bad_grids_are_refused_naming_the_file() {
        let dir = out_dir("map_bad");
        let path = dir.join("bad.png");
        let mut grid = synthetic_map(5.0);
        grid.values.pop();
        let err =
            displacement_map(&path, &grid, "t", 5.0, MapScale::SymLog, "Δy (d_g)").unwrap_err();
        assert!(err.to_string().contains("bad.png"));
        let empty = MapData {
            x_edges: vec![0.0, 1.0],
            y_edges: vec![0.0, 1.0],
            values: vec![None],
        };
        assert_no_data(displacement_map(
            &path,
            &empty,
            "t",
            5.0,
            MapScale::default(),
            "Δy (d_g)",
        ));
        assert!(!path.exists());
        no_temporary_left(&dir);
    }
}
