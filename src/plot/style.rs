//! The shared look of all figures: font, sizes, colours, colour bars and small drawing
//! helpers.
//!
//! Text is rendered by ab_glyph from DejaVu Sans, bundled in the crate and registered once
//! under the family name [`FONT`]; builds need no fontconfig and the figures are identical
//! on every machine.

use plotters::chart::{ChartContext, SeriesLabelPosition};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

/// Font family name under which the bundled font is registered.
pub const FONT: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// Size in pixels of the ordinary line plots (profiles, PDFs, parameter against `D`).
pub const FIGURE_SIZE: (u32, u32) = (1000, 700);
/// Width in pixels of a displacement map; its height follows the cell's aspect ratio
/// (equal length per `d_g` on both axes), within [`MAP_HEIGHT_RANGE`].
pub const MAP_WIDTH: u32 = 1100;
/// Smallest and largest height in pixels of a displacement map.
pub const MAP_HEIGHT_RANGE: (u32, u32) = (400, 1400);
/// Size in pixels of a figure of two panels side by side (survival functions of waiting
/// times, fitted parameters per region against `D`).
pub const TWO_PANEL_SIZE: (u32, u32) = (1400, 650);
/// Width of a stacked time-series figure; its height grows with the number of panels.
pub const SERIES_WIDTH: u32 = 1000;
/// Height of one panel of a stacked time series.
pub const PANEL_HEIGHT: u32 = 220;
/// Height reserved for a figure's title.
pub const TITLE_HEIGHT: u32 = 50;

/// Font sizes in pixels.
pub const TITLE_FONT: u32 = 26;
pub const LABEL_FONT: u32 = 22;
pub const TICK_FONT: u32 = 18;
pub const LEGEND_FONT: u32 = 18;

/// Width in pixels of the left label area (tick labels and the rotated axis name).
pub const Y_LABEL_AREA: u32 = 100;
/// Height in pixels of the bottom label area (tick labels and the axis name).
pub const X_LABEL_AREA: u32 = 65;
/// Width of the colour bar itself and of its label area.
pub const COLOUR_BAR_WIDTH: u32 = 28;
pub const COLOUR_BAR_LABELS: u32 = 95;

/// Marker half-size in pixels.
pub const MARKER_SIZE: i32 = 6;
/// Line width of curves in pixels.
pub const LINE_WIDTH: u32 = 2;

/// Colour of empty bins (no disc ever recorded there).
pub const EMPTY_BIN: RGBColor = RGBColor(215, 215, 215);
/// Fill of the intruder and of the cell's walls.
pub const INTRUDER_FILL: RGBColor = RGBColor(105, 105, 105);
pub const WALL_FILL: RGBColor = RGBColor(70, 70, 70);
/// Fill of the lids (confining weights).
pub const LID_FILL: RGBColor = RGBColor(181, 160, 125);

/// Registers the bundled font with plotters, once per process; false if the bundled
/// bytes are not a font (a corrupted build).
pub fn ensure_font() -> bool {
    static ONCE: Once = Once::new();
    static OK: AtomicBool = AtomicBool::new(false);
    ONCE.call_once(|| {
        let ok = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok();
        OK.store(ok, Ordering::SeqCst);
    });
    OK.load(Ordering::SeqCst)
}

/// An axis name for a length in `d_g`, e.g. `length_label("x")` = `"x (d_g)"`.
pub fn length_label(quantity: &str) -> String {
    format!("{quantity} (d_g)")
}

/// The font of tick labels, axis names, titles and legends.
pub fn tick_font() -> TextStyle<'static> {
    (FONT, TICK_FONT).into_font().into()
}
pub fn label_font() -> TextStyle<'static> {
    (FONT, LABEL_FONT).into_font().into()
}
pub fn title_font() -> TextStyle<'static> {
    (FONT, TITLE_FONT).into_font().into()
}
pub fn legend_font() -> TextStyle<'static> {
    (FONT, LEGEND_FONT).into_font().into()
}

/// Tick label of a linear axis: integers without decimals ("20", not "20.0"), other
/// values with at most three decimals, trailing zeros dropped.
pub fn tick_label(v: &f64) -> String {
    let v = *v;
    if !v.is_finite() {
        return String::new();
    }
    if (v - v.round()).abs() <= 1e-9 * v.abs().max(1.0) {
        let r = v.round();
        return format!("{}", if r == 0.0 { 0.0 } else { r });
    }
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The multiples of each power of ten labelled on a logarithmic axis spanning `decades`
/// decades: the powers alone on a wide axis, 1, 2 and 5 on one of at most two decades, and
/// every multiple on one shorter than a decade, so that an axis always carries labels and
/// they never crowd.
fn labelled_mantissas(decades: f64) -> &'static [f64] {
    if decades > 2.05 {
        &[1.0]
    } else if decades >= 0.9 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    }
}

/// A logarithmic axis over `[lo, hi]` whose ticks are given rather than left to plotters
/// (whose own put a grid line and a label at each power of ten twice, from the decade
/// below and from the decade itself): labels at [`labelled_mantissas`] of each power of
/// ten, light grid lines at every multiple 1..9.
pub fn log_axis(
    lo: f64,
    hi: f64,
) -> plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>> {
    use plotters::coord::combinators::{BindKeyPoints, IntoLogRange};
    let decades = (hi / lo).log10();
    let mut bold = Vec::new();
    let mut light = Vec::new();
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    for k in k0..=k1 {
        let power = 10f64.powi(k);
        for m in 1..=9 {
            let v = f64::from(m) * power;
            if v < lo || v > hi {
                continue;
            }
            light.push(v);
            if labelled_mantissas(decades).contains(&f64::from(m)) {
                bold.push(v);
            }
        }
    }
    (lo..hi)
        .log_scale()
        .with_key_points(bold)
        .with_light_points(light)
}

/// Tick label of a logarithmic axis spanning `decades` decades: the powers of ten and the
/// multiples [`labelled_mantissas`] says, so the labels never crowd; plain numbers from
/// 0.001 to 1000, `10⁻⁴` beyond.
pub fn log_tick_label(v: f64, decades: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let k = v.log10().floor();
    let mantissa = v / 10f64.powf(k);
    let near = |m: f64| (mantissa - m).abs() < 1e-6 * m;
    let (m, k) = if near(10.0) {
        (1.0, k + 1.0)
    } else {
        (mantissa, k)
    };
    let labelled = near(10.0) || labelled_mantissas(decades).iter().any(|&m| near(m));
    if !labelled {
        return String::new();
    }
    let k = k as i32;
    if (-3..=3).contains(&k) {
        return tick_label(&(m.round() * 10f64.powi(k)));
    }
    let power = format!("10{}", superscript(k));
    if (m - 1.0).abs() < 1e-6 {
        power
    } else {
        format!("{}·{power}", m.round())
    }
}

fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// Qualitative palette for several curves (one per intruder width): the Okabe-Ito
/// colours, distinguishable with the common colour-vision deficiencies, darkest first.
pub fn curve_colour(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 7] = [
        RGBColor(0, 114, 178),   // blue
        RGBColor(213, 94, 0),    // vermillion
        RGBColor(0, 158, 115),   // bluish green
        RGBColor(204, 121, 167), // reddish purple
        RGBColor(230, 159, 0),   // orange
        RGBColor(86, 180, 233),  // sky blue
        RGBColor(0, 0, 0),       // black
    ];
    PALETTE[i % PALETTE.len()]
}

/// Diverging colour map (ColorBrewer RdBu): `t = -1` dark blue, `0` near-white, `+1` dark
/// red; `t` is clamped to `[-1, 1]`, a NaN gives [`EMPTY_BIN`]. Blue is downward
/// displacement, red upward.
pub fn diverging(t: f64) -> RGBColor {
    if t.is_nan() {
        return EMPTY_BIN;
    }
    // colorous' RdBu runs from red (0) to blue (1): blue is downward, at t = -1.
    rgb(colorous::RED_BLUE.eval_continuous(0.5 * (1.0 - t.clamp(-1.0, 1.0))))
}

fn rgb(c: colorous::Color) -> RGBColor {
    RGBColor(c.r, c.g, c.b)
}

/// Sequential colour map (viridis): `t = 0` dark purple to `t = 1` yellow; clamped, NaN
/// gives [`EMPTY_BIN`].
pub fn sequential(t: f64) -> RGBColor {
    if t.is_nan() {
        return EMPTY_BIN;
    }
    rgb(colorous::VIRIDIS.eval_continuous(t.clamp(0.0, 1.0)))
}

/// A colour scale of a signed field on the diverging map [`diverging`]: each value has a
/// position `t` in `[-1, 1]` along the map (and along its colour bar), and the bar is
/// labelled at a few tick values.
pub trait ColourScale {
    /// Position of `value` on the map, in `[-1, 1]` (clamped beyond the scale's range);
    /// NaN for NaN.
    fn position(&self, value: f64) -> f64;
    /// The values labelled on the colour bar, increasing, all within the scale's range.
    fn ticks(&self) -> Vec<f64>;
    /// Colour at position `t` of the map: the diverging map (blue downward, red upward).
    fn map_colour(&self, t: f64) -> RGBColor {
        diverging(t)
    }
    /// Colour of `value`.
    fn colour(&self, value: f64) -> RGBColor {
        self.map_colour(self.position(value))
    }
}

impl<S: ColourScale + ?Sized> ColourScale for &S {
    fn position(&self, value: f64) -> f64 {
        (**self).position(value)
    }
    fn ticks(&self) -> Vec<f64> {
        (**self).ticks()
    }
    fn map_colour(&self, t: f64) -> RGBColor {
        (**self).map_colour(t)
    }
}

/// A linear sequential colour scale (viridis) from `lo` to `hi`, for a field of one sign
/// (a stress, a packing fraction): beyond the range, the end colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequentialScale {
    pub lo: f64,
    pub hi: f64,
}

impl SequentialScale {
    /// The scale from the 1st to the 99th percentile of the finite values (so that a few
    /// bins at a wall or an outlier do not wash out the field); `[0, 1]` when none is
    /// finite, widened when they are all equal.
    pub fn of_percentiles(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
        if v.is_empty() {
            return Self { lo: 0.0, hi: 1.0 };
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        let (lo, hi) = (at(0.01), at(0.99));
        if hi > lo {
            Self { lo, hi }
        } else {
            let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
            Self {
                lo: lo - pad,
                hi: hi + pad,
            }
        }
    }
}

impl ColourScale for SequentialScale {
    fn position(&self, value: f64) -> f64 {
        if value.is_nan() {
            return f64::NAN;
        }
        (2.0 * (value - self.lo) / (self.hi - self.lo) - 1.0).clamp(-1.0, 1.0)
    }

    /// Evenly spaced ticks within the range, 3 to 6 of them, on a step of 1, 2 or 5 times a
    /// power of ten.
    fn ticks(&self) -> Vec<f64> {
        let span = self.hi - self.lo;
        let mut k = span.log10().floor() as i32 - 2;
        loop {
            for m in [1.0, 2.0, 5.0] {
                let step = m * 10f64.powi(k);
                let first = (self.lo / step).ceil() as i64;
                let last = (self.hi / step).floor() as i64;
                if last - first < 6 {
                    return (first..=last).map(|i| i as f64 * step).collect();
                }
            }
            k += 1;
        }
    }

    fn map_colour(&self, t: f64) -> RGBColor {
        sequential(0.5 * (t + 1.0))
    }
}

/// A linear diverging colour scale symmetric about 0: values `-half_range..half_range`
/// span the map; beyond, the end colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergingScale {
    pub half_range: f64,
}

impl DivergingScale {
    /// The scale for the given half range; a non-finite or non-positive one falls back on
    /// the largest `|value|` (and on 1 when all values are 0 or none is finite).
    pub fn new(half_range: f64, values: impl Iterator<Item = f64>) -> Self {
        if half_range.is_finite() && half_range > 0.0 {
            return Self { half_range };
        }
        Self {
            half_range: largest_magnitude(values).map_or(1.0, nice_ceil),
        }
    }

    /// The scale whose half range is the 99th percentile of `|value|` (finite values only),
    /// rounded up as in [`DivergingScale::new`]: the few values beyond it take the end
    /// colours, so that one outlier does not wash out the field. 1 when no value is finite.
    pub fn at_99th_percentile(values: impl Iterator<Item = f64>) -> Self {
        let mut magnitudes: Vec<f64> = values.filter(|v| v.is_finite()).map(f64::abs).collect();
        if magnitudes.is_empty() {
            return Self { half_range: 1.0 };
        }
        magnitudes.sort_by(f64::total_cmp);
        let p99 = magnitudes[((magnitudes.len() - 1) as f64 * 0.99).round() as usize];
        Self::new(f64::NAN, std::iter::once(p99))
    }

    /// Colour of `value`.
    pub fn colour(&self, value: f64) -> RGBColor {
        diverging(value / self.half_range)
    }
}

impl ColourScale for DivergingScale {
    fn position(&self, value: f64) -> f64 {
        (value / self.half_range).clamp(-1.0, 1.0)
    }

    /// Evenly spaced ticks symmetric about 0, at most 7, on a step of 1, 2 or 5 times a
    /// power of ten.
    fn ticks(&self) -> Vec<f64> {
        let h = self.half_range;
        let mut k = h.log10().floor() as i32 - 2;
        loop {
            for m in [1.0, 2.0, 5.0] {
                let step = m * 10f64.powi(k);
                let n = (h / step * (1.0 + 1e-9)).floor() as i64;
                if 2 * n < 7 {
                    return (-n..=n).map(|i| i as f64 * step).collect();
                }
            }
            k += 1;
        }
    }
}

/// A symmetric logarithmic colour scale: `t = sign(v) ln(1 + |v|/c) / ln(1 + v_max/c)`.
/// Below the linear threshold `c` the scale is nearly linear; above it, each factor in
/// `|v|` moves the colour by the same step, so one map resolves both displacements of
/// several `d_g` and of tenths of a `d_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymLogScale {
    /// Largest `|value|` of the scale (the ends of the map).
    pub v_max: f64,
    /// Linear threshold `c` (> 0).
    pub linear_threshold: f64,
}

impl SymLogScale {
    /// The scale reaching the largest finite `|value|` rounded up to a nice number (1 when
    /// no value is finite or all are 0), with linear threshold `linear_threshold`.
    pub fn new(linear_threshold: f64, values: impl Iterator<Item = f64>) -> Self {
        Self {
            v_max: largest_magnitude(values).map_or(1.0, nice_ceil),
            linear_threshold,
        }
    }
}

impl ColourScale for SymLogScale {
    fn position(&self, value: f64) -> f64 {
        let c = self.linear_threshold;
        let t = (value.abs() / c).ln_1p() / (self.v_max / c).ln_1p();
        (value.signum() * t).clamp(-1.0, 1.0)
    }

    /// 0 and `±1, ±3` times powers of ten within `±v_max` and not below the linear threshold
    /// (nor a tenth of `v_max`) that stay clear of one another on the bar (a tenth of its
    /// half length apart), largest first, then `±v_max` if it is clear of them.
    fn ticks(&self) -> Vec<f64> {
        const GAP: f64 = 0.1;
        let mut kept: Vec<f64> = Vec::new();
        let clear = |kept: &[f64], v: f64| {
            let t = self.position(v);
            t >= GAP && kept.iter().all(|&k| (self.position(k) - t).abs() >= GAP)
        };
        // Nothing below the linear threshold is labelled, unless the whole scale is small.
        let lowest = self.linear_threshold.min(0.1 * self.v_max);
        let top = self.v_max.log10().floor() as i32;
        for k in (lowest.log10().floor() as i32..=top).rev() {
            for m in [3.0, 1.0] {
                // Divided for negative powers, so that 0.3 is the double nearest 0.3.
                let v = if k < 0 {
                    m / 10f64.powi(-k)
                } else {
                    m * 10f64.powi(k)
                };
                if v >= lowest && v <= self.v_max * (1.0 + 1e-9) && clear(&kept, v) {
                    kept.push(v);
                }
            }
        }
        if !kept
            .iter()
            .any(|&k| (k - self.v_max).abs() <= 1e-9 * self.v_max)
            && clear(&kept, self.v_max)
        {
            kept.push(self.v_max);
        }
        let mut ticks: Vec<f64> = kept.iter().map(|v| -v).chain([0.0]).collect();
        ticks.extend(kept.iter().copied());
        ticks.sort_by(f64::total_cmp);
        ticks
    }
}

fn largest_magnitude(values: impl Iterator<Item = f64>) -> Option<f64> {
    let max = values
        .filter(|v| v.is_finite())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    (max > 0.0).then_some(max)
}

/// The smallest of 1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten that is at least `v` (> 0), so
/// an automatic colour scale ends on a labelled tick.
pub(crate) fn nice_ceil(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|&c| c >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// Draws a vertical colour bar for `scale` filling `area` (the bar on the left, tick
/// labels and the axis name `label` on the right). The bar runs along the scale's
/// position `t` from -1 (bottom) to 1 (top); each tick value is labelled at its position,
/// so that values can be read off a non-linear bar.
pub(crate) fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: impl ColourScale,
    label: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let ticks: Vec<(f64, f64)> = scale
        .ticks()
        .into_iter()
        .map(|v| (scale.position(v), v))
        .collect();
    let positions: Vec<f64> = ticks.iter().map(|&(t, _)| t).collect();
    let mut chart = ChartBuilder::on(area)
        .right_y_label_area_size(w.saturating_sub(COLOUR_BAR_WIDTH))
        .build_cartesian_2d(0.0..1.0, -1.0..1.0)?
        .set_secondary_coord(
            0.0..1.0,
            BarAxis {
                inner: (-1.0..1.0).into(),
                ticks: positions,
            },
        );
    let slices = 256;
    chart.draw_series((0..slices).map(|i| {
        let t0 = -1.0 + 2.0 * i as f64 / slices as f64;
        let t1 = -1.0 + 2.0 * (i + 1) as f64 / slices as f64;
        Rectangle::new(
            [(0.0, t0), (1.0, t1)],
            scale.map_colour(0.5 * (t0 + t1)).filled(),
        )
    }))?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, -1.0), (1.0, 1.0)],
        BLACK.stroke_width(1),
    )))?;
    let value_at = |t: &f64| {
        ticks
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .map_or(f64::NAN, |&(_, v)| v)
    };
    chart
        .configure_secondary_axes()
        .y_desc(label)
        // A leading space keeps the labels clear of the bar's edge.
        .y_label_formatter(&|t| format!(" {}", tick_label(&value_at(t))))
        .label_style(tick_font())
        .axis_desc_style(label_font())
        .draw()?;
    Ok(())
}

/// The axis along a colour bar: the position `t` in `[-1, 1]`, ticked at given positions
/// only (light mesh points none).
struct BarAxis {
    inner: plotters::coord::types::RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ranged for BarAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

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

/// `(min, max)` of the finite values, widened by `pad` of the span on each side; a single
/// value gets a span of 10 % of its size (or 1). `None` when no value is finite.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        let half = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return Some((lo - half, hi + half));
    }
    let span = hi - lo;
    Some((lo - pad * span, hi + pad * span))
}

/// `(min, max)` of the finite positive values, widened by the factor `pad` on each side
/// (for logarithmic axes). `None` when no value is positive.
pub(crate) fn log_range(values: impl Iterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    if hi / lo < 1.0 + 1e-9 {
        return Some((lo / 2.0, hi * 2.0));
    }
    Some((lo / pad, hi * pad))
}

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

/// The plural ending for `n` things: "" for one, "s" otherwise.
pub fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// `"2.1 ± 0.1"`: the value rounded to the first significant digit of its uncertainty;
/// without a usable uncertainty, the value with three significant digits.
pub fn format_with_error(value: f64, error: f64) -> String {
    // A spread below rounding (every resample the same, as when one run holds all the
    // events) is no spread: printed as 0 at the value's own precision.
    if error.is_finite() && value.is_finite() && error <= 1e-9 * value.abs() {
        return format!("{} ± 0", format_with_error(value, f64::NAN));
    }
    if error.is_finite() && error > 0.0 && value.is_finite() {
        let decimals = (-error.log10().floor()).clamp(0.0, 8.0) as usize;
        format!("{value:.decimals$} ± {error:.decimals$}")
    } else if value.is_finite() && value != 0.0 {
        let decimals = (2.0 - value.abs().log10().floor()).clamp(0.0, 8.0) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{value}")
    }
}

/// Relative outline (pixels) of marker shape `shape`; `None` is a circle. Shapes cycle
/// with the curve index so that curves stay distinct in grey print.
fn marker_polygon(shape: usize, s: i32) -> Option<Vec<(i32, i32)>> {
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
    match marker_polygon(shape, s) {
        None => {
            let anno = chart.draw_series(
                points
                    .iter()
                    .map(|&p| EmptyElement::at(p) + Circle::new((0, 0), s, style)),
            )?;
            if let Some(label) = label {
                anno.label(label).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(
                            vec![(-line, 0), (line, 0)],
                            colour.stroke_width(LINE_WIDTH),
                        )
                        + Circle::new((0, 0), s, style)
                });
            }
        }
        Some(shape) => {
            let legend_shape = shape.clone();
            let anno = chart.draw_series(
                points
                    .iter()
                    .map(|&p| EmptyElement::at(p) + Polygon::new(shape.clone(), style)),
            )?;
            if let Some(label) = label {
                anno.label(label).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(
                            vec![(-line, 0), (line, 0)],
                            colour.stroke_width(LINE_WIDTH),
                        )
                        + Polygon::new(legend_shape.clone(), style)
                });
            }
        }
    }
    Ok(())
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
const LEGEND_SAMPLE: u32 = 30;
const LEGEND_SAMPLE_GAP: u32 = 8;
const LEGEND_COLUMN_GAP: u32 = 40;
const LEGEND_ROW: u32 = 28;
const LEGEND_PAD: u32 = 8;
/// Space above a legend band, between it and the axis names of the panels.
const LEGEND_TOP_GAP: u32 = 12;

/// Columns, column width and rows of a legend band of `entries` across `width` pixels:
/// as many equal columns as fit, filled row by row.
fn legend_grid<DB: DrawingBackend>(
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
    fn diverging_map_is_symmetric_and_white_at_zero() {
        let c = diverging(0.0);
        assert!(c.0 > 230 && c.1 > 230 && c.2 > 230, "near-white: {c:?}");
        let blue = diverging(-1.0);
        let red = diverging(1.0);
        assert!(blue.2 > blue.0 && red.0 > red.2);
        assert_eq!(diverging(-5.0), blue, "clamped");
        assert_eq!(diverging(f64::NAN), EMPTY_BIN);
        let s = DivergingScale::new(f64::NAN, [-3.3, 2.0].into_iter());
        assert_eq!(
            s.half_range, 4.0,
            "largest |value| 3.3 rounded up to a nice 4"
        );
        assert_eq!(
            DivergingScale::new(f64::NAN, [9.6].into_iter()).half_range,
            10.0
        );
        assert_eq!(DivergingScale::new(2.0, [9.6].into_iter()).half_range, 2.0);
        assert_eq!(DivergingScale::new(0.0, std::iter::empty()).half_range, 1.0);
    }

    #[test]
    fn sequential_map_runs_dark_to_light() {
        let lum = |c: RGBColor| c.0 as u32 + c.1 as u32 + c.2 as u32;
        assert!(lum(sequential(0.0)) < lum(sequential(0.5)));
        assert!(lum(sequential(0.5)) < lum(sequential(1.0)));
    }

    #[test]
    fn value_with_error_is_rounded_to_its_uncertainty() {
        assert_eq!(format_with_error(2.134, 0.1), "2.1 ± 0.1");
        assert_eq!(format_with_error(2.134, 0.03), "2.13 ± 0.03");
        assert_eq!(format_with_error(12.6, 1.4), "13 ± 1");
        assert_eq!(format_with_error(2.134, f64::NAN), "2.13");
        // One run holding every event: the bootstrap's spread is rounding, not an error.
        assert_eq!(format_with_error(241.78845533721534, 3e-14), "242 ± 0");
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(&20.0), "20");
        assert_eq!(tick_label(&-0.0), "0");
        assert_eq!(tick_label(&2.5), "2.5");
        assert_eq!(tick_label(&0.125), "0.125");
        assert_eq!(log_tick_label(100.0, 3.0), "100");
        assert_eq!(log_tick_label(0.001, 3.0), "0.001");
        assert_eq!(log_tick_label(1e-5, 3.0), "10⁻⁵");
        assert_eq!(log_tick_label(30.0, 3.0), "");
        assert_eq!(log_tick_label(20.0, 1.0), "20");
        assert_eq!(log_tick_label(5e-6, 1.0), "5·10⁻⁶");
    }

    #[test]
    fn a_log_axis_has_each_tick_once_and_always_some_labels() {
        use plotters::coord::ranged1d::{BoldPoints, LightPoints, Ranged};
        for (lo, hi) in [(0.7, 25.0), (0.17, 1.3), (1e-6, 1.0), (3.0, 4.0)] {
            let axis = log_axis(lo, hi);
            let bold = axis.key_points(BoldPoints(100));
            let light = axis.key_points(LightPoints::new(10, 100));
            for ticks in [&bold, &light] {
                assert!(
                    ticks.windows(2).all(|w| w[1] > w[0] * 1.05),
                    "{lo}..{hi}: {ticks:?}"
                );
                assert!(ticks.iter().all(|&v| (lo..=hi).contains(&v)));
            }
            let decades = (hi / lo).log10();
            let labels: Vec<String> = bold.iter().map(|&v| log_tick_label(v, decades)).collect();
            assert!(
                labels.iter().all(|l| !l.is_empty()),
                "{lo}..{hi}: {labels:?}"
            );
            assert!(!labels.is_empty(), "{lo}..{hi}: no label");
        }
        assert_eq!(
            log_axis(0.7, 25.0).key_points(BoldPoints(100)),
            vec![1.0, 2.0, 5.0, 10.0, 20.0]
        );
    }

    #[test]
    fn polygon_is_clipped_to_the_view() {
        let square = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        let clipped = clip_polygon(&square, (0.0, 2.0, 0.0, 2.0));
        assert_eq!(clipped.len(), 4);
        assert!(clipped.iter().all(|p| p.0 >= 0.0 && p.1 >= 0.0));
        assert!(clip_polygon(&square, (5.0, 6.0, 5.0, 6.0)).is_empty());
    }

    #[test]
    fn ranges_ignore_non_finite_values() {
        assert_eq!(
            padded_range([1.0, f64::NAN, 3.0].into_iter(), 0.0),
            Some((1.0, 3.0))
        );
        assert_eq!(padded_range(std::iter::empty(), 0.1), None);
        assert_eq!(log_range([-1.0, 0.0].into_iter(), 2.0), None);
        assert_eq!(log_range([1.0, 100.0].into_iter(), 2.0), Some((0.5, 200.0)));
    }

    #[test]
    fn legend_avoids_the_data() {
        let upper_right_crowded = [(0.9, 0.9), (0.8, 0.7), (0.1, 0.1)];
        assert_eq!(
            legend_position(&upper_right_crowded),
            SeriesLabelPosition::UpperLeft
        );
    }
}
