//! The colours of the figures: one colour per curve, and the colour scales of the maps
//! (sequential, diverging, symmetric-logarithmic) with their colour bars.

use super::style::{label_font, tick_font, tick_label, COLOUR_BAR_WIDTH, EMPTY_BIN};
use plotters::coord::Shift;
use plotters::prelude::*;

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

pub(crate) fn rgb(c: colorous::Color) -> RGBColor {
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

pub(crate) fn largest_magnitude(values: impl Iterator<Item = f64>) -> Option<f64> {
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
pub(crate) struct BarAxis {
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
}
