//! The study's figures, drawn with plotters into PNG (and GIF) files.
//!
//! Every function here is a pure map from plain numbers to an image file: nothing knows of
//! runs, scenes or the physics engine. Lengths are in `d_g`. All text goes through
//! ab_glyph with the bundled DejaVu Sans font (see [`style`]), so no system font or
//! fontconfig is needed and a figure looks the same on every machine.
//!
//! Each function returns [`PlotError`] naming the file on failure. A figure is drawn into
//! a temporary file in the destination folder and renamed into place at the end, so no
//! half-written image is ever left under the final name. A figure with no finite data
//! point at all is refused with [`PlotError::NoData`]; an empty curve among others is
//! simply not drawn.

pub mod chart;
pub mod colour;
pub mod folder;
pub mod map;
pub mod marks;
pub mod packing;
pub mod pdf;
pub mod profile;
pub mod scatter;
pub mod series;
pub mod style;
pub mod subscripts;
pub mod survival;

use std::path::{Path, PathBuf};

/// Why a figure could not be produced; every variant names the destination file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters failed while drawing or encoding.
    #[error("cannot draw {}: {message}", path.display())]
    Draw { path: PathBuf, message: String },
    /// The file could not be written or moved into place.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The input holds nothing that can be drawn (no finite point, mismatched grid...).
    #[error("nothing to plot in {}: {reason}", path.display())]
    NoData { path: PathBuf, reason: String },
    /// The bundled font could not be parsed (a corrupted build).
    #[error("cannot draw {}: the bundled font could not be loaded", path.display())]
    Font { path: PathBuf },
}

impl PlotError {
    pub(crate) fn draw(path: &Path, error: impl std::fmt::Display) -> Self {
        Self::Draw {
            path: path.to_path_buf(),
            message: error.to_string(),
        }
    }

    pub(crate) fn no_data(path: &Path, reason: impl Into<String>) -> Self {
        Self::NoData {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}

/// The drawing area of a figure of `size` pixels written to `path`: the bitmap, with the
/// units' subscripts set ([`subscripts`]). Every figure starts from it.
pub(crate) fn canvas(
    path: &Path,
    size: (u32, u32),
) -> plotters::drawing::DrawingArea<
    subscripts::Subscripts<plotters::backend::BitMapBackend<'_>>,
    plotters::coord::Shift,
> {
    use plotters::drawing::IntoDrawingArea;
    subscripts::Subscripts::new(plotters::backend::BitMapBackend::new(path, size))
        .into_drawing_area()
}

/// Draws a figure through the one atomic writer ([`crate::output::atomic`]): `draw`
/// receives a temporary path beside `path` with the same extension (so the encoder picks
/// the same format); the file appears under `path` only once `draw` has succeeded.
pub(crate) fn write_atomically(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    if !style::ensure_font() {
        return Err(PlotError::Font {
            path: path.to_path_buf(),
        });
    }
    if path.file_name().is_none() {
        return Err(PlotError::no_data(path, "the path names no file"));
    }
    crate::output::atomic::write_atomic_by_name(path, draw)
}

impl From<crate::output::atomic::WriteError> for PlotError {
    fn from(e: crate::output::atomic::WriteError) -> Self {
        PlotError::Io {
            path: e.path,
            source: e.source,
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use std::path::{Path, PathBuf};

    /// A fresh folder for one test's figures (under the target directory, so nothing is
    /// left in the source tree).
    pub fn out_dir(test: &str) -> PathBuf {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("target")
            .join("plot_tests")
            .join(test);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Width and height from a PNG file's IHDR chunk, after checking the signature.
    pub fn png_size(path: &Path) -> (u32, u32) {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    /// Number of distinct colours in a PNG: a blank or one-colour figure has very few.
    pub fn distinct_colours(path: &Path) -> usize {
        let img = image::open(path).unwrap().to_rgb8();
        let mut set = std::collections::HashSet::new();
        for p in img.pixels() {
            set.insert(p.0);
        }
        set.len()
    }

    /// Draws one figure as the only file of the test `test` and checks that it is whole: a
    /// PNG of `size` pixels with more than `colours` distinct colours (a blank or one-colour
    /// figure has very few), and no temporary left beside it. Returns its path.
    pub fn assert_drawn(
        test: &str,
        size: (u32, u32),
        colours: usize,
        draw: impl FnOnce(&Path) -> Result<(), super::PlotError>,
    ) -> PathBuf {
        let dir = out_dir(test);
        let path = dir.join("figure.png");
        draw(&path).unwrap();
        assert_eq!(png_size(&path), size);
        assert!(distinct_colours(&path) > colours, "{}", path.display());
        no_temporary_left(&dir);
        path
    }

    /// The figure was refused for having nothing to plot ([`super::PlotError::NoData`]).
    pub fn assert_no_data(drawn: Result<(), super::PlotError>) {
        assert!(
            matches!(drawn, Err(super::PlotError::NoData { .. })),
            "{drawn:?}"
        );
    }

    /// Drawing into a fresh folder for the test `test` is refused for having nothing to
    /// plot ([`super::PlotError::NoData`]), and leaves neither the figure nor a temporary.
    pub fn assert_refused(test: &str, draw: impl FnOnce(&Path) -> Result<(), super::PlotError>) {
        let dir = out_dir(test);
        let path = dir.join("figure.png");
        assert_no_data(draw(&path));
        assert!(!path.exists(), "{}", path.display());
        no_temporary_left(&dir);
    }

    /// No temporary file is left beside the figures.
    pub fn no_temporary_left(dir: &Path) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".tmp."), "temporary file left: {name}");
        }
    }
}
