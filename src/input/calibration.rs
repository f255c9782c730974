//! The calibration of an experiment: how the pixels of the camera's tracks become the
//! frame and units of SPEC.md (`x` from the intruder's axis, `y` up from the tip's initial
//! height, lengths in `d_g`), which frames are rest states, where the tip is in each, and
//! how the discs' sizes are told apart.
//!
//! A calibration is a RON file (`scenes/calibration-example.ron` documents every field):
//!
//! ```text
//! Calibration(
//!     d_g_per_pixel: 0.04,          // or mm_per_pixel: 0.16 (with d_g_mm: 4.0, the default)
//!     axis_x_px: 812.5,             // image x of the intruder's axis, px
//!     tip_y_px: 640.0,              // image y of the tip's top in the first rest frame, px
//!     y_down: true,                 // image y grows downward (default)
//!     flip_x: false,                // image x grows to the cell's left (default false)
//!     rotation_deg: 0.0,            // the cell's horizontal as seen in the image, ccw (default 0)
//!     rest_frames: Every(every: 10, first: 0), // or All (default), or List([0, 12, 25])
//!     tip_heights: FromScene,       // state k at -k * intruder.step (default), or List([...])
//!     sizes: Threshold(5.2),        // or File("sizes.csv") with particle,diameter_dg
//! )
//! ```
//!
//! The conversion of an image point `(px, py)`: take it relative to `(axis_x_px, tip_y_px)`;
//! turn image y upward when `y_down`, mirror x when `flip_x`; turn the result back by
//! `rotation_deg` (the angle, counterclockwise with y up, by which the cell's horizontal
//! appears turned in the image); scale to `d_g`; add the tip height of the first rest state
//! to `y` (0 with `FromScene`).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default diameter of the small disc, mm (SPEC.md: `d_g = 4 mm`).
pub const DEFAULT_D_G_MM: f64 = 4.0;

/// How pixels of the tracks become positions in `d_g`, which frames are rest states, their
/// tip heights, and the disc sizes. Unknown fields are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// The scale, `d_g` per pixel. Give this or [`Calibration::mm_per_pixel`].
    #[serde(default)]
    pub d_g_per_pixel: Option<f64>,
    /// The scale, mm per pixel, with [`Calibration::d_g_mm`]. Give this or
    /// [`Calibration::d_g_per_pixel`].
    #[serde(default)]
    pub mm_per_pixel: Option<f64>,
    /// The small disc's diameter, mm, with `mm_per_pixel` only (default 4.0).
    #[serde(default)]
    pub d_g_mm: Option<f64>,
    /// Image x of the intruder's axis, px.
    pub axis_x_px: f64,
    /// Image y of the top of the intruder's tip in the first rest frame, px.
    pub tip_y_px: f64,
    /// Whether image y grows downward, as in images (default true).
    #[serde(default = "default_y_down")]
    pub y_down: bool,
    /// Whether image x grows toward the cell's left (a mirrored image; default false).
    #[serde(default)]
    pub flip_x: bool,
    /// The angle, degrees counterclockwise (with y up), by which the cell's horizontal
    /// appears turned in the image; positions are turned back by it about the tip
    /// (default 0).
    #[serde(default)]
    pub rotation_deg: f64,
    /// Which frames of the tracks are rest states (default: every frame in the tracks).
    #[serde(default)]
    pub rest_frames: RestFrames,
    /// The tip height of each rest state (default: from the scene's step).
    #[serde(default)]
    pub tip_heights: TipHeights,
    /// How each disc's diameter is found.
    pub sizes: Sizes,
}

fn default_y_down() -> bool {
    true
}

/// Which frames are rest states, in order: rest state `k` is the `k`-th of them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum RestFrames {
    /// Every frame that has detections in the tracks.
    #[default]
    All,
    /// Frames `first`, `first + every`, `first + 2 every`, ... up to `last` (default: the
    /// last frame of the tracks); each must have detections.
    Every {
        /// Frames between two rest states (at least 1).
        every: u64,
        /// The first rest frame (rest state 0).
        #[serde(default)]
        first: u64,
        /// The last frame to consider (default: the last frame in the tracks).
        #[serde(default)]
        last: Option<u64>,
    },
    /// These frames, strictly increasing; each must have detections.
    List(Vec<u64>),
}

/// The tip height of each rest state, `d_g` in the frame of SPEC.md.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum TipHeights {
    /// Rest state `k` is after `k` steps of the scene's `intruder.step`: `tip_y = -k step`
    /// (the first rest frame is the settled packing, state 0).
    #[default]
    FromScene,
    /// One height per rest state, `d_g`. The first rest frame's tip (at `tip_y_px`) is at
    /// the first height, so a film that starts after some steps keeps the frame of SPEC.md.
    List(Vec<f64>),
}

/// How the discs' diameters are found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Sizes {
    /// Each track's mean `size` column (trackpy's radius of gyration, px) below this many
    /// pixels is a small disc (`discs.small_diameter`), else a large one.
    Threshold(f64),
    /// A CSV file with columns `particle,diameter_dg`, one row per track id; a relative
    /// path is taken from the calibration file's folder.
    File(String),
}

/// Why a calibration could not be read or accepted. Each message names the file and the
/// line and column, or the field and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The file could not be read.
    #[error("{}: cannot read the calibration: {source}", path.display())]
    Io {
        /// The calibration file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// Not RON of the calibration's schema (syntax, unknown or missing field, wrong type).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// The calibration file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser found wrong.
        message: String,
    },
    /// A field's value is not allowed (by itself or against the tracks).
    #[error("{}: field `{field}` = {value}: {allowed}", path.display())]
    Invalid {
        /// The calibration file.
        path: PathBuf,
        /// The field, e.g. `axis_x_px`.
        field: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl Calibration {
    /// Reads and validates a calibration file.
    pub fn load(path: &Path) -> Result<Calibration, CalibrationError> {
        let text = std::fs::read_to_string(path).map_err(|source| CalibrationError::Io {
            path: path.to_owned(),
            source,
        })?;
        Calibration::parse(&text, path)
    }

    /// Parses and validates calibration text; `path` is only used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Calibration, CalibrationError> {
        let calibration: Calibration = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e: ron::error::SpannedError| CalibrationError::Syntax {
                path: path.to_owned(),
                line: e.position.line,
                column: e.position.col,
                message: e.code.to_string(),
            })?;
        calibration.validate(path)?;
        Ok(calibration)
    }

    /// Checks every field by itself (the checks against the tracks come with the import).
    pub fn validate(&self, path: &Path) -> Result<(), CalibrationError> {
        let bad = |field: &str, value: String, allowed: &str| {
            Err(invalid(path, field, value, allowed.to_string()))
        };
        match (self.d_g_per_pixel, self.mm_per_pixel) {
            (None, None) => {
                return bad(
                    "d_g_per_pixel",
                    "missing".into(),
                    "give the scale: `d_g_per_pixel`, or `mm_per_pixel` (with `d_g_mm`, \
                     default 4.0)",
                )
            }
            (Some(a), Some(b)) => {
                return bad(
                    "mm_per_pixel",
                    b.to_string(),
                    &format!("give one scale, not both (`d_g_per_pixel` = {a} is given)"),
                )
            }
            (Some(s), None) => {
                if !(s.is_finite() && s > 0.0) {
                    return bad(
                        "d_g_per_pixel",
                        s.to_string(),
                        "must be a finite number > 0",
                    );
                }
                if let Some(d) = self.d_g_mm {
                    return bad(
                        "d_g_mm",
                        d.to_string(),
                        "is used with `mm_per_pixel` only; remove it or give the scale in mm",
                    );
                }
            }
            (None, Some(s)) => {
                if !(s.is_finite() && s > 0.0) {
                    return bad("mm_per_pixel", s.to_string(), "must be a finite number > 0");
                }
                if let Some(d) = self.d_g_mm.filter(|d| !(d.is_finite() && *d > 0.0)) {
                    return bad("d_g_mm", d.to_string(), "must be a finite number > 0 (mm)");
                }
            }
        }
        for (field, v) in [
            ("axis_x_px", self.axis_x_px),
            ("tip_y_px", self.tip_y_px),
            ("rotation_deg", self.rotation_deg),
        ] {
            if !v.is_finite() {
                return bad(field, v.to_string(), "must be a finite number");
            }
        }
        if self.rotation_deg.abs() > 180.0 {
            return bad(
                "rotation_deg",
                self.rotation_deg.to_string(),
                "must lie in [-180, 180] degrees",
            );
        }
        match &self.rest_frames {
            RestFrames::All => {}
            RestFrames::Every { every, first, last } => {
                if *every == 0 {
                    return bad(
                        "rest_frames.every",
                        "0".into(),
                        "must be at least 1 (frames)",
                    );
                }
                if let Some(l) = last.filter(|l| l < first) {
                    return bad(
                        "rest_frames.last",
                        l.to_string(),
                        &format!("must not be before `first` = {first}"),
                    );
                }
            }
            RestFrames::List(frames) => {
                if frames.is_empty() {
                    return bad(
                        "rest_frames",
                        "List([])".into(),
                        "must name at least one frame",
                    );
                }
                if let Some(w) = frames.windows(2).find(|w| w[1] <= w[0]) {
                    return bad(
                        "rest_frames",
                        format!("List([.., {}, {}, ..])", w[0], w[1]),
                        "frames must be strictly increasing",
                    );
                }
            }
        }
        if let TipHeights::List(h) = &self.tip_heights {
            if let Some((i, v)) = h.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return bad(
                    "tip_heights",
                    format!("{v} (height {i})"),
                    "every height must be a finite number (d_g)",
                );
            }
        }
        match &self.sizes {
            Sizes::Threshold(t) if !(t.is_finite() && *t > 0.0) => bad(
                "sizes",
                format!("Threshold({t})"),
                "the threshold must be a finite number of pixels > 0",
            ),
            Sizes::File(f) if f.trim().is_empty() => bad(
                "sizes",
                "File(\"\")".into(),
                "name a CSV file with columns particle,diameter_dg",
            ),
            _ => Ok(()),
        }
    }

    /// The scale, `d_g` per pixel.
    pub fn scale(&self) -> f64 {
        match (self.d_g_per_pixel, self.mm_per_pixel) {
            (Some(s), _) => s,
            (None, Some(mm)) => mm / self.d_g_mm.unwrap_or(DEFAULT_D_G_MM),
            (None, None) => f64::NAN,
        }
    }

    /// The position in `d_g` (frame of SPEC.md) of the image point `(px, py)`, with the
    /// tip of the first rest frame at height `tip0`.
    pub fn to_cell(&self, px: f64, py: f64, tip0: f64) -> [f64; 2] {
        let mut dx = px - self.axis_x_px;
        let mut dy = py - self.tip_y_px;
        if self.y_down {
            dy = -dy;
        }
        if self.flip_x {
            dx = -dx;
        }
        let (s, c) = self.rotation_deg.to_radians().sin_cos();
        let k = self.scale();
        // The cell's axes appear turned by +theta: turn the point back by -theta.
        let x = c * dx + s * dy;
        let y = -s * dx + c * dy;
        [k * x, k * y + tip0]
    }

    /// The image point of the cell position `p` (the inverse of [`Calibration::to_cell`]),
    /// for building synthetic tracks.
    pub fn to_pixels(&self, p: [f64; 2], tip0: f64) -> [f64; 2] {
        let k = self.scale();
        let (x, y) = (p[0] / k, (p[1] - tip0) / k);
        let (s, c) = self.rotation_deg.to_radians().sin_cos();
        let mut dx = c * x - s * y;
        let mut dy = s * x + c * y;
        if self.flip_x {
            dx = -dx;
        }
        if self.y_down {
            dy = -dy;
        }
        [dx + self.axis_x_px, dy + self.tip_y_px]
    }
}

/// A field of the calibration file `path` that is not allowed.
pub(crate) fn invalid(
    path: &Path,
    field: &str,
    value: impl std::fmt::Display,
    allowed: impl Into<String>,
) -> CalibrationError {
    CalibrationError::Invalid {
        path: path.to_owned(),
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Calibration, CalibrationError> {
        Calibration::parse(text, Path::new("cal.ron"))
    }

    #[test]
    fn pixels_and_cell_positions_are_inverse_under_every_orientation() {
        for (y_down, flip_x, rot) in [(true, false, 0.0), (false, true, 3.0), (true, true, -20.0)] {
            let c = Calibration {
                d_g_per_pixel: None,
                mm_per_pixel: Some(0.2),
                d_g_mm: None,
                axis_x_px: 500.0,
                tip_y_px: 300.0,
                y_down,
                flip_x,
                rotation_deg: rot,
                rest_frames: RestFrames::All,
                tip_heights: TipHeights::FromScene,
                sizes: Sizes::Threshold(4.0),
            };
            assert!((c.scale() - 0.05).abs() < 1e-15);
            let p = [3.25, -1.5];
            let px = c.to_pixels(p, -0.5);
            let back = c.to_cell(px[0], px[1], -0.5);
            assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9);
            // The tip of the first frame is at (0, tip0).
            assert_eq!(c.to_cell(500.0, 300.0, -0.5), [0.0, -0.5]);
        }
        // Image y downward: a point 20 px above the tip (smaller y) is 1 d_g up.
        let c = parse("(d_g_per_pixel: 0.05, axis_x_px: 10, tip_y_px: 100, sizes: Threshold(3))")
            .unwrap();
        assert_eq!(c.to_cell(30.0, 80.0, 0.0), [1.0, 1.0]);
    }

    #[test]
    fn the_scale_is_given_once() {
        let e = parse("(axis_x_px: 1, tip_y_px: 1, sizes: Threshold(3))").unwrap_err();
        assert!(e.to_string().contains("`d_g_per_pixel` = missing"), "{e}");
        let e = parse(
            "(d_g_per_pixel: 0.1, mm_per_pixel: 0.4, axis_x_px: 1, tip_y_px: 1, sizes: Threshold(3))",
        )
        .unwrap_err();
        assert!(e.to_string().contains("not both"), "{e}");
        let e = parse(
            "(d_g_per_pixel: 0.1, d_g_mm: 4, axis_x_px: 1, tip_y_px: 1, sizes: Threshold(3))",
        )
        .unwrap_err();
        assert!(e.to_string().contains("field `d_g_mm`"), "{e}");
    }

    #[test]
    fn rest_frames_are_increasing() {
        let e = parse(
            "(d_g_per_pixel: 0.1, axis_x_px: 1, tip_y_px: 1, rest_frames: List([0, 5, 5]), \
             sizes: Threshold(3))",
        )
        .unwrap_err();
        assert!(e.to_string().contains("strictly increasing"), "{e}");
        let e = parse(
            "(d_g_per_pixel: 0.1, axis_x_px: 1, tip_y_px: 1, rest_frames: Every(every: 0), \
             sizes: Threshold(3))",
        )
        .unwrap_err();
        assert!(e.to_string().contains("`rest_frames.every`"), "{e}");
    }
}
