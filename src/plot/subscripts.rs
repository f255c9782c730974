//! The figures' units written as the paper and the HTML report write them: `d_g` (the
//! small discs' diameter) and `m_g` (their mass) with the `g` set as a subscript, in every
//! title, axis name, tick, legend and caption of every figure.
//!
//! It is a drawing backend around another: text passes through unchanged unless it holds
//! one of the units, which is then drawn in runs, the subscript smaller and lowered. Every
//! other call goes straight to the inner backend, so pictures without those units are the
//! inner backend's, pixel for pixel.

use plotters::prelude::{DrawingBackend, FontDesc, TextStyle};
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// The units whose last letter is a subscript, as figures spell them in plain text.
pub const UNITS: [&str; 2] = ["d_g", "m_g"];
/// Size of a subscript against the text around it.
const SUBSCRIPT_SCALE: f64 = 0.7;
/// How far a subscript's baseline sits below the text's, in the text's size.
const SUBSCRIPT_DROP: f64 = 0.2;

/// A drawing backend that sets the `g` of `d_g` and `m_g` as a subscript.
pub struct Subscripts<B> {
    inner: B,
}

impl<B: DrawingBackend> Subscripts<B> {
    /// Wraps `inner`.
    pub fn new(inner: B) -> Self {
        Subscripts { inner }
    }
}

/// One run of a text: its characters and whether they are a subscript.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Run {
    text: String,
    subscript: bool,
}

/// `text` cut into runs at each unit's subscript; `None` when it holds no unit.
fn runs(text: &str) -> Option<Vec<Run>> {
    if !UNITS.iter().any(|u| text.contains(u)) {
        return None;
    }
    let mut out = Vec::new();
    let mut plain = String::new();
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(unit) = UNITS.iter().find(|u| rest.starts_with(**u)) {
            let (base, sub) = unit.split_once('_').expect("a unit holds `_`");
            plain.push_str(base);
            out.push(Run {
                text: std::mem::take(&mut plain),
                subscript: false,
            });
            out.push(Run {
                text: sub.to_string(),
                subscript: true,
            });
            rest = &rest[unit.len()..];
        } else {
            let c = rest.chars().next().expect("not empty");
            plain.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    if !plain.is_empty() {
        out.push(Run {
            text: plain,
            subscript: false,
        });
    }
    Some(out)
}

/// A text style of `size`, the rest (family, style, colour, rotation) as `style`'s, and
/// anchored at its upper left corner: what each run is drawn with.
fn run_style<S: BackendTextStyle>(style: &S, size: f64) -> TextStyle<'_> {
    TextStyle {
        font: FontDesc::new(style.family(), size, style.style()).transform(style.transform()),
        color: style.color(),
        pos: Default::default(),
    }
}

fn font_error<E: std::error::Error + Send + Sync + 'static, B: std::error::Error + Send + Sync>(
    e: E,
) -> DrawingErrorKind<B> {
    DrawingErrorKind::FontError(Box::new(e))
}

/// The runs of a text with their offsets from its upper left corner in the text's own
/// frame (before rotation) and their sizes, and the whole text's width and height.
type Layout = (Vec<(Run, (i32, i32), f64)>, (i32, i32));

fn layout<S: BackendTextStyle, B: std::error::Error + Send + Sync>(
    runs: Vec<Run>,
    style: &S,
) -> Result<Layout, DrawingErrorKind<B>> {
    let size = style.size();
    let sub_size = size * SUBSCRIPT_SCALE;
    let height = {
        let ((_, y0), (_, y1)) = style.layout_box("x").map_err(font_error)?;
        y1 - y0
    };
    // Each run's glyphs hang from a baseline half their size below the run's top.
    let sub_dy = (size * (0.5 + SUBSCRIPT_DROP) - sub_size * 0.5).round() as i32;
    let mut x = 0;
    let mut placed = Vec::new();
    for run in runs {
        let run_size = if run.subscript { sub_size } else { size };
        let ((x0, _), (x1, _)) = run_style(style, run_size)
            .font
            .layout_box(&run.text)
            .map_err(font_error)?;
        let dy = if run.subscript { sub_dy } else { 0 };
        placed.push((run, (x, dy), run_size));
        x += x1 - x0;
    }
    Ok((placed, (x, height)))
}

impl<B: DrawingBackend> DrawingBackend for Subscripts<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let Some(runs) = runs(text) else {
            return self.inner.estimate_text_size(text, style);
        };
        let (_, (w, h)) = layout(runs, style)?;
        Ok((w.max(0) as u32, h.max(0) as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let Some(runs) = runs(text) else {
            return self.inner.draw_text(text, style, pos);
        };
        let (placed, (w, h)) = layout(runs, style)?;
        // The whole text is anchored as the inner backend anchors one run.
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let transform = style.transform();
        for (run, (x, y), size) in placed {
            let (ox, oy) = transform.transform(dx + x, dy + y);
            self.inner
                .draw_text(&run.text, &run_style(style, size), (pos.0 + ox, pos.1 + oy))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(runs: &[Run]) -> Vec<(&str, bool)> {
        runs.iter()
            .map(|r| (r.text.as_str(), r.subscript))
            .collect()
    }

    #[test]
    fn units_are_cut_at_their_subscript() {
        assert_eq!(runs("x (cm)"), None);
        assert_eq!(
            texts(&runs("x (d_g)").unwrap()),
            vec![("x (d", false), ("g", true), (")", false)]
        );
        assert_eq!(
            texts(&runs("load (m_g g), area (d_g²)").unwrap()),
            vec![
                ("load (m", false),
                ("g", true),
                (" g), area (d", false),
                ("g", true),
                ("²)", false)
            ]
        );
        // Characters of several bytes before a unit are kept whole.
        assert_eq!(
            texts(&runs("γ₀ (d_g)").unwrap()),
            vec![("γ₀ (d", false), ("g", true), (")", false)]
        );
    }
}
