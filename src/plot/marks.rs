//! The marks drawn on a chart: data markers (a shape per curve), error bars, and the
//! intruder's outline clipped to the view.

use super::style::{LINE_WIDTH, MARKER_SIZE};
use plotters::chart::ChartContext;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

/// Clips a polygon to the rectangle `[x0, x1] x [y0, y1]` (Sutherland-Hodgman): plotters
/// does not clip shapes to the plotting area, so anything reaching outside the view must
/// be cut first.
pub(crate) fn clip_polygon(points: &[(f64, f64)], rect: (f64, f64, f64, f64)) -> Vec<(f64, f64)> {
    let (x0, x1, y0, y1) = rect;
    let mut out: Vec<(f64, f64)> = points.to_vec();
    let edges: [(usize, f64, bool); 4] =
        [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)];
    for (axis, bound, keep_above) in edges {
        let inside = |p: &(f64, f64)| {
            let v = if axis == 0 { p.0 } else { p.1 };
            if keep_above {
                v >= bound
            } else {
                v <= bound
            }
        };
        let cross = |a: &(f64, f64), b: &(f64, f64)| {
            let (va, vb) = if axis == 0 { (a.0, b.0) } else { (a.1, b.1) };
            let t = (bound - va) / (vb - va);
            (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
        };
        let input = std::mem::take(&mut out);
        for (i, b) in input.iter().enumerate() {
            let a = &input[(i + input.len() - 1) % input.len()];
            match (inside(a), inside(b)) {
                (true, true) => out.push(*b),
                (true, false) => out.push(cross(a, b)),
                (false, true) => {
                    out.push(cross(a, b));
                    out.push(*b);
                }
                (false, false) => {}
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

/// Outline of the intruder (bar of width `width` below a half-disc cap whose top is at
/// `tip_y`), down to `bottom`, as a polygon.
pub(crate) fn intruder_outline(width: f64, tip_y: f64, bottom: f64) -> Vec<(f64, f64)> {
    let r = 0.5 * width;
    let cy = tip_y - r;
    let mut points = vec![(-r, bottom.min(cy))];
    let n = 64;
    for i in 0..=n {
        let a = std::f64::consts::PI * (1.0 - i as f64 / n as f64);
        points.push((r * a.cos(), cy + r * a.sin()));
    }
    points.push((r, bottom.min(cy)));
    points
}

/// Relative outline (pixels) of marker shape `shape`; `None` is a circle. Shapes cycle
/// with the curve index so that curves stay distinct in grey print.
pub(crate) fn marker_polygon(shape: usize, s: i32) -> Option<Vec<(i32, i32)>> {
    let t = s * 7 / 6;
    match shape % 5 {
        0 => None,
        1 => Some(vec![(-s, -s), (s, -s), (s, s), (-s, s)]),
        2 => Some(vec![(0, -t), (t, t * 3 / 4), (-t, t * 3 / 4)]),
        3 => Some(vec![(0, -t), (t, 0), (0, t), (-t, 0)]),
        _ => Some(vec![(0, t), (t, -t * 3 / 4), (-t, -t * 3 / 4)]),
    }
}

/// Draws data points as filled markers of shape `shape` and colour `colour`; with a
/// label, adds a legend entry (the marker, over a short line when `legend_line`).
pub(crate) fn draw_markers<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    points: &[(f64, f64)],
    shape: usize,
    colour: RGBColor,
    label: Option<&str>,
    legend_line: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate<From = (f64, f64)>,
{
    let s = MARKER_SIZE;
    let style = colour.filled();
    let line = if legend_line { 12 } else { 0 };
    let outline = marker_polygon(shape, s);
    // One glyph, drawn at every point and in the legend, whatever its shape.
    let glyph = move || -> DynElement<'static, DB, (i32, i32)> {
        match &outline {
            None => Circle::new((0, 0), s, style).into_dyn(),
            Some(polygon) => Polygon::new(polygon.clone(), style).into_dyn(),
        }
    };
    let anno = chart.draw_series(points.iter().map(|&p| EmptyElement::at(p) + glyph()))?;
    if let Some(label) = label {
        anno.label(label).legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(-line, 0), (line, 0)], colour.stroke_width(LINE_WIDTH))
                + glyph()
        });
    }
    Ok(())
}

/// Draws vertical error bars `y ± err` (with short caps) at the given points.
pub(crate) fn draw_error_bars<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    points: &[(f64, f64, f64)],
    colour: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate<From = (f64, f64)>,
{
    let style = colour.stroke_width(1);
    let bars = points
        .iter()
        .filter(|(_, _, e)| e.is_finite() && *e > 0.0)
        .collect::<Vec<_>>();
    chart.draw_series(
        bars.iter()
            .map(|&&(x, y, e)| PathElement::new(vec![(x, y - e), (x, y + e)], style)),
    )?;
    for sign in [-1.0, 1.0] {
        chart.draw_series(bars.iter().map(|&&(x, y, e)| {
            EmptyElement::at((x, y + sign * e)) + PathElement::new(vec![(-4, 0), (4, 0)], style)
        }))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_is_clipped_to_the_view() {
        let square = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        let clipped = clip_polygon(&square, (0.0, 2.0, 0.0, 2.0));
        assert_eq!(clipped.len(), 4);
        assert!(clipped.iter().all(|p| p.0 >= 0.0 && p.1 >= 0.0));
        assert!(clip_polygon(&square, (5.0, 6.0, 5.0, 6.0)).is_empty());
    }
}
