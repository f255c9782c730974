//! A folder of figures: each figure, each table of numbers (CSV) and each record
//! (`.ron` with `.json`) written whole (atomically), with what was written and what went
//! wrong remembered, so that one bad figure never stops the others.

use crate::output::atomic::write_atomic;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Writes files into a folder of figures and remembers what went wrong.
pub(crate) struct Writer {
    pub(crate) out: PathBuf,
    pub(crate) written: Vec<PathBuf>,
    pub(crate) problems: Vec<String>,
}

impl Writer {
    pub(crate) fn path(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    pub(crate) fn png(
        &mut self,
        name: &str,
        draw: impl FnOnce(&Path) -> Result<(), super::PlotError>,
    ) {
        let path = self.path(name);
        match draw(&path) {
            Ok(()) => self.written.push(path),
            // A figure with nothing to show (e.g. no arch ever) is not an error of the run.
            Err(super::PlotError::NoData { .. }) => {}
            Err(e) => self.problems.push(e.to_string()),
        }
    }

    pub(crate) fn csv<T: Serialize>(&mut self, name: &str, rows: &[T]) {
        let path = self.path(name);
        let r = write_atomic(&path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            for row in rows {
                csv.serialize(row).map_err(std::io::Error::other)?;
            }
            csv.flush()
        });
        match r {
            Ok(()) => self.written.push(path),
            Err(e) => self.problems.push(e.to_string()),
        }
    }

    /// `STEM.ron`, every struct under the name its type has in the file (`Results(widths:
    /// [Width(D: .., gamma_0: Measured(value: .., error: .., fit_error: ..), ..)])`), and
    /// `STEM.json`, the same structs with the same field names for readers outside Rust
    /// (a value that is not a number, such as an error of one run, is `null` there).
    pub(crate) fn ron_and_json(&mut self, stem: &str, record: &impl Serialize) {
        let ron = ron::ser::to_string_pretty(
            record,
            ron::ser::PrettyConfig::default().struct_names(true),
        )
        .map_err(|e| e.to_string());
        let json = serde_json::to_string_pretty(record).map_err(|e| e.to_string());
        for (extension, text) in [("ron", ron), ("json", json)] {
            let path = self.path(&format!("{stem}.{extension}"));
            let written = text
                .map_err(|e| format!("{}: {e}", path.display()))
                .and_then(|t| {
                    write_atomic(&path, |w| std::io::Write::write_all(w, t.as_bytes()))
                        .map_err(|e| e.to_string())
                });
            match written {
                Ok(()) => self.written.push(path),
                Err(e) => self.problems.push(e),
            }
        }
    }
}
