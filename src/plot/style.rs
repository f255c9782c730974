//! The shared look of all figures: font, sizes, colours, colour bars and small drawing
//! helpers.
//!
//! Text is rendered by ab_glyph from DejaVu Sans, bundled in the crate and registered once
//! under the family name [`FONT`]; builds need no fontconfig and the figures are identical
//! on every machine.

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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn ranges_ignore_non_finite_values() {
        assert_eq!(
            padded_range([1.0, f64::NAN, 3.0].into_iter(), 0.0),
            Some((1.0, 3.0))
        );
        assert_eq!(padded_range(std::iter::empty(), 0.1), None);
        assert_eq!(log_range([-1.0, 0.0].into_iter(), 2.0), None);
        assert_eq!(log_range([1.0, 100.0].into_iter(), 2.0), Some((0.5, 200.0)));
    }
}
