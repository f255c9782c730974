//! The figures folder's writer: each figure, CSV and the results written whole
//! (atomically), with what was written and what went wrong remembered.

use crate::analysis::results::Results;
use crate::output::atomic::write_atomic;
use crate::plot::{self};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Writes files into the figures folder and remembers what went wrong.
pub(super) struct Writer {
    pub(super) out: PathBuf,
    pub(super) written: Vec<PathBuf>,
    pub(super) problems: Vec<String>,
}

impl Writer {
    pub(super) fn path(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    pub(super) fn png(
        &mut self,
        name: &str,
        draw: impl FnOnce(&Path) -> Result<(), plot::PlotError>,
    ) {
        let path = self.path(name);
        match draw(&path) {
            Ok(()) => self.written.push(path),
            // A figure with nothing to show (e.g. no arch ever) is not an error of the run.
            Err(plot::PlotError::NoData { .. }) => {}
            Err(e) => self.problems.push(e.to_string()),
        }
    }

    pub(super) fn csv<T: Serialize>(&mut self, name: &str, rows: &[T]) {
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

    /// `results.ron`, every struct under the name its type has in the file (`Results(widths:
    /// [Width(D: .., gamma_0: Measured(value: .., error: .., fit_error: ..), ..)])`), and
    /// `results.json`, the same structs with the same field names for readers outside Rust
    /// (a value that is not a number, such as an error of one run, is `null` there).
    pub(super) fn results(&mut self, results: &Results) {
        let ron = ron::ser::to_string_pretty(
            results,
            ron::ser::PrettyConfig::default().struct_names(true),
        )
        .map_err(|e| e.to_string());
        let json = serde_json::to_string_pretty(results).map_err(|e| e.to_string());
        for (name, text) in [("results.ron", ron), ("results.json", json)] {
            let path = self.path(name);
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
