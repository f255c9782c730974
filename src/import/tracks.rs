//! Reading trackpy's linked table: the CSV that pandas' `to_csv` writes from
//! `trackpy.link`, one row per detection. Columns are found by name, in any order, with any
//! extra columns (and pandas' unnamed index column first): `frame`, `particle`, `x`, `y`
//! (pixels) are required, `size` (radius of gyration, pixels) is read when present.

use super::ImportError;
use crate::output::progress::{bar, Progress};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// The columns every linked table must have.
pub const REQUIRED: [&str; 4] = ["frame", "particle", "x", "y"];

/// One detection: a particle's centre in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// The frame.
    pub frame: u64,
    /// The track id.
    pub particle: i64,
    /// Image x, px.
    pub x: f64,
    /// Image y, px.
    pub y: f64,
    /// The line of the file it was read from (1: the header).
    pub line: u64,
}

/// A linked table, read and checked.
#[derive(Debug, Clone)]
pub struct Tracks {
    /// Every detection, in the file's order (frames never decrease).
    pub detections: Vec<Detection>,
    /// The distinct frames, increasing.
    pub frames: Vec<u64>,
    /// Sum and count of the finite `size` values of each track (`None`: no `size` column).
    pub sizes: Option<HashMap<i64, (f64, usize)>>,
    /// Smallest and largest image x of any detection, px.
    pub x_range: (f64, f64),
    /// Smallest and largest image y of any detection, px.
    pub y_range: (f64, f64),
    /// SHA-256 of the file's bytes, hex.
    pub sha256: String,
}

/// A reader that hashes what passes through it.
struct Hashing<R> {
    inner: R,
    hasher: Sha256,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }
}

/// Reads the linked table `path`, refusing a missing required column, a value that is not
/// a number, a missing position, and frames out of order, each naming the file, the line
/// and the column.
pub fn read(path: &Path, progress: Progress) -> Result<Tracks, ImportError> {
    let io = |source| ImportError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(Hashing {
            inner: file,
            hasher: Sha256::new(),
        });
    let header = reader.headers().map_err(|e| csv_error(path, &e))?.clone();
    let names: Vec<String> = header.iter().map(str::to_string).collect();
    let column = |name: &str| names.iter().position(|n| n == name);
    let mut at = [0usize; 4];
    for (slot, name) in at.iter_mut().zip(REQUIRED) {
        *slot = column(name).ok_or_else(|| ImportError::Columns {
            path: path.to_owned(),
            missing: name.to_string(),
            found: names.clone(),
        })?;
    }
    let [frame_at, particle_at, x_at, y_at] = at;
    let size_at = column("size");
    let bar = bar(
        progress,
        len,
        "tracks [{bar:40}] {bytes}/{total_bytes} ({eta} left)",
    );
    let mut detections = Vec::new();
    let mut frames: Vec<u64> = Vec::new();
    let mut sizes: Option<HashMap<i64, (f64, usize)>> = size_at.map(|_| HashMap::new());
    let (mut x_range, mut y_range) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(path, &e)),
        }
        let line = record.position().map_or(0, |p| p.line());
        let record = &record;
        let field = |i: usize, name: &'static str| Field {
            path,
            line,
            column: name,
            text: record.get(i).unwrap_or(""),
        };
        let frame = field(frame_at, "frame").whole()?;
        let frame = u64::try_from(frame)
            .map_err(|_| field(frame_at, "frame").refuse("a frame must be >= 0"))?;
        let particle = field(particle_at, "particle").whole()?;
        let x = field(x_at, "x").position()?;
        let y = field(y_at, "y").position()?;
        match frames.last() {
            Some(&last) if frame < last => {
                return Err(field(frame_at, "frame").refuse(&format!(
                    "frame {frame} after frame {last}: the table must be sorted by frame \
                     (trackpy writes it so)"
                )))
            }
            Some(&last) if frame == last => {}
            _ => frames.push(frame),
        }
        if let (Some(i), Some(sizes)) = (size_at, sizes.as_mut()) {
            let s = field(i, "size").number()?;
            if s.is_finite() {
                let e = sizes.entry(particle).or_insert((0.0, 0));
                e.0 += s;
                e.1 += 1;
            }
        }
        x_range = (x_range.0.min(x), x_range.1.max(x));
        y_range = (y_range.0.min(y), y_range.1.max(y));
        detections.push(Detection {
            frame,
            particle,
            x,
            y,
            line,
        });
        if detections.len() % 8192 == 0 {
            bar.set_position(reader.position().byte());
        }
    }
    bar.finish_and_clear();
    if detections.is_empty() {
        return Err(ImportError::Empty(path.to_owned()));
    }
    // Hash what the csv reader did not consume (nothing, normally).
    let mut rest = reader.into_inner();
    std::io::copy(&mut rest, &mut std::io::sink()).map_err(io)?;
    let sha256 = rest
        .hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok(Tracks {
        detections,
        frames,
        sizes,
        x_range,
        y_range,
        sha256,
    })
}

/// One field of one row, to parse.
struct Field<'a> {
    path: &'a Path,
    line: u64,
    column: &'a str,
    text: &'a str,
}

impl Field<'_> {
    fn refuse(&self, message: &str) -> ImportError {
        ImportError::Table {
            path: self.path.to_owned(),
            line: self.line,
            column: self.column.to_string(),
            message: message.to_string(),
        }
    }

    /// A number; empty and `NaN` are NaN.
    fn number(&self) -> Result<f64, ImportError> {
        if self.text.is_empty() {
            return Ok(f64::NAN);
        }
        self.text
            .parse::<f64>()
            .map_err(|_| self.refuse(&format!("`{}` is not a number", self.text)))
    }

    /// A finite number within any image: a detection's position.
    fn position(&self) -> Result<f64, ImportError> {
        let v = self.number()?;
        if !v.is_finite() {
            Err(self.refuse(&format!(
                "`{}`: every detection needs a finite position (px)",
                self.text
            )))
        } else if v.abs() > MAX_PIXEL {
            Err(self.refuse(&format!(
                "`{}` px: outside any image (positions lie within {} px of its corner)",
                self.text,
                crate::input::validate::number(MAX_PIXEL)
            )))
        } else {
            Ok(v)
        }
    }

    /// A whole number (pandas may write `3.0`).
    fn whole(&self) -> Result<i64, ImportError> {
        if let Ok(v) = self.text.parse::<i64>() {
            return Ok(v);
        }
        match self.text.parse::<f64>() {
            Ok(v) if v.is_finite() && v.fract() == 0.0 && v.abs() < 9.0e15 => Ok(v as i64),
            _ => Err(self.refuse(&format!("`{}` is not a whole number", self.text))),
        }
    }
}

/// Largest pixel coordinate a detection may have: no camera's image is ten million pixels
/// on a side.
pub const MAX_PIXEL: f64 = 1e7;

/// A csv error (unequal rows, bad UTF-8, I/O) naming the file and the line.
fn csv_error(path: &Path, e: &csv::Error) -> ImportError {
    let line = e.position().map_or(0, |p| p.line());
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, but the header has {expected_len}"),
        _ => e.to_string(),
    };
    ImportError::Row {
        path: path.to_owned(),
        line,
        message,
    }
}
