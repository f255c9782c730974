//! Pictures of the packing itself: every disc to scale, coloured by a value (typically its
//! vertical displacement since state 0), with the cell's walls, the lids and the intruder;
//! as one PNG snapshot or as an animated GIF with one frame per state.
//!
//! Discs are rasterised directly into an RGB buffer (anti-aliased edge and a thin dark
//! outline, so that touching discs stay distinct) and blitted into the plotters chart:
//! drawing them one by one through plotters would be far slower for the ~5500 discs of a
//! full state.

use super::colour::DivergingScale;
use super::style;
use super::{chart, colour, marks};
use super::{write_atomically, PlotError};
use crate::analysis::arches::grid::GridMask;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Colour of a shaded region (the free space above the tip): a light amber that no disc
/// colour of the diverging scale takes.
pub const SHADE: RGBColor = RGBColor(255, 214, 110);

/// An axis-aligned rectangle `(x_min, x_max, y_min, y_max)` in `d_g`.
pub type Rect = (f64, f64, f64, f64);

/// Label of the colour bar of packing pictures.
pub const COLOUR_BAR_LABEL: &str = "Δy since state 0 (d_g)";

/// Free margin left of the axis name (rotated text reaches a little left of its anchor).
const LEFT_PAD: u32 = 15;

/// Largest figure side accepted, in pixels (a guard against a mistyped scale).
const MAX_SIDE: u32 = 16_384;

/// The fixed geometry of the cell, in `d_g`: side walls at `x = ±width/2`, the floor at
/// `floor_y` with a slot of `slot_width` centred on `x = 0` for the intruder, and `top_y`
/// the highest height to show (above the lids).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellOutline {
    pub width: f64,
    pub floor_y: f64,
    pub top_y: f64,
    pub slot_width: f64,
}

/// What stays the same in every picture of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackingLayout {
    pub walls: CellOutline,
    /// Intruder width `D` in `d_g`.
    pub intruder_width: f64,
    /// Half range of the diverging colour scale (values `-range..range`, in the unit of
    /// the disc values); non-finite or non-positive: the largest `|value|` shown.
    pub colour_range: f64,
    /// Scale of the picture: pixels per `d_g` on both axes (8 draws a full cell about
    /// 1000 pixels wide).
    pub pixels_per_dg: f64,
    /// Region to show instead of the whole cell (a zoom on the tip, say).
    pub zoom: Option<Rect>,
}

impl PackingLayout {
    /// The region shown: the zoom rectangle, or the whole cell with its walls.
    pub fn view(&self) -> Rect {
        match self.zoom {
            Some(z) => z,
            None => {
                let half = 0.5 * self.walls.width;
                (
                    -half - 0.8,
                    half + 0.8,
                    self.walls.floor_y - 1.5,
                    self.walls.top_y + 0.5,
                )
            }
        }
    }

    fn plot_pixels(&self) -> (u32, u32) {
        let (x0, x1, y0, y1) = self.view();
        let side = |v: f64| {
            let p = (v * self.pixels_per_dg).round();
            if p.is_finite() && p >= 1.0 {
                (p as u32).min(MAX_SIDE)
            } else {
                1
            }
        };
        (side(x1 - x0), side(y1 - y0))
    }

    /// Pixel size of the pictures drawn with this layout.
    pub fn figure_size(&self) -> (u32, u32) {
        let (pw, ph) = self.plot_pixels();
        (
            LEFT_PAD
                + style::Y_LABEL_AREA
                + pw
                + 25
                + style::COLOUR_BAR_WIDTH
                + style::COLOUR_BAR_LABELS
                + 10,
            style::TITLE_HEIGHT + ph.max(160) + style::X_LABEL_AREA + 5,
        )
    }

    /// Pixel position (from the picture's top left corner) of the point `(x, y)` in
    /// `d_g`.
    pub fn pixel_of(&self, x: f64, y: f64) -> (f64, f64) {
        let (x0, _, _, y1) = self.view();
        (
            (LEFT_PAD + style::Y_LABEL_AREA) as f64 + (x - x0) * self.pixels_per_dg,
            style::TITLE_HEIGHT as f64 + (y1 - y) * self.pixels_per_dg,
        )
    }

    fn check(&self, path: &Path) -> Result<(), PlotError> {
        let (x0, x1, y0, y1) = self.view();
        let w = &self.walls;
        let finite = [w.width, w.floor_y, w.top_y, w.slot_width, x0, x1, y0, y1]
            .iter()
            .all(|v| v.is_finite());
        let ppd = self.pixels_per_dg;
        if !finite || x1 <= x0 || y1 <= y0 || !(ppd.is_finite() && ppd > 0.0) {
            return Err(PlotError::no_data(path, "invalid cell, view or scale"));
        }
        let (fw, fh) = self.figure_size();
        if fw >= MAX_SIDE || fh >= MAX_SIDE {
            return Err(PlotError::no_data(path, "picture too large for its scale"));
        }
        Ok(())
    }
}

/// What a picture marks besides the discs' colours.
#[derive(Debug, Clone, Copy, Default)]
pub struct Marks<'a> {
    /// Discs to ring (the arch's).
    pub highlight: &'a [usize],
    /// A region to shade under the discs (the free space held open above the tip).
    pub shade: Option<&'a GridMask>,
    /// Force chains to draw over the discs (none: the discs at full colour).
    pub chains: &'a [ForceLine],
}

/// One contact drawn as a force chain: a line from `from` to `to` (`d_g`; a disc's centre,
/// or the point where it touches a boundary) `width` `d_g` wide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLine {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub width: f64,
}

/// Colour of the force chains: near-black, over discs whose colours are paled beneath them.
pub const CHAIN: RGBColor = RGBColor(20, 20, 20);
/// How far the discs' colours are paled towards white under force chains.
const PALE_UNDER_CHAINS: f64 = 0.6;

/// One state of an animation: positions and values per disc (radii are the run's).
#[derive(Debug, Clone, PartialEq)]
pub struct PackingFrame<'a> {
    pub positions: &'a [[f32; 2]],
    /// Colour value per disc (missing or NaN: grey).
    pub values: &'a [f64],
    /// Height of the intruder's tip in this state.
    pub tip_y: f64,
    pub lids: &'a [Rect],
    /// Discs to outline (the arch's members).
    pub highlight: &'a [usize],
    /// A region to shade under the discs (the free space held open above the tip).
    pub shade: Option<&'a GridMask>,
    /// Force chains drawn over the discs.
    pub chains: &'a [ForceLine],
    /// Text above the frame, e.g. `"step 42, N_A = 17"`.
    pub caption: String,
}

/// Draws one state of the packing as a PNG of [`PackingLayout::figure_size`] pixels.
/// `discs` are `(centre, radius, colour value)`; each is a filled circle to scale, coloured
/// with the diverging map, with a colour bar labelled [`COLOUR_BAR_LABEL`]. The walls,
/// the `lids` and the intruder (tip at `tip_y`) are drawn over them; discs whose index is
/// in `marks.highlight` get a thick black outline, and the points of `marks.shade` (if any)
/// are painted [`SHADE`] under the discs. With `marks.chains`, the discs are paled and each
/// chain is drawn over them in [`CHAIN`], the arch's rings over the chains. Axes in `d_g`,
/// equal scales.
///
/// Errors: invalid layout (non-finite or empty view, bad scale) ([`PlotError::NoData`]);
/// drawing or writing failures. An empty packing is drawn (walls and intruder only).
pub fn packing_snapshot(
    path: &Path,
    layout: &PackingLayout,
    discs: &[([f32; 2], f32, f64)],
    tip_y: f64,
    lids: &[Rect],
    marks: Marks,
    caption: &str,
) -> Result<(), PlotError> {
    let Marks {
        highlight,
        shade,
        chains,
    } = marks;
    layout.check(path)?;
    let scale = DivergingScale::new(layout.colour_range, discs.iter().map(|d| d.2));
    let size = layout.figure_size();
    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = crate::plot::canvas(tmp, size);
        let raster = rasterise(
            layout,
            scale,
            discs.iter().map(|&(p, r, v)| (p, r, v)),
            highlight,
            shade,
            chains,
        );
        draw_picture(&root, layout, scale, &raster, tip_y, lids, caption).map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

/// Draws an animated GIF with one frame per entry of `frames` (same layout as
/// [`packing_snapshot`]; `radii` per disc, constant over the run), shown
/// `frame_delay_ms` each, looping. The colour scale is common to all frames (from the
/// layout, or the largest `|value|` over all frames).
///
/// Errors: no frame or invalid layout ([`PlotError::NoData`]); drawing, encoding or
/// writing failures.
pub fn packing_frames_gif(
    path: &Path,
    layout: &PackingLayout,
    radii: &[f32],
    frames: &[PackingFrame<'_>],
    frame_delay_ms: u32,
) -> Result<(), PlotError> {
    packing_frames_gif_with_progress(path, layout, radii, frames, frame_delay_ms, |_| {})
}

/// [`packing_frames_gif`], calling `on_frame(i)` after frame `i` has been drawn and
/// encoded (for a progress bar).
pub fn packing_frames_gif_with_progress(
    path: &Path,
    layout: &PackingLayout,
    radii: &[f32],
    frames: &[PackingFrame<'_>],
    frame_delay_ms: u32,
    mut on_frame: impl FnMut(usize),
) -> Result<(), PlotError> {
    if frames.is_empty() {
        return Err(PlotError::no_data(path, "no frame"));
    }
    layout.check(path)?;
    let scale = DivergingScale::new(
        layout.colour_range,
        frames.iter().flat_map(|f| f.values.iter().copied()),
    );
    let size = layout.figure_size();
    write_atomically(path, |tmp| {
        let e = |err| PlotError::draw(path, err);
        let root = crate::plot::subscripts::Subscripts::new(
            BitMapBackend::gif(tmp, size, frame_delay_ms)
                .map_err(|err| PlotError::draw(path, err))?,
        )
        .into_drawing_area();
        for (index, frame) in frames.iter().enumerate() {
            let discs = frame
                .positions
                .iter()
                .zip(radii)
                .enumerate()
                .map(|(i, (&p, &r))| (p, r, frame.values.get(i).copied().unwrap_or(f64::NAN)));
            let raster = rasterise(
                layout,
                scale,
                discs,
                frame.highlight,
                frame.shade,
                frame.chains,
            );
            draw_picture(
                &root,
                layout,
                scale,
                &raster,
                frame.tip_y,
                frame.lids,
                &frame.caption,
            )
            .map_err(e)?;
            root.present().map_err(e)?;
            on_frame(index);
        }
        Ok(())
    })
}

/// The plotting area's pixels: discs drawn over white.
/// A colour's channels as numbers to blend towards.
fn rgb_of(colour: RGBColor) -> [f64; 3] {
    [colour.0 as f64, colour.1 as f64, colour.2 as f64]
}

struct Raster {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Raster {
    fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgb: vec![255; width * height * 3],
        }
    }

    /// Moves pixel `pixel` (row-major) towards the colour `target` by the covered fraction
    /// `cover`.
    fn blend(&mut self, pixel: usize, target: [f64; 3], cover: f64) {
        let k = pixel * 3;
        for (byte, target) in self.rgb[k..k + 3].iter_mut().zip(target) {
            let old = *byte as f64;
            *byte = (old + (target - old) * cover).round() as u8;
        }
    }

    /// Paints a disc of radius `r` (pixels) centred at `(cx, cy)` (pixels, y down):
    /// `fill` inside, `edge` on the outer `edge_width` pixels, anti-aliased at the rim by
    /// the covered fraction of each pixel.
    fn disc(&mut self, cx: f64, cy: f64, r: f64, fill: RGBColor, edge: RGBColor, edge_width: f64) {
        let (w, h) = (self.width as i64, self.height as i64);
        let i0 = ((cx - r - 1.0).floor() as i64).max(0);
        let i1 = ((cx + r + 1.0).ceil() as i64).min(w - 1);
        let j0 = ((cy - r - 1.0).floor() as i64).max(0);
        let j1 = ((cy + r + 1.0).ceil() as i64).min(h - 1);
        let inner = r - edge_width;
        for j in j0..=j1 {
            let dy = j as f64 + 0.5 - cy;
            let row = (j * w) as usize;
            for i in i0..=i1 {
                let dx = i as f64 + 0.5 - cx;
                let d = (dx * dx + dy * dy).sqrt();
                let cover = (r - d + 0.5).clamp(0.0, 1.0);
                if cover <= 0.0 {
                    continue;
                }
                let t = (inner - d + 0.5).clamp(0.0, 1.0);
                let colour = [
                    edge.0 as f64 + (fill.0 as f64 - edge.0 as f64) * t,
                    edge.1 as f64 + (fill.1 as f64 - edge.1 as f64) * t,
                    edge.2 as f64 + (fill.2 as f64 - edge.2 as f64) * t,
                ];
                self.blend(row + i as usize, colour, cover);
            }
        }
    }
}

impl Raster {
    /// Paints the outer `width` pixels of a disc of radius `r` centred at `(cx, cy)` in
    /// `colour`, leaving its inside as it is; anti-aliased at both edges.
    fn ring(&mut self, cx: f64, cy: f64, r: f64, width: f64, colour: RGBColor) {
        let (w, h) = (self.width as i64, self.height as i64);
        let i0 = ((cx - r - 1.0).floor() as i64).max(0);
        let i1 = ((cx + r + 1.0).ceil() as i64).min(w - 1);
        let j0 = ((cy - r - 1.0).floor() as i64).max(0);
        let j1 = ((cy + r + 1.0).ceil() as i64).min(h - 1);
        for j in j0..=j1 {
            let dy = j as f64 + 0.5 - cy;
            for i in i0..=i1 {
                let dx = i as f64 + 0.5 - cx;
                let d = (dx * dx + dy * dy).sqrt();
                let cover = (r - d + 0.5).clamp(0.0, 1.0) * (d - (r - width) + 0.5).clamp(0.0, 1.0);
                if cover <= 0.0 {
                    continue;
                }
                self.blend((j * w + i) as usize, rgb_of(colour), cover);
            }
        }
    }

    /// Paints the segment from `a` to `b` (pixels, y down) with round ends, `half_width`
    /// pixels either side of it, anti-aliased by the covered fraction of each pixel; a
    /// segment thinner than a pixel is painted as a pixel-wide one of that much cover.
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), half_width: f64, colour: RGBColor) {
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            return;
        }
        let hw = half_width.max(0.5);
        let strength = (half_width / 0.5).min(1.0);
        let (w, h) = (self.width as i64, self.height as i64);
        let i0 = ((a.0.min(b.0) - hw - 1.0).floor() as i64).max(0);
        let i1 = ((a.0.max(b.0) + hw + 1.0).ceil() as i64).min(w - 1);
        let j0 = ((a.1.min(b.1) - hw - 1.0).floor() as i64).max(0);
        let j1 = ((a.1.max(b.1) + hw + 1.0).ceil() as i64).min(h - 1);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for j in j0..=j1 {
            let py = j as f64 + 0.5;
            for i in i0..=i1 {
                let px = i as f64 + 0.5;
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = ((px - a.0 - t * dx).powi(2) + (py - a.1 - t * dy).powi(2)).sqrt();
                let cover = (hw - d + 0.5).clamp(0.0, 1.0) * strength;
                if cover <= 0.0 {
                    continue;
                }
                self.blend((j * w + i) as usize, rgb_of(colour), cover);
            }
        }
    }
}

/// Colour of the outline of a disc of radius `rp` pixels filled with `fill`: dark grey,
/// tinted with the fill on small discs, whose one-pixel rims would otherwise outweigh
/// their fill and grey the whole picture.
fn edge_colour(rp: f64, fill: RGBColor) -> RGBColor {
    let dark = ((rp - 2.0) / 4.0).clamp(0.35, 1.0);
    let mix = |c: u8| (c as f64 + (45.0 - c as f64) * dark).round() as u8;
    RGBColor(mix(fill.0), mix(fill.1), mix(fill.2))
}

fn rasterise(
    layout: &PackingLayout,
    scale: DivergingScale,
    discs: impl Iterator<Item = ([f32; 2], f32, f64)>,
    highlight: &[usize],
    shade: Option<&GridMask>,
    chains: &[ForceLine],
) -> Raster {
    let (pw, ph) = layout.plot_pixels();
    let mut raster = Raster::new(pw as usize, ph as usize);
    let (x0, x1, y0, y1) = layout.view();
    let ppd = layout.pixels_per_dg;
    if let Some(mask) = shade {
        for j in 0..raster.height {
            let y = y1 - (j as f64 + 0.5) / ppd;
            for i in 0..raster.width {
                if mask.contains([x0 + (i as f64 + 0.5) / ppd, y]) {
                    let k = (j * raster.width + i) * 3;
                    raster.rgb[k..k + 3].copy_from_slice(&[SHADE.0, SHADE.1, SHADE.2]);
                }
            }
        }
    }
    let mut marked = Vec::new();
    for (i, (p, r, value)) in discs.enumerate() {
        let (x, y, r) = (p[0] as f64, p[1] as f64, r as f64);
        if !(x.is_finite() && y.is_finite() && r.is_finite() && r > 0.0) {
            continue;
        }
        if x + r < x0 || x - r > x1 || y + r < y0 || y - r > y1 {
            continue;
        }
        let (cx, cy, rp) = ((x - x0) * ppd, (y1 - y) * ppd, r * ppd);
        let fill = if value.is_finite() {
            scale.colour(value)
        } else {
            style::EMPTY_BIN
        };
        let fill = if chains.is_empty() {
            fill
        } else {
            let pale = |c: u8| (c as f64 + (255.0 - c as f64) * PALE_UNDER_CHAINS).round() as u8;
            RGBColor(pale(fill.0), pale(fill.1), pale(fill.2))
        };
        raster.disc(
            cx,
            cy,
            rp,
            fill,
            edge_colour(rp, fill),
            (0.12 * rp).max(0.6),
        );
        if highlight.contains(&i) {
            marked.push((cx, cy, rp, fill));
        }
    }
    for c in chains {
        let px = |p: [f64; 2]| ((p[0] - x0) * ppd, (y1 - p[1]) * ppd);
        raster.segment(px(c.from), px(c.to), 0.5 * c.width * ppd, CHAIN);
    }
    // Outlines of the highlighted discs last, so that neighbours do not cover them; over
    // force chains, the ring alone, so that the arch's own chain shows through it.
    for (cx, cy, rp, fill) in marked {
        let ring = (0.22 * rp).clamp(2.0, 4.0);
        if chains.is_empty() {
            raster.disc(cx, cy, rp, fill, BLACK, ring);
        } else {
            raster.ring(cx, cy, rp, ring, BLACK);
        }
    }
    raster
}

/// Everything but the discs, around and over the blitted raster.
fn draw_picture<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &PackingLayout,
    scale: DivergingScale,
    raster: &Raster,
    tip_y: f64,
    lids: &[Rect],
    caption: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    // One picture, drawn in the order plotters layers it (axes, data, legend): kept in
    // one piece so that the layering reads top to bottom.
    root.fill(&WHITE)?;
    chart::draw_title(root, caption)?;
    let view = layout.view();
    let (x0, x1, y0, y1) = view;
    let (pw, ph) = (raster.width as u32, raster.height as u32);
    let area = chart::plane_area(root, (LEFT_PAD, style::TITLE_HEIGHT), (pw, ph));
    let mut chart = chart::chart_on(&area, x0..x1, y0..y1)?;
    chart::draw_axes(&mut chart, &chart::Axes::PLANE)?;
    if let Some(bitmap) = BitMapElement::with_ref(
        (
            (LEFT_PAD + style::Y_LABEL_AREA) as i32,
            style::TITLE_HEIGHT as i32,
        ),
        (pw, ph),
        &raster.rgb,
    ) {
        root.draw(&bitmap)?;
    }

    // (outline, fill, outline width in pixels)
    type Shape = (Vec<(f64, f64)>, RGBColor, u32);
    let mut shapes: Vec<Shape> = Vec::new();
    let w = &layout.walls;
    let (half, slot) = (0.5 * w.width, 0.5 * w.slot_width.max(0.0));
    let thick = 1.0;
    let rect = |a: f64, b: f64, c: f64, d: f64| vec![(a, c), (b, c), (b, d), (a, d)];
    let (bottom, top) = (w.floor_y - thick, w.top_y.max(y1) + thick);
    shapes.push((rect(-half - thick, -half, bottom, top), style::WALL_FILL, 1));
    shapes.push((rect(half, half + thick, bottom, top), style::WALL_FILL, 1));
    if slot < half {
        shapes.push((rect(-half, -slot, bottom, w.floor_y), style::WALL_FILL, 1));
        shapes.push((rect(slot, half, bottom, w.floor_y), style::WALL_FILL, 1));
    }
    for &(a, b, c, d) in lids {
        if [a, b, c, d].iter().all(|v| v.is_finite()) {
            shapes.push((rect(a, b, c, d), style::LID_FILL, 1));
        }
    }
    if layout.intruder_width.is_finite() && layout.intruder_width > 0.0 && tip_y.is_finite() {
        shapes.push((
            marks::intruder_outline(layout.intruder_width, tip_y, y0 - 1.0),
            style::INTRUDER_FILL,
            2,
        ));
    }
    for (shape, fill, stroke) in shapes {
        let clipped = marks::clip_polygon(&shape, view);
        if clipped.len() < 3 {
            continue;
        }
        chart.draw_series(std::iter::once(Polygon::new(
            clipped.clone(),
            fill.filled(),
        )))?;
        let mut closed = clipped;
        closed.push(closed[0]);
        chart.draw_series(std::iter::once(PathElement::new(
            closed,
            BLACK.stroke_width(stroke),
        )))?;
    }
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x0, y0), (x1, y1)],
        BLACK.stroke_width(1),
    )))?;

    let bar_h = ph.max(160);
    let bar = root.clone().shrink(
        (
            LEFT_PAD + style::Y_LABEL_AREA + pw + 25,
            style::TITLE_HEIGHT,
        ),
        (style::COLOUR_BAR_WIDTH + style::COLOUR_BAR_LABELS, bar_h),
    );
    colour::draw_colour_bar(&bar, scale, COLOUR_BAR_LABEL)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::*;

    fn small_layout() -> PackingLayout {
        PackingLayout {
            walls: CellOutline {
                width: 12.0,
                floor_y: -6.0,
                top_y: 6.0,
                slot_width: 2.5,
            },
            intruder_width: 2.5,
            colour_range: 1.0,
            pixels_per_dg: 20.0,
            zoom: None,
        }
    }

    fn few_discs() -> Vec<([f32; 2], f32, f64)> {
        vec![
            ([-3.0, 2.0], 0.5, -1.0),
            ([3.0, 2.0], 0.625, 1.0),
            ([0.0, 3.0], 0.5, 0.0),
            ([-4.0, -4.0], 0.625, -0.5),
        ]
    }

    #[test]
    fn snapshot_has_disc_colours_at_the_disc_centres() {
        let dir = out_dir("packing");
        let path = dir.join("snapshot.png");
        let layout = small_layout();
        // A free space to shade: the square 1 < x < 2, 0.5 < y < 1.5, under the discs.
        let mut space = GridMask {
            x0: 1.0,
            y0: 0.5,
            h: 0.1,
            nx: 10,
            ny: 10,
            inside: vec![true; 100],
        };
        space.inside[0] = false;
        packing_snapshot(
            &path,
            &layout,
            &few_discs(),
            0.0,
            &[(-5.5, 5.5, 5.0, 5.8)],
            Marks {
                highlight: &[2],
                shade: Some(&space),
                chains: &[],
            },
            "state 0",
        )
        .unwrap();
        assert_eq!(png_size(&path), layout.figure_size());
        let img = image::open(&path).unwrap().to_rgb8();
        let at = |x: f64, y: f64| {
            let (px, py) = layout.pixel_of(x, y);
            img.get_pixel(px as u32, py as u32).0
        };
        let blue = at(-3.0, 2.0);
        assert!(
            blue[2] > 60 && blue[0] < 40,
            "Δy = -1 is dark blue: {blue:?}"
        );
        let red = at(3.0, 2.0);
        assert!(red[0] > 60 && red[2] < 50, "Δy = +1 is dark red: {red:?}");
        let white = at(0.0, 3.0);
        assert!(
            white.iter().all(|&c| c > 230),
            "Δy = 0 is near white: {white:?}"
        );
        // The highlighted disc (index 2) has a black ring just inside its rim.
        let ring = at(0.0, 3.0 + 0.45);
        assert!(ring.iter().all(|&c| c < 60), "arch outline: {ring:?}");
        // Background between discs stays white, the free space is shaded; the intruder
        // (below the tip) is grey.
        assert_eq!(at(-1.5, 4.5), [255, 255, 255]);
        assert_eq!(at(1.5, 1.0), [SHADE.0, SHADE.1, SHADE.2]);
        assert_eq!(at(1.05, 0.55), [255, 255, 255], "a point out of the set");
        assert_eq!(at(0.0, -2.0), [105, 105, 105]);
        // The lid is drawn.
        assert_eq!(at(0.0, 5.4), [181, 160, 125]);
        no_temporary_left(&dir);
    }

    #[test]
    fn gif_has_one_frame_per_state() {
        let dir = out_dir("packing_gif");
        let path = dir.join("frames.gif");
        let mut layout = small_layout();
        layout.pixels_per_dg = 6.0;
        layout.zoom = Some((-5.0, 5.0, -3.0, 5.0));
        let positions: Vec<Vec<[f32; 2]>> = (0..5)
            .map(|k| {
                few_discs()
                    .iter()
                    .map(|d| [d.0[0], d.0[1] - 0.2 * k as f32])
                    .collect()
            })
            .collect();
        let radii: Vec<f32> = few_discs().iter().map(|d| d.1).collect();
        let values: Vec<Vec<f64>> = (0..5).map(|k| vec![-0.2 * k as f64; 4]).collect();
        let frames: Vec<PackingFrame> = (0..5)
            .map(|k| PackingFrame {
                positions: &positions[k],
                values: &values[k],
                tip_y: -(k as f64) / 16.0,
                lids: &[],
                highlight: &[],
                shade: None,
                chains: &[],
                caption: format!("step {k}, N_A = {}", 3 * k),
            })
            .collect();
        packing_frames_gif(&path, &layout, &radii, &frames, 100).unwrap();
        let file = std::fs::File::open(&path).unwrap();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(file).unwrap();
        assert_eq!(
            (decoder.width() as u32, decoder.height() as u32),
            layout.figure_size()
        );
        let mut count = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            count += 1;
        }
        assert_eq!(count, 5);
        assert_no_data(packing_frames_gif(&path, &layout, &radii, &[], 100));
        no_temporary_left(&dir);
    }

    #[test]
    fn invalid_layout_is_refused() {
        // No scale at all, and one that would make a picture of millions of pixels a side.
        for pixels_per_dg in [f64::NAN, 1e6] {
            let layout = PackingLayout {
                pixels_per_dg,
                ..small_layout()
            };
            let path = out_dir("packing_bad").join("bad.png");
            let drawn = packing_snapshot(
                &path,
                &layout,
                &few_discs(),
                0.0,
                &[],
                Marks::default(),
                "c",
            );
            assert!(drawn.is_err(), "{pixels_per_dg}");
            assert!(!path.exists());
        }
    }
}
