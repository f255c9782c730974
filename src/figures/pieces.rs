//! Pieces that several families of figures draw: the `N_A` panel under a run's series,
//! and the rows of a binned density in the figures' CSVs.

use crate::analysis::avalanches::sizes::PdfPoint;
use crate::plot::series::Panel;
use serde::Serialize;

#[derive(Serialize)]
pub(super) struct PdfRow {
    #[serde(rename = "D")]
    width: f64,
    x: f64,
    lo: f64,
    hi: f64,
    density: f64,
    count: usize,
}

pub(super) fn pdf_rows(width: f64, points: &[PdfPoint]) -> Vec<PdfRow> {
    points
        .iter()
        .map(|p| PdfRow {
            width,
            x: p.x,
            lo: p.lo,
            hi: p.hi,
            density: p.density,
            count: p.count,
        })
        .collect()
}

/// A panel of `N_A` against step (log scale) for one run.
pub(super) fn avalanche_panel(label: String, run: &crate::analysis::ensemble::RunSummary) -> Panel {
    Panel {
        label,
        y_label: "N_A".into(),
        series: run
            .avalanche_sizes
            .iter()
            .enumerate()
            .map(|(i, &n)| ((i + 1) as f64, n as f64))
            .collect(),
        log_y: true,
    }
}
